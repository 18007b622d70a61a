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

use super::sky::{Daylight, SkyModel, Sun};
use super::{Error, V3, add, cross, dot, norm, scale, sub, unit};
use crate::basis::Basis;
use crate::bsdf::{self, Direction, Matrix, Wavelength};
use crate::mkillum::geometry::Frame;
use crate::radiance::rpict::View;
use std::path::Path;
use std::sync::Arc;

/// A planar convex polygon with its BSDF frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    pub polygon: Vec<V3>,
    pub frame: Frame,
    pub area: f64,
}

impl Window {
    /// `polygon`: vertices in order, the right-hand-rule normal pointing into the room.
    /// `up`: the BSDF up vector (mkillum's `u=`, world +Z by default).
    pub fn new(polygon: &[V3], up: V3) -> Result<Window, Error> {
        let bad = |s: String| Err(Error::Window(s));
        if polygon.len() < 3 {
            return bad(format!("a polygon needs 3 vertices or more, got {}", polygon.len()));
        }
        // Newell's normal: its length is twice the area.
        let mut nv = [0.0; 3];
        for k in 0..polygon.len() {
            nv = add(nv, cross(polygon[k], polygon[(k + 1) % polygon.len()]));
        }
        let area = 0.5 * norm(nv);
        if !(area > 0.0) {
            return bad("the polygon has no area".into());
        }
        let z = unit(nv);
        for (k, p) in polygon.iter().enumerate() {
            let off = dot(sub(*p, polygon[0]), z).abs();
            if off > 1e-6 * area.sqrt() {
                return bad(format!("vertex {k} lies {off:.3e} m off the polygon's plane"));
            }
            let (a, b, c) = (polygon[k], polygon[(k + 1) % polygon.len()], polygon[(k + 2) % polygon.len()]);
            if dot(cross(sub(b, a), sub(c, b)), z) < -1e-12 {
                return bad(format!("the polygon is not convex at vertex {}", (k + 1) % polygon.len()));
            }
        }
        let frame = Frame::new(z, up)
            .ok_or_else(|| Error::Window("the up vector is along the normal: the BSDF azimuth is undefined".into()))?;
        Ok(Window { polygon: polygon.to_vec(), frame, area })
    }

    /// A `scene::Window` (façade y = 0, normal +y into the room), up = +Z as mkillum's default.
    pub fn from_scene(w: &crate::scene::Window) -> Result<Window, Error> {
        Window::new(&w.vertices(), [0.0, 0.0, 1.0])
    }

    /// The normal into the room.
    pub fn normal(&self) -> V3 {
        self.frame.z
    }

    /// Where the ray `org + t·dir` (t > 0) crosses the polygon, if it does.
    pub fn hit(&self, org: V3, dir: V3) -> Option<(f64, V3)> {
        let z = self.frame.z;
        let den = dot(dir, z);
        if den.abs() < 1e-15 {
            return None;
        }
        let t = dot(sub(self.polygon[0], org), z) / den;
        if !(t > 0.0) {
            return None;
        }
        let q = add(org, scale(dir, t));
        let n = self.polygon.len();
        let inside = (0..n).all(|k| {
            let (a, b) = (self.polygon[k], self.polygon[(k + 1) % n]);
            dot(cross(sub(b, a), sub(q, a)), z) >= 0.0
        });
        inside.then_some((t, q))
    }

    /// Pieces of the polygon as maps of the unit square: (origin, edge u, edge v, triangle?).
    /// A parallelogram is one piece; anything else is a fan of triangles, each mapped by
    /// Q = A + u(B − A) + uv(C − B) (Jacobian u·|(B − A) × (C − B)|).
    fn pieces(&self) -> Vec<(V3, V3, V3, bool)> {
        let p = &self.polygon;
        if p.len() == 4 {
            let d = sub(add(p[0], p[2]), add(p[1], p[3]));
            if norm(d) < 1e-9 * self.area.sqrt() {
                return vec![(p[0], sub(p[1], p[0]), sub(p[3], p[0]), false)];
            }
        }
        (1..p.len() - 1).map(|k| (p[0], sub(p[k], p[0]), sub(p[k + 1], p[k]), true)).collect()
    }
}

/// How a sun's light is put into the columns of a matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SunSpread {
    /// All of it in the column of its direction (mkillum's default).
    Column,
    /// Spread over the columns around it with the weights of mkillum's `x=i`
    /// (`crate::mkillum::interp::weights`).
    Interpolated,
}

/// The light arriving on the window's outside from each incident patch of `cols`:
/// E(i) = ∫_patch L_sky(s) cosθ dω (s = −propagation direction) plus the sun's irradiance
/// on the window plane in its column(s). The sky is integrated with 2×2-point Gauss cells
/// of at most `step_deg` degrees (1° gives 1e-5 on gensky's skies; a constant sky is exact).
pub fn incident_irradiance(window: &Window, cols: &Basis, light: &Daylight, spread: SunSpread, step_deg: f64) -> Vec<f64> {
    let mut e = vec![0.0; cols.len()];
    match &light.sky {
        Some(SkyModel::Constant(l)) => {
            for (i, w) in cols.proj_solid_angles().into_iter().enumerate() {
                e[i] = l * w;
            }
        }
        Some(m) => {
            for (i, ei) in e.iter_mut().enumerate() {
                *ei = patch_integral(window, cols, i, step_deg, &|s| m.radiance(s));
            }
        }
        None => {}
    }
    if let Some(sun) = &light.sun {
        let p = window.frame.to_local(scale(sun.direction, -1.0));
        if p[2] > 0.0 {
            let ew = sun.normal_irradiance() * p[2] / norm(p);
            match spread {
                SunSpread::Column => {
                    if let Some(i) = cols.patch_of(p) {
                        e[i] += ew;
                    }
                }
                SunSpread::Interpolated => {
                    for (i, w) in crate::mkillum::interp::weights(cols, p) {
                        e[i] += w * ew;
                    }
                }
            }
        }
    }
    e
}

const GL2: [f64; 2] = [0.211_324_865_405_187_1, 0.788_675_134_594_812_9];

/// ∫ L(s) cosθ dω over incident patch i, in u = sin²θ (dΩ_proj = ½ du dφ) and φ.
fn patch_integral(window: &Window, cols: &Basis, i: usize, step_deg: f64, l: &dyn Fn(V3) -> f64) -> f64 {
    let b = cols.bounds(i);
    let (t0, t1) = (b.theta0, b.theta1);
    let (p0, p1) = if t0 == 0.0 { (-180.0, 180.0) } else { (b.phi0, b.phi1) };
    let nt = ((t1 - t0) / step_deg).ceil().max(1.0) as usize;
    let mut sum = 0.0;
    for a in 0..nt {
        let (ta, tb) = (t0 + (t1 - t0) * a as f64 / nt as f64, t0 + (t1 - t0) * (a + 1) as f64 / nt as f64);
        let (ua, ub) = (ta.to_radians().sin().powi(2), tb.to_radians().sin().powi(2));
        let smid = (0.5 * (ta + tb)).to_radians().sin();
        let np = ((p1 - p0) * smid / step_deg).ceil().max(1.0) as usize;
        for c in 0..np {
            let (fa, fb) = (p0 + (p1 - p0) * c as f64 / np as f64, p0 + (p1 - p0) * (c + 1) as f64 / np as f64);
            let w = 0.25 * 0.5 * (ub - ua) * (fb - fa).to_radians();
            for gu in GL2 {
                let u = ua + gu * (ub - ua);
                let (st, ct) = (u.sqrt(), (1.0 - u).max(0.0).sqrt());
                for gp in GL2 {
                    let f = (fa + gp * (fb - fa)).to_radians();
                    let p = [st * f.cos(), st * f.sin(), ct];
                    sum += w * l(scale(window.frame.to_world(p), -1.0));
                }
            }
        }
    }
    sum
}

/// L(o) = Σ_i f(o, i) E(i), one value per row of `m`.
pub fn window_radiance(m: &Matrix, e: &[f64]) -> Vec<f64> {
    assert_eq!(e.len(), m.ninc(), "one E(i) per column");
    (0..m.nout()).map(|o| (0..m.ninc()).map(|i| m.get(o, i) * e[i]).sum()).collect()
}

/// The `Transmission Front` visible matrix of a BSDF XML file (the block for daylight
/// entering the room).
pub fn front_matrix(xml: &Path) -> Result<Matrix, Error> {
    let f = bsdf::read_file(xml)?;
    f.component(Direction::TransmissionFront, Wavelength::Visible).map(|c| c.matrix.clone()).ok_or_else(|| {
        Error::Window(format!("{}: no visible `Transmission Front` block (the reference uses that block)", xml.display()))
    })
}

/// Radiance `glass` transmittance at incidence cosθ for transmissivity `tn` (the material's
/// argument): refractive index 1.52, Fresnel reflection per polarisation at both faces with
/// the interreflections between them, absorption tn^(1/cosθ_t) along the refracted path.
pub fn glass_transmittance(tn: f64, cos_i: f64) -> f64 {
    const N: f64 = 1.52;
    let ci = cos_i.clamp(1e-9, 1.0);
    let ct = (1.0 - (1.0 - ci * ci) / (N * N)).sqrt();
    let rs = ((ci - N * ct) / (ci + N * ct)).powi(2);
    let rp = ((ct - N * ci) / (ct + N * ci)).powi(2);
    let d = tn.powf(1.0 / ct);
    let t = |r: f64| (1.0 - r) * (1.0 - r) * d / (1.0 - r * r * d * d);
    0.5 * (t(rs) + t(rp))
}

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
        pieces.iter().zip(&whole).map(|(pc, w)| self.gauss_adapt(p, n, pc, [0.0, 1.0, 0.0, 1.0], *w, eps, depth)).sum()
    }

    fn gauss_adapt(&self, p: V3, n: V3, pc: &(V3, V3, V3, bool), sq: [f64; 4], whole: f64, eps: f64, depth: u32) -> f64 {
        let (um, vm) = (0.5 * (sq[0] + sq[1]), 0.5 * (sq[2] + sq[3]));
        let quarters = [[sq[0], um, sq[2], vm], [um, sq[1], sq[2], vm], [sq[0], um, vm, sq[3]], [um, sq[1], vm, sq[3]]];
        let parts: Vec<f64> = quarters.iter().map(|q| self.gauss_square(p, n, pc, *q)).collect();
        let sum: f64 = parts.iter().sum();
        if depth == 0 || (sum - whole).abs() <= eps {
            return sum;
        }
        quarters.iter().zip(&parts).map(|(q, w)| self.gauss_adapt(p, n, pc, *q, *w, 0.25 * eps, depth - 1)).sum()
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
                let (q, j) = if tri { (add(o, add(scale(eu, u), scale(ev, u * v))), u) } else { (add(o, add(scale(eu, u), scale(ev, v))), 1.0) };
                let d = sub(p, q);
                let r2 = dot(d, d);
                let r = r2.sqrt();
                let cw = dot(d, z) / r;
                let cs = -dot(d, n) / r;
                if cw <= 0.0 || cs <= 0.0 {
                    continue;
                }
                sum += wa * wb * j * self.radiance(scale(d, 1.0 / r)) * cw * cs / r2;
            }
        }
        sum * area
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
                    let (q, j) = if tri { (add(o, add(scale(eu, u), scale(ev, u * v))), jac * u) } else { (add(o, add(scale(eu, u), scale(ev, v))), jac) };
                    let d = sub(p, q);
                    let r2 = dot(d, d);
                    let r = r2.sqrt();
                    let cw = dot(d, z) / r;
                    let cs = -dot(d, n) / r;
                    if cw <= 0.0 || cs <= 0.0 {
                        continue;
                    }
                    sum += self.radiance(scale(d, 1.0 / r)) * cw * cs / r2 * j;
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

/// E(P) for a patch-wise output, patch by patch and exactly up to the quadrature in one angle.
///
/// Seen from P (height h above the window plane, foot F), the points of the window whose
/// direction to P has θ in [a, b) lie on the annulus r in [h tan a, h tan b) around F, and
/// those with azimuth φ on the half-line from F at ψ = φ − 180°. So a patch's part of the
/// window is a polar rectangle cut by the (convex) polygon, and in polar coordinates the
/// integrand h (c0 + c1 r) r / (h² + r²)² (c0 + c1 r = n·(Q − P), kept > 0) has a closed-form
/// integral in r. What is left, the integral in ψ, is done by adaptive Simpson to `tol`
/// (relative to the window's whole projected solid angle).
fn patch_irradiance(window: &Window, basis: &Basis, radiance: &[f64], p: V3, n: V3, tol: f64) -> f64 {
    let (fx, fy, fz) = (window.frame.x, window.frame.y, window.frame.z);
    let h = dot(sub(p, window.polygon[0]), fz);
    if !(h > 0.0) {
        return 0.0;
    }
    let foot = sub(p, scale(fz, h));
    let poly: Vec<[f64; 2]> = window.polygon.iter().map(|v| [dot(sub(*v, foot), fx), dot(sub(*v, foot), fy)]).collect();
    let scale_abs = super::projected_solid_angle(&window.polygon, p, n) * radiance.iter().cloned().fold(0.0, f64::max);
    if !(scale_abs > 0.0) {
        return 0.0;
    }
    let c0 = -h * dot(n, fz);
    let (nx, ny) = (dot(n, fx), dot(n, fy));
    // The polygon's extent around F: distances and angles.
    let rmax_poly = poly.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
    let inside = |q: [f64; 2]| (0..poly.len()).all(|k| {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= 0.0
    });
    let f_inside = inside([0.0, 0.0]);
    let rmin_poly = if f_inside {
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
    // Angles of the vertices (breakpoints of the polygon's r-interval).
    let vertex_angles: Vec<f64> = poly.iter().map(|v| v[1].atan2(v[0])).collect();
    // The ray from F at angle ψ meets the polygon for t in [t0, t1].
    let chord = |psi: f64| -> Option<(f64, f64)> {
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
    };
    let h2 = h * h;
    let prim_a = |r: f64| if r.is_infinite() { 0.0 } else { -0.5 / (h2 + r * r) };
    let prim_b = |r: f64| if r.is_infinite() { std::f64::consts::FRAC_PI_4 / h } else { 0.5 * (r / h).atan() / h - 0.5 * r / (h2 + r * r) };
    let mut total = 0.0;
    for o in 0..basis.len() {
        let l = radiance[o];
        if l == 0.0 {
            continue;
        }
        let b = basis.bounds(o);
        let (ra, rb) = (h * b.theta0.to_radians().tan(), if b.theta1 >= 90.0 { f64::INFINITY } else { h * b.theta1.to_radians().tan() });
        if rb <= rmin_poly || ra >= rmax_poly {
            continue;
        }
        let (p0, p1) = if b.theta0 == 0.0 { (-std::f64::consts::PI, std::f64::consts::PI) } else { ((b.phi0 - 180.0).to_radians(), (b.phi1 - 180.0).to_radians()) };
        let integrand = |psi: f64| -> f64 {
            let Some((t0, t1)) = chord(psi) else { return 0.0 };
            let (mut r1, mut r2) = (t0.max(ra), t1.min(rb));
            let c1 = nx * psi.cos() + ny * psi.sin();
            if c1 > 0.0 {
                r1 = r1.max(-c0 / c1);
            } else if c1 < 0.0 {
                r2 = r2.min(-c0 / c1);
            } else if c0 <= 0.0 {
                return 0.0;
            }
            if !(r2 > r1) {
                return 0.0;
            }
            h * (c0 * (prim_a(r2) - prim_a(r1)) + c1 * (prim_b(r2) - prim_b(r1)))
        };
        // Pieces between the vertex angles that fall in [p0, p1].
        let mut cuts = vec![p0, p1];
        for &va in &vertex_angles {
            for k in -2..=2 {
                let a = va + 2.0 * std::f64::consts::PI * k as f64;
                if a > p0 && a < p1 {
                    cuts.push(a);
                }
            }
        }
        cuts.sort_by(|a, b| a.total_cmp(b));
        let eps = tol * scale_abs / l;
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
                total += l * simpson(&integrand, x0, x1, f0, fm, f1, eps * (x1 - x0) / (2.0 * std::f64::consts::PI), 16);
            }
        }
    }
    total
}

fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, fa: f64, fm: f64, fb: f64, eps: f64, depth: u32) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (f(0.5 * (a + m)), f(0.5 * (m + b)));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    let left = (m - a) / 6.0 * (fa + 4.0 * lm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * rm + fb);
    if depth == 0 || (left + right - whole).abs() <= 15.0 * eps {
        return left + right + (left + right - whole) / 15.0;
    }
    simpson(f, a, m, fa, lm, fm, 0.5 * eps, depth - 1) + simpson(f, m, b, fm, rm, fb, 0.5 * eps, depth - 1)
}
