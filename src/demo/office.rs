//! The LESO office as scene parts (`crate::scene`), for the bench and tests that script
//! their own scenes. The demo itself runs the office's model (`model::leso`, `crate::run`).

use crate::picture;
use crate::radiance::gensky::{Gensky, Site, SkyType};
use crate::radiance::rpict::View;
use crate::scene::{Pane, Room, Window};

use super::GLASS_T;

/// The office as assumed (the paper gives only the upper window).
pub fn room() -> Room {
    Room::leso()
}

pub fn lower_window() -> Window {
    Window::new(
        "lower",
        0.1,
        3.35,
        0.8,
        2.05,
        Pane::Glass {
            transmittance: GLASS_T,
        },
    )
}

/// The paper's Table 2 upper window with the given pane.
pub fn upper_window(pane: Pane) -> Window {
    Window::new("upper", 0.1, 3.35, 2.1, 2.7, pane)
}

/// The interior view: from just inside the façade into the room (north), so that the
/// ceiling near the window, the floor's sun patches and the back wall are in view; east is
/// on the right.
pub fn view() -> View {
    View::perspective([1.725, 0.3, 1.35], [0.0, 1.0, 0.08], 95.0, 78.0)
}

pub fn sky(month: u32, day: u32) -> Gensky {
    Gensky::new(month, day, 12.0, Site::LAUSANNE, SkyType::ClearWithSun)
}

/// The sun's luminous flux (lm) falling on the upper window from outside, from gensky's own
/// `solar` light and `sun` source: 179·L·Ω·cos(incidence)·area.
pub fn sun_on_upper_window(sky_text: &str) -> Option<f64> {
    let sun = crate::radiance::gensky::solar_source(sky_text)?;
    let (rgb, dir, norm, omega) = (sun.rgb, sun.dir, sun.norm(), sun.solid_angle());
    let w = upper_window(Pane::Open);
    let cos_i = (-dir[1] / norm).max(0.0);
    Some(picture::luminance64(rgb) * omega * cos_i * (w.x1 - w.x0) * (w.z1 - w.z0))
}
