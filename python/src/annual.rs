//! `Model.annual`: a year in a model, computed by the code `cfsrad annual --model M
//! --weather W` runs (`cfsrad::annual::run`); its hourly illuminance comes back as numpy
//! arrays read from the output contract (`<method>/<grid>.csv`, docs/annual.md).

use crate::Error;
use crate::call::{interruptible, json_to_py};
use crate::run::Progress;
use cfsrad::annual::{self as lib, METHODS};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A year's results: `Model.annual(...)` returns it.
///
/// hourly(method, grid) is a numpy array of shape (hours, sensors) in lux: row h is the
/// weather file's hour h (`hours[h]` gives its month, day, hour label), column s the grid's
/// sensor s (`sensors(grid)[s]`). The values are those of `<method>/<grid>.csv`, the
/// command line's files (0.1 lux print precision). `metrics` is annual.json's "methods"
/// (per method: DA_mean, sDA, UDI_mean, ASE, ..., and the same per grid under "grids");
/// `results` all of annual.json; `report` the path of report.html (with `out=`).
#[pyclass(module = "cfsrad", frozen)]
pub struct Annual {
    /// The methods, in annual.json's order: "cfsrad", "three-phase", "five-phase".
    #[pyo3(get)]
    methods: Vec<String>,
    /// The grids' names, in the model's order.
    #[pyo3(get)]
    grids: Vec<String>,
    /// annual.json's "methods": method -> its metrics (and per grid under "grids").
    #[pyo3(get)]
    metrics: Py<PyAny>,
    /// What annual.json holds (site, weather, hours, windows, methods, check_hours, times).
    #[pyo3(get)]
    results: Py<PyAny>,
    /// The path of report.html, or None when nothing was kept (no `out=`).
    #[pyo3(get)]
    report: Option<String>,
    /// The output directory (absolute), or None when nothing was kept.
    #[pyo3(get)]
    out: Option<String>,
    read: Read,
}

/// What the worker reads back from the output directory: plain data.
struct Read {
    /// (month, day, hour label) per hour, the weather file's order.
    hours: Vec<[u32; 3]>,
    /// (method, grid) -> hours × sensors, row-major.
    hourly: BTreeMap<(String, String), Vec<f64>>,
    sensors: BTreeMap<String, Vec<[f64; 6]>>,
    grids: Vec<String>,
    results: serde_json::Value,
    out: Option<PathBuf>,
}

#[pymethods]
impl Annual {
    /// The hourly illuminance of a method at a grid: numpy (hours, sensors), float64, lux.
    fn hourly<'py>(&self, py: Python<'py>, method: &str, grid: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if !METHODS.contains(&method) {
            return Err(Error::new_err(format!("method '{method}': expected one of {}", METHODS.join(", "))));
        }
        let v = self.read.hourly.get(&(method.to_string(), grid.to_string())).ok_or_else(|| self.no_grid(grid))?;
        let ns = self.read.sensors[grid].len();
        let a = Array2::from_shape_vec((self.read.hours.len(), ns), v.clone()).map_err(|e| Error::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// A grid's sensors as the year used them (`sensors/<grid>.pts`): numpy (sensors, 6).
    fn sensors<'py>(&self, py: Python<'py>, grid: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = self.read.sensors.get(grid).ok_or_else(|| self.no_grid(grid))?;
        let flat: Vec<f64> = s.iter().flatten().copied().collect();
        Ok(Array2::from_shape_vec((s.len(), 6), flat).map_err(|e| Error::new_err(e.to_string()))?.into_pyarray(py))
    }

    /// The hours: numpy (hours, 3) of month, day and the file's hour label (1..24).
    #[getter]
    fn hours<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        let flat: Vec<u32> = self.read.hours.iter().flatten().copied().collect();
        Ok(Array2::from_shape_vec((self.read.hours.len(), 3), flat).map_err(|e| Error::new_err(e.to_string()))?.into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "<cfsrad.Annual {} hours, grids [{}], methods [{}]{}>",
            self.read.hours.len(),
            self.grids.join(", "),
            self.methods.join(", "),
            self.out.as_ref().map(|o| format!(", files in {o}")).unwrap_or_default()
        )
    }
}

impl Annual {
    fn no_grid(&self, grid: &str) -> PyErr {
        Error::new_err(format!("no grid '{grid}' (grids: {})", self.grids.join(", ")))
    }
}

/// The arguments of `Model.annual`, as the command line's.
pub struct AnnualArgs {
    pub weather: PathBuf,
    pub quick: bool,
    pub out: Option<PathBuf>,
    pub variants: Vec<(String, Vec<PathBuf>)>,
    pub settings: cfsrad::cli::annual::Overrides,
}

/// Runs the year (see `Model.annual`'s docstring in model.rs).
pub fn annual(py: Python<'_>, model: &Path, a: AnnualArgs, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Annual> {
    let progress = Progress::from_arg(progress)?;
    let failed: Mutex<Option<PyErr>> = Mutex::new(None);
    let _mkillum = MkillumEnv::set(py)?;
    let r = interruptible(py, || {
        let report = |s: &str| progress.report(s, &failed);
        let weather = lib::weather::fetch::resolve(&a.weather)?;
        report("reading the weather");
        let w = lib::weather::read(&weather)?;
        cfsrad::interrupt::check()?;
        // The year is written into a temporary directory beside `out` (or anywhere without
        // out=) and renamed at the end, so that a failure or Ctrl-C leaves nothing.
        let (tmp, out) = staging(a.out.as_deref())?;
        let opts = lib::Options {
            weather,
            model: Some(model.to_path_buf()),
            xml: None,
            variants: a.variants.clone(),
            quick: a.quick,
            out: tmp.path().to_path_buf(),
            bench: false,
            settings: Some(a.settings.settings(a.quick)),
        };
        report(&format!("the year: {} hours, methods {} (cfsrad annual)", w.hours.len(), METHODS.join(", ")));
        let results = lib::run(&opts)?;
        cfsrad::interrupt::check()?;
        report("reading the results");
        let mut read = read_out(tmp.path(), results)?;
        cfsrad::interrupt::check()?;
        if let Some(o) = &out {
            cfsrad::run::output::replace_dir(tmp.keep(), o)?;
            read.out = Some(o.clone());
        }
        Ok(read)
    });
    if let Some(e) = failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let read = r?;
    let results = json_to_py(py, &read.results)?;
    let metrics = json_to_py(py, &read.results["methods"])?;
    let dir = read.out.as_ref().map(|o| o.display().to_string());
    Ok(Annual {
        methods: METHODS.iter().map(|m| m.to_string()).collect(),
        grids: read.grids.clone(),
        metrics,
        results,
        report: read.out.as_ref().map(|o| o.join("report.html").display().to_string()),
        out: dir,
        read,
    })
}

/// The staging directory (`.OUT.tmp-*` beside `out`, else a temporary one) and `out` made absolute.
fn staging(out: Option<&Path>) -> anyhow::Result<(tempfile::TempDir, Option<PathBuf>)> {
    use anyhow::Context;
    let Some(o) = out else { return Ok((tempfile::tempdir()?, None)) };
    let o = std::path::absolute(o).with_context(|| format!("output directory {}", o.display()))?;
    let parent = o.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    std::fs::create_dir_all(&parent).with_context(|| format!("cannot create {}", parent.display()))?;
    let stem = o.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let tmp = tempfile::Builder::new().prefix(&format!(".{stem}.tmp-")).tempdir_in(&parent).with_context(|| format!("cannot create a directory in {}", parent.display()))?;
    Ok((tmp, Some(o)))
}

/// Reads the year back from the output contract: every method's `<method>/<grid>.csv` and
/// `sensors/<grid>.pts`.
fn read_out(dir: &Path, results: serde_json::Value) -> anyhow::Result<Read> {
    let grids: Vec<String> = results["grids"].as_array().into_iter().flatten().filter_map(|g| g["name"].as_str().map(str::to_string)).collect();
    let mut read = Read { hours: Vec::new(), hourly: BTreeMap::new(), sensors: BTreeMap::new(), grids: grids.clone(), results, out: None };
    for g in &grids {
        let pts = dir.join("sensors").join(format!("{g}.pts"));
        let text = std::fs::read_to_string(&pts).map_err(|e| anyhow::anyhow!("{}: {e}", pts.display()))?;
        let s = text.lines().filter(|l| !l.trim().is_empty()).map(|l| parse_row::<6>(l, &pts)).collect::<anyhow::Result<Vec<_>>>()?;
        read.sensors.insert(g.clone(), s);
        for m in METHODS {
            let (hours, v) = read_csv(&dir.join(m).join(format!("{g}.csv")), read.sensors[g].len())?;
            read.hours = hours;
            read.hourly.insert((m.to_string(), g.clone()), v);
        }
    }
    Ok(read)
}

fn parse_row<const N: usize>(line: &str, path: &Path) -> anyhow::Result<[f64; N]> {
    let v: Vec<f64> = line.split_whitespace().map(str::parse).collect::<Result<_, _>>().map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    v.try_into().map_err(|_| anyhow::anyhow!("{}: expected {N} numbers a line", path.display()))
}

/// `month,day,hour,s0,s1,...` a line after the header: the hours and the values (hours × sensors).
fn read_csv(path: &Path, sensors: usize) -> anyhow::Result<(Vec<[u32; 3]>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let (mut hours, mut v) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate().skip(1) {
        let bad = || anyhow::anyhow!("{}:{}: expected month,day,hour and {sensors} values", path.display(), i + 1);
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 3 + sensors {
            return Err(bad());
        }
        let hms = [f[0], f[1], f[2]].map(|x| x.parse::<u32>());
        let [Ok(mo), Ok(d), Ok(h)] = hms else { return Err(bad()) };
        hours.push([mo, d, h]);
        for x in &f[3..] {
            v.push(x.parse::<f64>().map_err(|_| bad())?);
        }
    }
    Ok((hours, v))
}

/// The check hours' truth runs our mkillum found by `scene::find_mkillum` (CFSRAD_MKILLUM,
/// a binary beside the program); a pip install has none, so CFSRAD_MKILLUM names the
/// package's `cfsrad-mkillum` script for the duration of the call (set by Python's
/// os.environ, before the worker thread starts and after it ends), then is restored.
struct MkillumEnv<'py>(Option<Bound<'py, PyAny>>);

impl<'py> MkillumEnv<'py> {
    fn set(py: Python<'py>) -> PyResult<MkillumEnv<'py>> {
        let Some(p) = crate::run::mkillum_program(py)? else { return Ok(MkillumEnv(None)) };
        let env = py.import("os")?.getattr("environ")?;
        env.set_item("CFSRAD_MKILLUM", p.display().to_string())?;
        Ok(MkillumEnv(Some(env)))
    }
}

impl Drop for MkillumEnv<'_> {
    fn drop(&mut self) {
        if let Some(env) = &self.0 {
            let _ = env.del_item("CFSRAD_MKILLUM");
        }
    }
}

/// `Model.annual`'s keyword settings, as the command line's options.
pub fn overrides(settings: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<cfsrad::cli::annual::Overrides> {
    let mut o = cfsrad::cli::annual::Overrides::default();
    for (k, v) in settings.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        let bad = |_| Error::new_err(format!("{key}={v}: expected a whole number ≥ 0"));
        match key.as_str() {
            "sunny_checks" => o.sunny_checks = Some(v.extract().map_err(bad)?),
            "overcast_checks" => o.overcast_checks = Some(v.extract().map_err(bad)?),
            "ab" => o.ab = Some(v.extract().map_err(bad)?),
            "v_ab" => o.v_ab = Some(v.extract().map_err(bad)?),
            "ad" => o.ad = Some(v.extract().map_err(bad)?),
            "truth_ab" => o.truth_ab = Some(v.extract().map_err(bad)?),
            "sensor_block" => o.sensor_block = Some(v.extract().map_err(bad)?),
            _ => return Err(Error::new_err(format!("{key}: not a setting of Model.annual (sunny_checks, overcast_checks, ab, v_ab, ad, truth_ab, sensor_block)"))),
        }
    }
    Ok(o)
}
