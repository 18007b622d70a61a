//! `auto`: model no more than a scene needs. From the sample's matrix and the light that
//! arrives at the window (sky per incident patch, the sun on its own), predict for each basis
//! the error it adds to the work-plane illuminance, and pick the smallest basis, the fewest
//! mkillum samples and the fewest ambient divisions that keep the prediction within the
//! requested error; leave out CFS windows that pass a negligible share of the light.
//! The rule is documented in docs/bench.md.

use std::sync::Arc;

use anyhow::Context;

use crate::basis::{self, Basis};
use crate::bsdf::{self, Matrix};
use crate::engine::Engine;
use crate::iea21::OutputBasis;
use crate::mkillum::geometry::Frame;
use crate::picture;
use crate::radiance::RenderOptions;
use crate::radiance::oconv::Oconv;
use crate::radiance::rtrace::{Ray, Rtrace};
use crate::scene::{Grid, Window};

/// Rays per incident patch of the sky pre-pass (also give the radiance's spread within it).
pub const SKY_RAYS_PER_PATCH: usize = 16;

/// The light arriving on a façade window (normal +y into the room, up +Z), per incident patch
/// of EPFL/Tregenza Full (propagation directions in the BSDF frame), in lux.
#[derive(Debug, Clone)]
pub struct Incoming {
    pub basis: Arc<Basis>,
    /// Sky and ground (everything but the sun), per patch.
    pub sky: Vec<f64>,
    /// Coefficient of variation of the sky radiance within each patch.
    pub cv: Vec<f64>,
    /// The sun: propagation direction in the BSDF frame and its irradiance on the window.
    pub sun: Option<([f64; 3], f64)>,
}

impl Incoming {
    pub fn total(&self) -> f64 {
        self.sky.iter().sum::<f64>() + self.sun.map_or(0.0, |s| s.1)
    }
    /// The same light without the sun.
    pub fn sky_only(&self) -> Incoming {
        Incoming { sun: None, ..self.clone() }
    }
}

/// The frame of a façade window (conventions.md §1).
pub fn window_frame() -> Frame {
    Frame::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).expect("a vertical window")
}

/// The sun of gensky's output: (unit vector toward it, luminance × solid angle).
pub fn sun_of(sky_text: &str) -> Option<([f64; 3], f64)> {
    let sun = crate::radiance::gensky::solar_source(sky_text)?;
    let n = sun.norm();
    Some((sun.dir.map(|x| x / n), picture::luminance64(sun.rgb) * sun.solid_angle()))
}

/// Measures the light on the window: `SKY_RAYS_PER_PATCH` rays per patch through upstream
/// rtrace (-ab 0) into the sky text with its sun removed; the sun from gensky's numbers.
pub fn incoming(engine: &Engine, sky_text: &str, scratch: &std::path::Path) -> anyhow::Result<Incoming> {
    let b = basis::standard(basis::EPFL_TREGENZA);
    let frame = window_frame();
    let no_sun = sky_text.replace("\nsolar source sun", "\nvoid source sun");
    let oct = scratch.join("sky_only.oct");
    Oconv::new().text(no_sun).cwd(scratch).build(engine, &oct)?;
    let n = SKY_RAYS_PER_PATCH;
    let side = (n as f64).sqrt().round() as usize;
    let mut rays = Vec::with_capacity(b.len() * n);
    for i in 0..b.len() {
        for k in 0..n {
            let (u1, u2) = (((k / side) as f64 + 0.5) / side as f64, ((k % side) as f64 + 0.5) / side as f64);
            let p = b.sample(i, u1, u2);
            let w = frame.to_world(p);
            rays.push(Ray::new([1.7, -0.5, 2.4], [-w[0], -w[1], -w[2]]));
        }
    }
    let v = Rtrace::new(&oct)
        .options(RenderOptions { ab: Some(0), ..Default::default() })
        .cwd(scratch)
        .run(engine, &rays)?;
    let omega = b.proj_solid_angles();
    let mut sky = vec![0.0; b.len()];
    let mut cv = vec![0.0; b.len()];
    for i in 0..b.len() {
        let l: Vec<f64> = v[i * n..(i + 1) * n]
            .iter()
            .map(|c| picture::luminance64([c[0] as f64, c[1] as f64, c[2] as f64]))
            .collect();
        let m = l.iter().sum::<f64>() / n as f64;
        let var = l.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
        sky[i] = m * omega[i];
        cv[i] = if m > 0.0 { var.sqrt() / m } else { 0.0 };
    }
    let sun = sun_of(sky_text).and_then(|(s, lw)| {
        let p = frame.to_local([-s[0], -s[1], -s[2]]);
        (p[2] > 0.0).then_some((p, lw * p[2]))
    });
    Ok(Incoming { basis: b, sky, cv, sun })
}

/// Direct illuminance at work-plane sensors from a window emitting the matrix's distribution
/// for unit irradiance in each incident patch: `g[p][i]` (lux per lux). The window is cut in
/// 24 × 8 elements; the room is an empty box, so every element sees every sensor.
pub fn direct_gains(m: &Matrix, w: &Window, grid: &Grid) -> Vec<Vec<f64>> {
    let frame = window_frame();
    let (elements, da) = w.elements(24, 8);
    let ninc = m.ninc();
    grid.points()
        .iter()
        .map(|p| {
            let mut rows: Vec<(usize, f64)> = Vec::new();
            for q in &elements {
                let v = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                let r2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                let r = r2.sqrt();
                let d = v.map(|x| x / r);
                let cos_w = d[1];
                let cos_s = -(d[0] * grid.normal[0] + d[1] * grid.normal[1] + d[2] * grid.normal[2]);
                if cos_w <= 0.0 || cos_s <= 0.0 {
                    continue;
                }
                if let Some(o) = m.rows.patch_of(frame.to_local(d)) {
                    rows.push((o, cos_w * cos_s * da / r2));
                }
            }
            let mut g = vec![0.0; ninc];
            for (o, wgt) in rows {
                let row = &m.data[o * ninc..(o + 1) * ninc];
                for (gi, f) in g.iter_mut().zip(row) {
                    if *f > 0.0 {
                        *gi += f * wgt;
                    }
                }
            }
            g
        })
        .collect()
}

/// The incoming light in the columns of `cols`: the sky split by overlap, the sun into the
/// patch that holds it.
pub fn incoming_in(inc: &Incoming, cols: &Basis) -> Vec<f64> {
    let map = bsdf::rebin::overlaps(&inc.basis, cols);
    let omega = inc.basis.proj_solid_angles();
    let mut e = vec![0.0; cols.len()];
    for (i, list) in map.iter().enumerate() {
        for &(j, w) in list {
            e[j] += inc.sky[i] * w / omega[i];
        }
    }
    if let Some((p, es)) = inc.sun
        && let Some(j) = cols.patch_of(p)
    {
        e[j] += es;
    }
    e
}

/// Direct work-plane illuminance from the window (lux), matrix `m` under `inc`.
pub fn direct_illuminance(m: &Matrix, inc: &Incoming, w: &Window, grid: &Grid) -> Vec<f64> {
    let e = incoming_in(inc, &m.cols);
    direct_gains(m, w, grid)
        .iter()
        .map(|g| g.iter().zip(&e).map(|(a, b)| a * b).sum())
        .collect()
}

/// The sample in a basis: the EPFL matrix rebinned.
pub fn in_basis(epfl: &Matrix, b: OutputBasis) -> Matrix {
    let (c, r) = b.bases();
    bsdf::rebin(epfl, c, r)
}

/// Predicted error that basis `b` adds to the window's direct work-plane illuminance, against
/// the EPFL matrix: RMS over the sensors of the difference, relative to the mean of the
/// window's direct light (which is only part of the sensors' illuminance).
pub fn basis_error(epfl: &Matrix, b: OutputBasis, inc: &Incoming, w: &Window, grid: &Grid) -> f64 {
    let fine = direct_illuminance(epfl, inc, w, grid);
    let coarse = direct_illuminance(&in_basis(epfl, b), inc, w, grid);
    // No direct light from the window on these sensors in the fine basis (a redirecting
    // sample and the work plane): a relative error is undefined, and the basis is not chosen.
    if super::metrics::mean(&fine) <= 1e-3 * super::metrics::mean(&coarse) {
        return f64::NAN;
    }
    super::metrics::rms_rel_to_mean(&coarse, &fine)
}

/// Noise of the window's direct illuminance from sampling the sky with `s` rays per patch:
/// σ_p² = Σ_i (g_pi · E_sky,i · cv_i)² / s per sensor (the sun is sampled explicitly and adds
/// none); RMS over the sensors, relative to the mean direct light.
pub fn sampling_noise(epfl: &Matrix, inc: &Incoming, w: &Window, grid: &Grid, s: u32) -> f64 {
    let g = direct_gains(epfl, w, grid);
    let fine = direct_illuminance(epfl, inc, w, grid);
    let m = super::metrics::mean(&fine);
    if m.is_nan() || m <= 0.0 {
        return 0.0;
    }
    let acc: f64 = g
        .iter()
        .map(|gp| gp.iter().zip(&inc.sky).zip(&inc.cv).map(|((g, e), c)| (g * e * c).powi(2)).sum::<f64>() / s as f64)
        .sum();
    (acc / g.len() as f64).sqrt() / m
}

/// What `auto` decided, and why.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Decision {
    pub target: f64,
    /// "klems", "tregenza" or "epfl"; None if the window is left out.
    pub basis: Option<String>,
    #[serde(skip)]
    pub output_basis: Option<OutputBasis>,
    pub samples: u32,
    pub ad: u32,
    /// Predicted error of each basis tried, in order.
    pub basis_errors: Vec<(String, f64)>,
    pub predicted_basis_error: f64,
    pub predicted_sampling_noise: f64,
    pub predicted_ambient_noise: f64,
    /// Per-run noise of the chosen scene at the pilot's -ad (measured), if a pilot ran.
    pub pilot_noise: Option<f64>,
    /// The noise auto states for itself: the reference's noise plus its own random part.
    pub stated_noise: f64,
    pub sun: bool,
    /// Share of the light entering the room that passes the CFS (estimate).
    pub cfs_share: f64,
    pub skipped: bool,
    /// The target is below what mkillum reached in the same run: the BSDF material instead.
    pub bsdf_material: bool,
    pub rule: String,
}

impl Decision {
    /// Replaces the ambient divisions (chosen from a pilot of the scene itself) and the
    /// noise that goes with them.
    pub fn set_ad(&mut self, ad: u32, ref_noise_of_mean: f64) {
        if let Some(n) = self.pilot_noise {
            self.ad = ad;
            self.predicted_ambient_noise = n * (super::PILOT_AD as f64 / ad as f64).sqrt();
            let (s, a) = (self.predicted_sampling_noise, self.predicted_ambient_noise);
            self.stated_noise = ref_noise_of_mean + (s * s + a * a).sqrt();
            self.rule = self.rule.replace("s, -ad: smallest powers of two with predicted noise ≤ target/3", "s: smallest power of two ≥ 64 with predicted sampling noise ≤ target/3; -ad: from a pilot of the scene (two runs at -ad 256), the smallest power of two with noise ≤ target/3");
        }
    }
}

/// Shares of the light a CFS window and the glazed windows pass: Φ = A · Σ_i τ(i) E(i) for
/// the CFS, A · τ_glass · ΣE for glass (same façade, same light).
pub fn cfs_share(epfl: &Matrix, inc: &Incoming, cfs: &Window, glass: &[(f64, f64)]) -> f64 {
    let e = incoming_in(inc, &epfl.cols);
    let tau: f64 = (0..epfl.ninc()).map(|i| epfl.hemispherical(i).max(0.0) * e[i]).sum();
    let phi_cfs = (cfs.x1 - cfs.x0) * (cfs.z1 - cfs.z0) * tau;
    let phi_glass: f64 = glass.iter().map(|(area, t)| area * t * inc.total()).sum();
    if phi_cfs + phi_glass > 0.0 { phi_cfs / (phi_cfs + phi_glass) } else { 0.0 }
}

/// The rule (docs/bench.md):
/// 1. leave the CFS out (no illum) if it passes less than target/4 of the light;
/// 2. basis: the first of Klems Full, EPFL/Tregenza, EPFL 145×1297 whose predicted error
///    is at most target/2 (EPFL is the reference data's own basis: error 0);
/// 3. s: the smallest power of two ≥ 64 with predicted sampling noise ≤ target/3;
/// 4. -ad: from the reference's measured per-run noise n at -ad A (noise ∝ 1/√ad): the
///    smallest power of two ≥ 64 with n·√(A/ad) ≤ target/3.
#[allow(clippy::too_many_arguments)]
pub fn decide(
    target: f64,
    epfl: &Matrix,
    inc: &Incoming,
    cfs: &Window,
    glass: &[(f64, f64)],
    grid: &Grid,
    ref_noise_per_run: f64,
    ref_ad: u32,
    ref_noise_of_mean: f64,
) -> Decision {
    let share = cfs_share(epfl, inc, cfs, glass);
    let sun = inc.sun.is_some();
    let rule = "skip if CFS share < target/4; first basis (Klems, Tregenza, EPFL) with predicted error ≤ target/2; s, -ad: smallest powers of two with predicted noise ≤ target/3".to_string();
    let noise_ad = |ad: u32| ref_noise_per_run * (ref_ad as f64 / ad as f64).sqrt();
    let mut ad = 64;
    while ad < ref_ad && noise_ad(ad) > target / 3.0 {
        ad *= 2;
    }
    if share < target / 4.0 {
        return Decision {
            target,
            basis: None,
            output_basis: None,
            samples: 0,
            ad,
            basis_errors: Vec::new(),
            predicted_basis_error: share,
            predicted_sampling_noise: 0.0,
            predicted_ambient_noise: noise_ad(ad),
            pilot_noise: None,
            stated_noise: ref_noise_of_mean + noise_ad(ad),
            sun,
            cfs_share: share,
            skipped: true,
            bsdf_material: false,
            rule,
        };
    }
    let mut errs = Vec::new();
    let mut chosen = OutputBasis::Epfl;
    let mut chosen_err = 0.0;
    for b in [OutputBasis::KlemsFull, OutputBasis::Tregenza] {
        let e = basis_error(epfl, b, inc, cfs, grid);
        errs.push((super::methods::basis_key(b).to_string(), e));
        if e <= target / 2.0 {
            chosen = b;
            chosen_err = e;
            break;
        }
    }
    if chosen == OutputBasis::Epfl {
        errs.push(("epfl".into(), 0.0));
    }
    let mut s = 64u32;
    while s < 40000 && sampling_noise(epfl, inc, cfs, grid, s) > target / 3.0 {
        s *= 2;
    }
    let sn = sampling_noise(epfl, inc, cfs, grid, s);
    let an = noise_ad(ad);
    Decision {
        target,
        basis: Some(super::methods::basis_key(chosen).to_string()),
        output_basis: Some(chosen),
        samples: s,
        ad,
        basis_errors: errs,
        predicted_basis_error: chosen_err,
        predicted_sampling_noise: sn,
        predicted_ambient_noise: an,
        pilot_noise: None,
        stated_noise: ref_noise_of_mean + (sn * sn + an * an).sqrt(),
        sun,
        cfs_share: share,
        skipped: false,
        bsdf_material: false,
        rule,
    }
}

/// Reads the visible front transmission of an XML file.
pub fn read_matrix(path: &std::path::Path) -> anyhow::Result<Matrix> {
    let f = bsdf::read_file(path)?;
    let c = f
        .component(bsdf::Direction::TransmissionFront, bsdf::Wavelength::Visible)
        .with_context(|| format!("{}: no visible front transmission", path.display()))?;
    Ok(c.matrix.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Pane, Room};

    fn lambert(tau: f64) -> Matrix {
        let (c, r) = OutputBasis::Epfl.bases();
        let mut m = Matrix::zeros(c, r);
        m.data.iter_mut().for_each(|v| *v = tau / std::f64::consts::PI);
        m
    }

    fn uniform_sky() -> Incoming {
        let b = basis::standard(basis::EPFL_TREGENZA);
        let sky = b.proj_solid_angles();
        Incoming { cv: vec![0.0; b.len()], basis: b, sky, sun: None }
    }

    #[test]
    fn lambertian_direct_light_matches_the_view_factor_and_needs_no_fine_basis() {
        let room = Room::leso();
        let w = Window::new("upper", 0.1, 3.35, 2.1, 2.7, Pane::Open);
        let grid = Grid::work_plane(&room, 0.8, 1.0, 0.5);
        let inc = uniform_sky();
        let m = lambert(0.5);
        let e = direct_illuminance(&m, &inc, &w, &grid);
        // Lambertian window of radiance τ E / π = 0.5 (E = π under a unit-radiance sky over
        // the whole outer hemisphere): E(p) = L ∫ cos cos / r² dA, integrated finely here.
        for (p, v) in grid.points().iter().zip(&e) {
            let mut exact = 0.0;
            let n = 400;
            for a in 0..n {
                for c in 0..n / 4 {
                    let q = [0.1 + 3.25 * (a as f64 + 0.5) / n as f64, 0.0, 2.1 + 0.6 * (c as f64 + 0.5) / (n / 4) as f64];
                    let v = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                    let r2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                    exact += (v[1] / r2.sqrt()) * ((q[2] - p[2]) / r2.sqrt()) / r2 * (3.25 / n as f64) * (0.6 / (n / 4) as f64);
                }
            }
            exact *= 0.5;
            assert!((v / exact - 1.0).abs() < 0.01, "{p:?}: {v} vs {exact}");
        }
        // A Lambertian sample is the same in every basis.
        assert!(basis_error(&m, OutputBasis::KlemsFull, &inc, &w, &grid) < 1e-9);
        let d = decide(0.05, &m, &inc, &w, &[], &grid, 0.02, 4096, 0.01);
        assert_eq!(d.basis.as_deref(), Some("klems"));
        assert!(!d.skipped && d.samples == 64, "{d:?}");
    }

    #[test]
    fn a_window_that_passes_almost_nothing_is_left_out() {
        let room = Room::leso();
        let w = Window::new("upper", 0.1, 3.35, 2.1, 2.7, Pane::Open);
        let grid = Grid::work_plane(&room, 0.8, 1.0, 0.5);
        let inc = uniform_sky();
        // τ = 0.001 next to 7.5 m² of glass at τ = 0.78
        let d = decide(0.05, &lambert(0.001), &inc, &w, &[(7.5, 0.78)], &grid, 0.02, 4096, 0.01);
        assert!(d.skipped && d.basis.is_none() && d.cfs_share < 0.0125, "{d:?}");
        let d = decide(0.05, &lambert(0.5), &inc, &w, &[(4.0, 0.78)], &grid, 0.02, 4096, 0.01);
        assert!(!d.skipped, "{d:?}");
    }
}
