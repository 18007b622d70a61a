//! The exact reference of the office and the simple scene (radiosity of the box room with
//! the windows' directional emission), its picture without the renderer, and each method's
//! pictures against it.

use super::*;
use crate::reference::radiosity::{self, BoxRoom, Solution};
use crate::reference::{self as exact, Daylight, Emitter, SunSpread};

/// The scene's windows as the exact reference sees them: the CFS from its `Transmission
/// Front` matrix `m` (the sun in its column), the lower glazing as Radiance `glass`.
pub fn emitters(engine: &Engine, spec: &SceneSpec, m: &Matrix) -> anyhow::Result<Vec<Emitter>> {
    let light = match &spec.sky {
        SkySpec::Gensky(g) => Daylight::parse(&g.run(engine)?.text, "gensky")?,
        SkySpec::Text(_) => return Err(anyhow!("the exact reference needs a gensky sky")),
    };
    let mut em = vec![Emitter::matrix_window(exact::Window::new(&spec.upper.vertices(), [0.0, 0.0, 1.0])?, m, &light, SunSpread::Column)];
    if let Some(l) = &spec.lower {
        let tn = match l.pane {
            Pane::Glass { transmittance } => crate::scene::glass_transmissivity(transmittance),
            _ => return Err(anyhow!("the exact reference knows plain glass only in the lower window")),
        };
        em.push(Emitter::glass_window(exact::Window::new(&l.vertices(), [0.0, 0.0, 1.0])?, tn, &light));
    }
    Ok(em)
}

/// The scene's box room solved with cells of about `h` m.
pub fn solve_room(spec: &SceneSpec, emitters: &[Emitter], h: f64) -> anyhow::Result<Solution> {
    let mut windows = vec![spec.upper.clone()];
    windows.extend(spec.lower.iter().cloned());
    let room = BoxRoom::from_scene(&spec.room, &windows);
    Ok(radiosity::solve(&room, emitters, h, 1e-3)?)
}
