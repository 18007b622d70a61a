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
