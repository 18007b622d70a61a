//! Physics with upstream Radiance: synthetic sets converted by `btdf2radiance` and used as
//! a `BSDF` material in a small window let a sun through to where geometry says, with the
//! share of the flux the data say.
//!
//! Scene: a black room x in [−2, 6], y in [0, 6], z in [0, 3]; the façade is y = 0, the
//! room is on +y; a 1 m × 0.5 m window x in [1.5, 2.5], z in [2, 2.5] with its normal +y
//! (into the room). Measurement frame there: x' = +X, y' = +Z, z' = −Y (conventions.md §2).
//! A sun (`light` + `source`, 0.5°) sits exactly on a Tregenza incidence. Sensors (rtrace -I,
//! -ab 1, -ad 4096 -as 4096, no ambient cache, -u- so runs repeat exactly) on the floor or under the ceiling, 0.1 m apart, cover
//! both the predicted spot and the spot a mirrored φ would give.

use cfsrad::engine::Engine;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

const WIN: [f64; 4] = [1.5, 2.5, 2.0, 2.5]; // x0 x1 z0 z1
const SUN_RADIANCE: f64 = 1000.0;
const SUN_ANGLE: f64 = 0.5;

fn run(cmd: &mut Command) -> Vec<u8> {
    let out = cmd.output().expect("spawn");
    assert!(
        out.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Measurement-frame vector to world coordinates.
fn world(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[2], v[1]]
}

fn scene(dir: &Path, xml: &str, s_world: [f64; 3]) {
    let mut rad = String::from("void plastic black\n0\n0\n5 0 0 0 0 0\n");
    let polys: [(&str, [[f64; 3]; 4]); 8] = [
        (
            "ceiling",
            [[-2., 0., 3.], [6., 0., 3.], [6., 6., 3.], [-2., 6., 3.]],
        ),
        (
            "back",
            [[-2., 6., 0.], [6., 6., 0.], [6., 6., 3.], [-2., 6., 3.]],
        ),
        (
            "left",
            [[-2., 0., 0.], [-2., 6., 0.], [-2., 6., 3.], [-2., 0., 3.]],
        ),
        (
            "right",
            [[6., 0., 0.], [6., 0., 3.], [6., 6., 3.], [6., 6., 0.]],
        ),
        (
            "front_low",
            [
                [-2., 0., 0.],
                [6., 0., 0.],
                [6., 0., WIN[2]],
                [-2., 0., WIN[2]],
            ],
        ),
        (
            "front_high",
            [
                [-2., 0., WIN[3]],
                [6., 0., WIN[3]],
                [6., 0., 3.],
                [-2., 0., 3.],
            ],
        ),
        (
            "front_l",
            [
                [-2., 0., WIN[2]],
                [WIN[0], 0., WIN[2]],
                [WIN[0], 0., WIN[3]],
                [-2., 0., WIN[3]],
            ],
        ),
        (
            "front_r",
            [
                [WIN[1], 0., WIN[2]],
                [6., 0., WIN[2]],
                [6., 0., WIN[3]],
                [WIN[1], 0., WIN[3]],
            ],
        ),
    ];
    for (name, p) in polys {
        rad.push_str(&format!("black polygon {name}\n0\n0\n12"));
        for v in p {
            rad.push_str(&format!(" {} {} {}", v[0], v[1], v[2]));
        }
        rad.push('\n');
    }
    // Vertex order gives the normal +y: into the room.
    rad.push_str(&format!(
        "void BSDF cfs\n6 0 {xml} 0 0 1 .\n0\n0\n\ncfs polygon window\n0\n0\n12 {x0} 0 {z1} {x1} 0 {z1} {x1} 0 {z0} {x0} 0 {z0}\n",
        x0 = WIN[0],
        x1 = WIN[1],
        z0 = WIN[2],
        z1 = WIN[3]
    ));
    rad.push_str(&format!(
        "void light sunmat\n0\n0\n3 {L} {L} {L}\n\nsunmat source sun\n0\n0\n4 {} {} {} {SUN_ANGLE}\n",
        s_world[0],
        s_world[1],
        s_world[2],
        L = SUN_RADIANCE
    ));
    std::fs::write(dir.join("scene.rad"), rad).unwrap();
}

struct Spot {
    flux: f64,
    centroid: [f64; 2],
}

/// Irradiance on a grid of the plane z = `z` (sensors facing `dz`), integrated and averaged.
fn measure(engine: &Engine, dir: &Path, z: f64, dz: f64, xr: (f64, f64), yr: (f64, f64)) -> Spot {
    let oct = run(Command::new(engine.program("oconv"))
        .arg("-f")
        .arg("scene.rad")
        .current_dir(dir));
    std::fs::write(dir.join("scene.oct"), oct).unwrap();
    let h = 0.1;
    let mut pts = Vec::new();
    let mut text = String::new();
    let (nx, ny) = (
        ((xr.1 - xr.0) / h).round() as usize,
        ((yr.1 - yr.0) / h).round() as usize,
    );
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (xr.0 + h * i as f64, yr.0 + h * j as f64);
            pts.push((x, y));
            text.push_str(&format!("{x} {y} {z} 0 0 {dz}\n"));
        }
    }
    let mut child = engine
        .command("rtrace")
        .args([
            "-h",
            "-I",
            "-ab",
            "1",
            "-aa",
            "0",
            "-ad",
            "4096",
            "-as",
            "4096",
            "-u-",
            "-lw",
            "1e-6",
            "scene.oct",
        ])
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    std::thread::spawn(move || stdin.write_all(text.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "rtrace: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let vals: Vec<f64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            // Radiance's photometric weighting of RGB.
            0.265 * v[0] + 0.670 * v[1] + 0.065 * v[2]
        })
        .collect();
    assert_eq!(vals.len(), pts.len());
    let (mut flux, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for ((x, y), e) in pts.iter().zip(&vals) {
        flux += e * h * h;
        cx += e * x;
        cy += e * y;
    }
    let sum: f64 = vals.iter().sum();
    Spot {
        flux,
        centroid: [cx / sum, cy / sum],
    }
}

/// Two unit vectors perpendicular to `a` and to each other.
fn perpendiculars(a: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let h = if a[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let cross = |p: [f64; 3], q: [f64; 3]| {
        [
            p[1] * q[2] - p[2] * q[1],
            p[2] * q[0] - p[0] * q[2],
            p[0] * q[1] - p[1] * q[0],
        ]
    };
    let norm = |p: [f64; 3]| {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / n, p[1] / n, p[2] / n]
    };
    let u = norm(cross(a, h));
    (u, norm(cross(a, u)))
}

/// Synthesises, converts, renders; checks spot position and flux.
fn case(kind: &str, sigma: f64, tau: f64, theta1: f64, phi1: f64, ceiling: bool, basis: &str) {
    // The angular size of the output patches, and how far the spot may spread.
    let (patch_deg, cone_deg): (f64, f64) = if basis == "klems-full" {
        (10.0, 14.0)
    } else {
        (5.0, 8.0)
    };
    let engine = Engine::ensure().expect("engine (set CFSRAD_HOME)");
    let d = tempfile::tempdir().unwrap();
    let data = d.path().join("data");
    run(Command::new(env!("CARGO_BIN_EXE_cfsrad"))
        .args([
            "synth",
            "--kind",
            kind,
            "--tau",
            &tau.to_string(),
            "--sigma",
            &sigma.to_string(),
            "--sym",
            "3",
            "--out",
        ])
        .arg(&data));
    let mut files: Vec<_> = std::fs::read_dir(&data)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    run(Command::new(env!("CARGO_BIN_EXE_btdf2radiance"))
        .args(["-q", "--basis", basis])
        .arg("-o")
        .arg(d.path().join("cfs.xml"))
        .args(&files));

    let (t, p) = (theta1.to_radians(), phi1.to_radians());
    let s = [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()];
    let straight = [-s[0], -s[1], -s[2]];
    // The model's lobe axes (iea21::synth): straight through, or its upward mirror.
    let axis = if ceiling {
        [straight[0], straight[1].abs(), straight[2]]
    } else {
        straight
    };
    let a = world(axis);
    scene(d.path(), "cfs.xml", world(s));

    let centre = [(WIN[0] + WIN[1]) / 2.0, 0.0, (WIN[2] + WIN[3]) / 2.0];
    let zp = if ceiling { 3.0 } else { 0.0 };
    let lambda = (zp - centre[2]) / a[2];
    assert!(lambda > 0.0);
    let pred = [centre[0] + lambda * a[0], centre[1] + lambda * a[1]];
    // A mirrored φ (x' ↦ −x') would move the spot to the other side of the window.
    let mirrored = [centre[0] - lambda * a[0], pred[1]];
    // The grid: where the window's corners land along every direction within cone_deg of the
    // axis (the lobe lives in its 5° patch and the neighbours), plus the mirrored spot.
    let (mut lo, mut hi) = (
        [mirrored[0] - 0.3, mirrored[1] - 0.3],
        [mirrored[0] + 0.3, mirrored[1] + 0.3],
    );
    let (u, v) = perpendiculars(a);
    for ring in 0..=16 {
        let (c, sn) = if ring == 16 {
            (1.0, 0.0)
        } else {
            (cone_deg.to_radians().cos(), cone_deg.to_radians().sin())
        };
        let ang = ring as f64 * std::f64::consts::PI / 8.0;
        let dvec: Vec<f64> = (0..3)
            .map(|k| c * a[k] + sn * (ang.cos() * u[k] + ang.sin() * v[k]))
            .collect();
        for (x, z) in [
            (WIN[0], WIN[2]),
            (WIN[0], WIN[3]),
            (WIN[1], WIN[2]),
            (WIN[1], WIN[3]),
        ] {
            let l = (zp - z) / dvec[2];
            let q = [x + l * dvec[0], l * dvec[1]];
            for k in 0..2 {
                lo[k] = f64::min(lo[k], q[k]);
                hi[k] = f64::max(hi[k], q[k]);
            }
        }
    }
    let xr = ((lo[0] - 0.05).max(-1.95), (hi[0] + 0.05).min(5.95));
    let yr = ((lo[1] - 0.05).max(0.05), (hi[1] + 0.05).min(5.95));
    let spot = measure(
        engine,
        d.path(),
        if ceiling { 2.999 } else { 0.0 },
        if ceiling { -1.0 } else { 1.0 },
        xr,
        yr,
    );

    // Flux through the window: sun irradiance × cos θ1 × area × τ (all of it lands on the plane).
    let omega_sun = 2.0 * std::f64::consts::PI * (1.0 - (0.5 * SUN_ANGLE).to_radians().cos());
    let area = (WIN[1] - WIN[0]) * (WIN[3] - WIN[2]);
    let want = SUN_RADIANCE * omega_sun * t.cos() * area * tau;
    let dist = lambda;
    let tol = dist * patch_deg.to_radians().tan(); // one patch at the spot's distance
    let off = ((spot.centroid[0] - pred[0]).powi(2) + (spot.centroid[1] - pred[1]).powi(2)).sqrt();
    let off_m = ((spot.centroid[0] - mirrored[0]).powi(2)
        + (spot.centroid[1] - mirrored[1]).powi(2))
    .sqrt();
    eprintln!(
        "{kind}, {basis} (θ1 {theta1}, φ1 {phi1}) on the {}: flux {:.5} (want {want:.5}, ratio {:.4}); spot ({:.3}, {:.3}), predicted ({:.3}, {:.3}), off {off:.3} m (tolerance {tol:.3}), mirrored φ would be {off_m:.3} m away",
        if ceiling { "ceiling" } else { "floor" },
        spot.flux,
        spot.flux / want,
        spot.centroid[0],
        spot.centroid[1],
        pred[0],
        pred[1]
    );
    // Design check: the right and the mirrored spot are told apart by the tolerance.
    let sep = ((pred[0] - mirrored[0]).powi(2) + (pred[1] - mirrored[1]).powi(2)).sqrt();
    assert!(
        sep > 2.0 * tol,
        "the scene cannot tell a mirrored φ from the right one"
    );
    // Measured on the clear case over the whole floor with -u+ (3 runs each): -ad 8192
    // scatters ±2% around 1.007, -ad 4096 -as 4096 gives 0.988-0.994 (super-sampling
    // reads ~1% low). 5% leaves room for that without letting a wrong τ through.
    assert!(
        (spot.flux / want - 1.0).abs() < 0.05,
        "flux {} vs {want}",
        spot.flux
    );
    assert!(
        off < tol,
        "spot {off:.3} m from the prediction (tolerance {tol:.3})"
    );
}

#[test]
fn clear_sun_from_the_right_reaches_the_floor() {
    case("clear", 2.0, 0.8, 36.0, 60.0, false, "epfl");
}

#[test]
fn clear_sun_from_the_left_reaches_the_floor() {
    case("clear", 2.0, 0.8, 48.0, 135.0, false, "epfl");
}

#[test]
fn redirect_sun_from_the_right_reaches_the_ceiling() {
    case("redirect", 2.0, 0.6, 36.0, 60.0, true, "epfl");
}

#[test]
fn redirect_sun_from_the_left_reaches_the_ceiling() {
    case("redirect", 2.0, 0.6, 24.0, 120.0, true, "epfl");
}

#[test]
fn clear_in_klems_full_reaches_the_floor() {
    // Both axes rebinned to LBNL/Klems Full: coarser patches, same physics.
    case("clear", 2.0, 0.8, 48.0, 60.0, false, "klems-full");
}
