//! The sensors' view of the CFS windows, V, in two parts with no Monte Carlo over the
//! sensor's hemisphere in the larger one:
//!
//! - the direct view (sensor ← window outgoing patch, nothing between): an integral over the
//!   window's area, `cos θ_s cos θ_w / r²` at stratified points of the panes, each point's
//!   visibility traced by rtrace (`-ab 0`, the ray must end on that window at that point);
//! - the reflected part (≥ 1 room reflection): explicit cosine-weighted rays from each sensor
//!   traced twice by rcontrib with the same rays, at `-ab v_ab − 1` and at `-ab 0`: the direct
//!   hits are the same numbers in both runs, so their difference is the reflected light alone.
//!
//! The same pair of runs gives the plain glazing's sky coefficients: reflected (`c_ind`) and
//! straight through the glazing (`c_dir`). Why: at the `-ad` the annual method affords, the
//! direct view found by ambient rays was most of V's noise (the sunny check hours' error).

use std::path::Path;

use anyhow::{Context, bail};
use rand::SeedableRng;
use rand::seq::SliceRandom;

use super::dc::Mat;
use crate::basis::Basis;
use crate::engine::Engine;
use crate::mkillum::geometry::{V3, dot, norm, scale, sub};
use crate::model::Window;
use crate::radiance::Run;
use crate::radiance::rtrace::{Ray, Rtrace};

/// A CFS window as the direct view sees it: its panes, the glow it is in the sensor runs'
/// octree (radiance 1) and the bases its V is binned in.
pub struct Viewed<'a> {
    pub window: &'a Window,
    pub frame: super::dc::Frame,
    pub bases: Vec<&'a Basis>,
}

/// The direct view of each window in each of its bases: `[window][basis]`, sensor × patch,
/// irradiance per unit radiance. `n` points per window.
pub fn direct_view(engine: &Engine, octree: &Path, cwd: &Path, sensors: &[[f64; 6]], wins: &[Viewed], n: usize) -> anyhow::Result<Vec<Vec<Mat>>> {
    let mut out = Vec::with_capacity(wins.len());
    for (k, w) in wins.iter().enumerate() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31 + k as u64);
        let pts = crate::model::panes::area_samples(w.window, n, &mut rng);
        // (sensor, point, weight, outgoing direction in the window's frame) of every path
        // that faces both ways; then one ray each.
        let mut paths: Vec<(usize, f64, V3)> = Vec::new();
        let mut rays = Vec::new();
        for (s, sen) in sensors.iter().enumerate() {
            let o = [sen[0], sen[1], sen[2]];
            for (x, a) in &pts {
                let d = sub(*x, o);
                let r = norm(d);
                if r <= 1e-9 {
                    continue;
                }
                let u = scale(d, 1.0 / r);
                let (cs, cw) = (dot(u, [sen[3], sen[4], sen[5]]), -dot(u, w.window.room_normal));
                if cs <= 0.0 || cw <= 0.0 {
                    continue;
                }
                paths.push((s, a * cs * cw / (r * r), w.frame.to_local(scale(u, -1.0))));
                rays.push((Ray::new(o, u), r));
            }
        }
        let seen = visible(engine, octree, cwd, &rays).with_context(|| format!("rtrace for the direct view of window '{}'", w.window.name))?;
        let mut mats: Vec<Mat> = w.bases.iter().map(|b| Mat::zeros(sensors.len(), b.len())).collect();
        for ((s, wt, dir), ok) in paths.iter().zip(seen) {
            if !ok {
                continue;
            }
            for (m, b) in mats.iter_mut().zip(&w.bases) {
                if let Some(o) = b.patch_of(*dir) {
                    let v = m.at(*s, o) + *wt as f32;
                    m.set(*s, o, v);
                }
            }
        }
        out.push(mats);
    }
    Ok(out)
}

/// Whether each ray reaches its point unobstructed: rtrace `-ab 0 -ovL`, the first hit at the
/// point's distance (1e-4 of it) and bright there (the window's glow of radiance 1).
fn visible(engine: &Engine, octree: &Path, cwd: &Path, rays: &[(Ray, f64)]) -> anyhow::Result<Vec<bool>> {
    let mut p = Rtrace::new(octree).output("vL").options(crate::radiance::RenderOptions { ab: Some(0), ..Default::default() }).cwd(cwd).spawn(engine)?;
    let mut raw = Vec::new();
    let mut out = Vec::with_capacity(rays.len());
    for chunk in rays.chunks(65536) {
        let batch: Vec<Ray> = chunk.iter().map(|(r, _)| *r).collect();
        p.trace_raw(&batch, &mut raw)?;
        for ((_, dist), v) in chunk.iter().zip(raw.chunks_exact(4)) {
            let grey = 0.265 * v[0] + 0.670 * v[1] + 0.065 * v[2];
            out.push(grey > 0.5 && ((v[3] as f64) - dist).abs() <= 1e-4 * dist + 1e-6);
        }
    }
    p.finish()?;
    Ok(out)
}

/// The reflected part of each receiver's V, and the plain glazing's sky coefficients
/// reflected (`c_ind`) and straight through (`c_dir`).
pub struct Reflected {
    pub v: Vec<Mat>,
    pub c_ind: Mat,
    pub c_dir: Mat,
}

impl Reflected {
    /// The mean of two runs with rays of their own (the halves of one sample).
    pub fn mean(a: Reflected, b: Reflected) -> Reflected {
        let avg = |x: &Mat, y: &Mat| Mat { rows: x.rows, cols: x.cols, v: x.v.iter().zip(&y.v).map(|(p, q)| 0.5 * (p + q)).collect() };
        Reflected { v: a.v.iter().zip(&b.v).map(|(x, y)| avg(x, y)).collect(), c_ind: avg(&a.c_ind, &b.c_ind), c_dir: avg(&a.c_dir, &b.c_dir) }
    }
}

/// `k` cosine-weighted rays per sensor (drawn from `seed`), traced by rcontrib in radiance
/// mode in `octree` (the CFS openings as glows binned by `bins`, `dc::receiver_args`, with
/// `nos` patches each; the sky as `skyglow`) at `-ab v_ab − 1` and at `-ab 0`.
#[allow(clippy::too_many_arguments)]
pub fn reflected(engine: &Engine, octree: &Path, cwd: &Path, sensors: &[[f64; 6]], bins: &[String], nos: &[usize], mf: u32, v_ab: u32, k: usize, seed: u64) -> anyhow::Result<Reflected> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut input = String::with_capacity(sensors.len() * k * 60);
    for s in sensors {
        // In stratum order, -u- sampling correlates each ray's strata with the one-sample
        // hemispheres behind it: 2–6 % low here (docs/annual.md, "V"); shuffled, it is not.
        let mut dirs = super::dc::cosine_directions([s[3], s[4], s[5]], k, &mut rng);
        dirs.shuffle(&mut rng);
        for d in dirs {
            input.push_str(&format!("{} {} {} {} {} {}\n", s[0], s[1], s[2], d[0], d[1], d[2]));
        }
    }
    let np = super::sky::reinhart_patches(mf);
    let per = (nos.iter().sum::<usize>() + np) * 3;
    let run = |ab: u32, what: &str| -> anyhow::Result<Vec<f32>> {
        let out = Run::new(engine, "rcontrib")
            .args(["-h", "-faf", "-u-", "-I-", "-ab"])
            .arg(ab.to_string())
            .args(["-ad", "4", "-lw", "1e-5", "-c"])
            .arg(k.to_string())
            .args(bins.iter())
            .args(super::dc::reinhart_args(mf))
            .arg(octree)
            .cwd(cwd)
            .search(cwd)
            .output(Some(input.as_bytes()))
            .with_context(|| format!("rcontrib for the sensors' reflected light ({what})"))?;
        let v = super::dc::floats(&out.stdout);
        if v.len() != sensors.len() * per {
            bail!("rcontrib wrote {} floats ({what}), expected {} sensors × ({nos:?} + {np}) × 3: {}", v.len(), sensors.len(), out.stderr.trim());
        }
        Ok(v)
    };
    let all = run(v_ab.saturating_sub(1), "all paths")?;
    let direct = run(0, "the direct view")?;
    // rcontrib -c k writes the mean radiance over its k rays: E = π × that mean.
    let grey = |c: &[f32]| std::f32::consts::PI * (0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2]);
    let mut v: Vec<Mat> = nos.iter().map(|&no| Mat::zeros(sensors.len(), no)).collect();
    let (mut c_ind, mut c_dir) = (Mat::zeros(sensors.len(), np), Mat::zeros(sensors.len(), np));
    for s in 0..sensors.len() {
        let (a, d) = (&all[s * per..][..per], &direct[s * per..][..per]);
        let mut at = 0;
        for m in v.iter_mut() {
            for o in 0..m.cols {
                m.set(s, o, (grey(&a[at..at + 3]) - grey(&d[at..at + 3])).max(0.0));
                at += 3;
            }
        }
        for p in 0..np {
            c_ind.set(s, p, (grey(&a[at..at + 3]) - grey(&d[at..at + 3])).max(0.0));
            c_dir.set(s, p, grey(&d[at..at + 3]));
            at += 3;
        }
    }
    Ok(Reflected { v, c_ind, c_dir })
}
