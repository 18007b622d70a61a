//! The `cfsrad` Python package's native module (`cfsrad._cfsrad`): thin bindings over the
//! cfsrad crate. Nothing is computed here; every call goes to the library, the way the
//! command line does.

mod annual;
mod bsdf;
mod call;
mod mkillum;
mod model;
mod reference;
mod run;

use pyo3::prelude::*;
use std::path::PathBuf;

pyo3::create_exception!(
    cfsrad,
    Error,
    pyo3::exceptions::PyException,
    "Every failure of a cfsrad call. Its message is the one the command line prints, \
     `file:line: what was expected` for bad input."
);

/// Writes a synthetic IEA 21 data set (what `cfsrad synth` writes) into `out` and returns
/// the file paths.
///
/// kind: "lambert", "clear", "redirect" or "lumitop"; tau: hemispherical transmittance;
/// sigma: lobe width in degrees; sym: the set's #Isym (0 writes all 145 incidences).
#[pyfunction]
#[pyo3(signature = (kind, out, tau=None, sigma=None, sym=0))]
fn synth(py: Python<'_>, kind: &str, out: PathBuf, tau: Option<f64>, sigma: Option<f64>, sym: u8) -> PyResult<Vec<String>> {
    use cfsrad::iea21::synth::{Kind, SynthParams, write_set};
    let kind = call::value_enum::<Kind>(kind, "kind")?;
    if sym > 4 {
        return Err(Error::new_err(format!("sym {sym}: expected 0 to 4")));
    }
    let files = call::interruptible(py, || Ok(write_set(kind, &SynthParams { tau, sigma, sym }, &out)?))?;
    Ok(files.iter().map(|p| p.display().to_string()).collect())
}

/// The engine's directory (its `bin/` and `lib/`), found or installed exactly as the command
/// line does (`cfsrad engine path`): RADIANCE_ROOT, the installed pin, Radiance on PATH, else
/// the pinned PyPI wheel is installed.
#[pyfunction]
fn engine_path(py: Python<'_>) -> PyResult<String> {
    call::interruptible(py, || {
        let e = cfsrad::engine::Engine::ensure()?;
        Ok(e.root().unwrap_or(e.bin_dir()).display().to_string())
    })
}

/// The path of one of the engine's programs (oconv, rtrace, gensky, ...) and the RAYPATH
/// cfsrad gives it (`.`, yours, the engine's lib/), for running it with subprocess.
#[pyfunction]
fn engine_program(py: Python<'_>, name: &str) -> PyResult<(String, String)> {
    call::interruptible(py, || {
        let e = cfsrad::engine::Engine::ensure()?;
        Ok((e.program(name).display().to_string(), e.raypath(&[]).to_string_lossy().into_owned()))
    })
}

/// The mkillum program's main (`cfsrad-mkillum ARGS`, the script pip installs): what the
/// crate's `mkillum` binary does, in a process of its own. `Model.run` runs it for each CFS
/// window when no mkillum binary is found (the wheel ships none). Installs the crate's
/// Ctrl-C handler: meant for that process only, not for an interactive session.
#[pyfunction]
fn _mkillum_main(argv: Vec<String>) -> i32 {
    use std::io::Write;
    let code = cfsrad::mkillum::cli_main_with(argv);
    // Rust's standard output is buffered and a library is not flushed at the interpreter's exit.
    let _ = std::io::stdout().flush();
    code
}

#[pymodule]
fn _cfsrad(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_class::<bsdf::Bsdf>()?;
    m.add_class::<bsdf::Basis>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<run::Moment>()?;
    m.add_class::<annual::Annual>()?;
    m.add_function(wrap_pyfunction!(bsdf::convert, m)?)?;
    m.add_function(wrap_pyfunction!(mkillum::mkillum, m)?)?;
    m.add_function(wrap_pyfunction!(reference::reference_direct, m)?)?;
    m.add_function(wrap_pyfunction!(synth, m)?)?;
    m.add_function(wrap_pyfunction!(engine_path, m)?)?;
    m.add_function(wrap_pyfunction!(engine_program, m)?)?;
    m.add_function(wrap_pyfunction!(_mkillum_main, m)?)?;
    Ok(())
}
