//! Measuring the direct light on a BSDF surface: the total that upstream's direct calculation
//! gives (rtrace -I), the share rcontrib attributes to each source modifier, and the light of
//! sources upstream does not sample (inside instances and meshes), gathered with rays aimed
//! at them.

use super::Error;
use super::geometry::{Frame, V3, cross, dot, norm, scale};
use super::options::MkillumArgs;
use super::sources::Source;
use super::upstream;
use crate::basis::Basis;
use crate::engine::Engine;
use crate::radiance::RenderOptions;
use crate::radiance::rtrace::{Ray, Rtrace};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// The last value the user gave to an rtrace option, or upstream rtrace's default.
fn user_value(args: &MkillumArgs, opt: &str, default: &str) -> String {
    let o = &args.rtrace_opts;
    o.iter()
        .rposition(|w| w == opt)
        .and_then(|k| o.get(k + 1))
        .cloned()
        .unwrap_or_else(|| default.to_string())
}

/// Source sampling options for every direct-light run, so that rtrace and rcontrib (whose
/// defaults differ: -dj 0.9, -dr 3) sample the sources alike. `jitter`: the user's -dj, else 0.
pub fn source_options(args: &MkillumArgs, jitter: bool) -> Vec<String> {
    let mut v: Vec<String> = ["-dt", "0", "-dc", "1"].map(String::from).to_vec();
    let dj = if jitter {
        user_value(args, "-dj", "0")
    } else {
        "0".into()
    };
    v.extend(["-dj".into(), dj]);
    v.extend(["-ds".into(), user_value(args, "-ds", "0.2")]);
    v.extend(["-dr".into(), user_value(args, "-dr", "2")]);
    v.extend(["-dp".into(), user_value(args, "-dp", "512")]);
    // The user's choice of correlated sampling holds for rcontrib too (-u- reproduces).
    if let Some(u) = args
        .rtrace_opts
        .iter()
        .rev()
        .find(|o| o.starts_with("-u") && o.len() <= 3)
    {
        v.push(u.clone());
    }
    v
}

/// Options for our rtrace runs: the user's, then ours (later options win in rtrace).
pub fn rtrace_options(args: &MkillumArgs, extra: &[&str]) -> RenderOptions {
    let mut extra_v: Vec<String> = args.rtrace_opts.clone();
    extra_v.extend(extra.iter().map(|s| s.to_string()));
    RenderOptions {
        extra: extra_v,
        ..Default::default()
    }
}

/// Upstream's direct irradiance at each point, looking along `dir` (rtrace -I -ab 0), in
/// brightness.
pub fn direct(engine: &Engine, args: &MkillumArgs, pts: &[V3], dir: V3) -> Result<Vec<f64>, Error> {
    let rays: Vec<Ray> = pts.iter().map(|p| Ray::new(*p, dir)).collect();
    let mut extra = vec!["-ab", "0", "-av", "0", "0", "0", "-aw", "0"];
    let so = source_options(args, false);
    extra.extend(so.iter().map(String::as_str));
    let v = Rtrace::new(&args.octree)
        .options(rtrace_options(args, &extra))
        .irradiance(true)
        .nproc(args.nproc)
        .search(".")
        .run(engine, &rays)?;
    Ok(v.iter()
        .map(|v| super::output::bright([v[0] as f64, v[1] as f64, v[2] as f64]))
        .collect())
}

/// Runs rcontrib on rays (origin, direction) and returns all its values per ray.
pub fn rcontrib(
    engine: &Engine,
    args: &MkillumArgs,
    opts: &[String],
    rays: &[(V3, V3)],
    per_ray: usize,
) -> Result<Vec<Vec<f64>>, Error> {
    let mut all = Vec::new();
    if args.nproc > 1 {
        all.extend(["-n".to_string(), args.nproc.to_string()]);
    }
    all.extend_from_slice(opts);
    let out = run_rays(engine, args, "rcontrib", &all, rays)?;
    let vals: Vec<f64> = out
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

/// Runs an engine program (`opts`, then the octree) on rays (origin, direction), one a line
/// on its input, and returns what it printed.
fn run_rays(
    engine: &Engine,
    args: &MkillumArgs,
    program: &str,
    opts: &[String],
    rays: &[(V3, V3)],
) -> Result<Vec<u8>, Error> {
    let mut c = upstream::command(engine, program);
    // A scene's `!command`s (an octree made without -f) run engine programs by name.
    c.env("PATH", engine.search_path());
    c.args(opts).arg(&args.octree);
    let mut input = String::new();
    for (o, d) in rays {
        input.push_str(&format!(
            "{} {} {} {} {} {}\n",
            o[0], o[1], o[2], d[0], d[1], d[2]
        ));
    }
    let out = upstream::pipe(c, program, input.into_bytes())?;
    if !out.status.success() {
        return Err(Error::Upstream(format!(
            "{program} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    Ok(out.stdout)
}

/// The rcontrib options every run shares: irradiance, direct only, contributions.
pub fn rcontrib_base(args: &MkillumArgs, jitter: bool) -> Vec<String> {
    let mut v: Vec<String> = ["-h", "-faf", "-I+", "-ab", "0", "-V+"]
        .map(String::from)
        .to_vec();
    v.extend(source_options(args, jitter));
    v
}

/// Each modifier's share of the direct light at the points (sum of brightness over points).
pub fn attribute(
    engine: &Engine,
    args: &MkillumArgs,
    scratch: &Path,
    modifiers: &[String],
    pts: &[V3],
    dir: V3,
) -> Result<Vec<f64>, Error> {
    if modifiers.is_empty() {
        return Ok(Vec::new());
    }
    // A file, so that any name reaches rcontrib as it is (dots, dashes, a leading '-').
    let mods_file = scratch.join("modifiers.txt");
    std::fs::write(&mods_file, modifiers.join("\n") + "\n").map_err(|source| Error::Io {
        path: mods_file.clone(),
        source,
    })?;
    let mut opts = rcontrib_base(args, false);
    opts.extend(["-M".to_string(), mods_file.display().to_string()]);
    let rays: Vec<(V3, V3)> = pts.iter().map(|p| (*p, dir)).collect();
    let per = rcontrib(engine, args, &opts, &rays, 3 * modifiers.len())?;
    Ok((0..modifiers.len())
        .map(|k| {
            per.iter()
                .map(|r| super::output::bright([r[3 * k], r[3 * k + 1], r[3 * k + 2]]))
                .sum()
        })
        .collect())
}

/// Rays aimed at each point of a source's bounding sphere, per surface point.
const AIMED_RAYS: usize = 64;

/// One aimed ray and what its light counts for.
struct Aim {
    /// Origin (a surface point) and direction.
    ray: (V3, V3),
    /// Index of the source aimed at.
    source: usize,
    /// Incident patch the ray arrives in.
    patch: usize,
    /// Its weight: cosine at the surface × solid angle per ray, averaged over the points.
    weight: f64,
    /// Distance from the point to the centre of the source's bounding sphere, and its radius.
    dist: f64,
    radius: f64,
}

/// Light of sources upstream does not sample, through the surface per incident patch (RGB,
/// averaged over the points), and each source's total brightness: rays from every point
/// aimed into the cone of the source's bounding sphere, traced by rtrace with sources
/// visible (`-dv+`, `-ab 0`), keeping only those that end on the source itself.
pub fn aimed(
    engine: &Engine,
    args: &MkillumArgs,
    sources: &[&Source],
    pts: &[V3],
    frame: &Frame,
    cols: &Basis,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<[f64; 3]>, Vec<f64>), Error> {
    let aims = aim_rays(sources, pts, frame, cols, rng)?;
    let mut e = vec![[0.0; 3]; cols.len()];
    let mut totals = vec![0.0; sources.len()];
    if aims.is_empty() {
        return Ok((e, totals));
    }
    let rays: Vec<(V3, V3)> = aims.iter().map(|a| a.ray).collect();
    let lines = trace_visible(engine, args, &rays)?;
    for (l, a) in lines.iter().zip(&aims) {
        let Some(v) = hit_on_source(l, sources[a.source], a) else {
            continue;
        };
        for c in 0..3 {
            e[a.patch][c] += v[c] * a.weight;
        }
        totals[a.source] += super::output::bright(v) * a.weight;
    }
    Ok((e, totals))
}

/// The rays from every point into every source's cone that arrive through the surface
/// (from outside, in a patch of `cols`), each with what it counts for.
fn aim_rays(
    sources: &[&Source],
    pts: &[V3],
    frame: &Frame,
    cols: &Basis,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Aim>, Error> {
    let out_dir = scale(frame.z, -1.0);
    let n = (AIMED_RAYS as f64).sqrt().round() as usize;
    let mut aims = Vec::new();
    for (k, s) in sources.iter().enumerate() {
        let (c, r) = s.bound.expect("aimed sources have a bound");
        for p in pts {
            let to = [c[0] - p[0], c[1] - p[1], c[2] - p[2]];
            let d = norm(to);
            if d <= r {
                return Err(Error::Input {
                    origin: s.origin.clone(),
                    what: format!(
                        "{}: the BSDF surface is within its bounding sphere, where mkillum cannot aim rays at it",
                        s.describe()
                    ),
                });
            }
            let cos_a = (1.0 - (r / d).powi(2)).max(0.0).sqrt();
            let omega = 2.0 * std::f64::consts::PI * (1.0 - cos_a);
            for dir in cone_directions(scale(to, 1.0 / d), cos_a, n, rng) {
                let cos_w = dot(dir, out_dir);
                if cos_w <= 0.0 {
                    continue;
                }
                let Some(patch) = cols.patch_of(frame.to_local(scale(dir, -1.0))) else {
                    continue;
                };
                aims.push(Aim {
                    ray: (*p, dir),
                    source: k,
                    patch,
                    weight: cos_w * omega / (n * n) as f64 / pts.len() as f64,
                    dist: d,
                    radius: r,
                });
            }
        }
    }
    Ok(aims)
}

/// n × n directions uniform in solid angle over the cone of axis `w` and half-angle
/// cos⁻¹ `cos_a`, stratified (two draws of `rng` per direction, in this order).
fn cone_directions(w: V3, cos_a: f64, n: usize, rng: &mut ChaCha8Rng) -> Vec<V3> {
    let (u, v) = perpendiculars(w);
    let mut dirs = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let ct = 1.0 - (i as f64 + rng.r#gen::<f64>()) / n as f64 * (1.0 - cos_a);
            let st = (1.0 - ct * ct).max(0.0).sqrt();
            let ph = 2.0 * std::f64::consts::PI * (j as f64 + rng.r#gen::<f64>()) / n as f64;
            dirs.push([
                w[0] * ct + st * (ph.cos() * u[0] + ph.sin() * v[0]),
                w[1] * ct + st * (ph.cos() * u[1] + ph.sin() * v[1]),
                w[2] * ct + st * (ph.cos() * u[2] + ph.sin() * v[2]),
            ]);
        }
    }
    dirs
}

/// rtrace's line per ray with sources visible: surface name, modifier, value, distance
/// (`-osmvL`).
fn trace_visible(
    engine: &Engine,
    args: &MkillumArgs,
    rays: &[(V3, V3)],
) -> Result<Vec<String>, Error> {
    let mut opts = args.rtrace_opts.clone();
    opts.extend(
        ["-h", "-ab", "0", "-av", "0", "0", "0", "-aw", "0", "-dv+", "-osmvL"].map(String::from),
    );
    let out = run_rays(engine, args, "rtrace", &opts, rays)?;
    let text = String::from_utf8_lossy(&out);
    let lines: Vec<String> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(String::from)
        .collect();
    if lines.len() != rays.len() {
        return Err(Error::Upstream(format!(
            "rtrace returned {} lines for {} rays",
            lines.len(),
            rays.len()
        )));
    }
    Ok(lines)
}

/// The value an aimed ray brought back, when it ended on the source's own copy (not another
/// instance of it) inside its glow radius; None for anything else it hit.
fn hit_on_source(line: &str, s: &Source, a: &Aim) -> Option<[f64; 3]> {
    let f: Vec<&str> = line
        .split('\t')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    // A mesh's faces are named by upstream (M-Tri), not after the mesh.
    if f.len() < 6 || (s.shape != "mesh" && f[0] != s.name) || f[1] != s.modifier {
        return None;
    }
    let num = |x: &str| x.parse::<f64>().unwrap_or(0.0);
    let dist = num(f[5]);
    if dist > a.dist + a.radius + 1e-6 || dist < a.dist - a.radius - 1e-6 {
        return None;
    }
    if let Some(g) = s.glow_radius
        && g > 0.0
        && dist > g
    {
        return None;
    }
    Some([num(f[2]), num(f[3]), num(f[4])])
}

fn perpendiculars(w: V3) -> (V3, V3) {
    let a = if w[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = cross(w, a);
    let u = scale(u, 1.0 / norm(u));
    (u, cross(w, u))
}
