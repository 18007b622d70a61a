//! Exact, flux-conserving change of the angle bases of a matrix.
//!
//! Overlaps are computed analytically: the projected solid angle of
//! [a,b)×[p,q) ∩ [c,d)×[r,s) (θ × φ) is ½(sin²θhi − sin²θlo) · (φ overlap in radians).
//!
//! - Rows (outgoing): flux is conserved, f'(O, i) = Σ_o f(o, i) Ω(o ∩ O) / Ω(O), so
//!   Σ_O f'(O, i) Ω(O) = Σ_o f(o, i) Ω(o) for every incidence.
//! - Columns (incidence): a new column is the projected-solid-angle-weighted average of the
//!   old columns it overlaps, f'(·, I) = Σ_i f(·, i) Ω(i ∩ I) / Ω(I).

use super::Matrix;
use crate::basis::Basis;
use std::sync::Arc;

/// The matrix in new column and row bases.
pub fn rebin(m: &Matrix, cols: Arc<Basis>, rows: Arc<Basis>) -> Matrix {
    let ninc = m.ninc();
    // Rows first: nout' × ninc.
    let row_map = if same(&m.rows, &rows) { None } else { Some(overlaps(&m.rows, &rows)) };
    let tmp: Vec<f64> = match &row_map {
        None => m.data.clone(),
        Some(map) => {
            let mut t = vec![0.0; rows.len() * ninc];
            let omega_new = rows.proj_solid_angles();
            for (o, list) in map.iter().enumerate() {
                let src = &m.data[o * ninc..(o + 1) * ninc];
                for &(nw, w) in list {
                    let k = w / omega_new[nw];
                    let dst = &mut t[nw * ninc..(nw + 1) * ninc];
                    for (d, s) in dst.iter_mut().zip(src) {
                        *d += k * s;
                    }
                }
            }
            t
        }
    };
    let nout_new = rows.len();
    let data = if same(&m.cols, &cols) {
        tmp
    } else {
        let map = overlaps(&m.cols, &cols);
        let omega_new = cols.proj_solid_angles();
        let ninc_new = cols.len();
        let mut d = vec![0.0; nout_new * ninc_new];
        for o in 0..nout_new {
            let src = &tmp[o * ninc..(o + 1) * ninc];
            let dst = &mut d[o * ninc_new..(o + 1) * ninc_new];
            for (i, list) in map.iter().enumerate() {
                let s = src[i];
                if s == 0.0 {
                    continue;
                }
                for &(nw, w) in list {
                    dst[nw] += s * w / omega_new[nw];
                }
            }
        }
        d
    };
    Matrix { cols, rows, data }
}

fn same(a: &Basis, b: &Basis) -> bool {
    a.same_definition(b)
}

/// For every patch of `from`, the patches of `to` it overlaps with the projected solid
/// angle of the overlap.
pub fn overlaps(from: &Basis, to: &Basis) -> Vec<Vec<(usize, f64)>> {
    let mut out = vec![Vec::new(); from.len()];
    for fb in from.bands() {
        for tb in to.bands() {
            let lo = fb.tmin.max(tb.tmin);
            let hi = fb.tmax.min(tb.tmax);
            if hi <= lo {
                continue;
            }
            let radial = 0.5 * (sin2(hi) - sin2(lo));
            for kf in 0..fb.nphis {
                let (p0, p1) = arc(kf, fb.nphis);
                for kt in 0..tb.nphis {
                    let (r0, r1) = arc(kt, tb.nphis);
                    let d = arc_overlap(p0, p1, r0, r1);
                    if d > 0.0 {
                        out[fb.first + kf].push((tb.first + kt, radial * d.to_radians()));
                    }
                }
            }
        }
    }
    out
}

/// Azimuth interval of patch k of a band with n patches (the cap is the full circle).
fn arc(k: usize, n: usize) -> (f64, f64) {
    if n == 1 {
        return (-180.0, 180.0);
    }
    let w = 360.0 / n as f64;
    let c = w * k as f64;
    (c - 0.5 * w, c + 0.5 * w)
}

/// Length (degrees) of the intersection of arcs [a0, a1) and [b0, b1) on the circle.
fn arc_overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    let mut d = 0.0;
    for turn in [-360.0, 0.0, 360.0] {
        let lo = a0.max(b0 + turn);
        let hi = a1.min(b1 + turn);
        if hi > lo {
            d += hi - lo;
        }
    }
    d
}

fn sin2(deg: f64) -> f64 {
    let s = deg.to_radians().sin();
    s * s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{self, EPFL_5DEG, EPFL_TREGENZA, KLEMS_FULL, KLEMS_HALF};

    #[test]
    fn overlaps_partition_each_patch() {
        let names = [KLEMS_FULL, KLEMS_HALF, EPFL_TREGENZA, EPFL_5DEG];
        for a in names {
            for b in names {
                let (fa, fb) = (basis::standard(a), basis::standard(b));
                let map = overlaps(&fa, &fb);
                let wa = fa.proj_solid_angles();
                let mut cover = vec![0.0; fb.len()];
                for (i, list) in map.iter().enumerate() {
                    let s: f64 = list.iter().map(|x| x.1).sum();
                    assert!((s - wa[i]).abs() < 1e-12 * wa[i].max(1e-3), "{a}->{b} patch {i}: {s} vs {}", wa[i]);
                    for &(j, w) in list {
                        cover[j] += w;
                    }
                }
                for (j, c) in cover.iter().enumerate() {
                    let w = fb.proj_solid_angle(j);
                    assert!((c - w).abs() < 1e-12 * w.max(1e-3), "{a}->{b} target {j}: {c} vs {w}");
                }
            }
        }
    }

    #[test]
    fn arc_wrap() {
        assert_eq!(arc_overlap(-2.5, 2.5, 355.0, 365.0), 5.0);
        assert_eq!(arc_overlap(-2.5, 2.5, 357.5, 362.5), 5.0);
        assert_eq!(arc_overlap(0.0, 10.0, 355.0, 365.0), 5.0);
        assert_eq!(arc_overlap(-180.0, 180.0, 170.0, 190.0), 20.0);
        assert_eq!(arc_overlap(-180.0, 180.0, -180.0, 180.0), 360.0);
        assert_eq!(arc_overlap(10.0, 20.0, 30.0, 40.0), 0.0);
    }
}
