//! rpict: pictures.

use super::{Error, RenderOptions, Run};
use crate::engine::Engine;
use std::path::{Path, PathBuf};

/// View types (`-vt`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewType {
    Perspective,
    Parallel,
    /// Hemispherical fisheye.
    Hemispherical,
    /// Angular fisheye.
    Angular,
    Cylindrical,
}

impl ViewType {
    fn letter(self) -> char {
        match self {
            ViewType::Perspective => 'v',
            ViewType::Parallel => 'l',
            ViewType::Hemispherical => 'h',
            ViewType::Angular => 'a',
            ViewType::Cylindrical => 'c',
        }
    }
}

/// A camera.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    pub vtype: ViewType,
    pub vp: [f64; 3],
    pub vd: [f64; 3],
    pub vu: [f64; 3],
    pub vh: f64,
    pub vv: f64,
}

impl View {
    pub fn perspective(vp: [f64; 3], vd: [f64; 3], vh: f64, vv: f64) -> View {
        View { vtype: ViewType::Perspective, vp, vd, vu: [0.0, 0.0, 1.0], vh, vv }
    }
    pub fn args(&self) -> Vec<String> {
        let v3 = |k: &str, v: [f64; 3]| vec![k.to_string(), v[0].to_string(), v[1].to_string(), v[2].to_string()];
        let mut a = vec![format!("-vt{}", self.vtype.letter())];
        a.extend(v3("-vp", self.vp));
        a.extend(v3("-vd", self.vd));
        a.extend(v3("-vu", self.vu));
        a.extend(["-vh".into(), self.vh.to_string(), "-vv".into(), self.vv.to_string()]);
        a
    }
}

/// An rpict run.
#[derive(Debug, Clone)]
pub struct Rpict {
    pub octree: PathBuf,
    pub view: View,
    /// Maximum resolution (`-x`, `-y`); rpict keeps the view's aspect ratio within it.
    pub x: u32,
    pub y: u32,
    pub options: RenderOptions,
    /// `-i`: irradiance picture.
    pub irradiance: bool,
    pub search: Vec<PathBuf>,
    pub cwd: Option<PathBuf>,
}

impl Rpict {
    pub fn new(octree: impl Into<PathBuf>, view: View, x: u32, y: u32) -> Rpict {
        Rpict { octree: octree.into(), view, x, y, options: RenderOptions::default(), irradiance: false, search: Vec::new(), cwd: None }
    }
    pub fn options(mut self, o: RenderOptions) -> Self {
        self.options = o;
        self
    }
    search_and_cwd!();

    pub fn args(&self) -> Vec<String> {
        let mut a = self.view.args();
        a.extend(["-x".into(), self.x.to_string(), "-y".into(), self.y.to_string()]);
        if self.irradiance {
            a.push("-i+".into());
        }
        a.extend(self.options.to_args());
        a.push(self.octree.to_string_lossy().into_owned());
        a
    }

    /// Renders to `out` (a Radiance HDR picture, written atomically).
    pub fn render(&self, engine: &Engine, out: &Path) -> Result<(), Error> {
        let run = Run::new(engine, "rpict").args(self.args()).place(&self.search, self.cwd.as_deref());
        let o = run.output(None)?;
        crate::fsutil::write_bytes_atomic(out, &o.stdout).map_err(|source| Error::Io { path: out.to_path_buf(), source })
    }
}
