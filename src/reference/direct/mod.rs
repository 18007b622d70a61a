//! A window's direct light into a room, exactly.
//!
//! A [`Window`] is a planar convex polygon whose right-hand-rule normal points into the room,
//! with the BSDF frame of conventions.md §1 (z = normal, x = normalize(up × z), y = z × x).
//! An [`Emitter`] is a window with the radiance it sends into the room in each direction:
//!
//! - a matrix window: L(o) = Σ_i f(o, i) E(i) ([`window_radiance`]) with E(i) the light
//!   arriving on the window's outside from incident patch i ([`incident_irradiance`]: the sky
//!   integrated over the patch, plus the sun in its own column or spread as mkillum's `x=i`
//!   spreads it); column i is the patch of the light's propagation direction, row o the patch
//!   of the outgoing direction, both in the BSDF frame (conventions.md §4);
//! - a Lambertian window (constant radiance);
//! - Radiance `glass` seeing a sky: L(d) = T(θ) L_sky(−d), plus the sun as a parallel beam.
//!
//! [`Emitter::irradiance`] is the view-factor integral E(P) = ∫ L(o(d)) cosθ_w cosθ_s / r² dA
//! over the polygon (midpoint rule on a grid doubled until it changes by less than the
//! tolerance); [`Emitter::picture`] is the radiance seen through each pixel of a perspective
//! view in an otherwise black room.

mod incident;
mod polar;
mod window;

pub use incident::{SunSpread, front_matrix, glass_transmittance, incident_irradiance, window_radiance};
pub use window::Window;

use incident::patch_integral;
use polar::{Tol, patch_irradiance};
use super::sky::{Daylight, SkyModel, Sun};
use super::{Error, V3, add, cross, dot, norm, scale, sub, unit};
use crate::basis::Basis;
use crate::bsdf::Matrix;
use crate::radiance::rpict::View;
use std::sync::Arc;

/// The radiance a window sends into the room, as a function of the outgoing direction.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// The same radiance in every direction.
    Lambertian(f64),
    /// One radiance per patch of `basis` (the BSDF frame's outgoing directions).
    Patches { basis: Arc<Basis>, radiance: Vec<f64> },
    /// Radiance `glass` of transmissivity `tn` in front of `sky`: L(d) = T(θ) L_sky(−d).
    Glass { tn: f64, sky: SkyModel },
}

/// A window and its emission; `sun` is a parallel beam through it (plain glazing only:
/// through a matrix window the sun is in the matrix's columns).
#[derive(Debug, Clone, PartialEq)]
pub struct Emitter {
    pub window: Window,
    pub dist: Distribution,
    /// The sun and the glass transmissivity it passes through.
    pub beam: Option<(Sun, f64)>,
    pub quadrature: Quadrature,
}

/// The grid of the view-factor integral: midpoint cells, `n0` along the longest edge,
/// doubled until the result changes by less than `tol` (relative) or `n_max` is reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadrature {
    pub tol: f64,
    pub n0: usize,
    pub n_max: usize,
}

impl Default for Quadrature {
    fn default() -> Self {
        Quadrature { tol: 1e-4, n0: 64, n_max: 2048 }
    }
}

/// An irradiance and how far it was from the previous grid's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converged {
    pub value: f64,
    /// |last − previous| / |last|.
    pub change: f64,
    /// Cells along the longest edge at the last grid.
    pub n: usize,
}

impl Emitter {
    pub fn new(window: Window, dist: Distribution) -> Emitter {
        Emitter { window, dist, beam: None, quadrature: Quadrature::default() }
    }

    /// A matrix window under `light`: E(i) from the sky (1° cells) and the sun, L(o) through
    /// the matrix.
    pub fn matrix_window(window: Window, m: &Matrix, light: &Daylight, spread: SunSpread) -> Emitter {
        let e = incident_irradiance(&window, &m.cols, light, spread, 1.0);
        let radiance = window_radiance(m, &e);
        Emitter::new(window, Distribution::Patches { basis: m.rows.clone(), radiance })
    }

    /// Radiance `glass` (transmissivity `tn`) under `light`: the sky through it, the sun as a beam.
    pub fn glass_window(window: Window, tn: f64, light: &Daylight) -> Emitter {
        let sky = light.sky.clone().unwrap_or(SkyModel::Constant(0.0));
        let mut e = Emitter::new(window, Distribution::Glass { tn, sky });
        e.beam = light.sun.map(|s| (s, tn));
        e
    }

    /// Radiance leaving the window along the world direction `d` (unit, into the room).
    pub fn radiance(&self, d: V3) -> f64 {
        let local = self.window.frame.to_local(d);
        if local[2] <= 0.0 {
            return 0.0;
        }
        match &self.dist {
            Distribution::Lambertian(l) => *l,
            Distribution::Patches { basis, radiance } => basis.patch_of(local).map_or(0.0, |o| radiance[o]),
            Distribution::Glass { tn, sky } => glass_transmittance(*tn, local[2]) * sky.radiance(scale(d, -1.0)),
        }
    }

    /// The window's exitance into the room (W/m²): ∫ L(d) cosθ dω over the hemisphere (2×2
    /// Gauss cells of `step_deg` in sin²θ and φ, exact per patch for a patch-wise output),
    /// plus the beam's share. Times the area it is the flux the window lets in.
    pub fn exitance(&self, step_deg: f64) -> f64 {
        let beam = self.beam.as_ref().map_or(0.0, |(sun, tn)| {
            let cw = -dot(sun.direction, self.window.normal());
            if cw > 0.0 { sun.normal_irradiance() * glass_transmittance(*tn, cw) * cw } else { 0.0 }
        });
        let diffuse = match &self.dist {
            Distribution::Lambertian(l) => std::f64::consts::PI * l,
            Distribution::Patches { basis, radiance } => radiance.iter().zip(basis.proj_solid_angles()).map(|(l, w)| l * w).sum(),
            Distribution::Glass { .. } => {
                let hemi = Basis::new("hemisphere", &[(0.0, 1), (90.0, 0)]).expect("a valid basis");
                // patch_integral looks toward −p: the light leaving along p comes from −p.
                patch_integral(&self.window, &hemi, 0, step_deg, &|s| self.radiance(scale(s, -1.0)))
            }
        };
        diffuse + beam
    }

    /// Irradiance at `p` on a surface of unit normal `n` (the window's diffuse part by the
    /// view-factor integral, plus the beam where it falls).
    pub fn irradiance(&self, p: V3, n: V3) -> f64 {
        self.irradiance_converged(p, n, self.quadrature).value
    }

    /// [`Emitter::irradiance`] with the convergence it reached.
    pub fn irradiance_converged(&self, p: V3, n: V3, q: Quadrature) -> Converged {
        let mut c = self.diffuse_irradiance(p, n, q);
        c.value += self.beam_irradiance(p, n);
        c
    }

    /// The sun's beam through plain glazing at `p` (0 where the window does not let it fall).
    pub fn beam_irradiance(&self, p: V3, n: V3) -> f64 {
        let Some((sun, tn)) = &self.beam else { return 0.0 };
        let s = sun.direction;
        let cs = dot(n, s);
        let cw = -dot(s, self.window.normal());
        if cs > 0.0 && cw > 0.0 && self.window.hit(p, s).is_some() {
            sun.normal_irradiance() * glass_transmittance(*tn, cw) * cs
        } else {
            0.0
        }
    }

    /// The beam's irradiance on a surface facing `n` wherever it falls (no test of where).
    pub fn beam_irradiance_unshadowed(&self, n: V3) -> f64 {
        let Some((sun, tn)) = &self.beam else { return 0.0 };
        let cs = dot(n, sun.direction);
        let cw = -dot(sun.direction, self.window.normal());
        if cs > 0.0 && cw > 0.0 { sun.normal_irradiance() * glass_transmittance(*tn, cw) * cs } else { 0.0 }
    }

    /// The view-factor integral alone (no beam).
    pub fn diffuse_irradiance(&self, p: V3, n: V3, q: Quadrature) -> Converged {
        if let Distribution::Lambertian(l) = self.dist {
            // Lambert's closed form for a polygon, clipped to the half-space the sensor faces;
            // only the room side of the window emits.
            if dot(sub(p, self.window.polygon[0]), self.window.normal()) <= 0.0 {
                return Converged { value: 0.0, change: 0.0, n: 0 };
            }
            return Converged { value: l * super::projected_solid_angle(&self.window.polygon, p, n), change: 0.0, n: 0 };
        }
        if let Distribution::Patches { basis, radiance } = &self.dist {
            let value = patch_irradiance(&self.window, basis, radiance, p, unit(n), q.tol * 1e-2);
            return Converged { value, change: 0.0, n: 0 };
        }
        self.grid_irradiance(p, n, q)
    }

    /// The view-factor integral on a grid over the window (midpoint cells, doubled until
    /// the change is below `q.tol`): the general method, and a second opinion on the
    /// patch-by-patch one.
    pub fn grid_irradiance(&self, p: V3, n: V3, q: Quadrature) -> Converged {
        let beam = 0.0;
        let mut k = q.n0.max(1);
        let mut prev = self.grid_integral(p, n, k);
        loop {
            let next = self.grid_integral(p, n, 2 * k);
            k *= 2;
            let change = (next - prev).abs() / next.abs().max(1e-300);
            if change < q.tol || 2 * k > q.n_max || next == 0.0 {
                return Converged { value: next + beam, change: if next == 0.0 { 0.0 } else { change }, n: k };
            }
            prev = next;
        }
    }

    /// The view-factor integral of a smooth emission (glass, Lambertian) by adaptive 4 × 4
    /// Gauss–Legendre cubature over the window's pieces: a square of the piece's parameters
    /// is split in four while its rule and its quarters' disagree by more than `tol` × the
    /// window's whole integral (estimated first), down to `depth` levels. Far cheaper than the
    /// midpoint grid for the radiosity's many cell centres; not for a patch-wise output
    /// (discontinuous in direction: [`Emitter::diffuse_irradiance`] is exact there).
    pub fn cubature_irradiance(&self, p: V3, n: V3, tol: f64, depth: u32) -> f64 {
        if dot(sub(p, self.window.polygon[0]), self.window.normal()) <= 0.0 {
            return 0.0;
        }
        let pieces = self.window.pieces();
        let whole: Vec<f64> = pieces.iter().map(|pc| self.gauss_square(p, n, pc, [0.0, 1.0, 0.0, 1.0])).collect();
        let total: f64 = whole.iter().sum();
        let eps = tol * total.abs().max(1e-300);
        pieces.iter().zip(&whole).map(|(pc, w)| self.gauss_adapt(p, n, pc, [0.0, 1.0, 0.0, 1.0], *w, Tol { eps, depth })).sum()
    }

    fn gauss_adapt(&self, p: V3, n: V3, pc: &(V3, V3, V3, bool), sq: [f64; 4], whole: f64, tol: Tol) -> f64 {
        let Tol { eps, depth } = tol;
        let (um, vm) = (0.5 * (sq[0] + sq[1]), 0.5 * (sq[2] + sq[3]));
        let quarters = [[sq[0], um, sq[2], vm], [um, sq[1], sq[2], vm], [sq[0], um, vm, sq[3]], [um, sq[1], vm, sq[3]]];
        let parts: Vec<f64> = quarters.iter().map(|q| self.gauss_square(p, n, pc, *q)).collect();
        let sum: f64 = parts.iter().sum();
        if depth == 0 || (sum - whole).abs() <= eps {
            return sum;
        }
        quarters.iter().zip(&parts).map(|(q, w)| self.gauss_adapt(p, n, pc, *q, *w, Tol { eps: 0.25 * eps, depth: depth - 1 })).sum()
    }

    /// 4 × 4 Gauss–Legendre over the parameter square `sq` = [u0, u1, v0, v1] of a piece.
    fn gauss_square(&self, p: V3, n: V3, pc: &(V3, V3, V3, bool), sq: [f64; 4]) -> f64 {
        const X: [f64; 4] = [0.069_431_844_202_973_7, 0.330_009_478_207_571_9, 0.669_990_521_792_428_1, 0.930_568_155_797_026_3];
        const W: [f64; 4] = [0.173_927_422_568_726_9, 0.326_072_577_431_273_1, 0.326_072_577_431_273_1, 0.173_927_422_568_726_9];
        let (o, eu, ev, tri) = *pc;
        let z = self.window.normal();
        let area = norm(cross(eu, ev)) * (sq[1] - sq[0]) * (sq[3] - sq[2]);
        let mut sum = 0.0;
        for (xa, wa) in X.iter().zip(&W) {
            let u = sq[0] + xa * (sq[1] - sq[0]);
            for (xb, wb) in X.iter().zip(&W) {
                let v = sq[2] + xb * (sq[3] - sq[2]);
                let (q, j) = piece_point(o, eu, ev, tri, u, v);
                if let Some(t) = self.kernel(p, n, z, q, wa * wb * j) {
                    sum += t;
                }
            }
        }
        sum * area
    }

    /// `w` L cos θ_window cos θ_sensor / r² for the light from window point `q` (window
    /// normal `z`) to the sensor at `p` facing `n`; None when either faces away.
    fn kernel(&self, p: V3, n: V3, z: V3, q: V3, w: f64) -> Option<f64> {
        let d = sub(p, q);
        let r2 = dot(d, d);
        let r = r2.sqrt();
        let cw = dot(d, z) / r;
        let cs = -dot(d, n) / r;
        if cw <= 0.0 || cs <= 0.0 {
            return None;
        }
        Some(w * self.radiance(scale(d, 1.0 / r)) * cw * cs / r2)
    }

    fn grid_integral(&self, p: V3, n: V3, k: usize) -> f64 {
        let z = self.window.normal();
        let longest = self.window.pieces().iter().map(|(_, a, b, _)| norm(*a).max(norm(*b))).fold(0.0, f64::max);
        let mut sum = 0.0;
        for (o, eu, ev, tri) in self.window.pieces() {
            let nu = ((k as f64 * norm(eu) / longest).ceil() as usize).max(1);
            let nv = ((k as f64 * norm(ev) / longest).ceil() as usize).max(1);
            let jac = norm(cross(eu, ev)) / (nu * nv) as f64;
            for a in 0..nu {
                let u = (a as f64 + 0.5) / nu as f64;
                for b in 0..nv {
                    let v = (b as f64 + 0.5) / nv as f64;
                    let (q, ju) = piece_point(o, eu, ev, tri, u, v);
                    if let Some(t) = self.kernel(p, n, z, q, 1.0) {
                        sum += t * (jac * ju);
                    }
                }
            }
        }
        sum
    }

    /// Radiance seen through each pixel of a perspective view (`xres` × `yres`, rows from
    /// the top as in a picture, `ss` × `ss` rays per pixel averaged): L of the window where
    /// the pixel's ray crosses it from the room side, 0 elsewhere. Pass the resolution the
    /// picture really has (rpict shrinks one side to keep the view's aspect).
    pub fn picture(&self, view: &View, xres: usize, yres: usize, ss: usize) -> Result<Vec<f64>, Error> {
        let rays = super::picture::Rays::new(view, xres, yres)?;
        let ss = ss.max(1);
        let mut out = Vec::with_capacity(xres * yres);
        for j in 0..yres {
            for i in 0..xres {
                let mut s = 0.0;
                for a in 0..ss {
                    for b in 0..ss {
                        let d = rays.dir(i as f64 + (a as f64 + 0.5) / ss as f64, j as f64 + (b as f64 + 0.5) / ss as f64);
                        if self.window.hit(view.vp, d).is_some() {
                            s += self.radiance(scale(d, -1.0));
                        }
                    }
                }
                out.push(s / (ss * ss) as f64);
            }
        }
        Ok(out)
    }
}

/// Irradiance at `p` (normal `n`) from several emitters.
pub fn irradiance(emitters: &[Emitter], p: V3, n: V3) -> f64 {
    emitters.iter().map(|e| e.irradiance(p, n)).sum()
}

/// The point at (u, v) of a window piece (origin `o`, edges `eu`, `ev`; a triangle's second
/// coordinate runs along `u·ev`), and the Jacobian's factor from that (u for a triangle).
fn piece_point(o: V3, eu: V3, ev: V3, tri: bool, u: f64, v: f64) -> (V3, f64) {
    if tri { (add(o, add(scale(eu, u), scale(ev, u * v))), u) } else { (add(o, add(scale(eu, u), scale(ev, v))), 1.0) }
}
