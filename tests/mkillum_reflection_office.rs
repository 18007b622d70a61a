//! The office study of issue 25 (a measurement, not a test; docs/mkillum.md, "An office"):
//!   cargo test --release --test mkillum_reflection_office -- --ignored --nocapture

#![allow(dead_code, clippy::needless_range_loop)]

#[path = "common/bsdf.rs"]
mod cb;
#[path = "common/mkillum.rs"]
mod cm;
#[path = "common/layer.rs"]
mod layer;

use cfsrad::basis::{self, KLEMS_FULL};
use cfsrad::bsdf::{Direction, Matrix};
use layer::{lambertian, without_layer};
use std::f64::consts::PI;
use std::path::Path;

// ---------------------------------------------------------------------------------------
// The office study (issue 25's goal; a measurement, not a test):
//   cargo test --release --test mkillum_reflection_office -- --ignored --nocapture office
// An office 4 × 6 × 2.8 m, façade y = 0 facing south, two CFS windows: glossy aluminium
// blinds above (Klems from genblinds geometry through rcontrib, Transmission Back and
// Reflection Back) and a roller shade below (wrapBSDF: diffuse + straight transmission,
// Lambertian Reflection Back 0.45); CIE overcast sky (gensky -c) with ground; 24 work-plane
// sensors in 6 rows from the façade. The BSDF material against our mkillum, with and without
// the room-side blocks; render time of our output with the layer against without it.

/// rcontrib bin of a direction in Klems Full, |Dz| folding both hemispheres (conventions.md §3).
const KLEMS_BIN: &str = "mod(a, b) : a - floor(a/b)*b; t = acos(if(Dz, Dz, -Dz))*180/PI; p = atan2(Dy, Dx)*180/PI; ph = if(-p, p + 360, p); az(n, s) = s + mod(floor(ph*n/360 + .5), n); kb = if(t-75, az(12,133), if(t-65, az(16,117), if(t-55, az(24,93), if(t-45, az(24,69), if(t-35, az(24,45), if(t-25, az(20,25), if(t-15, az(16,9), if(t-5, az(8,1), 0))))))));";

/// Light arriving from the room side (+z) of the slat device: what leaves downwards
/// (`Transmission Back`, modifier `bg`) or back upwards (`Reflection Back`, `fg`), per
/// incident patch (its propagation direction folded to +z) and exit patch.
fn slat_blocks(dir: &Path, n: usize) -> (Matrix, Matrix) {
    use rand::Rng;
    let k = basis::standard(KLEMS_FULL);
    let mut rng = cb::seeded(25);
    let mut rays = String::new();
    for i in 0..k.len() {
        for _ in 0..n {
            let c = k.sample(i, rng.r#gen(), rng.r#gen());
            let (x, y) = (rng.r#gen::<f64>() - 0.5, rng.r#gen::<f64>() - 0.5);
            rays.push_str(&format!("{} {} {} {} {} {}\n", x - c[0], y - c[1], c[2], c[0], c[1], -c[2]));
        }
    }
    std::fs::write(dir.join("rays.txt"), rays).unwrap();
    let block = |m: &str| {
        let mut c = cb::engine().command("rcontrib");
        c.args(["-h", "-fa", "-c", &n.to_string(), "-e", KLEMS_BIN, "-bn", "145", "-b", "kb", "-m", m, "-ab", "0", "-lr", "-12", "-lw", "1e-5", "-ss", "1", "-u-"]);
        c.arg(dir.join("device.oct")).current_dir(dir).env("RAYPATH", cm::raypath());
        c.stdin(std::fs::File::open(dir.join("rays.txt")).unwrap());
        let v: Vec<f64> = cb::run(c).split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 145 * 145 * 3);
        let w = k.proj_solid_angles();
        let mut mat = Matrix::zeros(k.clone(), k.clone());
        for i in 0..145 {
            for o in 0..145 {
                let p = &v[(i * 145 + o) * 3..];
                mat.set(o, i, (0.265 * p[0] + 0.670 * p[1] + 0.065 * p[2]) / w[o]);
            }
        }
        mat
    };
    (block("bg"), block("fg"))
}

/// Glossy aluminium blinds: 80 slats of 5 cm at 45° (genblinds), ρ 0.8, roughness 0.1.
fn blinds_file(dir: &Path, name: &str, reflection: bool) {
    let mut g = cb::engine().command("genblinds");
    g.args(["slatm", "slats", "0.05", "4", "4", "80", "45"]);
    std::fs::write(dir.join("slats0.rad"), cb::run(g)).unwrap();
    let mut x = cb::engine().command("xform");
    x.args(["-rz", "90", "-rx", "90", "-t", "2", "2", "-0.0354"]).arg(dir.join("slats0.rad"));
    let dev = format!(
        "void metal slatm 0 0 5 .8 .8 .8 .9 .1\n{}\nvoid glow fg 0 0 4 1 1 1 0\nfg source fs 0 0 4 0 0 1 90\nvoid glow bg 0 0 4 1 1 1 0\nbg source bs 0 0 4 0 0 -1 90\n",
        cb::run(x)
    );
    std::fs::write(dir.join("device.rad"), dev).unwrap();
    cm::oconv(dir, &["device.rad"], "device.oct");
    let (t, r) = slat_blocks(dir, 256);
    let mut comps = vec![(Direction::TransmissionBack, &t)];
    if reflection {
        comps.push((Direction::ReflectionBack, &r));
    }
    cb::wrap_bsdf(dir, name, "kf", &comps);
}

/// A roller shade: 6 % diffuse and 4 % straight through, Lambertian room-side reflection 0.45.
fn shade_file(dir: &Path, name: &str, reflection: bool) {
    let k = basis::standard(KLEMS_FULL);
    let w = k.proj_solid_angles();
    let mut t = Matrix::zeros(k.clone(), k.clone());
    for i in 0..145 {
        for o in 0..145 {
            t.set(o, i, 0.06 / PI + if o == i { 0.04 / w[o] } else { 0.0 });
        }
    }
    let r = lambertian(0.45);
    let mut comps = vec![(Direction::TransmissionFront, &t)];
    if reflection {
        comps.push((Direction::ReflectionBack, &r));
    }
    cb::wrap_bsdf(dir, name, "kf", &comps);
}

const OFFICE: &str = "skyfunc glow skyglow 0 0 4 1 1 1 0
skyglow source sky 0 0 4 0 0 1 180
skyfunc glow groundglow 0 0 4 1 1 1 0
groundglow source ground 0 0 4 0 0 -1 180
void plastic wall 0 0 5 .5 .5 .5 0 0
void plastic floorm 0 0 5 .2 .2 .2 0 0
void plastic ceilm 0 0 5 .7 .7 .7 0 0
floorm polygon floor 0 0 12  0 0 0  0 6 0  4 6 0  4 0 0
ceilm polygon ceiling 0 0 12  0 0 2.8  4 0 2.8  4 6 2.8  0 6 2.8
wall polygon back 0 0 12  0 6 0  0 6 2.8  4 6 2.8  4 6 0
wall polygon west 0 0 12  0 0 0  0 0 2.8  0 6 2.8  0 6 0
wall polygon east 0 0 12  4 0 0  4 6 0  4 6 2.8  4 0 2.8
wall polygon f_low 0 0 12  0 0 0  4 0 0  4 0 0.9  0 0 0.9
wall polygon f_mid 0 0 12  0 0 1.9  4 0 1.9  4 0 2.0  0 0 2.0
wall polygon f_top 0 0 12  0 0 2.6  4 0 2.6  4 0 2.8  0 0 2.8
wall polygon f_w 0 0 12  0 0 0.9  0.2 0 0.9  0.2 0 2.6  0 0 2.6
wall polygon f_e 0 0 12  3.8 0 0.9  4 0 0.9  4 0 2.6  3.8 0 2.6
";
const UPPER: &str = "polygon upper 0 0 12  0.2 0 2.0  0.2 0 2.6  3.8 0 2.6  3.8 0 2.0\n";
const LOWER: &str = "polygon lower 0 0 12  0.2 0 0.9  0.2 0 1.9  3.8 0 1.9  3.8 0 0.9\n";

/// rtrace -I on the work plane (`cm::irradiance_runs`: `RUNS=N` averages N uncorrelated runs);
/// `AA=a` renders with the ambient cache at `-aa a`.
fn office_render(dir: &Path, oct: &Path, pts: &[([f64; 3], [f64; 3])], opts: &[&str]) -> (Vec<f64>, f64) {
    let aa = std::env::var("AA").unwrap_or_else(|_| "0".into());
    let mut opts: Vec<&str> = opts.to_vec();
    opts.extend(["-aa", aa.as_str()]);
    cm::irradiance_runs(dir, oct, pts, &opts)
}

#[test]
#[ignore]
fn office_study() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let ad = std::env::var("AD").unwrap_or_else(|_| "4096".into());
    // The BSDF material is cheap here and converges from below (findings §6): its own -ad.
    let ad_m = std::env::var("AD_BSDF").unwrap_or_else(|_| ad.clone());
    let lw = std::env::var("LW").unwrap_or_else(|_| "1e-5".into());
    // BLINDS_REFL=0: only the shade reflects (its block is Lambertian, which the layer renders exactly).
    let blinds_refl = std::env::var("BLINDS_REFL").map_or(true, |v| v != "0");
    for refl in [true, false] {
        let s = if refl { "r" } else { "n" };
        blinds_file(dir, &format!("blinds_{s}"), refl && blinds_refl);
        shade_file(dir, &format!("shade_{s}"), refl);
    }
    let mut g = cb::engine().command("gensky");
    g.args(["3", "21", "12", "-a", "46.5", "-o", "-6.6", "-m", "-15", "-c", "-B", "55.9"]);
    std::fs::write(dir.join("office.rad"), format!("{}\n{OFFICE}", cb::run(g))).unwrap();
    cm::oconv(dir, &["office.rad"], "office.oct");
    let pts: Vec<([f64; 3], [f64; 3])> =
        (0..6).flat_map(|r| (0..4).map(move |c| ([0.5 + c as f64, 0.5 + r as f64, 0.8], [0.0, 0.0, 1.0]))).collect();
    let mut rows = Vec::new();
    for s in ["r", "n"] {
        let mat = format!("void BSDF bl 6 0 blinds_{s}.xml 0 0 1 . 0 0\nbl {UPPER}void BSDF sh 6 0 shade_{s}.xml 0 0 1 . 0 0\nsh {LOWER}");
        std::fs::write(dir.join(format!("mat_{s}.rad")), mat).unwrap();
        let moct = cm::oconv(dir, &["office.rad", &format!("mat_{s}.rad")], &format!("mat_{s}.oct"));
        let (e, t) = office_render(dir, &moct, &pts, &["-ab", "7", "-ad", &ad_m, "-as", "0", "-lw", &lw]);
        eprintln!("BSDF material ({s}): {t:.1} s CPU");
        rows.push((format!("BSDF material, blocks {s}"), e, t));
    }
    let input = format!("#@mkillum i=void c=d d=blinds_r.xml s=1000 l+ m=bl_mat\nvoid {UPPER}#@mkillum d=shade_r.xml m=sh_mat\nvoid {LOWER}");
    std::fs::write(dir.join("win.rad"), input).unwrap();
    let out = cm::run_ours(dir, &["-u-", "-ab", "2", "-ad", "1024", "-aa", "0"], "office.oct", "win.rad");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    eprintln!("{}", text.lines().filter(|l| l.contains("BRTDfunc") || l.starts_with("9 ")).collect::<Vec<_>>().join("\n"));
    let bare = without_layer(&text);
    for (s, body) in [("r", text.as_str()), ("n", bare.as_str())] {
        std::fs::write(dir.join(format!("ours_{s}.rad")), body).unwrap();
        let loct = cm::oconv(dir, &["office.rad", &format!("ours_{s}.rad")], &format!("ours_{s}.oct"));
        let (e, t) = office_render(dir, &loct, &pts, &["-ab", "6", "-ad", &ad, "-as", "0", "-lw", &lw]);
        eprintln!("ours ({s}): {t:.1} s CPU");
        rows.push((format!("mkillum, layer {s}"), e, t));
    }
    // The emitter carrying the reflection (k=e): a second pass on the octree of the first
    // output without the layer; new data file names (the first pass's are in use).
    let input = format!("#@mkillum i=void c=d d=blinds_r.xml s=1000 l+ m=bl_mat k=e\nvoid {UPPER}#@mkillum d=shade_r.xml m=sh_mat\nvoid {LOWER}");
    std::fs::write(dir.join("win_e.rad"), input).unwrap();
    let ad_e = std::env::var("AD_EMITTER").unwrap_or_else(|_| "1024".into());
    let t0 = cfsrad::cputime::cpu_seconds();
    let out = cm::run_ours(dir, &["-u-", "-ab", "6", "-ad", &ad_e, "-aa", "0", "-lw", &lw], "ours_n.oct", "win_e.rad");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    eprintln!("mkillum k=e pass: {:.1} s CPU", cfsrad::cputime::cpu_seconds() - t0);
    let text = String::from_utf8(out.stdout).unwrap();
    eprintln!("{}", text.lines().filter(|l| l.starts_with("# k=e")).collect::<Vec<_>>().join("\n"));
    std::fs::write(dir.join("ours_e.rad"), &text).unwrap();
    let eoct = cm::oconv(dir, &["office.rad", "ours_e.rad"], "ours_e.oct");
    let (e, t) = office_render(dir, &eoct, &pts, &["-ab", "6", "-ad", &ad, "-as", "0", "-lw", &lw]);
    rows.push(("mkillum, emitter (k=e)".to_string(), e, t));
    let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
    let row = |e: &[f64], r: usize| mean(&e[4 * r..4 * r + 4]);
    let (runs, aa) = (std::env::var("RUNS").unwrap_or_else(|_| "1".into()), std::env::var("AA").unwrap_or_else(|_| "0".into()));
    eprintln!("office, -ad {ad} (BSDF material {ad_m}), -lw {lw}, -aa {aa}, runs {runs}: mean work-plane irradiance (W/m2) and by row from the façade (0.5 .. 5.5 m)");
    for (name, e, t) in &rows {
        let by: Vec<String> = (0..6).map(|r| format!("{:.3}", row(e, r))).collect();
        eprintln!("{name:<26} mean {:.4}  rows {}  CPU {t:.1} s", mean(e), by.join(" "));
    }
    let ratio = |a: usize, b: usize| {
        let by: Vec<String> = (0..6).map(|r| format!("{:+.2}", 100.0 * (row(&rows[a].1, r) / row(&rows[b].1, r) - 1.0))).collect();
        format!("mean {:+.2} %, rows {} %", 100.0 * (mean(&rows[a].1) / mean(&rows[b].1) - 1.0), by.join(" "))
    };
    eprintln!("ours with the layer / BSDF material with the blocks: {}", ratio(2, 0));
    eprintln!("ours without the layer (today) / BSDF material with the blocks: {}", ratio(3, 0));
    eprintln!("ours without / BSDF material without the blocks: {}", ratio(3, 1));
    eprintln!("ours, emitter / BSDF material with the blocks: {}", ratio(4, 0));
    eprintln!("ours, emitter / ours without: {}", ratio(4, 3));
    eprintln!("ours, layer / ours without: {}", ratio(2, 3));
    eprintln!("render cost, ours with the layer / without: {:.3}, the emitter / without: {:.3}", rows[2].2 / rows[3].2, rows[4].2 / rows[3].2);
}
