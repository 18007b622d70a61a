//! Scripted simulations: a scene built from parts (a box room, façade windows with glass or
//! a CFS described by a BSDF XML file, a gensky sky, sensor grids, views), written as
//! Radiance scene text and run through oconv, mkillum, rpict and rtrace.
//!
//! The room's façade is the plane y = 0 and the room lies on +y (+x east, +y north, +z up),
//! as in the paper's LESO office: a façade facing south.
//!
//! ```
//! use cfsrad::engine::Engine;
//! use cfsrad::radiance::gensky::{Gensky, Site, SkyType};
//! use cfsrad::radiance::RenderOptions;
//! use cfsrad::scene::{Grid, Pane, Room, Scene, Window};
//!
//! let engine = Engine::ensure()?; // installs the pinned engine on first use
//! let room = Room::leso();
//! let scene = Scene::new()
//!     .room(room.clone())
//!     .window(Window::new("lower", 0.1, 3.35, 0.8, 2.05, Pane::Glass { transmittance: 0.78 }))
//!     .sky(Gensky::new(12, 21, 12.0, Site::LAUSANNE, SkyType::ClearWithSun));
//! let dir = tempfile::tempdir()?;
//! let built = scene.build(engine, dir.path(), &Default::default())?;
//! // The sun stands about 20° high at noon on the winter solstice in Lausanne.
//! let alt = built.sky.as_ref().and_then(|s| s.sun_altitude).unwrap();
//! assert!((alt - 19.7).abs() < 0.5);
//! // Work-plane illuminance with the direct calculation only: sun patches and zeros.
//! let grid = Grid::work_plane(&room, 0.8, 0.5, 0.25);
//! let e = built.illuminance(engine, &grid, &RenderOptions { ab: Some(0), ..Default::default() })?;
//! assert_eq!(e.values.len(), grid.nx * grid.ny);
//! assert!(e.max() > 5_000.0); // somewhere the sun falls on the desk
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod build;
mod geometry;
mod render;
mod sensors;
mod text;

use std::path::{Path, PathBuf};

use crate::picture;
use crate::radiance::gensky::Gensky;
use crate::radiance;

pub use build::{BuildOptions, Built, Reflection, find_mkillum};
pub use geometry::{MkillumSettings, Pane, Room, Window};
pub use sensors::{Grid, GridValues};
pub use text::glass_transmissivity;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Radiance(#[from] radiance::Error),
    #[error(transparent)]
    Picture(#[from] picture::Error),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("mkillum for window {window} failed: {what}")]
    Mkillum { window: String, what: String },
    #[error("invalid scene: {0}")]
    Invalid(String),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A scene description.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub room: Option<Room>,
    pub windows: Vec<Window>,
    pub sky: Option<Gensky>,
    /// Raw Radiance text, by file stem.
    pub texts: Vec<(String, String)>,
    /// Keep gensky's sun but leave out the sky and ground glows (to follow the sun alone).
    pub sun_only: bool,
    /// The user's Radiance files, included as they are (after the generated texts).
    pub files: Vec<PathBuf>,
    /// mkillum inputs of CFS surfaces given as text (a model's windows): (name, input).
    pub cfs_inputs: Vec<(String, String)>,
    /// Where the user's files live: oconv runs there (their `!commands` and relative paths),
    /// and it is searched by every program (RAYPATH).
    pub root: Option<PathBuf>,
}

impl Scene {
    pub fn new() -> Scene {
        Scene::default()
    }
    pub fn room(mut self, r: Room) -> Self {
        self.room = Some(r);
        self
    }
    pub fn window(mut self, w: Window) -> Self {
        self.windows.push(w);
        self
    }
    pub fn sky(mut self, g: Gensky) -> Self {
        self.sky = Some(g);
        self
    }
    /// See [`Scene::sun_only`].
    pub fn sun_only(mut self, on: bool) -> Self {
        self.sun_only = on;
        self
    }
    /// A Radiance file of the user's, included as it is.
    pub fn file(mut self, p: impl Into<PathBuf>) -> Self {
        self.files.push(p.into());
        self
    }
    /// A CFS surface: mkillum's input text (`#@mkillum` line and surfaces), run through our
    /// mkillum like the CFS windows.
    pub fn cfs_input(mut self, name: &str, text: &str) -> Self {
        self.cfs_inputs.push((name.to_string(), text.to_string()));
        self
    }
    /// See [`Scene::root`].
    pub fn root(mut self, dir: &Path) -> Self {
        self.root = Some(dir.to_path_buf());
        self
    }
    /// Raw Radiance scene text, written to `<stem>.rad` and included in the octree.
    pub fn add_text(mut self, stem: &str, text: &str) -> Self {
        self.texts.push((stem.to_string(), text.to_string()));
        self
    }

    fn check(&self) -> Result<(), Error> {
        let bad = |s: String| Err(Error::Invalid(s));
        if let Some(r) = &self.room {
            if !(r.width > 0.0 && r.depth > 0.0 && r.height > 0.0) {
                return bad(format!(
                    "room dimensions must be positive, got {} x {} x {}",
                    r.width, r.depth, r.height
                ));
            }
            for (n, v) in [
                ("ceiling", r.ceiling),
                ("walls", r.walls),
                ("floor", r.floor),
            ] {
                if !(0.0..=1.0).contains(&v) {
                    return bad(format!("{n} reflectance must be in [0, 1], got {v}"));
                }
            }
        }
        for (i, w) in self.windows.iter().enumerate() {
            if w.name.is_empty()
                || !w
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return bad(format!(
                    "window name {:?} must be letters, digits, _ or -",
                    w.name
                ));
            }
            if self.windows[..i].iter().any(|o| o.name == w.name) {
                return bad(format!("two windows are called {}", w.name));
            }
            if !(w.x1 > w.x0 && w.z1 > w.z0) {
                return bad(format!("window {}: x0 < x1 and z0 < z1 needed", w.name));
            }
            if let Some(r) = &self.room
                && (w.x0 < 0.0 || w.x1 > r.width || w.z0 < 0.0 || w.z1 > r.height)
            {
                return bad(format!(
                    "window {} lies outside the façade (0..{} x 0..{})",
                    w.name, r.width, r.height
                ));
            }
            for o in &self.windows[..i] {
                if w.x0 < o.x1 && o.x0 < w.x1 && w.z0 < o.z1 && o.z0 < w.z1 {
                    return bad(format!("windows {} and {} overlap", o.name, w.name));
                }
            }
            match &w.pane {
                Pane::Glass { transmittance }
                    if !(*transmittance > 0.0 && *transmittance < 0.92) =>
                {
                    return bad(format!(
                        "window {}: glass transmittance must be in (0, 0.92), got {transmittance}",
                        w.name
                    ));
                }
                Pane::Cfs { xml, .. } if xml.to_string_lossy().contains(char::is_whitespace) => {
                    return bad(format!(
                        "window {}: the BSDF file name may not contain spaces: {}",
                        w.name,
                        xml.display()
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }
}
