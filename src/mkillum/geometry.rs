//! Surfaces mkillum's BSDF mode handles (polygons, rings): frame, area, random points.

use super::scene::Prim;
use rand::Rng;

pub type V3 = [f64; 3];

pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The BSDF frame of a surface (conventions.md §1): z = normal (into the room),
/// x = normalize(up × z), y = z × x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub x: V3,
    pub y: V3,
    pub z: V3,
}

impl Frame {
    pub fn new(normal: V3, up: V3) -> Option<Frame> {
        let z = scale(normal, 1.0 / norm(normal));
        let x = cross(up, z);
        let n = norm(x);
        // Up within ~0.06° of the normal leaves the azimuth undefined.
        if n.is_nan() || n <= 1e-3 {
            return None;
        }
        let x = scale(x, 1.0 / n);
        Some(Frame {
            x,
            y: cross(z, x),
            z,
        })
    }
    /// World vector of frame coordinates.
    pub fn to_world(&self, v: V3) -> V3 {
        add(
            add(scale(self.x, v[0]), scale(self.y, v[1])),
            scale(self.z, v[2]),
        )
    }
    pub fn to_local(&self, w: V3) -> V3 {
        [dot(w, self.x), dot(w, self.y), dot(w, self.z)]
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Polygon(Vec<V3>),
    Ring { centre: V3, r0: f64, r1: f64 },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    pub shape: Shape,
    /// Unit normal (Radiance's: right-hand rule for polygons, the given direction for rings).
    pub normal: V3,
    pub area: f64,
}

impl Surface {
    /// The surface of a polygon or ring primitive; Err says what is wrong with it.
    pub fn of(p: &Prim) -> Result<Surface, String> {
        match p.ptype.as_str() {
            "polygon" => {
                let r = &p.rargs;
                if r.len() < 9 || !r.len().is_multiple_of(3) {
                    return Err(format!(
                        "a polygon needs 3 or more vertices (a multiple of 3 reals, at least 9), it has {} reals",
                        r.len()
                    ));
                }
                let verts: Vec<V3> = r.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                // Newell's method: the normal of the polygon as Radiance orients it.
                let mut n = [0.0; 3];
                for k in 0..verts.len() {
                    let (a, b) = (verts[k], verts[(k + 1) % verts.len()]);
                    n = add(n, cross(a, b));
                }
                let len = norm(n);
                if !(len.is_finite() && len > 0.0) {
                    return Err("the polygon has no area (its vertices are on a line)".into());
                }
                Ok(Surface {
                    shape: Shape::Polygon(verts),
                    normal: scale(n, 1.0 / len),
                    area: 0.5 * len,
                })
            }
            "ring" => {
                let r = &p.rargs;
                if r.len() != 8 {
                    return Err(format!(
                        "a ring needs 8 reals (centre, normal, r0, r1), it has {}",
                        r.len()
                    ));
                }
                let d = [r[3], r[4], r[5]];
                let len = norm(d);
                if len.is_nan() || len <= 0.0 {
                    return Err("the ring's normal is a zero vector".into());
                }
                let (r0, r1) = (r[6].min(r[7]), r[6].max(r[7]));
                if r0 < 0.0 || r1 <= r0 {
                    return Err(format!(
                        "the ring's radii ({}, {}) must satisfy 0 <= r0 < r1",
                        r[6], r[7]
                    ));
                }
                let area = std::f64::consts::PI * (r1 * r1 - r0 * r0);
                Ok(Surface {
                    shape: Shape::Ring {
                        centre: [r[0], r[1], r[2]],
                        r0,
                        r1,
                    },
                    normal: scale(d, 1.0 / len),
                    area,
                })
            }
            t => Err(format!(
                "mkillum's BSDF mode handles polygons and rings, not {t}"
            )),
        }
    }

    /// A point uniformly distributed on the surface.
    pub fn sample_point<R: Rng>(&self, frame: &Frame, rng: &mut R) -> V3 {
        match &self.shape {
            Shape::Ring { centre, r0, r1 } => {
                let r = (r0 * r0 + rng.r#gen::<f64>() * (r1 * r1 - r0 * r0)).sqrt();
                let a = std::f64::consts::TAU * rng.r#gen::<f64>();
                add(
                    *centre,
                    add(scale(frame.x, r * a.cos()), scale(frame.y, r * a.sin())),
                )
            }
            Shape::Polygon(v) => {
                let o = v[0];
                let pts: Vec<(f64, f64)> = v
                    .iter()
                    .map(|p| (dot(sub(*p, o), frame.x), dot(sub(*p, o), frame.y)))
                    .collect();
                let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
                for &(x, y) in &pts {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
                // Rejection in the bounding box works for any simple polygon, convex or not.
                for _ in 0..10_000 {
                    let (x, y) = (
                        x0 + rng.r#gen::<f64>() * (x1 - x0),
                        y0 + rng.r#gen::<f64>() * (y1 - y0),
                    );
                    if inside(&pts, x, y) {
                        let plane = dot(sub(v[0], o), frame.z);
                        return add(
                            o,
                            add(
                                add(scale(frame.x, x), scale(frame.y, y)),
                                scale(frame.z, plane),
                            ),
                        );
                    }
                }
                let n = v.len() as f64;
                v.iter().fold([0.0; 3], |a, p| add(a, scale(*p, 1.0 / n)))
            }
        }
    }
}

/// Even-odd point-in-polygon test.
fn inside(pts: &[(f64, f64)], x: f64, y: f64) -> bool {
    let mut c = false;
    let n = pts.len();
    for i in 0..n {
        let (xi, yi) = pts[i];
        let (xj, yj) = pts[(i + n - 1) % n];
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            c = !c;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn prim(t: &str, r: &[f64]) -> Prim {
        Prim {
            modifier: "void".into(),
            ptype: t.into(),
            name: "w".into(),
            sargs: vec![],
            iargs: vec![],
            rargs: r.to_vec(),
            origin: "t".into(),
        }
    }

    #[test]
    fn paper_window_frame() {
        // conventions.md §1: the Table 2 window has z = +Y, x = -X, y = +Z.
        let s = Surface::of(&prim(
            "polygon",
            &[0.1, 0.0, 2.7, 3.35, 0.0, 2.7, 3.35, 0.0, 2.1, 0.1, 0.0, 2.1],
        ))
        .unwrap();
        let f = Frame::new(s.normal, [0.0, 0.0, 1.0]).unwrap();
        let close = |a: V3, b: V3| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-12);
        assert!(
            close(f.z, [0.0, 1.0, 0.0])
                && close(f.x, [-1.0, 0.0, 0.0])
                && close(f.y, [0.0, 0.0, 1.0]),
            "{f:?}"
        );
        assert!((s.area - 3.25 * 0.6).abs() < 1e-12);
        assert!(Frame::new([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]).is_none());
    }

    #[test]
    fn points_stay_on_the_surface() {
        // An L-shaped (non-convex) polygon in the plane z = 1, facing -z.
        let l = [
            0.0, 0.0, 1.0, 0.0, 2.0, 1.0, 1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 2.0, 1.0, 1.0, 2.0, 0.0,
            1.0,
        ];
        let s = Surface::of(&prim("polygon", &l)).unwrap();
        assert!((s.area - 3.0).abs() < 1e-12);
        let f = Frame::new(s.normal, [0.0, 1.0, 0.0]).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut in_cut = 0;
        for _ in 0..3000 {
            let p = s.sample_point(&f, &mut rng);
            assert!((p[2] - 1.0).abs() < 1e-12);
            assert!((0.0..=2.0).contains(&p[0]) && (0.0..=2.0).contains(&p[1]));
            if p[0] > 1.0 && p[1] > 1.0 {
                in_cut += 1;
            }
        }
        assert_eq!(in_cut, 0);
        let r = Surface::of(&prim("ring", &[0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.5, 1.0])).unwrap();
        let f = Frame::new(r.normal, [0.0, 1.0, 0.0]).unwrap();
        for _ in 0..1000 {
            let p = r.sample_point(&f, &mut rng);
            let d = norm(p);
            assert!(p[2].abs() < 1e-12 && (0.5 - 1e-12..=1.0 + 1e-12).contains(&d));
        }
    }
}
