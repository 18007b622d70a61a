//! `cfsrad.mkillum`: the drop-in mkillum as a call. The library's `mkillum::run` writes the
//! scene to standard output, as the program does; here standard output is captured for the
//! duration of the call (file descriptor 1, which the engine's programs inherit too) and
//! returned as a string. Standard error is captured as well and handed to `sys.stderr`, so
//! warnings show in notebooks.

use crate::Error;
use crate::call::interruptible;
use cfsrad::mkillum::{self as lib, Invocation};
use pyo3::prelude::*;
use std::io::{Read, Seek, Write};
use std::path::PathBuf;

/// Runs mkillum as `mkillum OPTIONS OCTREE < RAD` would and returns the scene it writes.
///
/// octree: the octree the light is computed in; rad: the input surfaces, as a path (or a
/// list of paths), or as Radiance text (a string holding a newline); options: the command
/// line's options, e.g. ["-ab", "1", "-ad", "1024"]. Data files go to the working
/// directory, as with the program. Input without a BSDF (`d=`) goes to the engine's own
/// mkillum unchanged. Raises cfsrad.Error with mkillum's message on failure; Ctrl-C stops
/// it and leaves no file behind.
#[pyfunction]
#[pyo3(signature = (octree, rad, options=Vec::new()))]
pub fn mkillum(py: Python<'_>, octree: PathBuf, rad: &Bound<'_, PyAny>, options: Vec<String>) -> PyResult<String> {
    let text_dir = tempfile::tempdir().map_err(|e| Error::new_err(format!("cannot make a temporary directory: {e}")))?;
    let inputs = inputs(rad, text_dir.path())?;
    let mut argv = options;
    argv.push(octree.display().to_string());
    argv.push("<".into());
    argv.extend(inputs.iter().map(|p| p.display().to_string()));
    let shown = text_dir.path().join("input.rad").display().to_string();
    let (code, out, err) = capture(py, || match lib::parse_command_line(&argv) {
        Invocation::Upstream(a) => {
            let e = cfsrad::engine::Engine::ensure()?;
            Ok(lib::upstream::run_whole(e, &a, None)?)
        }
        Invocation::Run(a) => Ok(lib::run(&a)?.exit_code),
    })?;
    let err = err.replace(&shown, "(text)");
    if !err.is_empty() {
        let sys = py.import("sys")?;
        sys.getattr("stderr")?.call_method1("write", (err.as_str(),))?;
    }
    match code {
        Ok(0) => Ok(out),
        Ok(c) => Err(Error::new_err(format!("mkillum exited with status {c}: {}", err.trim_end()))),
        Err(e) => Err(e),
    }
}

/// The input files: paths as given, text written to `dir/input.rad`.
fn inputs(rad: &Bound<'_, PyAny>, dir: &std::path::Path) -> PyResult<Vec<PathBuf>> {
    if let Ok(s) = rad.extract::<String>()
        && s.contains('\n')
    {
        let p = dir.join("input.rad");
        std::fs::write(&p, s).map_err(|e| Error::new_err(format!("{}: {e}", p.display())))?;
        return Ok(vec![p]);
    }
    if let Ok(p) = rad.extract::<PathBuf>() {
        return Ok(vec![p]);
    }
    rad.extract::<Vec<PathBuf>>()
        .map_err(|_| Error::new_err("rad: expected a path, a list of paths, or Radiance text"))
}

/// Runs `work` with file descriptors 1 and 2 sent to temporary files; returns its result
/// (a PyErr only for Ctrl-C) with what it printed.
#[allow(clippy::type_complexity)]
fn capture(py: Python<'_>, work: impl FnOnce() -> anyhow::Result<i32> + Send) -> PyResult<(Result<i32, PyErr>, String, String)> {
    let mut out = tempfile::tempfile().map_err(|e| Error::new_err(e.to_string()))?;
    let mut err = tempfile::tempfile().map_err(|e| Error::new_err(e.to_string()))?;
    // Python's own buffered text must go out before the descriptors move.
    for s in ["stdout", "stderr"] {
        let _ = py.import("sys")?.getattr(s)?.call_method0("flush");
    }
    let saved = unsafe { [libc::dup(1), libc::dup(2)] };
    if saved.iter().any(|&f| f < 0) {
        return Err(Error::new_err("cannot duplicate standard output"));
    }
    use std::os::fd::AsRawFd;
    unsafe {
        libc::dup2(out.as_raw_fd(), 1);
        libc::dup2(err.as_raw_fd(), 2);
    }
    let r = interruptible(py, move || {
        let r = work();
        let _ = std::io::stdout().flush();
        r
    });
    unsafe {
        libc::dup2(saved[0], 1);
        libc::dup2(saved[1], 2);
        libc::close(saved[0]);
        libc::close(saved[1]);
    }
    let read = |f: &mut std::fs::File| {
        let mut s = String::new();
        let _ = f.rewind().and_then(|_| f.read_to_string(&mut s));
        s
    };
    let (o, e) = (read(&mut out), read(&mut err));
    match r {
        // A KeyboardInterrupt goes up as it is; an error of the work is reported with its text.
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => Err(e),
        r => Ok((r, o, e)),
    }
}
