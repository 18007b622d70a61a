//! A study's results: rows per method and setting, the reference, ratios, and their JSON
//! and text forms.

use super::*;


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
    /// mkillum's output form: `p` (plain polygon, `r=p`) or `c` (cell-mean, `r=c`); None
    /// for the other methods.
    pub output: Option<String>,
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
    /// What the errors are against: `exact` (computed without the renderer, src/reference)
    /// or `converged` (the BSDF material at high settings, two runs).
    pub reference: String,
    /// The reference's own error: relative RMS noise of the two-run mean (`converged`), or
    /// the largest relative change of the view-factor quadrature at its last doubling
    /// (`exact`).
    pub reference_noise: f64,
    /// The transmission block of the BSDF file the method computes from.
    pub block: Option<String>,
    /// Direct part: the RMS error of the exact answer computed through this method's own
    /// file (its basis) against the exact answer of the EPFL sample: what the basis costs
    /// before any rendering; the rest of `rmse_rel` is the renderer's.
    pub basis_error: Option<f64>,
    /// Office / simple scene: the errors against the radiosity solution (`reference::radiosity`),
    /// the exact interreflected answer, beside those against the converged BSDF material.
    pub rmse_rel_radiosity: Option<f64>,
    pub mean_rel_err_radiosity: Option<f64>,
}

/// The radiosity reference of a box-room scene: cells of `h` m, the windows' emission from
/// their matrix (the CFS's `Transmission Front`, EPFL file) and glass under the same sky.
#[derive(Debug, Clone, Serialize)]
pub struct RadiosityRef {
    pub h: f64,
    pub wall_s: f64,
    pub mean_lux: f64,
    pub values: Vec<f64>,
    /// The converged BSDF-material reference against it: how much of a method's "error"
    /// against that reference is the reference's own (it converges from below).
    pub bsdf_reference_rmse: f64,
    pub bsdf_reference_mean_err: f64,
}

/// The reference of a scene.
#[derive(Debug, Clone, Serialize)]
pub struct Reference {
    /// `exact` or `converged` (see [`Row::reference`]).
    pub kind: String,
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
    /// seconds / the upstream workaround's seconds (None if either did not reach it, or the
    /// run has no workaround row).
    pub ratio_workaround: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SceneResult {
    pub key: String,
    pub label: String,
    pub grid_points: usize,
    pub reference: Reference,
    pub rows: Vec<Row>,
    pub ratios: Vec<Ratio>,
    /// The same against the radiosity reference (the scenes that have one).
    pub ratios_radiosity: Vec<Ratio>,
    pub auto: Vec<auto::Decision>,
    /// The workaround's bias: its signed mean error at its most converged setting, and that
    /// setting's RMS error.
    pub workaround_bias: Option<(f64, f64)>,
    pub radiosity: Option<RadiosityRef>,
    pub seconds: f64,
}

impl SceneResult {
    /// A scene's result from its rows (their Pareto front and time ratios marked here),
    /// `t0` when the scene began; no radiosity reference and no auto decisions yet.
    pub(super) fn finished(key: &str, label: &str, reference: Reference, mut rows: Vec<Row>, t0: Instant) -> SceneResult {
        let (ratios, workaround_bias) = rows::finish(&mut rows);
        SceneResult {
            key: key.into(),
            label: label.into(),
            grid_points: reference.values.len(),
            reference,
            rows,
            ratios,
            ratios_radiosity: Vec::new(),
            auto: Vec::new(),
            workaround_bias,
            radiosity: None,
            seconds: t0.elapsed().as_secs_f64(),
        }
    }
}

/// Everything a run produced.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub config: Config,
    /// Office / simple scene: each method's pictures against the exact picture.
    pub pictures: Vec<pictures::ScenePictures>,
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


/// The summary printed by the CLI.
pub fn summary_text(s: &Study) -> String {
    let mut t = String::new();
    use std::fmt::Write as _;
    for sc in &s.scenes {
        if sc.reference.kind == "exact" {
            let _ = writeln!(t, "{}: reference exact ({}), mean {:.0} lx, quadrature change {:.1e}", sc.key, sc.reference.method, sc.reference.mean_lux, sc.reference.noise_of_mean);
        } else {
            let _ = writeln!(t, "{}: reference {} -ab {} -ad {} (2 runs), mean {:.0} lx, noise of the mean {:.2} % (one run {:.2} %)", sc.key, sc.reference.method, sc.reference.ab, sc.reference.ad, sc.reference.mean_lux, 100.0 * sc.reference.noise_of_mean, 100.0 * sc.reference.noise_per_run);
        }
        if let Some(x) = &sc.radiosity {
            let _ = writeln!(t, "  radiosity reference (cells {} m, {:.1} s): mean {:.0} lx; the BSDF-material reference against it: RMS {:.2} %, mean {:+.2} %", x.h, x.wall_s, x.mean_lux, 100.0 * x.bsdf_reference_rmse, 100.0 * x.bsdf_reference_mean_err);
        }
        for r in &sc.rows {
            let _ = writeln!(t, "  {:<22} {:<18} {:>8.2} s wall {:>8.2} s cpu  rmse {:>6.2} %  mean {:>+6.2} %{}{}{}", r.method, r.setting, r.wall_s, r.cpu_s, 100.0 * r.rmse_rel, 100.0 * r.mean_rel_err, r.basis_error.filter(|e| *e > 0.0).map(|e| format!("  (basis alone {:.2} %)", 100.0 * e)).unwrap_or_default(), if r.pareto { "  *front" } else { "" }, r.mean_lum_rel_err.map(|e| format!("  picture mean {:+.2} %", 100.0 * e)).unwrap_or_default());
            if let (Some(a), Some(b)) = (r.rmse_rel_radiosity, r.mean_rel_err_radiosity) {
                let _ = writeln!(t, "  {:<22} {:<18} against radiosity: rmse {:>6.2} %  mean {:>+6.2} %", "", "", 100.0 * a, 100.0 * b);
            }
        }
        let against = |q: &Ratio| if sc.ratios_radiosity.iter().any(|x| std::ptr::eq(x, q)) { " (vs radiosity)" } else { "" };
        for q in sc.ratios.iter().chain(&sc.ratios_radiosity) {
            let _ = writeln!(t, "  time to {:.0} %{}: {:<22} {}", q.target * 100.0, against(q), q.method, time_to(q));
        }
        for d in &sc.auto {
            let _ = writeln!(t, "  auto {:.0} %: basis {:?} s={} -ad {}, predicted basis error {:.2} %, stated noise {:.2} %, CFS share {:.2}", d.target * 100.0, d.basis, d.samples, d.ad, 100.0 * d.predicted_basis_error, 100.0 * d.stated_noise, d.cfs_share);
        }
    }
    for sp in &s.pictures {
        let _ = writeln!(t, "pictures {} {}×{} against the exact picture ({:.1} s):", sp.scene, sp.width, sp.height, sp.reference_wall_s);
        for r in &sp.rows {
            let _ = writeln!(t, "  {:<22} {:<44} {:>8.2} s wall  RMS {:>6.2} %  mean {:>+6.2} %", r.method, r.setting, r.wall_s, 100.0 * r.picture_rmse_rel, 100.0 * r.picture_mean_rel_err);
        }
        for q in sp.ratios.iter().filter(|q| q.method.starts_with("mkillum")) {
            let _ = writeln!(t, "  time to {:.0} %: {:<22} {}", q.target * 100.0, q.method, time_to(q));
        }
    }
    for sw in &s.sweep {
        let _ = writeln!(t, "sweep {}: work plane largest jump {:.3} of peak (at {:.2}°), mean {:.3}; ceiling largest jump {:.3} (at {:.2}°)", sw.method, sw.max_jump_rel, sw.at_deg, sw.max_mean_jump_rel, sw.ceiling_max_jump_rel, sw.ceiling_at_deg);
    }
    let _ = writeln!(t, "total {:.1} s", s.total_seconds);
    t
}

/// "11.50 s (interpolated), 1.76 × BSDF material, 0.57 × upstream workaround".
fn time_to(q: &Ratio) -> String {
    let w = q.ratio_workaround.map(|r| format!(", {r:.2} × upstream workaround")).unwrap_or_default();
    match (q.seconds, q.ratio) {
        (Some(x), Some(r)) => format!("{x:.2} s ({}), {r:.2} × BSDF material{w}", q.how.unwrap_or("")),
        (Some(x), None) => format!("{x:.2} s ({}), BSDF material did not reach it{w}", q.how.unwrap_or("")),
        _ => "not reached".into(),
    }
}

/// JSON of the study (also written as study.json).
pub fn to_json(s: &Study) -> Value {
    serde_json::to_value(s).unwrap_or_else(|e| json!({"error": e.to_string()}))
}
