//! The light arriving at a BSDF surface, per incident patch: light sources sampled
//! explicitly (upstream rcontrib for those upstream samples, rays aimed at the others; see
//! [`super::sources`] and [`super::direct`]), plus random rays through a persistent upstream
//! rtrace that see the sampled sources black (`-dv-`).

use super::Error;
use super::direct::{self, rcontrib};
use super::geometry::{Frame, Surface, V3, scale, sub};
use super::options::MkillumArgs;
use super::output::cal_text;
use super::sources::Source;
use crate::basis::Basis;
use crate::engine::Engine;
use crate::radiance::rtrace::{Ray, Rtrace};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// Points used for the explicit source sampling (and the direct-light check).
pub const SOURCE_POINTS: usize = 256;

/// Share of the direct light that may go unattributed with a warning; above it, an error.
pub const UNATTRIBUTED_ERROR: f64 = 0.02;
/// Below this share, the difference is the two programs' rounding: nothing is said.
pub const UNATTRIBUTED_QUIET: f64 = 0.002;

/// How the light sources were handled.
#[derive(Debug, Clone, PartialEq)]
pub enum Sources {
    /// None reach the surface's exterior side.
    None,
    /// Sampled explicitly (these modifiers); random rays see them black (`-dv-`).
    Explicit(Vec<String>),
    /// Sampled explicitly, but this share of upstream's direct light (at most
    /// [`UNATTRIBUTED_ERROR`]) could not be attributed to any of them and is left out.
    Partial {
        sampled: Vec<String>,
        unattributed: f64,
    },
}

pub struct Incoming {
    /// Irradiance per incident patch (RGB), from the exterior side, through the surface.
    pub e: Vec<[f64; 3]>,
    /// The part of it that came from explicit source sampling.
    pub e_sources: Vec<[f64; 3]>,
    pub sources: Sources,
    /// What the caller should tell the user.
    pub warnings: Vec<String>,
}

pub struct Context<'a> {
    pub engine: &'a Engine,
    pub args: &'a MkillumArgs,
    /// The scene's light sources, found on first use (after upstream has read the octree).
    pub sources: &'a std::cell::OnceCell<Vec<Source>>,
    /// A private directory for our helper files.
    pub scratch: &'a Path,
}

fn origins(
    surf: &Surface,
    frame: &Frame,
    thickness: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<V3> {
    (0..n)
        .map(|_| sub(surf.sample_point(frame, rng), scale(frame.z, thickness)))
        .collect()
}

/// What the explicit sampling found at the surface.
struct Explicit {
    e: Vec<[f64; 3]>,
    sampled: Vec<String>,
    unattributed: f64,
    warnings: Vec<String>,
}

/// Samples every light source explicitly: upstream's own sources through rcontrib (binned
/// per incident patch), the others with aimed rays; checks that the attributed light is all
/// of upstream's direct light.
fn explicit(
    ctx: &Context,
    frame: &Frame,
    cols: &Basis,
    pts: &[V3],
    interpolate: bool,
    rng: &mut ChaCha8Rng,
) -> Result<Explicit, Error> {
    let ninc = cols.len();
    let out_dir = scale(frame.z, -1.0);
    // Upstream's direct light first: a broken octree is upstream's to report.
    let direct = direct::direct(ctx.engine, ctx.args, pts, out_dir)?;
    let direct_total: f64 = direct.iter().sum();
    let all: &[Source] = match ctx.sources.get() {
        Some(v) => v,
        None => {
            let v = super::sources::find(ctx.engine, &ctx.args.octree)?;
            ctx.sources.get_or_init(|| v)
        }
    };
    let aimed = to_aim(all)?;
    let (found, unattributed, warnings) = attribution(ctx, all, direct_total, pts, out_dir)?;
    let mut e_src = if found.is_empty() {
        vec![[0.0; 3]; ninc]
    } else {
        binned(ctx, &found, frame, cols, pts, interpolate)?
    };
    let mut sampled = found;
    if !aimed.is_empty() {
        let (e, totals) = direct::aimed(ctx.engine, ctx.args, &aimed, pts, frame, cols, rng)?;
        for i in 0..ninc {
            for c in 0..3 {
                e_src[i][c] += e[i][c];
            }
        }
        for (s, t) in aimed.iter().zip(&totals) {
            let n = format!(
                "{} (inside {})",
                s.modifier,
                s.inside.as_deref().unwrap_or("")
            );
            if *t > 0.0 && !sampled.contains(&n) {
                sampled.push(n);
            }
        }
    }
    Ok(Explicit {
        e: e_src,
        sampled,
        unattributed,
        warnings,
    })
}

/// The sources upstream does not sample that mkillum aims rays at; an error for those no
/// ray can reach.
fn to_aim(all: &[Source]) -> Result<Vec<&Source>, Error> {
    let mut aimed: Vec<&Source> = Vec::new();
    // (An illum inside shows rays its alternate material, a glow of radius 0 itself.)
    for s in all.iter().filter(|s| s.needs_aiming()) {
        if s.shape == "source" {
            return Err(Error::Input {
                origin: s.origin.clone(),
                what: format!(
                    "{}: upstream Radiance ignores a distant `source` inside an instance (no ray reaches it, the direct calculation does not sample it), so it lights nothing in any Radiance program; put it in the top-level scene (its own file given to oconv)",
                    s.describe()
                ),
            });
        }
        if s.bound.is_none() {
            return Err(Error::Input {
                origin: s.origin.clone(),
                what: format!(
                    "{}: mkillum cannot aim rays at a {} inside an instance; put it in the top-level scene",
                    s.describe(),
                    s.shape
                ),
            });
        }
        aimed.push(s);
    }

    Ok(aimed)
}

/// The modifiers that carry upstream's direct light (rcontrib's attribution), the share it
/// could not attribute, and the warnings to give; an error above [`UNATTRIBUTED_ERROR`].
fn attribution(
    ctx: &Context,
    all: &[Source],
    direct_total: f64,
    pts: &[V3],
    out_dir: V3,
) -> Result<(Vec<String>, f64, Vec<String>), Error> {
    let mut warnings = Vec::new();
    let mut candidates: Vec<String> = Vec::new();
    for s in all.iter().filter(|s| s.is_direct()) {
        if !candidates.contains(&s.modifier) {
            candidates.push(s.modifier.clone());
        }
    }
    let mut found = Vec::new();
    let mut unattributed = 0.0;
    if direct_total > 0.0 {
        let shares =
            direct::attribute(ctx.engine, ctx.args, ctx.scratch, &candidates, pts, out_dir)?;
        let mut attributed = 0.0;
        for (m, t) in candidates.iter().zip(&shares) {
            if *t > 0.0 {
                found.push(m.clone());
                attributed += t;
            }
        }
        unattributed = ((direct_total - attributed) / direct_total).max(0.0);
        if unattributed > UNATTRIBUTED_QUIET {
            let silent: Vec<String> = all
                .iter()
                .filter(|s| s.is_direct() && !found.contains(&s.modifier))
                .map(|s| format!("{} at {}", s.describe(), s.origin))
                .collect();
            let named = if found.is_empty() && silent.is_empty() {
                "no light source was found in the scene".to_string()
            } else {
                format!(
                    "sampled: {}; found but without light here: {}",
                    if found.is_empty() {
                        "none".into()
                    } else {
                        found.join(", ")
                    },
                    if silent.is_empty() {
                        "none".into()
                    } else {
                        silent.join("; ")
                    }
                )
            };
            let what = format!(
                "{:.1} % of the direct light on it (upstream rtrace -I) could not be attributed to a light source's modifier by rcontrib ({named})",
                100.0 * unattributed
            );
            if unattributed > UNATTRIBUTED_ERROR {
                return Err(Error::Upstream(format!(
                    "{what}; mkillum will not leave more than {:.0} % to chance: please report the scene",
                    100.0 * UNATTRIBUTED_ERROR
                )));
            }
            warnings.push(format!("{what}; that share is left out"));
        }
    }

    Ok((found, unattributed, warnings))
}

/// Light of the attributed modifiers per incident patch: rcontrib bins each shadow ray by
/// the patch of its propagation direction; a distant source's total may instead be spread
/// over the patches around its direction (`x=i`).
fn binned(
    ctx: &Context,
    found: &[String],
    frame: &Frame,
    cols: &Basis,
    pts: &[V3],
    interpolate: bool,
) -> Result<Vec<[f64; 3]>, Error> {
    let ninc = cols.len();
    let out_dir = scale(frame.z, -1.0);
    let mut e_src = vec![[0.0; 3]; ninc];
    let rays: Vec<(V3, V3)> = pts.iter().map(|p| (*p, out_dir)).collect();
    let cal = ctx.scratch.join("incident.cal");
    std::fs::write(&cal, cal_text(cols)).map_err(|source| Error::Io {
        path: cal.clone(),
        source,
    })?;
    let f = |v: V3| format!("{:e}*Dx + {:e}*Dy + {:e}*Dz", v[0], v[1], v[2]);
    let expr = format!(
        "cf_inc = cf_patch(-({}), -({}), -({}))",
        f(frame.x),
        f(frame.y),
        f(frame.z)
    );
    let base = direct::rcontrib_base(ctx.args, true);
    let mut opts = base.clone();
    opts.extend([
        "-f".into(),
        cal.display().to_string(),
        "-e".into(),
        expr,
        "-b".into(),
        "cf_inc".into(),
        "-bn".into(),
        ninc.to_string(),
    ]);
    for m in found {
        opts.extend(["-m".to_string(), m.clone()]);
    }
    let binned = rcontrib(ctx.engine, ctx.args, &opts, &rays, 3 * ninc * found.len())?;
    let mut per_mod = vec![vec![[0.0; 3]; ninc]; found.len()];
    for r in &binned {
        for (m, em) in per_mod.iter_mut().enumerate() {
            for i in 0..ninc {
                for c in 0..3 {
                    em[i][c] += r[(m * ninc + i) * 3 + c] / pts.len() as f64;
                }
            }
        }
    }
    let dirs = if interpolate {
        source_directions(ctx, &base, found, frame, pts)?
    } else {
        vec![None; found.len()]
    };
    for (m, em) in per_mod.iter().enumerate() {
        match dirs[m] {
            // One distant source: its light spread over the incident patches around
            // its direction, with weights that vary continuously with it.
            Some(p) => {
                let total: [f64; 3] = em
                    .iter()
                    .fold([0.0; 3], |a, v| [a[0] + v[0], a[1] + v[1], a[2] + v[2]]);
                for (i, w) in super::interp::weights(cols, p) {
                    for c in 0..3 {
                        e_src[i][c] += w * total[c];
                    }
                }
            }
            None => {
                for i in 0..ninc {
                    for c in 0..3 {
                        e_src[i][c] += em[i][c];
                    }
                }
            }
        }
    }
    Ok(e_src)
}

/// How a surface's incoming light is sampled (mkillum's `s=`, `t=`, `x=`, and the seed of
/// its random numbers).
#[derive(Debug, Clone, Copy)]
pub struct Sampling {
    /// Random rays per incident patch (`s=`).
    pub samples: usize,
    /// The rays start this far behind the surface, on its exterior side (`t=`).
    pub thickness: f64,
    /// The sun spread over the patches around its direction (`x=i`).
    pub interpolate: bool,
    pub seed: u64,
}

/// Measures the incoming light for every incident patch of `cols`.
pub fn incoming(ctx: &Context, surf: &Surface, frame: &Frame, cols: &Basis, s: &Sampling) -> Result<Incoming, Error> {
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let pts = origins(surf, frame, s.thickness, SOURCE_POINTS, &mut rng);
    let ex = explicit(ctx, frame, cols, &pts, s.interpolate, &mut rng)?;
    let e_src = ex.e;
    let sources = if ex.sampled.is_empty() {
        Sources::None
    } else if ex.unattributed > UNATTRIBUTED_QUIET {
        Sources::Partial {
            sampled: ex.sampled,
            unattributed: ex.unattributed,
        }
    } else {
        Sources::Explicit(ex.sampled)
    };
    let mut e = e_src.clone();
    if s.samples > 0 {
        random_rays(ctx, surf, frame, cols, s, &mut rng, &mut e)?;
    }
    if e.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::Upstream(
            "rtrace returned a value that is not a number".into(),
        ));
    }
    Ok(Incoming {
        e,
        e_sources: e_src,
        sources,
        warnings: ex.warnings,
    })
}

/// Random rays, s per incident patch, from random points, outward through the patch, added
/// to `e`. Every light-emitting surface that could be sampled was: rays see them black.
fn random_rays(
    ctx: &Context,
    surf: &Surface,
    frame: &Frame,
    cols: &Basis,
    s: &Sampling,
    rng: &mut ChaCha8Rng,
    e: &mut [[f64; 3]],
) -> Result<(), Error> {
    let (ninc, samples) = (cols.len(), s.samples);
    let extra = ["-dv-"];
    // `-n N`: N rtrace processes of our own, each given a fixed share of every batch.
    // (rtrace's own `-n` hands rays to whichever worker is free, and each worker counts
    // its own samples for -u- correlated sampling, so its ambient values changed from
    // run to run; a fixed share makes a run with the same N reproducible.)
    let mut procs = (0..ctx.args.nproc.max(1))
        .map(|_| {
            Rtrace::new(&ctx.args.octree)
                .options(direct::rtrace_options(ctx.args, &extra))
                .search(".")
                .spawn(ctx.engine)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let omega = cols.proj_solid_angles();
    let batch_cols = (65_536 / samples).max(1);
    let mut i0 = 0;
    while i0 < ninc {
        let i1 = (i0 + batch_cols).min(ninc);
        let mut rays = Vec::with_capacity((i1 - i0) * samples);
        for i in i0..i1 {
            patch_rays(surf, frame, cols, i, s, rng, &mut rays);
        }
        let vals = trace_shared(&mut procs, &rays)?;
        for (k, i) in (i0..i1).enumerate() {
            let mut sum = [0.0; 3];
            for v in &vals[k * samples..(k + 1) * samples] {
                for c in 0..3 {
                    sum[c] += v[c] as f64;
                }
            }
            for c in 0..3 {
                e[i][c] += sum[c] / samples as f64 * omega[i];
            }
        }
        i0 = i1;
    }
    for p in procs {
        p.finish()?;
    }
    Ok(())
}

/// `s.samples` rays into incident patch `i`: a Latin hypercube over the patch (stratified in
/// both coordinates), from random points of the surface.
fn patch_rays(surf: &Surface, frame: &Frame, cols: &Basis, i: usize, s: &Sampling, rng: &mut ChaCha8Rng, rays: &mut Vec<Ray>) {
    let samples = s.samples;
    let mut perm: Vec<usize> = (0..samples).collect();
    perm.shuffle(rng);
    for (j, pj) in perm.iter().enumerate() {
        let u1 = (j as f64 + rng.r#gen::<f64>()) / samples as f64;
        let u2 = (*pj as f64 + rng.r#gen::<f64>()) / samples as f64;
        let w = cols.sample(i, u1, u2);
        let p = sub(surf.sample_point(frame, rng), scale(frame.z, s.thickness));
        rays.push(Ray::new(p, scale(frame.to_world(w), -1.0)));
    }
}

/// Traces `rays` on several processes at once, process k taking the k-th contiguous share,
/// and returns the values in ray order.
fn trace_shared(
    procs: &mut [crate::radiance::rtrace::RtraceProcess],
    rays: &[Ray],
) -> Result<Vec<[f32; 3]>, Error> {
    if procs.len() == 1 {
        return Ok(procs[0].trace(rays)?);
    }
    let share = rays.len().div_ceil(procs.len()).max(1);
    let results: Vec<Result<Vec<[f32; 3]>, crate::radiance::Error>> = std::thread::scope(|s| {
        let handles: Vec<_> = procs
            .iter_mut()
            .zip(rays.chunks(share).chain(std::iter::repeat(&[][..])))
            .map(|(p, chunk)| s.spawn(move || p.trace(chunk)))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(crate::radiance::Error::Protocol {
                        program: "rtrace".into(),
                        what: "tracing thread panicked".into(),
                    })
                })
            })
            .collect()
    });
    let mut out = Vec::with_capacity(rays.len());
    for r in results {
        out.extend(r?);
    }
    Ok(out)
}

/// The propagation direction (BSDF frame) of each modifier's light when it comes from one
/// direction (a distant source such as the sun): from the irradiance on the six faces of a
/// small cube, E(+a) - E(-a) = E·d_a for one unshadowed distant source, checked at several
/// points. None for a modifier whose light is not of that kind.
fn source_directions(
    ctx: &Context,
    base: &[String],
    found: &[String],
    frame: &Frame,
    pts: &[V3],
) -> Result<Vec<Option<V3>>, Error> {
    let axes = [
        frame.x,
        scale(frame.x, -1.0),
        frame.y,
        scale(frame.y, -1.0),
        frame.z,
        scale(frame.z, -1.0),
    ];
    let use_pts: Vec<V3> = pts.iter().take(16).copied().collect();
    let mut rays = Vec::new();
    for p in &use_pts {
        for a in axes {
            rays.push((*p, a));
        }
    }
    let mut opts = base.to_vec();
    for m in found {
        opts.extend(["-m".to_string(), m.clone()]);
    }
    let vals = rcontrib(ctx.engine, ctx.args, &opts, &rays, 3 * found.len())?;
    let mut out = Vec::with_capacity(found.len());
    for m in 0..found.len() {
        let e = |ray: usize| {
            super::output::bright([vals[ray][3 * m], vals[ray][3 * m + 1], vals[ray][3 * m + 2]])
        };
        let mut dirs = Vec::new();
        for k in 0..use_pts.len() {
            let v: Vec<f64> = (0..6).map(|a| e(6 * k + a)).collect();
            let d = [v[0] - v[1], v[2] - v[3], v[4] - v[5]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if len > 0.0 {
                // One distant source: the faces facing away see nothing of it.
                let sum: f64 = v.iter().sum();
                let l1 = d[0].abs() + d[1].abs() + d[2].abs();
                if (sum - l1).abs() > 0.02 * sum {
                    dirs.clear();
                    break;
                }
                dirs.push(scale(d, -1.0 / len));
            }
        }
        // Radiance samples the sun's disk: the estimates scatter by a fraction of a degree.
        let mean = dirs
            .iter()
            .fold([0.0; 3], |a, d| super::geometry::add(a, *d));
        let len = super::geometry::norm(mean);
        let mean = scale(mean, 1.0 / len);
        let ok = !dirs.is_empty()
            && len > 0.0
            && dirs
                .iter()
                .all(|d| super::geometry::dot(*d, mean) > 1f64.to_radians().cos())
            && mean[2] > 0.0;
        out.push(ok.then_some(mean));
    }
    Ok(out)
}
