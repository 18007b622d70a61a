//! BSDF files as the field makes them (upstream's own programs, in the tests): both
//! transmission blocks, back-only files, reciprocity as checkBSDF defines it.
#![allow(dead_code, clippy::needless_range_loop)]

#[path = "common/bsdf.rs"]
mod cb;
#[path = "common/mkillum.rs"]
mod cm;

use cfsrad::basis::{self, KLEMS_FULL};
use cfsrad::bsdf::{Direction, Matrix, analysis};
use std::path::Path;
use std::process::Command;

fn cfsrad() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cfsrad"))
}

/// checkBSDF's "Reciprocity Error" rows: (Interior Refl, Exterior Refl, Transmission), each
/// (min, avg, max) %.
fn upstream_reciprocity(path: &Path) -> Vec<(String, [f64; 3])> {
    let mut c = cb::engine().command("checkBSDF");
    c.arg(path);
    let text = cb::run(c);
    let table = text.split("Reciprocity Error").nth(1).expect("reciprocity table");
    table
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split('\t').map(str::trim).collect();
            (f.len() == 4).then(|| (f[0].to_string(), [f[1].parse().unwrap(), f[2].parse().unwrap(), f[3].parse().unwrap()]))
        })
        .collect()
}

fn ours_json(path: &Path) -> serde_json::Value {
    let out = cfsrad().arg("check").arg("--json").arg(path).output().unwrap();
    assert!(out.status.code() == Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn transpose(m: &Matrix) -> Matrix {
    let mut t = Matrix::zeros(m.rows.clone(), m.cols.clone());
    for o in 0..m.nout() {
        for i in 0..m.ninc() {
            t.set(i, o, m.get(o, i));
        }
    }
    t
}

#[test]
fn reciprocity_is_checkbsdfs() {
    let d = tempfile::tempdir().unwrap();
    let k = basis::standard(KLEMS_FULL);
    let a = cb::test_matrix(k.clone(), k.clone(), 0.3, 0.05, 0.4, 7);
    let r = cb::test_matrix(k.clone(), k.clone(), 0.0, 0.02, 0.1, 8);
    let cases = [
        ("reversed", vec![(Direction::TransmissionFront, a.clone()), (Direction::TransmissionBack, analysis::reverse(&a))]),
        ("transposed", vec![(Direction::TransmissionFront, a.clone()), (Direction::TransmissionBack, transpose(&a))]),
        ("reflections", vec![(Direction::ReflectionFront, r.clone()), (Direction::ReflectionBack, analysis::reverse(&r))]),
    ];
    for (name, comps) in cases {
        let refs: Vec<(Direction, &Matrix)> = comps.iter().map(|(d, m)| (*d, m)).collect();
        let p = cb::wrap_bsdf(d.path(), name, "kf", &refs);
        let up = upstream_reciprocity(&p);
        let j = ours_json(&p);
        for (label, key) in [("Interior Refl", "reflection_back"), ("Exterior Refl", "reflection_front"), ("Transmission", "transmission")] {
            let u = up.iter().find(|(l, _)| l == label).unwrap_or_else(|| panic!("no {label} in checkBSDF output")).1;
            let o = &j["reciprocity"][key];
            let ours = if o.is_null() {
                [0.0; 3]
            } else {
                [o["min_pct"].as_f64().unwrap(), o["avg_pct"].as_f64().unwrap(), o["max_pct"].as_f64().unwrap()]
            };
            eprintln!("{name} {label}: checkBSDF {u:?}, ours {ours:.2?}");
            // checkBSDF prints one decimal and adds pseudo-random direction pairs to the
            // patch pairs we use: measured equal to its last digit on these files.
            for k in 0..3 {
                assert!((ours[k] - u[k]).abs() <= 0.15, "{name} {label}: checkBSDF {u:?}, ours {ours:?}");
            }
        }
    }
    // The plain transpose is not reciprocal for Radiance; the reversed block is.
    let t = ours_json(&d.path().join("transposed.xml"));
    assert!(t["reciprocity"]["transmission"]["avg_pct"].as_f64().unwrap() > 10.0);
}

fn sun_dir(alt: f64, az: f64) -> [f64; 3] {
    let (a, z) = (alt.to_radians(), az.to_radians());
    [a.cos() * z.sin(), -a.cos() * z.cos(), a.sin()]
}

/// Floor flux on a grid of `h` over x -4..5, y 0..6.
fn floor_flux(dir: &Path, oct: &Path, opts: &[&str], h: f64) -> f64 {
    let mut pts = Vec::new();
    for i in 0..(9.0 / h) as usize {
        for j in 0..(6.0 / h) as usize {
            pts.push(([-4.0 + (i as f64 + 0.5) * h, (j as f64 + 0.5) * h, 0.0], [0.0, 0.0, 1.0]));
        }
    }
    cm::irradiance(dir, oct, &pts, opts).iter().map(|v| v * h * h).sum()
}

/// A clear pane whose transmittance depends on where the light comes from: τ_hi for incident
/// patches centred below the horizontal of the BSDF frame (φ in (180°, 360°): light from
/// above), τ_lo elsewhere. Reversal moves a patch by 180°, so a reader that takes the back
/// block's transpose instead of its reverse swaps τ_hi and τ_lo.
fn directional_pane(tau_hi: f64, tau_lo: f64) -> Matrix {
    let k = basis::standard(KLEMS_FULL);
    let mut m = Matrix::zeros(k.clone(), k.clone());
    for i in 0..k.len() {
        let (t, p) = k.centre_angles(i);
        let tau = if t > 0.0 && p > 181.0 && p < 359.0 { tau_hi } else { tau_lo };
        m.set(i, i, tau / k.proj_solid_angle(i));
    }
    m
}

#[test]
fn back_only_file_goes_through_reciprocity_like_the_bsdf_material() {
    let d = tempfile::tempdir().unwrap();
    let (hi, lo) = (0.8, 0.2);
    let front = directional_pane(hi, lo);
    // genBSDF's usual output: only the back block.
    cb::wrap_bsdf(d.path(), "backonly", "kf", &[(Direction::TransmissionBack, &analysis::reverse(&front))]);
    let (alt, az) = (35.0, 40.0);
    let sd = sun_dir(alt, az);
    // The sun's patch has τ_hi by construction (light from above).
    let frame = cfsrad::mkillum::geometry::Frame::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let col = front.cols.patch_of(frame.to_local([-sd[0], -sd[1], -sd[2]])).unwrap();
    assert!((front.get(col, col) * front.cols.proj_solid_angle(col) - hi).abs() < 1e-12);
    let sun = format!("void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 {} {} {} 0.533\n", sd[0], sd[1], sd[2]);
    let win = "#@mkillum i=void c=d d=backonly.xml s=16 l+\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
    let out = cm::mkillum_in(d.path(), &[&sun, cm::BOX, win], win, &["-u-", "-ab", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(err.matches("only 'Transmission Back'").count(), 1, "said once: {err}");
    std::fs::write(d.path().join("illum.rad"), &out.stdout).unwrap();
    std::fs::write(d.path().join("sun.rad"), &sun).unwrap();
    std::fs::write(d.path().join("box.rad"), cm::BOX).unwrap();
    std::fs::write(
        d.path().join("bsdfwin.rad"),
        "void BSDF win_bsdf 6 0 backonly.xml 0 0 1 . 0 0\nwin_bsdf polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n",
    )
    .unwrap();
    let lit = cm::oconv(d.path(), &["sun.rad", "box.rad", "illum.rad"], "lit.oct");
    let mat = cm::oconv(d.path(), &["sun.rad", "box.rad", "bsdfwin.rad"], "mat.oct");
    let fm = floor_flux(d.path(), &lit, &["-ab", "0", "-ds", "0.05", "-dj", "0"], 0.25);
    let fb = floor_flux(d.path(), &mat, &["-ab", "1", "-ad", "1024", "-as", "0", "-aa", "0", "-lw", "1e-6", "-u-"], 0.25);
    let omega = 2.0 * std::f64::consts::PI * (1.0 - 0.2665f64.to_radians().cos());
    let exact = hi * 1e6 * omega * (-sd[1]) * 2.0;
    eprintln!("back-only pane, sun: floor flux mkillum {fm:.3}, BSDF material {fb:.3}, exact {exact:.3} (τ {hi}; the transpose would give τ {lo})");
    // 5 %: the BSDF material's noise at -ad 1024 on this grid (mkillum_physics measures the
    // same room); τ_lo would be 75 % off.
    assert!((fm / exact - 1.0).abs() < 0.05, "mkillum {fm} vs exact {exact}");
    assert!((fb / exact - 1.0).abs() < 0.05, "BSDF material {fb} vs exact {exact}");

    // w=f on a back-only file: a clear refusal.
    let win_f = win.replace("s=16", "s=16 w=f");
    std::fs::write(d.path().join("wf.rad"), &win_f).unwrap();
    let out = cm::run_ours(d.path(), &["-u-", "-ab", "0"], "s.oct", "wf.rad");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("'Transmission Front'") && err.contains("w=b"), "{err}");
}

#[test]
fn disagreeing_blocks_are_reported_with_the_uniform_sky_figure() {
    let d = tempfile::tempdir().unwrap();
    let k = basis::standard(KLEMS_FULL);
    let front = cb::test_matrix(k.clone(), k.clone(), 0.5, 0.1, 0.1, 3);
    let mut back = analysis::reverse(&front);
    back.data.iter_mut().for_each(|v| *v *= 0.8);
    let p = cb::wrap_bsdf(d.path(), "both", "kf", &[(Direction::TransmissionFront, &front), (Direction::TransmissionBack, &back)]);
    let out = cfsrad().arg("check").arg("--json").arg(&p).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pct = j["transmission_blocks"]["uniform_sky_pct"].as_f64().unwrap();
    eprintln!("blocks scaled by 0.8: uniform-sky difference {pct:.2} %; {err}");
    assert!((pct + 20.0).abs() < 0.01, "{pct}");
    assert!(err.contains("BSDF material") && err.contains("-20.0 %"), "{err}");
    // Reciprocity as checkBSDF: it pairs each block's directional part with the other's
    // Lambertian part, so a scaled copy is not 20 % off everywhere (docs/bsdf-files.md).
    let t = &j["reciprocity"]["transmission"];
    let up = upstream_reciprocity(&p);
    let u = up.iter().find(|(l, _)| l == "Transmission").unwrap().1;
    eprintln!("scaled back block: checkBSDF {u:?}, ours {t}");
    for (k, key) in ["min_pct", "avg_pct", "max_pct"].iter().enumerate() {
        assert!((t[key].as_f64().unwrap() - u[k]).abs() <= 0.15, "checkBSDF {u:?}, ours {t}");
    }

    // mkillum uses the front block and says by how much the BSDF material differs.
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    let win = "#@mkillum i=void c=d d=both.xml s=16\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
    let out = cm::mkillum_in(d.path(), &[sky, win], win, &["-u-", "-ab", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("BSDF material will give a different answer") && err.contains("-20.0 %"), "{err}");
    let l_front = cm::illum_colour(&String::from_utf8_lossy(&out.stdout));
    // w=b: the reversed back block, 0.8 × the front's output.
    let win_b = win.replace("s=16", "s=16 w=b");
    std::fs::write(d.path().join("wb.rad"), &win_b).unwrap();
    let out = cm::run_ours(d.path(), &["-u-", "-ab", "0"], "s.oct", "wb.rad");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let l_back = cm::illum_colour(&String::from_utf8_lossy(&out.stdout));
    eprintln!("average output radiance: front {l_front:.5}, back {l_back:.5}");
    assert!((l_back / l_front - 0.8).abs() < 1e-3, "{l_back} / {l_front}");
}

// ---------------------------------------------------------------------------------------
// Tensor trees made by bsdf2ttree from an analytic BTDF: a Lambertian part of 0.1 plus a
// Gaussian lobe of 0.3 around the straight-through direction (in projected coordinates,
// exp(−|d|²/s)/(π s), s = 0.05), transmission only (`-e` expression, no .cal file).

const LOBE: &str = "tf(ix,iy,iz,ox,oy,oz)=if(-iz*oz, 0.1/PI+0.3*exp(-((ox+ix)^2+(oy+iy)^2)/0.05)/PI/0.05, 0);";

fn make_tree(dir: &Path, name: &str, iso: bool, log2: u32) -> std::path::PathBuf {
    let mut c = cb::engine().command("bsdf2ttree");
    if iso {
        c.arg("-t3");
    }
    c.args(["-g", &log2.to_string(), "-t", "0", "-e", LOBE, "tf"]);
    let xml = cb::run(c);
    let p = dir.join(name);
    std::fs::write(&p, xml).unwrap();
    p
}

/// checkBSDF's "Max. Tot. Dir" (%) for a label.
fn upstream_max(path: &Path, label: &str) -> f64 {
    let mut c = cb::engine().command("checkBSDF");
    c.arg(path);
    let text = cb::run(c);
    let l = text.lines().find(|l| l.starts_with(label)).unwrap_or_else(|| panic!("no {label} in\n{text}"));
    let f: Vec<&str> = l.split_whitespace().collect();
    f.iter().find(|w| w.ends_with('%')).unwrap().trim_end_matches('%').parse().unwrap()
}

/// The lobe's τ(θ) exactly: 0.1 + 0.3 × (the Gaussian's mass inside the unit disk).
fn lobe_tau(theta_deg: f64) -> f64 {
    let (d, s) = (theta_deg.to_radians().sin(), 0.05);
    let (nr, na, rmax) = (300, 180, 0.8);
    let mut p = 0.0;
    for i in 0..nr {
        let r = (i as f64 + 0.5) / nr as f64 * rmax;
        let g = (-r * r / s).exp() / (std::f64::consts::PI * s);
        let inside = (0..na)
            .filter(|j| {
                let a = (*j as f64 + 0.5) / na as f64 * 2.0 * std::f64::consts::PI;
                let (x, y) = (d + r * a.cos(), r * a.sin());
                x * x + y * y < 1.0
            })
            .count();
        p += g * 2.0 * std::f64::consts::PI * r * (rmax / nr as f64) * inside as f64 / na as f64;
    }
    0.1 + 0.3 * p
}

#[test]
fn tensor_trees_check_like_checkbsdf_and_the_function() {
    let d = tempfile::tempdir().unwrap();
    for (name, iso, g) in [("iso.xml", true, 5), ("aniso.xml", false, 4)] {
        let p = make_tree(d.path(), name, iso, g);
        let j = ours_json(&p);
        let tree = &j["tensor_tree"].as_array().unwrap();
        let tb = tree.iter().find(|t| t["direction"] == "Transmission Back").unwrap();
        let ours = 100.0 * tb["max_hemispherical"].as_f64().unwrap();
        let up = upstream_max(&p, "Int->Ext Trans");
        // Klems columns from the tree: normal incidence against the function itself.
        let comp = j["components"].as_array().unwrap().iter().find(|c| c["direction"] == "Transmission Back").unwrap();
        let tau0 = comp["hemispherical"][0].as_f64().unwrap();
        let exact0 = lobe_tau(2.5);
        eprintln!("{name}: max hemispherical ours {ours:.2} %, checkBSDF {up:.1} %; Klems column 0: {tau0:.4}, function {exact0:.4}");
        assert!((ours - up).abs() <= 1.5, "{name}: ours {ours} %, checkBSDF {up} %");
        // 1 %: the tree's own resolution (bsdf2ttree samples the function per leaf).
        assert!((tau0 / exact0 - 1.0).abs() < 0.01, "{name}: {tau0} vs {exact0}");
    }
}

/// Hemispherical value of every Klems column and the matrix, from a file's block.
fn klems_block(path: &Path, dir: Direction) -> Matrix {
    let f = cfsrad::bsdf::read_file(path).unwrap();
    f.component(dir, cfsrad::bsdf::Wavelength::Visible).unwrap().matrix.clone()
}

#[test]
fn tree_to_klems_agrees_with_bsdf2klems() {
    let d = tempfile::tempdir().unwrap();
    let tree = make_tree(d.path(), "iso.xml", true, 5);
    let ours = d.path().join("ours.xml");
    let out = cfsrad().arg("rebin").arg(&tree).arg("-o").arg(&ours).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut c = cb::engine().command("bsdf2klems");
    c.args(["-n", "64"]).arg(&tree);
    let theirs = d.path().join("theirs.xml");
    std::fs::write(&theirs, cb::run(c)).unwrap();
    let a = klems_block(&ours, Direction::TransmissionBack);
    let b = klems_block(&theirs, Direction::TransmissionBack);
    // Both write a front block made from the back tree by reciprocity.
    let af = klems_block(&ours, Direction::TransmissionFront);
    let bf = klems_block(&theirs, Direction::TransmissionFront);
    let w = a.rows.proj_solid_angles();
    for (what, x, y) in [("back", &a, &b), ("front", &af, &bf)] {
        let (tx, ty) = (analysis::hemispherical(x), analysis::hemispherical(y));
        let worst = tx.iter().zip(&ty).map(|(p, q)| (p / q - 1.0).abs()).fold(0.0, f64::max);
        let (mut num, mut den) = (0.0, 0.0);
        for o in 0..x.nout() {
            for i in 0..x.ninc() {
                num += (x.get(o, i) - y.get(o, i)).abs() * w[o];
                den += y.get(o, i) * w[o];
            }
        }
        eprintln!("{what}: per-column τ within {:.2} %, element-wise L1 {:.2} %", 100.0 * worst, 100.0 * num / den);
        // bsdf2klems -n 64 is itself 1.0 % (τ) and 1.2 % (L1) from its default -n on this
        // tree; ours and its default differ by 1.5 % and 3.0 % (docs/bsdf-files.md).
        assert!(worst < 0.03, "{what}: τ differs by {worst}");
        assert!(num / den < 0.05, "{what}: L1 {}", num / den);
    }
}

/// The uniform sky and the 2 m × 1 m window of the mkillum-against-BSDF-material checks.
const UNIFORM_SKY: &str = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
const WINDOW: &str = "polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";

/// Eight sensors (floor, facing the window, ceiling) of the back-block checks.
const SLAT_SENSORS: [([f64; 3], [f64; 3]); 8] = [
    ([2.0, 1.5, 0.0], [0.0, 0.0, 1.0]),
    ([1.0, 2.5, 0.0], [0.0, 0.0, 1.0]),
    ([3.0, 3.5, 0.0], [0.0, 0.0, 1.0]),
    ([2.0, 1.0, 1.5], [0.0, -1.0, 0.0]),
    ([2.0, 2.0, 2.9], [0.0, 0.0, -1.0]),
    ([2.5, 4.0, 0.0], [0.0, 0.0, 1.0]),
    ([0.5, 1.5, 0.5], [0.0, -1.0, 0.0]),
    ([3.5, 2.0, 1.0], [0.0, -1.0, 0.0]),
];

/// Our mkillum on the window with `xml` in the box under the uniform sky.
fn mkillum_window(dir: &Path, xml: &str) -> std::process::Output {
    let win = format!("#@mkillum i=void c=d d={xml} s=32\nvoid {WINDOW}");
    cm::mkillum_in(dir, &[UNIFORM_SKY, cm::BOX, &win], &win, &["-u-", "-ab", "0"])
}

/// Irradiance at `pts` with mkillum's output `illum` (finely sampled source, -ab 0) and with
/// the BSDF material on the window (-ab 2 -ad 4096, no cache), and the two means.
fn mkillum_and_bsdf_material(dir: &Path, illum: &[u8], xml: &str, pts: &[([f64; 3], [f64; 3])]) -> (Vec<f64>, Vec<f64>, f64, f64) {
    std::fs::write(dir.join("illum.rad"), illum).unwrap();
    std::fs::write(dir.join("sky.rad"), UNIFORM_SKY).unwrap();
    std::fs::write(dir.join("box.rad"), cm::BOX).unwrap();
    std::fs::write(dir.join("bsdfwin.rad"), format!("void BSDF win_bsdf 6 0 {xml} 0 0 1 . 0 0\nwin_bsdf {WINDOW}")).unwrap();
    let lit = cm::oconv(dir, &["sky.rad", "box.rad", "illum.rad"], "lit.oct");
    let mat = cm::oconv(dir, &["sky.rad", "box.rad", "bsdfwin.rad"], "mat.oct");
    let em = cm::irradiance(dir, &lit, pts, &["-ab", "0", "-ds", "0.02", "-dj", "0"]);
    let eb = cm::irradiance(dir, &mat, pts, &["-ab", "2", "-ad", "4096", "-as", "0", "-aa", "0", "-lw", "1e-6", "-u-"]);
    let n = pts.len() as f64;
    let (mm, mb) = (em.iter().sum::<f64>() / n, eb.iter().sum::<f64>() / n);
    (em, eb, mm, mb)
}

#[test]
fn tensor_tree_through_mkillum_matches_the_bsdf_material() {
    let d = tempfile::tempdir().unwrap();
    make_tree(d.path(), "tree.xml", false, 4);
    let out = mkillum_window(d.path(), "tree.xml");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("tensor tree") && err.contains("from the 'Transmission Back' tree by reciprocity"), "{err}");
    let pts: Vec<([f64; 3], [f64; 3])> = vec![
        ([2.0, 1.0, 1.5], [0.0, -1.0, 0.0]),
        ([0.5, 2.5, 0.8], [0.0, 0.0, 1.0]),
        ([2.0, 1.5, 0.0], [0.0, 0.0, 1.0]),
        ([3.5, 3.0, 1.2], [0.0, -1.0, 0.0]),
        ([2.0, 4.0, 2.9], [0.0, 0.0, -1.0]),
        ([1.0, 2.0, 0.5], [0.0, -1.0, 0.0]),
        ([4.0, 1.5, 0.0], [0.0, 0.0, 1.0]),
        ([2.5, 2.5, 2.0], [0.0, -1.0, 0.0]),
    ];
    let (em, eb, mm, mb) = mkillum_and_bsdf_material(d.path(), &out.stdout, "tree.xml", &pts);
    eprintln!("tree window, uniform sky: mean irradiance over 8 sensors mkillum {mm:.5}, BSDF material {mb:.5}; per sensor {em:.4?} / {eb:.4?}");
    // 5 %: the BSDF material's spread at -ad 4096 (findings §4: 2.6 % RMS per sensor).
    assert!((mm / mb - 1.0).abs() < 0.05, "mkillum {mm} vs BSDF material {mb}");
}

// ---------------------------------------------------------------------------------------
// Spectral blocks.

fn constant(v: f64) -> Matrix {
    let k = basis::standard(KLEMS_FULL);
    let mut m = Matrix::zeros(k.clone(), k);
    m.data.iter_mut().for_each(|x| *x = v);
    m
}

/// wrapBSDF with one `-s` spectrum per matrix: (spectrum, block flag, matrix).
fn wrap_spectral(dir: &Path, name: &str, parts: &[(&str, &str, &Matrix)]) -> std::path::PathBuf {
    let mut cmd = cb::engine().command("wrapBSDF");
    cmd.args(["-a", "kf"]);
    for (k, (spec, flag, m)) in parts.iter().enumerate() {
        let p = dir.join(format!("{name}{k}.dat"));
        cb::write_dat(&p, m);
        cmd.args(["-s", spec, flag]).arg(&p);
    }
    cmd.arg("-U");
    let p = dir.join(format!("{name}.xml"));
    std::fs::write(&p, cb::run(cmd)).unwrap();
    p
}

#[test]
fn solar_blocks_are_noted_and_ignored() {
    let d = tempfile::tempdir().unwrap();
    let pi = std::f64::consts::PI;
    wrap_spectral(d.path(), "sv", &[("Solar", "-tf", &constant(0.3 / pi)), ("Visible", "-tf", &constant(0.6 / pi))]);
    let out = cfsrad().arg("check").arg("--json").arg(d.path().join("sv.xml")).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert_eq!(err.matches("'Solar' blocks ignored").count(), 1, "{err}");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = j["components"].as_array().unwrap();
    assert_eq!(c.len(), 1);
    assert!((c[0]["max_hemispherical"].as_f64().unwrap() - 0.6).abs() < 1e-6);
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    let win = "#@mkillum i=void c=d d=sv.xml s=16\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
    let out = cm::mkillum_in(d.path(), &[sky, win], win, &["-u-", "-ab", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && err.contains("'Solar' blocks ignored"), "{err}");
    // A vertical window under a uniform sky of radiance 1 receives π/2; Visible τ = 0.6.
    let l = cm::illum_colour(&String::from_utf8_lossy(&out.stdout));
    assert!((l - 0.3).abs() < 0.003, "{l}");
}

/// The "3 r g b" colour of the first illum in mkillum output.
fn illum_rgb(text: &str) -> [f64; 3] {
    let lines: Vec<&str> = text.lines().collect();
    for (k, l) in lines.iter().enumerate() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() == 3 && w[1] == "illum" {
            for l2 in &lines[k + 1..] {
                let v: Vec<&str> = l2.split_whitespace().collect();
                if v.len() == 4 && v[0] == "3" {
                    return [v[1].parse().unwrap(), v[2].parse().unwrap(), v[3].parse().unwrap()];
                }
            }
        }
    }
    panic!("no illum in\n{text}")
}

#[test]
fn cie_x_and_z_blocks_colour_the_output_like_the_bsdf_material() {
    let d = tempfile::tempdir().unwrap();
    let pi = std::f64::consts::PI;
    // A tinted diffuser: Y τ = 0.5, X = 1.2 Y, Z = 0.6 Y (yellowish).
    let (kx, kz) = (1.2, 0.6);
    wrap_spectral(
        d.path(),
        "tint",
        &[("CIE-X", "-tf", &constant(kx * 0.5 / pi)), ("Visible", "-tf", &constant(0.5 / pi)), ("CIE-Z", "-tf", &constant(kz * 0.5 / pi))],
    );
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    let win = "#@mkillum i=void c=d d=tint.xml s=16\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
    let out = cm::mkillum_in(d.path(), &[sky, cm::BOX, win], win, &["-u-", "-ab", "0"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ours = illum_rgb(&String::from_utf8_lossy(&out.stdout));
    let k = cfsrad::bsdf::colour::xyz_to_rgb();
    let expect: Vec<f64> = k.iter().map(|r| 0.25 * (r[0] * kx + r[1] + r[2] * kz)).collect();
    // Upstream's BSDF material on the same file: channel ratios at a sensor (same paths for
    // every channel, so the ratios carry no sampling noise).
    std::fs::write(d.path().join("sky.rad"), sky).unwrap();
    std::fs::write(d.path().join("box.rad"), cm::BOX).unwrap();
    std::fs::write(
        d.path().join("bsdfwin.rad"),
        "void BSDF win_bsdf 6 0 tint.xml 0 0 1 . 0 0\nwin_bsdf polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n",
    )
    .unwrap();
    let mat = cm::oconv(d.path(), &["sky.rad", "box.rad", "bsdfwin.rad"], "mat.oct");
    let mut c = cb::engine().command("rtrace");
    c.args(["-h", "-I+", "-ov", "-ab", "2", "-ad", "2048", "-as", "0", "-aa", "0", "-lw", "1e-6", "-u-"]).arg(&mat);
    c.current_dir(d.path()).env("RAYPATH", cm::raypath());
    c.stdin(std::process::Stdio::piped()).stdout(std::process::Stdio::piped());
    let mut child = c.spawn().unwrap();
    {
        use std::io::Write;
        child.stdin.take().unwrap().write_all(b"2 1.5 1.5 0 -1 0\n").unwrap();
    }
    let o = child.wait_with_output().unwrap();
    let up: Vec<f64> = String::from_utf8_lossy(&o.stdout).split_whitespace().map(|w| w.parse().unwrap()).collect();
    eprintln!("tinted diffuser: mkillum RGB {ours:.5?}, expected {expect:.5?}; BSDF material irradiance RGB {up:.5?}");
    for ch in 0..3 {
        assert!((ours[ch] / expect[ch] - 1.0).abs() < 0.01, "channel {ch}: {ours:?} vs {expect:?}");
    }
    let (r_ours, b_ours) = (ours[0] / ours[1], ours[2] / ours[1]);
    let (r_up, b_up) = (up[0] / up[1], up[2] / up[1]);
    eprintln!("R/G ours {r_ours:.4}, BSDF material {r_up:.4}; B/G ours {b_ours:.4}, BSDF material {b_up:.4}");
    assert!((r_ours / r_up - 1.0).abs() < 0.02 && (b_ours / b_up - 1.0).abs() < 0.02, "colour differs from upstream's");
}

#[test]
fn rebin_of_a_matrix_file_conserves_each_column() {
    let d = tempfile::tempdir().unwrap();
    let (t, f) = (basis::standard(basis::EPFL_TREGENZA), basis::standard(basis::EPFL_5DEG));
    let m = cb::test_matrix(t.clone(), f.clone(), 0.4, 0.1, 0.2, 11);
    let p = d.path().join("epfl.xml");
    cfsrad::bsdf::write_file(&p, &cb::file_of(vec![(Direction::TransmissionFront, m.clone())]), &Default::default()).unwrap();
    let out_p = d.path().join("kf.xml");
    let out = cfsrad().args(["rebin", "--basis", "kf"]).arg(&p).arg("-o").arg(&out_p).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let k = klems_block(&out_p, Direction::TransmissionFront);
    assert_eq!((k.ninc(), k.nout()), (145, 145));
    // Columns are averaged over the old columns they overlap: compare with that average.
    let expect = cfsrad::bsdf::rebin(&m, k.cols.clone(), k.rows.clone());
    let (a, b) = (analysis::hemispherical(&k), analysis::hemispherical(&expect));
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-5), "rebinned τ differs");
    let bad = cfsrad().args(["rebin", "--basis", "nope"]).arg(&p).arg("-o").arg(d.path().join("x.xml")).output().unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(bad.status.code() == Some(1) && err.contains("unknown basis 'nope'") && !d.path().join("x.xml").exists(), "{err}");
}

// ---------------------------------------------------------------------------------------
// Klems from geometry, as genBSDF makes them: mirror slats from genblinds, rays sent through
// the device for each incident Klems patch with rcontrib, light binned by its exit direction.

/// rcontrib bin of the exit direction in Klems Full, |Dz| folding both hemispheres
/// (our own expression of conventions.md §3).
const KLEMS_BIN: &str = "mod(a, b) : a - floor(a/b)*b; t = acos(if(Dz, Dz, -Dz))*180/PI; p = atan2(Dy, Dx)*180/PI; ph = if(-p, p + 360, p); az(n, s) = s + mod(floor(ph*n/360 + .5), n); kb = if(t-75, az(12,133), if(t-65, az(16,117), if(t-55, az(24,93), if(t-45, az(24,69), if(t-35, az(24,45), if(t-25, az(20,25), if(t-15, az(16,9), if(t-5, az(8,1), 0))))))));";

/// Transmission through the slat device, z from −0.0354 to 0 (front = +z = the room side):
/// light going down (`down`) is `Transmission Back`, going up `Transmission Front`.
fn slat_block(dir: &Path, down: bool, n: usize) -> Matrix {
    use rand::Rng;
    let k = basis::standard(KLEMS_FULL);
    let mut rng = cb::seeded(if down { 21 } else { 22 });
    let mut rays = String::new();
    for i in 0..k.len() {
        for _ in 0..n {
            let c = k.sample(i, rng.r#gen(), rng.r#gen());
            let d = if down { [c[0], c[1], -c[2]] } else { c };
            let (x, y) = (rng.r#gen::<f64>() - 0.5, rng.r#gen::<f64>() - 0.5);
            let z = if down { 0.0 } else { -0.0354 };
            rays.push_str(&format!("{} {} {} {} {} {}\n", x - d[0], y - d[1], z - d[2], d[0], d[1], d[2]));
        }
    }
    let mut c = cb::engine().command("rcontrib");
    c.args(["-h", "-fa", "-c", &n.to_string(), "-e", KLEMS_BIN, "-bn", "145", "-b", "kb", "-m", if down { "bg" } else { "fg" }, "-ab", "0", "-lr", "12"]);
    c.arg(dir.join("device.oct")).current_dir(dir).env("RAYPATH", cm::raypath());
    c.stdin(std::process::Stdio::piped()).stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped());
    let mut child = c.spawn().unwrap();
    let mut pipe = child.stdin.take().unwrap();
    let w = std::thread::spawn(move || {
        use std::io::Write;
        pipe.write_all(rays.as_bytes()).unwrap();
    });
    let o = child.wait_with_output().unwrap();
    w.join().unwrap();
    assert!(o.status.success(), "rcontrib: {}", String::from_utf8_lossy(&o.stderr));
    let v: Vec<f64> = String::from_utf8_lossy(&o.stdout).split_whitespace().map(|x| x.parse().unwrap()).collect();
    assert_eq!(v.len(), 145 * 145 * 3);
    let w = k.proj_solid_angles();
    let mut m = Matrix::zeros(k.clone(), k.clone());
    for i in 0..145 {
        for o in 0..145 {
            let p = &v[(i * 145 + o) * 3..];
            m.set(o, i, (0.265 * p[0] + 0.670 * p[1] + 0.065 * p[2]) / w[o]);
        }
    }
    m
}

#[test]
fn klems_from_slat_geometry_front_back_and_mkillum() {
    let d = tempfile::tempdir().unwrap();
    let mut g = cb::engine().command("genblinds");
    g.args(["mirr", "slats", "0.05", "4", "4", "80", "45"]);
    let slats = cb::run(g);
    std::fs::write(d.path().join("slats0.rad"), slats).unwrap();
    let mut x = cb::engine().command("xform");
    // Slats along x, stacked along y (up), depth along z, front face at z = 0.
    x.args(["-rz", "90", "-rx", "90", "-t", "2", "2", "-0.0354"]).arg(d.path().join("slats0.rad"));
    let dev = format!(
        "void mirror mirr 0 0 3 .8 .8 .8\n{}\nvoid glow fg 0 0 4 1 1 1 0\nfg source fs 0 0 4 0 0 1 180\nvoid glow bg 0 0 4 1 1 1 0\nbg source bs 0 0 4 0 0 -1 180\n",
        cb::run(x)
    );
    std::fs::write(d.path().join("device.rad"), dev).unwrap();
    cm::oconv(d.path(), &["device.rad"], "device.oct");
    let (front, back) = (slat_block(d.path(), false, 256), slat_block(d.path(), true, 256));
    // Mirror slats are reciprocal: the two blocks agree up to sampling noise.
    let both = cb::wrap_bsdf(d.path(), "slats", "kf", &[(Direction::TransmissionFront, &front), (Direction::TransmissionBack, &back)]);
    let j = ours_json(&both);
    let tb = &j["transmission_blocks"];
    let up = upstream_reciprocity(&both);
    let u = up.iter().find(|(l, _)| l == "Transmission").unwrap().1;
    let t = &j["reciprocity"]["transmission"];
    eprintln!("slats: uniform sky front {:.4}, back {:.4} ({:+.2} %); reciprocity ours {t}, checkBSDF {u:?}", tb["uniform_sky_front"], tb["uniform_sky_back"], tb["uniform_sky_pct"]);
    // 145 × 256 rays per block: each uniform-sky value has a binomial spread of about 0.7 %
    // (√(τ(1−τ)/N)/τ), their difference about 1 %; 3 % is three of those.
    assert!(tb["uniform_sky_pct"].as_f64().unwrap().abs() < 3.0, "{tb}");
    for (k, key) in ["min_pct", "avg_pct", "max_pct"].iter().enumerate() {
        assert!((t[key].as_f64().unwrap() - u[k]).abs() <= 0.15, "checkBSDF {u:?}, ours {t}");
    }
    // Light from above reaches the room (the slats tilt so), from below it is blocked more.
    let k = basis::standard(KLEMS_FULL);
    let tau = analysis::hemispherical(&front);
    let at = |t: f64, p: f64| tau[k.patch_of_angles(t, p).unwrap()];
    eprintln!("slats: τ at 40° from above {:.3}, from below {:.3}", at(40.0, 270.0), at(40.0, 90.0));
    assert!((at(40.0, 270.0) - at(40.0, 90.0)).abs() > 0.1);

    // genBSDF's usual output, back only: mkillum against the BSDF material, uniform sky.
    cb::wrap_bsdf(d.path(), "back", "kf", &[(Direction::TransmissionBack, &back)]);
    let out = mkillum_window(d.path(), "back.xml");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let pts = SLAT_SENSORS.to_vec();
    let (em, eb, mm, mb) = mkillum_and_bsdf_material(d.path(), &out.stdout, "back.xml", &pts);
    eprintln!("slats back-only, uniform sky: mean irradiance mkillum {mm:.5}, BSDF material {mb:.5}; {em:.4?} / {eb:.4?}");
    assert!((mm / mb - 1.0).abs() < 0.05, "mkillum {mm} vs BSDF material {mb}");
}

#[test]
fn the_bsdf_material_follows_the_back_block_of_a_two_block_file() {
    let d = tempfile::tempdir().unwrap();
    let k = basis::standard(KLEMS_FULL);
    let front = cb::test_matrix(k.clone(), k.clone(), 0.5, 0.1, 0.1, 3);
    let mut back = analysis::reverse(&front);
    back.data.iter_mut().for_each(|v| *v *= 0.7);
    cb::wrap_bsdf(d.path(), "both", "kf", &[(Direction::TransmissionFront, &front), (Direction::TransmissionBack, &back)]);
    std::fs::write(d.path().join("sky.rad"), UNIFORM_SKY).unwrap();
    std::fs::write(d.path().join("box.rad"), cm::BOX).unwrap();
    std::fs::write(d.path().join("bsdfwin.rad"), format!("void BSDF win_bsdf 6 0 both.xml 0 0 1 . 0 0\nwin_bsdf {WINDOW}")).unwrap();
    let pts = SLAT_SENSORS.to_vec();
    let mut means = Vec::new();
    for w in ["f", "b"] {
        let win = format!("#@mkillum i=void c=d d=both.xml s=32 w={w}\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n");
        let out = cm::mkillum_in(d.path(), &[UNIFORM_SKY, cm::BOX, &win], &win, &["-u-", "-ab", "0"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        std::fs::write(d.path().join(format!("illum_{w}.rad")), &out.stdout).unwrap();
        let lit = cm::oconv(d.path(), &["sky.rad", "box.rad", &format!("illum_{w}.rad")], "lit.oct");
        let e = cm::irradiance(d.path(), &lit, &pts, &["-ab", "0", "-ds", "0.02", "-dj", "0"]);
        means.push(e.iter().sum::<f64>() / 8.0);
    }
    let mat = cm::oconv(d.path(), &["sky.rad", "box.rad", "bsdfwin.rad"], "mat.oct");
    let eb = cm::irradiance(d.path(), &mat, &pts, &["-ab", "2", "-ad", "4096", "-as", "0", "-aa", "0", "-lw", "1e-6", "-u-"]);
    let mb = eb.iter().sum::<f64>() / 8.0;
    eprintln!("two blocks (back = 0.7 × reversed front): mean irradiance mkillum w=f {:.5}, w=b {:.5}, BSDF material {mb:.5}", means[0], means[1]);
    // The material follows the back block (findings §3), not the front one 30 % above it.
    assert!((mb / means[1] - 1.0).abs() < 0.05, "BSDF material {mb} vs w=b {}", means[1]);
    assert!(mb / means[0] < 0.85, "BSDF material {mb} vs w=f {}", means[0]);
}

#[test]
fn front_only_anisotropic_tree_to_klems_agrees_with_bsdf2klems() {
    // bsdf2ttree +forward: a `Transmission Front` tree, the lobe shifted off the straight
    // direction along x, so that a wrong orientation of the conversion shows.
    let d = tempfile::tempdir().unwrap();
    let mut c = cb::engine().command("bsdf2ttree");
    c.args(["-g", "4", "-t", "0", "+forward", "-backward", "-e"]);
    c.arg("tf(ix,iy,iz,ox,oy,oz)=if(-iz*oz, 0.1/PI+0.3*exp(-((ox+ix-0.3)^2+(oy+iy)^2)/0.05)/PI/0.05, 0);").arg("tf");
    let tree = d.path().join("ff.xml");
    std::fs::write(&tree, cb::run(c)).unwrap();
    let ours = d.path().join("ours.xml");
    let out = cfsrad().arg("rebin").arg(&tree).arg("-o").arg(&ours).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut c = cb::engine().command("bsdf2klems");
    c.args(["-n", "64"]).arg(&tree);
    let theirs = d.path().join("theirs.xml");
    std::fs::write(&theirs, cb::run(c)).unwrap();
    for dir in [Direction::TransmissionFront, Direction::TransmissionBack] {
        let (x, y) = (klems_block(&ours, dir), klems_block(&theirs, dir));
        let (tx, ty) = (analysis::hemispherical(&x), analysis::hemispherical(&y));
        let mean = tx.iter().zip(&ty).map(|(p, q)| (p / q - 1.0).abs()).sum::<f64>() / tx.len() as f64;
        let w = x.rows.proj_solid_angles();
        let (mut num, mut den) = (0.0, 0.0);
        for o in 0..x.nout() {
            for i in 0..x.ninc() {
                num += (x.get(o, i) - y.get(o, i)).abs() * w[o];
                den += y.get(o, i) * w[o];
            }
        }
        eprintln!("{}: mean per-column τ difference {:.2} %, element-wise L1 {:.2} %", dir.as_str(), 100.0 * mean, 100.0 * num / den);
        // Measured 1.2 % and 4.5 % (bsdf2klems -n 64 carries about 1 % of its own noise).
        assert!(mean < 0.025 && num / den < 0.06, "{}: {mean} {}", dir.as_str(), num / den);
    }
}

/// A one-sided tree's other transmission block is made by reciprocity (as Radiance does):
/// mkillum must not warn that the two blocks disagree (issue 23).
#[test]
fn mkillum_does_not_warn_about_a_block_it_derived_from_a_one_sided_tree() {
    let d = tempfile::tempdir().unwrap();
    make_tree(d.path(), "one.xml", false, 4);
    let out = mkillum_window(d.path(), "one.xml");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("tensor tree"), "the tree note is still said: {err}");
    assert!(!err.contains("disagree") && !err.contains("different answer"), "{err}");
}
