//! The light arriving at a BSDF surface, per incident patch: random rays through a
//! persistent upstream rtrace, plus light sources sampled explicitly with upstream rcontrib.

use super::Error;
use super::geometry::{Frame, Surface, V3, scale, sub};
use super::options::MkillumArgs;
use super::output::cal_text;
use super::upstream;
use crate::basis::Basis;
use crate::engine::Engine;
use crate::radiance::RenderOptions;
use crate::radiance::rtrace::{Ray, Rtrace};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::process::Stdio;

/// Points used for the explicit source sampling (and the direct-light check).
pub const SOURCE_POINTS: usize = 256;

/// How the light sources were handled.
#[derive(Debug, Clone, PartialEq)]
pub enum Sources {
    /// None reach the surface's exterior side.
    None,
    /// Sampled explicitly (these modifiers); random rays see them black (`-dv-`).
    Explicit(Vec<String>),
    /// Some light could not be attributed to a modifier: random rays only.
    RaysOnly,
}

pub struct Incoming {
    /// Irradiance per incident patch (RGB), from the exterior side, through the surface.
    pub e: Vec<[f64; 3]>,
    /// The part of it that came from explicit source sampling.
    pub e_sources: Vec<[f64; 3]>,
    pub sources: Sources,
}

pub struct Context<'a> {
    pub engine: &'a Engine,
    pub args: &'a MkillumArgs,
    /// Candidate modifier names found in the octree.
    pub candidates: &'a [String],
    /// A private directory for our helper files.
    pub scratch: &'a Path,
}

/// Names in the octree: NUL-terminated printable strings of a frozen octree; for an octree
/// that refers to scene files, the words of those files too. Over-inclusive on purpose:
/// rcontrib ignores names that are no modifier.
pub fn candidate_names(octree: &Path) -> Result<Vec<String>, Error> {
    let bytes = std::fs::read(octree).map_err(|source| Error::Io {
        path: octree.to_path_buf(),
        source,
    })?;
    let start = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .map(|p| p + 2)
        .unwrap_or(0);
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    let mut push = |w: &str, out: &mut Vec<String>| {
        if !w.is_empty()
            && w.len() < 256
            && w != "void"
            && w.parse::<f64>().is_err()
            && seen.insert(w.to_string())
        {
            out.push(w.to_string());
        }
    };
    let mut files = Vec::new();
    for chunk in bytes[start..].split(|b| *b == 0) {
        // Strip a leading length/type byte that may precede a name.
        let s: &[u8] = match chunk.iter().position(|b| b.is_ascii_graphic()) {
            Some(p) => &chunk[p..],
            None => continue,
        };
        if s.len() >= 1 && s.iter().all(|b| b.is_ascii_graphic()) {
            let w = String::from_utf8_lossy(s).into_owned();
            if Path::new(&w).is_file() {
                files.push(w.clone());
            }
            push(&w, &mut out);
        }
    }
    for f in files {
        if let Ok(text) = std::fs::read(&f) {
            if text.len() < 64 << 20 {
                for w in String::from_utf8_lossy(&text).split_whitespace() {
                    push(w, &mut out);
                }
            }
        }
    }
    Ok(out)
}

/// Options for our rtrace runs: the user's, then ours (later options win in rtrace).
fn rtrace_options(args: &MkillumArgs, extra: &[&str]) -> RenderOptions {
    let mut extra_v: Vec<String> = args.rtrace_opts.clone();
    extra_v.extend(extra.iter().map(|s| s.to_string()));
    RenderOptions {
        extra: extra_v,
        ..Default::default()
    }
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

/// Runs rcontrib on rays (origin, direction) and returns all its values per ray.
fn rcontrib(
    ctx: &Context,
    opts: &[String],
    rays: &[(V3, V3)],
    per_ray: usize,
) -> Result<Vec<Vec<f64>>, Error> {
    let mut c = upstream::command(ctx.engine, "rcontrib");
    if ctx.args.nproc > 1 {
        c.args(["-n".to_string(), ctx.args.nproc.to_string()]);
    }
    c.args(opts).arg(&ctx.args.octree);
    c.stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let child = c
        .spawn()
        .map_err(|e| Error::Upstream(format!("cannot start rcontrib: {e}")))?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    let mut input = String::new();
    for (o, d) in rays {
        input.push_str(&format!(
            "{} {} {} {} {} {}\n",
            o[0], o[1], o[2], d[0], d[1], d[2]
        ));
    }
    let out = crate::radiance::feed_and_wait(child, input.into_bytes())
        .map_err(|e| Error::Upstream(e.to_string()))?;
    if !out.status.success() {
        return Err(Error::Upstream(format!(
            "rcontrib failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let vals: Vec<f64> = out
        .stdout
        .chunks_exact(4)
        .map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]]) as f64)
        .collect();
    if vals.len() != rays.len() * per_ray {
        return Err(Error::Upstream(format!(
            "rcontrib returned {} values, expected {}",
            vals.len(),
            rays.len() * per_ray
        )));
    }
    Ok(vals.chunks(per_ray).map(|c| c.to_vec()).collect())
}

/// Measures the incoming light for every incident patch of `cols`.
pub fn incoming(
    ctx: &Context,
    surf: &Surface,
    frame: &Frame,
    cols: &Basis,
    samples: usize,
    thickness: f64,
    interpolate: bool,
    seed: u64,
) -> Result<Incoming, Error> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let ninc = cols.len();
    let out_dir = scale(frame.z, -1.0);

    // Direct light from all sources at the source points (rtrace -I, no ambient).
    let pts = origins(surf, frame, thickness, SOURCE_POINTS, &mut rng);
    let rays: Vec<Ray> = pts.iter().map(|p| Ray::new(*p, out_dir)).collect();
    let direct = Rtrace::new(&ctx.args.octree)
        .options(rtrace_options(
            ctx.args,
            &["-ab", "0", "-av", "0", "0", "0", "-aw", "0"],
        ))
        .irradiance(true)
        .nproc(ctx.args.nproc)
        .search(".")
        .run(ctx.engine, &rays)?;
    let direct_total: f64 = direct
        .iter()
        .map(|v| super::output::bright([v[0] as f64, v[1] as f64, v[2] as f64]))
        .sum();

    let mut e_src = vec![[0.0; 3]; ninc];
    let mut sources = Sources::None;
    if direct_total > 0.0 {
        let ray_pairs: Vec<(V3, V3)> = pts.iter().map(|p| (*p, out_dir)).collect();
        let mods_file = ctx.scratch.join("modifiers.txt");
        std::fs::write(&mods_file, ctx.candidates.join("\n") + "\n").map_err(|source| {
            Error::Io {
                path: mods_file.clone(),
                source,
            }
        })?;
        let mut base = [
            "-h", "-faf", "-I+", "-ab", "0", "-V+", "-dt", "0", "-dc", "1",
        ]
        .map(String::from)
        .to_vec();
        // The user's choice of correlated sampling holds for rcontrib too (-u- reproduces).
        if let Some(u) = ctx
            .args
            .rtrace_opts
            .iter()
            .rev()
            .find(|o| o.starts_with("-u") && o.len() <= 3)
        {
            base.push(u.clone());
        }
        let mut opts = base.clone();
        opts.extend(["-M".to_string(), mods_file.display().to_string()]);
        let per_mod = if ctx.candidates.is_empty() {
            Vec::new()
        } else {
            // Should rcontrib refuse a candidate name, the random rays keep the sources.
            rcontrib(ctx, &opts, &ray_pairs, 3 * ctx.candidates.len()).unwrap_or_default()
        };
        let mut found = Vec::new();
        let mut found_total = 0.0;
        for (k, name) in ctx.candidates.iter().enumerate() {
            let t: f64 = per_mod
                .iter()
                .map(|r| super::output::bright([r[3 * k], r[3 * k + 1], r[3 * k + 2]]))
                .sum();
            if t > 0.0 {
                found.push(name.clone());
                found_total += t;
            }
        }
        // The explicit sampling must account for all the direct light, else rays keep it.
        if !found.is_empty() && (found_total - direct_total).abs() <= 0.02 * direct_total {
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
            for m in &found {
                opts.extend(["-m".to_string(), m.clone()]);
            }
            let binned = rcontrib(ctx, &opts, &ray_pairs, 3 * ninc * found.len())?;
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
                source_directions(ctx, &base, &found, frame, &pts)?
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
            sources = Sources::Explicit(found);
        } else {
            sources = Sources::RaysOnly;
        }
    }

    // Random rays, s per incident patch, from random points, outward through the patch.
    let mut extra = vec![];
    if matches!(sources, Sources::Explicit(_)) {
        extra.push("-dv-");
    }
    let mut e = e_src.clone();
    if samples > 0 {
        // `-n N`: N rtrace processes of our own, each given a fixed share of every batch.
        // (rtrace's own `-n` hands rays to whichever worker is free, and each worker counts
        // its own samples for -u- correlated sampling, so its ambient values changed from
        // run to run; a fixed share makes a run with the same N reproducible.)
        let mut procs = (0..ctx.args.nproc.max(1))
            .map(|_| {
                Rtrace::new(&ctx.args.octree)
                    .options(rtrace_options(ctx.args, &extra))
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
                // Latin hypercube over the patch: stratified in both coordinates.
                let mut perm: Vec<usize> = (0..samples).collect();
                perm.shuffle(&mut rng);
                for j in 0..samples {
                    let u1 = (j as f64 + rng.r#gen::<f64>()) / samples as f64;
                    let u2 = (perm[j] as f64 + rng.r#gen::<f64>()) / samples as f64;
                    let w = cols.sample(i, u1, u2);
                    let p = sub(
                        surf.sample_point(frame, &mut rng),
                        scale(frame.z, thickness),
                    );
                    rays.push(Ray::new(p, scale(frame.to_world(w), -1.0)));
                }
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
    })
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
            .map(|h| h.join().unwrap_or_else(|_| Err(crate::radiance::Error::Protocol { program: "rtrace".into(), what: "tracing thread panicked".into() })))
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
    let vals = rcontrib(ctx, &opts, &rays, 3 * found.len())?;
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
