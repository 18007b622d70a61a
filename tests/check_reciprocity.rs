//! `cfsrad check`'s "Reciprocity Error" table against upstream checkBSDF (the pinned engine)
//! on files made here with the engine's own programs (wrapBSDF, bsdf2klems, bsdf2ttree):
//! one test per file, each running checkBSDF. docs/bsdf-files.md, "checkBSDF's definition",
//! has the experiments behind the definition these tests hold us to.
#![allow(clippy::needless_range_loop)]

#[path = "common/bsdf.rs"]
mod cb;

use cfsrad::basis::{self, KLEMS_FULL};
use cfsrad::bsdf::{Direction, Matrix, analysis};
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

/// `cfsrad check --json`: (the JSON, stderr).
fn ours(path: &Path) -> (serde_json::Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cfsrad")).args(["check", "--json"]).arg(path).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    (serde_json::from_slice(&out.stdout).unwrap(), String::from_utf8(out.stderr).unwrap())
}

fn triple(v: &serde_json::Value) -> Option<[f64; 3]> {
    (!v.is_null()).then(|| ["min_pct", "avg_pct", "max_pct"].map(|k| v[k].as_f64().unwrap()))
}

/// Ours against checkBSDF's printed row: each figure within `tol` points.
fn agree(name: &str, path: &Path, label: &str, key: &str, tol: f64) -> [f64; 3] {
    let up = cb::check_bsdf_reciprocity(path);
    let u = up.iter().find(|(l, _)| l == label).unwrap().1;
    let (j, _) = ours(path);
    let o = triple(&j["reciprocity"][key]).unwrap_or([0.0; 3]);
    eprintln!("{name} {label}: checkBSDF {u:?}, ours {o:.2?}");
    for k in 0..3 {
        assert!((o[k] - u[k]).abs() <= tol, "{name} {label}: checkBSDF {u:?}, ours {o:.3?}");
    }
    o
}

/// A fabric-like Klems block: straight-through light τ_d cos²θ on the diagonal, a diffuse
/// part (τ_s/π) cos θ_in cos θ_out with a seeded ±`jitter` weave, and a Lambertian `floor`
/// (hemispherical).
fn fabric(tau_d: f64, tau_s: f64, floor: f64, jitter: f64, seed: u64) -> Matrix {
    use rand::Rng;
    let k = basis::standard(KLEMS_FULL);
    let mut rng = cb::seeded(seed);
    let mut m = Matrix::zeros(k.clone(), k.clone());
    for i in 0..k.len() {
        let ci = k.centre(i)[2];
        for o in 0..k.len() {
            let co = k.centre(o)[2];
            let shape = ci * co * (1.0 + jitter * (2.0 * rng.r#gen::<f64>() - 1.0));
            m.set(o, i, (floor + tau_s * shape) / PI);
        }
        m.set(i, i, m.get(i, i) + tau_d * ci * ci / k.proj_solid_angle(i));
    }
    m
}

fn min_value(m: &Matrix) -> f64 {
    m.data.iter().copied().fold(f64::INFINITY, f64::min)
}

#[test]
fn fabric_pair_differing_by_a_quarter() {
    let d = tempfile::tempdir().unwrap();
    // The back block transmits 24 % less; its smallest value falls below upstream's 1 %
    // Lambertian floor while the front's does not, so upstream compares it whole.
    let front = fabric(0.06, 0.40, 0.01, 0.15, 1);
    let mut back = analysis::reverse(&fabric(0.05, 0.30, 0.0, 0.15, 2));
    back.data.iter_mut().for_each(|v| *v *= 0.97);
    let (lf, lb) = (PI * min_value(&front), PI * min_value(&back));
    assert!(lf >= 0.01 && lb < 0.01, "floors {lf} {lb}");
    let p = cb::wrap_bsdf(d.path(), "fabric", "kf", &[(Direction::TransmissionFront, &front), (Direction::TransmissionBack, &back)]);
    let o = agree("fabric", &p, "Transmission", "transmission", 0.1);
    assert!(o[1] > 10.0, "a quarter apart must show: {o:?}");
}

#[test]
fn pair_with_zeros() {
    let d = tempfile::tempdir().unwrap();
    let k = basis::standard(KLEMS_FULL);
    // Front: opaque (0) beyond 65° incidence and for a few outgoing patches; back: none
    // zero, with a Lambertian part of 6 % that upstream splits off.
    let mut front = fabric(0.08, 0.35, 0.03, 0.3, 3);
    for i in 0..k.len() {
        for o in 0..k.len() {
            if k.centre_angles(i).0 > 65.0 || o % 17 == 5 {
                front.set(o, i, 0.0);
            }
        }
    }
    let mut back = analysis::reverse(&fabric(0.08, 0.30, 0.0, 0.3, 4));
    back.data.iter_mut().for_each(|v| *v += 0.06 / PI);
    assert!(min_value(&front) == 0.0 && PI * min_value(&back) > 0.06);
    let p = cb::wrap_bsdf(d.path(), "zeros", "kf", &[(Direction::TransmissionFront, &front), (Direction::TransmissionBack, &back)]);
    agree("zeros", &p, "Transmission", "transmission", 0.1);
}

/// Two blocks alike but for their Lambertian parts, one of them below upstream's 1 % floor:
/// made by bsdf2klems from a function (as upstream's own tools make files).
#[test]
fn pair_differing_only_in_a_lambertian_part() {
    let d = tempfile::tempdir().unwrap();
    // From above (the front block) 0.2 % Lambertian, from below 8 %; the same lobe.
    let f = "tf(ix,iy,iz,ox,oy,oz)=if(-iz*oz, if(iz,0.002,0.08)/PI+0.3*exp(-((ox+ix)^2+(oy+iy)^2)/0.05)/PI/0.05, 0);";
    let mut c = cb::engine().command("bsdf2klems");
    c.args(["-n", "16", "+forward", "+backward", "-e", f, "tf"]);
    let xml = cb::run(c);
    let p = d.path().join("lambertian.xml");
    std::fs::write(&p, xml).unwrap();
    let (j, _) = ours(&p);
    let lam = |dir: &str| {
        let c = j["components"].as_array().unwrap().iter().find(|c| c["direction"] == dir).unwrap();
        c["lambertian"].as_f64().unwrap()
    };
    // One block keeps its Lambertian part (below 1 %), the other splits it off.
    assert!(lam("Transmission Front").min(lam("Transmission Back")) == 0.0, "{j}");
    assert!(lam("Transmission Front").max(lam("Transmission Back")) > 0.07, "{j}");
    let o = agree("lambertian", &p, "Transmission", "transmission", 0.1);
    assert!(o[1] > 1.0, "{o:?}");
}

/// The same Lambertian-only difference with both parts above the floor: upstream pairs each
/// block with the front's Lambertian part, so it sees no difference at all.
#[test]
fn lambertian_parts_above_the_floor_are_not_compared() {
    let d = tempfile::tempdir().unwrap();
    let front = fabric(0.06, 0.30, 0.02, 0.2, 5);
    let lf = min_value(&front);
    let mut back = analysis::reverse(&front);
    back.data.iter_mut().for_each(|v| *v += 0.05 - lf);
    assert!(PI * lf > 0.01);
    let p = cb::wrap_bsdf(d.path(), "lam2", "kf", &[(Direction::TransmissionFront, &front), (Direction::TransmissionBack, &back)]);
    let o = agree("lambertian above floor", &p, "Transmission", "transmission", 0.1);
    assert!(o[2] < 0.1, "{o:?}");
}

const LOBE: &str = "0.3*exp(-((ox+ix)^2+(oy+iy)^2)/0.05)/PI/0.05";

fn tree(dir: &Path, name: &str, args: &[&str], lam: &str) -> std::path::PathBuf {
    let mut c = cb::engine().command("bsdf2ttree");
    let f = format!("tf(ix,iy,iz,ox,oy,oz)=if(-iz*oz, {lam}/PI+{LOBE}, 0);");
    c.args(args).args(["-t", "0", "-e", &f, "tf"]);
    let p = dir.join(name);
    std::fs::write(&p, cb::run(c)).unwrap();
    p
}

#[test]
fn back_only_tree_has_no_transmission_reciprocity_and_no_warning() {
    let d = tempfile::tempdir().unwrap();
    let p = tree(d.path(), "back.xml", &["-t3", "-g", "5"], "0.1");
    let up = cb::check_bsdf_reciprocity(&p);
    assert_eq!(up.iter().find(|(l, _)| l == "Transmission").unwrap().1, [0.0; 3]);
    let (j, err) = ours(&p);
    assert!(j["reciprocity"]["transmission"].is_null(), "{}", j["reciprocity"]);
    assert!(j["transmission_blocks"].is_null());
    assert!(!err.contains("warning"), "{err}");
}

#[test]
fn two_tree_file_reports_checkbsdfs_figure() {
    let d = tempfile::tempdir().unwrap();
    // Front 10 % Lambertian, back 7 %: trees are compared whole, so this shows (≈ 25 %).
    let p = tree(d.path(), "both.xml", &["-g", "4", "+forward", "+backward"], "if(iz,0.1,0.07)");
    let (j, err) = ours(&p);
    assert_eq!(j["reciprocity"]["method"], "tree direction pairs");
    assert!(err.contains("disagree"), "both blocks are the file's own: {err}");
    let o = agree("two trees", &p, "Transmission", "transmission", TREE_TOL);
    assert!(o[1] > 20.0, "{o:?}");
}

/// On a TensorTree4 our grid of direction pairs gives checkBSDF's figures to its last digit
/// (an isotropic TensorTree3 does not yet: docs/bsdf-files.md).
const TREE_TOL: f64 = 0.1;

/// A Klems block of `base` everywhere but a zero at (1, 2) (so that its Lambertian part is
/// 0) and the given (o, i, value) cells.
fn probe(base: f64, cells: &[(usize, usize, f64)]) -> Matrix {
    let k = basis::standard(KLEMS_FULL);
    let mut m = Matrix::zeros(k.clone(), k);
    m.data.iter_mut().for_each(|v| *v = base);
    m.set(1, 2, 0.0);
    for &(o, i, v) in cells {
        m.set(o, i, v);
    }
    m
}

/// The experiments of docs/bsdf-files.md that fix the definition, one patch pair (or one
/// constant) changed at a time: checkBSDF's printed maximum, and ours to 0.1.
#[test]
fn definition_by_experiment() {
    let d = tempfile::tempdir().unwrap();
    let row = |name: &str, front: &Matrix, back_as_front: &Matrix| {
        let back = analysis::reverse(back_as_front);
        let p = cb::wrap_bsdf(d.path(), name, "kf", &[(Direction::TransmissionFront, front), (Direction::TransmissionBack, &back)]);
        agree(name, &p, "Transmission", "transmission", 0.1)
    };
    // |a − b| / (max + 1e-6): 1.2e-4 against 1.2e-3 is 89.9 %, not 90.0.
    let u = row("eps", &probe(0.2, &[(5, 40, 1.2e-4)]), &probe(0.2, &[(5, 40, 1.2e-3)]));
    assert!((u[2] - 89.925).abs() < 0.01, "{u:?}");
    // Both values must exceed 1e-4: 0.99e-4 is left out, 1.3e-4 counts.
    let u = row("floor-out", &probe(0.2, &[(5, 40, 0.99e-4)]), &probe(0.2, &[(5, 40, 3e-4)]));
    assert_eq!(u[2], 0.0);
    let u = row("floor-in", &probe(0.2, &[(5, 40, 1.3e-4)]), &probe(0.2, &[(5, 40, 3e-4)]));
    assert!(u[2] > 56.0, "{u:?}");
    // A block whose largest hemispherical value is at most 0.1 % gets no statistic.
    let u = row("block-out", &probe(3.15e-4, &[]), &probe(5e-3, &[]));
    assert_eq!(u, [0.0; 3]);
    let u = row("block-in", &probe(3.19e-4, &[]), &probe(5e-3, &[]));
    assert!(u[0] > 93.0, "{u:?}");
    // The Lambertian part: split off at π·min ≥ 1 %, kept whole below (checkBSDF's column).
    for (lam, want) in [(0.0099, 0.0), (0.0101, 1.0)] {
        let m = probe(0.3, &[(1, 2, lam / PI)]);
        let p = cb::wrap_bsdf(d.path(), "lam", "kf", &[(Direction::TransmissionFront, &m)]);
        let up = cb::check_bsdf(&p);
        let (_, u) = up.iter().find(|(dir, _)| *dir == Direction::TransmissionFront).unwrap();
        let (j, _) = ours(&p);
        let l = 100.0 * j["components"][0]["lambertian"].as_f64().unwrap();
        eprintln!("pi min {lam}: checkBSDF Lambertian {} %, ours {l:.3} %", u.lambertian_pct);
        assert_eq!(u.lambertian_pct, want);
        assert!((l - want).abs() <= 0.05, "{l}");
    }
}
