//! The window: a planar convex polygon with its BSDF frame.

use crate::mkillum::geometry::Frame;
use crate::reference::{Error, V3, add, cross, dot, norm, scale, sub, unit};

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
        if area.is_nan() || area <= 0.0 {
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
        if t.is_nan() || t <= 0.0 {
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
    pub(super) fn pieces(&self) -> Vec<(V3, V3, V3, bool)> {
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
