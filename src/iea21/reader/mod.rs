//! One IEA 21 file (one incidence) as bytes: header values, data samples, grid inference
//! and every check that lets us trust the data (see `shared/docs/iea21-format.md`).

mod grid;
mod lines;

use super::{Error, Warning};
use crate::basis::{self, Basis};
use grid::CellBounds;
use lines::{Lines, Sample, at};
use std::path::Path;

/// Angles closer than this (degrees) are the same angle: grid values are printed numbers.
const ANGLE_EPS: f64 = 1e-6;
/// How far (degrees) a file's incidence may be from a Tregenza patch centre.
pub const INCIDENCE_TOLERANCE: f64 = 0.5;

/// One measured cell in the measurement frame: θ2 in [t0, t1], φ2 in [p0, p1] (degrees;
/// p0 may be negative, the cap spans the full circle), BTDF `value` in sr⁻¹.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub t0: f64,
    pub t1: f64,
    pub p0: f64,
    pub p1: f64,
    pub value: f64,
}

impl Cell {
    pub fn is_full_circle(&self) -> bool {
        self.p1 - self.p0 >= 360.0 - ANGLE_EPS
    }
    /// Projected solid angle of the cell (its θ range mapped to the BSDF frame).
    pub fn proj_solid_angle(&self) -> f64 {
        let (a, b) = (180.0 - self.t1, 180.0 - self.t0);
        super::convert::band_proj(a, b) * (self.p1 - self.p0).min(360.0).to_radians()
    }
}

/// The regular grid found in a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub dtheta: f64,
    pub dphi: f64,
    /// θ2 of the bands (the cap excluded), ascending.
    pub thetas: Vec<f64>,
    /// φ2 of every band, ascending.
    pub phis: Vec<f64>,
    /// Is the θ2 = 180° line present?
    pub cap: bool,
}

/// Where a file's incidence sits in EPFL/Tregenza Full.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incidence {
    /// Band index (0 = normal incidence) and azimuth index within the band, in the
    /// measurement frame: φ1 = 360°·k/n.
    pub band: usize,
    pub k: usize,
    /// The exact centre (θ1, φ1) the file was snapped to.
    pub theta1: f64,
    pub phi1: f64,
}

impl Incidence {
    /// Index of the measurement-frame direction (θ1, φ1) in Tregenza order.
    pub fn tregenza_index(&self) -> usize {
        basis::standard(basis::EPFL_TREGENZA).bands()[self.band].first + self.k
    }
    /// The matrix column: the patch of the propagation direction, (θ1, −φ1) in the BSDF
    /// frame (conventions.md §4).
    pub fn column(&self) -> usize {
        let b = basis::standard(basis::EPFL_TREGENZA);
        let band = &b.bands()[self.band];
        band.first + (band.nphis - self.k) % band.nphis
    }
    pub fn all() -> Vec<Incidence> {
        let b = basis::standard(basis::EPFL_TREGENZA);
        let mut out = Vec::with_capacity(b.len());
        for (bi, band) in b.bands().iter().enumerate() {
            for k in 0..band.nphis {
                let (theta1, phi1) = b.centre_angles(band.first + k);
                out.push(Incidence {
                    band: bi,
                    k,
                    theta1,
                    phi1,
                });
            }
        }
        out
    }
}

/// Everything read from one file.
#[derive(Debug, Clone)]
pub struct MeasuredFile {
    /// The file name as given (used in every message).
    pub name: String,
    pub incidence: Incidence,
    /// The raw header values and their lines.
    pub theta1_raw: f64,
    pub phi1_raw: f64,
    /// Line of the `#theta_1` header.
    pub theta1_line: usize,
    pub isym: Option<(u8, usize)>,
    pub material: Option<(String, usize)>,
    pub grid: Grid,
    pub cells: Vec<Cell>,
    pub negatives: usize,
    pub warnings: Vec<Warning>,
}

impl MeasuredFile {
    /// Hemispherical transmittance of the samples: Σ f·Ω_proj(cell).
    pub fn tau(&self) -> f64 {
        self.cells
            .iter()
            .map(|c| c.value * c.proj_solid_angle())
            .sum()
    }
    /// Share of the projected hemisphere that no cell covers.
    pub fn unmeasured_share(&self) -> f64 {
        let covered: f64 = self.cells.iter().map(|c| c.proj_solid_angle()).sum();
        (1.0 - covered / std::f64::consts::PI).max(0.0)
    }
}

#[derive(Debug, Clone, Copy, Default)]
pub struct ReadOptions {
    /// Replace negative BTDF values by 0 (they are kept, with a warning, otherwise).
    pub clamp_negative: bool,
}

/// Reads and checks one file.
pub fn read_path(path: &Path, opts: &ReadOptions) -> Result<MeasuredFile, Error> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        file: name.clone(),
        source,
    })?;
    parse(&bytes, &name, opts)
}

/// Parses and checks one file's bytes; `name` is used in messages.
pub fn parse(bytes: &[u8], name: &str, opts: &ReadOptions) -> Result<MeasuredFile, Error> {
    let file_err = |what: &str| Error::File {
        file: name.to_string(),
        what: what.into(),
    };
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(file_err(
            "empty file (expected '#theta_1', '#phi_1' header lines and 'φ2 θ2 BTDF' data lines)",
        ));
    }
    let Lines {
        theta1,
        phi1,
        isym,
        material,
        samples,
    } = lines::read_lines(bytes, name)?;
    let (theta1_raw, t_line) = theta1.ok_or_else(|| file_err("no '#theta_1: <degrees>' header line"))?;
    let (phi1_raw, p_line) = phi1.ok_or_else(|| file_err("no '#phi_1: <degrees>' header line"))?;
    let incidence = snap_incidence(theta1_raw, phi1_raw)
        .map_err(|(which, what)| at(name, if which == 0 { t_line } else { p_line }, what))?;
    if samples.is_empty() {
        return Err(file_err("no data lines 'φ2 θ2 BTDF'"));
    }
    let (grid, bounds) = grid::infer_grid(&samples, name)?;
    let (cells, negatives, warnings) = cells(&samples, bounds, name, opts);
    Ok(MeasuredFile {
        name: name.into(),
        incidence,
        theta1_raw,
        phi1_raw,
        theta1_line: t_line,
        isym,
        material,
        grid,
        cells,
        negatives,
        warnings,
    })
}

/// The cells with their values; negative values are counted, and clamped if asked.
fn cells(samples: &[Sample], bounds: Vec<CellBounds>, name: &str, opts: &ReadOptions) -> (Vec<Cell>, usize, Vec<Warning>) {
    let mut warnings = Vec::new();
    let mut negatives = 0;
    let mut first_negative = None;
    let mut cells = Vec::with_capacity(samples.len());
    for (s, (t0, t1, p0, p1)) in samples.iter().zip(bounds) {
        let mut value = s.value;
        if value < 0.0 {
            negatives += 1;
            first_negative.get_or_insert((s.line, s.value));
            if opts.clamp_negative {
                value = 0.0;
            }
        }
        cells.push(Cell {
            t0,
            t1,
            p0,
            p1,
            value,
        });
    }
    if let Some((line, v)) = first_negative {
        let action = if opts.clamp_negative {
            "clamped to 0 (--clamp-negative)"
        } else {
            "kept as they are (use --clamp-negative to clamp)"
        };
        warnings.push(Warning {
            file: name.into(),
            line: Some(line),
            what: format!("{negatives} negative BTDF value(s), the first {v} here; {action}"),
        });
    }
    (cells, negatives, warnings)
}

/// Snaps (θ1, φ1) to a Tregenza centre, or says which header (0 θ, 1 φ) is wrong and why.
fn snap_incidence(theta1: f64, phi1: f64) -> Result<Incidence, (u8, String)> {
    let b: std::sync::Arc<Basis> = basis::standard(basis::EPFL_TREGENZA);
    let centres: Vec<f64> = b
        .bands()
        .iter()
        .enumerate()
        .map(|(i, _)| b.centre_angles(b.bands()[i].first).0)
        .collect();
    let (bi, dt) = centres
        .iter()
        .enumerate()
        .map(|(i, c)| (i, (theta1 - c).abs()))
        .fold((0, f64::INFINITY), |a, x| if x.1 < a.1 { x } else { a });
    if dt > INCIDENCE_TOLERANCE {
        let list: Vec<String> = centres.iter().map(|c| format!("{c}")).collect();
        return Err((
            0,
            format!(
                "incidence θ1 = {theta1}° is not a Tregenza patch centre (θ1 must be within {INCIDENCE_TOLERANCE}° of one of {}°; nearest {}°)",
                list.join(", "),
                centres[bi]
            ),
        ));
    }
    let n = b.bands()[bi].nphis;
    if n == 1 {
        return Ok(Incidence {
            band: 0,
            k: 0,
            theta1: 0.0,
            phi1: 0.0,
        });
    }
    let step = 360.0 / n as f64;
    let k = (phi1.rem_euclid(360.0) / step).round() as usize % n;
    let centre = step * k as f64;
    let d = (phi1 - centre).rem_euclid(360.0);
    let d = d.min(360.0 - d);
    if d > INCIDENCE_TOLERANCE {
        return Err((
            1,
            format!(
                "incidence (θ1 = {theta1}°, φ1 = {phi1}°) is not a Tregenza patch centre: at θ1 = {}° the azimuths are multiples of {step}° (nearest {centre}°, {d:.3}° away; tolerance {INCIDENCE_TOLERANCE}°)",
                centres[bi]
            ),
        ));
    }
    Ok(Incidence {
        band: bi,
        k,
        theta1: centres[bi],
        phi1: centre,
    })
}

