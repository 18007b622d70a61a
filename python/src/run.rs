//! `Model.run`: one moment in a model, computed by the code `cfsrad run --model M` runs
//! (`cfsrad::run::output::moment_to`); its lux and pictures come back as numpy arrays.

use crate::Error;
use crate::call::{interruptible, json_to_py};
use cfsrad::picture::Picture;
use cfsrad::run::{self as lib, Method, Options, Settings};
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2, Array3};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// One moment's results: `Model.run(...)` returns it.
///
/// illuminance[grid] is a numpy array of shape (sensors,) in lux, in the grid's order
/// (`Model.sensors(grid)` gives the sensors, also here as `sensors[grid]`); pictures[view] is
/// the rendered picture as a numpy array of shape (height, width, 3): radiance in
/// W/(sr·m²) per RGB channel, row 0 at the top (luminance in cd/m² is
/// 179 · (0.265 R + 0.670 G + 0.065 B)). With `out=` the run's files are in that directory
/// and `hdr`, `png`, `luminance_png` and `csv` give their paths; `results` is the dict
/// `results.json` holds (sky, settings, windows, grids' mean/min/max, warnings, times).
#[pyclass(module = "cfsrad", frozen)]
pub struct Moment {
    /// grid name -> numpy array (sensors,), lux.
    #[pyo3(get)]
    illuminance: Py<PyDict>,
    /// grid name -> numpy array (sensors, 6): x y z dx dy dz in model units.
    #[pyo3(get)]
    sensors: Py<PyDict>,
    /// view name -> numpy array (height, width, 3), float32 radiance in W/(sr·m²), row 0 at the top.
    #[pyo3(get)]
    pictures: Py<PyDict>,
    /// view name -> path of the picture (Radiance HDR); empty without `out=`.
    #[pyo3(get)]
    hdr: Py<PyDict>,
    /// view name -> path of the tone-mapped PNG (auto exposure); empty without `out=`.
    #[pyo3(get)]
    png: Py<PyDict>,
    /// view name -> path of the false-colour luminance PNG; empty without `out=`.
    #[pyo3(get)]
    luminance_png: Py<PyDict>,
    /// grid name -> path of its CSV (x,y,z,dx,dy,dz,lux); empty without `out=`.
    #[pyo3(get)]
    csv: Py<PyDict>,
    /// What results.json holds (the same dict whether or not `out=` was given).
    #[pyo3(get)]
    results: Py<PyAny>,
    /// The output directory (absolute), or None when nothing was kept.
    #[pyo3(get)]
    out: Option<String>,
    /// The method run: "mkillum" or "bsdf" ("auto" runs mkillum today).
    #[pyo3(get)]
    method: String,
    /// The model check's warnings and mkillum's.
    #[pyo3(get)]
    warnings: Vec<String>,
}

#[pymethods]
impl Moment {
    fn __repr__(&self, py: Python<'_>) -> String {
        let names = |d: &Py<PyDict>| d.bind(py).keys().iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", ");
        format!(
            "<cfsrad.Moment method {}: grids [{}], views [{}]{}>",
            self.method,
            names(&self.illuminance),
            names(&self.pictures),
            self.out.as_ref().map(|o| format!(", files in {o}")).unwrap_or_default()
        )
    }
}

/// Where progress goes: nowhere, to `sys.stderr` (as the command line's spinner, a line per
/// step), or to a callable taking the step's message.
pub(crate) enum Progress {
    Quiet,
    Print(Instant),
    Call(Py<PyAny>),
}

impl Progress {
    pub(crate) fn from_arg(p: Option<&Bound<'_, PyAny>>) -> PyResult<Progress> {
        let Some(p) = p else { return Ok(Progress::Quiet) };
        if p.is_none() {
            return Ok(Progress::Quiet);
        }
        if p.is_instance_of::<PyBool>() {
            return Ok(if p.extract::<bool>()? { Progress::Print(Instant::now()) } else { Progress::Quiet });
        }
        if !p.is_callable() {
            return Err(Error::new_err("progress: expected True, False, None or a callable taking the step's message"));
        }
        Ok(Progress::Call(p.clone().unbind()))
    }

    /// Tells the step (from the worker thread). A callable that raises stops the run: its
    /// exception is kept in `failed` and raised when the work has unwound.
    pub(crate) fn report(&self, step: &str, failed: &Mutex<Option<PyErr>>) {
        match self {
            Progress::Quiet => {}
            Progress::Print(t0) => Python::attach(|py| {
                let line = format!("cfsrad: {:6.1} s  {step}\n", t0.elapsed().as_secs_f64());
                let _ = py.import("sys").and_then(|s| s.getattr("stderr")).and_then(|e| e.call_method1("write", (line,)));
            }),
            Progress::Call(f) => Python::attach(|py| {
                if let Err(e) = f.call1(py, (step,)) {
                    let mut slot = failed.lock().unwrap_or_else(|p| p.into_inner());
                    if slot.is_none() {
                        *slot = Some(e);
                        cfsrad::interrupt::request();
                    }
                }
            }),
        }
    }
}

/// What the worker hands back: plain data, made into Python objects under the lock.
struct Ran {
    grids: Vec<(String, Vec<[f64; 6]>, Vec<f64>)>,
    views: Vec<(String, Picture)>,
    results: serde_json::Value,
    out: Option<PathBuf>,
}

/// The sky argument: a path, or Radiance text (a string holding a newline).
pub enum SkyArg {
    File(PathBuf),
    Text(String),
}

pub fn sky_arg(sky: Option<&Bound<'_, PyAny>>) -> PyResult<Option<SkyArg>> {
    let Some(s) = sky.filter(|s| !s.is_none()) else { return Ok(None) };
    if let Ok(t) = s.extract::<String>()
        && t.contains('\n')
    {
        return Ok(Some(SkyArg::Text(t)));
    }
    s.extract::<PathBuf>().map(|p| Some(SkyArg::File(p))).map_err(|_| Error::new_err("sky: expected a path or Radiance text"))
}

/// The arguments of `Model.run`, as the command line's.
pub struct RunArgs {
    pub sky: Option<SkyArg>,
    pub weather: Option<PathBuf>,
    pub at: Option<String>,
    pub method: String,
    pub out: Option<PathBuf>,
    pub quick: bool,
    pub variants: Vec<(String, PathBuf)>,
    /// `ab=`, `ad=` as `cfsrad run --ab --ad`.
    pub ambient: (Option<u32>, Option<u32>),
    /// `reflection=` as `cfsrad run --reflection`.
    pub reflection: String,
}

/// `Model.run`'s keyword settings, as the command line's options.
pub fn ambient(settings: Option<&Bound<'_, PyDict>>) -> PyResult<(Option<u32>, Option<u32>)> {
    let (mut ab, mut ad) = (None, None);
    for (k, v) in settings.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        let slot = match key.as_str() {
            "ab" => &mut ab,
            "ad" => &mut ad,
            _ => return Err(Error::new_err(format!("{key}: not a setting of Model.run (ab, ad)"))),
        };
        *slot = Some(v.extract::<u32>().map_err(|_| Error::new_err(format!("{key}={v}: expected a whole number ≥ 0")))?);
    }
    Ok((ab, ad))
}

fn moment_sky(engine: &cfsrad::engine::Engine, model: &cfsrad::model::Model, a: &RunArgs) -> anyhow::Result<lib::MomentSky> {
    match (&a.sky, &a.weather, &a.at) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => anyhow::bail!("give sky=, or weather= with at=, not both"),
        (Some(SkyArg::File(p)), _, _) => lib::sky::from_file(p),
        (Some(SkyArg::Text(t)), _, _) => lib::sky::from_text(t.clone(), "text given to Model.run", "sky (text)"),
        (None, Some(w), Some(at)) => lib::sky::from_weather(engine, model, w, at),
        (None, Some(_), None) => anyhow::bail!("weather= needs at='MONTH/DAY/HOUR', e.g. at='6/21/12'"),
        (None, None, _) => anyhow::bail!("give sky=SKY.rad (a file or Radiance text), or weather=FILE with at='M/D/H'"),
    }
}

/// Runs the moment (see `Model.run`'s docstring in model.rs).
pub fn run(py: Python<'_>, model: &crate::model::Model, a: RunArgs, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Moment> {
    let method = Method::parse(&a.method).ok_or_else(|| Error::new_err(format!("method '{}': expected mkillum, bsdf or auto", a.method)))?;
    let mut settings = Settings::new(a.quick)
        .ambient(a.ambient.0, a.ambient.1)
        .reflection(&a.reflection)
        .ok_or_else(|| Error::new_err(format!("reflection='{}': expected 'layer' or 'emitter'", a.reflection)))?;
    let progress = Progress::from_arg(progress)?;
    let failed: Mutex<Option<PyErr>> = Mutex::new(None);
    settings.mkillum_program = mkillum_program(py)?;
    let r = interruptible(py, || {
        let engine = cfsrad::engine::Engine::ensure()?;
        let mut m = model.get();
        let sky = moment_sky(engine, &m, &a)?;
        let specs: Vec<String> = a.variants.iter().map(|(w, f)| format!("{w}={}", f.display())).collect();
        let variants = lib::parse_variants(&m, &specs)?;
        let opts = Options { method, settings, variants };
        // Without out= the run's files go to a temporary directory removed at the end.
        let tmp = tempfile::tempdir()?;
        let dir = match &a.out {
            Some(o) => std::path::absolute(o)?,
            None => tmp.path().join("run"),
        };
        let (mo, results) = lib::output::moment_to(engine, &mut m, &sky, &opts, &dir, &|s: &str| progress.report(s, &failed))?;
        let grids = mo.grids.into_iter().map(|g| (g.name, g.sensors, g.lux)).collect();
        let views = mo.views.into_iter().map(|v| (v.name, v.picture)).collect();
        Ok(Ran { grids, views, results, out: a.out.as_ref().map(|_| dir) })
    });
    // A progress callable that raised: its exception, not the interrupt it caused.
    if let Some(e) = failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    to_moment(py, r?)
}

/// The mkillum program the scene build runs: the crate's own search first (CFSRAD_MKILLUM, a
/// binary beside the running program), else the `cfsrad-mkillum` script pip installed beside
/// this interpreter, else one on PATH. None: the build says it cannot find one.
pub(crate) fn mkillum_program(py: Python<'_>) -> PyResult<Option<PathBuf>> {
    if cfsrad::scene::find_mkillum().is_some() {
        return Ok(None);
    }
    let exe: Option<PathBuf> = py.import("sys")?.getattr("executable")?.extract().ok();
    let name = if cfg!(windows) { "cfsrad-mkillum.exe" } else { "cfsrad-mkillum" };
    if let Some(p) = exe.as_deref().and_then(|e| e.parent()).map(|d| d.join(name)).filter(|p| p.is_file()) {
        return Ok(Some(p));
    }
    let found: Option<String> = py.import("shutil")?.call_method1("which", (name,))?.extract()?;
    Ok(found.map(PathBuf::from))
}

fn to_moment(py: Python<'_>, r: Ran) -> PyResult<Moment> {
    let bad = |e: numpy::ndarray::ShapeError| Error::new_err(e.to_string());
    let (illuminance, sensors) = (PyDict::new(py), PyDict::new(py));
    for (name, s, lux) in r.grids {
        let n = s.len();
        illuminance.set_item(&name, Array1::from_vec(lux).into_pyarray(py))?;
        sensors.set_item(&name, Array2::from_shape_vec((n, 6), s.into_iter().flatten().collect()).map_err(bad)?.into_pyarray(py))?;
    }
    let pictures = PyDict::new(py);
    for (name, p) in &r.views {
        let data: Vec<f32> = p.data.iter().flatten().copied().collect();
        pictures.set_item(name, Array3::from_shape_vec((p.height, p.width, 3), data).map_err(bad)?.into_pyarray(py))?;
    }
    let [hdr, png, lum, csv] = [PyDict::new(py), PyDict::new(py), PyDict::new(py), PyDict::new(py)];
    if let Some(dir) = &r.out {
        let path = |f: &str| dir.join(f).display().to_string();
        for (name, _) in &r.views {
            hdr.set_item(name, path(&format!("{name}.hdr")))?;
            png.set_item(name, path(&format!("{name}.png")))?;
            lum.set_item(name, path(&format!("{name}_luminance.png")))?;
        }
        for k in illuminance.keys() {
            let name: String = k.extract()?;
            csv.set_item(&name, path(&format!("{name}.csv")))?;
        }
    }
    let method = r.results["method"].as_str().unwrap_or("").to_string();
    let warnings = r.results["warnings"].as_array().into_iter().flatten().filter_map(|w| w.as_str().map(str::to_string)).collect();
    Ok(Moment {
        illuminance: illuminance.unbind(),
        sensors: sensors.unbind(),
        pictures: pictures.unbind(),
        hdr: hdr.unbind(),
        png: png.unbind(),
        luminance_png: lum.unbind(),
        csv: csv.unbind(),
        results: json_to_py(py, &r.results)?,
        out: r.out.as_deref().map(Path::display).map(|d| d.to_string()),
        method,
        warnings,
    })
}
