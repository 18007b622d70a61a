//! The output's patch lookup (`cal_text`), as the engine evaluates it, against the basis's
//! own: every standard basis and an irregular one, random directions and directions around
//! the patches' corners. The renderer uses this lookup for every shadow ray to a CFS source and
//! rcontrib for every ray of the annual method's window bins.

use cfsrad::basis::{Basis, Registry, angles_to_vec};
use cfsrad::engine::Engine;
use rand::{Rng, SeedableRng};
use std::io::Write;
use std::process::Stdio;

fn engine() -> &'static Engine {
    Engine::ensure().expect("the pinned Radiance engine (set CFSRAD_HOME)")
}

/// Directions: random over the hemisphere, and 1e-4° to each side of every patch corner
/// (where a lookup that rounds φ or searches θ wrongly goes to a neighbour).
fn directions(b: &Basis, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut v: Vec<[f64; 3]> = (0..20_000)
        .map(|_| {
            let (x, y): (f64, f64) = (rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
            [x, y, rng.gen_range(1e-3..1.0)]
        })
        .collect();
    for k in 0..b.len() {
        let p = b.bounds(k);
        for (t, f) in [(p.theta0, p.phi0), (p.theta0, p.phi1), (p.theta1, p.phi0), (p.theta1, p.phi1)] {
            let (t, f) = (t + (p.theta1 - p.theta0) * 1e-6, f + (p.phi1 - p.phi0) * 1e-6);
            for (dt, df) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let (t1, f1) = (t + dt * 1e-4, f + df * 1e-4);
                if t1 > 0.0 && t1 < 90.0 {
                    v.push(angles_to_vec(t1, f1));
                }
            }
        }
    }
    v
}

fn engine_patches(b: &Basis, dirs: &[[f64; 3]]) -> Vec<usize> {
    let d = tempfile::tempdir().unwrap();
    let cal = d.path().join("basis.cal");
    std::fs::write(&cal, cfsrad::mkillum::output::cal_text(b)).unwrap();
    let mut child = engine()
        .command("rcalc")
        .args(["-f", cal.to_str().unwrap(), "-e", "$1=cf_patch($1,$2,$3)"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("rcalc");
    let input: String = dirs.iter().map(|v| format!("{:e} {:e} {:e}\n", v[0], v[1], v[2])).collect();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success(), "rcalc: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(|l| l.trim().parse::<f64>().unwrap() as usize).collect()
}

#[test]
fn the_output_lookup_is_the_basis_own() {
    let irregular = Basis::new("irregular", &[(0.0, 1), (3.0, 5), (11.0, 7), (40.0, 9), (41.0, 2), (73.0, 4), (90.0, 0)]).unwrap();
    let mut bases: Vec<Basis> = Registry::global().names().map(|n| (*Registry::global().get(n).unwrap()).clone()).collect();
    bases.push(irregular);
    assert!(bases.len() >= 6, "Klems ×3, the two EPFL bases, the irregular one");
    for (k, b) in bases.iter().enumerate() {
        let dirs = directions(b, 7 + k as u64);
        let got = engine_patches(b, &dirs);
        assert_eq!(got.len(), dirs.len(), "{}: one value per direction", b.name());
        let wrong: Vec<_> = dirs.iter().zip(&got).filter(|(v, g)| b.patch_of(**v) != Some(**g)).take(5).collect();
        assert!(wrong.is_empty(), "{}: engine's lookup differs at (direction, engine patch) {wrong:?}", b.name());
    }
}

/// `cf_out` (what outputs written before the frame became constants call, with the frame as
/// nine real arguments A1..A9) is still the patch of −D in that frame.
#[test]
fn the_old_entry_point_still_renders_old_outputs() {
    let b = Registry::global().get("EPFL/5deg Full").unwrap();
    let d = tempfile::tempdir().unwrap();
    let cal = d.path().join("basis.cal");
    std::fs::write(&cal, cfsrad::mkillum::output::cal_text(&b)).unwrap();
    // A tilted frame: x, y, z (z the surface normal), orthonormal.
    let (c, s) = (0.8_f64, 0.6_f64);
    let frame = [[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]];
    let args: Vec<String> = frame.iter().flatten().enumerate().map(|(k, v)| format!("A{}={v:e}", k + 1)).collect();
    let expr = format!("{};Dx=$1;Dy=$2;Dz=$3;$1=cf_out", args.join(";"));
    // D, the ray's direction in the world, for each emitted direction v in the frame.
    let local_dirs = directions(&b, 3);
    let dirs: Vec<[f64; 3]> = local_dirs.iter().map(|v| [0, 1, 2].map(|i| -(v[0] * frame[0][i] + v[1] * frame[1][i] + v[2] * frame[2][i]))).collect();
    let input: String = dirs.iter().map(|v| format!("{:e} {:e} {:e}\n", v[0], v[1], v[2])).collect();
    let mut child = engine()
        .command("rcalc")
        .args(["-f", cal.to_str().unwrap(), "-e", &expr])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("rcalc");
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success(), "rcalc: {}", String::from_utf8_lossy(&out.stderr));
    let got: Vec<usize> = String::from_utf8(out.stdout).unwrap().lines().map(|l| l.trim().parse::<f64>().unwrap() as usize).collect();
    assert_eq!(got.len(), dirs.len());
    // Rotating there and back moves a direction by ~1e-16: only the corner directions
    // (1e-4° from a boundary) are that close, and none of them moves across.
    let wrong: Vec<_> = local_dirs.iter().zip(&got).filter(|(v, g)| b.patch_of(**v) != Some(**g)).take(5).collect();
    assert!(wrong.is_empty(), "cf_out differs at (direction in the frame, its patch) {wrong:?}");
}
