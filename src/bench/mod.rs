//! `cfsrad bench`: speed against accuracy on the demo office and a simpler scene, the
//! stability studies, and `auto`. See docs/bench.md.
//!
//! Every method runs at several settings, one step at a time (so that the CPU time of a step,
//! children included, belongs to it), against a reference that is the mean of two runs of
//! the `BSDF` material at high settings with different random streams; half their difference
//! is the reference's own noise.

pub mod auto;
pub mod methods;
pub mod metrics;
pub mod report;
pub mod stability;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use serde_json::{Value, json};

use crate::bsdf::{self, BsdfFile, Component, Material, Matrix};
use crate::engine::Engine;
use crate::iea21::OutputBasis;
use crate::iea21::synth::{Kind, SynthParams};
use crate::radiance::gensky::{Gensky, SkyType};
use crate::scene::{Pane, Room, Scene};
use methods::{Ctx, Method, SceneSpec, Setting, SkySpec};
use metrics::{Cost, TimeToError};

/// Parts of the study (`--only`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Part {
    /// The demo office: all methods against the reference, auto.
    Office,
    /// The simpler scene: Lambertian CFS under an overcast sky, no lower window.
    Simple,
    /// How each basis smears a sharp sun (matrix level).
    Smear,
    /// The sun crossing patch boundaries in 0.5° steps.
    Sweep,
    /// Grazing exit angles: Lambertian window against the analytic answer.
    Grazing,
    /// Noisy near-grazing data and clamped negatives.
    Noise,
    /// Sky only against sky with sun: what each asks of the basis.
    Sky,
}

pub const ALL_PARTS: [Part; 7] = [Part::Office, Part::Simple, Part::Smear, Part::Sweep, Part::Grazing, Part::Noise, Part::Sky];

impl Part {
    pub fn name(self) -> &'static str {
        match self {
            Part::Office => "office",
            Part::Simple => "simple",
            Part::Smear => "smear",
            Part::Sweep => "sweep",
            Part::Grazing => "grazing",
            Part::Noise => "noise",
            Part::Sky => "sky",
        }
    }
}

/// Settings of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Config {
    pub name: String,
    /// Ambient bounces of the mkillum scenes; the BSDF material gets one more where the CFS
    /// is the only opening ([`SceneSpec::cfs_only`]).
    pub ab: u32,
    /// Work-plane grid spacing (m), 0.5 m from the walls.
    pub spacing: f64,
    pub ref_ad: u32,
    pub bsdf_ads: Vec<u32>,
    /// (s, -ad) pairs for the mkillum methods.
    pub mk_ladder: Vec<(u32, u32)>,
    /// (s, -ad) pairs for the upstream workaround (d=145).
    pub workaround_ladder: Vec<(u32, u32)>,
    /// mkillum variants run on the office: (basis, x=i).
    #[serde(serialize_with = "ser_methods")]
    pub mk_methods: Vec<(OutputBasis, bool)>,
    /// Picture width (0: no pictures), reference -ad, and which ladder step gets a picture.
    pub render_x: u32,
    /// Ambient bounces of the pictures (mkillum scenes; the BSDF material one more).
    pub render_ab: u32,
    pub render_ref_ad: u32,
    pub render_step: usize,
    /// auto's requested errors.
    pub targets: Vec<f64>,
    /// Sun sweep: steps of 0.5° and the methods swept.
    pub sweep_steps: usize,
    #[serde(serialize_with = "ser_methods")]
    pub sweep_methods: Vec<(OutputBasis, bool)>,
    /// Settings of the simple scene: how many ladder steps.
    pub simple_steps: usize,
}

fn ser_methods<S: serde::Serializer>(v: &[(OutputBasis, bool)], s: S) -> Result<S::Ok, S::Error> {
    let names: Vec<String> = v.iter().map(|&(b, i)| Method::Mkillum { basis: b, interp: i }.key()).collect();
    names.serialize(s)
}

impl Config {
    pub fn quick() -> Config {
        Config {
            name: "quick".into(),
            ab: 7,
            spacing: 0.75,
            ref_ad: 8192,
            bsdf_ads: vec![256, 1024, 4096],
            mk_ladder: vec![(128, 128), (512, 512), (2048, 2048)],
            workaround_ladder: vec![(16, 128), (64, 512), (256, 2048)],
            mk_methods: vec![
                (OutputBasis::Epfl, false),
                (OutputBasis::KlemsFull, false),
                (OutputBasis::KlemsFull, true),
            ],
            render_x: 48,
            render_ab: 4,
            render_ref_ad: 1024,
            render_step: 1,
            targets: vec![0.05],
            sweep_steps: 21,
            sweep_methods: vec![(OutputBasis::KlemsFull, false), (OutputBasis::KlemsFull, true)],
            simple_steps: 2,
        }
    }

    pub fn full() -> Config {
        Config {
            name: "full".into(),
            ab: 8,
            spacing: 0.5,
            ref_ad: 32768,
            bsdf_ads: vec![256, 1024, 4096, 16384],
            mk_ladder: vec![(250, 256), (1000, 1024), (4000, 4096), (8000, 8192)],
            workaround_ladder: vec![(16, 256), (64, 1024), (256, 4096), (512, 8192)],
            mk_methods: vec![
                (OutputBasis::Epfl, false),
                (OutputBasis::Epfl, true),
                (OutputBasis::Tregenza, false),
                (OutputBasis::KlemsFull, false),
                (OutputBasis::KlemsFull, true),
            ],
            render_x: 96,
            render_ab: 4,
            render_ref_ad: 2048,
            render_step: 2,
            targets: vec![0.05, 0.02],
            sweep_steps: 41,
            sweep_methods: vec![
                (OutputBasis::KlemsFull, false),
                (OutputBasis::KlemsFull, true),
                (OutputBasis::Epfl, false),
                (OutputBasis::Epfl, true),
            ],
            simple_steps: 3,
        }
    }

    /// Smaller than quick, for the test suite (debug builds).
    pub fn tiny() -> Config {
        Config {
            name: "tiny".into(),
            ab: 6,
            spacing: 1.0,
            ref_ad: 2048,
            bsdf_ads: vec![128, 512],
            mk_ladder: vec![(64, 128), (256, 512)],
            workaround_ladder: vec![(16, 128)],
            mk_methods: vec![(OutputBasis::KlemsFull, false)],
            render_x: 24,
            render_ab: 1,
            render_ref_ad: 256,
            render_step: 0,
            targets: vec![0.05],
            sweep_steps: 3,
            sweep_methods: vec![(OutputBasis::KlemsFull, false), (OutputBasis::KlemsFull, true)],
            simple_steps: 1,
        }
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub config: Config,
    pub out: PathBuf,
    pub parts: Vec<Part>,
    /// Progress on standard error.
    pub progress: bool,
    /// The command line that reproduces this run (for the report).
    pub command: String,
}

/// One row of results.json: a method at a setting on a scene.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub scene: String,
    pub method: String,
    pub label: String,
    pub setting: String,
    pub basis: Option<String>,
    pub samples: Option<u32>,
    pub ab: u32,
    pub ad: u32,
    pub interp: bool,
    /// Building the scene (gensky, oconv, mkillum).
    pub prepare_wall_s: f64,
    pub prepare_cpu_s: f64,
    /// rtrace over the work-plane grid.
    pub grid_wall_s: f64,
    pub grid_cpu_s: f64,
    /// prepare + grid (what the chart's time axis shows); auto's analysis included for auto.
    pub wall_s: f64,
    pub cpu_s: f64,
    /// Relative RMS error of the work-plane illuminance, per sensor, against the reference.
    pub rmse_rel: f64,
    /// Signed relative error of the mean work-plane illuminance.
    pub mean_rel_err: f64,
    pub mean_lux: f64,
    pub render_wall_s: Option<f64>,
    pub render_cpu_s: Option<f64>,
    pub mean_lum: Option<f64>,
    /// Relative error of the picture's mean luminance against the reference picture.
    pub mean_lum_rel_err: Option<f64>,
    pub pareto: bool,
    pub auto_target: Option<f64>,
    /// mkillum's warnings, if any.
    pub note: Option<String>,
}

/// The reference of a scene.
#[derive(Debug, Clone, Serialize)]
pub struct Reference {
    pub method: String,
    pub ab: u32,
    pub ad: u32,
    pub runs: usize,
    pub wall_s: f64,
    pub cpu_s: f64,
    pub mean_lux: f64,
    /// Relative RMS noise per sensor of one run and of the mean of the two.
    pub noise_per_run: f64,
    pub noise_of_mean: f64,
    pub points: usize,
    pub values: Vec<f64>,
    pub mean_lum: Option<f64>,
    pub lum_noise_of_mean: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Ratio {
    pub method: String,
    pub target: f64,
    pub seconds: Option<f64>,
    pub how: Option<&'static str>,
    /// seconds / the BSDF material's seconds for the same target (None if either did not
    /// reach it).
    pub ratio: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SceneResult {
    pub key: String,
    pub label: String,
    pub grid_points: usize,
    pub reference: Reference,
    pub rows: Vec<Row>,
    pub ratios: Vec<Ratio>,
    pub auto: Vec<auto::Decision>,
    /// The workaround's bias: its signed mean error at its most converged setting, and that
    /// setting's RMS error.
    pub workaround_bias: Option<(f64, f64)>,
    pub seconds: f64,
}

/// Everything a run produced.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub config: Config,
    pub command: String,
    pub engine: String,
    pub parts: Vec<Part>,
    pub scenes: Vec<SceneResult>,
    pub smear: Vec<stability::SmearRow>,
    pub sweep: Vec<stability::SweepSeries>,
    pub sweep_altitude_deg: f64,
    pub grazing: Vec<stability::GrazingRow>,
    pub noise: Vec<stability::NoiseRow>,
    pub sky_sun: Vec<stability::SkySunRow>,
    pub total_seconds: f64,
    pub files: Vec<String>,
}

impl Study {
    pub fn rows(&self) -> Vec<&Row> {
        self.scenes.iter().flat_map(|s| &s.rows).collect()
    }
}

fn write_sample(path: &Path, name: &str, m: Matrix) -> anyhow::Result<()> {
    let f = BsdfFile {
        material: Material { name: name.into(), device_type: "Other".into(), ..Default::default() },
        components: vec![Component {
            direction: bsdf::Direction::TransmissionFront,
            wavelength: bsdf::Wavelength::Visible,
            matrix: m,
        }],
    };
    bsdf::write_file(path, &f, &bsdf::WriteOptions::default()).with_context(|| format!("writing {}", path.display()))
}

/// The sample in the three bases, as files: (basis, path), and its EPFL matrix.
fn samples(dir: &Path, stem: &str, kind: Kind) -> anyhow::Result<(Vec<(OutputBasis, PathBuf)>, Matrix)> {
    std::fs::create_dir_all(dir)?;
    let epfl = stability::synth_matrix(kind, &SynthParams { sym: 0, ..Default::default() }, None)?;
    let mut out = Vec::new();
    for b in stability::BASES {
        let p = dir.join(format!("{stem}_{}.xml", methods::basis_key(b)));
        let m = if b == OutputBasis::Epfl { epfl.clone() } else { auto::in_basis(&epfl, b) };
        write_sample(&p, &format!("{stem} (SYNTHETIC, cfsrad synth --kind {})", kind.name()), m)?;
        out.push((b, p));
    }
    Ok((out, epfl))
}

/// The demo office at the equinox noon (clear sky with sun), synthetic Lumitop-like CFS.
pub fn office() -> SceneSpec {
    SceneSpec {
        key: "office",
        label: "LESO office (demo), 20 March 12:00 CET, CIE clear sky with sun, synthetic Lumitop-like CFS, lower double glazing".into(),
        room: Room::leso(),
        lower: Some(crate::demo::lower_window()),
        upper: crate::demo::upper_window(Pane::Open),
        sky: SkySpec::Gensky(crate::demo::sky(3, 20)),
        cfs_only: false,
    }
}

/// The simpler scene: the same room, CFS only (no lower window), Lambertian sample
/// (τ = 0.5), CIE overcast sky.
pub fn simple() -> SceneSpec {
    SceneSpec {
        key: "simple",
        label: "Same room, CFS only, synthetic Lambertian diffuser (τ = 0.5), CIE overcast sky, 20 March 12:00 CET".into(),
        room: Room::leso(),
        lower: None,
        upper: crate::demo::upper_window(Pane::Open),
        sky: SkySpec::Gensky(Gensky::new(3, 20, 12.0, crate::radiance::gensky::Site::LAUSANNE, SkyType::Overcast)),
        cfs_only: true,
    }
}

struct Progress {
    pb: ProgressBar,
}

impl Progress {
    fn step(&self, msg: String) {
        self.pb.set_message(msg);
    }
    fn done(&self) {
        self.pb.inc(1);
    }
}

/// Runs the study; writes results.json, pareto.svg/png, report.html and study.json in
/// `opts.out`.
pub fn run(opts: &Options) -> anyhow::Result<Study> {
    let t_all = Instant::now();
    let cfg = &opts.config;
    std::fs::create_dir_all(&opts.out).with_context(|| format!("cannot create {}", opts.out.display()))?;
    let out = opts.out.canonicalize()?;
    let engine = Engine::ensure()?;
    let mkillum = crate::scene::find_mkillum().ok_or_else(|| anyhow!("cannot find cfsrad's mkillum program (set CFSRAD_MKILLUM)"))?;
    let work = out.join("work");
    std::fs::create_dir_all(&work)?;
    let has = |p: Part| opts.parts.contains(&p);

    let office_n = 1 + cfg.bsdf_ads.len() + cfg.mk_methods.len() * cfg.mk_ladder.len() + cfg.workaround_ladder.len() + cfg.targets.len();
    let simple_n = 1 + cfg.simple_steps * 3 + 1 + 1;
    let sweep_n = cfg.sweep_steps * cfg.sweep_methods.len();
    let total = 1
        + if has(Part::Office) { office_n } else { 0 }
        + if has(Part::Simple) { simple_n } else { 0 }
        + if has(Part::Sweep) { sweep_n } else { 0 }
        + [Part::Smear, Part::Grazing, Part::Noise, Part::Sky].iter().filter(|p| has(**p)).count();
    let pb = ProgressBar::with_draw_target(
        Some(total as u64),
        if opts.progress { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() },
    );
    pb.set_style(ProgressStyle::with_template("{spinner} bench [{bar:30}] {pos}/{len} {elapsed:>4} {msg}").unwrap().progress_chars("=> "));
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    let pr = Progress { pb };

    pr.step("samples (synth → EPFL, Tregenza, Klems)".into());
    let (lumi_xml, lumi) = samples(&out.join("samples"), "lumitop_synthetic", Kind::Lumitop)?;
    let (lamb_xml, _) = samples(&out.join("samples"), "lambert_synthetic", Kind::Lambert)?;
    pr.done();

    let ctx = Ctx { engine, mkillum: mkillum.clone(), xml: lumi_xml.clone(), work: work.clone(), ab: cfg.ab };
    let mut study = Study {
        config: cfg.clone(),
        command: opts.command.clone(),
        engine: engine.version().unwrap_or_else(|e| e.to_string()),
        parts: opts.parts.clone(),
        scenes: Vec::new(),
        smear: Vec::new(),
        sweep: Vec::new(),
        sweep_altitude_deg: 38.0,
        grazing: Vec::new(),
        noise: Vec::new(),
        sky_sun: Vec::new(),
        total_seconds: 0.0,
        files: Vec::new(),
    };

    // The office's incoming light: auto and two stability studies use it.
    let office_spec = office();
    let needs_inc = has(Part::Office) || has(Part::Noise) || has(Part::Sky);
    let office_inc = if needs_inc {
        let SkySpec::Gensky(g) = &office_spec.sky else { unreachable!() };
        let sky = g.run(engine)?;
        Some(auto::incoming(engine, &Scene::sky_text(&sky), &work)?)
    } else {
        None
    };

    if has(Part::Office) {
        let methods: Vec<(Method, Vec<Setting>)> = std::iter::once((
            Method::BsdfMaterial,
            cfg.bsdf_ads.iter().map(|&ad| Setting { samples: None, ad }).collect(),
        ))
        .chain(cfg.mk_methods.iter().map(|&(b, i)| {
            (
                Method::Mkillum { basis: b, interp: i },
                cfg.mk_ladder.iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
            )
        }))
        .chain(std::iter::once((
            Method::Workaround { directions: 145 },
            cfg.workaround_ladder.iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
        )))
        .collect();
        let r = run_scene(&ctx, cfg, &office_spec, &methods, &lumi, office_inc.as_ref(), &pr)?;
        study.scenes.push(r);
    }
    if has(Part::Simple) {
        let spec = simple();
        let k = cfg.simple_steps.min(cfg.mk_ladder.len()).max(1);
        let methods: Vec<(Method, Vec<Setting>)> = vec![
            (Method::BsdfMaterial, cfg.bsdf_ads[..k.min(cfg.bsdf_ads.len())].iter().map(|&ad| Setting { samples: None, ad }).collect()),
            (
                Method::Mkillum { basis: OutputBasis::KlemsFull, interp: false },
                cfg.mk_ladder[..k].iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
            ),
            (
                Method::Mkillum { basis: OutputBasis::Epfl, interp: false },
                cfg.mk_ladder[..k].iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
            ),
            (
                Method::Workaround { directions: 145 },
                cfg.workaround_ladder[cfg.workaround_ladder.len() - 1..].iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
            ),
        ];
        let sctx = Ctx { xml: lamb_xml.clone(), ..ctx.clone_for() };
        let SkySpec::Gensky(g) = &spec.sky else { unreachable!() };
        let sky = g.run(engine)?;
        let inc = auto::incoming(engine, &Scene::sky_text(&sky), &work)?;
        let lamb = auto::read_matrix(&lamb_xml[2].1)?;
        let mut scfg = cfg.clone();
        scfg.targets = vec![cfg.targets[0]];
        scfg.render_x = 0;
        let r = run_scene(&sctx, &scfg, &spec, &methods, &lamb, Some(&inc), &pr)?;
        study.scenes.push(r);
    }
    let grid = methods::grid(&office_spec, cfg.spacing);
    if has(Part::Smear) {
        pr.step("stability: smear of a sharp sun per basis".into());
        study.smear = stability::smear(&stability::smear_suns(cfg.name != "full"))?;
        pr.done();
    }
    if has(Part::Sweep) {
        let b = crate::basis::standard(crate::basis::KLEMS_FULL);
        let centre = stability::boundary_azimuth(&b, study.sweep_altitude_deg, 5.0);
        let n = cfg.sweep_steps.max(2);
        let start = (centre / 0.5).round() * 0.5 - 0.5 * (n as f64 - 1.0) / 2.0 + 0.25;
        let az: Vec<f64> = (0..n).map(|k| start + 0.5 * k as f64).collect();
        pr.step(format!("stability: sun sweep, {n} steps of 0.5°"));
        study.sweep = stability::sweep(&ctx, &cfg.sweep_methods, study.sweep_altitude_deg, &az, 0.5, &|| pr.done())?;
    }
    if has(Part::Grazing) {
        pr.step("stability: grazing exit angles (Lambertian window)".into());
        study.grazing = stability::grazing(&ctx, &lamb_xml, *cfg.workaround_ladder.last().map(|(s, _)| s).unwrap_or(&64))?;
        pr.done();
    }
    if let Some(inc) = &office_inc {
        if has(Part::Noise) {
            pr.step("stability: noisy near-grazing data".into());
            study.noise = stability::noisy_grazing(inc, &office_spec.upper, &grid)?;
            pr.done();
        }
        if has(Part::Sky) {
            pr.step("stability: sky only against sky with sun".into());
            study.sky_sun = stability::sky_vs_sun(&lumi, inc, &office_spec.upper, &grid)?;
            pr.done();
        }
    }
    study.total_seconds = t_all.elapsed().as_secs_f64();
    pr.step("report".into());
    study.files = report::write_all(&study, &out)?;
    pr.pb.finish_with_message(format!("{}", out.join("report.html").display()));
    if std::env::var_os("CFSRAD_BENCH_KEEP_WORK").is_none() {
        let _ = std::fs::remove_dir_all(&work);
    }
    Ok(study)
}

impl Ctx<'_> {
    fn clone_for(&self) -> Ctx<'_> {
        Ctx { engine: self.engine, mkillum: self.mkillum.clone(), xml: self.xml.clone(), work: self.work.clone(), ab: self.ab }
    }
}

/// -ad of auto's pilot runs.
pub const PILOT_AD: u32 = 256;

#[allow(clippy::too_many_arguments)]
fn run_scene(
    ctx: &Ctx,
    cfg: &Config,
    spec: &SceneSpec,
    methods: &[(Method, Vec<Setting>)],
    epfl: &Matrix,
    inc: Option<&auto::Incoming>,
    pr: &Progress,
) -> anyhow::Result<SceneResult> {
    let t0 = Instant::now();
    let engine = ctx.engine;
    let grid = methods::grid(spec, cfg.spacing);
    let sdir = ctx.work.join(spec.key);
    let key = spec.key;

    // The reference: the BSDF material, two runs with different random streams.
    pr.step(format!("{key}: reference (BSDF material -ab {} -ad {}, 2 runs)", spec.bsdf_ab(ctx.ab), cfg.ref_ad));
    let refp = methods::prepare(ctx, spec, &Method::BsdfMaterial, None, &sdir.join("reference"))?;
    let ro = methods::grid_options(refp.ab, cfg.ref_ad);
    let ((a, b), rc) = metrics::measure(|| -> anyhow::Result<_> {
        Ok((methods::illuminance(engine, &refp.built, &grid, &ro, 0)?, methods::illuminance(engine, &refp.built, &grid, &ro, 1)?))
    })?;
    let values: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
    let (noise_per_run, noise_of_mean) = metrics::two_run_noise(&a, &b);
    let (mut ref_lum, mut lum_noise) = (None, None);
    if cfg.render_x > 0 {
        let mut ms = Vec::new();
        for (k, pj) in ["0.6", "0.7"].iter().enumerate() {
            let mut o = methods::render_options(spec.bsdf_ab(cfg.render_ab), cfg.render_ref_ad);
            o.extra = vec!["-pj".into(), pj.to_string()];
            let (m, _) = methods::render_mean(engine, &refp.built, cfg.render_x, &o, &sdir.join(format!("reference_{k}.hdr")))?;
            ms.push(m);
        }
        ref_lum = Some(0.5 * (ms[0] + ms[1]));
        lum_noise = Some((ms[0] - ms[1]).abs() / (ms[0] + ms[1]));
    }
    let reference = Reference {
        method: Method::BsdfMaterial.key(),
        ab: refp.ab,
        ad: cfg.ref_ad,
        runs: 2,
        wall_s: rc.wall_s + refp.cost.wall_s,
        cpu_s: rc.cpu_s + refp.cost.cpu_s,
        mean_lux: metrics::mean(&values),
        noise_per_run,
        noise_of_mean,
        points: values.len(),
        values: values.clone(),
        mean_lum: ref_lum,
        lum_noise_of_mean: lum_noise,
    };
    pr.done();

    let mut rows: Vec<Row> = Vec::new();
    // The best error any mkillum setting reaches in this run (auto's fall-back, below).
    let mk_floor = std::cell::Cell::new(f64::INFINITY);
    let mut push_row = |method: &Method, st: &Setting, prep: &methods::Prepared, grid_cost: Cost, e: &[f64], extra: Cost, render: Option<(f64, Cost)>, target: Option<f64>| {
        let (basis, interp) = match method {
            Method::Mkillum { basis, interp } => (Some(methods::basis_key(*basis).to_string()), *interp),
            Method::BsdfMaterial | Method::Workaround { .. } => (Some("epfl".to_string()), false),
            Method::Closed => (None, false),
        };
        let total = prep.cost + grid_cost + extra;
        if target.is_none() && matches!(method, Method::Mkillum { .. }) {
            let err = metrics::rmse_rel(e, &values);
            if err.is_finite() {
                mk_floor.set(mk_floor.get().min(err));
            }
        }
        rows.push(Row {
            scene: key.into(),
            method: if target.is_some() { "auto".into() } else { method.key() },
            label: if target.is_some() { format!("auto ({})", method.label()) } else { method.label() },
            setting: st.label(),
            basis,
            samples: st.samples,
            ab: prep.ab,
            ad: st.ad,
            interp,
            prepare_wall_s: prep.cost.wall_s + extra.wall_s,
            prepare_cpu_s: prep.cost.cpu_s + extra.cpu_s,
            grid_wall_s: grid_cost.wall_s,
            grid_cpu_s: grid_cost.cpu_s,
            wall_s: total.wall_s,
            cpu_s: total.cpu_s,
            rmse_rel: metrics::rmse_rel(e, &values),
            mean_rel_err: metrics::mean_rel_err(e, &values),
            mean_lux: metrics::mean(e),
            render_wall_s: render.map(|r| r.1.wall_s),
            render_cpu_s: render.map(|r| r.1.cpu_s),
            mean_lum: render.map(|r| r.0),
            mean_lum_rel_err: match (render, ref_lum) {
                (Some((m, _)), Some(r)) if r > 0.0 => Some((m - r) / r),
                _ => None,
            },
            pareto: false,
            auto_target: target,
            note: {
                let w: Vec<String> = prep.built.mkillum_log.iter().flat_map(|(_, l)| l.lines().filter(|x| x.contains("warning")).map(str::to_string)).collect();
                (!w.is_empty()).then(|| w.join("; "))
            },
        });
    };

    for (method, settings) in methods {
        let mut shared: Option<methods::Prepared> = None;
        for (k, st) in settings.iter().enumerate() {
            pr.step(format!("{key}: {} {}", method.key(), st.label()));
            let dir = sdir.join(format!("{}_{k}", method.key()));
            // The BSDF material's scene does not depend on the setting: built once, and its
            // cost counted in every row.
            let prep = match (method, &shared) {
                (Method::BsdfMaterial, Some(p)) => methods::Prepared { built: p.built.clone(), cost: p.cost, ab: p.ab },
                _ => methods::prepare(ctx, spec, method, st.samples, &dir)?,
            };
            let o = methods::grid_options(prep.ab, st.ad);
            let (e, gc) = metrics::measure(|| methods::illuminance(engine, &prep.built, &grid, &o, 2))?;
            let render = if cfg.render_x > 0 && k == cfg.render_step.min(settings.len() - 1) && !matches!(method, Method::Mkillum { interp: true, .. }) {
                let rab = if matches!(method, Method::BsdfMaterial) { spec.bsdf_ab(cfg.render_ab) } else { cfg.render_ab };
                let ro = methods::render_options(rab, (st.ad / 2).clamp(64, cfg.render_ref_ad / 2));
                let hdr = sdir.join(format!("{}_{k}.hdr", method.key()));
                let ((m, _), c) = metrics::measure(|| methods::render_mean(engine, &prep.built, cfg.render_x, &ro, &hdr))?;
                Some((m, c))
            } else {
                None
            };
            push_row(method, st, &prep, gc, &e, Cost::default(), render, None);
            if matches!(method, Method::BsdfMaterial) && shared.is_none() {
                shared = Some(prep);
            } else if !matches!(method, Method::BsdfMaterial) {
                let _ = std::fs::remove_dir_all(&dir);
            }
            pr.done();
        }
    }

    // auto
    let mut decisions = Vec::new();
    if let Some(inc) = inc {
        for &target in &cfg.targets {
            pr.step(format!("{key}: auto, target {:.0} %", target * 100.0));
            let (d, ac) = metrics::measure(|| -> anyhow::Result<auto::Decision> {
                // the pre-pass (sky per patch) is part of auto's cost: run it again here
                let SkySpec::Gensky(g) = &spec.sky else { return Err(anyhow!("auto needs a gensky sky")) };
                let sky = g.run(engine)?;
                let inc2 = auto::incoming(engine, &Scene::sky_text(&sky), &ctx.work)?;
                let glass: Vec<(f64, f64)> = spec.lower.iter().map(|w| ((w.x1 - w.x0) * (w.z1 - w.z0), crate::demo::GLASS_T)).collect();
                Ok(auto::decide(target, epfl, &inc2, &spec.upper, &glass, &grid, noise_per_run, cfg.ref_ad, noise_of_mean))
            })?;
            let _ = inc;
            let mut d = d;
            // Below the best error any mkillum setting of this run reached, no basis or s can
            // meet the target: fall back to the BSDF material.
            let mk_floor = mk_floor.get();
            if !d.skipped && mk_floor.is_finite() && target < mk_floor {
                d.basis = Some("bsdf-material".into());
                d.output_basis = None;
                d.bsdf_material = true;
                d.rule.push_str(&format!(
                    "; target below the best error of mkillum in this run ({:.1} %): the BSDF material",
                    100.0 * mk_floor
                ));
            }
            let method = match d.output_basis {
                Some(b) => Method::Mkillum { basis: b, interp: false },
                None if d.bsdf_material => Method::BsdfMaterial,
                None => Method::Closed,
            };
            let dir = sdir.join(format!("auto_{}", (target * 1000.0) as u32));
            let samples = (!d.skipped && !d.bsdf_material).then_some(d.samples);
            let prep = methods::prepare(ctx, spec, &method, samples, &dir)?;
            // -ad from a pilot: two runs of this scene at -ad 256 with different random
            // streams give its own noise there; noise ∝ 1/√ad.
            let (ad, pc) = metrics::measure(|| -> anyhow::Result<u32> {
                let po = methods::grid_options(prep.ab, PILOT_AD);
                let a = methods::illuminance(engine, &prep.built, &grid, &po, 4)?;
                let b = methods::illuminance(engine, &prep.built, &grid, &po, 5)?;
                let (n, _) = metrics::two_run_noise(&a, &b);
                d.pilot_noise = Some(n);
                let mut ad = PILOT_AD;
                while ad < 65536 && n * (PILOT_AD as f64 / ad as f64).sqrt() > target / 3.0 {
                    ad *= 2;
                }
                Ok(ad)
            })?;
            d.set_ad(ad, noise_of_mean);
            let st = Setting { samples, ad };
            let o = methods::grid_options(prep.ab, st.ad);
            let (e, gc) = metrics::measure(|| methods::illuminance(engine, &prep.built, &grid, &o, 3))?;
            push_row(&method, &st, &prep, gc, &e, ac + pc, None, Some(target));
            let _ = std::fs::remove_dir_all(&dir);
            decisions.push(d);
            pr.done();
        }
    }

    // Pareto front and time to error.
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.wall_s, r.rmse_rel)).collect();
    for i in metrics::pareto_front(&pts) {
        rows[i].pareto = true;
    }
    let mut ratios = Vec::new();
    let mut names: Vec<String> = Vec::new();
    for r in &rows {
        if !names.contains(&r.method) && r.method != "auto" {
            names.push(r.method.clone());
        }
    }
    for &target in &[0.05, 0.02] {
        let tte = |m: &str| -> Option<TimeToError> {
            let s: Vec<(f64, f64)> = rows.iter().filter(|r| r.method == m).map(|r| (r.wall_s, r.rmse_rel)).collect();
            metrics::time_to_error(&s, target)
        };
        let base = tte("bsdf-material");
        for m in &names {
            let t = tte(m);
            ratios.push(Ratio {
                method: m.clone(),
                target,
                seconds: t.map(|t| t.seconds),
                how: t.map(|t| t.how),
                ratio: match (t, base) {
                    (Some(t), Some(b)) => Some(t.seconds / b.seconds),
                    _ => None,
                },
            });
        }
    }
    let workaround_bias = rows
        .iter()
        .filter(|r| r.method == "upstream-workaround")
        .max_by(|a, b| a.wall_s.total_cmp(&b.wall_s))
        .map(|r| (r.mean_rel_err, r.rmse_rel));
    Ok(SceneResult {
        key: key.into(),
        label: spec.label.clone(),
        grid_points: values.len(),
        reference,
        rows,
        ratios,
        auto: decisions,
        workaround_bias,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The summary printed by the CLI.
pub fn summary_text(s: &Study) -> String {
    let mut t = String::new();
    use std::fmt::Write as _;
    for sc in &s.scenes {
        let _ = writeln!(t, "{}: reference {} -ab {} -ad {} (2 runs), mean {:.0} lx, noise of the mean {:.2} % (one run {:.2} %)", sc.key, sc.reference.method, sc.reference.ab, sc.reference.ad, sc.reference.mean_lux, 100.0 * sc.reference.noise_of_mean, 100.0 * sc.reference.noise_per_run);
        for r in &sc.rows {
            let _ = writeln!(t, "  {:<22} {:<18} {:>8.2} s wall {:>8.2} s cpu  rmse {:>6.2} %  mean {:>+6.2} %{}{}", r.method, r.setting, r.wall_s, r.cpu_s, 100.0 * r.rmse_rel, 100.0 * r.mean_rel_err, if r.pareto { "  *front" } else { "" }, r.mean_lum_rel_err.map(|e| format!("  picture mean {:+.2} %", 100.0 * e)).unwrap_or_default());
        }
        for q in &sc.ratios {
            let _ = writeln!(t, "  time to {:.0} %: {:<22} {}", q.target * 100.0, q.method, match (q.seconds, q.ratio) {
                (Some(x), Some(r)) => format!("{x:.2} s ({}), {r:.2} × BSDF material", q.how.unwrap_or("")),
                (Some(x), None) => format!("{x:.2} s ({}), BSDF material did not reach it", q.how.unwrap_or("")),
                _ => "not reached".into(),
            });
        }
        for d in &sc.auto {
            let _ = writeln!(t, "  auto {:.0} %: basis {:?} s={} -ad {}, predicted basis error {:.2} %, stated noise {:.2} %, CFS share {:.2}", d.target * 100.0, d.basis, d.samples, d.ad, 100.0 * d.predicted_basis_error, 100.0 * d.stated_noise, d.cfs_share);
        }
    }
    for sw in &s.sweep {
        let _ = writeln!(t, "sweep {}: work plane largest jump {:.3} of peak (at {:.2}°), mean {:.3}; ceiling largest jump {:.3} (at {:.2}°)", sw.method, sw.max_jump_rel, sw.at_deg, sw.max_mean_jump_rel, sw.ceiling_max_jump_rel, sw.ceiling_at_deg);
    }
    let _ = writeln!(t, "total {:.1} s", s.total_seconds);
    t
}

/// JSON of the study (also written as study.json).
pub fn to_json(s: &Study) -> Value {
    serde_json::to_value(s).unwrap_or_else(|e| json!({"error": e.to_string()}))
}
