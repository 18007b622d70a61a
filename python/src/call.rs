//! How a call runs: the work on a thread of its own while Python keeps its signals, so that
//! Ctrl-C stops it the way it stops the command line (children killed, temporary files
//! removed, nothing written); errors as `cfsrad.Error` with the command line's message.

use crate::Error;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

/// The command line's message for an error (`cfsrad: ` left off).
pub fn to_err(e: anyhow::Error) -> PyErr {
    Error::new_err(cfsrad::cli::error_message(&e))
}

/// Runs `work` off the interpreter's lock, looking at Python's signals every 50 ms. On
/// Ctrl-C the crate's interrupt is raised (what its own handler does in the binaries): the
/// engine's programs are killed, the work unwinds and removes what it staged, and only then
/// does KeyboardInterrupt reach the caller.
pub fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce() -> anyhow::Result<T> + Send) -> PyResult<T> {
    cfsrad::interrupt::clear();
    let (tx, rx) = mpsc::channel();
    std::thread::scope(|s| {
        s.spawn(move || {
            let _ = tx.send(work());
        });
        let mut rx = rx;
        let mut pending: Option<PyErr> = None;
        loop {
            let (back, got) = py.detach(move || {
                let r = rx.recv_timeout(Duration::from_millis(50));
                (rx, r)
            });
            rx = back;
            match got {
                Ok(r) => {
                    cfsrad::interrupt::clear();
                    return match pending {
                        Some(e) => Err(e),
                        None => r.map_err(to_err),
                    };
                }
                Err(RecvTimeoutError::Timeout) => {
                    if pending.is_none()
                        && let Err(e) = py.check_signals()
                    {
                        pending = Some(e);
                        cfsrad::interrupt::request();
                    }
                }
                // The worker panicked: the scope re-raises the panic when it ends.
                Err(RecvTimeoutError::Disconnected) => {
                    cfsrad::interrupt::clear();
                    return Err(pending.unwrap_or_else(|| Error::new_err("internal error (a panic); please report it")));
                }
            }
        }
    })
}

/// A clap value (`"klems-full"`, `"redirect"`) as the command line parses it.
pub fn value_enum<T: clap::ValueEnum>(s: &str, what: &str) -> PyResult<T> {
    T::from_str(s, true).map_err(|_| {
        let names: Vec<String> =
            T::value_variants().iter().filter_map(|v| v.to_possible_value()).map(|p| p.get_name().to_string()).collect();
        Error::new_err(format!("{what} '{s}': expected one of {}", names.join(", ")))
    })
}

/// A JSON value as Python objects (dicts, lists, floats, ...).
pub fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any().unbind(),
            (None, Some(f)) => f.into_pyobject(py)?.into_any().unbind(),
            _ => n.to_string().into_pyobject(py)?.into_any().unbind(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) => {
            let items = a.iter().map(|x| json_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// Anything serde can write, as Python objects.
pub fn to_py<T: serde::Serialize>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    let j = serde_json::to_value(v).map_err(|e| Error::new_err(e.to_string()))?;
    json_to_py(py, &j)
}
