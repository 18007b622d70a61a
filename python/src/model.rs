//! `cfsrad.Model`: the building a user brings (`cfsrad.toml` or a honeybee folder), as the
//! library reads and checks it (`cfsrad::model`).

use crate::call::{interruptible, to_py};
use cfsrad::model;
use numpy::{IntoPyArray, PyArray2, ndarray::Array2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Mutex;

/// A model: your Radiance files (materials, geometry), windows (plain glazing, or a CFS with
/// its BSDF file), sensor grids, views and site.
///
/// Load one with `Model.load("cfsrad.toml")` (or a directory holding a cfsrad.toml or a
/// honeybee-radiance folder.cfg; schema: docs/model.md). `check()` builds the octree and
/// checks everything the engine can see: undefined modifiers (with file and line), each
/// window's room side, sensors outside the model or inside solids, windows no sensor can
/// see. `run(sky=...)` computes one moment (as `cfsrad run --model`): lux at every grid and
/// a picture per view, as numpy arrays in a `cfsrad.Moment`.
///
///     m = cfsrad.Model.load("office/cfsrad.toml")
///     m.check()["warnings"]
///     r = m.run(sky="noon.rad", quick=True, progress=True)
///     r.illuminance["workplane"].mean(), r.pictures["inside"].shape
#[pyclass(module = "cfsrad", frozen)]
pub struct Model {
    pub model: Mutex<model::Model>,
}

impl Model {
    pub fn get(&self) -> std::sync::MutexGuard<'_, model::Model> {
        self.model.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[pymethods]
impl Model {
    /// Reads a model: a cfsrad.toml (any .toml), or a directory with a cfsrad.toml or a
    /// honeybee-radiance folder.cfg. Raises cfsrad.Error as `file:line: what`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Model> {
        let m = interruptible(py, || Ok(model::Model::load(&path)?))?;
        Ok(Model { model: Mutex::new(m) })
    }

    /// Runs the checks that need the engine and returns their report as a dict: windows
    /// (name, polygons, area, room_normal, orientation, bsdf), grids (name, sensors, outside,
    /// in_solid), bounds, warnings. Sets each window's room side (used by later runs).
    fn check(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let report = interruptible(py, || {
            let engine = cfsrad::engine::Engine::ensure()?;
            let dir = tempfile::tempdir()?;
            let mut m = self.get();
            Ok(model::check::run(&mut m, engine, dir.path())?)
        })?;
        to_py(py, &report)
    }

    /// Computes one moment, as `cfsrad run --model M` does, and returns a `cfsrad.Moment`:
    /// the illuminance at every grid (`.illuminance[grid]`, numpy (sensors,), lux) and a
    /// picture per view (`.pictures[view]`, numpy (height, width, 3) radiance).
    ///
    /// sky: a Radiance sky file in the model's axes (sky function, sun, sky and ground
    /// glows, e.g. gensky's output and the usual glows), or that text itself (a string
    /// holding a newline). Or weather= (EPW, WEA, TMY3 CSV) with at="MONTH/DAY/HOUR" (the
    /// file's hour label, 1..24): gendaylit on that hour at the model's site.
    /// method: "mkillum" (our mkillum makes each CFS window a light source, the default),
    /// "bsdf" (upstream's BSDF material on the window) or "auto" (mkillum today).
    /// out: a directory for the run's files (`<grid>.csv`, `<view>.hdr`, `<view>.png`,
    /// `<view>_luminance.png`, `results.json`, `work/`), written whole at the end or not at
    /// all, as `cfsrad run --out`; None (the default) keeps no file.
    /// quick: small pictures and few samples (`cfsrad run --quick`). Every run is `-u-`, so
    /// the same call gives the same numbers, and the numbers of the command line.
    /// variants: {window: "other.xml"} gives CFS windows other BSDF files for this run.
    /// progress: True prints each step to sys.stderr (a line per step, with the elapsed
    /// time); a callable gets each step's message (a str) as it starts; an exception it
    /// raises stops the run and is raised from run().
    /// reflection: "layer" (default) or "emitter", as `cfsrad run --reflection`: how a CFS
    /// window reflects the room's light when its file has a `Reflection Back` block.
    /// settings: ab=, ad= as `cfsrad run --ab --ad` (the grids' rtrace and the pictures'
    /// rpict; None of them: the defaults, or --quick's).
    ///
    /// The model is checked first (undefined modifiers located to file:line, each window's
    /// room side found); every failure raises cfsrad.Error with the command line's message.
    /// Ctrl-C stops the engine's programs and raises KeyboardInterrupt; nothing partial is
    /// left in `out` (an earlier run's directory there is kept).
    #[pyo3(signature = (sky=None, weather=None, at=None, method="mkillum", out=None, quick=false, variants=None, progress=None, reflection="layer", **settings))]
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        py: Python<'_>,
        sky: Option<&Bound<'_, PyAny>>,
        weather: Option<PathBuf>,
        at: Option<String>,
        method: &str,
        out: Option<PathBuf>,
        quick: bool,
        variants: Option<&Bound<'_, PyDict>>,
        progress: Option<&Bound<'_, PyAny>>,
        reflection: &str,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<crate::run::Moment> {
        let mut vs = Vec::new();
        for (k, v) in variants.into_iter().flat_map(|d| d.iter()) {
            vs.push((k.extract::<String>()?, v.extract::<PathBuf>()?));
        }
        let a = crate::run::RunArgs { sky: crate::run::sky_arg(sky)?, weather, at, method: method.to_string(), out, quick, variants: vs, ambient: crate::run::ambient(settings)?, reflection: reflection.to_string() };
        crate::run::run(py, self, a, progress)
    }

    /// Computes a year, as `cfsrad annual --model M --weather W` does, and returns a
    /// `cfsrad.Annual`: `.hourly(method, grid)` (numpy (hours, sensors), lux) for each of
    /// `.methods` ("cfsrad", "three-phase", "five-phase") and `.grids`, `.metrics` (annual.json's
    /// DA, sDA, UDI, ASE per method and grid), `.report` (report.html, with `out=`).
    ///
    /// weather: an EPW, WEA or TMY3 CSV file, or "tmy3" / "tmy3:ID" (a real year fetched as
    /// `cfsrad annual --weather tmy3:ID` does). quick: fewer sensors, a coarser sky, fewer
    /// check hours (`--quick`). out: a directory for the command line's files
    /// (`<method>/<grid>.csv`, annual.json, report.html, ...), written whole at the end or not
    /// at all (unlike the command line, a failed run leaves no `work/` either); None (the
    /// default) keeps no file. variants: {window: "b.xml"} or {window: ["a.xml", "b.xml"]}
    /// as `--variant WINDOW=a.xml,b.xml` (the first replaces the window's CFS, the others are
    /// variants under `out/variants/`). progress: as for run(). settings: the command line's
    /// options as keywords: sunny_checks, overcast_checks (check hours against the
    /// ray-traced truth; 0 for none), ab, v_ab, ad, truth_ab, sensor_block.
    ///
    /// The model needs a CFS window and units; every failure raises cfsrad.Error with the
    /// command line's message (a bad weather file: `file:line: what`). Ctrl-C stops the
    /// engine's programs and raises KeyboardInterrupt, leaving nothing in `out`.
    #[pyo3(signature = (weather, quick=false, out=None, variants=None, progress=None, **settings))]
    // The Python signature's keyword arguments, one parameter each (as `run`).
    #[allow(clippy::too_many_arguments)]
    fn annual(
        &self,
        py: Python<'_>,
        weather: PathBuf,
        quick: bool,
        out: Option<PathBuf>,
        variants: Option<&Bound<'_, PyDict>>,
        progress: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<crate::annual::Annual> {
        let mut vs = Vec::new();
        for (k, v) in variants.into_iter().flat_map(|d| d.iter()) {
            let files: Vec<PathBuf> = match v.extract::<PathBuf>() {
                Ok(f) => vec![f],
                Err(_) => v.extract().map_err(|_| crate::Error::new_err("variants: expected {window: path or [paths]}"))?,
            };
            vs.push((k.extract::<String>()?, files));
        }
        let a = crate::annual::AnnualArgs { weather, quick, out, variants: vs, settings: crate::annual::overrides(settings)? };
        let path = self.get().path.clone();
        crate::annual::annual(py, &path, a, progress)
    }

    /// The model's name ([model] name).
    #[getter]
    fn name(&self) -> String {
        self.get().name.clone()
    }

    /// The file the model was read from.
    #[getter]
    fn path(&self) -> String {
        self.get().path.display().to_string()
    }

    /// "m" or "ft"; None when the model does not say.
    #[getter]
    fn units(&self) -> Option<&'static str> {
        let m = self.get();
        m.units_given.then(|| m.units.as_str())
    }

    /// The windows, as dicts: name, files, bsdf (None: plain glazing), up, area, room_normal.
    #[getter]
    fn windows(&self, py: Python<'_>) -> PyResult<Vec<Py<PyAny>>> {
        let m = self.get();
        m.windows
            .iter()
            .map(|w| {
                let d = PyDict::new(py);
                d.set_item("name", &w.name)?;
                d.set_item("files", w.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>())?;
                d.set_item("bsdf", w.bsdf.as_ref().map(|f| f.display().to_string()))?;
                d.set_item("up", &w.up)?;
                d.set_item("area", w.area())?;
                d.set_item("room_normal", w.room_normal)?;
                Ok(d.into_any().unbind())
            })
            .collect()
    }

    /// The grids' names, in order.
    #[getter]
    fn grids(&self) -> Vec<String> {
        self.get().grids.iter().map(|g| g.name.clone()).collect()
    }

    /// The views' names, in order.
    #[getter]
    fn views(&self) -> Vec<String> {
        self.get().views.iter().map(|v| v.name.clone()).collect()
    }

    /// A grid's sensors, shape (n, 6): x y z dx dy dz in model units.
    fn sensors<'py>(&self, py: Python<'py>, grid: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = self.get();
        let g = m.grid(grid).ok_or_else(|| {
            let names: Vec<&str> = m.grids.iter().map(|g| g.name.as_str()).collect();
            crate::Error::new_err(format!("{}: no grid '{grid}' (grids: {})", m.path.display(), names.join(", ")))
        })?;
        let v: Vec<f64> = g.sensors.iter().flatten().copied().collect();
        Ok(Array2::from_shape_vec((g.sensors.len(), 6), v).map_err(|e| crate::Error::new_err(e.to_string()))?.into_pyarray(py))
    }

    /// The site: latitude, longitude (east +), timezone (hours east of UTC), elevation,
    /// rotation (degrees CCW from +Y to north); None where the model does not say.
    #[getter]
    fn site(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.get().site)
    }

    /// What loading found worth saying but not fatal.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.get().warnings.clone()
    }

    fn __repr__(&self) -> String {
        let m = self.get();
        format!("<cfsrad.Model '{}' from {}: {} window(s), {} grid(s), {} view(s)>", m.name, m.path.display(), m.windows.len(), m.grids.len(), m.views.len())
    }
}
