//! One moment in a user's model (`cfsrad run`): illuminance at every grid and a picture per
//! view, under one sky, with the CFS windows through our mkillum ([`Method::Mkillum`]) or
//! through upstream's `BSDF` material ([`Method::Bsdf`]).
//!
//! [`prepare`] builds the moment's octree (the model checked and its windows oriented
//! first); [`Prepared::illuminance`] and [`Prepared::render`] run rtrace and rpict on it;
//! [`compute`] does all of a model's grids and views; [`output::write`] writes them
//! atomically. `cfsrad demo` runs the LESO office through the same functions.

pub mod output;
pub mod prepare;
pub mod sky;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use crate::engine::Engine;
use crate::model::Model;
use crate::picture::Picture;
use crate::radiance::RenderOptions;
use crate::scene::MkillumSettings;

pub use prepare::{Prepared, prepare};
pub use sky::MomentSky;

/// How the CFS windows are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Our mkillum turns each CFS window into a light source (the paper's method).
    Mkillum,
    /// Each CFS window's polygons get upstream's `BSDF` material (found by ambient rays).
    Bsdf,
    /// As the bench's `auto` would pick; today this is mkillum (see docs/model.md).
    Auto,
}

impl Method {
    pub fn parse(s: &str) -> Option<Method> {
        match s {
            "mkillum" => Some(Method::Mkillum),
            "bsdf" => Some(Method::Bsdf),
            "auto" => Some(Method::Auto),
            _ => None,
        }
    }
    /// The method actually run.
    pub fn resolved(self) -> Method {
        match self {
            Method::Auto => Method::Mkillum,
            m => m,
        }
    }
}

/// Settings of one moment's calculation.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Picture size.
    pub x: u32,
    pub y: u32,
    /// rpict options.
    pub render: RenderOptions,
    /// rtrace options for the grids (the BSDF method raises -ab by one, see [`prepare`]).
    pub grid: RenderOptions,
    /// The `#@mkillum` settings of every CFS window (`u=` comes from the window).
    pub mkillum: MkillumSettings,
    /// rtrace options mkillum gets.
    pub mkillum_options: RenderOptions,
    /// Our mkillum program; None: `scene::find_mkillum` (CFSRAD_MKILLUM, beside the running
    /// program). The Python package names its `cfsrad-mkillum` script here.
    pub mkillum_program: Option<PathBuf>,
    /// How the CFS windows' room side reflects (`cfsrad run --reflection`).
    pub reflection: crate::scene::Reflection,
}

impl Settings {
    /// Your `-ab` / `-ad` for the grids' rtrace and the pictures' rpict (`cfsrad run --ab
    /// --ad`, the Python package's `Model.run(ab=, ad=)`); None keeps the setting's own.
    pub fn ambient(mut self, ab: Option<u32>, ad: Option<u32>) -> Settings {
        for o in [&mut self.grid, &mut self.render] {
            o.ab = ab.or(o.ab);
            o.ad = ad.or(o.ad);
        }
        self
    }

    /// `--reflection layer|emitter` (None for another name): with `emitter` the mkillum output
    /// carries the room-side reflection, the room's light measured with the grids' options in
    /// a second mkillum pass (docs/mkillum.md). Call after [`Settings::ambient`].
    pub fn reflection(mut self, name: &str) -> Option<Settings> {
        self.reflection = match name {
            "layer" => crate::scene::Reflection::Layer,
            "emitter" => crate::scene::Reflection::emitter(self.grid.clone()),
            _ => return None,
        };
        Some(self)
    }

    /// The settings `cfsrad run` and the demo use (`quick`: small pictures, few samples).
    pub fn new(quick: bool) -> Settings {
        let amb = |ab, ad, as_, aa, ar| RenderOptions { ab: Some(ab), ad: Some(ad), as_: Some(as_), aa: Some(aa), ar: Some(ar), lw: Some(1e-4), ..Default::default() };
        let mkillum_options = RenderOptions { ab: Some(0), ..Default::default() };
        let mk = |samples| MkillumSettings { samples, ..Default::default() };
        if quick {
            Settings { x: 200, y: 150, render: amb(1, 256, 64, 0.2, 32), grid: amb(2, 256, 64, 0.15, 64), mkillum: mk(500), mkillum_options, mkillum_program: None, reflection: Default::default() }
        } else {
            Settings { x: 400, y: 300, render: amb(2, 512, 128, 0.15, 64), grid: amb(2, 1024, 256, 0.1, 128), mkillum: mk(40000), mkillum_options, mkillum_program: None, reflection: Default::default() }
        }
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub method: Method,
    pub settings: Settings,
    /// Another BSDF file for a CFS window: (window name, file).
    pub variants: Vec<(String, PathBuf)>,
}

/// The illuminance at one grid's sensors.
#[derive(Debug, Clone)]
pub struct GridResult {
    pub name: String,
    pub sensors: Vec<[f64; 6]>,
    pub lux: Vec<f64>,
}

impl GridResult {
    pub fn mean(&self) -> f64 {
        self.lux.iter().sum::<f64>() / self.lux.len().max(1) as f64
    }
    pub fn min(&self) -> f64 {
        self.lux.iter().copied().fold(f64::INFINITY, f64::min)
    }
    pub fn max(&self) -> f64 {
        self.lux.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A view's picture.
#[derive(Debug, Clone)]
pub struct ViewResult {
    pub name: String,
    pub picture: Picture,
}

/// One moment's results.
#[derive(Debug, Clone)]
pub struct Moment {
    pub grids: Vec<GridResult>,
    pub views: Vec<ViewResult>,
    pub prepared: Prepared,
    /// (step, seconds).
    pub times: Vec<(String, f64)>,
}

/// Checks the model, builds the moment in `work` and computes every grid and view.
/// `progress` is told each step's name before it starts.
pub fn compute(engine: &Engine, model: &mut Model, sky: &MomentSky, opts: &Options, work: &Path, progress: &dyn Fn(&str)) -> anyhow::Result<Moment> {
    progress("checking the model");
    let prepared = prepare::prepare_with(engine, model, sky, opts, work, progress)?;
    let mut times: Vec<(String, f64)> = prepared.timings.clone();
    let mut grids = Vec::new();
    for g in &model.grids {
        crate::interrupt::check()?;
        progress(&format!("rtrace grid {} ({} sensors)", g.name, g.sensors.len()));
        let t = Instant::now();
        let lux = prepared.illuminance(engine, &g.sensors, &opts.settings.grid).with_context(|| format!("grid '{}'", g.name))?;
        times.push((format!("rtrace {}", g.name), t.elapsed().as_secs_f64()));
        grids.push(GridResult { name: g.name.clone(), sensors: g.sensors.clone(), lux });
    }
    let mut views = Vec::new();
    for v in &model.views {
        crate::interrupt::check()?;
        progress(&format!("rpict view {}", v.name));
        let t = Instant::now();
        let st = &opts.settings;
        let picture = prepared.render(engine, &v.args, st.x, st.y, &st.render, &work.join(format!("{}.hdr", v.name))).with_context(|| format!("view '{}'", v.name))?;
        times.push((format!("rpict {}", v.name), t.elapsed().as_secs_f64()));
        views.push(ViewResult { name: v.name.clone(), picture });
    }
    Ok(Moment { grids, views, prepared, times })
}

/// Checks a `--variant window=file` list against the model: each names a CFS window and a
/// BSDF file that loads.
pub fn parse_variants(model: &Model, specs: &[String]) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let mut out = Vec::new();
    for s in specs {
        let (w, f) = s.split_once('=').with_context(|| format!("--variant {s}: expected WINDOW=FILE.xml"))?;
        let win = model.window(w).with_context(|| format!("--variant {s}: the model has no window '{w}' (its windows: {})", model.windows.iter().map(|w| w.name.as_str()).collect::<Vec<_>>().join(", ")))?;
        if !win.is_cfs() {
            anyhow::bail!("--variant {s}: window '{w}' is plain glazing (no bsdf in the model); a variant replaces a CFS window's BSDF file");
        }
        let p = std::path::absolute(f).with_context(|| format!("--variant {s}"))?;
        crate::bsdf::read_any(&p).map_err(|e| anyhow::anyhow!("--variant {s}: {}: {e}", p.display()))?;
        out.push((w.to_string(), p));
    }
    Ok(out)
}
