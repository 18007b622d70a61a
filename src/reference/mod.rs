//! Exact answers, computed without the renderer, to judge what the renderer gives.
//!
//! - [`sky`]: gensky's and gendaylit's skies as radiance functions (read from their output
//!   text) and their suns.
//! - [`direct`]: a window's emission into the room, L(o) = Σ_i f(o, i) E(i) for a matrix
//!   window (or a Lambertian one, or plain glass), and the light it gives at any point
//!   (view-factor integral over the window polygon) and per pixel of a perspective view.
//! - [`radiosity`]: the interreflected light of a box room of Lambertian surfaces lit by
//!   such windows.
//!
//! See `docs/reference.md` for the conventions and how each answer was checked.

pub mod direct;
pub mod picture;
pub mod radiosity;
pub mod sky;

pub use direct::{Distribution, Emitter, Quadrature, SunSpread, Window, incident_irradiance, window_radiance};
pub use sky::{CieKind, Daylight, SkyModel, Sun};

/// A vector in world coordinates (Radiance's: +X east, +Y north, +Z up) unless stated.
pub type V3 = [f64; 3];

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{file}:{line}: {what}")]
    Sky { file: String, line: usize, what: String },
    #[error("window: {0}")]
    Window(String),
    #[error("{0}")]
    Bsdf(#[from] crate::bsdf::Error),
    #[error("room: {0}")]
    Room(String),
}

pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub(crate) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
pub(crate) fn unit(a: V3) -> V3 {
    scale(a, 1.0 / norm(a))
}

/// Projected solid angle of a polygon seen from `p` facing `n` (Lambert), the polygon first
/// clipped to the half-space in front of the sensor.
pub fn projected_solid_angle(poly: &[V3], p: V3, n: V3) -> f64 {
    let mut clipped: Vec<V3> = Vec::with_capacity(poly.len() + 2);
    let side = |q: V3| dot(sub(q, p), n);
    let all_front = poly.iter().all(|q| side(*q) >= 0.0);
    let src: Vec<V3> = if all_front {
        poly.to_vec()
    } else {
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (sa, sb) = (side(a), side(b));
            if sa >= 0.0 {
                clipped.push(a);
            }
            if (sa >= 0.0) != (sb >= 0.0) {
                let t = sa / (sa - sb);
                clipped.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])]);
            }
        }
        if clipped.len() < 3 {
            return 0.0;
        }
        clipped
    };
    let mut s = 0.0;
    for k in 0..src.len() {
        let (a, b) = (sub(src[k], p), sub(src[(k + 1) % src.len()], p));
        let c = cross(a, b);
        let cn = norm(c);
        if cn < 1e-300 {
            continue;
        }
        let beta = cn.atan2(dot(a, b));
        s += beta * dot(n, c) / cn;
    }
    0.5 * s.abs()
}

