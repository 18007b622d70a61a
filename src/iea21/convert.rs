//! Exact, flux-conserving integration of measured cells into angle-basis patches.
//!
//! Cells and patches are both θ-bands × φ-intervals, so their overlap is again one, and
//! its projected solid angle is exact: Ω = Δφ·(sin²θb − sin²θa)/2. A cell's flux
//! f·Ω(cell) is split among the patches by overlap; f(o) = flux(o)/Ω(o).

use super::reader::Cell;
use crate::basis::Basis;

/// Overlaps thinner than this (degrees) are rounding noise between coincident edges.
const EDGE_EPS: f64 = 1e-9;

/// (sin²b − sin²a)/2 for θ in degrees: the projected solid angle per radian of azimuth.
pub fn band_proj(a_deg: f64, b_deg: f64) -> f64 {
    let (sa, sb) = (a_deg.to_radians().sin(), b_deg.to_radians().sin());
    0.5 * (sb * sb - sa * sa)
}

/// Length (degrees) of the intersection of two φ arcs of width ≤ 360°.
pub fn arc_overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    let (wa, wb) = (a1 - a0, b1 - b0);
    if wa >= 360.0 - EDGE_EPS {
        return wb.min(360.0);
    }
    if wb >= 360.0 - EDGE_EPS {
        return wa;
    }
    let shift = 360.0 * ((a0 - b0) / 360.0).floor();
    let mut total = 0.0;
    for turn in -1..=2 {
        let s = shift + 360.0 * turn as f64;
        let o = a1.min(b1 + s) - a0.max(b0 + s);
        if o > EDGE_EPS {
            total += o;
        }
    }
    total
}

/// Projected solid angle of the intersection of two θ × φ boxes (degrees).
pub fn box_overlap(t: (f64, f64), p: (f64, f64), u: (f64, f64), q: (f64, f64)) -> f64 {
    let (a, b) = (t.0.max(u.0), t.1.min(u.1));
    if b - a <= EDGE_EPS {
        return 0.0;
    }
    let dphi = arc_overlap(p.0, p.1, q.0, q.1);
    if dphi <= 0.0 {
        return 0.0;
    }
    band_proj(a, b) * dphi.to_radians()
}

/// Adds each measured cell's flux into `flux` (one entry per patch of `rows`). Cells are in
/// the measurement frame; the BSDF frame has θ'' = 180° − θ2, φ'' = 180° − φ2.
pub fn integrate_cells(cells: &[Cell], rows: &Basis, flux: &mut [f64]) {
    for c in cells {
        if c.value == 0.0 {
            continue;
        }
        let t = (180.0 - c.t1, 180.0 - c.t0);
        let p = if c.is_full_circle() {
            (0.0, 360.0)
        } else {
            (180.0 - c.p1, 180.0 - c.p0)
        };
        for band in rows.bands() {
            if band.tmax <= t.0 + EDGE_EPS || band.tmin >= t.1 - EDGE_EPS {
                continue;
            }
            let n = band.nphis;
            let w = 360.0 / n as f64;
            let th = (band.tmin, band.tmax);
            if n == 1 || p.1 - p.0 >= 360.0 - EDGE_EPS {
                for k in 0..n {
                    let o = box_overlap(t, p, th, (w * (k as f64 - 0.5), w * (k as f64 + 0.5)));
                    flux[band.first + k] += c.value * o;
                }
                continue;
            }
            // Only the patches the arc can touch, each once: `arc_overlap` already counts
            // both ends of an arc that wraps around onto the same patch.
            let k0 = (p.0 / w + 0.5).floor() as i64;
            let k1 = (p.1 / w + 0.5).floor() as i64;
            for kk in k0..k0 + (k1 - k0 + 1).min(n as i64) {
                let k = kk.rem_euclid(n as i64) as usize;
                let q = (w * (k as f64 - 0.5), w * (k as f64 + 0.5));
                let o = box_overlap(t, p, th, q);
                flux[band.first + k] += c.value * o;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs() {
        assert!((arc_overlap(-2.5, 2.5, 355.0, 360.0) - 2.5).abs() < 1e-12);
        assert!((arc_overlap(350.0, 370.0, 0.0, 5.0) - 5.0).abs() < 1e-12);
        assert_eq!(arc_overlap(0.0, 5.0, 5.0, 10.0), 0.0);
        assert!((arc_overlap(0.0, 360.0, 10.0, 30.0) - 20.0).abs() < 1e-12);
        assert!((arc_overlap(-10.0, 10.0, -370.0, -350.0) - 20.0).abs() < 1e-12);
    }
}
