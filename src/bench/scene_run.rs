//! One scene of the study: the reference, every method at every setting, auto.

use super::*;


impl Ctx<'_> {
    pub(super) fn clone_for(&self) -> Ctx<'_> {
        Ctx { engine: self.engine, mkillum: self.mkillum.clone(), xml: self.xml.clone(), work: self.work.clone(), ab: self.ab }
    }
}

/// -ad of auto's pilot runs.
pub const PILOT_AD: u32 = 256;

#[allow(clippy::too_many_arguments)]
pub(super) fn run_scene(
    ctx: &Ctx,
    cfg: &Config,
    spec: &SceneSpec,
    methods: &[(Method, Vec<Setting>)],
    epfl: &Matrix,
    inc: Option<&auto::Incoming>,
    pr: &Progress,
) -> anyhow::Result<(SceneResult, Option<crate::reference::radiosity::Solution>)> {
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
        kind: "converged".into(),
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

    let (radiosity, solution) = match cfg.radiosity_h {
        Some(h) => {
            pr.step(format!("{key}: radiosity reference"));
            let (r, s) = radiosity_reference(ctx, spec, &grid, &values, h)?;
            (Some(r), Some(s))
        }
        None => (None, None),
    };
    let rad_values: Option<Vec<f64>> = radiosity.as_ref().map(|r| r.values.clone());

    let mut rows: Vec<Row> = Vec::new();
    // The best error any mkillum setting reaches in this run (auto's fall-back, below).
    let mk_floor = std::cell::Cell::new(f64::INFINITY);
    let mut push_row = |method: &Method, st: &Setting, prep: &methods::Prepared, grid_cost: Cost, e: &[f64], extra: Cost, render: Option<(f64, Cost)>, target: Option<f64>| {
        let (basis, interp) = match method {
            Method::Mkillum { basis, interp, .. } => (Some(methods::basis_key(*basis).to_string()), *interp),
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
            output: method.output().map(str::to_string),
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
            note: mkillum_warnings(&prep.built),
            reference: "converged".into(),
            reference_noise: noise_of_mean,
            block: method.block().map(str::to_string),
            basis_error: None,
            rmse_rel_radiosity: rad_values.as_ref().map(|r| metrics::rmse_rel(e, r)),
            mean_rel_err_radiosity: rad_values.as_ref().map(|r| metrics::mean_rel_err(e, r)),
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
            let mut o = methods::grid_options(prep.ab, st.ad);
            // `--ds`: the renderer's source subdivision for the methods' grids (a study of
            // the output source's sampling; the references keep the default).
            o.ds = cfg.grid_ds.or(o.ds);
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
                Some(b) => Method::Mkillum { basis: b, interp: false, cell_mean: false },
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
    let ratios_radiosity = ratios_radiosity(&rows);
    let ratios = ratios(&rows);
    let workaround_bias = rows
        .iter()
        .filter(|r| r.method == "upstream-workaround")
        .max_by(|a, b| a.wall_s.total_cmp(&b.wall_s))
        .map(|r| (r.mean_rel_err, r.rmse_rel));
    Ok((SceneResult {
        key: key.into(),
        label: spec.label.clone(),
        grid_points: values.len(),
        reference,
        rows,
        ratios,
        ratios_radiosity,
        auto: decisions,
        workaround_bias,
        radiosity,
        seconds: t0.elapsed().as_secs_f64(),
    }, solution))
}


/// mkillum's warnings while building the scene, joined (None if there were none).
pub(super) fn mkillum_warnings(built: &crate::scene::Built) -> Option<String> {
    let w: Vec<String> = built.mkillum_log.iter().flat_map(|(_, l)| l.lines().filter(|x| x.contains("warning")).map(str::to_string)).collect();
    (!w.is_empty()).then(|| w.join("; "))
}

/// Time to 5 % and 2 % RMS error per method, and its ratio to the BSDF material's in the same
/// run.
pub(super) fn ratios(rows: &[Row]) -> Vec<Ratio> {
    ratios_by(rows, |r| Some(r.rmse_rel))
}

/// The same against the radiosity reference (rows without that figure left out).
pub(super) fn ratios_radiosity(rows: &[Row]) -> Vec<Ratio> {
    if rows.iter().all(|r| r.rmse_rel_radiosity.is_none()) {
        return Vec::new();
    }
    ratios_by(rows, |r| r.rmse_rel_radiosity)
}

fn ratios_by(rows: &[Row], err: impl Fn(&Row) -> Option<f64>) -> Vec<Ratio> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        if !names.contains(&r.method) && r.method != "auto" {
            names.push(r.method.clone());
        }
    }
    let points: Vec<(&str, f64, Option<f64>)> = rows.iter().map(|r| (r.method.as_str(), r.wall_s, err(r))).collect();
    time_ratios(&points, &names, &[0.05, 0.02])
}

/// Per target and method: the time to reach the target from (method, seconds, error)
/// points, and its ratio to the BSDF material's.
pub(super) fn time_ratios(points: &[(&str, f64, Option<f64>)], methods: &[String], targets: &[f64]) -> Vec<Ratio> {
    let mut ratios = Vec::new();
    for &target in targets {
        let tte = |m: &str| -> Option<TimeToError> {
            let s: Vec<(f64, f64)> = points.iter().filter(|p| p.0 == m).filter_map(|p| p.2.map(|e| (p.1, e))).collect();
            metrics::time_to_error(&s, target)
        };
        let base = tte("bsdf-material");
        for m in methods {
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
    ratios
}

/// The radiosity solution of the scene's box room at the grid's sensors (lux).
fn radiosity_reference(ctx: &Ctx, spec: &SceneSpec, grid: &crate::scene::Grid, bsdf_ref: &[f64], h: f64) -> anyhow::Result<(RadiosityRef, crate::reference::radiosity::Solution)> {
    let ((values, sol), c) = metrics::measure(|| -> anyhow::Result<(Vec<f64>, crate::reference::radiosity::Solution)> {
        let m = crate::reference::direct::front_matrix(ctx.xml(OutputBasis::Epfl)?)?;
        let em = super::pictures::emitters(ctx.engine, spec, &m)?;
        let sol = super::pictures::solve_room(spec, &em, h)?;
        Ok((grid.points().iter().map(|&p| crate::picture::EFFICACY * sol.irradiance(p, grid.normal)).collect(), sol))
    })?;
    Ok((RadiosityRef {
        h,
        wall_s: c.wall_s,
        mean_lux: metrics::mean(&values),
        bsdf_reference_rmse: metrics::rmse_rel(bsdf_ref, &values),
        bsdf_reference_mean_err: metrics::mean_rel_err(bsdf_ref, &values),
        values,
    }, sol))
}
