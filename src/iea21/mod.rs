//! IEA 21 BTDF data (one text file per incidence, EPFL's video-goniophotometer) to a
//! Radiance BSDF matrix: [`reader`] (bytes, header, grid, checks), [`symmetry`] (`#Isym`),
//! [`convert`] (exact overlaps), [`synth`] (analytic data sets), [`report`].
//!
//! Frames and matrix layout: `shared/docs/conventions.md` §2–4. A measured incidence
//! (θ1, φ1) is column (θ1, −φ1) of EPFL/Tregenza Full; a sample (θ2, φ2) stands for its cell
//! θ2 ± Δθ/2, φ2 ± Δφ/2, which in the BSDF frame is θ'' = 180° − θ2, φ'' = 180° − φ2.
//!
//! The band between grazing and the lowest measured cell (θ2 in (90°, 92.5°) on the usual
//! 5° grid) is not measured. We put zero there: inventing light would be worse than missing
//! a little, and the report gives the share of the projected hemisphere it covers
//! (cos²87.5° = 0.19% on the usual grid).
//!
//! A synthetic Lambertian set (τ = 0.5, 42 files with `#Isym 4`) converts to f = τ/π in
//! every cell of the 145 × 1297 matrix:
//!
//! ```
//! use cfsrad::iea21::{self, ConvertOptions, synth::{self, Kind, SynthParams}};
//!
//! let dir = tempfile::tempdir()?;
//! let params = SynthParams { tau: Some(0.5), sym: 4, ..Default::default() };
//! let files = synth::write_set(Kind::Lambert, &params, dir.path())?;
//! assert_eq!(files.len(), 42);
//! let (xml, report) = iea21::convert_files(&files, &ConvertOptions::default())?;
//! let m = &xml.components[0].matrix;
//! assert_eq!((m.ninc(), m.nout()), (145, 1297));
//! assert!((m.get(0, 0) - 0.5 / std::f64::consts::PI).abs() < 1e-9);
//! // 103 of the 145 incidences come from the 42 measured ones by symmetry; τ from the
//! // samples and from the matrix agree.
//! assert_eq!((report.measured, report.derived_count), (42, 103));
//! assert!(report.max_rel_diff < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod convert;
pub mod reader;
pub mod report;
pub mod symmetry;
pub mod synth;

pub use reader::{Cell, Grid, Incidence, MeasuredFile, ReadOptions};
pub use report::{Report, Warning};

use crate::basis::{self, Basis};
use crate::bsdf::{BsdfFile, Component, Direction, Material, Matrix, Wavelength};
use std::path::PathBuf;
use std::sync::Arc;
use symmetry::{Map, Source};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}:{line}: {what}")]
    At {
        file: String,
        line: usize,
        what: String,
    },
    #[error("{file}: {what}")]
    File { file: String, what: String },
    #[error("{what}")]
    Inconsistent { what: String },
    #[error("{count} incidence(s) neither measured nor derivable with Isym {isym}: {list}")]
    Missing {
        count: usize,
        isym: u8,
        list: String,
    },
    #[error("no input files")]
    NoInput,
}

/// The output bases (`--basis`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum OutputBasis {
    /// EPFL/Tregenza Full columns × EPFL/5deg Full rows (145 × 1297), the paper's.
    #[default]
    Epfl,
    /// EPFL/Tregenza Full both ways (145 × 145).
    Tregenza,
    /// LBNL/Klems Full both ways (145 × 145).
    KlemsFull,
}

impl OutputBasis {
    pub fn bases(self) -> (Arc<Basis>, Arc<Basis>) {
        match self {
            OutputBasis::Epfl => (
                basis::standard(basis::EPFL_TREGENZA),
                basis::standard(basis::EPFL_5DEG),
            ),
            OutputBasis::Tregenza => (
                basis::standard(basis::EPFL_TREGENZA),
                basis::standard(basis::EPFL_TREGENZA),
            ),
            OutputBasis::KlemsFull => (
                basis::standard(basis::KLEMS_FULL),
                basis::standard(basis::KLEMS_FULL),
            ),
        }
    }
}

#[derive(Debug, Clone, Default)]
pub struct ConvertOptions {
    pub basis: OutputBasis,
    /// Replace negative values by 0 (else kept, with a warning).
    pub clamp_negative: bool,
    /// Overrides `#material`.
    pub material: Option<String>,
}

/// Relative agreement required between τ from the samples and from the matrix.
pub const TAU_TOLERANCE: f64 = 1e-6;

fn rel_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    if d == 0.0 {
        0.0
    } else {
        d / a.abs().max(b.abs())
    }
}

fn bsdf_file(name: String, m: Matrix) -> BsdfFile {
    BsdfFile {
        material: Material {
            name,
            manufacturer: String::new(),
            device_type: "Other".into(),
            thickness: None,
            width: None,
            height: None,
        },
        components: vec![Component {
            direction: Direction::TransmissionFront,
            wavelength: Wavelength::Visible,
            matrix: m,
        }],
    }
}

/// Reads, checks, expands and converts a set of IEA 21 files.
pub fn convert_files(
    files: &[PathBuf],
    opts: &ConvertOptions,
) -> Result<(BsdfFile, Report), Error> {
    if files.is_empty() {
        return Err(Error::NoInput);
    }
    let ropts = ReadOptions {
        clamp_negative: opts.clamp_negative,
    };
    let measured = files
        .iter()
        .map(|p| reader::read_path(p, &ropts))
        .collect::<Result<Vec<_>, _>>()?;
    convert_measured(&measured, opts)
}

/// [`convert_files`] for files already read.
pub fn convert_measured(
    measured: &[MeasuredFile],
    opts: &ConvertOptions,
) -> Result<(BsdfFile, Report), Error> {
    if measured.is_empty() {
        return Err(Error::NoInput);
    }
    let mut report = Report {
        unmeasured_treatment: "set to zero (not measured)".into(),
        ..Report::default()
    };
    check_one_file_per_incidence(measured)?;
    let (isym, material) = agreed_headers(measured, opts, &mut report)?;
    let sources = symmetry::expand(measured, isym)?;
    let (cols_out, rows) = opts.basis.bases();
    let (m, rows_report) = tregenza_matrix(measured, &sources, &rows, &mut report);
    report.max_rel_diff = rows_report.iter().map(|r| r.rel_diff).fold(0.0, f64::max);
    report.incidences = rows_report;
    report.material = material.clone();
    report.isym = isym;
    summarise_files(measured, opts, &mut report);
    if report.max_rel_diff > TAU_TOLERANCE {
        return Err(Error::Inconsistent {
            what: format!(
                "internal check failed: τ from the matrix differs from τ of the samples by {:.3e} (relative)",
                report.max_rel_diff
            ),
        });
    }
    let m = if cols_out.same_definition(&m.cols) {
        m
    } else {
        crate::bsdf::rebin(&m, cols_out.clone(), rows.clone())
    };
    report.column_basis = m.cols.name().into();
    report.row_basis = m.rows.name().into();
    Ok((bsdf_file(material, m), report))
}

/// One file per incidence.
fn check_one_file_per_incidence(measured: &[MeasuredFile]) -> Result<(), Error> {
    let mut by_incidence: Vec<Option<usize>> = vec![None; 145];
    for (i, f) in measured.iter().enumerate() {
        let t = f.incidence.tregenza_index();
        if let Some(j) = by_incidence[t] {
            return Err(Error::Inconsistent {
                what: format!(
                    "two files for the incidence (θ1 = {}°, φ1 = {}°): {}:{} and {}:{}",
                    f.incidence.theta1,
                    f.incidence.phi1,
                    measured[j].name,
                    measured[j].theta1_line,
                    f.name,
                    f.theta1_line
                ),
            });
        }
        by_incidence[t] = Some(i);
    }
    Ok(())
}

/// `#Isym` and `#material`, which must agree across files (or their defaults, with a warning).
fn agreed_headers(
    measured: &[MeasuredFile],
    opts: &ConvertOptions,
    report: &mut Report,
) -> Result<(u8, String), Error> {
    let mut isym: Option<(u8, &MeasuredFile, usize)> = None;
    let mut material: Option<(&str, &MeasuredFile, usize)> = None;
    for f in measured {
        if let Some((n, l)) = f.isym {
            match isym {
                Some((m, g, gl)) if m != n => {
                    return Err(Error::At {
                        file: f.name.clone(),
                        line: l,
                        what: format!(
                            "#Isym = {n} here but #Isym = {m} in {}:{gl}; the files disagree",
                            g.name
                        ),
                    });
                }
                None => isym = Some((n, f, l)),
                _ => {}
            }
        }
        if let Some((name, l)) = &f.material {
            match material {
                Some((m, g, gl)) if m != name => {
                    return Err(Error::At {
                        file: f.name.clone(),
                        line: *l,
                        what: format!(
                            "#material '{name}' here but '{m}' in {}:{gl}; the files disagree",
                            g.name
                        ),
                    });
                }
                None => material = Some((name, f, *l)),
                _ => {}
            }
        }
    }
    let mut warn = |what: &str| {
        report.warnings.push(Warning {
            file: measured[0].name.clone(),
            line: None,
            what: what.into(),
        })
    };
    let isym = match isym {
        Some((n, _, _)) => n,
        None => {
            warn("no #Isym header in any file: assuming 0 (no symmetry)");
            0
        }
    };
    let material = match (&opts.material, material) {
        (Some(m), _) => m.clone(),
        (None, Some((m, _, _))) => m.to_string(),
        (None, None) => {
            warn("no #material header: naming the material 'unnamed'");
            "unnamed".into()
        }
    };
    Ok((isym, material))
}

/// The matrix with Tregenza columns: each incidence's cells (measured, or mapped from the
/// file symmetry derives it from) integrated over the `rows` basis; τ in and out per column.
fn tregenza_matrix(
    measured: &[MeasuredFile],
    sources: &[Source],
    rows: &Arc<basis::Basis>,
    report: &mut Report,
) -> (Matrix, Vec<report::IncidenceReport>) {
    let treg = basis::standard(basis::EPFL_TREGENZA);
    let mut m = Matrix::zeros(treg, rows.clone());
    let omega = rows.proj_solid_angles();
    let mut flux = vec![0.0; rows.len()];
    let mut rows_report = Vec::with_capacity(145);
    for (ti, inc) in Incidence::all().iter().enumerate() {
        let (file, map) = match sources[ti] {
            Source::Measured(f) => (&measured[f], None),
            Source::Derived { from, map } => (&measured[from], Some(map)),
        };
        let cells: Vec<Cell> = match map {
            None => file.cells.clone(),
            Some(mp) => file.cells.iter().map(|c| mp.apply_cell(c)).collect(),
        };
        flux.iter_mut().for_each(|x| *x = 0.0);
        convert::integrate_cells(&cells, rows, &mut flux);
        let col = inc.column();
        let mut t = 0.0;
        for (o, (&fl, &om)) in flux.iter().zip(&omega).enumerate() {
            let f = fl / om;
            m.set(o, col, f);
            t += f * om;
        }
        let tau_in: f64 = cells.iter().map(|c| c.value * c.proj_solid_angle()).sum();
        if let Some(mp) = map {
            report.derived.push(report::Derived {
                theta1: inc.theta1,
                phi1: inc.phi1,
                from_theta1: file.incidence.theta1,
                from_phi1: file.incidence.phi1,
                from_file: file.name.clone(),
                map: mp.describe(),
            });
        }
        rows_report.push(report::IncidenceReport {
            theta1: inc.theta1,
            phi1: inc.phi1,
            column: col,
            source: if map.is_some() {
                "derived".into()
            } else {
                "measured".into()
            },
            file: Some(file.name.clone()),
            map: map.map(Map::describe),
            tau_input: tau_in,
            tau_output: t,
            rel_diff: rel_diff(tau_in, t),
        });
    }
    (m, rows_report)
}

/// What the report says of the files: counts, grid, negatives, their warnings.
fn summarise_files(measured: &[MeasuredFile], opts: &ConvertOptions, report: &mut Report) {
    report.files_read = measured.len();
    report.measured = measured.len();
    report.derived_count = report.derived.len();
    report.grid_dphi = Some(measured[0].grid.dphi);
    report.grid_dtheta = Some(measured[0].grid.dtheta);
    report.unmeasured_share = measured
        .iter()
        .map(|f| f.unmeasured_share())
        .fold(0.0, f64::max);
    report.negative_values = measured.iter().map(|f| f.negatives).sum();
    report.negatives_clamped = opts.clamp_negative;
    for f in measured {
        report.warnings.extend(f.warnings.iter().cloned());
        if f.grid != measured[0].grid {
            report.warnings.push(Warning {
                file: f.name.clone(),
                line: None,
                what: format!(
                    "grid differs from {}'s ({}° × {}°, cap {} vs {}° × {}°, cap {}); each file is integrated over its own cells",
                    measured[0].name, f.grid.dphi, f.grid.dtheta, f.grid.cap, measured[0].grid.dphi, measured[0].grid.dtheta, measured[0].grid.cap
                ),
            });
        }
    }
}

/// A 145 × 145 matrix of transmission coefficients (flux fractions): line i is incidence
/// (column) i, value j the fraction leaving through outgoing patch j, both in EPFL/Tregenza
/// Full order. Comment lines (#) and blank lines are skipped.
pub fn convert_matrix_text(
    text: &str,
    name: &str,
    opts: &ConvertOptions,
) -> Result<(BsdfFile, Report), Error> {
    let treg = basis::standard(basis::EPFL_TREGENZA);
    let Coefficients { coeffs, warnings, negatives } = read_coefficients(text, name, treg.len())?;
    let mut m = Matrix::zeros(treg.clone(), treg.clone());
    for (i, row) in coeffs.iter().enumerate() {
        for (j, c) in row.iter().enumerate() {
            let c = if opts.clamp_negative { c.max(0.0) } else { *c };
            m.set(j, i, c / treg.proj_solid_angle(j));
        }
    }
    let material = opts.material.clone().unwrap_or_else(|| {
        std::path::Path::new(name)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "unnamed".into())
    });
    let taus: Vec<f64> = coeffs
        .iter()
        .map(|r| {
            r.iter()
                .map(|c| if opts.clamp_negative { c.max(0.0) } else { *c })
                .sum()
        })
        .collect();
    let mut report = matrix_report(m, &taus, "matrix", Some(name), opts, material)?;
    report.1.warnings = warnings;
    report.1.negative_values = negatives;
    report.1.negatives_clamped = opts.clamp_negative;
    Ok(report)
}

/// A perfectly clear sample: all light leaves straight through, τ = 1.
pub fn identity(opts: &ConvertOptions) -> Result<(BsdfFile, Report), Error> {
    let treg = basis::standard(basis::EPFL_TREGENZA);
    let mut m = Matrix::zeros(treg.clone(), treg.clone());
    for i in 0..treg.len() {
        m.set(i, i, 1.0 / treg.proj_solid_angle(i));
    }
    let material = opts
        .material
        .clone()
        .unwrap_or_else(|| "clear (identity)".into());
    matrix_report(m, &[1.0; 145], "identity", None, opts, material)
}

/// The lines of coefficients of [`convert_matrix_text`] (`n` per line and `n` lines), the
/// warnings for negative values and their count.
struct Coefficients {
    coeffs: Vec<Vec<f64>>,
    warnings: Vec<Warning>,
    negatives: usize,
}

fn read_coefficients(text: &str, name: &str, n: usize) -> Result<Coefficients, Error> {
    let mut coeffs: Vec<Vec<f64>> = Vec::with_capacity(n);
    let mut last_line = 0;
    let mut warnings = Vec::new();
    let mut negatives = 0;
    for (li, line) in text.lines().enumerate() {
        let line_no = li + 1;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        last_line = line_no;
        let at = |what: String| Error::At {
            file: name.into(),
            line: line_no,
            what,
        };
        if coeffs.len() == n {
            return Err(at(format!("more than {n} lines of coefficients")));
        }
        let vals = t
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| at(format!("'{s}' is not a finite number")))
            })
            .collect::<Result<Vec<f64>, Error>>()?;
        if vals.len() != n {
            return Err(at(format!(
                "expected {n} transmission coefficients (one per outgoing Tregenza patch), found {}",
                vals.len()
            )));
        }
        let neg = vals.iter().filter(|v| **v < 0.0).count();
        if neg > 0 {
            negatives += neg;
            warnings.push(Warning {
                file: name.into(),
                line: Some(line_no),
                what: format!("{neg} negative coefficient(s)"),
            });
        }
        coeffs.push(vals);
    }
    if coeffs.len() != n {
        return Err(Error::At {
            file: name.into(),
            line: last_line,
            what: format!("expected {n} lines of coefficients, found {}", coeffs.len()),
        });
    }
    Ok(Coefficients { coeffs, warnings, negatives })
}

fn matrix_report(
    m: Matrix,
    taus: &[f64],
    source: &str,
    file: Option<&str>,
    opts: &ConvertOptions,
    material: String,
) -> Result<(BsdfFile, Report), Error> {
    let (cols, rows) = opts.basis.bases();
    let treg = m.cols.clone();
    let with_rows = crate::bsdf::rebin(&m, treg.clone(), rows.clone());
    let mut report = Report {
        unmeasured_treatment: "none (input covers the hemisphere)".into(),
        ..Report::default()
    };
    for inc in Incidence::all() {
        let col = inc.column();
        let t_out = with_rows.hemispherical(col);
        report.incidences.push(report::IncidenceReport {
            theta1: inc.theta1,
            phi1: inc.phi1,
            column: col,
            source: source.into(),
            file: file.map(String::from),
            map: None,
            tau_input: taus[col],
            tau_output: t_out,
            rel_diff: rel_diff(taus[col], t_out),
        });
    }
    report.max_rel_diff = report
        .incidences
        .iter()
        .map(|r| r.rel_diff)
        .fold(0.0, f64::max);
    let out = if cols.same_definition(&treg) {
        with_rows
    } else {
        crate::bsdf::rebin(&with_rows, cols, rows)
    };
    report.material = material.clone();
    report.column_basis = out.cols.name().into();
    report.row_basis = out.rows.name().into();
    report.files_read = file.is_some() as usize;
    Ok((bsdf_file(material, out), report))
}
