//! What a matrix window lets in: the light arriving from each incident patch, through the
//! matrix to the radiance per outgoing patch; Radiance `glass`'s transmittance.

use super::Window;
use crate::basis::Basis;
use crate::bsdf::{self, Direction, Matrix, Wavelength};
use crate::reference::sky::{Daylight, SkyModel};
use crate::reference::{Error, V3, norm, scale};
use std::path::Path;

/// How a sun's light is put into the columns of a matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SunSpread {
    /// All of it in the column of its direction (mkillum's default).
    Column,
    /// Spread over the columns around it with the weights of mkillum's `x=i`
    /// (`crate::mkillum::interp::weights`).
    Interpolated,
}

/// The light arriving on the window's outside from each incident patch of `cols`:
/// E(i) = ∫_patch L_sky(s) cosθ dω (s = −propagation direction) plus the sun's irradiance
/// on the window plane in its column(s). The sky is integrated with 2×2-point Gauss cells
/// of at most `step_deg` degrees (1° gives 1e-5 on gensky's skies; a constant sky is exact).
pub fn incident_irradiance(window: &Window, cols: &Basis, light: &Daylight, spread: SunSpread, step_deg: f64) -> Vec<f64> {
    let mut e = vec![0.0; cols.len()];
    match &light.sky {
        Some(SkyModel::Constant(l)) => {
            for (i, w) in cols.proj_solid_angles().into_iter().enumerate() {
                e[i] = l * w;
            }
        }
        Some(m) => {
            for (i, ei) in e.iter_mut().enumerate() {
                *ei = patch_integral(window, cols, i, step_deg, &|s| m.radiance(s));
            }
        }
        None => {}
    }
    if let Some(sun) = &light.sun {
        let p = window.frame.to_local(scale(sun.direction, -1.0));
        if p[2] > 0.0 {
            let ew = sun.normal_irradiance() * p[2] / norm(p);
            match spread {
                SunSpread::Column => {
                    if let Some(i) = cols.patch_of(p) {
                        e[i] += ew;
                    }
                }
                SunSpread::Interpolated => {
                    for (i, w) in crate::mkillum::interp::weights(cols, p) {
                        e[i] += w * ew;
                    }
                }
            }
        }
    }
    e
}

const GL2: [f64; 2] = [0.211_324_865_405_187_1, 0.788_675_134_594_812_9];

/// ∫ L(s) cosθ dω over incident patch i, in u = sin²θ (dΩ_proj = ½ du dφ) and φ.
pub(super) fn patch_integral(window: &Window, cols: &Basis, i: usize, step_deg: f64, l: &dyn Fn(V3) -> f64) -> f64 {
    let b = cols.bounds(i);
    let (t0, t1) = (b.theta0, b.theta1);
    let (p0, p1) = if t0 == 0.0 { (-180.0, 180.0) } else { (b.phi0, b.phi1) };
    let nt = ((t1 - t0) / step_deg).ceil().max(1.0) as usize;
    let mut sum = 0.0;
    for a in 0..nt {
        let (ta, tb) = (t0 + (t1 - t0) * a as f64 / nt as f64, t0 + (t1 - t0) * (a + 1) as f64 / nt as f64);
        let (ua, ub) = (ta.to_radians().sin().powi(2), tb.to_radians().sin().powi(2));
        let smid = (0.5 * (ta + tb)).to_radians().sin();
        let np = ((p1 - p0) * smid / step_deg).ceil().max(1.0) as usize;
        for c in 0..np {
            let (fa, fb) = (p0 + (p1 - p0) * c as f64 / np as f64, p0 + (p1 - p0) * (c + 1) as f64 / np as f64);
            let w = 0.25 * 0.5 * (ub - ua) * (fb - fa).to_radians();
            for gu in GL2 {
                let u = ua + gu * (ub - ua);
                let (st, ct) = (u.sqrt(), (1.0 - u).max(0.0).sqrt());
                for gp in GL2 {
                    let f = (fa + gp * (fb - fa)).to_radians();
                    let p = [st * f.cos(), st * f.sin(), ct];
                    sum += w * l(scale(window.frame.to_world(p), -1.0));
                }
            }
        }
    }
    sum
}

/// L(o) = Σ_i f(o, i) E(i), one value per row of `m`.
pub fn window_radiance(m: &Matrix, e: &[f64]) -> Vec<f64> {
    assert_eq!(e.len(), m.ninc(), "one E(i) per column");
    (0..m.nout()).map(|o| (0..m.ninc()).map(|i| m.get(o, i) * e[i]).sum()).collect()
}

/// The `Transmission Front` visible matrix of a BSDF XML file (the block for daylight
/// entering the room).
pub fn front_matrix(xml: &Path) -> Result<Matrix, Error> {
    let f = bsdf::read_file(xml)?;
    f.component(Direction::TransmissionFront, Wavelength::Visible).map(|c| c.matrix.clone()).ok_or_else(|| {
        Error::Window(format!("{}: no visible `Transmission Front` block (the reference uses that block)", xml.display()))
    })
}

/// Radiance `glass` transmittance at incidence cosθ for transmissivity `tn` (the material's
/// argument): refractive index 1.52, Fresnel reflection per polarisation at both faces with
/// the interreflections between them, absorption tn^(1/cosθ_t) along the refracted path.
pub fn glass_transmittance(tn: f64, cos_i: f64) -> f64 {
    const N: f64 = 1.52;
    let ci = cos_i.clamp(1e-9, 1.0);
    let ct = (1.0 - (1.0 - ci * ci) / (N * N)).sqrt();
    let rs = ((ci - N * ct) / (ci + N * ct)).powi(2);
    let rp = ((ct - N * ci) / (ct + N * ci)).powi(2);
    let d = tn.powf(1.0 / ct);
    let t = |r: f64| (1.0 - r) * (1.0 - r) * d / (1.0 - r * r * d * d);
    0.5 * (t(rs) + t(rp))
}
