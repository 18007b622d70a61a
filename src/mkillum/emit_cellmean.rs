//! The cell-mean output: a light source whose distribution, when the renderer samples it at
//! the centre of one of its source partitions, returns the mean of the patch-constant
//! radiance over that whole partition (weighted by the window's geometric factor), instead of
//! the value in the one direction to the centre. See docs/mkillum-output.md.
//!
//! Why: the renderer samples a flat source at the centres of at most 64 partitions, and stops
//! splitting once a partition is smaller than `-ds` times its distance. A distribution that
//! changes patch by patch (5–15°) is then integrated by a coarse midpoint rule, which is
//! biased by 8–60 % at the default settings; a partition's mean makes the same rule exact up
//! to the smooth variation of the receiver's cosine inside the partition.
//!
//! How the partition is known: partitions of a parallelogram source are binary subdivisions
//! of its two edges, and with `-dj 0` the sample is the partition's centre. The centre's
//! position along an edge, s in (0, 1), is an odd multiple of 2^-(m+1) for a partition of
//! width 2^-m, so the width follows from s alone. A point that is not such a centre (a view
//! ray, a jittered sample) gets the plain value in its direction.

use super::geometry::{Frame, V3, cross, dot, sub};
use super::output::{Emitted, Emitter, Namer, average, bright, cal_text, data_text};
use std::path::Path;
use super::options::Colour;
use super::scene::fmt_e;
use crate::basis::Basis;
use std::fmt::Write as _;

/// Finest grid of partition centres the decoder recognises along an edge (2^10: the renderer's
/// 64 partitions need 2^7; a finer grid costs nothing and tolerates a larger limit).
const GRID: u32 = 1024;
/// Largest number of sub-samples per edge of a partition.
pub const MAX_SUB: u32 = 8;

/// A parallelogram source as the renderer sets up a four-vertex one: corner v0, edges
/// u = v1 − v0 and w = v3 − v0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parallelogram {
    pub corner: V3,
    pub u: V3,
    pub w: V3,
}

/// The polygon as a [`Parallelogram`]; None for anything else.
pub fn parallelogram(rargs: &[f64]) -> Option<Parallelogram> {
    if rargs.len() != 12 {
        return None;
    }
    let v: Vec<V3> = rargs.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let (u, w) = (sub(v[1], v[0]), sub(v[3], v[0]));
    let far = sub(v[2], v[0]);
    let miss = sub(far, [u[0] + w[0], u[1] + w[1], u[2] + w[2]]);
    let size = dot(u, u).max(dot(w, w)).sqrt();
    let area = {
        let c = cross(u, w);
        dot(c, c).sqrt()
    };
    if area.is_nan() || area <= 0.0 || dot(miss, miss).sqrt() > 1e-9 * size.max(1.0) {
        return None;
    }
    Some(Parallelogram { corner: v[0], u, w })
}

/// The angular step the sub-samples aim at (radians): a quarter of the narrowest band of the
/// basis (half the step left the Klems sun 6 % off at a sensor facing the window).
pub fn target_step(b: &Basis) -> f64 {
    let narrowest = b
        .bands()
        .iter()
        .map(|x| if x.nphis == 1 { 2.0 * (x.tmax - x.tmin) } else { x.tmax - x.tmin })
        .fold(f64::INFINITY, f64::min);
    (0.25 * narrowest).to_radians()
}

/// A lookup of `v[i]` for an integer i as a balanced tree of `if`s (log2 n tests).
fn tree(v: &[f64], lo: usize, hi: usize, out: &mut String) {
    if lo == hi {
        out.push_str(&fmt_e(v[lo]));
        return;
    }
    let mid = (lo + hi) / 2;
    let _ = write!(out, "if(i-{}.5,", mid);
    tree(v, mid + 1, hi, out);
    out.push(',');
    tree(v, lo, mid, out);
    out.push(')');
}

fn vec3(s: &mut String, name: &str, v: V3) {
    let _ = writeln!(s, "{name}x = {:.12e}; {name}y = {:.12e}; {name}z = {:.12e};", v[0], v[1], v[2]);
}

/// The function file: basis lookup, the data as lookup trees (one per channel), the
/// polygon's constants and the partition mean.
pub fn cal_file(rows: &Basis, frame: &Frame, channels: &[Vec<f64>], pg: &Parallelogram, step: f64) -> String {
    let mut s = String::new();
    s.push_str("{ cfsrad mkillum cell-mean output (docs/mkillum-output.md). Generated; the\n");
    s.push_str("  relative radiance of each outgoing patch is in cm_v0 .. cm_v2. }\n");
    // The basis functions; their cf_out (A1..A9) is not used here.
    s.push_str(&cal_text(rows));
    data_functions(&mut s, channels);
    constants(&mut s, frame, pg, step);
    s.push_str(PARTITION_MEAN);
    s
}

/// cm_v0 .. (one lookup tree per channel) and cm_val(c, p), the value of channel c at patch p.
fn data_functions(s: &mut String, channels: &[Vec<f64>]) {
    for (c, vals) in channels.iter().enumerate() {
        let _ = write!(s, "cm_v{c}(i) = ");
        tree(vals, 0, vals.len() - 1, s);
        s.push_str(";\n");
    }
    let sel: Vec<String> = (0..channels.len()).map(|c| format!("cm_v{c}(p)")).collect();
    let _ = writeln!(s, "cm_val(c, p) = select(c + 1, {});", sel.join(", "));
}

/// The polygon's and the frame's constants, and the sub-sampling's step and limits.
fn constants(s: &mut String, frame: &Frame, pg: &Parallelogram, step: f64) {
    let (u, v) = (pg.u, pg.w);
    // Dual axes: s_u = (q - corner)·du, s_v = (q - corner)·dv.
    let (uu, uv, vv) = (dot(u, u), dot(u, v), dot(v, v));
    let det = uu * vv - uv * uv;
    let du = [(vv * u[0] - uv * v[0]) / det, (vv * u[1] - uv * v[1]) / det, (vv * u[2] - uv * v[2]) / det];
    let dv = [(uu * v[0] - uv * u[0]) / det, (uu * v[1] - uv * u[1]) / det, (uu * v[2] - uv * u[2]) / det];
    vec3(s, "cm_o", pg.corner);
    vec3(s, "cm_u", u);
    vec3(s, "cm_w", v);
    vec3(s, "cm_du", du);
    vec3(s, "cm_dv", dv);
    vec3(s, "cm_fx", frame.x);
    vec3(s, "cm_fy", frame.y);
    vec3(s, "cm_n", frame.z);
    let _ = writeln!(s, "cm_lu = {:.12e}; cm_lw = {:.12e};", uu.sqrt(), vv.sqrt());
    let _ = writeln!(s, "cm_step = {step:.9e}; cm_kmax = {MAX_SUB}; cm_grid = {GRID};");
}

/// The partition mean over the constants and data above: which partition a sample is the
/// centre of, its sub-samples, and the distribution functions cm_f0 .. cm_f2.
const PARTITION_MEAN: &str = "cm_abs(x) = if(x, x, -x);
cm_min(a, b) = if(a - b, b, a);
cm_max(a, b) = if(a - b, a, b);
{ where the ray hit, in edge fractions, and where it started }
cm_su = (Px - cm_ox)*cm_dux + (Py - cm_oy)*cm_duy + (Pz - cm_oz)*cm_duz;
cm_sv = (Px - cm_ox)*cm_dvx + (Py - cm_oy)*cm_dvy + (Pz - cm_oz)*cm_dvz;
cm_Ox = Px - Dx*Ts; cm_Oy = Py - Dy*Ts; cm_Oz = Pz - Dz*Ts;
{ a partition centre sits on the grid; its lowest set bit is its width }
cm_nu = floor(cm_su*cm_grid + .5);
cm_nv = floor(cm_sv*cm_grid + .5);
cm_ongrid = if(.001 - cm_abs(cm_su*cm_grid - cm_nu), if(.001 - cm_abs(cm_sv*cm_grid - cm_nv), 1, -1), -1);
cm_fmod(a, n) = a - floor(a/n)*n;
cm_lowbit(n, b) = if(b - cm_grid + .5, cm_grid, if(cm_fmod(n, 2) - .5, b, cm_lowbit(n/2, 2*b)));
cm_hu = cm_lowbit(cm_nu, 1)/cm_grid;
cm_hv = cm_lowbit(cm_nv, 1)/cm_grid;
{ sub-samples per edge: the partition's angular size over the step }
cm_k(len) = cm_max(1, cm_min(cm_kmax, ceil(len/(cm_step*Ts) - .001)));
{ only where the path starts (rtrace -I: the fake ray to a sensor is 1e-4 long); elsewhere
  (the ambient calculation's many sample points, a picture's) the plain value, at the plain
  output's cost }
cm_fine = if(.001 - (T - Ts), if(Ts - 1e-9, cm_ongrid, -1), -1);
cm_ku = cm_k(2*cm_hu*cm_lu);
cm_kv = cm_k(2*cm_hv*cm_lw);
cm_pu(i) = cm_su - cm_hu + (i + .5)*2*cm_hu/cm_ku;
cm_pv(j) = cm_sv - cm_hv + (j + .5)*2*cm_hv/cm_kv;
{ one sub-sample: the emitted direction e (window point to ray origin), G = cos/r^2 }
cm_t(c, i, j) = cm_t2(c, cm_Ox - cm_ox - cm_pu(i)*cm_ux - cm_pv(j)*cm_wx,
\tcm_Oy - cm_oy - cm_pu(i)*cm_uy - cm_pv(j)*cm_wy,
\tcm_Oz - cm_oz - cm_pu(i)*cm_uz - cm_pv(j)*cm_wz);
cm_t2(c, ex, ey, ez) = cm_t3(c, ex, ey, ez, ex*cm_nx + ey*cm_ny + ez*cm_nz, ex*ex + ey*ey + ez*ez);
cm_t3(c, ex, ey, ez, en, e2) = if(en, en/(e2*sqrt(e2)) *
\tcm_val(c, cf_patch(ex*cm_fxx + ey*cm_fxy + ez*cm_fxz, ex*cm_fyx + ey*cm_fyy + ez*cm_fyz, en)), 0);
cm_row(c, j, i) = if(cm_ku - i - .5, cm_t(c, i, j) + cm_row(c, j, i + 1), 0);
cm_sum(c, j) = if(cm_kv - j - .5, cm_row(c, j, 0) + cm_sum(c, j + 1), 0);
{ G at the centre: the renderer's own weight for the sample }
cm_gc = -(Dx*cm_nx + Dy*cm_ny + Dz*cm_nz)/(Ts*Ts);
cm_mean(c, v) = if(cm_ku*cm_kv - 1.5, if(cm_gc, cm_sum(c, 0)/(cm_ku*cm_kv*cm_gc), 0), v);
{ the distribution: f(v) of the data file's value v at the patch of -D }
cm_idx = cf_patch(-(Dx*cm_fxx + Dy*cm_fxy + Dz*cm_fxz), -(Dx*cm_fyx + Dy*cm_fyy + Dz*cm_fyz), -(Dx*cm_nx + Dy*cm_ny + Dz*cm_nz));
cm_f0(v) = if(cm_fine, cm_mean(0, v), v);
cm_f1(v) = if(cm_fine, cm_mean(1, v), v);
cm_f2(v) = if(cm_fine, cm_mean(2, v), v);
";

/// The cell-mean emitter for a parallelogram; None when the surface is not one (the caller
/// then writes the plain output) or is below `b=`.
pub fn emit(e: &Emitter, namer: &mut Namer, dir: &Path) -> Option<Emitted> {
    let pg = parallelogram(&e.prim.rargs)?;
    let st = e.settings;
    let avg = average(e.radiance, e.rows);
    let m = &st.material;
    let rel = |c: usize| -> Vec<f64> {
        e.radiance
            .iter()
            .map(|l| if avg[c] > 0.0 { l[c] / avg[c] } else { 0.0 })
            .collect()
    };
    let (channels, colour) = match st.colour {
        Colour::Distribution => (vec![rel(0), rel(1), rel(2)], avg),
        c => {
            let b = bright(avg);
            let v: Vec<f64> = e.radiance.iter().map(|l| if b > 0.0 { bright(*l) / b } else { 0.0 }).collect();
            (vec![v], if c == Colour::None { [b, b, b] } else { avg })
        }
    };
    let step = target_step(e.rows);
    let cal_name = namer.next_ext(st, dir, false, "cal").remove(0);
    let data = namer.next(st, dir, channels.len() == 3);
    let mut files = vec![(cal_name.clone(), cal_file(e.rows, &e.frame, &channels, &pg, step))];
    for (name, vals) in data.iter().zip(&channels) {
        files.push((name.clone(), data_text(vals)));
    }
    let mut text = String::new();
    if channels.len() == 3 {
        let _ = write!(
            text,
            "\nvoid colordata {m}.dist\n8 cm_f0 cm_f1 cm_f2 {} {} {} {cal_name} cm_idx\n0\n0\n",
            data[0], data[1], data[2]
        );
    } else {
        let _ = write!(text, "\nvoid brightdata {m}.dist\n4 cm_f0 {} {cal_name} cm_idx\n0\n0\n", data[0]);
    }
    super::output::write_emitting_surface(&mut text, e, st.light, &format!("{m}.dist"), m, colour);
    Some(Emitted { text, files })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mkillum::options::{OutputForm, Settings, apply_line};

    #[test]
    fn parallelograms_only() {
        let win = [0.0, 0.0, 2.0, 1.0, 0.0, 2.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0];
        let pg = parallelogram(&win).unwrap();
        assert_eq!((pg.corner, pg.u, pg.w), ([0.0, 0.0, 2.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]));
        let mut trapezoid = win;
        trapezoid[6] = 0.8;
        assert!(parallelogram(&trapezoid).is_none());
        assert!(parallelogram(&win[..9]).is_none());
    }

    #[test]
    fn lookup_tree_is_exact_at_every_index() {
        let v: Vec<f64> = (0..13).map(|k| (k * k) as f64 + 0.5).collect();
        let mut s = String::new();
        tree(&v, 0, v.len() - 1, &mut s);
        // Evaluate the nested ifs by hand: "if(i-M.5,HI,LO)".
        fn eval(s: &str, i: f64) -> f64 {
            if let Some(rest) = s.strip_prefix("if(i-") {
                let (m, rest) = rest.split_once(',').unwrap();
                let m: f64 = m.parse().unwrap();
                let inner = &rest[..rest.len() - 1];
                let mut depth = 0;
                let cut = inner
                    .char_indices()
                    .find(|&(_, c)| {
                        depth += (c == '(') as i32 - (c == ')') as i32;
                        c == ',' && depth == 0
                    })
                    .unwrap()
                    .0;
                if i - m > 0.0 { eval(&inner[..cut], i) } else { eval(&inner[cut + 1..], i) }
            } else {
                s.parse().unwrap()
            }
        }
        for (k, want) in v.iter().enumerate() {
            assert_eq!(eval(&s, k as f64), *want, "index {k} in {s}");
        }
    }

    #[test]
    fn w_variable() {
        let mut st = Settings::default();
        assert_eq!(st.output_form, OutputForm::Plain);
        assert_eq!(apply_line(" r=c", &mut st).errors, 0);
        assert_eq!(st.output_form, OutputForm::CellMean);
        assert_eq!(apply_line(" r=x", &mut st).errors, 1);
        assert_eq!(apply_line(" r=p", &mut st).errors, 0);
        assert_eq!(st.output_form, OutputForm::Plain);
    }
}
