//! Synthetic IEA 21 data sets from analytic BTDFs: the project's ground truth.
//!
//! Everything is defined in the measurement frame (conventions.md §2): z' toward the
//! incident side, y' up, x' to the right seen from outside. The incidence (θ1, φ1) gives
//! s, the unit vector toward the source; light that goes straight through propagates along
//! t = −s, which is the outgoing direction (180° − θ1, φ1 + 180°). A sun above the sample's
//! horizon has s_y > 0, so t_y < 0: straight-through light goes *down* into the room.
//!
//! - `lambert`: f = τ/π everywhere (a measured Lambertian diffuser: the grid misses the
//!   unmeasured band next to grazing, so the samples add up to τ·(1 − cos²87.5°)).
//! - `clear`: a narrow Gaussian lobe exp(−α²/2σ²) around t (α the angle to t; σ default 2°).
//! - `redirect`: the same lobe around r = (t_x, |t_y|, t_z): straight-through with its
//!   vertical component turned upward (a sun ray going down leaves going up, at the same
//!   angle, keeping its left/right component). σ default 6°.
//! - `lumitop`: Lumitop-like. With p = atan2(s_y, s_z) the profile angle of the sun (the
//!   elevation at noon on a south façade), a fraction w(p) = 0.75·(1 − S(p)) goes into the
//!   upward lobe (σ default 10°) and the rest is diffuse; the hemispherical transmittance is
//!   τ·(1 − 0.85·S(p)), S the smoothstep from 50° to 62°. So winter (20°) and equinox (43°)
//!   suns are redirected to the ceiling at τ, a summer sun (67°) passes only 0.15·τ.
//!
//! Lobes (and the Lumitop as a whole) are normalised on the measurement grid: Σ f·Ω over the
//! cells is exactly the transmittance stated above, for every incidence.
//! Every file says it is synthetic (`#material: ... (synthetic)` and a comment line).

use super::Error;
use super::reader::Incidence;
use crate::fsutil::write_atomic;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    Lambert,
    Clear,
    Redirect,
    Lumitop,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Lambert => "lambert",
            Kind::Clear => "clear",
            Kind::Redirect => "redirect",
            Kind::Lumitop => "lumitop",
        }
    }
    fn material(self) -> &'static str {
        match self {
            Kind::Lambert => "Lambertian diffuser",
            Kind::Clear => "Clear pane",
            Kind::Redirect => "Upward redirecting film",
            Kind::Lumitop => "Lumitop-like redirecting glazing",
        }
    }
    pub fn default_tau(self) -> f64 {
        match self {
            Kind::Lambert => 0.5,
            Kind::Clear => 0.8,
            Kind::Redirect => 0.6,
            Kind::Lumitop => 0.6,
        }
    }
    pub fn default_sigma(self) -> f64 {
        match self {
            Kind::Lambert => 0.0,
            Kind::Clear => 2.0,
            Kind::Redirect => 6.0,
            Kind::Lumitop => 10.0,
        }
    }
    /// The Isym values the model really has.
    pub fn symmetries(self) -> &'static [u8] {
        match self {
            Kind::Lambert | Kind::Clear => &[0, 1, 2, 3, 4],
            // Up is special: only the left/right mirror holds.
            Kind::Redirect | Kind::Lumitop => &[0, 3],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SynthParams {
    /// Transmittance (default per kind).
    pub tau: Option<f64>,
    /// Lobe width in degrees (default per kind).
    pub sigma: Option<f64>,
    /// `#Isym` of the written set, and so which incidences are written (default 0: all 145).
    pub sym: u8,
}

/// The measurement grid written: φ2 = 0, 5, ..., 355 for θ2 = 95, ..., 175, then θ2 = 180.
pub const DPHI: f64 = 5.0;
pub const DTHETA: f64 = 5.0;

fn dir(theta: f64, phi: f64) -> [f64; 3] {
    let (t, p) = (theta.to_radians(), phi.to_radians());
    [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0);
    d.acos().to_degrees()
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The samples (φ2, θ2, f) of one incidence, in file order.
pub fn samples(
    kind: Kind,
    params: &SynthParams,
    theta1: f64,
    phi1: f64,
) -> Result<Vec<(f64, f64, f64)>, Error> {
    let tau = params.tau.unwrap_or(kind.default_tau());
    let sigma = params.sigma.unwrap_or(kind.default_sigma());
    if !(tau.is_finite() && (0.0..=1.0).contains(&tau)) {
        return Err(Error::Inconsistent {
            what: format!("--tau {tau}: a transmittance must be in [0, 1]"),
        });
    }
    if kind != Kind::Lambert && !(sigma.is_finite() && (0.5..=90.0).contains(&sigma)) {
        return Err(Error::Inconsistent {
            what: format!(
                "--sigma {sigma}: the lobe width must be in [0.5°, 90°] (the grid is 5°)"
            ),
        });
    }
    let grid = sample_grid();
    let omega = cell_omega;
    let s = dir(theta1, phi1);
    let t = [-s[0], -s[1], -s[2]];
    let lobe = |axis: [f64; 3]| -> Vec<f64> {
        // Truncated below 1e-30 of the peak: such tails carry nothing and print as noise.
        grid.iter()
            .map(|&(p2, t2)| {
                let g = (-0.5 * (angle_deg(dir(t2, p2), axis) / sigma).powi(2)).exp();
                if g < 1e-30 { 0.0 } else { g }
            })
            .collect()
    };
    let normalise = |g: Vec<f64>, total: f64| -> Result<Vec<f64>, Error> {
        let sum: f64 = g.iter().zip(&grid).map(|(v, &(_, t2))| v * omega(t2)).sum();
        if sum.is_nan() || sum <= 0.0 {
            return Err(Error::Inconsistent {
                what: format!(
                    "the lobe at (θ1 = {theta1}°, φ1 = {phi1}°) misses every grid cell; use a wider --sigma"
                ),
            });
        }
        Ok(g.into_iter().map(|v| v * total / sum).collect())
    };
    let up = [t[0], t[1].abs(), t[2]];
    let values = match kind {
        Kind::Lambert => vec![tau / std::f64::consts::PI; grid.len()],
        Kind::Clear => normalise(lobe(t), tau)?,
        Kind::Redirect => normalise(lobe(up), tau)?,
        Kind::Lumitop => {
            let p = s[1].atan2(s[2]).to_degrees();
            let high = smoothstep(50.0, 62.0, p);
            let w = 0.75 * (1.0 - high);
            let l = normalise(lobe(up), 1.0)?;
            let g = l
                .iter()
                .map(|v| w * v + (1.0 - w) / std::f64::consts::PI)
                .collect();
            normalise(g, tau * (1.0 - 0.85 * high))?
        }
    };
    Ok(grid
        .into_iter()
        .zip(values)
        .map(|((p2, t2), v)| (p2, t2, v))
        .collect())
}

/// The (φ2, θ2) of the samples: the 5° grid, and the θ2 = 180° line.
fn sample_grid() -> Vec<(f64, f64)> {
    let mut grid: Vec<(f64, f64)> = Vec::new();
    let nth = ((180.0 - 95.0) / DTHETA) as usize;
    for it in 0..nth {
        let t2 = 95.0 + DTHETA * it as f64;
        for ip in 0..(360.0 / DPHI) as usize {
            grid.push((DPHI * ip as f64, t2));
        }
    }
    grid.push((0.0, 180.0));
    grid
}

/// Projected solid angle of a sample's cell (BSDF-frame θ'' = 180° − θ2).
fn cell_omega(t2: f64) -> f64 {
    if t2 >= 180.0 {
        super::convert::band_proj(0.0, 0.5 * DTHETA) * 360f64.to_radians()
    } else {
        super::convert::band_proj(180.0 - t2 - 0.5 * DTHETA, 180.0 - t2 + 0.5 * DTHETA)
            * DPHI.to_radians()
    }
}

/// Which incidences a set with this `#Isym` contains (measurement frame).
pub fn incidences_for(sym: u8) -> Vec<Incidence> {
    Incidence::all()
        .into_iter()
        .filter(|i| {
            let p = i.phi1;
            match sym {
                1 => i.k == 0,
                2 => p <= 180.0,
                3 => p <= 90.0 || p >= 270.0,
                4 => p <= 90.0,
                _ => true,
            }
        })
        .collect()
}

/// Writes the set into `dir` (created if needed); returns the files, in Tregenza order.
pub fn write_set(kind: Kind, params: &SynthParams, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    if !kind.symmetries().contains(&params.sym) {
        return Err(Error::Inconsistent {
            what: format!(
                "the {} model does not have the symmetry Isym {} (it has {:?}): a reduced set would misdescribe it",
                kind.name(),
                params.sym,
                kind.symmetries()
            ),
        });
    }
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        file: dir.display().to_string(),
        source,
    })?;
    let tau = params.tau.unwrap_or(kind.default_tau());
    let sigma = params.sigma.unwrap_or(kind.default_sigma());
    let mut out = Vec::new();
    for inc in incidences_for(params.sym) {
        let data = samples(kind, params, inc.theta1, inc.phi1)?;
        let path = dir.join(format!(
            "{}_t{:02}_p{:03}.txt",
            kind.name(),
            inc.theta1.round() as i64,
            inc.phi1.round() as i64
        ));
        let mut text = String::with_capacity(data.len() * 24 + 400);
        use std::fmt::Write as _;
        let _ = writeln!(text, "#material: {} (synthetic)", kind.material());
        let _ = writeln!(
            text,
            "# SYNTHETIC data written by cfsrad synth (kind {}, tau {tau}, sigma {sigma} deg): an analytic BTDF, not a measurement",
            kind.name()
        );
        let _ = writeln!(text, "#theta_1: {}°", inc.theta1);
        let _ = writeln!(text, "#phi_1: {}°", inc.phi1);
        let _ = writeln!(text, "#Isym = {}", params.sym);
        for (p2, t2, v) in data {
            // Shortest round-trip digits; exponent form for very small values.
            if v == 0.0 || (1e-4..1e6).contains(&v.abs()) {
                let _ = writeln!(text, "{p2}\t{t2}\t{v}");
            } else {
                let _ = writeln!(text, "{p2}\t{t2}\t{v:e}");
            }
        }
        text.push_str("END\n");
        write_atomic(&path, |w| w.write_all(text.as_bytes())).map_err(|source| Error::Io {
            file: path.display().to_string(),
            source,
        })?;
        out.push(path);
    }
    Ok(out)
}
