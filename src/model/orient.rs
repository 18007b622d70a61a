//! Which side of each window faces the room: rays from the window into both half-spaces
//! through the model (CFS openings open); the room is the side where fewer rays escape to
//! the sky. Where that does not decide, the side holding the sensors does.

use super::{Error, Model};
use crate::engine::Engine;
use crate::mkillum::geometry::{add, dot, scale, sub};
use crate::radiance::RenderOptions;
use crate::radiance::rtrace::{Ray, Rtrace};

/// Rays per half-space (an 8 × 8 stratified cosine pattern: deterministic).
const RAYS: usize = 64;

/// What was found for one window.
#[derive(Debug, Clone, PartialEq)]
pub struct Side {
    /// Escaping rays on the side of the first polygon's right-hand normal, and on the other.
    pub escape_front: usize,
    pub escape_back: usize,
    /// Sensors in front of / behind the window's plane.
    pub sensors_front: usize,
    pub sensors_back: usize,
}

fn directions(n: [f64; 3]) -> Vec<[f64; 3]> {
    let (u, v) = super::geometry::plane_axes(n);
    let mut d = Vec::with_capacity(RAYS);
    for i in 0..8 {
        for j in 0..8 {
            let (a, b) = ((i as f64 + 0.5) / 8.0, (j as f64 + 0.5) / 8.0);
            let (r, phi) = (a.sqrt(), 2.0 * std::f64::consts::PI * b);
            let z = (1.0 - a).sqrt();
            d.push(add(add(scale(u, r * phi.cos()), scale(v, r * phi.sin())), scale(n, z)));
        }
    }
    d
}

/// Traces every window's rays in `octree` (the model without its CFS windows) and decides
/// each window's room side; sets `room_normal` and `orientation_note`.
pub fn orient(model: &mut Model, engine: &Engine, octree: &std::path::Path) -> Result<Vec<Side>, Error> {
    let (sensors, _) = model.all_sensors();
    let mut rays = Vec::new();
    for w in &model.windows {
        let p = &w.polygons[0];
        let n = p.normal();
        let c = p.centroid();
        let eps = 1e-4 * w.area().sqrt().max(1e-3);
        for s in [1.0, -1.0] {
            let ns = scale(n, s);
            let o = add(c, scale(ns, eps));
            rays.extend(directions(ns).into_iter().map(|d| Ray::new(o, d)));
        }
    }
    let rt = Rtrace::new(octree).options(RenderOptions { ab: Some(0), ..Default::default() }).output("L").cwd(&model.root);
    let mut proc_ = rt.spawn(engine)?;
    let mut lengths = Vec::with_capacity(rays.len());
    proc_.trace_raw(&rays, &mut lengths)?;
    proc_.finish()?;
    let mut out = Vec::new();
    for (k, w) in model.windows.iter_mut().enumerate() {
        let chunk = &lengths[k * 2 * RAYS..(k + 1) * 2 * RAYS];
        let esc = |c: &[f32]| c.iter().filter(|&&l| l > 1e9).count();
        let (ef, eb) = (esc(&chunk[..RAYS]), esc(&chunk[RAYS..]));
        let n = w.polygons[0].normal();
        let c = w.polygons[0].centroid();
        let sf = sensors.iter().filter(|s| dot(sub([s[0], s[1], s[2]], c), n) > 0.0).count();
        let side = Side { escape_front: ef, escape_back: eb, sensors_front: sf, sensors_back: sensors.len() - sf };
        let clear = ef.abs_diff(eb) >= RAYS / 5;
        let front = if clear {
            w.orientation_note = format!("room side by geometry: {} of {RAYS} rays escape on it, {} on the other", ef.min(eb), ef.max(eb));
            ef < eb
        } else if side.sensors_front != side.sensors_back {
            w.orientation_note = format!("room side by the sensors ({} on it, {} behind); the geometry did not tell ({ef} and {eb} of {RAYS} rays escape)", sf.max(side.sensors_back), sf.min(side.sensors_back));
            side.sensors_front > side.sensors_back
        } else {
            return Err(Error::at(&w.origin, format!("window '{}': cannot tell which side faces the room ({ef} of {RAYS} rays escape in front of it, {eb} behind, and no sensor decides): close the room around it", w.name)));
        };
        w.room_normal = if front { n } else { scale(n, -1.0) };
        out.push(side);
    }
    Ok(out)
}
