//! Where methods fail, in numbers: how each basis smears a sharp sun, how the light jumps
//! when the sun crosses a patch boundary (patch-constant against x=i), grazing exit angles
//! (ours and the upstream workaround against the analytic answer), noisy near-grazing data,
//! and how much the sun (against the sky alone) asks of the basis.

use std::fmt::Write as _;

use anyhow::Context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::auto::{self, Incoming};
use super::methods::{self, Ctx, Method, basis_key};
use crate::basis::angles_to_vec;
use crate::bsdf::Matrix;
use crate::iea21::synth::{self, Kind, SynthParams};
use crate::iea21::{self, ConvertOptions, OutputBasis, ReadOptions};
use crate::radiance::RenderOptions;
use crate::scene::{BuildOptions, Grid, MkillumSettings, Pane, Room, Scene, Window};

pub const BASES: [OutputBasis; 3] = [OutputBasis::KlemsFull, OutputBasis::Tregenza, OutputBasis::Epfl];

/// A synthetic sample converted in memory (EPFL 145 × 1297). `noise`: (seed, relative,
/// additive in units of τ/π) added to samples with θ2 < 110° (outgoing more than 70° from the
/// normal), negatives kept.
pub fn synth_matrix(kind: Kind, params: &SynthParams, noise: Option<(u64, f64, f64)>) -> anyhow::Result<Matrix> {
    let mut rng = ChaCha8Rng::seed_from_u64(noise.map_or(0, |n| n.0));
    let tau = params.tau.unwrap_or(kind.default_tau());
    let mut files = Vec::new();
    for inc in synth::incidences_for(0) {
        let data = synth::samples(kind, params, inc.theta1, inc.phi1)?;
        let mut t = format!("#theta_1: {}\n#phi_1: {}\n#Isym = 0\n", inc.theta1, inc.phi1);
        for (p2, t2, mut v) in data {
            if let Some((_, rel, add)) = noise
                && t2 < 110.0
            {
                let g1: f64 = gauss(&mut rng);
                let g2: f64 = gauss(&mut rng);
                v = v * (1.0 + rel * g1) + add * tau / std::f64::consts::PI * g2;
            }
            let _ = writeln!(t, "{p2}\t{t2}\t{v:e}");
        }
        let name = format!("synthetic t{} p{}", inc.theta1, inc.phi1);
        files.push(iea21::reader::parse(t.as_bytes(), &name, &ReadOptions { clamp_negative: false })?);
    }
    let (f, _) = iea21::convert_measured(&files, &ConvertOptions::default())?;
    Ok(f.components[0].matrix.clone())
}

fn gauss<R: Rng>(r: &mut R) -> f64 {
    let (u1, u2): (f64, f64) = (r.r#gen::<f64>().max(1e-300), r.r#gen::<f64>());
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    ((a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (n(a) * n(b))).clamp(-1.0, 1.0).acos().to_degrees()
}

#[derive(Debug, Clone, Serialize)]
pub struct SmearRow {
    pub sample: String,
    pub sigma_deg: f64,
    pub basis: String,
    pub sun_theta_deg: f64,
    pub sun_phi_deg: f64,
    /// Angle between the centroid of the emitted flux and the analytic lobe axis.
    pub centroid_offset_deg: f64,
    /// RMS angle of the emitted flux about the analytic axis (analytic: σ√2).
    pub rms_spread_deg: f64,
    pub analytic_rms_deg: f64,
    /// Share of the emitted flux within 5° of the analytic axis (analytic: 1 − e^(−25/2σ²)).
    pub within_5deg: f64,
    pub analytic_within_5deg: f64,
}

/// Smear of a sharp sun through each basis (patch-constant, as the matrix is).
pub fn smear(suns: &[(f64, f64)]) -> anyhow::Result<Vec<SmearRow>> {
    let mut out = Vec::new();
    for (kind, sigma, name) in [
        (Kind::Redirect, 1.5, "redirecting, lobe σ = 1.5°"),
        (Kind::Clear, 0.5, "near-specular clear pane, σ = 0.5°"),
    ] {
        let epfl = synth_matrix(kind, &SynthParams { sigma: Some(sigma), ..Default::default() }, None)?;
        for b in BASES {
            let m = auto::in_basis(&epfl, b);
            let omega = m.rows.proj_solid_angles();
            for &(t, p) in suns {
                let prop = angles_to_vec(t, p);
                let axis = match kind {
                    Kind::Redirect => [prop[0], prop[1].abs(), prop[2]],
                    _ => prop,
                };
                let Some(col) = m.cols.patch_of(prop) else { continue };
                let mut c = [0.0; 3];
                let (mut tot, mut s2, mut w5) = (0.0, 0.0, 0.0);
                for (o, &om) in omega.iter().enumerate().take(m.nout()) {
                    let fl = m.get(o, col).max(0.0) * om;
                    if fl == 0.0 {
                        continue;
                    }
                    // the flux of a patch spread over it: 16 points uniform in projected solid angle
                    for k in 0..16 {
                        let d = m.rows.sample(o, ((k / 4) as f64 + 0.5) / 4.0, ((k % 4) as f64 + 0.5) / 4.0);
                        let a = angle(d, axis);
                        let f = fl / 16.0;
                        for (cj, dj) in c.iter_mut().zip(d) {
                            *cj += f * dj;
                        }
                        tot += f;
                        s2 += f * a * a;
                        if a <= 5.0 {
                            w5 += f;
                        }
                    }
                }
                if tot <= 0.0 {
                    continue;
                }
                out.push(SmearRow {
                    sample: name.into(),
                    sigma_deg: sigma,
                    basis: basis_key(b).into(),
                    sun_theta_deg: t,
                    sun_phi_deg: p,
                    centroid_offset_deg: angle(c, axis),
                    rms_spread_deg: (s2 / tot).sqrt(),
                    analytic_rms_deg: sigma * 2f64.sqrt(),
                    within_5deg: w5 / tot,
                    analytic_within_5deg: 1.0 - (-25.0 / (2.0 * sigma * sigma)).exp(),
                });
            }
        }
    }
    Ok(out)
}

#[derive(Debug, Clone, Serialize)]
pub struct SweepSeries {
    pub method: String,
    pub azimuths_deg: Vec<f64>,
    pub mean_lux: Vec<f64>,
    /// Largest change of any sensor between consecutive 0.5° steps, relative to the grid's
    /// largest value.
    pub max_jump_rel: f64,
    /// Largest change of the mean between consecutive steps, relative to the mean.
    pub max_mean_jump_rel: f64,
    /// The azimuth step where the largest jump happens.
    pub at_deg: f64,
    /// The same on the ceiling (sensors 5 mm under it, facing down), where the redirected
    /// lobe lands.
    pub ceiling_max_jump_rel: f64,
    pub ceiling_at_deg: f64,
    pub ceiling_mean_lux: Vec<f64>,
    pub seconds: f64,
    /// Steps where mkillum could not sample the sun explicitly (its warning).
    pub steps_without_explicit_sun: usize,
}

/// Sun direction (toward it) for altitude and azimuth (degrees west of south), world frame.
pub fn sun_vector(alt: f64, az: f64) -> [f64; 3] {
    let (a, z) = (alt.to_radians(), az.to_radians());
    [-z.sin() * a.cos(), -z.cos() * a.cos(), a.sin()]
}

/// The azimuth nearest `start` where the sun's incident patch in `cols` changes.
pub fn boundary_azimuth(cols: &crate::basis::Basis, alt: f64, start: f64) -> f64 {
    let frame = auto::window_frame();
    let patch = |az: f64| {
        let s = sun_vector(alt, az);
        cols.patch_of(frame.to_local([-s[0], -s[1], -s[2]]))
    };
    let mut az = start;
    let p0 = patch(az);
    while az < start + 40.0 {
        az += 0.01;
        if patch(az) != p0 {
            return az;
        }
    }
    start
}

/// The sun sweeping in 0.5° steps over the office (gensky -ang, clear sky with glows),
/// for each method. The window's own light is isolated: work-plane illuminance with the
/// direct calculation only (-ab 0, deterministic) minus the same scene with the CFS left out
/// (which removes the sun patch of the lower glazing); mkillum with -u- so that its sky
/// sampling repeats from step to step.
pub fn sweep(
    ctx: &Ctx,
    methods: &[(OutputBasis, bool)],
    alt: f64,
    azimuths: &[f64],
    spacing: f64,
    progress: &dyn Fn(),
) -> anyhow::Result<Vec<SweepSeries>> {
    let room = Room::leso();
    let grid = Grid::work_plane(&room, 0.8, spacing, 0.5);
    let ceiling = Grid::ceiling(&room, spacing, 0.5);
    let ab0 = RenderOptions { ab: Some(0), ..Default::default() };
    let sky_text = |az: f64| sweep_sky(ctx, alt, az);
    // the scene without the CFS, per azimuth
    let mut closed: Vec<Vec<f64>> = Vec::new();
    let mut closed_c: Vec<Vec<f64>> = Vec::new();
    for (k, &az) in azimuths.iter().enumerate() {
        let scene = Scene::new().room(room.clone()).window(crate::demo::lower_window()).add_text("sky", &sky_text(az)?);
        let dir = ctx.work.join(format!("sweep_closed_{k}"));
        let built = scene.build(ctx.engine, &dir, &BuildOptions::default())?;
        closed.push(methods::illuminance(ctx.engine, &built, &grid, &ab0, 0)?);
        closed_c.push(methods::illuminance(ctx.engine, &built, &ceiling, &ab0, 0)?);
        let _ = std::fs::remove_dir_all(&dir);
    }
    let mut out = Vec::new();
    for &(b, interp) in methods {
        let t0 = std::time::Instant::now();
        let mut vals: Vec<Vec<f64>> = Vec::new();
        let mut cvals: Vec<Vec<f64>> = Vec::new();
        let mut rays_only = 0;
        for (k, &az) in azimuths.iter().enumerate() {
            let settings = MkillumSettings {
                samples: 64,
                lights: true,
                up: "+Z".into(),
                extra: if interp { vec!["x=i".into()] } else { Vec::new() },
            };
            let scene = Scene::new()
                .room(room.clone())
                .window(crate::demo::lower_window())
                .window(crate::demo::upper_window(Pane::Cfs { xml: ctx.xml(b)?.to_path_buf(), settings }))
                .add_text("sky", &sky_text(az)?);
            let bo = BuildOptions {
                mkillum: Some(ctx.mkillum.clone()),
                mkillum_options: RenderOptions { ab: Some(0), uncorrelated: Some(false), ..Default::default() },
                ..Default::default()
            };
            let dir = ctx.work.join(format!("sweep_{}{}_{k}", basis_key(b), if interp { "_xi" } else { "" }));
            let built = scene.build(ctx.engine, &dir, &bo)?;
            // Any mkillum warning here means light it could not attribute to a source (the sample
            // file has one block, so no block warning applies).
            if built.mkillum_log.iter().any(|(_, l)| l.contains("warning")) {
                rays_only += 1;
            }
            let e = methods::illuminance(ctx.engine, &built, &grid, &ab0, 0)?;
            vals.push(e.iter().zip(&closed[k]).map(|(a, c)| a - c).collect());
            let e = methods::illuminance(ctx.engine, &built, &ceiling, &ab0, 0)?;
            cvals.push(e.iter().zip(&closed_c[k]).map(|(a, c)| a - c).collect());
            let _ = std::fs::remove_dir_all(&dir);
            progress();
        }
        let (jump, mjump, at) = jumps(&vals, azimuths);
        let (cjump, _, cat) = jumps(&cvals, azimuths);
        out.push(SweepSeries {
            ceiling_max_jump_rel: cjump,
            ceiling_at_deg: cat,
            ceiling_mean_lux: cvals.iter().map(|v| super::metrics::mean(v)).collect(),
            method: Method::Mkillum { basis: b, interp, cell_mean: false }.key(),
            azimuths_deg: azimuths.to_vec(),
            mean_lux: vals.iter().map(|v| super::metrics::mean(v)).collect(),
            max_jump_rel: jump,
            max_mean_jump_rel: mjump,
            at_deg: at,
            seconds: t0.elapsed().as_secs_f64(),
            steps_without_explicit_sun: rays_only,
        });
    }
    Ok(out)
}

/// `gensky -ang ALT AZ +s` as scene text.
fn sweep_sky(ctx: &Ctx, alt: f64, az: f64) -> anyhow::Result<String> {
    let o = crate::radiance::Run::new(ctx.engine, "gensky")
        .args(["-ang".to_string(), alt.to_string(), az.to_string(), "+s".to_string()])
        .output(None)?;
    let sky = crate::radiance::gensky::parse_sky(String::from_utf8_lossy(&o.stdout).into_owned());
    Ok(Scene::sky_text(&sky))
}

/// The largest jump of any sensor between consecutive azimuths (relative to the peak of the
/// two), where it is, and the largest relative change of the mean.
fn jumps(vals: &[Vec<f64>], azimuths: &[f64]) -> (f64, f64, f64) {
    let (mut jump, mut mjump, mut at) = (0.0f64, 0.0f64, f64::NAN);
    for k in 1..vals.len() {
        let peak = vals[k - 1].iter().chain(&vals[k]).fold(0.0f64, |a, b| a.max(*b));
        let j = vals[k].iter().zip(&vals[k - 1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / peak.max(1e-9);
        let (m1, m0) = (super::metrics::mean(&vals[k]), super::metrics::mean(&vals[k - 1]));
        let mj = (m1 - m0).abs() / m0.abs().max(1e-9);
        if j > jump {
            jump = j;
            at = 0.5 * (azimuths[k] + azimuths[k - 1]);
        }
        mjump = mjump.max(mj);
    }
    (jump, mjump, at)
}

#[derive(Debug, Clone, Serialize)]
pub struct GrazingRow {
    pub method: String,
    /// Sensor distance from the façade (m); the window is seen at exit angles near 90° from
    /// the sensors closest to it.
    pub y_m: Vec<f64>,
    /// Exit angle (from the window normal) toward the sensor, from the window's centre.
    pub exit_deg: Vec<f64>,
    pub ratio: Vec<f64>,
}

/// Analytic illuminance at `p` (facing up) from a Lambertian window of radiance `l`.
pub fn lambertian_window(w: &Window, p: [f64; 3], l: f64) -> f64 {
    let (elements, da) = w.elements(600, 150);
    let mut e = 0.0;
    for q in &elements {
        let v = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        let r2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let r = r2.sqrt();
        e += (v[1] / r) * (-v[2] / r) / r2 * da;
    }
    l * e
}

/// A Lambertian window (τ = 0.5) under a uniform sky of radiance 1 (no ground), black room:
/// illuminance from the window's output alone (-ab 0) at sensors ever closer to the façade,
/// against the analytic answer for the data's own hemispherical transmittance.
pub fn grazing(ctx: &Ctx, lambert_xml: &[(OutputBasis, std::path::PathBuf)], workaround_samples: u32) -> anyhow::Result<Vec<GrazingRow>> {
    let room = Room { ceiling: 0.0, walls: 0.0, floor: 0.0, ..Room::leso() };
    let sky = "void glow skyglow\n0\n0\n4 1 1 1 0\n\nskyglow source sky\n0\n0\n4 0 0 1 180\n";
    let ys = [0.05, 0.15, 0.4, 1.0, 3.0];
    let pts: Vec<[f64; 3]> = ys.iter().map(|&y| [1.725, y, 1.2]).collect();
    let w = crate::demo::upper_window(Pane::Open);
    let m = auto::read_matrix(&lambert_xml.iter().find(|x| x.0 == OutputBasis::Epfl).context("no EPFL Lambertian")?.1)?;
    // exitance under E = π/2: τ_data·π/2, radiance τ_data/2
    let tau = m.hemispherical(0);
    let exact: Vec<f64> = pts.iter().map(|&p| lambertian_window(&w, p, 179.0 * tau / 2.0)).collect();
    let exit: Vec<f64> = pts
        .iter()
        .map(|p| angle([p[0] - 1.725, p[1], p[2] - 2.4], [0.0, 1.0, 0.0]))
        .collect();
    let rays_grid = Grid {
        name: "grazing".into(),
        origin: pts[0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 1.0, 0.0],
        nx: 1,
        ny: 1,
        dx: 1.0,
        dy: 1.0,
        normal: [0.0, 0.0, 1.0],
    };
    let mut out = Vec::new();
    let spec = methods::SceneSpec {
        key: "grazing",
        label: "grazing".into(),
        room: room.clone(),
        lower: None,
        upper: w.clone(),
        sky: methods::SkySpec::Text(sky.into()),
        cfs_only: true,
    };
    let mut run = |method: Method, samples: u32| -> anyhow::Result<()> {
        let lctx = Ctx { engine: ctx.engine, mkillum: ctx.mkillum.clone(), xml: lambert_xml.to_vec(), work: ctx.work.clone(), ab: 0 };
        let dir = ctx.work.join(format!("grazing_{}", method.key()));
        let p = methods::prepare(&lctx, &spec, &method, Some(samples), &dir)?;
        let mut ratio = Vec::new();
        for (pt, ex) in pts.iter().zip(&exact) {
            let g = Grid { origin: *pt, ..rays_grid.clone() };
            let e = methods::illuminance(ctx.engine, &p.built, &g, &RenderOptions { ab: Some(0), ..Default::default() }, 0)?;
            ratio.push(e[0] / ex);
        }
        out.push(GrazingRow { method: method.key(), y_m: ys.to_vec(), exit_deg: exit.clone(), ratio });
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    };
    for b in BASES {
        run(Method::Mkillum { basis: b, interp: false, cell_mean: false }, 256)?;
    }
    run(Method::Workaround { directions: 145 }, workaround_samples)?;
    Ok(out)
}

#[derive(Debug, Clone, Serialize)]
pub struct NoiseRow {
    pub basis: String,
    /// Mean over incidences of (τ with the noisy data clamped at 0 − τ clean) / τ clean.
    pub tau_bias_clamped: f64,
    /// The same without clamping (the noise has zero mean).
    pub tau_bias_unclamped: f64,
    pub negatives: usize,
    /// Relative RMS change of the window's direct work-plane illuminance in the office.
    pub workplane_change: f64,
}

/// Noisy near-grazing data (Lumitop-like, 30 % multiplicative and 0.3 τ/π additive noise on
/// samples more than 70° off the normal): what clamping negatives (as upstream and mkillum do)
/// costs in each basis.
pub fn noisy_grazing(inc: &Incoming, w: &Window, grid: &Grid) -> anyhow::Result<Vec<NoiseRow>> {
    let p = SynthParams::default();
    let clean = synth_matrix(Kind::Lumitop, &p, None)?;
    let noisy = synth_matrix(Kind::Lumitop, &p, Some((7, 0.3, 0.3)))?;
    let mut out = Vec::new();
    for b in BASES {
        let (c, n) = (auto::in_basis(&clean, b), auto::in_basis(&noisy, b));
        let mut nc = n.clone();
        let negatives = crate::bsdf::analysis::clamp_negative(&mut nc);
        let (mut bc, mut bu, mut k) = (0.0, 0.0, 0);
        for i in 0..c.ninc() {
            let t = c.hemispherical(i);
            if t > 0.0 {
                bc += (nc.hemispherical(i) - t) / t;
                bu += (n.hemispherical(i) - t) / t;
                k += 1;
            }
        }
        let e0 = auto::direct_illuminance(&c, inc, w, grid);
        let e1 = auto::direct_illuminance(&nc, inc, w, grid);
        out.push(NoiseRow {
            basis: basis_key(b).into(),
            tau_bias_clamped: bc / k as f64,
            tau_bias_unclamped: bu / k as f64,
            negatives,
            workplane_change: super::metrics::rms_rel_to_mean(&e1, &e0),
        });
    }
    Ok(out)
}

#[derive(Debug, Clone, Serialize)]
pub struct SkySunRow {
    pub sample: String,
    pub basis: String,
    /// "work plane" or "ceiling" (where a redirecting sample sends its light).
    pub surface: String,
    /// Predicted error of the basis (auto's measure) under the sky alone and with the sun.
    pub sky_only: f64,
    pub with_sun: f64,
}

/// How much the sun, against the sky alone, asks of the basis (auto's own predictor), on
/// the work plane and on the ceiling.
pub fn sky_vs_sun(lumitop: &Matrix, inc: &Incoming, w: &Window, grid: &Grid) -> anyhow::Result<Vec<SkySunRow>> {
    let sharp = synth_matrix(Kind::Redirect, &SynthParams { sigma: Some(1.5), ..Default::default() }, None)?;
    let ceiling = Grid::ceiling(&Room::leso(), grid.dx, 0.5);
    let mut out = Vec::new();
    for (name, m) in [("Lumitop-like (σ = 10°)", lumitop), ("redirecting, σ = 1.5°", &sharp)] {
        for (surface, g) in [("work plane", grid), ("ceiling", &ceiling)] {
            for b in [OutputBasis::KlemsFull, OutputBasis::Tregenza] {
                out.push(SkySunRow {
                    sample: name.into(),
                    basis: basis_key(b).into(),
                    surface: surface.into(),
                    sky_only: auto::basis_error(m, b, &inc.sky_only(), w, g),
                    with_sun: auto::basis_error(m, b, inc, w, g),
                });
            }
        }
    }
    Ok(out)
}

/// The smear suns (BSDF-frame propagation θ, φ), chosen off patch centres.
pub fn smear_suns(quick: bool) -> Vec<(f64, f64)> {
    let all = [(33.0, 10.0), (47.0, 100.0), (21.0, 250.0), (62.0, 37.0), (11.0, 300.0)];
    all[..if quick { 3 } else { 5 }].to_vec()
}


#[cfg(test)]
mod tests {
    use super::*;

    /// Far from a small window the element sum is a point source: L·A·cos θ_w·cos θ_s / r².
    #[test]
    fn lambertian_window_far_away_is_a_point_source() {
        let w = crate::scene::Window::new("w", 1.0, 1.1, 1.0, 1.1, crate::scene::Pane::Glass { transmittance: 1.0 });
        let (elements, da) = w.elements(3, 2);
        assert_eq!(elements.len(), 6);
        assert!((da * 6.0 - 0.01).abs() < 1e-15);
        assert!(elements.iter().all(|q| q[0] > 1.0 && q[0] < 1.1 && q[2] > 1.0 && q[2] < 1.1 && q[1] == 0.0));
        let p = [1.05, 20.0, -18.95]; // 20 m in front, 20 m below the window's centre
        let (dy, dz, r2) = (20.0f64, 20.0f64, 800.0f64);
        let want = 2.0 * 0.01 * (dy / r2.sqrt()) * (dz / r2.sqrt()) / r2;
        let got = lambertian_window(&w, p, 2.0);
        assert!((got / want - 1.0).abs() < 1e-3, "{got} vs {want}");
    }
}
