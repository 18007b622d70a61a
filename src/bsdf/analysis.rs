//! What a matrix does with light: hemispherical transmittance per incidence, energy
//! conservation, negative values, symmetry within a block, and reciprocity across blocks
//! as upstream checkBSDF defines it ([`file_reciprocity`], [`reverse`]).

use super::{BsdfFile, Component, Direction, Matrix, Wavelength};
use crate::basis::Basis;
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

/// Symmetry statistics of a square matrix in one basis (`symmetry` of [`Report`]), or
/// reciprocity statistics between blocks ([`FileReciprocity`]); see each for the formula.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reciprocity {
    /// Per pair, in %: for `symmetry`, |f(o,i) − f(i,o)| / ((f(o,i) + f(i,o)) / 2) over the
    /// pairs o ≠ i where either value is above 1e-6 of the matrix maximum; for
    /// [`FileReciprocity`], checkBSDF's |a − b| / (max(a, b) + 1e-6).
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
    /// π · [`lambertian_part`]: what upstream `checkBSDF` reports as "Lambertian" (0 when
    /// π · the smallest value is below 1 %).
    pub lambertian: f64,
    /// Columns with τ > 1 + tolerance, with their τ.
    pub energy_violations: Vec<(usize, f64)>,
    /// f(o, i) against f(i, o) inside this block, for a square matrix with the same basis on
    /// both axes. Not what checkBSDF calls reciprocity (that is [`file_reciprocity`]).
    pub symmetry: Option<Reciprocity>,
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
    let energy_violations =
        hemispherical.iter().enumerate().filter(|(_, t)| **t > 1.0 + opts.tolerance).map(|(i, t)| (i, *t)).collect();
    let symmetry = (m.cols.same_definition(&m.rows) && m.cols.name() == m.rows.name()).then(|| symmetry(m));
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
        lambertian: PI * lambertian_part(m0),
        energy_violations,
        symmetry,
    }
}

/// f(o, i) against f(i, o): for a reflection, or a transmission through a sample that is
/// the same seen from both sides, these are equal (Helmholtz reciprocity in a basis whose
/// patches are used for both axes).
fn symmetry(m: &Matrix) -> Reciprocity {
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

/// For every patch of `b`, the patches its 180° rotation about the normal covers, with the
/// fraction of it in each (one patch where the band has an even count, halves otherwise).
fn rotated_patches(b: &Basis) -> Vec<Vec<(usize, f64)>> {
    let mut out = Vec::with_capacity(b.len());
    for band in b.bands() {
        let n = band.nphis;
        for k in 0..n {
            out.push(if n % 2 == 0 || n == 1 {
                vec![(band.first + (k + n / 2) % n, 1.0)]
            } else {
                vec![(band.first + (k + n / 2) % n, 0.5), (band.first + (k + n / 2 + 1) % n, 0.5)]
            });
        }
    }
    out
}

/// The block that the reversed light paths see: f'(o, i) = f(R i, R o), R the rotation by
/// 180° about the normal, in `m`'s bases swapped (columns of f' = rows of f).
///
/// This is upstream's reciprocity: `Transmission Front` from `Transmission Back` (and back),
/// and a reflection from itself. Checked with checkBSDF on Klems files: blocks related so
/// have "Reciprocity Error" 0.0 %, the plain transpose 38 % (docs/bsdf-files.md).
pub fn reverse(m: &Matrix) -> Matrix {
    let (rc, rr) = (rotated_patches(&m.cols), rotated_patches(&m.rows));
    // f' has rows in m.cols and columns in m.rows.
    let mut out = Matrix::zeros(m.rows.clone(), m.cols.clone());
    for (o, ro) in rc.iter().enumerate() {
        for (i, ri) in rr.iter().enumerate() {
            let mut v = 0.0;
            for &(a, wa) in ri {
                for &(b, wb) in ro {
                    v += wa * wb * m.get(a, b);
                }
            }
            out.set(o, i, v);
        }
    }
    out
}

/// `reverse(b)` in the bases of `a` (rebinned when they differ).
fn reversed_like(a: &Matrix, b: &Matrix) -> Matrix {
    let r = reverse(b);
    if r.cols.same_definition(&a.cols) && r.rows.same_definition(&a.rows) {
        r
    } else {
        super::rebin(&r, a.cols.clone(), a.rows.clone())
    }
}

/// Below this a value takes no part in checkBSDF's reciprocity statistic (both values of a
/// pair must exceed it; sr⁻¹). Measured: 0.99e-4 never counts, 1.3e-4 always, 1e-4 itself
/// (just below in float) on some pairs only (docs/bsdf-files.md).
pub const PAIR_FLOOR: f64 = 1e-4;
/// checkBSDF divides by max(a, b) + 1e-6 (measured: 1.2e-4 against 1.2e-3 gives 89.9 %).
const PAIR_EPS: f64 = 1e-6;
/// A block whose largest hemispherical value is at most this counts as missing (checkBSDF
/// prints 0 0 0): measured between 0.099991 % and 0.100065 %.
pub const BLOCK_FLOOR: f64 = 1e-3;
/// Upstream splits the smallest value off as a Lambertian part only when π × it reaches 1 %
/// ("Lambertian" 0.0 below): measured between π·min = 0.0099996 and 0.0099997.
const LAMBERTIAN_FLOOR: f64 = 0.009_999_65;

/// The part of a block that upstream splits off as Lambertian (sr⁻¹): its smallest value,
/// negatives taken as 0, when π × that is at least 1 %; else 0 (the block stays whole).
pub fn lambertian_part(m: &Matrix) -> f64 {
    let min = m.data.iter().copied().fold(f64::INFINITY, f64::min).max(0.0);
    if min.is_finite() && PI * min >= LAMBERTIAN_FLOOR { min } else { 0.0 }
}

/// The running min / mean / max of checkBSDF's per-pair error.
#[derive(Default)]
pub(crate) struct PairStats {
    lo: f64,
    hi: f64,
    sum: f64,
    pairs: usize,
}

impl PairStats {
    /// |a − b| / (max(a, b) + 1e-6) in %, for a pair whose values both exceed the floor.
    pub(crate) fn add(&mut self, a: f64, b: f64) {
        if a <= PAIR_FLOOR || b <= PAIR_FLOOR {
            return;
        }
        let e = 100.0 * (a - b).abs() / (a.max(b) + PAIR_EPS);
        self.lo = if self.pairs == 0 { e } else { self.lo.min(e) };
        self.hi = self.hi.max(e);
        self.sum += e;
        self.pairs += 1;
    }
    pub(crate) fn finish(&self) -> Reciprocity {
        if self.pairs == 0 {
            return Reciprocity { min_pct: 0.0, avg_pct: 0.0, max_pct: 0.0, pairs: 0 };
        }
        Reciprocity { min_pct: self.lo, avg_pct: self.sum / self.pairs as f64, max_pct: self.hi, pairs: self.pairs }
    }
}

/// Largest hemispherical value of a block, negatives as 0 (for [`BLOCK_FLOOR`]).
fn max_hemispherical(m: &Matrix) -> f64 {
    let mut c = m.clone();
    clamp_negative(&mut c);
    hemispherical(&c).into_iter().fold(0.0, f64::max)
}

/// Helmholtz reciprocity across a file's blocks, as checkBSDF's "Reciprocity Error" table:
/// transmission front against back, each reflection against itself. `None` where a block is
/// missing; `pairs` 0 where no pair counts (checkBSDF prints 0 0 0 for both).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FileReciprocity {
    pub transmission: Option<Reciprocity>,
    pub reflection_front: Option<Reciprocity>,
    pub reflection_back: Option<Reciprocity>,
}

/// Upstream's matrix case, found by experiment (docs/bsdf-files.md, "checkBSDF's
/// definition"): every patch pair (o, i) of the block, weighted alike, the front value
/// f(o, i) as written against the reversed path's value in the back block with the back's
/// Lambertian part ([`lambertian_part`]) replaced by the front's. A reflection is compared
/// with itself reversed, so its Lambertian part cancels.
pub fn file_reciprocity(file: &BsdfFile, w: Wavelength) -> FileReciprocity {
    let get = |d| file.component(d, w).map(|c| &c.matrix);
    let pairs = |a: &Matrix, b: &Matrix, shift: f64| {
        let mut st = PairStats::default();
        if max_hemispherical(a) > BLOCK_FLOOR && max_hemispherical(b) > BLOCK_FLOOR {
            let br = reversed_like(a, b);
            for (x, y) in a.data.iter().zip(&br.data) {
                st.add(*x, y.max(0.0) + shift);
            }
        }
        st.finish()
    };
    let transmission = match (get(Direction::TransmissionFront), get(Direction::TransmissionBack)) {
        (Some(f), Some(b)) => Some(pairs(f, b, lambertian_part(f) - lambertian_part(b))),
        _ => None,
    };
    let refl = |d| get(d).map(|r| pairs(r, r, 0.0));
    FileReciprocity {
        transmission,
        reflection_front: refl(Direction::ReflectionFront),
        reflection_back: refl(Direction::ReflectionBack),
    }
}

/// A tensor-tree file's table, computed on the trees themselves (checkBSDF samples its own
/// pseudo-random direction pairs there): n² incident × n² outgoing directions at the cell
/// centres of the Shirley–Chiu squares (uniform in projected solid angle), each value
/// against the reversed path's, as written (upstream compares whole tree values, Lambertian
/// part included: measured, docs/bsdf-files.md). A transmission block the file lacks is not
/// compared (checkBSDF prints 0 0 0): made from the other by reciprocity, it would agree by
/// construction.
pub fn tree_reciprocity(t: &super::ttree::TreeFile, n: usize) -> FileReciprocity {
    let get = |d| t.block(d);
    let same = |d| get(d).map(|b| tree_pairs(b, b, d == Direction::ReflectionBack, n));
    FileReciprocity {
        transmission: match (get(Direction::TransmissionFront), get(Direction::TransmissionBack)) {
            (Some(f), Some(b)) => Some(tree_pairs(f, b, false, n)),
            _ => None,
        },
        reflection_front: same(Direction::ReflectionFront),
        reflection_back: same(Direction::ReflectionBack),
    }
}

/// `fwd` at (in, out) against `rev` at (out, in), Radiance's vectors (in towards the source):
/// for transmission in below the surface and out above (the front tree's own case), for a
/// reflection both above (`up`) or both below. Directions are the cell centres of the tree's
/// own coordinates: an n × n grid of the square for each of in and out, except the incidence
/// of an isotropic tree, n steps of its radial coordinate (uniform in sin θ).
fn tree_pairs(fwd: &super::ttree::TreeBlock, rev: &super::ttree::TreeBlock, up: bool, n: usize) -> Reciprocity {
    let transmission = matches!(fwd.direction, Direction::TransmissionFront | Direction::TransmissionBack);
    let (s_in, s_out) = if transmission { (-1.0, 1.0) } else if up { (1.0, 1.0) } else { (-1.0, -1.0) };
    let cell = |k: usize, s: f64| {
        let d = super::ttree::square_to_disk(((k / n) as f64 + 0.5) / n as f64, ((k % n) as f64 + 0.5) / n as f64);
        [d[0], d[1], s * (1.0 - d[0] * d[0] - d[1] * d[1]).max(0.0).sqrt()]
    };
    let ins: Vec<[f64; 3]> = if fwd.tree.ndim == 3 {
        (0..n)
            .map(|k| {
                let r = 1.0 - (k as f64 + 0.5) / n as f64;
                [r, 0.0, s_in * (1.0 - r * r).max(0.0).sqrt()]
            })
            .collect()
    } else {
        (0..n * n).map(|k| cell(k, s_in)).collect()
    };
    let outs: Vec<[f64; 3]> = (0..n * n).map(|k| cell(k, s_out)).collect();
    let mut st = PairStats::default();
    for &i in &ins {
        for &o in &outs {
            st.add(super::ttree::eval(fwd, i, o), super::ttree::eval(rev, o, i));
        }
    }
    st.finish()
}

/// How far the two transmission blocks disagree about light coming in, in hemispherical
/// terms: `Transmission Front` against the reversed `Transmission Back` (what upstream's BSDF
/// material uses for light entering the room, shared/docs/findings.md §3).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockDisagreement {
    /// τ(i) of the front block and of the reversed back block, per front column.
    pub tau_front: Vec<f64>,
    pub tau_back: Vec<f64>,
    /// Largest |τ_back(i) − τ_front(i)| and its column.
    pub max_abs: f64,
    pub max_at: usize,
    /// Diffuse transmittance under a uniform sky, Σ τ(i) Ω(i) / π, both ways.
    pub uniform_front: f64,
    pub uniform_back: f64,
}

impl BlockDisagreement {
    /// (uniform_back − uniform_front) / uniform_front in % (0 when nothing is transmitted).
    pub fn uniform_pct(&self) -> f64 {
        if self.uniform_front > 0.0 { 100.0 * (self.uniform_back / self.uniform_front - 1.0) } else { 0.0 }
    }
    /// More than a few percent: 3 % under a uniform sky or 0.03 for some incidence.
    pub fn significant(&self) -> bool {
        self.uniform_pct().abs() > 3.0 || self.max_abs > 0.03
    }
    /// One sentence for a warning.
    pub fn describe(&self, cols: &Basis) -> String {
        let (t, p) = cols.centre_angles(self.max_at);
        format!(
            "'Transmission Front' and 'Transmission Back' disagree: under a uniform sky the front block transmits {:.4}, the back block (what Radiance's BSDF material uses for light entering) {:.4} ({:+.1} %); at incidence theta {t:.0} phi {p:.0} {:.4} against {:.4}",
            self.uniform_front,
            self.uniform_back,
            self.uniform_pct(),
            self.tau_front[self.max_at],
            self.tau_back[self.max_at]
        )
    }
}

/// `None` unless the file has both visible transmission blocks.
pub fn block_disagreement(file: &BsdfFile) -> Option<BlockDisagreement> {
    let f = &file.component(Direction::TransmissionFront, Wavelength::Visible)?.matrix;
    let b = &file.component(Direction::TransmissionBack, Wavelength::Visible)?.matrix;
    let clamp = |m: &Matrix| {
        let mut m = m.clone();
        clamp_negative(&mut m);
        m
    };
    let f = clamp(f);
    let br = reversed_like(&f, &clamp(b));
    let (tf, tb) = (hemispherical(&f), hemispherical(&br));
    let w = f.cols.proj_solid_angles();
    let uni = |t: &[f64]| t.iter().zip(&w).map(|(t, w)| t * w).sum::<f64>() / PI;
    let (mut max_abs, mut max_at) = (0.0, 0);
    for (i, (a, b)) in tf.iter().zip(&tb).enumerate() {
        if (a - b).abs() > max_abs {
            max_abs = (a - b).abs();
            max_at = i;
        }
    }
    Some(BlockDisagreement { uniform_front: uni(&tf), uniform_back: uni(&tb), tau_front: tf, tau_back: tb, max_abs, max_at })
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
        let rc = r.symmetry.unwrap();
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
        assert!(r.symmetry.unwrap().max_pct > 100.0);
    }

    #[test]
    fn reverse_of_reverse_is_identity_and_matches_upstream_rule() {
        let b = basis::standard(KLEMS_FULL);
        let mut m = Matrix::zeros(b.clone(), b.clone());
        for (k, v) in m.data.iter_mut().enumerate() {
            *v = 0.01 + ((k * 7919) % 101) as f64 / 100.0;
        }
        let r = reverse(&m);
        assert_eq!(reverse(&r).data, m.data);
        // Band 1 (8 patches, indices 1..=8): R maps patch 1 to 5.
        assert_eq!(r.get(2, 3), m.get(7, 6));
        let file = BsdfFile {
            components: vec![
                Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m.clone() },
                Component { direction: Direction::TransmissionBack, wavelength: Wavelength::Visible, matrix: r },
            ],
            ..Default::default()
        };
        let rc = file_reciprocity(&file, Wavelength::Visible);
        assert_eq!(rc.transmission.unwrap().max_pct, 0.0);
        assert!(rc.reflection_front.is_none());
        let d = block_disagreement(&file).unwrap();
        assert!(d.max_abs < 1e-12 && !d.significant());
    }
}
