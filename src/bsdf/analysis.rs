//! What a matrix does with light: hemispherical transmittance per incidence, energy
//! conservation, negative values, reciprocity.

use super::{Component, Direction, Matrix, Wavelength};
use std::f64::consts::PI;

/// Options of [`analyse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// τ(i) > 1 + `tolerance` is an energy-conservation violation.
    pub tolerance: f64,
    /// Replace negative values by 0 before anything is computed (what Radiance does on load).
    pub clamp_negative: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { tolerance: 1e-3, clamp_negative: false }
    }
}

/// Symmetry statistics of a square matrix in one basis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reciprocity {
    /// Relative asymmetry |f(o,i) − f(i,o)| / ((f(o,i) + f(i,o)) / 2) in %, over the pairs
    /// o ≠ i where either value is above 1e-6 of the matrix maximum.
    pub min_pct: f64,
    pub avg_pct: f64,
    pub max_pct: f64,
    pub pairs: usize,
}

/// The analysis of one component.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub direction: Direction,
    pub wavelength: Wavelength,
    pub column_basis: String,
    pub row_basis: String,
    pub ninc: usize,
    pub nout: usize,
    /// Σ_o f(o, i) Ω_proj(o) for every column i, in column order.
    pub hemispherical: Vec<f64>,
    pub max_hemispherical: f64,
    /// Column of the maximum.
    pub max_at: usize,
    pub min_hemispherical: f64,
    /// Number of negative matrix values (before clamping).
    pub negative_values: usize,
    /// Most negative value (0 if none).
    pub most_negative: f64,
    /// π · (smallest value, negatives taken as 0): the part upstream `checkBSDF` reports as
    /// "Lambertian".
    pub lambertian: f64,
    /// Columns with τ > 1 + tolerance, with their τ.
    pub energy_violations: Vec<(usize, f64)>,
    /// For a square matrix with the same basis on both axes.
    pub reciprocity: Option<Reciprocity>,
}

/// Replaces negative values by 0; returns how many there were.
pub fn clamp_negative(m: &mut Matrix) -> usize {
    let mut n = 0;
    for v in m.data.iter_mut() {
        if *v < 0.0 {
            *v = 0.0;
            n += 1;
        }
    }
    n
}

/// Hemispherical transmittance (or reflectance) of every column.
pub fn hemispherical(m: &Matrix) -> Vec<f64> {
    let w = m.rows.proj_solid_angles();
    let ninc = m.ninc();
    let mut t = vec![0.0; ninc];
    for (row, wo) in m.data.chunks(ninc.max(1)).zip(&w) {
        for (ti, f) in t.iter_mut().zip(row) {
            *ti += f * wo;
        }
    }
    t
}

pub fn analyse(c: &Component, opts: &Options) -> Report {
    let m0 = &c.matrix;
    let negative_values = m0.data.iter().filter(|v| **v < 0.0).count();
    let most_negative = m0.data.iter().copied().fold(0.0f64, f64::min);
    let clamped;
    let m = if opts.clamp_negative && negative_values > 0 {
        let mut mm = m0.clone();
        clamp_negative(&mut mm);
        clamped = mm;
        &clamped
    } else {
        m0
    };
    let hemispherical = hemispherical(m);
    let (mut max_at, mut max_h, mut min_h) = (0, f64::NEG_INFINITY, f64::INFINITY);
    for (i, &t) in hemispherical.iter().enumerate() {
        if t > max_h {
            max_h = t;
            max_at = i;
        }
        min_h = min_h.min(t);
    }
    let min_value = m0.data.iter().copied().fold(f64::INFINITY, f64::min).max(0.0);
    let energy_violations =
        hemispherical.iter().enumerate().filter(|(_, t)| **t > 1.0 + opts.tolerance).map(|(i, t)| (i, *t)).collect();
    let reciprocity = (m.cols.same_definition(&m.rows) && m.cols.name() == m.rows.name()).then(|| reciprocity(m));
    Report {
        direction: c.direction,
        wavelength: c.wavelength,
        column_basis: m.cols.name().to_string(),
        row_basis: m.rows.name().to_string(),
        ninc: m.ninc(),
        nout: m.nout(),
        hemispherical,
        max_hemispherical: if max_h.is_finite() { max_h } else { 0.0 },
        max_at,
        min_hemispherical: if min_h.is_finite() { min_h } else { 0.0 },
        negative_values,
        most_negative,
        lambertian: if min_value.is_finite() { PI * min_value } else { 0.0 },
        energy_violations,
        reciprocity,
    }
}

/// f(o, i) against f(i, o): for a reflection, or a transmission through a sample that is
/// the same seen from both sides, these are equal (Helmholtz reciprocity in a basis whose
/// patches are used for both axes).
fn reciprocity(m: &Matrix) -> Reciprocity {
    let n = m.ninc();
    let fmax = m.data.iter().copied().fold(0.0f64, f64::max);
    let floor = 1e-6 * fmax;
    let (mut lo, mut hi, mut sum, mut pairs) = (f64::INFINITY, 0.0f64, 0.0, 0usize);
    for o in 0..n {
        for i in o + 1..n {
            let (a, b) = (m.get(o, i), m.get(i, o));
            if a.abs().max(b.abs()) <= floor {
                continue;
            }
            let mean = 0.5 * (a.abs() + b.abs());
            let e = 100.0 * (a - b).abs() / mean;
            lo = lo.min(e);
            hi = hi.max(e);
            sum += e;
            pairs += 1;
        }
    }
    if pairs == 0 {
        return Reciprocity { min_pct: 0.0, avg_pct: 0.0, max_pct: 0.0, pairs: 0 };
    }
    Reciprocity { min_pct: lo, avg_pct: sum / pairs as f64, max_pct: hi, pairs }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{self, KLEMS_FULL};

    fn comp(m: Matrix) -> Component {
        Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m }
    }

    #[test]
    fn constant_matrix_gives_tau_everywhere() {
        let b = basis::standard(KLEMS_FULL);
        let mut m = Matrix::zeros(b.clone(), b);
        m.data.iter_mut().for_each(|v| *v = 0.6 / PI);
        let r = analyse(&comp(m), &Options::default());
        assert!(r.hemispherical.iter().all(|t| (t - 0.6).abs() < 1e-12));
        assert!((r.lambertian - 0.6).abs() < 1e-12);
        let rc = r.reciprocity.unwrap();
        assert_eq!(rc.max_pct, 0.0);
        assert!(r.energy_violations.is_empty());
    }

    #[test]
    fn violations_and_negatives() {
        let b = basis::standard(KLEMS_FULL);
        let mut m = Matrix::zeros(b.clone(), b.clone());
        for i in 0..b.len() {
            m.set(i, i, 0.9 / b.proj_solid_angle(i));
        }
        m.set(3, 7, 2.0 / b.proj_solid_angle(3)); // column 7 now transmits 2.9
        m.set(5, 9, -0.01);
        m.set(6, 9, -0.02);
        let r = analyse(&comp(m.clone()), &Options::default());
        assert_eq!(r.energy_violations.len(), 1);
        assert_eq!(r.energy_violations[0].0, 7);
        assert!((r.energy_violations[0].1 - 2.9).abs() < 1e-12);
        assert_eq!(r.negative_values, 2);
        assert_eq!(r.most_negative, -0.02);
        let expect9 = 0.9 - 0.01 * b.proj_solid_angle(5) - 0.02 * b.proj_solid_angle(6);
        assert!((r.hemispherical[9] - expect9).abs() < 1e-12);
        let rc = analyse(&comp(m), &Options { clamp_negative: true, ..Default::default() });
        assert!((rc.hemispherical[9] - 0.9).abs() < 1e-12);
        assert_eq!(rc.negative_values, 2);
        assert!(r.reciprocity.unwrap().max_pct > 100.0);
    }
}
