//! A moment's octree by the chosen method, and rtrace/rpict on it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;

use super::{Method, MomentSky, Options};
use crate::engine::Engine;
use crate::model::{Model, Window};
use crate::picture::{self, Picture};
use crate::radiance::RenderOptions;
use crate::radiance::rpict::{Rpict, View};
use crate::radiance::rtrace::{Ray, Rtrace};
use crate::scene::{BuildOptions, Built, Scene};

/// How a CFS window was computed, for results.json.
#[derive(Debug, Clone, Serialize)]
pub struct WindowSettings {
    pub name: String,
    pub method: Method,
    pub bsdf: String,
    /// mkillum's input line (mkillum) or the BSDF material's definition (bsdf).
    pub setting: String,
    pub polygons: usize,
    pub area: f64,
    pub room_normal: [f64; 3],
    pub up: String,
}

/// A moment's octree, ready for rtrace and rpict.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub built: Built,
    pub method: Method,
    /// Ambient bounces added to the caller's -ab (1 for the BSDF material: its window is found
    /// by ambient rays, where mkillum's light source is found by the direct calculation).
    pub extra_ab: u32,
    pub windows: Vec<WindowSettings>,
    pub sky: MomentSky,
    /// (step, seconds).
    pub timings: Vec<(String, f64)>,
    /// The model check's warnings and mkillum's.
    pub warnings: Vec<String>,
}

/// The BSDF file a window uses in this run: its variant if given, else the model's.
pub fn bsdf_of(opts: &Options, w: &Window) -> Option<PathBuf> {
    opts.variants.iter().find(|(n, _)| *n == w.name).map(|(_, p)| p.clone()).or_else(|| w.bsdf.clone())
}

/// Checks `model` (which orients its windows), then builds the moment in `work`.
pub fn prepare(engine: &Engine, model: &mut Model, sky: &MomentSky, opts: &Options, work: &Path) -> anyhow::Result<Prepared> {
    prepare_with(engine, model, sky, opts, work, &|_| {})
}

/// [`prepare`], telling `progress` when the scene (mkillum, for that method) is being built.
pub fn prepare_with(engine: &Engine, model: &mut Model, sky: &MomentSky, opts: &Options, work: &Path, progress: &dyn Fn(&str)) -> anyhow::Result<Prepared> {
    std::fs::create_dir_all(work).with_context(|| format!("cannot create {}", work.display()))?;
    let t = std::time::Instant::now();
    let report = crate::model::check::run(model, engine, work)?;
    let mut timings = vec![("model check".to_string(), t.elapsed().as_secs_f64())];
    let method = opts.method.resolved();
    let st = &opts.settings;
    let mut windows = Vec::new();
    let scene = match method {
        Method::Bsdf => {
            let mut s = Scene::new().root(&model.root).add_text("sky", &sky.text);
            for f in model.scene_files() {
                s = s.file(f);
            }
            let mut text = String::new();
            for w in model.cfs_windows() {
                let Some(b) = bsdf_of(opts, w) else { continue };
                let t = bsdf_text(w, &b);
                let def: Vec<&str> = t.lines().skip(1).take(2).collect();
                windows.push(settings_of(w, method, &b, def.join(" ")));
                text += &t;
            }
            if !text.is_empty() {
                s = s.add_text("cfs_bsdf", &text);
            }
            s
        }
        _ => {
            for w in model.cfs_windows() {
                if let Some(b) = bsdf_of(opts, w) {
                    let line = crate::model::build::cfs_input(w, &b, &st.mkillum).lines().next().unwrap_or("").to_string();
                    windows.push(settings_of(w, method, &b, line));
                }
            }
            crate::model::build::moment(model, &sky.text, &st.mkillum, &|w| bsdf_of(opts, w))
        }
    };
    crate::interrupt::check()?;
    progress(if method == Method::Bsdf { "building the scene (BSDF material)" } else { "building the scene (mkillum)" });
    let bo = BuildOptions { mkillum: st.mkillum_program.clone(), mkillum_options: st.mkillum_options.clone(), reflection: st.reflection.clone() };
    let built = scene.build(engine, &work.join("scene"), &bo).context("building the moment's scene")?;
    timings.extend(built.timings.iter().map(|(k, d)| (k.clone(), d.as_secs_f64())));
    let mut warnings = report.warnings;
    for (w, log) in &built.mkillum_log {
        for l in log.lines().filter(|l| l.contains("warning")) {
            warnings.push(format!("mkillum {w}: {}", l.trim()));
        }
    }
    let extra_ab = u32::from(method == Method::Bsdf);
    Ok(Prepared { built, method, extra_ab, windows, sky: sky.clone(), timings, warnings })
}

fn settings_of(w: &Window, method: Method, bsdf: &Path, setting: String) -> WindowSettings {
    WindowSettings { name: w.name.clone(), method, bsdf: bsdf.display().to_string(), setting, polygons: w.polygons.len(), area: w.area(), room_normal: w.room_normal, up: w.up.clone() }
}

/// The window's polygons with upstream's `BSDF` material (thickness 0, up = the window's
/// up vector), facing the room as the BSDF frame does (conventions.md §1).
pub fn bsdf_text(w: &Window, xml: &Path) -> String {
    let u = w.up_vector;
    let mat = format!("{}_bsdf", w.name);
    let mut s = format!("# window {}: upstream's BSDF material\nvoid BSDF {mat}\n6 0 {} {} {} {} .\n0\n0\n\n", w.name, xml.display(), u[0], u[1], u[2]);
    for (k, p) in w.room_polygons().iter().enumerate() {
        s += &format!("{mat} polygon {}_bsdf.{k}\n0\n0\n{}\n", w.name, p.len() * 3);
        for v in p {
            s += &format!("  {} {} {}\n", v[0], v[1], v[2]);
        }
        s.push('\n');
    }
    s
}

impl Prepared {
    fn with_ab(&self, o: &RenderOptions) -> RenderOptions {
        let mut o = o.clone();
        if self.extra_ab > 0 {
            o.ab = Some(o.ab.unwrap_or(0) + self.extra_ab);
        }
        o
    }

    /// Illuminance (lux) at `sensors` (`x y z dx dy dz`), rtrace -I.
    pub fn illuminance(&self, engine: &Engine, sensors: &[[f64; 6]], opts: &RenderOptions) -> anyhow::Result<Vec<f64>> {
        if sensors.is_empty() {
            return Ok(Vec::new());
        }
        let rays: Vec<Ray> = sensors.iter().map(|s| Ray::new([s[0], s[1], s[2]], [s[3], s[4], s[5]])).collect();
        let mut rt = Rtrace::new(&self.built.octree).options(self.with_ab(opts)).irradiance(true).cwd(&self.built.dir);
        for s in &self.built.search {
            rt = rt.search(s.clone());
        }
        let v = rt.run(engine, &rays)?;
        Ok(v.iter().map(|c| picture::luminance64([c[0] as f64, c[1] as f64, c[2] as f64])).collect())
    }

    /// A picture of the view given by rpict view options (`-vtv -vp ...`), written to `out`.
    pub fn render(&self, engine: &Engine, view_args: &[String], x: u32, y: u32, opts: &RenderOptions, out: &Path) -> anyhow::Result<Picture> {
        let mut o = self.with_ab(opts);
        // rpict takes the last of each option: the model's view over the default one.
        o.extra.extend(view_args.iter().cloned());
        let default = View::perspective([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 45.0, 45.0);
        let mut r = Rpict::new(&self.built.octree, default, x, y).options(o).cwd(&self.built.dir);
        for s in &self.built.search {
            r = r.search(s.clone());
        }
        r.render(engine, out)?;
        Ok(Picture::read(out)?)
    }
}
