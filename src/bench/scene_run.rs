//! One scene of the study: the reference, every method at every setting, auto.

use super::*;
use rows::{Against, Measured};

impl Ctx<'_> {
    pub(super) fn clone_for(&self) -> Ctx<'_> {
        Ctx { engine: self.engine, mkillum: self.mkillum.clone(), xml: self.xml.clone(), work: self.work.clone(), ab: self.ab }
    }
}

/// -ad of auto's pilot runs.
pub const PILOT_AD: u32 = 256;

/// One scene: the converged reference (and the radiosity one if asked), every method's
/// ladder, auto at each target; the Pareto front and time ratios of its rows.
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
    let grid = methods::grid(spec, cfg.spacing);
    let key = spec.key;
    pr.step(format!("{key}: reference (BSDF material -ab {} -ad {}, 2 runs)", spec.bsdf_ab(ctx.ab), cfg.ref_ad));
    let (reference, noise_per_run) = converged_reference(ctx, cfg, spec, &grid)?;
    pr.done();
    let (radiosity, solution) = match cfg.radiosity_h {
        Some(h) => {
            pr.step(format!("{key}: radiosity reference"));
            let (r, s) = radiosity_reference(ctx, spec, &grid, &reference.values, h)?;
            (Some(r), Some(s))
        }
        None => (None, None),
    };
    let against = Against {
        scene: key,
        kind: "converged",
        values: &reference.values,
        noise: reference.noise_of_mean,
        mean_lum: reference.mean_lum,
        radiosity: radiosity.as_ref().map(|r| r.values.as_slice()),
    };
    let scene = SceneCtx { ctx, cfg, spec, grid: &grid, against: &against, pr };
    let mut rows: Vec<Row> = Vec::new();
    for (method, settings) in methods {
        scene.ladder_rows(method, settings, &mut rows)?;
    }
    let mut decisions = Vec::new();
    if inc.is_some() {
        for &target in &cfg.targets {
            decisions.push(scene.auto_row(target, epfl, noise_per_run, &mut rows)?);
        }
    }
    let ratios_radiosity = ratios_radiosity(&rows);
    let result = SceneResult {
        ratios_radiosity,
        auto: decisions,
        radiosity,
        ..SceneResult::finished(key, &spec.label, reference, rows, t0)
    };
    Ok((result, solution))
}

/// The reference: the BSDF material, two runs with different random streams (and two
/// pictures, if asked); the noise of one run.
fn converged_reference(ctx: &Ctx, cfg: &Config, spec: &SceneSpec, grid: &crate::scene::Grid) -> anyhow::Result<(Reference, f64)> {
    let engine = ctx.engine;
    let sdir = ctx.work.join(spec.key);
    let refp = methods::prepare(ctx, spec, &Method::BsdfMaterial, None, &sdir.join("reference"))?;
    let ro = methods::grid_options(refp.ab, cfg.ref_ad);
    let ((a, b), rc) = metrics::measure(|| -> anyhow::Result<_> {
        Ok((methods::illuminance(engine, &refp.built, grid, &ro, 0)?, methods::illuminance(engine, &refp.built, grid, &ro, 1)?))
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
        values,
        mean_lum: ref_lum,
        lum_noise_of_mean: lum_noise,
    };
    Ok((reference, noise_per_run))
}

/// What every step of a scene uses.
struct SceneCtx<'a> {
    ctx: &'a Ctx<'a>,
    cfg: &'a Config,
    spec: &'a SceneSpec,
    grid: &'a crate::scene::Grid,
    against: &'a Against<'a>,
    pr: &'a Progress,
}

impl SceneCtx<'_> {
    fn sdir(&self) -> PathBuf {
        self.ctx.work.join(self.spec.key)
    }

    /// The rows of one method, one per setting of its ladder.
    fn ladder_rows(&self, method: &Method, settings: &[Setting], rows: &mut Vec<Row>) -> anyhow::Result<()> {
        let (ctx, cfg, spec, key) = (self.ctx, self.cfg, self.spec, self.spec.key);
        let mut shared: Option<methods::Prepared> = None;
        for (k, st) in settings.iter().enumerate() {
            self.pr.step(format!("{key}: {} {}", method.key(), st.label()));
            let dir = self.sdir().join(format!("{}_{k}", method.key()));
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
            let (e, gc) = metrics::measure(|| methods::illuminance(ctx.engine, &prep.built, self.grid, &o, 2))?;
            let render = if cfg.render_x > 0 && k == cfg.render_step.min(settings.len() - 1) && !matches!(method, Method::Mkillum { interp: true, .. }) {
                let rab = if matches!(method, Method::BsdfMaterial) { spec.bsdf_ab(cfg.render_ab) } else { cfg.render_ab };
                let ro = methods::render_options(rab, (st.ad / 2).clamp(64, cfg.render_ref_ad / 2));
                let hdr = self.sdir().join(format!("{}_{k}.hdr", method.key()));
                let ((m, _), c) = metrics::measure(|| methods::render_mean(ctx.engine, &prep.built, cfg.render_x, &ro, &hdr))?;
                Some((m, c))
            } else {
                None
            };
            let m = Measured { method, setting: st, prep: &prep, ab: prep.ab, grid_cost: gc, extra: Cost::default(), values: &e, render, auto_target: None, basis_error: None };
            rows.push(rows::row(&m, self.against));
            if matches!(method, Method::BsdfMaterial) && shared.is_none() {
                shared = Some(prep);
            } else if !matches!(method, Method::BsdfMaterial) {
                let _ = std::fs::remove_dir_all(&dir);
            }
            self.pr.done();
        }
        Ok(())
    }

    /// auto at one target: its decision (from a fresh pre-pass, part of its cost), a pilot
    /// for -ad, and the row of the method it chose.
    fn auto_row(&self, target: f64, epfl: &Matrix, noise_per_run: f64, rows: &mut Vec<Row>) -> anyhow::Result<auto::Decision> {
        let (ctx, cfg, spec, key, engine) = (self.ctx, self.cfg, self.spec, self.spec.key, self.ctx.engine);
        let noise_of_mean = self.against.noise;
        self.pr.step(format!("{key}: auto, target {:.0} %", target * 100.0));
        let (mut d, ac) = metrics::measure(|| -> anyhow::Result<auto::Decision> {
            // the pre-pass (sky per patch) is part of auto's cost: run it again here
            let SkySpec::Gensky(g) = &spec.sky else { return Err(anyhow!("auto needs a gensky sky")) };
            let sky = g.run(engine)?;
            let inc2 = auto::incoming(engine, &Scene::sky_text(&sky), &ctx.work)?;
            let glass: Vec<(f64, f64)> = spec.lower.iter().map(|w| ((w.x1 - w.x0) * (w.z1 - w.z0), crate::demo::GLASS_T)).collect();
            Ok(auto::decide(target, epfl, &inc2, &spec.upper, &glass, self.grid, noise_per_run, cfg.ref_ad, noise_of_mean))
        })?;
        // Below the best error any mkillum setting of this run reached, no basis or s can
        // meet the target: fall back to the BSDF material.
        let mk_floor = rows
            .iter()
            .filter(|r| r.auto_target.is_none() && r.output.is_some() && r.rmse_rel.is_finite())
            .map(|r| r.rmse_rel)
            .fold(f64::INFINITY, f64::min);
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
        let dir = self.sdir().join(format!("auto_{}", (target * 1000.0) as u32));
        let samples = (!d.skipped && !d.bsdf_material).then_some(d.samples);
        let prep = methods::prepare(ctx, spec, &method, samples, &dir)?;
        // -ad from a pilot: two runs of this scene at -ad 256 with different random
        // streams give its own noise there; noise ∝ 1/√ad.
        let (ad, pc) = metrics::measure(|| -> anyhow::Result<u32> {
            let po = methods::grid_options(prep.ab, PILOT_AD);
            let a = methods::illuminance(engine, &prep.built, self.grid, &po, 4)?;
            let b = methods::illuminance(engine, &prep.built, self.grid, &po, 5)?;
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
        let (e, gc) = metrics::measure(|| methods::illuminance(engine, &prep.built, self.grid, &o, 3))?;
        let m = Measured { method: &method, setting: &st, prep: &prep, ab: prep.ab, grid_cost: gc, extra: ac + pc, values: &e, render: None, auto_target: Some(target), basis_error: None };
        rows.push(rows::row(&m, self.against));
        let _ = std::fs::remove_dir_all(&dir);
        self.pr.done();
        Ok(d)
    }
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
/// points, and its ratios to the BSDF material's and the upstream workaround's.
pub(super) fn time_ratios(points: &[(&str, f64, Option<f64>)], methods: &[String], targets: &[f64]) -> Vec<Ratio> {
    let mut ratios = Vec::new();
    for &target in targets {
        let tte = |m: &str| -> Option<TimeToError> {
            let s: Vec<(f64, f64)> = points.iter().filter(|p| p.0 == m).filter_map(|p| p.2.map(|e| (p.1, e))).collect();
            metrics::time_to_error(&s, target)
        };
        let base = tte("bsdf-material");
        let workaround = tte("upstream-workaround");
        let ratio = |t: Option<TimeToError>, b: Option<TimeToError>| match (t, b) {
            (Some(t), Some(b)) => Some(t.seconds / b.seconds),
            _ => None,
        };
        for m in methods {
            let t = tte(m);
            ratios.push(Ratio {
                method: m.clone(),
                target,
                seconds: t.map(|t| t.seconds),
                how: t.map(|t| t.how),
                ratio: ratio(t, base),
                ratio_workaround: ratio(t, workaround),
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

#[cfg(test)]
mod tests {
    use super::time_ratios;

    #[test]
    fn times_to_a_target_are_divided_by_the_bsdf_materials_and_the_workarounds() {
        // (method, seconds, error): each method halves its error per setting.
        let p = [
            ("bsdf-material", 1.0, Some(0.08)),
            ("bsdf-material", 4.0, Some(0.04)),
            ("mkillum-epfl", 2.0, Some(0.04)),
            ("upstream-workaround", 2.0, Some(0.10)),
            ("upstream-workaround", 8.0, Some(0.05)),
        ];
        let names: Vec<String> = ["bsdf-material", "mkillum-epfl", "upstream-workaround"].map(String::from).to_vec();
        let r = time_ratios(&p, &names, &[0.05, 0.02]);
        let get = |m: &str, t: f64| r.iter().find(|q| q.method == m && q.target == t).unwrap();
        // log–log: 5 % lies at u = ln(8/5)/ln 2 of the way from 1 s to 4 s.
        let b = ((8.0f64 / 5.0).ln() / 2f64.ln() * 4f64.ln()).exp();
        assert!((get("bsdf-material", 0.05).seconds.unwrap() - b).abs() < 1e-9);
        let m = get("mkillum-epfl", 0.05);
        assert_eq!((m.seconds, m.how), (Some(2.0), Some("at most")));
        assert!((m.ratio.unwrap() - 2.0 / b).abs() < 1e-9);
        assert!((m.ratio_workaround.unwrap() - 2.0 / 8.0).abs() < 1e-9);
        assert_eq!(get("upstream-workaround", 0.05).ratio_workaround, Some(1.0));
        // Nobody reaches 2 %: no time, no ratios.
        assert!(r.iter().filter(|q| q.target == 0.02).all(|q| q.seconds.is_none() && q.ratio.is_none() && q.ratio_workaround.is_none()));
    }
}
