//! `cfsrad bench`: speed against accuracy on the demo office and a simpler scene, the
//! stability studies, and `auto`. See docs/bench.md.
//!
//! Every method runs at several settings, one step at a time (so that the CPU time of a step,
//! children included, belongs to it), against a reference that is the mean of two runs of
//! the `BSDF` material at high settings with different random streams; half their difference
//! is the reference's own noise.


pub mod auto;
pub mod direct;
pub mod methods;
pub mod metrics;
pub mod picture_costs;
pub mod pictures;
pub mod report;
pub mod stability;
mod config;
mod results;
mod rows;
mod scene_run;
mod scenes;

pub use config::*;
pub use results::*;
pub use scenes::*;
pub use scene_run::PILOT_AD;
use scene_run::run_scene;
use scenes::samples;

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


pub(crate) struct Progress {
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
    let pr = progress(opts);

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
        pictures: Vec::new(),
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

    if has(Part::Direct) {
        study.scenes.extend(direct::run(&ctx, cfg, &lumi, &pr)?);
    }
    if has(Part::Office) {
        let (r, sol) = run_scene(&ctx, cfg, &office_spec, &office_methods(cfg), &lumi, office_inc.as_ref(), &pr)?;
        study.scenes.push(r);
        if let Some(sol) = sol.filter(|_| cfg.picture_x > 0) {
            study.pictures.extend(pictures::for_scene(&ctx, cfg, &office_spec, &sol, &out, &pr)?);
        }
    }
    if has(Part::Simple) {
        run_simple(&ctx, cfg, &lamb_xml, &out, &pr, &mut study)?;
    }
    let office = (&office_spec, office_inc.as_ref());
    stability_parts(&ctx, opts, office, (&lumi, &lamb_xml), &pr, &mut study)?;
    study.total_seconds = t_all.elapsed().as_secs_f64();
    pr.step("report".into());
    study.files = report::write_all(&study, &out)?;
    pr.pb.finish_with_message(format!("{}", out.join("report.html").display()));
    if std::env::var_os("CFSRAD_BENCH_KEEP_WORK").is_none() {
        let _ = std::fs::remove_dir_all(&work);
    }
    Ok(study)
}

/// The progress bar, its length the number of steps of the parts asked for.
fn progress(opts: &Options) -> Progress {
    let cfg = &opts.config;
    let has = |p: Part| opts.parts.contains(&p);
    let pictures_n = |scene| if cfg.picture_x > 0 && cfg.radiosity_h.is_some() { pictures::steps(cfg, scene) } else { 0 };
    let office_n = pictures_n("office") + 1 + cfg.bsdf_ads.len() + cfg.mk_methods.len() * cfg.mk_ladder.len() + cfg.workaround_ladder.len() + cfg.targets.len();
    let simple_n = pictures_n("simple") + 1 + cfg.simple_steps * 3 + 1 + 1;
    let sweep_n = cfg.sweep_steps * cfg.sweep_methods.len();
    let total = 1
        + if has(Part::Office) { office_n } else { 0 }
        + if has(Part::Simple) { simple_n } else { 0 }
        + if has(Part::Sweep) { sweep_n } else { 0 }
        + if has(Part::Direct) { direct::steps(cfg) } else { 0 }
        + [Part::Smear, Part::Grazing, Part::Noise, Part::Sky].iter().filter(|p| has(**p)).count();
    let pb = ProgressBar::with_draw_target(
        Some(total as u64),
        if opts.progress { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() },
    );
    pb.set_style(ProgressStyle::with_template("{spinner} bench [{bar:30}] {pos}/{len} {elapsed:>4} {msg}").unwrap().progress_chars("=> "));
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    Progress { pb }
}

/// The office's methods and ladders.
fn office_methods(cfg: &Config) -> Vec<(Method, Vec<Setting>)> {
    std::iter::once((
        Method::BsdfMaterial,
        cfg.bsdf_ads.iter().map(|&ad| Setting { samples: None, ad }).collect(),
    ))
    .chain(cfg.mk_methods.iter().map(|&(b, i)| {
        (
            Method::Mkillum { basis: b, interp: i, cell_mean: false },
            cfg.mk_ladder.iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
        )
    }))
    .chain(cfg.mk_rc.iter().map(|&b| {
        (Method::Mkillum { basis: b, interp: false, cell_mean: true }, cfg.mk_ladder.iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect())
    }))
    .chain(std::iter::once((
        Method::Workaround { directions: 145 },
        cfg.workaround_ladder.iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
    )))
    .collect()
}

/// The simple scene (Lambertian sample): the first steps of each ladder, auto at the first
/// target, no pictures of the renderer.
fn run_simple(ctx: &Ctx, cfg: &Config, lamb_xml: &[(OutputBasis, PathBuf)], out: &Path, pr: &Progress, study: &mut Study) -> anyhow::Result<()> {
    let engine = ctx.engine;
    let spec = simple();
    let k = cfg.simple_steps.min(cfg.mk_ladder.len()).max(1);
    let mk_steps = || cfg.mk_ladder[..k].iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect::<Vec<_>>();
    let mut methods: Vec<(Method, Vec<Setting>)> = vec![
        (Method::BsdfMaterial, cfg.bsdf_ads[..k.min(cfg.bsdf_ads.len())].iter().map(|&ad| Setting { samples: None, ad }).collect()),
        (Method::Mkillum { basis: OutputBasis::KlemsFull, interp: false, cell_mean: false }, mk_steps()),
        (Method::Mkillum { basis: OutputBasis::Epfl, interp: false, cell_mean: false }, mk_steps()),
    ];
    methods.extend(cfg.mk_rc.iter().map(|&b| (Method::Mkillum { basis: b, interp: false, cell_mean: true }, mk_steps())));
    methods.push((
        Method::Workaround { directions: 145 },
        cfg.workaround_ladder[cfg.workaround_ladder.len() - 1..].iter().map(|&(s, ad)| Setting { samples: Some(s), ad }).collect(),
    ));
    let sctx = Ctx { xml: lamb_xml.to_vec(), ..ctx.clone_for() };
    let SkySpec::Gensky(g) = &spec.sky else { unreachable!() };
    let sky = g.run(engine)?;
    let inc = auto::incoming(engine, &Scene::sky_text(&sky), &ctx.work)?;
    let lamb = auto::read_matrix(&lamb_xml[2].1)?;
    let mut scfg = cfg.clone();
    scfg.targets = vec![cfg.targets[0]];
    scfg.render_x = 0;
    let (r, sol) = run_scene(&sctx, &scfg, &spec, &methods, &lamb, Some(&inc), pr)?;
    study.scenes.push(r);
    if let Some(sol) = sol.filter(|_| cfg.picture_x > 0) {
        study.pictures.extend(pictures::for_scene(&sctx, cfg, &spec, &sol, out, pr)?);
    }
    Ok(())
}

/// The stability studies asked for: smear, sweep, grazing, noise, sky against sun.
fn stability_parts(
    ctx: &Ctx,
    opts: &Options,
    (office_spec, office_inc): (&SceneSpec, Option<&auto::Incoming>),
    (lumi, lamb_xml): (&Matrix, &[(OutputBasis, PathBuf)]),
    pr: &Progress,
    study: &mut Study,
) -> anyhow::Result<()> {
    let cfg = &opts.config;
    let has = |p: Part| opts.parts.contains(&p);
    let grid = methods::grid(office_spec, cfg.spacing);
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
        study.sweep = stability::sweep(ctx, &cfg.sweep_methods, study.sweep_altitude_deg, &az, 0.5, &|| pr.done())?;
    }
    if has(Part::Grazing) {
        pr.step("stability: grazing exit angles (Lambertian window)".into());
        study.grazing = stability::grazing(ctx, lamb_xml, *cfg.workaround_ladder.last().map(|(s, _)| s).unwrap_or(&64))?;
        pr.done();
    }
    if let Some(inc) = office_inc {
        if has(Part::Noise) {
            pr.step("stability: noisy near-grazing data".into());
            study.noise = stability::noisy_grazing(inc, &office_spec.upper, &grid)?;
            pr.done();
        }
        if has(Part::Sky) {
            pr.step("stability: sky only against sky with sun".into());
            study.sky_sun = stability::sky_vs_sun(lumi, inc, &office_spec.upper, &grid)?;
            pr.done();
        }
    }
    Ok(())
}

