//! The regular grid of a file's samples: θ2 bands with one step, φ2 on one lattice, every
//! band full; then each sample's cell.

use super::lines::{Sample, at};
use super::{ANGLE_EPS, Grid};
use crate::iea21::Error;

/// A cell (θ2 from, θ2 to, φ2 from, φ2 to) in degrees.
pub(super) type CellBounds = (f64, f64, f64, f64);
/// A sample off the cap as sortable integers (θ2, φ2) and its line.
type Key = (i64, i64, usize);

fn key(x: f64) -> i64 {
    (x * 1e6).round() as i64
}

fn is_cap(t: f64) -> bool {
    (t - 180.0).abs() < ANGLE_EPS
}

/// The θ2 bands found so far: each θ2 with the line where it first appears, and the step.
struct Bands {
    thetas: Vec<(f64, usize)>,
    dtheta: f64,
}

/// Infers the regular grid and gives every sample its cell.
pub(super) fn infer_grid(samples: &[Sample], name: &str) -> Result<(Grid, Vec<CellBounds>), Error> {
    let (seen, cap_line) = sorted_keys(samples, name)?;
    let bands = theta_bands(samples, name, cap_line)?;
    check_theta_range(&bands, name, cap_line)?;
    let (dphi, phis) = phi_lattice(samples, &seen, &bands, name)?;
    check_full_bands(samples, &seen, &bands, &phis, cap_line, name)?;
    let dtheta = bands.dtheta;
    let cells = samples
        .iter()
        .map(|s| {
            if is_cap(s.theta2) {
                (180.0 - 0.5 * dtheta, 180.0, 0.0, 360.0)
            } else {
                (
                    s.theta2 - 0.5 * dtheta,
                    s.theta2 + 0.5 * dtheta,
                    s.phi2 - 0.5 * dphi,
                    s.phi2 + 0.5 * dphi,
                )
            }
        })
        .collect();
    Ok((
        Grid {
            dtheta,
            dphi,
            thetas: bands.thetas.iter().map(|t| t.0).collect(),
            phis,
            cap: cap_line.is_some(),
        },
        cells,
    ))
}

/// Sorted (θ2, φ2, line) keys of the samples off the cap, and the cap's line; duplicates
/// are errors here, first: they would confuse everything after.
fn sorted_keys(samples: &[Sample], name: &str) -> Result<(Vec<Key>, Option<usize>), Error> {
    // Sorted keys: duplicates are neighbours, bands are runs.
    let mut seen: Vec<Key> = Vec::with_capacity(samples.len());
    let mut cap_line: Option<usize> = None;
    for s in samples {
        if is_cap(s.theta2) {
            if let Some(l) = cap_line {
                return Err(at(
                    name,
                    s.line,
                    format!(
                        "a second sample for θ2 = 180° (straight through, any φ2), the first is at line {l}"
                    ),
                ));
            }
            cap_line = Some(s.line);
            continue;
        }
        seen.push((key(s.theta2), key(s.phi2), s.line));
    }
    seen.sort_unstable();
    if let Some(w) = seen
        .windows(2)
        .filter(|w| w[0].0 == w[1].0 && w[0].1 == w[1].1)
        .min_by_key(|w| w[0].2.max(w[1].2))
    {
        let (first, second) = (w[0].2.min(w[1].2), w[0].2.max(w[1].2));
        let s = samples
            .iter()
            .find(|s| s.line == second)
            .expect("a sample of that line");
        return Err(at(
            name,
            second,
            format!(
                "duplicate sample φ2 = {}°, θ2 = {}° (also at line {first})",
                s.phi2, s.theta2
            ),
        ));
    }
    Ok((seen, cap_line))
}

/// The θ2 bands and their step; every gap between bands must be that step.
fn theta_bands(samples: &[Sample], name: &str, cap_line: Option<usize>) -> Result<Bands, Error> {
    let mut thetas: Vec<(f64, usize)> = Vec::new();
    for s in samples.iter().filter(|s| !is_cap(s.theta2)) {
        if !thetas.iter().any(|(t, _)| (t - s.theta2).abs() < ANGLE_EPS) {
            thetas.push((s.theta2, s.line));
        }
    }
    thetas.sort_by(|a, b| a.0.total_cmp(&b.0));
    if thetas.is_empty() {
        return Err(Error::File {
            file: name.to_string(),
            what: "only the θ2 = 180° sample: cannot infer a grid".into(),
        });
    }
    let dtheta = if thetas.len() >= 2 {
        // The most common gap: one stray band must not redefine the step.
        let mut gaps: Vec<(i64, usize, f64)> = Vec::new();
        for w in thetas.windows(2) {
            let g = w[1].0 - w[0].0;
            match gaps.iter_mut().find(|e| e.0 == key(g)) {
                Some(e) => e.1 += 1,
                None => gaps.push((key(g), 1, g)),
            }
        }
        gaps.iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.2.total_cmp(&a.2)))
            .map(|e| e.2)
            .unwrap_or(0.0)
    } else if cap_line.is_some() {
        180.0 - thetas[0].0
    } else {
        return Err(at(
            name,
            thetas[0].1,
            "a single θ2 band and no θ2 = 180° sample: cannot infer the θ step".into(),
        ));
    };
    for w in thetas.windows(2) {
        let d = w[1].0 - w[0].0;
        if (d - dtheta).abs() > ANGLE_EPS {
            let steps = d / dtheta;
            let what = if (steps - steps.round()).abs() < 1e-6 {
                format!(
                    "non-regular grid: no samples between θ2 = {}° and θ2 = {}° (θ step {dtheta}°)",
                    w[0].0, w[1].0
                )
            } else {
                format!(
                    "non-regular grid: θ2 = {}° is off the {dtheta}° θ step (previous band θ2 = {}°)",
                    w[1].0, w[0].0
                )
            };
            return Err(at(name, w[1].1, what));
        }
    }
    Ok(Bands { thetas, dtheta })
}

/// The cells of the first and last bands stay within 90° < θ2 ≤ 180°, and the cap follows
/// the last band by one step.
fn check_theta_range(bands: &Bands, name: &str, cap_line: Option<usize>) -> Result<(), Error> {
    let (thetas, dtheta) = (&bands.thetas, bands.dtheta);
    let (lo, lo_line) = thetas[0];
    if lo - 0.5 * dtheta < 90.0 - ANGLE_EPS {
        return Err(at(
            name,
            lo_line,
            format!(
                "the cell of θ2 = {lo}° (± {}°) reaches below θ2 = 90°",
                0.5 * dtheta
            ),
        ));
    }
    let (hi, hi_line) = thetas[thetas.len() - 1];
    if let Some(l) = cap_line {
        if (180.0 - hi - dtheta).abs() > ANGLE_EPS {
            return Err(at(
                name,
                l,
                format!(
                    "non-regular grid: the θ2 = 180° sample does not follow the last band θ2 = {hi}° by the θ step {dtheta}°"
                ),
            ));
        }
    } else if hi + 0.5 * dtheta > 180.0 + ANGLE_EPS {
        return Err(at(
            name,
            hi_line,
            format!(
                "the cell of θ2 = {hi}° (± {}°) reaches beyond 180°",
                0.5 * dtheta
            ),
        ));
    }
    Ok(())
}

/// The φ2 step and values: the fullest band sets the step (one stray value must not shrink
/// it), the most common offset the lattice; then every sample must sit on it.
fn phi_lattice(
    samples: &[Sample],
    seen: &[Key],
    bands: &Bands,
    name: &str,
) -> Result<(f64, Vec<f64>), Error> {
    let nphi = seen
        .chunk_by(|a, b| a.0 == b.0)
        .map(|run| run.len())
        .max()
        .unwrap_or(0);
    if nphi < 2 {
        return Err(at(
            name,
            bands.thetas[0].1,
            "a single φ2 value per band: cannot infer the φ step".into(),
        ));
    }
    let dphi = 360.0 / nphi as f64;
    let mut offsets: Vec<(usize, f64)> = Vec::new();
    for s in samples.iter().filter(|s| !is_cap(s.theta2)) {
        let r = s.phi2.rem_euclid(dphi);
        let r = if dphi - r < ANGLE_EPS { 0.0 } else { r };
        match offsets.iter_mut().find(|e| (e.1 - r).abs() < ANGLE_EPS) {
            Some(e) => e.0 += 1,
            None => offsets.push((1, r)),
        }
    }
    let phi0 = offsets
        .iter()
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)))
        .map(|e| e.1)
        .unwrap_or(0.0);
    let phis: Vec<f64> = (0..nphi).map(|k| phi0 + dphi * k as f64).collect();
    if let Some(s) = samples.iter().find(|s| {
        !is_cap(s.theta2) && {
            let q = (s.phi2 - phi0) / dphi;
            (q - q.round()).abs() * dphi > ANGLE_EPS
        }
    }) {
        return Err(at(
            name,
            s.line,
            format!(
                "non-regular grid: φ2 = {}° is off the {dphi}° φ step",
                s.phi2
            ),
        ));
    }
    Ok((dphi, phis))
}

/// Every band must hold every φ2.
fn check_full_bands(
    samples: &[Sample],
    seen: &[Key],
    bands: &Bands,
    phis: &[f64],
    cap_line: Option<usize>,
    name: &str,
) -> Result<(), Error> {
    if samples.len() - cap_line.is_some() as usize == bands.thetas.len() * phis.len() {
        return Ok(());
    }
    let (dphi, dtheta) = (360.0 / phis.len() as f64, bands.dtheta);
    for (t, line) in &bands.thetas {
        for p in phis {
            let (kt, kp) = (key(*t), key(*p));
            let i = seen.partition_point(|e| (e.0, e.1) < (kt, kp - 1));
            if !seen
                .get(i)
                .is_some_and(|e| e.0 == kt && (e.1 - kp).abs() <= 1)
            {
                return Err(at(
                    name,
                    *line,
                    format!(
                        "non-regular grid: the band θ2 = {t}° (starting here) has no sample at φ2 = {p}° ({dphi}° × {dtheta}° grid)"
                    ),
                ));
            }
        }
    }
    Ok(())
}
