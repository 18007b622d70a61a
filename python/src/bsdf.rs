//! `cfsrad.convert`, `cfsrad.Bsdf`, `cfsrad.Basis`: the library's BSDF files and bases as
//! Python objects, matrices as numpy arrays (rows = outgoing patches, columns = incident).

use crate::Error;
use crate::call::{interruptible, to_py, value_enum};
use cfsrad::bsdf::{self, AnyBsdf, BsdfFile, Direction, Wavelength};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, ndarray::Array2};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// A BSDF file: a matrix file (any of its blocks as a numpy array) or a tensor tree.
///
/// Made by `cfsrad.convert(...)` or `Bsdf.load(path)`. Matrices follow conventions.md §4:
/// `matrix()[o, i]` is the BTDF (1/sr) for light propagating along incident patch `i` of
/// `basis_in` and leaving along outgoing patch `o` of `basis_out`, both in the BSDF frame
/// (z = window normal into the room, x = up × z).
#[pyclass(module = "cfsrad", frozen)]
pub struct Bsdf {
    pub any: AnyBsdf,
    pub notes: Vec<String>,
    /// What `check()` calls the file (its path when it was loaded).
    pub name: String,
    report: Option<serde_json::Value>,
}

/// An angle basis: its patches' centre directions and projected solid angles.
#[pyclass(module = "cfsrad", frozen)]
pub struct Basis {
    pub basis: Arc<cfsrad::basis::Basis>,
}

/// Converts IEA 21 goniophotometer files (one per incidence) into a BSDF matrix, as
/// `cfsrad convert` / `btdf2radiance` does.
///
/// paths: the files; basis: "epfl" (145 EPFL/Tregenza columns × 1297 EPFL/5deg rows, the
/// paper's), "tregenza" (145 × 145) or "klems-full" (LBNL/Klems Full both ways);
/// clamp_negative: replace negative BTDF values by 0; material: the XML's material name.
/// The conversion report (per-incidence transmittance in and out) is `Bsdf.report`.
#[pyfunction]
#[pyo3(signature = (paths, basis="epfl", clamp_negative=false, material=None))]
pub fn convert(py: Python<'_>, paths: Vec<PathBuf>, basis: &str, clamp_negative: bool, material: Option<String>) -> PyResult<Bsdf> {
    let basis = value_enum::<cfsrad::iea21::OutputBasis>(basis, "basis")?;
    let opts = cfsrad::iea21::ConvertOptions { basis, clamp_negative, material };
    if paths.is_empty() {
        return Err(Error::new_err("no input: give IEA 21 files"));
    }
    let (file, report) = interruptible(py, || Ok(cfsrad::iea21::convert_files(&paths, &opts)?))?;
    let report = serde_json::to_value(&report).ok();
    Ok(Bsdf { any: AnyBsdf::Matrix(file), notes: Vec::new(), name: "(converted)".into(), report })
}

fn block_of(s: &str) -> PyResult<Direction> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "tf" | "transmission front" => Direction::TransmissionFront,
        "tb" | "transmission back" => Direction::TransmissionBack,
        "rf" | "reflection front" => Direction::ReflectionFront,
        "rb" | "reflection back" => Direction::ReflectionBack,
        _ => return Err(Error::new_err(format!("block '{s}': expected tf, tb, rf or rb"))),
    })
}

fn wavelength_of(s: &str) -> PyResult<Wavelength> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "visible" | "y" => Wavelength::Visible,
        "cie-x" | "x" => Wavelength::CieX,
        "cie-z" | "z" => Wavelength::CieZ,
        _ => return Err(Error::new_err(format!("wavelength '{s}': expected visible, cie-x or cie-z"))),
    })
}

impl Bsdf {
    pub fn file(&self) -> PyResult<&BsdfFile> {
        match &self.any {
            AnyBsdf::Matrix(f) => Ok(f),
            AnyBsdf::Tree(_) => Err(Error::new_err(format!(
                "{}: a tensor tree has no matrix: rebin it first (bsdf.rebin(\"kf\"))",
                self.name
            ))),
        }
    }

    pub fn component(&self, block: &str, wavelength: &str) -> PyResult<&bsdf::Component> {
        let (d, w) = (block_of(block)?, wavelength_of(wavelength)?);
        self.file()?
            .component(d, w)
            .ok_or_else(|| Error::new_err(format!("{}: no '{}' block for {}", self.name, d.as_str(), w.as_str())))
    }

    /// The transmission front block, else the first one: what basis_in/basis_out describe.
    fn main_matrix(&self) -> PyResult<&bsdf::Matrix> {
        let f = self.file()?;
        f.component(Direction::TransmissionFront, Wavelength::Visible)
            .or(f.components.first())
            .map(|c| &c.matrix)
            .ok_or_else(|| Error::new_err(format!("{}: no matrix block", self.name)))
    }
}

#[pymethods]
impl Bsdf {
    /// Reads a BSDF XML file (a matrix file, or a tensor tree), as `cfsrad check` reads it.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Bsdf> {
        let (any, notes) = interruptible(py, || {
            use anyhow::Context;
            bsdf::read_any(&path).with_context(|| format!("cannot load BSDF {}", path.display()))
        })?;
        Ok(Bsdf { any, notes, name: path.display().to_string(), report: None })
    }

    /// A transmission-front BSDF from a numpy array of shape (outgoing patches, incident
    /// patches) in 1/sr, the orientation matrix() returns. basis_in, basis_out: basis names
    /// (kf, kh, kq, tregenza, 5deg, or a full name); basis_out defaults to basis_in.
    #[staticmethod]
    #[pyo3(signature = (matrix, basis_in, basis_out=None, name="matrix"))]
    fn from_matrix(matrix: PyReadonlyArray2<'_, f64>, basis_in: &str, basis_out: Option<&str>, name: &str) -> PyResult<Bsdf> {
        let named = |s: &str| cfsrad::cli::rebin::basis_named(s).map_err(crate::call::to_err);
        let cols = named(basis_in)?;
        let rows = named(basis_out.unwrap_or(basis_in))?;
        let a = matrix.as_array();
        if a.shape() != [rows.len(), cols.len()] {
            return Err(Error::new_err(format!(
                "matrix of shape {:?}: expected ({}, {}) = ({} outgoing patches, {} incident patches)",
                a.shape(),
                rows.len(),
                cols.len(),
                rows.name(),
                cols.name()
            )));
        }
        let m = bsdf::Matrix { cols, rows, data: a.iter().copied().collect() };
        let c = bsdf::Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m };
        let material = bsdf::Material { name: name.into(), device_type: "Other".into(), ..Default::default() };
        Ok(Bsdf { any: AnyBsdf::Matrix(BsdfFile { material, components: vec![c] }), notes: Vec::new(), name: name.into(), report: None })
    }

    /// Writes the matrix file (whole or not at all). legacy: the paper's form, EPFL bases
    /// named but not defined (stock Radiance cannot load such a file).
    #[pyo3(signature = (path, legacy=false))]
    fn save(&self, py: Python<'_>, path: PathBuf, legacy: bool) -> PyResult<()> {
        let f = self.file()?;
        interruptible(py, || Ok(bsdf::write_file(&path, f, &bsdf::WriteOptions { legacy })?))
    }

    /// One block as a numpy array of shape (outgoing patches, incident patches): element
    /// [o, i] is f(o, i) in 1/sr. block: "tf" (transmission front, the default), "tb", "rf",
    /// "rb"; wavelength: "visible", "cie-x" or "cie-z".
    #[pyo3(signature = (block="tf", wavelength="visible"))]
    fn matrix<'py>(&self, py: Python<'py>, block: &str, wavelength: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = &self.component(block, wavelength)?.matrix;
        let a = Array2::from_shape_vec((m.nout(), m.ninc()), m.data.clone()).map_err(|e| Error::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// The incident (column) basis of the transmission front block.
    #[getter]
    fn basis_in(&self) -> PyResult<Basis> {
        Ok(Basis { basis: self.main_matrix()?.cols.clone() })
    }

    /// The outgoing (row) basis of the transmission front block.
    #[getter]
    fn basis_out(&self) -> PyResult<Basis> {
        Ok(Basis { basis: self.main_matrix()?.rows.clone() })
    }

    /// The blocks present, as (block, wavelength) pairs such as ("tf", "visible").
    #[getter]
    fn blocks(&self) -> PyResult<Vec<(String, String)>> {
        let short = |d: Direction| match d {
            Direction::TransmissionFront => "tf",
            Direction::TransmissionBack => "tb",
            Direction::ReflectionFront => "rf",
            Direction::ReflectionBack => "rb",
        };
        Ok(self.file()?.components.iter().map(|c| (short(c.direction).into(), c.wavelength.as_str().to_ascii_lowercase())).collect())
    }

    /// The XML's Material fields (name, manufacturer, device_type, thickness_m, width_m, height_m).
    #[getter]
    fn material(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let c = cfsrad::cli::check::analyse(self.any.clone(), Vec::new(), 1e-3, false);
        let j = cfsrad::cli::check::to_json(&self.name, &c);
        crate::call::json_to_py(py, &j["material"])
    }

    /// What the conversion did (per incidence τ in and out, derived incidences), for a Bsdf
    /// made by convert(); None otherwise. The dict `btdf2radiance --report` writes.
    #[getter]
    fn report(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        match &self.report {
            Some(r) => crate::call::json_to_py(py, r),
            None => Ok(py.None()),
        }
    }

    /// Notes the reader made on blocks it left out (Solar, NIR, ...).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// The report of `cfsrad check FILE --json`, as a dict: per block the hemispherical
    /// transmittance per incidence, energy conservation, negative values, symmetry; front/back
    /// reciprocity; tensor-tree figures. tolerance: τ > 1 + tolerance is an energy violation.
    #[pyo3(signature = (tolerance=1e-3, clamp_negative=false))]
    fn check(&self, py: Python<'_>, tolerance: f64, clamp_negative: bool) -> PyResult<Py<PyAny>> {
        let j = interruptible(py, || {
            let c = cfsrad::cli::check::analyse(self.any.clone(), self.notes.clone(), tolerance, clamp_negative);
            Ok(cfsrad::cli::check::to_json(&self.name, &c))
        })?;
        crate::call::json_to_py(py, &j)
    }

    /// This BSDF in other bases, as `cfsrad rebin` makes it (flux-conserving; a tensor tree is
    /// integrated over the patches). basis: kf, kh, kq (LBNL/Klems Full, Half, Quarter),
    /// tregenza, 5deg, or a full name; rows: the transmission rows' basis (default: basis).
    #[pyo3(signature = (basis, rows=None))]
    fn rebin(&self, py: Python<'_>, basis: &str, rows: Option<&str>) -> PyResult<Bsdf> {
        let (f, notes) = interruptible(py, || {
            let cols = cfsrad::cli::rebin::basis_named(basis)?;
            let rows = match rows {
                Some(r) => cfsrad::cli::rebin::basis_named(r)?,
                None => cols.clone(),
            };
            cfsrad::cli::rebin::rebin_any(self.any.clone(), &cols, &rows, &self.name)
        })?;
        Ok(Bsdf { any: AnyBsdf::Matrix(f), notes, name: format!("{} (rebinned)", self.name), report: None })
    }

    /// Whether the file is a tensor tree (no matrix until rebinned).
    #[getter]
    fn is_tree(&self) -> bool {
        matches!(self.any, AnyBsdf::Tree(_))
    }

    fn __repr__(&self) -> String {
        match self.main_matrix() {
            Ok(m) => format!("<cfsrad.Bsdf {}: {} × {} ({} columns × {} rows)>", self.name, m.ninc(), m.nout(), m.cols.name(), m.rows.name()),
            Err(_) => format!("<cfsrad.Bsdf {}: tensor tree>", self.name),
        }
    }
}

#[pymethods]
impl Basis {
    /// A basis by name: kf, kh, kq, tregenza, 5deg, or a full name such as "LBNL/Klems Full".
    #[new]
    fn new(name: &str) -> PyResult<Basis> {
        cfsrad::cli::rebin::basis_named(name).map(|basis| Basis { basis }).map_err(crate::call::to_err)
    }

    #[getter]
    fn name(&self) -> String {
        self.basis.name().to_string()
    }

    /// Each patch's centre direction, shape (n, 3), unit vectors in the BSDF frame (z > 0).
    #[getter]
    fn directions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = (0..self.basis.len()).flat_map(|i| self.basis.centre(i)).collect();
        Ok(Array2::from_shape_vec((self.basis.len(), 3), v).map_err(|e| Error::new_err(e.to_string()))?.into_pyarray(py))
    }

    /// Each patch's centre as (theta, phi) in degrees, shape (n, 2).
    #[getter]
    fn angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = (0..self.basis.len()).flat_map(|i| <[f64; 2]>::from(self.basis.centre_angles(i))).collect();
        Ok(Array2::from_shape_vec((self.basis.len(), 2), v).map_err(|e| Error::new_err(e.to_string()))?.into_pyarray(py))
    }

    /// Each patch's projected solid angle (sr), shape (n,); they add up to π.
    #[getter]
    fn proj_solid_angle<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.basis.proj_solid_angles().into_pyarray(py)
    }

    /// The patch a direction (BSDF frame, z > 0) falls in, or None.
    fn patch_of(&self, direction: [f64; 3]) -> Option<usize> {
        self.basis.patch_of(direction)
    }

    fn __len__(&self) -> usize {
        self.basis.len()
    }

    fn __repr__(&self) -> String {
        format!("<cfsrad.Basis {} ({} patches)>", self.basis.name(), self.basis.len())
    }

    /// The definition as (theta limit, patches in the band) pairs, for Python-side plotting.
    #[getter]
    fn definition(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.basis.definition())
    }
}
