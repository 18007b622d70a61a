//! Polygons of the user's geometry: normal, area, centroid, plane checks, points on them.

use super::{Error, Origin};
use crate::mkillum::geometry::{V3, add, cross, dot, norm, scale, sub};

/// A Radiance `polygon` as read: its modifier, name and vertices, and where it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    pub modifier: String,
    pub name: String,
    pub vertices: Vec<V3>,
    pub origin: Origin,
}

impl Polygon {
    /// Newell's vector: along the right-hand normal, twice the area long.
    fn newell(&self) -> V3 {
        let p = &self.vertices;
        let mut n = [0.0; 3];
        for k in 0..p.len() {
            n = add(n, cross(p[k], p[(k + 1) % p.len()]));
        }
        n
    }

    pub fn area(&self) -> f64 {
        0.5 * norm(self.newell())
    }

    /// The unit right-hand-rule normal (Radiance's front side).
    pub fn normal(&self) -> V3 {
        let n = self.newell();
        scale(n, 1.0 / norm(n))
    }

    /// The area-weighted centroid.
    pub fn centroid(&self) -> V3 {
        let p = &self.vertices;
        let (mut c, mut w) = ([0.0; 3], 0.0);
        for k in 1..p.len() - 1 {
            let a = 0.5 * norm(cross(sub(p[k], p[0]), sub(p[k + 1], p[0])));
            let m = scale(add(add(p[0], p[k]), p[k + 1]), 1.0 / 3.0);
            c = add(c, scale(m, a));
            w += a;
        }
        if w > 0.0 { scale(c, 1.0 / w) } else { p[0] }
    }

    /// The vertices in the order whose right-hand normal points along `n`'s side.
    pub fn facing(&self, n: V3) -> Vec<V3> {
        let mut v = self.vertices.clone();
        if dot(self.newell(), n) < 0.0 {
            v.reverse();
        }
        v
    }

    /// A window pane must be a real plane figure: 3+ vertices, area, flat.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |w: String| Err(Error::at(&self.origin, format!("polygon '{}': {w}", self.name)));
        if self.vertices.len() < 3 {
            return bad(format!("needs 3 vertices or more, has {}", self.vertices.len()));
        }
        let a = self.area();
        let size = self.vertices.iter().map(|v| norm(sub(*v, self.vertices[0]))).fold(0.0, f64::max);
        if !(a > 1e-9 * size * size && a > 0.0) {
            return bad("has no area (its vertices are on one line or the same point)".into());
        }
        let n = self.normal();
        for (k, v) in self.vertices.iter().enumerate() {
            let off = dot(sub(*v, self.vertices[0]), n).abs();
            if off > 1e-3 * size.max(1e-9) {
                return bad(format!("is not planar: vertex {k} lies {off:.4} units off its plane"));
            }
        }
        Ok(())
    }

    /// Where the ray `org + t·dir` crosses the polygon (any simple polygon, by the crossing
    /// number in its plane).
    pub fn hit(&self, org: V3, dir: V3) -> Option<f64> {
        let n = self.normal();
        let den = dot(dir, n);
        if den.abs() < 1e-12 {
            return None;
        }
        let t = dot(sub(self.vertices[0], org), n) / den;
        if t.is_nan() || t <= 0.0 {
            return None;
        }
        let q = add(org, scale(dir, t));
        self.contains(q).then_some(t)
    }

    /// Whether a point of the polygon's plane lies inside it.
    pub fn contains(&self, q: V3) -> bool {
        let (u, v) = plane_axes(self.normal());
        let p: Vec<(f64, f64)> = self.vertices.iter().map(|x| (dot(*x, u), dot(*x, v))).collect();
        let (qx, qy) = (dot(q, u), dot(q, v));
        let mut inside = false;
        for k in 0..p.len() {
            let (a, b) = (p[k], p[(k + 1) % p.len()]);
            if (a.1 > qy) != (b.1 > qy) && qx < a.0 + (qy - a.1) * (b.0 - a.0) / (b.1 - a.1) {
                inside = !inside;
            }
        }
        inside
    }

    /// Cell centres of a square grid of `spacing` in the polygon's plane that fall inside it.
    pub fn grid_points(&self, spacing: f64) -> Vec<V3> {
        let n = self.normal();
        let (u, v) = plane_axes(n);
        let o = self.vertices[0];
        let coords: Vec<(f64, f64)> = self.vertices.iter().map(|x| (dot(sub(*x, o), u), dot(sub(*x, o), v))).collect();
        let (mut u0, mut u1, mut v0, mut v1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (a, b) in &coords {
            (u0, u1, v0, v1) = (u0.min(*a), u1.max(*a), v0.min(*b), v1.max(*b));
        }
        let (nu, nv) = (((u1 - u0) / spacing).floor() as usize, ((v1 - v0) / spacing).floor() as usize);
        // Centre the cells on the extent (the peers' grids are centred too).
        let (su, sv) = (u0 + 0.5 * (u1 - u0 - nu as f64 * spacing), v0 + 0.5 * (v1 - v0 - nv as f64 * spacing));
        let mut pts = Vec::new();
        for j in 0..nv {
            for i in 0..nu {
                let (a, b) = (su + (i as f64 + 0.5) * spacing, sv + (j as f64 + 0.5) * spacing);
                let q = add(o, add(scale(u, a), scale(v, b)));
                if self.contains(q) {
                    pts.push(q);
                }
            }
        }
        pts
    }
}

/// Two unit axes spanning the plane normal to `n` (u horizontal where it can be).
pub fn plane_axes(n: V3) -> (V3, V3) {
    let up = if n[2].abs() < 0.9 { [0.0, 0.0, 1.0] } else { [0.0, 1.0, 0.0] };
    let u = cross(up, n);
    let u = scale(u, 1.0 / norm(u));
    (u, cross(n, u))
}

/// The axis-aligned bounds of points.
pub fn bounds(points: impl IntoIterator<Item = V3>) -> Option<(V3, V3)> {
    let mut it = points.into_iter();
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| ([0, 1, 2].map(|k| lo[k].min(p[k])), [0, 1, 2].map(|k| hi[k].max(p[k])))))
}
