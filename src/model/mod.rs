//! The model a user brings: their Radiance files (materials, geometry), windows (plain
//! glazing or a CFS with its BSDF file), sensor grids, views and site, read from a
//! `cfsrad.toml` ([`toml_file`]) or a honeybee-radiance model folder ([`honeybee`]).
//!
//! Geometry is never rescaled: `units` says how long a model unit is, for every distance
//! cfsrad sets itself (grid spacing, offsets, `-ar`). Every problem is reported as
//! `file:line: what` ([`Error::At`]). The side of each window that faces the room is found
//! from the geometry ([`orient`]), not assumed from the polygons' vertex order.
//!
//! The built-in LESO office is one such model (`examples/leso/cfsrad.toml`).

pub mod build;
pub mod check;
pub mod geometry;
pub mod grid;
pub mod honeybee;
pub mod leso;
pub mod orient;
pub mod panes;
pub mod radfile;
pub mod toml_file;

use std::fmt;
use std::path::{Path, PathBuf};

pub use geometry::Polygon;

/// Where something was read: a file and a 1-based line (0: the file as a whole).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Origin {
    pub file: PathBuf,
    pub line: usize,
}

impl Origin {
    pub fn new(file: &Path, line: usize) -> Origin {
        Origin { file: file.to_path_buf(), line }
    }
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}", self.file.display(), self.line)
        } else {
            write!(f, "{}", self.file.display())
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem at a place in the user's files.
    #[error("{origin}: {what}")]
    At { origin: Box<Origin>, what: String },
    #[error(transparent)]
    Radiance(#[from] Box<crate::radiance::Error>),
}

impl Error {
    pub fn at(origin: &Origin, what: impl Into<String>) -> Error {
        Error::At { origin: Box::new(origin.clone()), what: what.into() }
    }
}

impl From<crate::radiance::Error> for Error {
    fn from(e: crate::radiance::Error) -> Error {
        Error::Radiance(Box::new(e))
    }
}

/// How long one model unit is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Units {
    #[serde(rename = "m")]
    Metres,
    #[serde(rename = "ft")]
    Feet,
}

impl Units {
    /// Metres per model unit.
    pub fn metres_per_unit(self) -> f64 {
        match self {
            Units::Metres => 1.0,
            Units::Feet => 0.3048,
        }
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Feet => "ft",
        }
    }
}

/// A window: one or more polygons (panes) in the user's file(s), plain glazing as the file's
/// own material says, or a CFS described by `bsdf`.
#[derive(Debug, Clone)]
pub struct Window {
    pub name: String,
    /// The files the polygons come from (a plain window's files go into the scene as they are).
    pub files: Vec<PathBuf>,
    /// Every polygon, vertices as given.
    pub polygons: Vec<Polygon>,
    /// The CFS's BSDF file (absolute path); None: plain glazing.
    pub bsdf: Option<PathBuf>,
    /// mkillum's `u=` as written (`+Z`, `-Y`, or `ux,uy,uz`), and as a vector.
    pub up: String,
    pub up_vector: [f64; 3],
    /// Unit normal pointing into the room; found by [`orient::orient`] (until then the first
    /// polygon's right-hand normal).
    pub room_normal: [f64; 3],
    /// How the room side was decided, for `model check`.
    pub orientation_note: String,
    /// The `[[window]]` entry (or the honeybee file) it was declared in.
    pub origin: Origin,
}

impl Window {
    pub fn is_cfs(&self) -> bool {
        self.bsdf.is_some()
    }
    pub fn area(&self) -> f64 {
        self.polygons.iter().map(Polygon::area).sum()
    }
    /// Each polygon with its vertices ordered so that its right-hand normal faces the room
    /// (what mkillum's BSDF mode and the BSDF frame need, conventions.md §1).
    pub fn room_polygons(&self) -> Vec<Vec<[f64; 3]>> {
        self.polygons.iter().map(|p| p.facing(self.room_normal)).collect()
    }
    /// The BSDF frame shared by the window's panes (all of them lie in one plane's direction).
    pub fn frame(&self) -> Option<crate::mkillum::geometry::Frame> {
        crate::mkillum::geometry::Frame::new(self.room_normal, self.up_vector)
    }
}

/// A sensor grid: `x y z dx dy dz` per sensor, in model units.
#[derive(Debug, Clone)]
pub struct Grid {
    pub name: String,
    pub sensors: Vec<[f64; 6]>,
    pub origin: Origin,
}

/// A view: the `.vf` file's view options (`-vtv -vp ...`), kept as rpict arguments.
#[derive(Debug, Clone)]
pub struct View {
    pub name: String,
    pub file: PathBuf,
    pub args: Vec<String>,
    pub origin: Origin,
}

/// The site, where the model says it (else it comes from the weather file).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Site {
    pub latitude: Option<f64>,
    /// Degrees east of Greenwich (positive east, as EPW files).
    pub longitude: Option<f64>,
    /// Hours east of UTC (CET = 1).
    pub timezone: Option<f64>,
    pub elevation: Option<f64>,
    /// Degrees, counter-clockwise seen from above, from the model's +Y axis to true north
    /// (the peers' north angle). 0: +Y is north.
    pub rotation: f64,
}

impl Site {
    /// A direction given with +Y north (gendaylit, gensky) turned into the model's axes.
    pub fn to_model(&self, d: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.rotation.to_radians().sin_cos();
        [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
    }
}

/// A model: everything a simulation command needs to know about the building.
#[derive(Debug, Clone)]
pub struct Model {
    /// The file it was read from (`cfsrad.toml`, or the honeybee folder's `folder.cfg`).
    pub path: PathBuf,
    /// The directory relative paths are taken from, and where Radiance runs.
    pub root: PathBuf,
    pub name: String,
    /// How long a model unit is; `units_given` false: the model did not say (metres assumed
    /// only where no distance of cfsrad's own is needed, see [`Model::need_units`]).
    pub units: Units,
    pub units_given: bool,
    pub materials: Vec<PathBuf>,
    pub scene: Vec<PathBuf>,
    pub windows: Vec<Window>,
    pub grids: Vec<Grid>,
    pub views: Vec<View>,
    pub site: Site,
    /// What loading found worth saying but not fatal (sensors outside the model, ...).
    pub warnings: Vec<String>,
}

impl Model {
    /// Reads `path`: a `cfsrad.toml` (or any `.toml`), or a directory holding either a
    /// `cfsrad.toml` or a honeybee-radiance `folder.cfg`.
    pub fn load(path: &Path) -> Result<Model, Error> {
        let whole = |what: String| Error::at(&Origin::new(path, 0), what);
        if path.is_dir() {
            if path.join("cfsrad.toml").is_file() {
                return toml_file::load(&path.join("cfsrad.toml"));
            }
            if path.join("folder.cfg").is_file() {
                return honeybee::load(path);
            }
            return Err(whole("a model directory holds a cfsrad.toml or a honeybee-radiance folder.cfg; found neither".into()));
        }
        if !path.exists() {
            return Err(whole("no such model file (give a cfsrad.toml, or a honeybee-radiance model folder)".into()));
        }
        if path.file_name().is_some_and(|n| n == "folder.cfg") {
            return honeybee::load(path.parent().unwrap_or(Path::new(".")));
        }
        toml_file::load(path)
    }

    /// The units, or the error a command that sets distances of its own must give.
    pub fn need_units(&self, what: &str) -> Result<Units, Error> {
        if self.units_given {
            Ok(self.units)
        } else {
            // The place to add them: the [model] table of a cfsrad.toml.
            let line = std::fs::read_to_string(&self.path).ok().and_then(|t| t.lines().position(|l| l.trim() == "[model]")).map_or(0, |k| k + 1);
            Err(Error::at(&Origin::new(&self.path, line), format!("the model does not say its units, needed for {what}: add `units = \"m\"` or `units = \"ft\"` to [model]")))
        }
    }

    /// A distance in metres in model units.
    pub fn from_metres(&self, m: f64) -> f64 {
        m / self.units.metres_per_unit()
    }

    pub fn cfs_windows(&self) -> impl Iterator<Item = &Window> {
        self.windows.iter().filter(|w| w.is_cfs())
    }

    pub fn plain_windows(&self) -> impl Iterator<Item = &Window> {
        self.windows.iter().filter(|w| !w.is_cfs())
    }

    /// The Radiance files of the room as the user gave it, plain windows included, CFS
    /// openings left open: materials, scene, then the plain windows' files.
    pub fn scene_files(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self.materials.iter().chain(&self.scene).cloned().collect();
        for w in self.plain_windows() {
            for f in &w.files {
                if !v.contains(f) {
                    v.push(f.clone());
                }
            }
        }
        v
    }

    pub fn window(&self, name: &str) -> Option<&Window> {
        self.windows.iter().find(|w| w.name == name)
    }

    pub fn grid(&self, name: &str) -> Option<&Grid> {
        self.grids.iter().find(|g| g.name == name)
    }

    /// Every sensor of every grid, in grid order (`ranges` tells which are whose).
    pub fn all_sensors(&self) -> (Vec<[f64; 6]>, GridRanges) {
        let mut all = Vec::new();
        let mut ranges = Vec::new();
        for g in &self.grids {
            let a = all.len();
            all.extend_from_slice(&g.sensors);
            ranges.push((g.name.clone(), a..all.len()));
        }
        (all, ranges)
    }
}

/// Each grid's name and its sensors' range in [`Model::all_sensors`].
pub type GridRanges = Vec<(String, std::ops::Range<usize>)>;

/// A name cfsrad can use in file names and Radiance identifiers.
pub fn check_name(name: &str, origin: &Origin, what: &str) -> Result<(), Error> {
    let ok = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.');
    if ok {
        Ok(())
    } else {
        Err(Error::at(origin, format!("{what} name {name:?}: use letters, digits, '_', '-' or '.'")))
    }
}

/// An mkillum `u=` value as a vector: `+Z`, `-Y`, ... or `ux,uy,uz`.
pub fn parse_up(s: &str) -> Option<[f64; 3]> {
    let t = s.trim();
    let axis = |c: char| match c.to_ascii_uppercase() {
        'X' => Some(0),
        'Y' => Some(1),
        'Z' => Some(2),
        _ => None,
    };
    let mut chars = t.chars();
    match (chars.next(), chars.next(), chars.next()) {
        (Some(sign @ ('+' | '-')), Some(a), None) => {
            let mut v = [0.0; 3];
            v[axis(a)?] = if sign == '-' { -1.0 } else { 1.0 };
            Some(v)
        }
        (Some(a), None, None) => {
            let mut v = [0.0; 3];
            v[axis(a)?] = 1.0;
            Some(v)
        }
        _ => {
            let p: Vec<f64> = t.split([',', ' ']).filter(|x| !x.is_empty()).map(str::parse).collect::<Result<_, _>>().ok()?;
            (p.len() == 3 && p.iter().any(|x| *x != 0.0) && p.iter().all(|x| x.is_finite())).then(|| [p[0], p[1], p[2]])
        }
    }
}
