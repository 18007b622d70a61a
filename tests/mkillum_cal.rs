//! The output's patch lookup (`cal_text`), as the engine evaluates it, against the basis's
//! own: every standard basis and an irregular one, random directions and directions at the
//! patches' corners. The renderer uses this lookup for every shadow ray to a CFS source and
//! rcontrib for every ray of the annual method's window bins.

use cfsrad::basis::{Basis, Registry, angles_to_vec};
use cfsrad::engine::Engine;
use rand::{Rng, SeedableRng};
use std::io::Write;
use std::process::Stdio;

fn engine() -> &'static Engine {
    Engine::ensure().expect("the pinned Radiance engine (set CFSRAD_HOME)")
}

/// Directions: random over the hemisphere, and just inside each patch's corners (where a
/// lookup that rounds φ or searches θ wrongly goes to a neighbour).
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
