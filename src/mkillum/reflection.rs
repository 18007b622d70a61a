//! The window as the room sees it: its own reflection (issue 25, docs/mkillum.md
//! "The room side: the file's reflection").
//!
//! The renderer treats a `light` or `illum` hit on its front by an ambient (or specular) ray as
//! black, and an `illum`'s alternate material is shown to eye and shadow rays only, so no
//! material given to the emitter can make the window reflect the room's light into the
//! interreflection calculation (measured: an `illum` whose alternate is a plastic of ρ = 0.5
//! adds nothing at `-ab 1`, the plastic alone 0.278). So the output gets a second surface a
//! hair's breadth on the room side: a `BRTDfunc` that lets every ray through unchanged
//! (specular transmission 1, nothing else behind it changes) and reflects diffusely with the
//! file's room-side reflectance. The block is `Reflection Back`: upstream's BSDF material
//! reflects light arriving on the side its normal points to (the room) with that block and
//! ignores `Reflection Front` there (measured, tests/mkillum_reflection.rs).
//!
//! With `k=e` there is no layer: the emitter carries the reflection of the room's light as
//! the octree mkillum is given holds it ([`room_light`]), which costs nothing at render time.

use super::Error;
use super::geometry::{Frame, Shape, Surface, add, norm, scale, sub};
use super::options::MkillumArgs;
use crate::engine::Engine;
use crate::radiance::rtrace::{Ray, Rtrace};
use rand_chacha::ChaCha8Rng;
use rand::{Rng, SeedableRng};
use super::scene::{Prim, write_prim};
use crate::bsdf::{BsdfFile, Direction, Matrix, Wavelength};
use std::fmt::Write as _;

/// The room-side reflection of a file, as the output renders it.
#[derive(Debug, Clone, PartialEq)]
pub struct Reflectance {
    /// Diffuse reflectance per channel (R, G, B): the block's mean over a uniform incidence.
    pub rgb: [f64; 3],
    /// The visible block's (for `c=n`, as the emitter's grey).
    pub grey: f64,
    /// Every value of the (visible) block is the same: a Lambertian reflector, rendered exactly.
    pub lambertian: bool,
    /// Smallest and largest hemispherical reflectance over the incident patches (visible).
    pub range: (f64, f64),
}

/// The reflectance under a uniform incidence, Σ_i ρ(i) Ω_proj(i) / π with
/// ρ(i) = Σ_o f(o, i) Ω_proj(o) (negative values count as 0, as upstream).
pub fn diffuse_reflectance(m: &Matrix) -> f64 {
    let (wi, wo) = (m.cols.proj_solid_angles(), m.rows.proj_solid_angles());
    let ni = m.ninc();
    let column = |i: usize| -> f64 { wo.iter().enumerate().map(|(o, w)| m.data[o * ni + i].max(0.0) * w).sum() };
    wi.iter().enumerate().map(|(i, w)| column(i) * w).sum::<f64>() / std::f64::consts::PI
}

fn hemispherical_range(m: &Matrix) -> (f64, f64) {
    let wo = m.rows.proj_solid_angles();
    let (ni, no) = (m.ninc(), m.nout());
    (0..ni)
        .map(|i| (0..no).map(|o| m.data[o * ni + i].max(0.0) * wo[o]).sum::<f64>())
        .fold((f64::INFINITY, 0.0_f64), |(a, b), r| (a.min(r), b.max(r)))
}

/// The file's room-side reflection (`Reflection Back`), None when it has none or it reflects
/// nothing. R, G, B come from CIE-X / CIE-Z blocks when the file has them.
pub fn room_side(f: &BsdfFile) -> Option<Reflectance> {
    let y = &f.component(Direction::ReflectionBack, Wavelength::Visible)?.matrix;
    let ry = diffuse_reflectance(y);
    if ry.is_nan() || ry <= 0.0 {
        return None;
    }
    let first = y.data.first().copied().unwrap_or(0.0);
    let lambertian = y.data.iter().all(|v| (v - first).abs() <= 1e-9 * first.abs());
    let xz = |w: Wavelength| f.component(Direction::ReflectionBack, w).map(|c| diffuse_reflectance(&c.matrix));
    let rgb = match (xz(Wavelength::CieX), xz(Wavelength::CieZ)) {
        (Some(x), Some(z)) => {
            let k = crate::bsdf::colour::xyz_to_rgb();
            [0, 1, 2].map(|c| (k[c][0] * x + k[c][1] * ry + k[c][2] * z).max(0.0))
        }
        _ => [ry; 3],
    };
    Some(Reflectance { rgb, grey: ry, lambertian, range: hemispherical_range(y) })
}

/// How far the layer lies in front of the emitter: 1e-4 of the surface's size (far above the
/// renderer's intersection tolerance, far below anything a room holds that close).
pub fn offset(s: &Surface) -> f64 {
    let size = match &s.shape {
        Shape::Polygon(v) => v
            .iter()
            .flat_map(|a| v.iter().map(move |b| norm(sub(*a, *b))))
            .fold(0.0, f64::max),
        Shape::Ring { r1, .. } => 2.0 * r1,
    };
    1e-4 * size
}

/// The layer: material `{m}.refl` and the surface `{name}.refl`, the emitter's shape moved
/// [`offset`] along its normal into the room.
/// `rgb`: the reflectance to write (R, G, B, or the grey for `c=n`).
pub fn layer_text(p: &Prim, s: &Surface, m: &str, rgb: [f64; 3]) -> String {
    let d = scale(s.normal, offset(s));
    let mut q = p.clone();
    match p.ptype.as_str() {
        "ring" => {
            let c = add([p.rargs[0], p.rargs[1], p.rargs[2]], d);
            q.rargs[..3].copy_from_slice(&c);
        }
        _ => {
            for v in q.rargs.chunks_exact_mut(3) {
                let w = add([v[0], v[1], v[2]], d);
                v.copy_from_slice(&w);
            }
        }
    }
    let mat = format!("{m}.refl");
    q.modifier = mat.clone();
    q.name = format!("{}.refl", p.name);
    let mut t = String::new();
    // BRTDfunc: no mirror part, specular transmission 1, no directional part; front diffuse
    // reflectance ρ, nothing on the back, no diffuse transmission.
    let _ = write!(
        t,
        "\nvoid BRTDfunc {mat}\n10 0 0 0 1 1 1 0 0 0 .\n0\n9 {:.6} {:.6} {:.6} 0 0 0 0 0 0\n",
        rgb[0], rgb[1], rgb[2]
    );
    write_prim(&q, &mut t);
    t
}

/// Points over the surface at which `k=e` measures the room's light, and directions per point.
pub const ROOM_POINTS: usize = 32;
pub const ROOM_DIRECTIONS: usize = 16;

/// The irradiance (RGB) on the surface's room side, π times the mean radiance of rays into
/// the room, cosine-distributed (stratified per point), from [`ROOM_POINTS`] random points
/// moved [`offset`] into the room (so that the surface's own output, if the octree holds it,
/// is behind them); upstream rtrace with mkillum's own options. Not rtrace `-I`: 1 cm in
/// front of a `light`, one bounce of `-I` gave 1.61 where two bounces of rays integrate to
/// 1.03 (and `-I` at `-dj 1` 0.84; the rays' radiance agrees with the exact answer's,
/// docs/mkillum.md). The light is the octree's: the room lit by the windows only if it holds
/// their output.
pub fn room_light(engine: &Engine, args: &MkillumArgs, s: &Surface, frame: &Frame, seed: u64) -> Result<[f64; 3], Error> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = scale(s.normal, offset(s));
    let n = ROOM_DIRECTIONS;
    let side = (n as f64).sqrt().round() as usize;
    let mut rays = Vec::with_capacity(ROOM_POINTS * n);
    for _ in 0..ROOM_POINTS {
        let p = add(s.sample_point(frame, &mut rng), d);
        let turn = rng.r#gen::<f64>();
        for k in 0..n {
            let u = ((k % side) as f64 + rng.r#gen::<f64>()) / side as f64;
            let v = ((k / side) as f64 + rng.r#gen::<f64>()) / (n / side) as f64;
            let (r, a) = (u.sqrt(), std::f64::consts::TAU * (v + turn));
            rays.push(Ray::new(p, frame.to_world([r * a.cos(), r * a.sin(), (1.0 - u).sqrt()])));
        }
    }
    let v = Rtrace::new(&args.octree)
        .options(super::direct::rtrace_options(args, &[]))
        .nproc(args.nproc)
        .search(".")
        .run(engine, &rays)?;
    let mut e = [0.0; 3];
    for x in &v {
        for c in 0..3 {
            e[c] += std::f64::consts::PI * x[c] as f64 / v.len() as f64;
        }
    }
    if e.iter().any(|x| !x.is_finite()) {
        return Err(Error::Upstream("rtrace returned a value that is not a number".into()));
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{KLEMS_FULL, standard};

    #[test]
    fn lambertian_block_gives_its_albedo() {
        let k = standard(KLEMS_FULL);
        let mut m = Matrix::zeros(k.clone(), k);
        m.data.iter_mut().for_each(|v| *v = 0.4 / std::f64::consts::PI);
        assert!((diffuse_reflectance(&m) - 0.4).abs() < 1e-9);
        let f = BsdfFile {
            components: vec![crate::bsdf::Component { direction: Direction::ReflectionFront, wavelength: Wavelength::Visible, matrix: m.clone() }],
            ..Default::default()
        };
        assert_eq!(room_side(&f), None, "Reflection Front is the exterior side");
        let f = BsdfFile {
            components: vec![crate::bsdf::Component { direction: Direction::ReflectionBack, wavelength: Wavelength::Visible, matrix: m }],
            ..Default::default()
        };
        let r = room_side(&f).unwrap();
        assert!(r.lambertian && (r.rgb[1] - 0.4).abs() < 1e-9 && (r.range.1 - 0.4).abs() < 1e-9);
    }
}
