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

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::engine::Engine;
use crate::picture::{self, Picture};
use crate::radiance::gensky::{Gensky, Sky};
use crate::radiance::rpict::{Rpict, View};
use crate::radiance::rtrace::{Ray, Rtrace};
use crate::radiance::{self, RenderOptions};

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

/// Rectangular grid of sensors: point (i, j) = origin + i·dx·u + j·dy·v, facing `normal`.
/// Values are stored row-major, `values[j * nx + i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub name: String,
    pub origin: [f64; 3],
    pub u: [f64; 3],
    pub v: [f64; 3],
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
    pub normal: [f64; 3],
}

impl Grid {
    /// Horizontal sensors facing up at `height`, cells of `spacing` metres, keeping `margin`
    /// from the walls; i runs along +x (west to east), j along +y (away from the façade).
    pub fn work_plane(room: &Room, height: f64, spacing: f64, margin: f64) -> Grid {
        Grid::horizontal("workplane", room, height, spacing, margin, [0.0, 0.0, 1.0])
    }

    /// The same layout just under the ceiling, facing down.
    pub fn ceiling(room: &Room, spacing: f64, margin: f64) -> Grid {
        Grid::horizontal(
            "ceiling",
            room,
            room.height - 0.005,
            spacing,
            margin,
            [0.0, 0.0, -1.0],
        )
    }

    /// The same layout just above the floor, facing up.
    pub fn floor(room: &Room, spacing: f64, margin: f64) -> Grid {
        Grid::horizontal("floor", room, 0.005, spacing, margin, [0.0, 0.0, 1.0])
    }

    fn horizontal(
        name: &str,
        room: &Room,
        z: f64,
        spacing: f64,
        margin: f64,
        normal: [f64; 3],
    ) -> Grid {
        let n = |len: f64| (((len - 2.0 * margin) / spacing).floor() as usize).max(1);
        let (nx, ny) = (n(room.width), n(room.depth));
        // centre the cells in the room
        let x0 = (room.width - (nx as f64 - 1.0) * spacing) / 2.0;
        let y0 = (room.depth - (ny as f64 - 1.0) * spacing) / 2.0;
        Grid {
            name: name.to_string(),
            origin: [x0, y0, z],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 1.0, 0.0],
            nx,
            ny,
            dx: spacing,
            dy: spacing,
            normal,
        }
    }

    /// Sensors covering every inner surface but the façade (floor, ceiling, back, west and
    /// east walls), one per cell of about `spacing` metres, 1 mm off the surface, facing into
    /// the room. Σ E·dx·dy over them is the light flux landing on those surfaces.
    pub fn room_surfaces(room: &Room, spacing: f64) -> Vec<Grid> {
        let (w, d, h) = (room.width, room.depth, room.height);
        let cells = |len: f64| ((len / spacing).ceil() as usize).max(1);
        let e = 0.001;
        let mk = |name: &str,
                  corner: [f64; 3],
                  u: [f64; 3],
                  lu: f64,
                  v: [f64; 3],
                  lv: f64,
                  normal: [f64; 3]| {
            let (nx, ny) = (cells(lu), cells(lv));
            let (dx, dy) = (lu / nx as f64, lv / ny as f64);
            let origin =
                [0, 1, 2].map(|k| corner[k] + 0.5 * dx * u[k] + 0.5 * dy * v[k] + e * normal[k]);
            Grid {
                name: name.to_string(),
                origin,
                u,
                v,
                nx,
                ny,
                dx,
                dy,
                normal,
            }
        };
        vec![
            mk(
                "floor",
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                w,
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, 1.0],
            ),
            mk(
                "ceiling",
                [0.0, 0.0, h],
                [1.0, 0.0, 0.0],
                w,
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, -1.0],
            ),
            mk(
                "back_wall",
                [0.0, d, 0.0],
                [1.0, 0.0, 0.0],
                w,
                [0.0, 0.0, 1.0],
                h,
                [0.0, -1.0, 0.0],
            ),
            mk(
                "west_wall",
                [0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, 1.0],
                h,
                [1.0, 0.0, 0.0],
            ),
            mk(
                "east_wall",
                [w, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, 1.0],
                h,
                [-1.0, 0.0, 0.0],
            ),
        ]
    }

    /// The sensor positions, row-major.
    pub fn points(&self) -> Vec<[f64; 3]> {
        let mut p = Vec::with_capacity(self.nx * self.ny);
        for j in 0..self.ny {
            for i in 0..self.nx {
                let (a, b) = (i as f64 * self.dx, j as f64 * self.dy);
                p.push([0, 1, 2].map(|k| self.origin[k] + a * self.u[k] + b * self.v[k]));
            }
        }
        p
    }
}

/// Illuminance (lux) at a grid's sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct GridValues {
    pub nx: usize,
    pub ny: usize,
    pub points: Vec<[f64; 3]>,
    /// lux, `values[j * nx + i]`
    pub values: Vec<f64>,
}

impl GridValues {
    pub fn mean(&self) -> f64 {
        self.values.iter().sum::<f64>() / self.values.len().max(1) as f64
    }
    pub fn min(&self) -> f64 {
        self.values.iter().copied().fold(f64::INFINITY, f64::min)
    }
    pub fn max(&self) -> f64 {
        self.values
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// min / mean.
    pub fn uniformity(&self) -> f64 {
        let m = self.mean();
        if m > 0.0 { self.min() / m } else { 0.0 }
    }
    /// Illuminance-weighted mean position (where the light falls).
    pub fn centroid(&self) -> [f64; 3] {
        let s: f64 = self.values.iter().sum();
        if s <= 0.0 {
            return [f64::NAN; 3];
        }
        let mut c = [0.0; 3];
        for (p, v) in self.points.iter().zip(&self.values) {
            for k in 0..3 {
                c[k] += p[k] * v / s;
            }
        }
        c
    }

    /// CSV: one line per sensor, `x,y,z,lux`.
    pub fn write_csv(&self, path: &Path) -> Result<(), Error> {
        crate::fsutil::write_atomic(path, |w| {
            writeln!(w, "x_m,y_m,z_m,illuminance_lux")?;
            for (p, v) in self.points.iter().zip(&self.values) {
                writeln!(w, "{:.3},{:.3},{:.3},{:.1}", p[0], p[1], p[2], v)?;
            }
            Ok(())
        })
        .map_err(io_err(path))
    }
}

/// Where our `mkillum` binary is, and what rtrace options it gets.
#[derive(Debug, Clone, Default)]
pub struct BuildOptions {
    /// The mkillum program; None = [`find_mkillum`].
    pub mkillum: Option<PathBuf>,
    /// rtrace options passed to mkillum.
    pub mkillum_options: RenderOptions,
}

/// Looks for this crate's `mkillum` binary: `$CFSRAD_MKILLUM`, then next to the running
/// executable (or one directory up, for test binaries in `target/*/deps/`).
pub fn find_mkillum() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("CFSRAD_MKILLUM") {
        return Some(PathBuf::from(p));
    }
    let exe = std::env::current_exe().ok()?;
    let name = format!("mkillum{}", std::env::consts::EXE_SUFFIX);
    let dir = exe.parent()?;
    [dir.join(&name), dir.parent()?.join(&name)]
        .into_iter()
        .find(|p| p.is_file())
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
}

/// A scene turned into files and an octree.
#[derive(Debug, Clone)]
pub struct Built {
    pub dir: PathBuf,
    pub octree: PathBuf,
    pub sky: Option<Sky>,
    /// Directories rpict/rtrace must search (mkillum's data files).
    pub search: Vec<PathBuf>,
    /// How long each step took: ("oconv", ..), ("mkillum upper", ..).
    pub timings: Vec<(String, Duration)>,
    /// mkillum's standard error, per CFS window.
    pub mkillum_log: Vec<(String, String)>,
}

/// Radiance `glass` transmissivity for a normal-incidence transmittance (Radiance's manual
/// gives this inversion of the Fresnel model of its glass material).
pub fn glass_transmissivity(t: f64) -> f64 {
    ((0.8402528435 + 0.0072522239 * t * t).sqrt() - 0.9166530661) / 0.0036261119 / t
}

fn fmt_poly(out: &mut String, mat: &str, name: &str, v: &[[f64; 3]]) {
    let _ = writeln!(out, "{mat} polygon {name}\n0\n0\n{}", v.len() * 3);
    for p in v {
        let _ = writeln!(out, "  {} {} {}", p[0], p[1], p[2]);
    }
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
            if let Some(r) = &self.room {
                if w.x0 < 0.0 || w.x1 > r.width || w.z0 < 0.0 || w.z1 > r.height {
                    return bad(format!(
                        "window {} lies outside the façade (0..{} x 0..{})",
                        w.name, r.width, r.height
                    ));
                }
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

    /// Scene text of the room: materials and surfaces, the façade cut around the windows.
    pub fn room_text(&self) -> String {
        let Some(r) = &self.room else {
            return String::new();
        };
        let mut s = String::new();
        for (m, v) in [
            ("ceiling_mat", r.ceiling),
            ("wall_mat", r.walls),
            ("floor_mat", r.floor),
        ] {
            let _ = writeln!(s, "void plastic {m}\n0\n0\n5 {v} {v} {v} 0 0\n");
        }
        let (w, d, h) = (r.width, r.depth, r.height);
        // normals point into the room
        fmt_poly(
            &mut s,
            "floor_mat",
            "floor",
            &[[0.0, 0.0, 0.0], [0.0, d, 0.0], [w, d, 0.0], [w, 0.0, 0.0]],
        );
        fmt_poly(
            &mut s,
            "ceiling_mat",
            "ceiling",
            &[[0.0, 0.0, h], [w, 0.0, h], [w, d, h], [0.0, d, h]],
        );
        fmt_poly(
            &mut s,
            "wall_mat",
            "back_wall",
            &[[0.0, d, 0.0], [0.0, d, h], [w, d, h], [w, d, 0.0]],
        );
        fmt_poly(
            &mut s,
            "wall_mat",
            "west_wall",
            &[[0.0, 0.0, 0.0], [0.0, 0.0, h], [0.0, d, h], [0.0, d, 0.0]],
        );
        fmt_poly(
            &mut s,
            "wall_mat",
            "east_wall",
            &[[w, 0.0, 0.0], [w, d, 0.0], [w, d, h], [w, 0.0, h]],
        );
        // The façade as rectangles around the openings: cut along every window edge.
        let mut xs = vec![0.0, w];
        let mut zs = vec![0.0, h];
        for win in &self.windows {
            xs.extend([win.x0, win.x1]);
            zs.extend([win.z0, win.z1]);
        }
        let tidy = |v: &mut Vec<f64>| {
            v.sort_by(|a, b| a.total_cmp(b));
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        };
        tidy(&mut xs);
        tidy(&mut zs);
        let mut k = 0;
        for zi in 0..zs.len() - 1 {
            for xi in 0..xs.len() - 1 {
                let (xa, xb, za, zb) = (xs[xi], xs[xi + 1], zs[zi], zs[zi + 1]);
                let (xm, zm) = ((xa + xb) / 2.0, (za + zb) / 2.0);
                if self
                    .windows
                    .iter()
                    .any(|o| o.x0 < xm && xm < o.x1 && o.z0 < zm && zm < o.z1)
                {
                    continue;
                }
                fmt_poly(
                    &mut s,
                    "wall_mat",
                    &format!("facade.{k}"),
                    &[[xa, 0.0, za], [xb, 0.0, za], [xb, 0.0, zb], [xa, 0.0, zb]],
                );
                k += 1;
            }
        }
        s
    }

    /// Scene text of the glass windows.
    pub fn glazing_text(&self) -> String {
        let mut s = String::new();
        for w in &self.windows {
            if let Pane::Glass { transmittance } = w.pane {
                let tn = glass_transmissivity(transmittance);
                let _ = writeln!(
                    s,
                    "# {}: transmittance {transmittance}\nvoid glass {}_glass\n0\n0\n3 {tn:.4} {tn:.4} {tn:.4}\n",
                    w.name, w.name
                );
                fmt_poly(&mut s, &format!("{}_glass", w.name), &w.name, &w.vertices());
            }
        }
        s
    }

    /// The mkillum input for a CFS window: the `#@mkillum` line and the void polygon.
    pub fn cfs_text(w: &Window, xml: &Path, st: &MkillumSettings) -> String {
        let mut s = format!(
            "#@mkillum i=void c=d d={} s={} {} u={}",
            xml.display(),
            st.samples,
            if st.lights { "l+" } else { "l-" },
            st.up
        );
        for e in &st.extra {
            s.push(' ');
            s.push_str(e);
        }
        s.push('\n');
        fmt_poly(&mut s, "void", &w.name, &w.vertices());
        s
    }

    /// The sky text: gensky's output, the sky and ground glows.
    pub fn sky_text(sky: &Sky) -> String {
        Scene::sky_text_with(sky, true)
    }

    fn sky_text_with(sky: &Sky, glows: bool) -> String {
        if !glows {
            return format!("{}\n", sky.text.trim_end());
        }
        format!(
            "{}\nskyfunc glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\n\
             skyfunc glow ground_glow\n0\n0\n4 1 1 1 0\n\nground_glow source ground\n0\n0\n4 0 0 -1 180\n",
            sky.text.trim_end()
        )
    }

    /// Writes the scene files into `dir`, runs gensky, mkillum (for CFS windows) and oconv.
    pub fn build(&self, engine: &Engine, dir: &Path, opts: &BuildOptions) -> Result<Built, Error> {
        self.check()?;
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let dir = dir.canonicalize().map_err(io_err(dir))?;
        let mut timings = Vec::new();
        let mut files: Vec<PathBuf> = Vec::new();
        let write = |name: &str, text: &str| -> Result<PathBuf, Error> {
            let p = dir.join(name);
            crate::fsutil::write_bytes_atomic(&p, text.as_bytes()).map_err(io_err(&p))?;
            Ok(p)
        };
        let sky = match &self.sky {
            Some(g) => {
                let t = Instant::now();
                let sky = g.run(engine)?;
                files.push(write(
                    "sky.rad",
                    &Scene::sky_text_with(&sky, !self.sun_only),
                )?);
                timings.push(("gensky".to_string(), t.elapsed()));
                Some(sky)
            }
            None => None,
        };
        if self.room.is_some() {
            files.push(write("room.rad", &self.room_text())?);
        }
        let g = self.glazing_text();
        if !g.is_empty() {
            files.push(write("glazing.rad", &g)?);
        }
        for (stem, text) in &self.texts {
            files.push(write(&format!("{stem}.rad"), text)?);
        }
        let cfs: Vec<&Window> = self
            .windows
            .iter()
            .filter(|w| matches!(w.pane, Pane::Cfs { .. }))
            .collect();
        let t = Instant::now();
        let base = dir.join(if cfs.is_empty() {
            "scene.oct"
        } else {
            "base.oct"
        });
        oconv(engine, &dir, &files, &[], &base)?;
        timings.push(("oconv".to_string(), t.elapsed()));
        let mut search = Vec::new();
        let mut mkillum_log = Vec::new();
        if cfs.is_empty() {
            return Ok(Built {
                dir,
                octree: base,
                sky,
                search,
                timings,
                mkillum_log,
            });
        }
        let prog = opts
            .mkillum
            .clone()
            .or_else(find_mkillum)
            .ok_or_else(|| Error::Mkillum {
                window: cfs[0].name.clone(),
                what: "cannot find cfsrad's mkillum program (set CFSRAD_MKILLUM)".into(),
            })?;
        for w in cfs {
            let Pane::Cfs { xml, settings } = &w.pane else {
                unreachable!()
            };
            let xml_abs = xml.canonicalize().map_err(io_err(xml))?;
            let t = Instant::now();
            let input = write(
                &format!("{}_cfs.rad", w.name),
                &Scene::cfs_text(w, &xml_abs, settings),
            )?;
            // A fresh directory per window: mkillum never overwrites its data files.
            let wdir = dir.join(format!("mkillum_{}", w.name));
            if wdir.exists() {
                std::fs::remove_dir_all(&wdir).map_err(io_err(&wdir))?;
            }
            std::fs::create_dir_all(&wdir).map_err(io_err(&wdir))?;
            let (out, log) =
                run_mkillum(engine, &prog, &opts.mkillum_options, &base, &input, &wdir).map_err(
                    |what| Error::Mkillum {
                        window: w.name.clone(),
                        what,
                    },
                )?;
            let illum = write(&format!("{}_illum.rad", w.name), &out)?;
            // oconv warns about a file with no objects, which the scene treats as an error.
            if !out.starts_with(NO_LIGHT) {
                files.push(illum);
            }
            mkillum_log.push((w.name.clone(), log));
            search.push(wdir);
            timings.push((format!("mkillum {}", w.name), t.elapsed()));
        }
        let t = Instant::now();
        let octree = dir.join("scene.oct");
        oconv(engine, &dir, &files, &search, &octree)?;
        timings.push(("oconv with mkillum output".to_string(), t.elapsed()));
        Ok(Built {
            dir,
            octree,
            sky,
            search,
            timings,
            mkillum_log,
        })
    }
}

/// What a window's illum file says when mkillum wrote nothing for it.
const NO_LIGHT: &str = "# mkillum wrote nothing: no light reached this window";

/// `oconv -f files... > out`, run in `dir`, with the engine on PATH and `search` on RAYPATH.
fn oconv(
    engine: &Engine,
    dir: &Path,
    files: &[PathBuf],
    search: &[PathBuf],
    out: &Path,
) -> Result<(), Error> {
    let extra: Vec<&Path> = search.iter().map(PathBuf::as_path).collect();
    let mut c = engine.command_with("oconv", &extra);
    c.current_dir(dir)
        .arg("-f")
        .args(files);
    let o = c.output().map_err(|source| radiance::Error::Spawn {
        program: "oconv".into(),
        source,
    })?;
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    if !o.status.success() {
        let args: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
        return Err(radiance::Error::Failed {
            program: "oconv".into(),
            args: format!("-f {}", args.join(" ")),
            status: o.status.to_string(),
            stderr,
        }
        .into());
    }
    // A `!command` that fails does not fail oconv; its complaint on stderr is the only trace.
    if !stderr.trim().is_empty() {
        return Err(Error::Invalid(format!("oconv: {}", stderr.trim())));
    }
    crate::fsutil::write_bytes_atomic(out, &o.stdout).map_err(io_err(out))
}

/// Runs our mkillum like upstream's: `mkillum [rtrace options] octree < input > output`.
fn run_mkillum(
    engine: &Engine,
    prog: &Path,
    ro: &RenderOptions,
    octree: &Path,
    input: &Path,
    cwd: &Path,
) -> Result<(String, String), String> {
    let mut c = std::process::Command::new(prog);
    c.env("RAYPATH", engine.raypath(&[]));
    c.args(ro.to_args()).arg(octree).current_dir(cwd);
    let f = std::fs::File::open(input).map_err(|e| format!("{}: {e}", input.display()))?;
    c.stdin(f)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let child = c
        .spawn()
        .map_err(|e| format!("cannot run {}: {e}", prog.display()))?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    let out = child
        .wait_with_output()
        .map_err(|e| format!("cannot run {}: {e}", prog.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if !out.status.success() {
        return Err(format!(
            "{} exited with {}: {}",
            prog.display(),
            out.status,
            stderr.trim()
        ));
    }
    let text = String::from_utf8(out.stdout).map_err(|_| "its output is not text".to_string())?;
    // No light reached the window (a sun behind the façade, below the horizon): mkillum rightly
    // drops it and writes only comments; the scene is the room without that window's light.
    if text.lines().all(|l| l.trim().is_empty() || l.trim_start().starts_with('#')) {
        return Ok((format!("{NO_LIGHT}\n{text}"), stderr));
    }
    Ok((text, stderr))
}

impl Built {
    /// Renders a view to `out` (Radiance HDR) and reads it back.
    pub fn render(
        &self,
        engine: &Engine,
        view: &View,
        x: u32,
        y: u32,
        opts: &RenderOptions,
        out: &Path,
    ) -> Result<Picture, Error> {
        let mut r = Rpict::new(&self.octree, view.clone(), x, y)
            .options(opts.clone())
            .cwd(&self.dir);
        for s in &self.search {
            r = r.search(s.clone());
        }
        r.render(engine, out)?;
        Ok(Picture::read(out)?)
    }

    /// Luminous flux (lm) landing on the grids' cells: Σ E·dx·dy.
    pub fn flux(
        &self,
        engine: &Engine,
        grids: &[Grid],
        opts: &RenderOptions,
    ) -> Result<f64, Error> {
        let mut total = 0.0;
        for g in grids {
            let v = self.illuminance(engine, g, opts)?;
            total += v.values.iter().sum::<f64>() * g.dx * g.dy;
        }
        Ok(total)
    }

    /// Illuminance (lux) at a grid's sensors, with rtrace -I.
    pub fn illuminance(
        &self,
        engine: &Engine,
        grid: &Grid,
        opts: &RenderOptions,
    ) -> Result<GridValues, Error> {
        let points = grid.points();
        let rays: Vec<Ray> = points.iter().map(|&p| Ray::new(p, grid.normal)).collect();
        let mut rt = Rtrace::new(&self.octree)
            .options(opts.clone())
            .irradiance(true)
            .cwd(&self.dir);
        for s in &self.search {
            rt = rt.search(s.clone());
        }
        let v = rt.run(engine, &rays)?;
        let values = v
            .iter()
            .map(|c| picture::luminance64([c[0] as f64, c[1] as f64, c[2] as f64]))
            .collect();
        Ok(GridValues {
            nx: grid.nx,
            ny: grid.ny,
            points,
            values,
        })
    }
}
