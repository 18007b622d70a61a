//! Interreflected light of a box room of Lambertian surfaces, lit by windows.
//!
//! The room is `scene::Room`'s box (x in [0, w], y in [0, d], z in [0, h], façade at y = 0)
//! with its openings in the façade. Each of the six faces is cut on one grid per axis
//! (cells of about `h` metres); a cell's radiosity B is constant (collocation at its centre):
//!
//!   B_e = ρ_e (E_dir(c_e) + Σ_k B_k/π · G(c_e, cell k))
//!
//! where G is the exact projected solid angle of cell k seen from c_e (Lambert's formula for
//! a polygon). Because the grids are uniform per axis, G depends only on the cells' relative
//! position and is tabulated once per pair of face orientations. A façade cell that an
//! opening covers in part reflects ρ_walls × (the uncovered fraction), spread over the cell:
//! the reflected power is right, only its place within the cell is smeared. Openings let
//! room light out (a `light` window or a hole absorbs it; Radiance `glass` would reflect
//! about 8 % of it back specularly, which this model leaves out), except for the share an
//! opening's room-side reflectance sends back, Lambertian (a CFS's `Reflection Back`).
//!
//! The sensors' irradiance ([`Solution::irradiance`]) is the windows' direct light
//! (view-factor integral, [`super::direct`]) plus Σ_k B_k/π · G(P, cell k), each cell
//! clipped to the half-space in front of the sensor.

use super::direct::{Distribution, Emitter, Quadrature};
use super::{Error, V3, dot, projected_solid_angle, sub, unit};
use std::f64::consts::PI;

/// An axis-aligned box room and its façade openings (x0, x1, z0, z1) at y = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxRoom {
    pub size: V3,
    pub ceiling: f64,
    pub walls: f64,
    pub floor: f64,
    pub openings: Vec<[f64; 4]>,
    /// Room-side Lambertian reflectance of each opening (missing: 0, the light leaves).
    pub opening_reflectance: Vec<f64>,
}

impl BoxRoom {
    /// Of a façade cell (its corners as `cell_rect` gives them): the fraction the openings
    /// cover, and Σ ρ_opening × its fraction (the reflectance they add to the cell).
    fn cover(&self, rect: [V3; 4]) -> (f64, f64) {
        let (x0, x1, z0, z1) = (rect[0][0], rect[2][0], rect[0][2], rect[2][2]);
        let area = (x1 - x0) * (z1 - z0);
        let mut cov = 0.0;
        let mut refl = 0.0;
        for (i, o) in self.openings.iter().enumerate() {
            let c = (x1.min(o[1]) - x0.max(o[0])).max(0.0) * (z1.min(o[3]) - z0.max(o[2])).max(0.0) / area;
            cov += c;
            refl += c * self.opening_reflectance.get(i).copied().unwrap_or(0.0);
        }
        (cov, refl)
    }

    pub fn from_scene(room: &crate::scene::Room, windows: &[crate::scene::Window]) -> BoxRoom {
        BoxRoom {
            size: [room.width, room.depth, room.height],
            ceiling: room.ceiling,
            walls: room.walls,
            floor: room.floor,
            openings: windows.iter().map(|w| [w.x0, w.x1, w.z0, w.z1]).collect(),
            opening_reflectance: Vec::new(),
        }
    }
}

/// One face: its normal axis, which side of the box (0 = at 0, 1 = at the far end), its two
/// tangent axes (ascending) and reflectance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Face {
    axis: usize,
    side: usize,
    ta: usize,
    tb: usize,
}

const FACES: [Face; 6] = [
    Face { axis: 2, side: 0, ta: 0, tb: 1 }, // floor
    Face { axis: 2, side: 1, ta: 0, tb: 1 }, // ceiling
    Face { axis: 1, side: 0, ta: 0, tb: 2 }, // façade
    Face { axis: 1, side: 1, ta: 0, tb: 2 }, // back wall
    Face { axis: 0, side: 0, ta: 1, tb: 2 }, // west wall
    Face { axis: 0, side: 1, ta: 1, tb: 2 }, // east wall
];

/// The solved room.
#[derive(Debug, Clone)]
pub struct Solution {
    pub room: BoxRoom,
    pub emitters: Vec<Emitter>,
    /// Cells per axis and their sizes.
    pub n: [usize; 3],
    pub cell: V3,
    /// Per face (order: floor, ceiling, façade, back, west, east), row-major in (ta, tb):
    /// effective reflectance, direct irradiance at the centre, radiosity (W/m²).
    pub rho: Vec<Vec<f64>>,
    pub direct: Vec<Vec<f64>>,
    pub radiosity: Vec<Vec<f64>>,
    pub iterations: usize,
}

/// The energy account of a solution (W): what the windows put on the room's surfaces, what
/// the surfaces absorb, what leaves through the openings, what the discretisation loses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance {
    pub direct: f64,
    pub absorbed: f64,
    pub escaped: f64,
    /// direct − absorbed − escaped, relative to direct.
    pub error: f64,
}

/// Solves the room with cells of about `h` metres. The windows' direct light on each cell is
/// its average over the cell to about `tol_direct` (relative; 1e-3 conserves the windows' flux
/// to 2e-5 in the office), the beam of plain glazing exactly (its footprint on the cell).
pub fn solve(room: &BoxRoom, emitters: &[Emitter], h: f64, tol_direct: f64) -> Result<Solution, Error> {
    if h.is_nan() || h <= 0.0 || room.size.iter().any(|d| d.is_nan() || *d <= 0.0) {
        return Err(Error::Room(format!("cell size {h} and room size {:?} must be positive", room.size)));
    }
    for r in [room.ceiling, room.walls, room.floor].iter().chain(&room.opening_reflectance) {
        if !(0.0..1.0).contains(r) {
            return Err(Error::Room(format!("reflectance {r} must be in [0, 1)")));
        }
    }
    let n = room.size.map(|d| ((d / h).round() as usize).max(1));
    let cell = [room.size[0] / n[0] as f64, room.size[1] / n[1] as f64, room.size[2] / n[2] as f64];
    let mut rho = Vec::new();
    let mut direct = Vec::new();
    for (fi, f) in FACES.iter().enumerate() {
        let base = match fi {
            0 => room.floor,
            1 => room.ceiling,
            _ => room.walls,
        };
        let (na, nb) = (n[f.ta], n[f.tb]);
        let normal = face_normal(f);
        let mut r = vec![base; na * nb];
        for ia in 0..na {
            for ib in 0..nb {
                let k = ia * nb + ib;
                let rect = cell_rect(f, ia, ib, room.size, cell);
                if fi == 2 {
                    let (cov, refl) = room.cover(rect);
                    r[k] = base * (1.0 - cov.min(1.0)) + refl;
                }
            }
        }
        // The windows' light per cell, the costly part: on every core.
        let ks: Vec<usize> = (0..na * nb).collect();
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
        let e = super::picture::par_rows(&ks, threads, |k| {
            let rect = cell_rect(f, k / nb, k % nb, room.size, cell);
            vec![emitters.iter().map(|em| cell_average(em, &rect, normal, tol_direct, 3) + beam_average(em, &rect, normal)).sum::<f64>()]
        });
        rho.push(r);
        direct.push(e);
    }
    let tables = Tables::new(n, cell, room.size);
    let mut b: Vec<Vec<f64>> = (0..6).map(|f| rho[f].iter().zip(&direct[f]).map(|(r, e)| r * e).collect()).collect();
    let mut iterations = 0;
    loop {
        iterations += 1;
        let h = tables.gather(&b, n);
        let mut change: f64 = 0.0;
        let mut scale: f64 = 0.0;
        let mut next = Vec::with_capacity(6);
        for f in 0..6 {
            let v: Vec<f64> = (0..b[f].len()).map(|k| rho[f][k] * (direct[f][k] + h[f][k])).collect();
            for k in 0..v.len() {
                change = change.max((v[k] - b[f][k]).abs());
                scale = scale.max(v[k].abs());
            }
            next.push(v);
        }
        b = next;
        if change <= 1e-9 * scale || iterations >= 500 {
            break;
        }
    }
    Ok(Solution { room: room.clone(), emitters: emitters.to_vec(), n, cell, rho, direct, radiosity: b, iterations })
}

/// The window's diffuse light averaged over a cell: 2 × 2 Gauss–Legendre points of the
/// cell against the rule on its four quarters; where they disagree by more than `tol`
/// (relative; near the window, where the light varies like 1/r²) each quarter alike,
/// `depth` levels. Each point to `tol`/20: a patch-wise output patch by patch
/// ([`Emitter::diffuse_irradiance`]), a smooth one (glass) by adaptive cubature.
fn cell_average(em: &Emitter, rect: &[V3; 4], normal: V3, tol: f64, depth: u32) -> f64 {
    let c = centre(rect);
    // A window behind the cell's plane (or in it: the façade) sends it nothing.
    if em.window.polygon.iter().all(|v| dot(sub(*v, c), normal) <= 1e-12) {
        return 0.0;
    }
    let whole = cell_gauss(em, rect, normal, tol);
    cell_refine(em, rect, normal, tol, depth, whole)
}

/// The windows' diffuse direct light at a point to about `tol` (relative).
pub(crate) fn point_direct(em: &Emitter, p: V3, n: V3, tol: f64) -> f64 {
    match em.dist {
        Distribution::Patches { .. } | Distribution::Lambertian(_) => em.diffuse_irradiance(p, n, Quadrature { tol: 5.0 * tol, n0: 32, n_max: 1024 }).value,
        Distribution::Glass { .. } => em.cubature_irradiance(p, n, tol / 20.0, 6),
    }
}

fn quarters(rect: &[V3; 4]) -> [[V3; 4]; 4] {
    let m = |u: f64, v: f64| bilinear(rect, u, v);
    [(0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)].map(|(u0, v0)| [m(u0, v0), m(u0 + 0.5, v0), m(u0 + 0.5, v0 + 0.5), m(u0, v0 + 0.5)])
}

/// The 2 × 2 Gauss–Legendre mean over a cell.
fn cell_gauss(em: &Emitter, rect: &[V3; 4], normal: V3, tol: f64) -> f64 {
    const X: [f64; 2] = [0.211_324_865_405_187_1, 0.788_675_134_594_812_9];
    let mut s = 0.0;
    for xa in X {
        for xb in X {
            s += 0.25 * point_direct(em, bilinear(rect, xa, xb), normal, tol);
        }
    }
    s
}

fn cell_refine(em: &Emitter, rect: &[V3; 4], normal: V3, tol: f64, depth: u32, whole: f64) -> f64 {
    if depth == 0 {
        return whole;
    }
    let qs = quarters(rect);
    let es: Vec<f64> = qs.iter().map(|r| cell_gauss(em, r, normal, tol)).collect();
    let mean = es.iter().sum::<f64>() / 4.0;
    if (mean - whole).abs() <= tol * mean.abs().max(1e-300) {
        return mean;
    }
    qs.iter().zip(&es).map(|(r, e)| cell_refine(em, r, normal, tol, depth - 1, *e)).sum::<f64>() / 4.0
}

/// The beam of plain glazing averaged over a cell, exactly: the window's shadow-cast
/// footprint on the cell's plane (a convex room has nothing else in the way) clipped to the
/// cell, its area fraction times the beam's irradiance there.
fn beam_average(em: &Emitter, rect: &[V3; 4], normal: V3) -> f64 {
    let Some((sun, _)) = &em.beam else { return 0.0 };
    let s = sun.direction;
    let c = centre(rect);
    let e = em.beam_irradiance_unshadowed(normal);
    let ds = dot(s, normal);
    if e == 0.0 || ds <= 0.0 {
        return 0.0;
    }
    // Footprint: each window vertex moved along −s onto the cell's plane.
    let mut poly: Vec<V3> = em
        .window
        .polygon
        .iter()
        .map(|q| {
            let t = dot(sub(*q, c), normal) / ds;
            [q[0] - t * s[0], q[1] - t * s[1], q[2] - t * s[2]]
        })
        .collect();
    // The window must lie toward the sun from the cell (t > 0 above).
    if em.window.polygon.iter().any(|q| dot(sub(*q, c), normal) <= 0.0) {
        return 0.0;
    }
    for k in 0..4 {
        let (a, b) = (rect[k], rect[(k + 1) % 4]);
        let inward = sub(c, a);
        let edge = sub(b, a);
        let m = super::cross(normal, edge);
        let m = if dot(m, inward) < 0.0 { super::scale(m, -1.0) } else { m };
        poly = clip(&poly, a, m);
        if poly.len() < 3 {
            return 0.0;
        }
    }
    let mut nv = [0.0; 3];
    for k in 0..poly.len() {
        nv = super::add(nv, super::cross(poly[k], poly[(k + 1) % poly.len()]));
    }
    let area = 0.5 * dot(nv, normal).abs();
    let cell_area = super::norm(super::cross(sub(rect[1], rect[0]), sub(rect[3], rect[0])));
    e * area / cell_area
}

/// The part of a convex polygon on the side of the plane through `a` toward `m`.
fn clip(poly: &[V3], a: V3, m: V3) -> Vec<V3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for k in 0..poly.len() {
        let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
        let (sp, sq) = (dot(sub(p, a), m), dot(sub(q, a), m));
        if sp >= 0.0 {
            out.push(p);
        }
        if (sp >= 0.0) != (sq >= 0.0) {
            let t = sp / (sp - sq);
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]), p[2] + t * (q[2] - p[2])]);
        }
    }
    out
}

fn face_normal(f: &Face) -> V3 {
    let mut v = [0.0; 3];
    v[f.axis] = if f.side == 0 { 1.0 } else { -1.0 };
    v
}

/// The cell's corners (counter-clockwise around its normal into the room is not needed:
/// G takes the absolute value).
fn cell_rect(f: &Face, ia: usize, ib: usize, size: V3, cell: V3) -> [V3; 4] {
    let mut p = [[0.0; 3]; 4];
    for (k, (da, db)) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].into_iter().enumerate() {
        p[k][f.axis] = if f.side == 0 { 0.0 } else { size[f.axis] };
        p[k][f.ta] = (ia as f64 + da) * cell[f.ta];
        p[k][f.tb] = (ib as f64 + db) * cell[f.tb];
    }
    p
}

fn centre(r: &[V3; 4]) -> V3 {
    bilinear(r, 0.5, 0.5)
}

fn bilinear(r: &[V3; 4], u: f64, v: f64) -> V3 {
    let mut p = [0.0; 3];
    for k in 0..3 {
        p[k] = r[0][k] + u * (r[1][k] - r[0][k]) + v * (r[3][k] - r[0][k]);
    }
    p
}

/// G(centre of a receiving cell, source cell) for every relative position, per ordered pair
/// of face orientations.
struct Tables {
    /// Parallel faces, per normal axis: index (Δa + na − 1)(2nb − 1) + (Δb + nb − 1).
    par: [Vec<f64>; 3],
    /// Perpendicular faces, per (receiver axis, source axis): ((Δs + ns − 1) nu + du) nv + dv.
    perp: [[Vec<f64>; 3]; 3],
}

fn third(a: usize, b: usize) -> usize {
    3 - a - b
}

impl Tables {
    #[allow(clippy::needless_range_loop)] // rf, sg are axes: they index n, cell and the table
    fn new(n: [usize; 3], cell: V3, size: V3) -> Tables {
        let mut par: [Vec<f64>; 3] = Default::default();
        for axis in 0..3 {
            let (ta, tb) = match axis {
                0 => (1, 2),
                1 => (0, 2),
                _ => (0, 1),
            };
            let (na, nb) = (n[ta] as i64, n[tb] as i64);
            let mut t = Vec::with_capacity(((2 * na - 1) * (2 * nb - 1)) as usize);
            let mut pn = [0.0; 3];
            pn[axis] = 1.0;
            for da in -(na - 1)..na {
                for db in -(nb - 1)..nb {
                    let mut rect = [[0.0; 3]; 4];
                    for (k, (ea, eb)) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)].into_iter().enumerate() {
                        rect[k][axis] = size[axis];
                        rect[k][ta] = (da as f64 + ea) * cell[ta];
                        rect[k][tb] = (db as f64 + eb) * cell[tb];
                    }
                    t.push(projected_solid_angle(&rect, [0.0; 3], pn));
                }
            }
            par[axis] = t;
        }
        let mut perp: [[Vec<f64>; 3]; 3] = Default::default();
        for rf in 0..3 {
            for sg in 0..3 {
                if rf == sg {
                    continue;
                }
                // Receiver on the plane v = 0 (v = rf), facing +v; source on the plane u = 0
                // (u = sg); shared axis s.
                let (s, u, v) = (third(rf, sg), sg, rf);
                let (ns, nu, nv) = (n[s] as i64, n[u], n[v]);
                let mut t = Vec::with_capacity(((2 * ns - 1) as usize) * nu * nv);
                let mut pn = [0.0; 3];
                pn[v] = 1.0;
                for ds in -(ns - 1)..ns {
                    for du in 0..nu {
                        let mut p = [0.0; 3];
                        p[u] = (du as f64 + 0.5) * cell[u];
                        for dv in 0..nv {
                            let mut rect = [[0.0; 3]; 4];
                            for (k, (es, ev)) in [(-0.5, 0.0), (0.5, 0.0), (0.5, 1.0), (-0.5, 1.0)].into_iter().enumerate() {
                                rect[k][s] = (ds as f64 + es) * cell[s];
                                rect[k][v] = (dv as f64 + ev) * cell[v];
                            }
                            t.push(projected_solid_angle(&rect, p, pn));
                        }
                    }
                }
                perp[rf][sg] = t;
            }
        }
        Tables { par, perp }
    }

    /// H_e = Σ_k B_k/π G(c_e, k) for every cell of every face.
    fn gather(&self, b: &[Vec<f64>], n: [usize; 3]) -> Vec<Vec<f64>> {
        let mut out: Vec<Vec<f64>> = b.iter().map(|v| vec![0.0; v.len()]).collect();
        for (fi, f) in FACES.iter().enumerate() {
            let (na, nb) = (n[f.ta], n[f.tb]);
            for (gi, g) in FACES.iter().enumerate() {
                if g.axis == f.axis {
                    if g.side == f.side {
                        continue;
                    }
                    let t = &self.par[f.axis];
                    let w = 2 * nb - 1;
                    for ia in 0..na {
                        for ib in 0..nb {
                            let mut s = 0.0;
                            for ka in 0..na {
                                let row = &t[(ka + na - 1 - ia) * w + (nb - 1 - ib)..];
                                let src = &b[gi][ka * nb..(ka + 1) * nb];
                                for (kb, bv) in src.iter().enumerate() {
                                    s += bv * row[kb];
                                }
                            }
                            out[fi][ia * nb + ib] += s / PI;
                        }
                    }
                    continue;
                }
                let (s_ax, u_ax, v_ax) = (third(f.axis, g.axis), g.axis, f.axis);
                let (ns, nu, nv) = (n[s_ax], n[u_ax], n[v_ax]);
                let t = &self.perp[f.axis][g.axis];
                let (gna, gnb) = (n[g.ta], n[g.tb]);
                for ia in 0..na {
                    for ib in 0..nb {
                        let (i_s, i_u) = if f.ta == s_ax { (ia, ib) } else { (ib, ia) };
                        let du = if g.side == 0 { i_u } else { nu - 1 - i_u };
                        let mut acc = 0.0;
                        for ka in 0..gna {
                            for kb in 0..gnb {
                                let (k_s, k_v) = if g.ta == s_ax { (ka, kb) } else { (kb, ka) };
                                let dv = if f.side == 0 { k_v } else { nv - 1 - k_v };
                                let idx = ((k_s + ns - 1 - i_s) * nu + du) * nv + dv;
                                acc += b[gi][ka * gnb + kb] * t[idx];
                            }
                        }
                        out[fi][ia * nb + ib] += acc / PI;
                    }
                }
            }
        }
        out
    }
}

impl Solution {
    /// Direct light from the windows at `p` facing `n` (to 1e-4).
    pub fn direct(&self, p: V3, n: V3) -> f64 {
        let n = unit(n);
        self.emitters.iter().map(|e| e.irradiance(p, n)).sum()
    }

    /// Light from the room's surfaces at `p` facing `n`.
    pub fn interreflected(&self, p: V3, n: V3) -> f64 {
        let n = unit(n);
        let mut s = 0.0;
        for (fi, f) in FACES.iter().enumerate() {
            // A point on a face does not see it (Lambert's formula would give a coplanar cell
            // around the point the whole hemisphere, or nothing, by rounding).
            let plane = if f.side == 0 { 0.0 } else { self.room.size[f.axis] };
            if (p[f.axis] - plane).abs() <= 1e-9 {
                continue;
            }
            let (na, nb) = (self.n[f.ta], self.n[f.tb]);
            for ia in 0..na {
                for ib in 0..nb {
                    let b = self.radiosity[fi][ia * nb + ib];
                    if b != 0.0 {
                        let rect = cell_rect(f, ia, ib, self.room.size, self.cell);
                        s += b * projected_solid_angle(&rect, p, n);
                    }
                }
            }
        }
        s / PI
    }

    /// Total irradiance: direct + interreflected.
    pub fn irradiance(&self, p: V3, n: V3) -> f64 {
        self.direct(p, n) + self.interreflected(p, n)
    }

    /// Where the light went.
    #[allow(clippy::needless_range_loop)] // k indexes four per-cell arrays and `covered`
    pub fn balance(&self) -> Balance {
        let (mut direct, mut absorbed, mut escaped) = (0.0, 0.0, 0.0);
        let h = Tables::new(self.n, self.cell, self.room.size).gather(&self.radiosity, self.n);
        for (fi, f) in FACES.iter().enumerate() {
            let area = self.cell[f.ta] * self.cell[f.tb];
            let base = match fi {
                0 => self.room.floor,
                1 => self.room.ceiling,
                _ => self.room.walls,
            };
            for k in 0..self.radiosity[fi].len() {
                let total = self.direct[fi][k] + h[fi][k];
                direct += self.direct[fi][k] * area;
                // ρ_eff = ρ_walls (1 − covered) + the openings' reflected share; the rest of
                // the covered part lets its light out.
                let (covered, reflected) = if fi == 2 { self.covered(k) } else { (0.0, 0.0) };
                escaped += (covered - reflected) * total * area;
                absorbed += (1.0 - covered) * (1.0 - base) * total * area;
            }
        }
        Balance { direct, absorbed, escaped, error: (direct - absorbed - escaped) / direct }
    }

    /// A façade cell's covered fraction and the reflectance its openings give it.
    fn covered(&self, k: usize) -> (f64, f64) {
        let f = &FACES[2];
        let nb = self.n[f.tb];
        self.room.cover(cell_rect(f, k / nb, k % nb, self.room.size, self.cell))
    }
}
