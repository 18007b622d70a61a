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

/// Black room of mkillum_physics: window x 1..3, z 1..2 in y = 0, room on +Y.
const BOX: &str = "void plastic black 0 0 5 0 0 0 0 0
black polygon s_low 0 0 12  -8 0 0  10 0 0  10 0 1  -8 0 1
black polygon s_high 0 0 12  -8 0 2  10 0 2  10 0 3  -8 0 3
black polygon s_w 0 0 12  -8 0 1  1 0 1  1 0 2  -8 0 2
black polygon s_e 0 0 12  3 0 1  10 0 1  10 0 2  3 0 2
black polygon ceil 0 0 12  -8 0 3  10 0 3  10 9 3  -8 9 3
black polygon north 0 0 12  -8 9 0  10 9 0  10 9 3  -8 9 3
black polygon west 0 0 12  -8 0 0  -8 9 0  -8 9 3  -8 0 3
black polygon east 0 0 12  10 0 0  10 9 0  10 9 3  10 0 3
";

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
    let out = cm::mkillum_in(d.path(), &[&sun, BOX, win], win, &["-u-", "-ab", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(err.matches("only 'Transmission Back'").count(), 1, "said once: {err}");
    std::fs::write(d.path().join("illum.rad"), &out.stdout).unwrap();
    std::fs::write(d.path().join("sun.rad"), &sun).unwrap();
    std::fs::write(d.path().join("box.rad"), BOX).unwrap();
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
