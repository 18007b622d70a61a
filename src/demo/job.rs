//! One (date, variant) of the demo: the LESO office's model (`model::leso`) under the
//! date's noon sky, run by `crate::run` like any user's model.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow};
use indicatif::ProgressBar;

use super::office::{room, sky, sun_on_upper_window};
use crate::engine::Engine;
use crate::model::{Model, leso};
use crate::picture::Picture;
use crate::radiance::RenderOptions;
use crate::run::{self, Method, MomentSky, Options, Settings};
use crate::scene::{Grid, GridValues, Scene};

/// What one (date, variant) run produced.
#[derive(Default)]
pub struct JobResult {
    pub error: Option<String>,
    pub picture: Option<Picture>,
    pub workplane: Option<GridValues>,
    pub ceiling: Option<GridValues>,
    pub floor: Option<GridValues>,
    /// Light from the sun alone sent into the room by the upper window (lm).
    pub sun_flux_upper: Option<f64>,
    pub times: Vec<(String, f64)>,
    pub sun_altitude: Option<f64>,
    pub sun_azimuth: Option<f64>,
    pub sun_direction: Option<[f64; 3]>,
    pub sun_incident_upper: Option<f64>,
}

fn secs(s: f64) -> f64 {
    (s * 1000.0).round() / 1000.0
}

/// The demo's grids: work plane at 0.8 m, under the ceiling, over the floor (the model's
/// own work plane is the quick one; the full demo has a finer grid).
pub fn grids(spacing: f64) -> [Grid; 3] {
    let rm = room();
    [Grid::work_plane(&rm, 0.8, spacing, 0.5), Grid::ceiling(&rm, spacing, 0.5), Grid::floor(&rm, spacing, 0.5)]
}

fn sensors(g: &Grid) -> Vec<[f64; 6]> {
    g.points().iter().map(|p| [p[0], p[1], p[2], g.normal[0], g.normal[1], g.normal[2]]).collect()
}

/// The office's model in `dir`: the CFS variant as the model says, the glass variant with the
/// upper window's bsdf removed (its file's own `upper_glass`), and the demo's grids.
fn office_model(dir: &Path, variant: &str, xml: Option<&Path>, spacing: f64) -> anyhow::Result<Model> {
    let xml = xml.ok_or_else(|| anyhow!("no BSDF file for the CFS (the sample could not be made)"))?;
    let mut m = leso::write(dir, xml)?;
    if variant != "cfs" {
        let up = m.windows.iter_mut().find(|w| w.name == "upper").context("the office model has no upper window")?;
        up.bsdf = None;
    }
    let origin = crate::model::Origin::new(&m.path, 0);
    m.grids = grids(spacing).iter().map(|g| crate::model::Grid { name: g.name.clone(), sensors: sensors(g), origin: origin.clone() }).collect();
    Ok(m)
}

/// The office with its lower window closed (a black polygon in its place): all light in the
/// room came through the upper one.
fn lower_closed(m: &Model) -> anyhow::Result<Model> {
    let mut m = m.clone();
    let lower = m.windows.iter_mut().find(|w| w.name == "lower").context("the office model has no lower window")?;
    let mut t = String::from("void plastic closed_black\n0\n0\n5 0 0 0 0 0\n\n");
    for (k, p) in lower.polygons.iter().enumerate() {
        t += &format!("closed_black polygon closed.{k}\n0\n0\n{}\n", p.vertices.len() * 3);
        for v in &p.vertices {
            t += &format!("  {} {} {}\n", v[0], v[1], v[2]);
        }
    }
    let f = m.root.join("lower_closed.rad");
    crate::fsutil::write_bytes_atomic(&f, t.as_bytes()).with_context(|| format!("writing {}", f.display()))?;
    lower.files = vec![f];
    Ok(m)
}

fn values(g: &Grid, lux: Vec<f64>) -> GridValues {
    GridValues { nx: g.nx, ny: g.ny, points: g.points(), values: lux }
}

/// One (date, variant) to run.
pub struct Job<'a> {
    pub engine: &'a Engine,
    pub settings: &'a Settings,
    /// Grid spacing (m).
    pub spacing: f64,
    /// Its own working directory.
    pub work: PathBuf,
    pub month: u32,
    pub day: u32,
    /// "cfs" or "glass".
    pub variant: &'a str,
    /// The sample's BSDF file (None when it could not be made).
    pub xml: Option<&'a Path>,
}

impl Job<'_> {
    /// Runs the job; a failure is the result's `error`, with what it had made until then.
    pub fn run(&self, pb: &ProgressBar) -> JobResult {
        let mut r = JobResult::default();
        if let Err(e) = self.steps(pb, &mut r) {
            r.error = Some(format!("{e:#}"));
        }
        r
    }

    fn steps(&self, pb: &ProgressBar, r: &mut JobResult) -> anyhow::Result<()> {
        let (engine, st, variant) = (self.engine, self.settings, self.variant);
        let mut model = office_model(&self.work.join("model"), variant, self.xml, self.spacing)?;
        let g = sky(self.month, self.day).run(engine)?;
        let msky = MomentSky { text: Scene::sky_text(&g), source: format!("gensky {}", sky(self.month, self.day).args().join(" ")), sun_direction: g.sun_direction, sun_altitude: g.sun_altitude, rotation: 0.0 };
        r.sun_altitude = g.sun_altitude;
        r.sun_azimuth = g.sun_azimuth;
        r.sun_direction = g.sun_direction;
        r.sun_incident_upper = sun_on_upper_window(&g.text);
        let opts = Options { method: Method::Mkillum, settings: st.clone(), variants: vec![] };
        pb.set_message(format!("{variant}: scene{}", if variant == "cfs" { " + mkillum" } else { "" }));
        let p = run::prepare(engine, &mut model, &msky, &opts, &self.work.join("moment"))?;
        r.times.extend(p.timings.iter().map(|(k, t)| (k.clone(), secs(*t))));
        pb.inc(1);
        pb.set_message(format!("{variant}: rpict"));
        let t = Instant::now();
        let view = model.views.first().context("the office model has no view")?;
        r.picture = Some(p.render(engine, &view.args, st.x, st.y, &st.render, &self.work.join("view.hdr"))?);
        r.times.push(("rpict".into(), secs(t.elapsed().as_secs_f64())));
        pb.inc(1);
        pb.set_message(format!("{variant}: rtrace grids"));
        let t = Instant::now();
        let [wp, ce, fl] = grids(self.spacing);
        r.workplane = Some(values(&wp, p.illuminance(engine, &sensors(&wp), &st.grid)?));
        r.ceiling = Some(values(&ce, p.illuminance(engine, &sensors(&ce), &st.grid)?));
        r.floor = Some(values(&fl, p.illuminance(engine, &sensors(&fl), &st.grid)?));
        r.times.push(("rtrace grids".into(), secs(t.elapsed().as_secs_f64())));
        pb.inc(1);
        pb.set_message(format!("{variant}: sun only"));
        let t = Instant::now();
        r.sun_flux_upper = Some(self.sun_flux(&model, &g, &msky, opts)?);
        r.times.push(("sun-only run".into(), secs(t.elapsed().as_secs_f64())));
        pb.inc(1);
        Ok(())
    }

    /// The sun alone: no sky glows, direct calculation only, the lower window closed; the
    /// flux (lm) landing on the room's surfaces.
    fn sun_flux(&self, model: &Model, g: &crate::radiance::gensky::Sky, msky: &MomentSky, opts: Options) -> anyhow::Result<f64> {
        let (engine, st) = (self.engine, self.settings);
        let mut sun_model = lower_closed(model)?;
        let sun_sky = MomentSky { text: format!("{}\n", g.text.trim_end()), source: "gensky's sun alone".into(), ..msky.clone() };
        let mut sun_st = st.clone();
        sun_st.mkillum.samples = st.mkillum.samples.min(2000);
        let sun_opts = Options { settings: sun_st, ..opts };
        let sp = run::prepare(engine, &mut sun_model, &sun_sky, &sun_opts, &self.work.join("sun_only"))?;
        let direct = RenderOptions { ab: Some(0), ..Default::default() };
        let mut flux = 0.0;
        for g in Grid::room_surfaces(&room(), 0.05) {
            let e = sp.illuminance(engine, &sensors(&g), &direct)?;
            flux += e.iter().sum::<f64>() * g.dx * g.dy;
        }
        Ok(flux)
    }
}
