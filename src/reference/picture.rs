//! The exact picture of a solved box room, without the renderer: per pixel the ray's first
//! hit on the box; on a room surface L = ρ/π · E(P) (the windows' direct light, the glass
//! beam, and the interreflected light of the radiosity cells: a final gather at the hit
//! point); through a window the radiance it sends back along the ray (a matrix window's
//! exitance in that direction, plain glazing's τ(θ) × the sky behind it, the sun's disk).
//! Pixels whose centre ray and neighbours disagree (an edge of a face, a window, the beam's
//! footprint) are supersampled.

use super::direct::Distribution;
use super::radiosity::Solution;
use super::{Error, V3, add, cross, dot, norm, scale, unit};
use crate::radiance::rpict::{View, ViewType};

/// What a ray sees first: a face (0–5 as in [`Solution`]), window `k` (6 + k), and whether
/// the glass beam lights the point (edges of the picture where this changes).
type Key = (usize, bool);

impl Solution {
    /// Radiance arriving at `org` from direction `d` (unit, away from `org`), and what it hit.
    fn trace(&self, org: V3, d: V3) -> (f64, Key) {
        let size = self.room.size;
        let (mut t, mut face) = (f64::INFINITY, 0);
        for a in 0..3 {
            let (ta, side) = if d[a] > 0.0 { ((size[a] - org[a]) / d[a], 1) } else if d[a] < 0.0 { (-org[a] / d[a], 0) } else { continue };
            if ta < t {
                t = ta;
                face = face_index(a, side);
            }
        }
        if !t.is_finite() {
            return (0.0, (usize::MAX, false));
        }
        let back = scale(d, -1.0);
        if face == 2 {
            for (k, em) in self.emitters.iter().enumerate() {
                if em.window.hit(org, d).is_some() {
                    let mut l = em.radiance(back);
                    if let (Some((sun, tn)), Distribution::Glass { .. }) = (&em.beam, &em.dist) {
                        // The sun's disk through the glass.
                        if dot(d, sun.direction) >= (0.5 * sun.diameter).to_radians().cos() {
                            l += sun.radiance * super::direct::glass_transmittance(*tn, -dot(sun.direction, em.window.normal()));
                        }
                    }
                    return (l, (6 + k, false));
                }
            }
        }
        let p = add(org, scale(d, t));
        let n = self.face_normal(face);
        let rho = self.base_reflectance(face);
        if rho == 0.0 {
            return (0.0, (face, false));
        }
        let mut e = self.interreflected(p, n);
        let mut lit = false;
        for em in &self.emitters {
            e += super::radiosity::point_direct(em, p, n, 1e-3);
            let b = em.beam_irradiance(p, n);
            lit |= b > 0.0;
            e += b;
        }
        (rho / std::f64::consts::PI * e, (face, lit))
    }

    /// The room's picture for a perspective view: radiance (W/sr/m²) per pixel, rows from the
    /// top, pixel centres as rpict's with `-pj 0` (pass the resolution rpict really wrote).
    /// Pixels that see something else than one of their neighbours at the centre are
    /// averaged over `ss` × `ss` rays (1: centre rays only).
    pub fn picture(&self, view: &View, xres: usize, yres: usize, ss: usize) -> Result<Vec<f64>, Error> {
        let rays = Rays::new(view, xres, yres)?;
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
        let rows: Vec<usize> = (0..yres).collect();
        let centre: Vec<(f64, Key)> = par_rows(&rows, threads, |j| (0..xres).map(|i| self.trace(view.vp, rays.dir(i as f64 + 0.5, j as f64 + 0.5))).collect());
        let ss = ss.max(1);
        if ss == 1 {
            return Ok(centre.into_iter().map(|c| c.0).collect());
        }
        let edge = |i: usize, j: usize| -> bool {
            let k = centre[j * xres + i].1;
            let nb = [(i.wrapping_sub(1), j), (i + 1, j), (i, j.wrapping_sub(1)), (i, j + 1)];
            nb.iter().any(|&(a, b)| a < xres && b < yres && centre[b * xres + a].1 != k)
        };
        let out: Vec<f64> = par_rows(&rows, threads, |j| {
            (0..xres)
                .map(|i| {
                    if !edge(i, j) {
                        return centre[j * xres + i].0;
                    }
                    let mut s = 0.0;
                    for a in 0..ss {
                        for b in 0..ss {
                            let (x, y) = (i as f64 + (a as f64 + 0.5) / ss as f64, j as f64 + (b as f64 + 0.5) / ss as f64);
                            s += self.trace(view.vp, rays.dir(x, y)).0;
                        }
                    }
                    s / (ss * ss) as f64
                })
                .collect()
        });
        Ok(out)
    }

    /// Which pixels of the view see a window through their centre.
    pub fn window_mask(&self, view: &View, xres: usize, yres: usize) -> Result<Vec<bool>, Error> {
        let rays = Rays::new(view, xres, yres)?;
        let mut out = Vec::with_capacity(xres * yres);
        for j in 0..yres {
            for i in 0..xres {
                let d = rays.dir(i as f64 + 0.5, j as f64 + 0.5);
                out.push(self.trace_window(view.vp, d));
            }
        }
        Ok(out)
    }

    /// What each pixel's centre ray meets first: the face (0 floor, 1 ceiling, 2 façade,
    /// 3 back, 4 west (x = 0), 5 east) and the point; None through a window.
    pub fn hit_faces(&self, view: &View, xres: usize, yres: usize) -> Result<Vec<Option<(usize, V3)>>, Error> {
        let rays = Rays::new(view, xres, yres)?;
        let size = self.room.size;
        let mut out = Vec::with_capacity(xres * yres);
        for j in 0..yres {
            for i in 0..xres {
                let d = rays.dir(i as f64 + 0.5, j as f64 + 0.5);
                if self.trace_window(view.vp, d) {
                    out.push(None);
                    continue;
                }
                let (mut t, mut face) = (f64::INFINITY, 0);
                for a in 0..3 {
                    let (ta, side) = if d[a] > 0.0 { ((size[a] - view.vp[a]) / d[a], 1) } else if d[a] < 0.0 { (-view.vp[a] / d[a], 0) } else { continue };
                    if ta < t {
                        t = ta;
                        face = face_index(a, side);
                    }
                }
                out.push(t.is_finite().then(|| (face, add(view.vp, scale(d, t)))));
            }
        }
        Ok(out)
    }

    fn trace_window(&self, org: V3, d: V3) -> bool {
        self.emitters.iter().any(|em| em.window.hit(org, d).is_some())
    }

    fn face_normal(&self, face: usize) -> V3 {
        let mut v = [0.0; 3];
        let (axis, side) = FACE_AXES[face];
        v[axis] = if side == 0 { 1.0 } else { -1.0 };
        v
    }

    fn base_reflectance(&self, face: usize) -> f64 {
        match face {
            0 => self.room.floor,
            1 => self.room.ceiling,
            _ => self.room.walls,
        }
    }
}

/// (normal axis, side) of the faces in [`Solution`]'s order.
const FACE_AXES: [(usize, usize); 6] = [(2, 0), (2, 1), (1, 0), (1, 1), (0, 0), (0, 1)];

fn face_index(axis: usize, side: usize) -> usize {
    FACE_AXES.iter().position(|&f| f == (axis, side)).expect("six faces")
}

/// A perspective view's ray directions, as `Emitter::picture` and rpict make them.
pub(super) struct Rays {
    vd: V3,
    h: V3,
    v: V3,
    xres: usize,
    yres: usize,
}

impl Rays {
    pub(super) fn new(view: &View, xres: usize, yres: usize) -> Result<Rays, Error> {
        if view.vtype != ViewType::Perspective {
            return Err(Error::Window("only perspective views (-vtv) are supported".into()));
        }
        let vd = unit(view.vd);
        let h = cross(vd, view.vu);
        if norm(h) < 1e-9 {
            return Err(Error::Window("the view up vector is along the view direction".into()));
        }
        let h = scale(unit(h), 2.0 * (0.5 * view.vh.to_radians()).tan());
        let v = scale(unit(cross(h, vd)), 2.0 * (0.5 * view.vv.to_radians()).tan());
        Ok(Rays { vd, h, v, xres, yres })
    }

    /// Through the point (x, y) of the picture, in pixels from its top left corner.
    pub(super) fn dir(&self, x: f64, y: f64) -> V3 {
        let (x, y) = (x / self.xres as f64, 1.0 - y / self.yres as f64);
        unit(add(self.vd, add(scale(self.h, x - 0.5), scale(self.v, y - 0.5))))
    }
}

/// `f` over the rows (or any items), on `threads` threads, back in order and concatenated.
pub(crate) fn par_rows<T: Send>(rows: &[usize], threads: usize, f: impl Fn(usize) -> Vec<T> + Sync) -> Vec<T> {
    let chunk = rows.len().div_ceil(threads.max(1)).max(1);
    let parts: Vec<Vec<T>> = std::thread::scope(|s| {
        let hs: Vec<_> = rows.chunks(chunk).map(|c| s.spawn(|| c.iter().flat_map(|&j| f(j)).collect::<Vec<T>>())).collect();
        hs.into_iter().map(|h| h.join().expect("a picture thread panicked")).collect()
    });
    parts.into_iter().flatten().collect()
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::direct::{Distribution, Emitter, Window};
    use crate::reference::radiosity::{BoxRoom, solve};

    fn room(rho: f64) -> BoxRoom {
        BoxRoom { size: [2.0, 3.0, 2.5], ceiling: rho, walls: rho, floor: rho, openings: vec![[0.5, 1.5, 1.0, 2.0]], opening_reflectance: vec![] }
    }

    fn window() -> Window {
        Window::new(&[[0.5, 0.0, 2.0], [1.5, 0.0, 2.0], [1.5, 0.0, 1.0], [0.5, 0.0, 1.0]], [0.0, 0.0, 1.0]).unwrap()
    }

    /// A directional window: brighter toward the floor, so that a mix-up of ±d shows.
    fn emitter() -> Emitter {
        let b = crate::basis::standard(crate::basis::KLEMS_FULL);
        let radiance: Vec<f64> = (0..b.len()).map(|o| 1.0 + o as f64 / 20.0).collect();
        Emitter::new(window(), Distribution::Patches { basis: b, radiance })
    }

    fn view() -> View {
        View::perspective([1.0, 2.5, 1.2], [0.0, -1.0, 0.1], 70.0, 60.0)
    }

    #[test]
    fn black_room_is_the_window_picture() {
        let em = emitter();
        let sol = solve(&room(0.0), std::slice::from_ref(&em), 0.5, 1e-3).unwrap();
        let (x, y) = (40, 34);
        let got = sol.picture(&view(), x, y, 1).unwrap();
        let want = em.picture(&view(), x, y, 1).unwrap();
        assert!(want.iter().filter(|v| **v > 0.0).count() > 100, "the window is in view");
        assert_eq!(got, want);
    }

    #[test]
    fn a_surface_pixel_is_rho_over_pi_times_the_irradiance() {
        let rho = 0.5;
        let sol = solve(&room(rho), &[emitter()], 0.5, 1e-3).unwrap();
        let v = view();
        let (x, y) = (20, 17);
        let pic = sol.picture(&v, x, y, 1).unwrap();
        let rays = Rays::new(&v, x, y).unwrap();
        // Pixels that see the floor, the east wall and the ceiling: the ray's hit by hand.
        let mut checked = 0;
        for (i, j) in [(10, 16), (19, 8), (10, 0), (2, 12)] {
            let d = rays.dir(i as f64 + 0.5, j as f64 + 0.5);
            let (t, n) = (0..3)
                .filter(|&a| d[a] != 0.0)
                .map(|a| {
                    let (t, side) = if d[a] > 0.0 { ((sol.room.size[a] - v.vp[a]) / d[a], -1.0) } else { (-v.vp[a] / d[a], 1.0) };
                    let mut n = [0.0; 3];
                    n[a] = side;
                    (t, n)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap();
            let p = add(v.vp, scale(d, t));
            if p[1] < 1e-9 {
                continue; // the façade
            }
            let want = rho / std::f64::consts::PI * sol.irradiance(p, n);
            let got = pic[j * x + i];
            assert!(want > 0.0);
            // The pixel's direct light is computed to 1e-3, Solution::irradiance's to 1e-4.
            assert!((got - want).abs() <= 1e-3 * want, "pixel ({i}, {j}) at {p:?}: {got} against {want}");
            checked += 1;
        }
        assert!(checked >= 3);
    }

    #[test]
    fn hit_faces_name_the_face_and_the_window_pixels() {
        let sol = solve(&room(0.5), &[emitter()], 0.5, 1e-3).unwrap();
        let v = view();
        let (x, y) = (20, 17);
        let hits = sol.hit_faces(&v, x, y).unwrap();
        let mask = sol.window_mask(&v, x, y).unwrap();
        for (h, m) in hits.iter().zip(&mask) {
            assert_eq!(h.is_none(), *m, "window pixels and hit_faces agree");
        }
        // Every point lies on its face's plane; the façade and both side walls are seen.
        let size = sol.room.size;
        for (face, p) in hits.iter().flatten() {
            let (axis, side) = FACE_AXES[*face];
            let plane = if side == 0 { 0.0 } else { size[axis] };
            assert!((p[axis] - plane).abs() < 1e-9, "face {face} at {p:?}");
        }
        for f in [2, 4, 5] {
            assert!(hits.iter().flatten().any(|h| h.0 == f), "face {f} in view");
        }
    }

    #[test]
    fn a_point_on_a_face_does_not_see_that_face() {
        let sol = solve(&room(0.5), &[emitter()], 0.5, 1e-3).unwrap();
        // On the floor, the east wall, the ceiling: the same as just off the face (the light
        // is continuous there), at a cell's centre and on a cell's edge.
        for (p, n) in [([0.75, 1.25, 0.0], [0.0, 0.0, 1.0]), ([1.0, 1.5, 0.0], [0.0, 0.0, 1.0]), ([2.0, 1.3, 0.7], [-1.0, 0.0, 0.0]), ([1.2, 2.0, 2.5], [0.0, 0.0, -1.0])] {
            let off = add(p, scale(n, 1e-7));
            let (a, b) = (sol.interreflected(p, n), sol.interreflected(off, n));
            assert!(a > 0.0 && (a - b).abs() <= 1e-5 * b, "at {p:?}: {a} on the face, {b} just off it");
        }
    }
}
