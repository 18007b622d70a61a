//! Matrix BSDFs: the LBNL WindowElement XML, analysis, rebinning.
//!
//! Layout and conventions: `shared/docs/conventions.md` §4–5. A [`Matrix`] holds
//! f(o, i) in sr⁻¹: column i = patch of the incident light's *propagation* direction,
//! row o = patch of the outgoing direction, both in the BSDF frame.
//!
//! - [`read_file`] / [`read_str`]: the XML reader (matrix files only; tensor trees are
//!   reported as unsupported).
//! - [`write_file`]: the writer; every non-Klems basis is defined inline unless
//!   [`WriteOptions::legacy`].
//! - [`analysis`]: hemispherical transmittance, energy conservation, negatives, reciprocity.
//! - [`rebin()`]: exact, flux-conserving change of bases.
//!
//! A Lambertian diffuser of transmittance 0.6 (f = τ/π everywhere) in the paper's bases,
//! written, read back, and rebinned to Klems Full: τ = 0.6 for every incidence throughout.
//!
//! ```
//! use cfsrad::basis::{self, EPFL_5DEG, EPFL_TREGENZA, KLEMS_FULL};
//! use cfsrad::bsdf::{self, BsdfFile, Component, Direction, Matrix, Wavelength};
//!
//! let (cols, rows) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG));
//! let mut m = Matrix::zeros(cols, rows);
//! for i in 0..m.ninc() {
//!     for o in 0..m.nout() {
//!         m.set(o, i, 0.6 / std::f64::consts::PI);
//!     }
//! }
//! let file = BsdfFile {
//!     components: vec![Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m }],
//!     ..Default::default()
//! };
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("lambert.xml");
//! bsdf::write_file(&path, &file, &Default::default())?;
//! let back = bsdf::read_file(&path)?;
//! let m = &back.components[0].matrix;
//! assert!((0..m.ninc()).all(|i| (m.hemispherical(i) - 0.6).abs() < 1e-6));
//! let k = basis::standard(KLEMS_FULL);
//! let mk = bsdf::rebin(m, k.clone(), k);
//! assert!((0..mk.ninc()).all(|i| (mk.hemispherical(i) - 0.6).abs() < 1e-6));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod analysis;
pub mod colour;
pub mod rebin;
pub mod ttree;
mod xml;

pub use rebin::rebin;
pub use xml::{WriteOptions, read_file, read_str, write_file, write_to};

use crate::basis::Basis;
use std::path::PathBuf;
use std::sync::Arc;

/// A BSDF file of either kind, with one-line notes on blocks that were left out (Solar, NIR,
/// colour trees, ...).
#[derive(Debug, Clone, PartialEq)]
pub enum AnyBsdf {
    Matrix(BsdfFile),
    Tree(ttree::TreeFile),
}

/// Reads a matrix or a tensor-tree file.
pub fn read_any(path: &std::path::Path) -> Result<(AnyBsdf, Vec<String>), Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let name = path.display().to_string();
    let Ok(text) = std::str::from_utf8(&bytes) else {
        return read_file(path).map(|f| (AnyBsdf::Matrix(f), Vec::new()));
    };
    if ttree::is_tree(text) {
        let t = ttree::read_str(text, &name)?;
        let notes = t.notes.clone();
        return Ok((AnyBsdf::Tree(t), notes));
    }
    let mut registry = crate::basis::Registry::global().clone();
    let f = read_str(text, &name, &mut registry)?;
    Ok((AnyBsdf::Matrix(f), skipped_wavelengths(text)))
}

/// Notes for the WavelengthData the matrix reader skips (it reads Visible, CIE-X, CIE-Z).
fn skipped_wavelengths(text: &str) -> Vec<String> {
    let mut notes: Vec<String> = Vec::new();
    for part in text.split("<Wavelength").skip(1) {
        if part.starts_with("Data") {
            continue;
        }
        let Some(v) = part.split_once('>').and_then(|(_, r)| r.split_once('<')).map(|(v, _)| v.trim().to_string()) else {
            continue;
        };
        if Wavelength::parse(&v).is_none() {
            let n = format!("'{v}' blocks ignored (not photopic: Visible drives luminance, CIE-X/CIE-Z colour)");
            if !notes.contains(&n) {
                notes.push(n);
            }
        }
    }
    notes
}

/// Errors of the BSDF reader and writer. Parse errors carry the file, line and column.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    // Kept small (a box, `Box<str>`s): the errors that carry a `bsdf::Error` (mkillum's) stay
    // under clippy's `result_large_err` bound.
    #[error("{0}")]
    Parse(Box<ParseError>),
    #[error("{file}: {what}")]
    Unsupported { file: String, what: Box<str> },
    #[error("{file}: {what}")]
    Invalid { file: String, what: Box<str> },
}

/// Where in a file it could not be read, and what was expected there.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}:{col}: {what}")]
pub struct ParseError {
    pub file: String,
    pub line: usize,
    pub col: usize,
    pub what: String,
}

impl Error {
    pub(crate) fn parse(file: impl Into<String>, line: usize, col: usize, what: impl Into<String>) -> Error {
        Error::Parse(Box::new(ParseError { file: file.into(), line, col, what: what.into() }))
    }
    pub(crate) fn invalid(file: impl Into<String>, what: impl Into<Box<str>>) -> Error {
        Error::Invalid { file: file.into(), what: what.into() }
    }
    pub(crate) fn unsupported(file: impl Into<String>, what: impl Into<Box<str>>) -> Error {
        Error::Unsupported { file: file.into(), what: what.into() }
    }
}

/// f(o, i) for every outgoing patch o (rows) and incident patch i (columns).
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    pub cols: Arc<Basis>,
    pub rows: Arc<Basis>,
    /// Row-major: `data[o * ninc + i]`.
    pub data: Vec<f64>,
}

impl Matrix {
    pub fn zeros(cols: Arc<Basis>, rows: Arc<Basis>) -> Matrix {
        let n = cols.len() * rows.len();
        Matrix { cols, rows, data: vec![0.0; n] }
    }
    /// Number of incident patches (columns).
    pub fn ninc(&self) -> usize {
        self.cols.len()
    }
    /// Number of outgoing patches (rows).
    pub fn nout(&self) -> usize {
        self.rows.len()
    }
    pub fn get(&self, o: usize, i: usize) -> f64 {
        self.data[o * self.ninc() + i]
    }
    pub fn set(&mut self, o: usize, i: usize, v: f64) {
        let n = self.ninc();
        self.data[o * n + i] = v;
    }
    /// Hemispherical transmittance (or reflectance) of column i: Σ_o f(o, i) Ω_proj(o).
    pub fn hemispherical(&self, i: usize) -> f64 {
        let w = self.rows.proj_solid_angles();
        (0..self.nout()).map(|o| self.get(o, i) * w[o]).sum()
    }
}

/// Which light the component describes (as in the XML's WavelengthDataDirection).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    TransmissionFront,
    TransmissionBack,
    ReflectionFront,
    ReflectionBack,
}

impl Direction {
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::TransmissionFront => "Transmission Front",
            Direction::TransmissionBack => "Transmission Back",
            Direction::ReflectionFront => "Reflection Front",
            Direction::ReflectionBack => "Reflection Back",
        }
    }
    pub fn parse(s: &str) -> Option<Direction> {
        [Direction::TransmissionFront, Direction::TransmissionBack, Direction::ReflectionFront, Direction::ReflectionBack]
            .into_iter()
            .find(|d| d.as_str() == s.trim())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wavelength {
    Visible,
    CieX,
    CieZ,
}

impl Wavelength {
    pub fn as_str(self) -> &'static str {
        match self {
            Wavelength::Visible => "Visible",
            Wavelength::CieX => "CIE-X",
            Wavelength::CieZ => "CIE-Z",
        }
    }
    pub fn parse(s: &str) -> Option<Wavelength> {
        [Wavelength::Visible, Wavelength::CieX, Wavelength::CieZ].into_iter().find(|w| w.as_str() == s.trim())
    }
}

/// One WavelengthDataBlock.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub direction: Direction,
    pub wavelength: Wavelength,
    pub matrix: Matrix,
}

/// The `Material` element's fields.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Material {
    pub name: String,
    pub manufacturer: String,
    pub device_type: String,
    /// Metres (the XML carries units; the reader converts).
    pub thickness: Option<f64>,
    pub width: Option<f64>,
    pub height: Option<f64>,
}

/// A whole BSDF file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BsdfFile {
    pub material: Material,
    pub components: Vec<Component>,
}

impl BsdfFile {
    /// The component for a direction and wavelength, if present.
    pub fn component(&self, d: Direction, w: Wavelength) -> Option<&Component> {
        self.components.iter().find(|c| c.direction == d && c.wavelength == w)
    }
}
