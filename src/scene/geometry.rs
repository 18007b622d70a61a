//! The room and its façade windows: dimensions, reflectances, what fills each opening.

use std::path::PathBuf;

/// A box room behind a façade at y = 0: x in [0, width], y in [0, depth], z in [0, height].
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    pub width: f64,
    pub depth: f64,
    pub height: f64,
    /// Grey (diffuse) reflectances.
    pub ceiling: f64,
    pub walls: f64,
    pub floor: f64,
}

impl Room {
    /// The LESO office assumed by the demo: 3.45 m wide, 6 m deep, 2.9 m high; ceiling 0.8,
    /// walls 0.6, floor 0.3.
    pub fn leso() -> Room {
        Room {
            width: 3.45,
            depth: 6.0,
            height: 2.9,
            ceiling: 0.8,
            walls: 0.6,
            floor: 0.3,
        }
    }
}

/// What fills a window opening.
#[derive(Debug, Clone, PartialEq)]
pub enum Pane {
    /// Radiance `glass` with this normal-incidence transmittance (e.g. 0.78 for double glazing).
    Glass { transmittance: f64 },
    /// A complex fenestration system: a void polygon that mkillum turns into a light source
    /// from the BSDF in `xml` (our mkillum's `d=file.xml`).
    Cfs {
        xml: PathBuf,
        settings: MkillumSettings,
    },
    /// Nothing: a hole.
    Open,
}

/// The `#@mkillum` settings of a CFS window.
#[derive(Debug, Clone, PartialEq)]
pub struct MkillumSettings {
    /// `s=`: samples per incident patch.
    pub samples: u32,
    /// `l+`: sample light sources (the sun) on their own.
    pub lights: bool,
    /// `u=`: the up axis of the BSDF frame.
    pub up: String,
    /// More `#@mkillum` variables, verbatim.
    pub extra: Vec<String>,
}

impl Default for MkillumSettings {
    /// The paper's Table 2: `s=40000 l+ u=+Z`.
    fn default() -> Self {
        MkillumSettings {
            samples: 40000,
            lights: true,
            up: "+Z".into(),
            extra: Vec::new(),
        }
    }
}

/// A rectangular window in the façade (y = 0), x in [x0, x1], z in [z0, z1].
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    pub name: String,
    pub x0: f64,
    pub x1: f64,
    pub z0: f64,
    pub z1: f64,
    pub pane: Pane,
}

impl Window {
    pub fn new(name: &str, x0: f64, x1: f64, z0: f64, z1: f64, pane: Pane) -> Window {
        Window {
            name: name.to_string(),
            x0,
            x1,
            z0,
            z1,
            pane,
        }
    }

    /// The polygon's vertices, ordered so that the normal points into the room (+y), as in
    /// the paper's Table 2.
    pub fn vertices(&self) -> [[f64; 3]; 4] {
        [
            [self.x0, 0.0, self.z1],
            [self.x1, 0.0, self.z1],
            [self.x1, 0.0, self.z0],
            [self.x0, 0.0, self.z0],
        ]
    }

    /// The window cut in `nx` × `nz` equal elements: their centres (on y = 0), row by row in
    /// z within each column in x, and the area of one element.
    pub fn elements(&self, nx: usize, nz: usize) -> (Vec<[f64; 3]>, f64) {
        let (dx, dz) = ((self.x1 - self.x0) / nx as f64, (self.z1 - self.z0) / nz as f64);
        let centres = (0..nx)
            .flat_map(|a| (0..nz).map(move |c| [self.x0 + (a as f64 + 0.5) * dx, 0.0, self.z0 + (c as f64 + 0.5) * dz]))
            .collect();
        (centres, dx * dz)
    }
}
