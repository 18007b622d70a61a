//! One row of the study from what a run measured (the same for every part), and what the
//! rows of a scene give together: the Pareto front, the time ratios, the workaround's bias.

use super::*;

/// What one run of a method measured.
pub(super) struct Measured<'a> {
    pub method: &'a Method,
    pub setting: &'a Setting,
    pub prep: &'a methods::Prepared,
    /// Ambient bounces of the grid run.
    pub ab: u32,
    pub grid_cost: Cost,
    /// Cost outside the scene and the grid (auto's analysis and pilot).
    pub extra: Cost,
    /// Illuminance (lux) at the sensors.
    pub values: &'a [f64],
    /// Mean luminance of the picture and its cost, if one was rendered.
    pub render: Option<(f64, Cost)>,
    /// The target, for auto's rows.
    pub auto_target: Option<f64>,
    /// Direct part: the error of the exact answer through the method's own file.
    pub basis_error: Option<f64>,
}

/// What the rows of a scene are judged against.
pub(super) struct Against<'a> {
    pub scene: &'a str,
    /// `exact` or `converged` (see [`Row::reference`]).
    pub kind: &'static str,
    pub values: &'a [f64],
    pub noise: f64,
    /// The reference picture's mean luminance.
    pub mean_lum: Option<f64>,
    /// The radiosity solution at the sensors.
    pub radiosity: Option<&'a [f64]>,
}

pub(super) fn row(m: &Measured, r: &Against) -> Row {
    let (method, st, prep, e) = (m.method, m.setting, m.prep, m.values);
    let (basis, interp) = match method {
        Method::Mkillum { basis, interp, .. } => (Some(methods::basis_key(*basis).to_string()), *interp),
        Method::BsdfMaterial | Method::Workaround { .. } => (Some("epfl".to_string()), false),
        Method::Closed => (None, false),
    };
    let total = prep.cost + m.grid_cost + m.extra;
    let target = m.auto_target;
    Row {
        scene: r.scene.into(),
        method: if target.is_some() { "auto".into() } else { method.key() },
        label: if target.is_some() { format!("auto ({})", method.label()) } else { method.label() },
        setting: st.label(),
        basis,
        samples: st.samples,
        ab: m.ab,
        ad: st.ad,
        interp,
        output: method.output().map(str::to_string),
        prepare_wall_s: prep.cost.wall_s + m.extra.wall_s,
        prepare_cpu_s: prep.cost.cpu_s + m.extra.cpu_s,
        grid_wall_s: m.grid_cost.wall_s,
        grid_cpu_s: m.grid_cost.cpu_s,
        wall_s: total.wall_s,
        cpu_s: total.cpu_s,
        rmse_rel: metrics::rmse_rel(e, r.values),
        mean_rel_err: metrics::mean_rel_err(e, r.values),
        mean_lux: metrics::mean(e),
        render_wall_s: m.render.map(|x| x.1.wall_s),
        render_cpu_s: m.render.map(|x| x.1.cpu_s),
        mean_lum: m.render.map(|x| x.0),
        mean_lum_rel_err: match (m.render, r.mean_lum) {
            (Some((l, _)), Some(rl)) if rl > 0.0 => Some((l - rl) / rl),
            _ => None,
        },
        pareto: false,
        auto_target: target,
        note: scene_run::mkillum_warnings(&prep.built),
        reference: r.kind.into(),
        reference_noise: r.noise,
        block: method.block().map(str::to_string),
        basis_error: m.basis_error,
        rmse_rel_radiosity: r.radiosity.map(|x| metrics::rmse_rel(e, x)),
        mean_rel_err_radiosity: r.radiosity.map(|x| metrics::mean_rel_err(e, x)),
    }
}

/// Marks the Pareto front (time, error) of `rows`; the time ratios and the bias of the
/// upstream workaround's longest run.
pub(super) fn finish(rows: &mut [Row]) -> (Vec<Ratio>, Option<(f64, f64)>) {
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.wall_s, r.rmse_rel)).collect();
    for i in metrics::pareto_front(&pts) {
        rows[i].pareto = true;
    }
    let ratios = scene_run::ratios(rows);
    let workaround_bias = rows
        .iter()
        .filter(|r| r.method == "upstream-workaround")
        .max_by(|a, b| a.wall_s.total_cmp(&b.wall_s))
        .map(|r| (r.mean_rel_err, r.rmse_rel));
    (ratios, workaround_bias)
}
