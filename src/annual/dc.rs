//! Daylight-coefficient matrices by upstream rcontrib, binned by our own patch functions:
//! D (window incident patch ← Reinhart sky patch, from points on the window's exterior
//! side), V (sensor ← window outgoing patch, the window as a glow receiver binned by the
//! matrix's own rows), and the plain glazing's sky coefficients (sensor ← sky patch).

use std::path::Path;

use anyhow::{Context, bail};
use rand::{Rng, SeedableRng};

use crate::basis::Basis;
use crate::engine::Engine;
use crate::radiance::Run;
use crate::radiance::rtrace::{Ray, Rtrace};

/// A dense row-major matrix of f32.
#[derive(Debug, Clone, PartialEq)]
pub struct Mat {
    pub rows: usize,
    pub cols: usize,
    pub v: Vec<f32>,
}

impl Mat {
    pub fn zeros(rows: usize, cols: usize) -> Mat {
        Mat { rows, cols, v: vec![0.0; rows * cols] }
    }
    pub fn at(&self, r: usize, c: usize) -> f32 {
        self.v[r * self.cols + c]
    }
    pub fn set(&mut self, r: usize, c: usize, x: f32) {
        self.v[r * self.cols + c] = x;
    }
}

/// A window's BSDF frame (conventions.md §1): `model::Window::frame()`.
pub use crate::mkillum::geometry::Frame;

/// The frame of a façade window at y = 0 whose room is on +y, up = +Z: x = −X, y = +Z, z = +Y.
pub fn facade() -> Frame {
    Frame::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).expect("a valid frame")
}

/// A CFS window as the matrices see it: its panes and BSDF frame.
pub struct CfsWindow<'a> {
    pub window: &'a crate::model::Window,
    pub frame: Frame,
    /// How far outside the panes rays toward the sky start (model units).
    pub offset: f64,
}

pub(super) fn floats(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks_exact(4).map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]])).collect()
}

/// The Reinhart binning arguments (ground = bin 0, as gendaymtx orders its rows).
pub fn reinhart_args(mf: u32) -> Vec<String> {
    ["-f", "reinhartb.cal", "-p"].iter().map(|s| s.to_string()).chain([format!("MF={mf}")]).chain(
        ["-bn", "Nrbins+1", "-b", "rbin+1", "-m", "skyglow"].iter().map(|s| s.to_string()),
    ).collect()
}

/// D: irradiance on the window from each incident patch (the matrix's columns, propagation
/// directions into the room) per unit radiance of each Reinhart patch. `rays` per patch from
/// jittered points on all panes (by area) just outside the window, directions uniform in projected solid angle in
/// the patch, so that D = Ω_proj(i) × the mean of rcontrib's coefficients.
#[allow(clippy::too_many_arguments)]
pub fn incident_matrix(
    engine: &Engine,
    octree: &Path,
    cwd: &Path,
    win: &CfsWindow,
    cols: &Basis,
    mf: u32,
    rays: usize,
    seed: u64,
) -> anyhow::Result<Mat> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let f = &win.frame;
    let mut input = String::with_capacity(cols.len() * rays * 60);
    let mut n = 0;
    for i in 0..cols.len() {
        let pts = crate::model::panes::exterior_points(win.window, rays, win.offset, &mut rng);
        n = pts.len();
        for p in &pts {
            let d = f.to_world(cols.sample(i, rng.r#gen(), rng.r#gen()));
            input.push_str(&format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], -d[0], -d[1], -d[2]));
        }
    }
    let out = Run::new(engine, "rcontrib")
        .args(["-h", "-faf", "-u-", "-ab", "1", "-ad", "256", "-lw", "1e-4", "-c"])
        .arg(n.to_string())
        .args(reinhart_args(mf))
        .arg(octree)
        .cwd(cwd)
        .output(Some(input.as_bytes()))
        .context("rcontrib for the window's incident matrix D")?;
    let np = super::sky::reinhart_patches(mf);
    let v = floats(&out.stdout);
    if v.len() != cols.len() * np * 3 {
        bail!("rcontrib wrote {} floats for D, expected {} × {np} × 3: {}", v.len(), cols.len(), out.stderr.trim());
    }
    let mut d = Mat::zeros(cols.len(), np);
    for i in 0..cols.len() {
        let w = cols.proj_solid_angle(i) as f32;
        for p in 0..np {
            let c = &v[(i * np + p) * 3..][..3];
            d.set(i, p, w * (0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2]));
        }
    }
    Ok(d)
}

/// The patch-index function of the window's outgoing basis as rcontrib's bin: our own
/// `cf_patch` (mkillum's output `.cal`) of −D in the window's BSDF frame.
pub fn bins_cal(rows: &Basis, f: &Frame, bin: &str) -> String {
    let comp = |a: [f64; 3]| format!("-(Dx*{}+Dy*{}+Dz*{})", a[0], a[1], a[2]);
    format!(
        "{}\n{bin} = cf_patch({}, {}, {});\n",
        crate::mkillum::output::cal_text(rows),
        comp(f.x),
        comp(f.y),
        comp(f.z)
    )
}

/// What one sensor run gives: V per CFS window (sensor ← that window's outgoing patch,
/// irradiance per unit radiance) and the plain glazing's sky coefficients (sensor ← Reinhart
/// patch).
pub struct SensorMatrices {
    pub v: Vec<Mat>,
    pub sky: Mat,
}

/// A CFS window as a glow receiver of the sensor runs: its glow's modifier, the basis its
/// rows are binned by, its BSDF frame.
pub struct Receiver<'a> {
    pub modifier: String,
    pub rows: &'a Basis,
    pub frame: Frame,
}

/// The glow modifier of the `k`-th CFS window in the sensor runs' octree.
pub fn glow_name(k: usize) -> String {
    format!("cfs_glow{k}")
}

/// rcontrib's arguments for the receivers: each window's own copy of the patch functions
/// (two bases may differ), written to `cwd` as `cfs_bins{k}.cal`, and its modifier.
pub fn receiver_args(cwd: &Path, receivers: &[Receiver]) -> anyhow::Result<Vec<String>> {
    let mut a = Vec::new();
    for (k, r) in receivers.iter().enumerate() {
        let name = format!("cfs_bins{k}.cal");
        let text = bins_cal(r.rows, &r.frame, "cf_bin").replace("cf_", &format!("c{k}_"));
        let cal = cwd.join(&name);
        crate::fsutil::write_bytes_atomic(&cal, text.as_bytes()).with_context(|| format!("writing {}", cal.display()))?;
        a.extend(["-f".to_string(), name, "-bn".into(), r.rows.len().to_string(), "-b".into(), format!("c{k}_bin"), "-m".into(), r.modifier.clone()]);
    }
    Ok(a)
}

/// rcontrib -I+ from the sensors with each CFS window its own glow (`Receiver::modifier`,
/// binned by its own function file) and the sky as `skyglow`: every matrix in one run.
#[allow(clippy::too_many_arguments)]
pub fn sensor_matrices(
    engine: &Engine,
    octree: &Path,
    cwd: &Path,
    sensors: &[[f64; 6]],
    receivers: &[Receiver],
    mf: u32,
    ab: u32,
    ad: u32,
) -> anyhow::Result<SensorMatrices> {
    let mut input = String::new();
    for s in sensors {
        input.push_str(&format!("{} {} {} {} {} {}\n", s[0], s[1], s[2], s[3], s[4], s[5]));
    }
    let run = Run::new(engine, "rcontrib")
        .args(["-h", "-faf", "-u-", "-I+", "-ab"])
        .arg(ab.to_string())
        .arg("-ad")
        .arg(ad.to_string())
        .args(["-lw", &format!("{}", 0.5 / ad as f64)]);
    let out = run
        .args(receiver_args(cwd, receivers)?)
        .args(reinhart_args(mf))
        .arg(octree)
        .cwd(cwd)
        .search(cwd)
        .output(Some(input.as_bytes()))
        .context("rcontrib for the sensor matrices V and the plain glazing's coefficients")?;
    let np = super::sky::reinhart_patches(mf);
    let nos: Vec<usize> = receivers.iter().map(|r| r.rows.len()).collect();
    let per = (nos.iter().sum::<usize>() + np) * 3;
    let v = floats(&out.stdout);
    if v.len() != sensors.len() * per {
        bail!("rcontrib wrote {} floats, expected {} sensors × ({nos:?} + {np}) × 3: {}", v.len(), sensors.len(), out.stderr.trim());
    }
    let mut vm: Vec<Mat> = nos.iter().map(|&no| Mat::zeros(sensors.len(), no)).collect();
    let mut sm = Mat::zeros(sensors.len(), np);
    let grey = |c: &[f32]| 0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2];
    for s in 0..sensors.len() {
        let mut r = &v[s * per..][..per];
        for (m, &no) in vm.iter_mut().zip(&nos) {
            for o in 0..no {
                m.set(s, o, grey(&r[o * 3..o * 3 + 3]));
            }
            r = &r[no * 3..];
        }
        for p in 0..np {
            sm.set(s, p, grey(&r[p * 3..][..3]));
        }
    }
    Ok(SensorMatrices { v: vm, sky: sm })
}

/// The share of the window not shadowed from each sun (by anything outside: rays from `n`
/// points on the exterior side toward the sun reach the sky glow of radiance 1 or not).
pub fn sun_visible(
    engine: &Engine,
    octree: &Path,
    cwd: &Path,
    win: &CfsWindow,
    suns: &[[f64; 3]],
    n: usize,
) -> anyhow::Result<Vec<f64>> {
    if suns.is_empty() {
        return Ok(Vec::new());
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let pts = crate::model::panes::exterior_points(win.window, n, win.offset, &mut rng);
    let rays: Vec<Ray> = suns.iter().flat_map(|s| pts.iter().map(move |p| Ray::new(*p, *s))).collect();
    let v = Rtrace::new(octree)
        .options(crate::radiance::RenderOptions { ab: Some(0), ..Default::default() })
        .cwd(cwd)
        .run(engine, &rays)
        .context("rtrace for the sun's shadowing of the window")?;
    Ok(v.chunks(pts.len()).map(|c| c.iter().map(|x| (x[1] as f64).clamp(0.0, 1.0)).sum::<f64>() / pts.len() as f64).collect())
}

/// The sun straight through the plain glazing, hour by hour: rtrace from every sensor
/// toward each sun in `octree` (the room, its glazing, the CFS opening closed, the sky a
/// glow of radiance 1), so the value is the glazing's transmittance along that path (0
/// where a wall is in the way). Returns sensor × sun, times cos(sensor normal, sun).
pub fn sun_through_glazing(
    engine: &Engine,
    octree: &Path,
    cwd: &Path,
    sensors: &[[f64; 6]],
    suns: &[[f64; 3]],
) -> anyhow::Result<Mat> {
    let mut m = Mat::zeros(sensors.len(), suns.len());
    if suns.is_empty() {
        return Ok(m);
    }
    let rays: Vec<Ray> = sensors.iter().flat_map(|s| suns.iter().map(move |d| Ray::new([s[0], s[1], s[2]], *d))).collect();
    let v = Rtrace::new(octree)
        .options(crate::radiance::RenderOptions { ab: Some(0), ..Default::default() })
        .cwd(cwd)
        .run(engine, &rays)
        .context("rtrace for the sun through the plain glazing")?;
    for (s, sen) in sensors.iter().enumerate() {
        for (k, d) in suns.iter().enumerate() {
            let cos = (sen[3] * d[0] + sen[4] * d[1] + sen[5] * d[2]).max(0.0);
            let c = v[s * suns.len() + k];
            m.set(s, k, (cos * (0.265 * c[0] as f64 + 0.670 * c[1] as f64 + 0.065 * c[2] as f64)) as f32);
        }
    }
    Ok(m)
}

/// `k` stratified directions, cosine-weighted about the unit normal `n`.
pub(super) fn cosine_directions(n: [f64; 3], k: usize, rng: &mut impl Rng) -> Vec<[f64; 3]> {
    let a = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let cross = |p: [f64; 3], q: [f64; 3]| [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
    let t = cross(n, a);
    let tl = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    let t = t.map(|x| x / tl);
    let b = cross(n, t);
    let side = (k as f64).sqrt().ceil() as usize;
    let mut out = Vec::with_capacity(k);
    for i in 0..k {
        let (u, v) = (((i % side) as f64 + rng.r#gen::<f64>()) / side as f64, ((i / side) as f64 + rng.r#gen::<f64>()) / k.div_ceil(side) as f64);
        let (r, phi) = (u.sqrt(), std::f64::consts::TAU * v);
        let (x, y, z) = (r * phi.cos(), r * phi.sin(), (1.0 - u).max(0.0).sqrt());
        out.push([0, 1, 2].map(|c| x * t[c] + y * b[c] + z * n[c]));
    }
    out
}
