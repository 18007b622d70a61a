//! The `direct` part: the office's upper window as the only opening of a black room, so that
//! every sensor sees only the window's direct light, which `crate::reference` computes
//! exactly (no renderer). Every method is judged against that exact answer.

use super::*;
use crate::reference::{self as exact, Daylight, SunSpread};
use crate::radiance::rtrace::{Ray, Rtrace};
use rows::{Against, Measured};

/// A sensor of the black room: where, facing where, which group.
#[derive(Debug, Clone, Serialize)]
pub struct Sensor {
    pub group: &'static str,
    pub p: [f64; 3],
    pub n: [f64; 3],
}

/// The sensors, for the demo's upper window (x 0.1–3.35 m, z 2.1–2.7 m on the façade y = 0,
/// the room toward +y): the work plane (0.8 m, facing up) 0.5–4 m deep; facing the window at
/// its centre height 0.5–3 m (one off axis and lower); the ceiling 5 cm below it (facing
/// down) 0.05–1 m from the façade, where the renderer's source sampling is weakest.
pub fn sensors() -> Vec<Sensor> {
    let xc = 1.725;
    let mut s = Vec::new();
    for y in [0.5, 1.0, 1.5, 2.0, 3.0, 4.0] {
        s.push(Sensor { group: "workplane", p: [xc, y, 0.8], n: [0.0, 0.0, 1.0] });
    }
    for y in [0.5, 1.0, 2.0, 3.0] {
        s.push(Sensor { group: "facing", p: [xc, y, 2.4], n: [0.0, -1.0, 0.0] });
    }
    s.push(Sensor { group: "facing", p: [0.6, 1.0, 2.0], n: [0.0, -1.0, 0.0] });
    for y in [0.05, 0.1, 0.3, 1.0] {
        s.push(Sensor { group: "ceiling", p: [xc, y, 2.85], n: [0.0, 0.0, -1.0] });
    }
    s
}

/// The sensors of a run: [`sensors`], or with `grid` = Some(h) a realistic set (the work
/// plane at 0.8 m on an h-spaced grid, h/2 from the walls, in place of the six on the axis,
/// plus the facing and ceiling sensors), where the fixed costs of a run weigh less.
pub fn sensor_set(grid: Option<f64>) -> Vec<Sensor> {
    let Some(h) = grid else { return sensors() };
    let room = Room { ceiling: 0.0, walls: 0.0, floor: 0.0, ..Room::leso() };
    let g = crate::scene::Grid::work_plane(&room, 0.8, h, 0.5 * h);
    let mut s: Vec<Sensor> = g.points().into_iter().map(|p| Sensor { group: "workplane", p, n: g.normal }).collect();
    s.extend(sensors().into_iter().filter(|x| x.group != "workplane"));
    s
}

/// Radiance (W/sr/m²) of the uniform sky: 10, i.e. 1 790 cd/m² over every exterior direction.
pub const UNIFORM_L: f64 = 10.0;

/// The skies of the part: `uniform`, `clear` (CIE clear with sun, equinox noon, Lausanne),
/// `overcast`.
pub const SKIES: [&str; 3] = ["uniform", "clear", "overcast"];

fn sky_of(key: &str) -> anyhow::Result<SkySpec> {
    Ok(match key {
        "uniform" => SkySpec::Text(format!(
            "# a uniform sky and ground of radiance {l}\nvoid glow uniform_glow\n0\n0\n4 {l} {l} {l} 0\n\n\
             uniform_glow source sky\n0\n0\n4 0 0 1 180\n\nuniform_glow source ground\n0\n0\n4 0 0 -1 180\n",
            l = UNIFORM_L
        )),
        "clear" => SkySpec::Gensky(crate::demo::sky(3, 20)),
        "overcast" => SkySpec::Gensky(Gensky::new(3, 20, 12.0, crate::radiance::gensky::Site::LAUSANNE, SkyType::Overcast)),
        _ => return Err(anyhow!("unknown sky `{key}` of the direct part (expected one of {SKIES:?})")),
    })
}

/// The black room with the CFS window under `sky`.
pub fn spec(sky_key: &str) -> anyhow::Result<SceneSpec> {
    Ok(SceneSpec {
        key: match sky_key {
            "uniform" => "direct-uniform",
            "clear" => "direct-clear",
            _ => "direct-overcast",
        },
        label: format!("Black room, the office's upper window only (synthetic Lumitop-like CFS), {sky_key} sky; exact reference"),
        room: Room { ceiling: 0.0, walls: 0.0, floor: 0.0, ..Room::leso() },
        lower: None,
        upper: crate::demo::upper_window(Pane::Open),
        sky: sky_of(sky_key)?,
        cfs_only: true,
    })
}

/// The exact direct illuminance (lux) at the sensors through `m` under `light`, and the
/// largest relative change of the quadrature at its last doubling.
pub fn exact_lux(spec: &SceneSpec, m: &Matrix, light: &Daylight, sensors: &[Sensor], q: exact::Quadrature) -> anyhow::Result<(Vec<f64>, f64)> {
    let w = exact::Window::new(&spec.upper.vertices(), [0.0, 0.0, 1.0])?;
    let em = exact::Emitter::matrix_window(w, m, light, SunSpread::Column);
    let mut change: f64 = 0.0;
    let v = sensors
        .iter()
        .map(|s| {
            let c = em.irradiance_converged(s.p, s.n, q);
            change = change.max(c.change);
            crate::picture::EFFICACY * c.value
        })
        .collect();
    Ok((v, change))
}

/// The daylight of a sky as the reference reads it.
pub fn daylight(engine: &Engine, sky: &SkySpec) -> anyhow::Result<Daylight> {
    Ok(match sky {
        SkySpec::Text(_) => Daylight::uniform(UNIFORM_L),
        SkySpec::Gensky(g) => Daylight::parse(&g.run(engine)?.text, "gensky")?,
    })
}

/// Illuminance (lux) from rtrace at the sensors; `seed` dummy rays first give a distinct
/// stream under `-u-` (see [`methods::illuminance`]).
pub fn sensor_lux(engine: &Engine, built: &crate::scene::Built, sensors: &[Sensor], opts: &crate::radiance::RenderOptions, seed: usize) -> anyhow::Result<Vec<f64>> {
    let mut rays: Vec<Ray> = (0..seed * 7).map(|_| Ray::new(sensors[0].p, sensors[0].n)).collect();
    rays.extend(sensors.iter().map(|s| Ray::new(s.p, s.n)));
    let mut rt = Rtrace::new(&built.octree).options(opts.clone()).irradiance(true).cwd(&built.dir);
    for s in &built.search {
        rt = rt.search(s.clone());
    }
    let v = rt.run(engine, &rays)?;
    let vals: Vec<f64> = v[seed * 7..].iter().map(|c| crate::picture::luminance64([c[0] as f64, c[1] as f64, c[2] as f64])).collect();
    if vals.iter().any(|x| !x.is_finite()) {
        return Err(anyhow!("rtrace returned a non-finite illuminance"));
    }
    Ok(vals)
}

/// The methods and their ladders for the direct part.
pub fn methods(cfg: &Config) -> Vec<(Method, Vec<Setting>)> {
    let mut m: Vec<(Method, Vec<Setting>)> = vec![(Method::BsdfMaterial, cfg.direct_ads.iter().map(|&ad| Setting { samples: None, ad }).collect())];
    // Each basis in both output forms (plain polygon r=p, cell-mean r=c).
    for cell_mean in [false, true] {
        for &b in &cfg.direct_bases {
            // mkillum's output is a light source: -ab 0, -ad does not matter (recorded as 0).
            m.push((Method::Mkillum { basis: b, interp: false, cell_mean }, cfg.direct_s.iter().map(|&s| Setting { samples: Some(s), ad: 0 }).collect()));
        }
    }
    if !cfg.direct_workaround.is_empty() {
        m.push((Method::Workaround { directions: 145 }, cfg.direct_workaround.iter().map(|&s| Setting { samples: Some(s), ad: 0 }).collect()));
    }
    m
}

/// Number of progress steps of the part.
pub fn steps(cfg: &Config) -> usize {
    cfg.direct_skies.len() * (1 + methods(cfg).iter().map(|(_, s)| s.len()).sum::<usize>())
}

/// Runs the part: one [`SceneResult`] per sky.
pub(super) fn run(ctx: &Ctx, cfg: &Config, epfl: &Matrix, pr: &Progress) -> anyhow::Result<Vec<SceneResult>> {
    let sensors = sensor_set(cfg.direct_grid);
    let mut out = Vec::new();
    for sky_key in &cfg.direct_skies {
        let t0 = Instant::now();
        let spec = spec(sky_key)?;
        let key = spec.key;
        pr.step(format!("{key}: exact reference"));
        let (reference, through_basis) = exact_reference(ctx, cfg, &spec, epfl, &sensors)?;
        pr.done();
        let against = Against {
            scene: key,
            kind: "exact",
            values: &reference.values,
            noise: reference.noise_of_mean,
            mean_lum: None,
            radiosity: None,
        };
        let sky = Sky { ctx, cfg, spec: &spec, sensors: &sensors, through_basis: &through_basis, against: &against, pr };
        let mut rows = Vec::new();
        for (method, settings) in methods(cfg) {
            method_rows(&sky, &method, &settings, &mut rows)?;
        }
        out.push(SceneResult::finished(key, &spec.label, reference, rows, t0));
    }
    Ok(out)
}

/// The exact answer at the sensors through the EPFL sample, and through each basis's own
/// file its error against it (the basis's share of a method's error).
fn exact_reference(ctx: &Ctx, cfg: &Config, spec: &SceneSpec, epfl: &Matrix, sensors: &[Sensor]) -> anyhow::Result<(Reference, Vec<(OutputBasis, f64)>)> {
    let engine = ctx.engine;
    let ((values, change), rc) = metrics::measure(|| -> anyhow::Result<_> {
        let light = daylight(engine, &spec.sky)?;
        exact_lux(spec, epfl, &light, sensors, cfg.direct_quadrature())
    })?;
    let mut through_basis: Vec<(OutputBasis, f64)> = Vec::new();
    for &b in &cfg.direct_bases {
        let m = exact::direct::front_matrix(ctx.xml(b)?)?;
        let light = daylight(engine, &spec.sky)?;
        let (v, _) = exact_lux(spec, &m, &light, sensors, cfg.direct_quadrature())?;
        through_basis.push((b, metrics::rmse_rel(&v, &values)));
    }
    let reference = Reference {
        kind: "exact".into(),
        method: "view-factor integral of the EPFL 145×1297 matrix's emission (src/reference)".into(),
        ab: 0,
        ad: 0,
        runs: 1,
        wall_s: rc.wall_s,
        cpu_s: rc.cpu_s,
        mean_lux: metrics::mean(&values),
        noise_per_run: change,
        noise_of_mean: change,
        points: values.len(),
        values,
        mean_lum: None,
        lum_noise_of_mean: None,
    };
    Ok((reference, through_basis))
}

/// What the rows of one sky use.
struct Sky<'a> {
    ctx: &'a Ctx<'a>,
    cfg: &'a Config,
    spec: &'a SceneSpec,
    sensors: &'a [Sensor],
    /// Each basis's share of the error (see [`exact_reference`]).
    through_basis: &'a [(OutputBasis, f64)],
    against: &'a Against<'a>,
    pr: &'a Progress,
}

/// The rows of one method, one per setting of its ladder.
fn method_rows(sky: &Sky, method: &Method, settings: &[Setting], rows: &mut Vec<Row>) -> anyhow::Result<()> {
    let (ctx, cfg, spec, sensors, pr) = (sky.ctx, sky.cfg, sky.spec, sky.sensors, sky.pr);
    let key = spec.key;
    let sdir = ctx.work.join(key);
    let mut shared: Option<methods::Prepared> = None;
    for (k, st) in settings.iter().enumerate() {
        pr.step(format!("{key}: {} {}", method.key(), st.label()));
        let dir = sdir.join(format!("{}_{k}", method.key()));
        let prep = match (method, &shared) {
            (Method::BsdfMaterial, Some(p)) => methods::Prepared { built: p.built.clone(), cost: p.cost, ab: p.ab },
            _ => methods::prepare(ctx, spec, method, st.samples, &dir)?,
        };
        // The BSDF material needs two bounces (sensor → pane → sky glow); the
        // light-source outputs none: rtrace's defaults otherwise (-ds 0.2 -dj 0).
        let ab = if matches!(method, Method::BsdfMaterial) { 2 } else { 0 };
        let mut o = methods::grid_options(ab, st.ad.max(1));
        o.ds = cfg.grid_ds.or(o.ds);
        let (e, gc) = metrics::measure(|| sensor_lux(ctx.engine, &prep.built, sensors, &o, 2))?;
        let basis_error = match method {
            Method::Mkillum { basis, .. } => sky.through_basis.iter().find(|x| x.0 == *basis).map_or(f64::NAN, |x| x.1),
            // the EPFL file itself
            _ => 0.0,
        };
        let m = Measured {
            method,
            setting: st,
            prep: &prep,
            ab,
            grid_cost: gc,
            extra: Cost::default(),
            values: &e,
            render: None,
            auto_target: None,
            basis_error: Some(basis_error),
        };
        rows.push(rows::row(&m, sky.against));
        if matches!(method, Method::BsdfMaterial) && shared.is_none() {
            shared = Some(prep);
        } else if !matches!(method, Method::BsdfMaterial) {
            let _ = std::fs::remove_dir_all(&dir);
        }
        pr.done();
    }
    Ok(())
}
