//! The exact irradiance from a patch-wise output: closed form in r, adaptive Simpson in ψ.

use super::Window;
use crate::basis::Basis;
use crate::reference::{V3, dot, scale, sub};

/// E(P) for a patch-wise output, patch by patch and exactly up to the quadrature in one angle.
///
/// Seen from P (height h above the window plane, foot F), the points of the window whose
/// direction to P has θ in [a, b) lie on the annulus r in [h tan a, h tan b) around F, and
/// those with azimuth φ on the half-line from F at ψ = φ − 180°. So a patch's part of the
/// window is a polar rectangle cut by the (convex) polygon, and in polar coordinates the
/// integrand h (c0 + c1 r) r / (h² + r²)² (c0 + c1 r = n·(Q − P), kept > 0) has a closed-form
/// integral in r. What is left, the integral in ψ, is done by adaptive Simpson to `tol`
/// (relative to the window's whole projected solid angle).
pub(super) fn patch_irradiance(window: &Window, basis: &Basis, radiance: &[f64], p: V3, n: V3, tol: f64) -> f64 {
    let Some(polar) = Polar::new(window, p, n) else {
        return 0.0;
    };
    let scale_abs = crate::reference::projected_solid_angle(&window.polygon, p, n) * radiance.iter().cloned().fold(0.0, f64::max);
    if scale_abs.is_nan() || scale_abs <= 0.0 {
        return 0.0;
    }
    let mut total = 0.0;
    for (o, &l) in radiance.iter().enumerate().take(basis.len()) {
        if l == 0.0 {
            continue;
        }
        polar.add_patch(basis, o, l, tol * scale_abs / l, &mut total);
    }
    total
}

/// The window in polar coordinates around the foot F of P, and P's height and normal.
struct Polar {
    poly: Vec<[f64; 2]>,
    h: f64,
    h2: f64,
    /// n·(Q − P) = c0 + c1 r with c1 = nx cosψ + ny sinψ.
    c0: f64,
    nx: f64,
    ny: f64,
    /// The polygon's extent around F: distances and the angles of its vertices (the
    /// breakpoints of its r-interval).
    rmin: f64,
    rmax: f64,
    vertex_angles: Vec<f64>,
}

impl Polar {
    /// `None` when P is not in front of the window.
    fn new(window: &Window, p: V3, n: V3) -> Option<Polar> {
        let (fx, fy, fz) = (window.frame.x, window.frame.y, window.frame.z);
        let h = dot(sub(p, window.polygon[0]), fz);
        if h.is_nan() || h <= 0.0 {
            return None;
        }
        let foot = sub(p, scale(fz, h));
        let poly: Vec<[f64; 2]> = window.polygon.iter().map(|v| [dot(sub(*v, foot), fx), dot(sub(*v, foot), fy)]).collect();
        let c0 = -h * dot(n, fz);
        let (nx, ny) = (dot(n, fx), dot(n, fy));
        let rmax = poly.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
        let inside = |q: [f64; 2]| {
            (0..poly.len()).all(|k| {
                let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= 0.0
            })
        };
        let rmin = if inside([0.0, 0.0]) {
            0.0
        } else {
            (0..poly.len())
                .map(|k| {
                    let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                    let ab = [b[0] - a[0], b[1] - a[1]];
                    let t = (-(a[0] * ab[0] + a[1] * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
                    (a[0] + t * ab[0]).hypot(a[1] + t * ab[1])
                })
                .fold(f64::INFINITY, f64::min)
        };
        let vertex_angles: Vec<f64> = poly.iter().map(|v| v[1].atan2(v[0])).collect();
        Some(Polar { poly, h, h2: h * h, c0, nx, ny, rmin, rmax, vertex_angles })
    }

    /// The ray from F at angle ψ meets the polygon for t in [t0, t1].
    fn chord(&self, psi: f64) -> Option<(f64, f64)> {
        let poly = &self.poly;
        let e = [psi.cos(), psi.sin()];
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let ab = [b[0] - a[0], b[1] - a[1]];
            let alpha = ab[0] * e[1] - ab[1] * e[0];
            let beta = ab[0] * a[1] - ab[1] * a[0];
            // inside: alpha t >= beta... in the form cross(ab, t e - a) >= 0
            if alpha > 0.0 {
                t0 = t0.max(beta / alpha);
            } else if alpha < 0.0 {
                t1 = t1.min(beta / alpha);
            } else if beta > 0.0 {
                return None;
            }
        }
        (t1 > t0).then_some((t0, t1))
    }

    /// Primitives in r of h r / (h² + r²)² and h r² / (h² + r²)², over h.
    fn prim_a(&self, r: f64) -> f64 {
        if r.is_infinite() { 0.0 } else { -0.5 / (self.h2 + r * r) }
    }
    fn prim_b(&self, r: f64) -> f64 {
        let (h, h2) = (self.h, self.h2);
        if r.is_infinite() { std::f64::consts::FRAC_PI_4 / h } else { 0.5 * (r / h).atan() / h - 0.5 * r / (h2 + r * r) }
    }

    /// The integral in r over [ra, rb] along the ray at ψ.
    fn integrand(&self, psi: f64, ra: f64, rb: f64) -> f64 {
        let (h, c0) = (self.h, self.c0);
        let Some((t0, t1)) = self.chord(psi) else { return 0.0 };
        let (mut r1, mut r2) = (t0.max(ra), t1.min(rb));
        let c1 = self.nx * psi.cos() + self.ny * psi.sin();
        if c1 > 0.0 {
            r1 = r1.max(-c0 / c1);
        } else if c1 < 0.0 {
            r2 = r2.min(-c0 / c1);
        } else if c0 <= 0.0 {
            return 0.0;
        }
        if r2.is_nan() || r1.is_nan() || r2 <= r1 {
            return 0.0;
        }
        h * (c0 * (self.prim_a(r2) - self.prim_a(r1)) + c1 * (self.prim_b(r2) - self.prim_b(r1)))
    }

    /// Adds patch `o`'s part, `l` times its projected solid angle seen through the window, to
    /// `total` panel by panel (the order of the sums is that of the results on record).
    fn add_patch(&self, basis: &Basis, o: usize, l: f64, eps: f64, total: &mut f64) {
        let h = self.h;
        let b = basis.bounds(o);
        let (ra, rb) = (h * b.theta0.to_radians().tan(), if b.theta1 >= 90.0 { f64::INFINITY } else { h * b.theta1.to_radians().tan() });
        if rb <= self.rmin || ra >= self.rmax {
            return;
        }
        let (p0, p1) = if b.theta0 == 0.0 { (-std::f64::consts::PI, std::f64::consts::PI) } else { ((b.phi0 - 180.0).to_radians(), (b.phi1 - 180.0).to_radians()) };
        let integrand = |psi: f64| self.integrand(psi, ra, rb);
        // Pieces between the vertex angles that fall in [p0, p1].
        let mut cuts = vec![p0, p1];
        for &va in &self.vertex_angles {
            for k in -2..=2 {
                let a = va + 2.0 * std::f64::consts::PI * k as f64;
                if a > p0 && a < p1 {
                    cuts.push(a);
                }
            }
        }
        cuts.sort_by(|a, b| a.total_cmp(b));
        for w in cuts.windows(2) {
            let (a, c) = (w[0], w[1]);
            if c - a < 1e-15 {
                continue;
            }
            // Eight starting panels so that a thin sliver of the window is not stepped over.
            let m = 8;
            for k in 0..m {
                let (x0, x1) = (a + (c - a) * k as f64 / m as f64, a + (c - a) * (k + 1) as f64 / m as f64);
                let (f0, f1, fm) = (integrand(x0), integrand(x1), integrand(0.5 * (x0 + x1)));
                let tol = Tol { eps: eps * (x1 - x0) / (2.0 * std::f64::consts::PI), depth: 16 };
                *total += l * simpson(&integrand, [x0, x1], [f0, fm, f1], tol);
            }
        }
    }
}

/// How close adaptive Simpson must get, and how deep it may split.
#[derive(Clone, Copy)]
pub(super) struct Tol {
    pub(super) eps: f64,
    pub(super) depth: u32,
}

/// Adaptive Simpson on [a, b] given f at a, the middle and b.
fn simpson(f: &dyn Fn(f64) -> f64, [a, b]: [f64; 2], [fa, fm, fb]: [f64; 3], tol: Tol) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (f(0.5 * (a + m)), f(0.5 * (m + b)));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    let left = (m - a) / 6.0 * (fa + 4.0 * lm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * rm + fb);
    if tol.depth == 0 || (left + right - whole).abs() <= 15.0 * tol.eps {
        return left + right + (left + right - whole) / 15.0;
    }
    let half = Tol { eps: 0.5 * tol.eps, depth: tol.depth - 1 };
    simpson(f, [a, m], [fa, lm, fm], half) + simpson(f, [m, b], [fm, rm, fb], half)
}
