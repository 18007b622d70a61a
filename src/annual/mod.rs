//! `cfsrad annual`: a year of daylight through measured CFS data, hour by hour from a
//! weather file, by daylight coefficients through the CFS's own bases with the sun at its
//! true position (`cfsrad`), against upstream three-phase and a five-phase-style method, and
//! against a ray-traced truth (our mkillum + rtrace) for a few check hours.
//!
//! Hourly illuminance (method `cfsrad`), in Radiance units (×179 for lux):
//!
//!   E_h = V·T·(D·s_h + e_sun,h) + C·(s_h + d_h)
//!
//! V: sensor ← window outgoing patch (the matrix's rows); T: the matrix; D: incident patch
//! ← Reinhart sky patch; s_h: gendaymtx's sky without the sun; e_sun,h: the sun's
//! irradiance on the window at its true position, spread over the incident patches as
//! mkillum's `x=i` spreads it, times the unshadowed share of the window; C: the plain
//! glazing's sky coefficients, d_h: gendaymtx's sun over its patches (the plain glazing's sun).
//! See docs/annual.md.

pub mod cfs;
pub mod checks;
pub mod dc;
pub mod metrics;
pub mod output;
pub mod pipeline;
pub mod report;
pub mod sky;
pub mod stages;
pub mod sweep;
pub mod threephase;
pub mod timestep;
pub mod truth;
pub mod view;
pub mod weather;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde_json::{Value, json};

use dc::Mat;
use weather::Weather;

use crate::engine::Engine;

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub weather: PathBuf,
    /// The model (`cfsrad.toml`, a directory); None: the built-in LESO office.
    pub model: Option<PathBuf>,
    /// The LESO office's CFS file (without `model`; default: the demo's synthetic sample).
    pub xml: Option<PathBuf>,
    /// CFS files per window (`--variant window=a.xml,b.xml`): the first replaces the model's,
    /// the others run as variants sharing everything that does not depend on the CFS.
    pub variants: Vec<(String, Vec<PathBuf>)>,
    pub quick: bool,
    pub out: PathBuf,
    /// Also time the time step against dctimestep.
    pub bench: bool,
    /// Overrides of the settings (tests).
    pub settings: Option<Settings>,
}

/// The knobs, by `--quick` or not.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// Reinhart subdivision of the sky.
    pub mf: u32,
    /// rcontrib from the sensors: the sky seen through the plain glazing (a glow in the
    /// truth too) at `-ab ab`.
    pub ab: u32,
    /// The same for light the truth has as a `light` source (the CFS's mkillum output, the
    /// sun): V and the plain glazing's sun coefficients. A glow receiver must be hit by an
    /// ambient ray, so `-ab v_ab` holds v_ab − 1 room reflections: v_ab = truth_ab + 1
    /// matches the truth's reflection count (docs/annual.md, "bounce count").
    pub v_ab: u32,
    pub ad: u32,
    /// Rays per incident patch for D.
    pub d_rays: usize,
    /// Check hours: sunny (one per month at most) and overcast.
    pub sunny_checks: usize,
    pub overcast_checks: usize,
    /// Truth: mkillum's s= and rtrace's -ab/-ad.
    pub truth_samples: u32,
    pub truth_ab: u32,
    pub truth_ad: u32,
    /// Sensors per sensor run (`stages::sensor_blocks`; a plan's job array of that stage).
    #[serde(default = "sensor_block")]
    pub sensor_block: usize,
}

fn sensor_block() -> usize {
    SENSOR_BLOCK
}

/// Sensors per sensor run by default: one run up to this many (the LESO office has 55).
pub const SENSOR_BLOCK: usize = 2000;

impl Settings {
    /// Bounces: the truth at -ab 6 is within 0.7–1.6 % of -ab 5 on the CFS alone (the
    /// series of room reflections, ρ up to 0.8, has converged); V one deeper (see `v_ab`).
    /// Cost is nearly flat in -ab here (rcontrib's and rtrace's -lw ends the weak paths).
    /// V at -ad 8192 even for --quick: with its direct view found by ambient rays, 2048 gave
    /// 6–7 % RMS on the sunny check hours; with it integrated over the window's area
    /// (`view`), 2048 gives 2.6–4.5 % on the two-CFS model and 8192 2.4–3.0 % (docs/annual.md).
    pub fn new(quick: bool) -> Settings {
        if quick {
            Settings { mf: 1, ab: 6, v_ab: 7, ad: 8192, d_rays: 200, sunny_checks: 3, overcast_checks: 1, truth_samples: 1000, truth_ab: 6, truth_ad: 1024, sensor_block: SENSOR_BLOCK }
        } else {
            Settings { mf: 2, ab: 6, v_ab: 7, ad: 8192, d_rays: 1000, sunny_checks: 12, overcast_checks: 2, truth_samples: 4000, truth_ab: 6, truth_ad: 4096, sensor_block: SENSOR_BLOCK }
        }
    }
}

pub const METHODS: [&str; 3] = ["cfsrad", "three-phase", "five-phase"];

/// Lux from Radiance's visible units.
pub const EFFICACY: f32 = 179.0;

pub(crate) use crate::cputime::cpu_seconds;

pub(crate) struct Clock {
    wall: Instant,
    cpu: f64,
}

impl Clock {
    pub(crate) fn start() -> Clock {
        Clock { wall: Instant::now(), cpu: cpu_seconds() }
    }
    pub(crate) fn read(&self) -> (f64, f64) {
        (self.wall.elapsed().as_secs_f64(), cpu_seconds() - self.cpu)
    }
}

/// The whole sphere as one glow of radiance 1, binned by the caller.
pub const SKY_GLOW: &str = "void glow skyglow\n0\n0\n4 1 1 1 0\n\nskyglow source skydome\n0\n0\n4 0 0 1 360\n";

/// gendaylit's sky and ground distributions made visible.
pub const GLOWS: &str = "skyfunc glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\n\
skyfunc glow ground_glow\n0\n0\n4 1 1 1 0\n\nground_glow source ground\n0\n0\n4 0 0 -1 180\n";

pub(crate) fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    crate::fsutil::write_bytes_atomic(path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))
}

/// The sun's irradiance on the incident patches (columns of `cols`), hour by hour:
/// E_n·cos(incidence)·(unshadowed share), spread by mkillum's `x=i` weights.
pub fn sun_columns(f: &dc::Frame, cols: &crate::basis::Basis, suns: &[Option<sky::Sun>], visible: &[f64]) -> Mat {
    let mut m = Mat::zeros(cols.len(), suns.len());
    let mut k = 0;
    for (h, s) in suns.iter().enumerate() {
        let Some(s) = s else { continue };
        let vis = visible[k];
        k += 1;
        let p = f.to_local([-s.dir[0], -s.dir[1], -s.dir[2]]);
        if p[2] <= 0.0 {
            continue;
        }
        let e = s.normal_irradiance() * p[2] * vis;
        for (i, w) in crate::mkillum::interp::weights(cols, p) {
            m.v[i * suns.len() + h] += (e * w) as f32;
        }
    }
    m
}

/// The sun's irradiance in the single column that holds its direction (patch-constant).
pub fn sun_columns_patch(f: &dc::Frame, cols: &crate::basis::Basis, suns: &[Option<sky::Sun>], visible: &[f64]) -> Mat {
    let mut m = Mat::zeros(cols.len(), suns.len());
    let mut k = 0;
    for (h, s) in suns.iter().enumerate() {
        let Some(s) = s else { continue };
        let vis = visible[k];
        k += 1;
        let p = f.to_local([-s.dir[0], -s.dir[1], -s.dir[2]]);
        if let (true, Some(i)) = (p[2] > 0.0, cols.patch_of(p)) {
            m.v[i * suns.len() + h] += (s.normal_irradiance() * p[2] * vis) as f32;
        }
    }
    m
}

/// T as an f32 matrix, rows × columns.
pub(crate) fn t_mat(m: &crate::bsdf::Matrix) -> Mat {
    Mat { rows: m.nout(), cols: m.ninc(), v: m.data.iter().map(|&x| x.max(0.0) as f32).collect() }
}

pub(crate) fn scale(m: &mut Mat, k: f32) {
    m.v.iter_mut().for_each(|x| *x *= k);
}

pub(crate) fn add(a: &Mat, b: &Mat) -> Mat {
    Mat { rows: a.rows, cols: a.cols, v: a.v.iter().zip(&b.v).map(|(x, y)| x + y).collect() }
}

/// Runs everything; writes the output contract into `opts.out`; returns annual.json's value.
/// A run that fails removes the output folder it made (no partial output left behind).
pub fn run(opts: &Options) -> anyhow::Result<Value> {
    let made = !opts.out.exists();
    let out = out_dir(&opts.out)?;
    let r = session(opts, &out.join("work"), |s| {
        let sh = pipeline::shared(&s.ctx, &s.w, &s.loaded.cfs)?;
        finish(s, sh, None, opts, &out)
    });
    if r.is_err() && made {
        let _ = std::fs::remove_dir_all(&out);
    }
    r
}

/// The output folder, made and absolute.
pub fn out_dir(out: &Path) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    Ok(out.canonicalize()?)
}

/// What every stage of a unit starts from: the model and its CFS data loaded, the weather
/// at the model's site, the stages' context (work files in `ctx.work`).
pub struct Session<'a> {
    pub ctx: stages::Ctx<'a>,
    pub w: Weather,
    pub loaded: &'a pipeline::Loaded,
    pub(crate) total: Clock,
}

/// Loads what `opts` names (work files into `work`) and runs `f` on it: the one-process
/// run and each stage of a plan start here.
pub fn session<T>(opts: &Options, work: &Path, f: impl FnOnce(&Session) -> anyhow::Result<T>) -> anyhow::Result<T> {
    let engine = Engine::ensure()?;
    let st = opts.settings.clone().unwrap_or_else(|| Settings::new(opts.quick));
    let mut w = weather::read(&opts.weather)?;
    std::fs::create_dir_all(work).with_context(|| format!("cannot create {}", work.display()))?;
    let work = work.canonicalize()?;
    let total = Clock::start();
    let loaded = pipeline::load(opts, engine, &work)?;
    let model = &loaded.model;
    model.need_units("cfsrad annual (rays toward the sky start 5 mm outside each CFS window)")?;
    apply_site(&mut w, &model.site);
    let (sensors, grids) = model.all_sensors();
    if sensors.is_empty() {
        anyhow::bail!("{}: the model has no sensors (add a [[grid]])", model.path.display());
    }
    let ctx = stages::Ctx { engine, model, work, st, sensors, grids, offset: model.from_metres(0.005), runs: Default::default() };
    f(&Session { ctx, w, loaded: &loaded, total })
}

/// Stages 5–7 from the shared matrices `sh`: each window's variant, every method's year,
/// the extra variants, the check hours; the output contract written into `out`.
/// `truth`: the check hours' truth traced by a plan's stages (None: traced here).
pub fn finish(s: &Session, sh: pipeline::Shared, truth: Option<Vec<truth::TruthHour>>, opts: &Options, out: &Path) -> anyhow::Result<Value> {
    let (ctx, w, loaded, st) = (&s.ctx, &s.w, s.loaded, &s.ctx.st);
    let nh = w.hours.len();
    let mut parts = Vec::new();
    for (k, c) in loaded.cfs.iter().enumerate() {
        parts.push(pipeline::window_parts(&sh, k, c, "")?);
    }
    let ops: Vec<&stages::Operands> = parts.iter().map(|p| &p.ops).collect();
    let mut years = Vec::new();
    for m in 0..METHODS.len() {
        years.push(pipeline::method_year(ctx, m, &sh.plain, &ops, nh)?);
    }
    let costs = method_costs(&sh, &parts, &years);
    let first = years.iter().map(|y| y.cost).fold(sh.cost, pipeline::Cost::plus);
    let first = sh.dc_cost.iter().chain(&sh.klems_cost).chain(parts.iter().flat_map(|p| &p.cost)).fold(first, |a, b| a.plus(*b));
    let runs_first = ctx.runs();
    let speed = if opts.bench { Some(timestep::measure(ctx.engine, &ctx.work, &ops_matrix(&parts[0].ops)?.0, &ops_matrix(&parts[0].ops)?.1)?) } else { None };
    let variants = variants(ctx, loaded, &sh, &parts, w, first, out)?;
    let checks = checks::run(ctx, w, &years, truth)?;
    let sweep = checks::sweep(ctx, w, &sh, &parts, &checks.hours)?;
    let (wall, cpu) = s.total.read();
    let v = output::json(ctx, loaded, w, &years, &costs, &checks, json!({
        "settings": st, "quick": opts.quick, "speed": speed, "sun_sweep": sweep, "variants": variants,
        "rcontrib_runs": runs_first,
        "shared": { "wall_s": sh.cost.wall_s, "cpu_s": sh.cost.cpu_s, "what": "gendaymtx (skies and each hour's sun), the sensor runs (V of every CFS window, the plain glazing's coefficients) (counted in every method)" },
        "first": first,
        "total": { "wall_s": wall, "cpu_s": cpu },
    }))?;
    output::write_all(ctx, loaded, w, &years, &v, out)?;
    Ok(v)
}

/// The site: the model's where it says, else the weather file's.
fn apply_site(w: &mut Weather, s: &crate::model::Site) {
    if let Some(x) = s.latitude {
        w.site.latitude = x;
    }
    if let Some(x) = s.longitude {
        w.site.longitude_east = x;
    }
    if let Some(x) = s.timezone {
        w.site.timezone_hours = x;
    }
    if let Some(x) = s.elevation {
        w.site.elevation_m = x;
    }
}

/// Each method's cost: the shared stages, its own window stages, its time step (five-phase
/// builds on three-phase's matrices, so it counts them too).
fn method_costs(sh: &pipeline::Shared, parts: &[pipeline::WindowParts], years: &[pipeline::MethodYear]) -> Vec<pipeline::Cost> {
    let sum = |v: Vec<pipeline::Cost>| v.into_iter().fold(sh.cost, pipeline::Cost::plus);
    let ours = sum(sh.dc_cost.iter().copied().chain(parts.iter().map(|p| p.cost[0])).chain([years[0].cost]).collect());
    let three = sum(sh.klems_cost.iter().copied().chain(parts.iter().map(|p| p.cost[1])).chain([years[1].cost]).collect());
    vec![ours, three, three.plus(years[2].cost)]
}

/// cfsrad's product of the first CFS window (for --bench against dctimestep).
fn ops_matrix(o: &stages::Operands) -> anyhow::Result<(Mat, Mat)> {
    match o.total[0].first() {
        Some(stages::Term::Product(a, b)) => Ok((a.clone(), b.clone())),
        _ => anyhow::bail!("no product to time"),
    }
}

/// The extra CFS files: each replaces its window's T and nothing else; the year of every
/// method again, with what it cost beside the first (`first`).
fn variants(ctx: &stages::Ctx, l: &pipeline::Loaded, sh: &pipeline::Shared, parts: &[pipeline::WindowParts], w: &Weather, first: pipeline::Cost, out: &Path) -> anyhow::Result<Vec<Value>> {
    let mut res = Vec::new();
    let wins: Vec<&crate::model::Window> = ctx.cfs_windows();
    for (k, c) in &l.extra {
        let tag = pipeline::variant_tag(&wins[*k].name, &c.xml);
        let clock = Clock::start();
        let runs0 = ctx.runs();
        let p = pipeline::window_parts(sh, *k, c, &format!("-{tag}"))?;
        let ops: Vec<&stages::Operands> = parts.iter().enumerate().map(|(j, q)| if j == *k { &p.ops } else { &q.ops }).collect();
        let mut years = Vec::new();
        for m in 0..METHODS.len() {
            years.push(pipeline::method_year(ctx, m, &sh.plain, &ops, w.hours.len())?);
        }
        let (wall, cpu) = clock.read();
        let dir = out.join("work").join("variants").join(&tag);
        output::write_years(ctx, w, &years, &dir)?;
        res.push(json!({
            "window": wins[*k].name, "xml": c.xml.display().to_string(), "dir": format!("variants/{tag}"),
            "wall_s": wall, "cpu_s": cpu, "rcontrib_runs": ctx.runs() - runs0,
            "share_of_first_wall": wall / first.wall_s.max(1e-9), "share_of_first_cpu": cpu / first.cpu_s.max(1e-9),
            "methods": output::metrics_json(ctx, w, &years)?,
        }));
    }
    Ok(res)
}

fn write_hourly(path: &Path, w: &Weather, ns: usize, lux: &[f32]) -> anyhow::Result<()> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)?;
    }
    let nh = w.hours.len();
    crate::fsutil::write_atomic(path, |f| {
        write!(f, "month,day,hour")?;
        for s in 0..ns {
            write!(f, ",s{s}")?;
        }
        writeln!(f)?;
        for (h, hr) in w.hours.iter().enumerate() {
            write!(f, "{},{},{}", hr.month, hr.day, hr.hour)?;
            for s in 0..ns {
                let v = lux[s * nh + h].max(0.0);
                write!(f, ",{v:.1}")?;
            }
            writeln!(f)?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", path.display()))
}
