//! Where the light goes: our files rendered by upstream rtrace with the `BSDF` material.
//!
//! A black box room (x 0..6, y 0..8, z 0..3) with a 1.5 m × 0.8 m window in the wall y = 0
//! (room on +y, so the BSDF frame is x = −X, y = +Z, z = +Y) and a sun outside. Without any
//! reflection, the only light on the floor is the sun through the window.

#[path = "common/bsdf.rs"]
mod common;

use cfsrad::basis::{self, EPFL_TREGENZA};
use cfsrad::bsdf::{self, Direction, Matrix, WriteOptions};
use common::*;
use std::f64::consts::PI;
use std::io::Write;
use std::path::Path;
use std::process::Stdio;

const ROOM: &str = "void plastic black 0 0 5 0 0 0 0 0
black polygon floor 0 0 12  0 0 0  6 0 0  6 8 0  0 8 0
black polygon ceiling 0 0 12  0 0 3  0 8 3  6 8 3  6 0 3
black polygon wN 0 0 12  0 8 0  6 8 0  6 8 3  0 8 3
black polygon wW 0 0 12  0 0 0  0 8 0  0 8 3  0 0 3
black polygon wE 0 0 12  6 0 0  6 0 3  6 8 3  6 8 0
black polygon s1 0 0 12  0 0 0  0 0 3  3 0 3  3 0 0
black polygon s2 0 0 12  4.5 0 0  4.5 0 3  6 0 3  6 0 0
black polygon s3 0 0 12  3 0 0  3 0 1.6  4.5 0 1.6  4.5 0 0
black polygon s4 0 0 12  3 0 2.4  3 0 3  4.5 0 3  4.5 0 2.4
";
const WINDOW: &str = "win polygon window 0 0 12  3 0 2.4  4.5 0 2.4  4.5 0 1.6  3 0 1.6\n";
const AREA: f64 = 1.5 * 0.8;
const RADIANCE: f64 = 1e6;
const SUN_DIAMETER: f64 = 0.5;

/// BSDF frame of the window → world.
fn to_world(v: [f64; 3]) -> [f64; 3] {
    [-v[0], v[2], v[1]]
}

/// Sun irradiance normal to its direction, as Radiance computes it for a `source`.
fn sun_normal_irradiance() -> f64 {
    RADIANCE * 2.0 * PI * (1.0 - (0.5 * SUN_DIAMETER).to_radians().cos())
}

/// Sun whose light propagates along BSDF-frame (θ, φ), i.e. enters the room along it.
fn scene(dir: &Path, name: &str, window: Option<&str>, theta: f64, phi: f64) -> std::path::PathBuf {
    let p = to_world(basis::angles_to_vec(theta, phi));
    let s = [-p[0], -p[1], -p[2]];
    let mut text = String::from(ROOM);
    text += &format!("void light sunlight 0 0 3 {RADIANCE} {RADIANCE} {RADIANCE}\n");
    text += &format!("sunlight source sun 0 0 4 {} {} {} {SUN_DIAMETER}\n", s[0], s[1], s[2]);
    if let Some(xml) = window {
        text += &format!("void BSDF win 6 0 {xml} 0 0 1 . 0 0\n{WINDOW}");
    }
    let rad = dir.join(format!("{name}.rad"));
    std::fs::write(&rad, text).unwrap();
    let oct = dir.join(format!("{name}.oct"));
    let mut cmd = engine().command_with("oconv", &[dir]);
    cmd.current_dir(dir).arg("-f").arg(&rad);
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "oconv: {}", String::from_utf8_lossy(&out.stderr));
    std::fs::write(&oct, out.stdout).unwrap();
    oct
}

fn rtrace(dir: &Path, oct: &Path, opts: &[&str], input: &str) -> Vec<f64> {
    let mut cmd = engine().command_with("rtrace", &[dir]);
    // -u-: upstream's default -u+ seeds from the clock (the BSDF material samples its peak).
    cmd.current_dir(dir).args(["-h", "-u-"]).args(opts).arg(oct);
    cmd.stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    // A writer thread: rtrace's output pipe fills long before a big input is written.
    let mut pipe = child.stdin.take().unwrap();
    let input = input.to_owned();
    let w = std::thread::spawn(move || pipe.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    w.join().unwrap().unwrap();
    assert!(out.status.success(), "rtrace: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(|l| l.split_whitespace().next().unwrap().parse::<f64>().unwrap()).collect()
}

struct Spot {
    flux: f64,
    centroid: (f64, f64),
}

fn spot(sensors: &[(f64, f64)], e: &[f64], da: f64) -> Spot {
    let flux: f64 = e.iter().sum::<f64>() * da;
    let cx = sensors.iter().zip(e).map(|(p, v)| p.0 * v).sum::<f64>() * da / flux;
    let cy = sensors.iter().zip(e).map(|(p, v)| p.1 * v).sum::<f64>() * da / flux;
    Spot { flux, centroid: (cx, cy) }
}

fn floor_grid(step: f64) -> Vec<(f64, f64)> {
    let (nx, ny) = ((6.0 / step).round() as usize, (8.0 / step).round() as usize);
    (0..ny).flat_map(|j| (0..nx).map(move |i| (step * (i as f64 + 0.5), step * (j as f64 + 0.5)))).collect()
}

/// Open window: the sun is seen directly, so floor irradiance is the direct calculation
/// (`rtrace -I -ab 0`, deterministic), on a 1 cm grid: the spot has sharp edges, and a
/// 0.1 m grid can miss or add a whole 10 cm row of it (11 % of a 0.72 m spot).
fn open_spot(dir: &Path, oct: &Path) -> Spot {
    let sensors = floor_grid(0.01);
    let input: String = sensors.iter().map(|(x, y)| format!("{x} {y} 0.001 0 0 1\n")).collect();
    let e = rtrace(dir, oct, &["-I", "-ab", "0"], &input);
    spot(&sensors, &e, 1e-4)
}

/// BSDF window: light reaches the floor only from the window, whose radiance toward each
/// sensor upstream computes exactly (sun through the BSDF, `-ab 0`); the irradiance is the
/// sum over a 15 x 8 grid of window points of L cos θ_floor cos θ_window dA / r².
/// (`rtrace -I -ab 1 -ad 2048` gives the same within ±3 % from run to run, too noisy to test.)
fn window_spot(dir: &Path, oct: &Path) -> Spot {
    let sensors = floor_grid(0.2);
    let (nx, nz) = (15, 8);
    let wp: Vec<[f64; 3]> = (0..nx)
        .flat_map(|i| {
            (0..nz).map(move |k| [3.0 + 1.5 * (i as f64 + 0.5) / nx as f64, 0.0, 1.6 + 0.8 * (k as f64 + 0.5) / nz as f64])
        })
        .collect();
    let da_w = AREA / wp.len() as f64;
    let mut input = String::new();
    for (x, y) in &sensors {
        for p in &wp {
            input += &format!("{x} {y} 0.001 {} {} {}\n", p[0] - x, p[1] - y, p[2] - 0.001);
        }
    }
    let l = rtrace(dir, oct, &["-ab", "0"], &input);
    let mut e = Vec::with_capacity(sensors.len());
    for (s, (x, y)) in sensors.iter().enumerate() {
        let mut sum = 0.0;
        for (k, p) in wp.iter().enumerate() {
            let d = [p[0] - x, p[1] - y, p[2] - 0.001];
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let r = r2.sqrt();
            sum += l[s * wp.len() + k] * (d[2] / r) * (-d[1] / r) * da_w / r2;
        }
        e.push(sum);
    }
    spot(&sensors, &e, 0.04)
}

/// Where the straight-through sun lands on the floor: the window centre projected.
fn geometric_centroid(theta: f64, phi: f64) -> (f64, f64) {
    let p = to_world(basis::angles_to_vec(theta, phi));
    let t = 2.0 / -p[2];
    (3.75 + t * p[0], t * p[1])
}

#[test]
fn diagonal_tregenza_matrix_lets_the_sun_through_like_an_open_window() {
    let dir = tempfile::tempdir().unwrap();
    let tr = basis::standard(EPFL_TREGENZA);
    let tau = 0.7;
    let mut m = Matrix::zeros(tr.clone(), tr.clone());
    for i in 0..tr.len() {
        m.set(i, i, tau / tr.proj_solid_angle(i));
    }
    let xml = dir.path().join("diag.xml");
    bsdf::write_file(&xml, &file_of(vec![(Direction::TransmissionFront, m)]), &WriteOptions::default()).unwrap();

    // Propagation (36°, 300°) in the BSDF frame: a Tregenza patch centre, the sun to the
    // south-east of the window's normal (world +X side), so the spot falls west (−X);
    // (48°, 270°): a higher sun straight ahead.
    for (theta, phi) in [(36.0, 300.0), (48.0, 270.0)] {
        let name = format!("t{theta}p{phi}");
        let open = open_spot(dir.path(), &scene(dir.path(), &format!("open{name}"), None, theta, phi));
        let diag = window_spot(dir.path(), &scene(dir.path(), &format!("diag{name}"), Some("diag.xml"), theta, phi));

        let cos_inc = theta.to_radians().cos();
        let through = sun_normal_irradiance() * cos_inc * AREA;
        let (gx, gy) = geometric_centroid(theta, phi);
        eprintln!(
            "({theta}, {phi}): open: flux {:.3} centroid ({:.3}, {:.3}); diag: flux {:.3} centroid ({:.3}, {:.3}); \
             expected flux {through:.3} / {:.3}, centroid ({gx:.3}, {gy:.3})",
            open.flux,
            open.centroid.0,
            open.centroid.1,
            diag.flux,
            diag.centroid.0,
            diag.centroid.1,
            tau * through
        );
        // The open window: a sharp spot (its edges make the 1 cm grid sum approximate).
        assert!((open.flux / through - 1.0).abs() < 0.03, "open flux {} vs {through}", open.flux);
        assert!((open.centroid.0 - gx).abs() < 0.05 && (open.centroid.1 - gy).abs() < 0.05);
        // The BSDF window: the same spot, blurred over one Tregenza patch, τ of the flux
        // (measured 0.989 of it at (36°, 300°): the 0.2 m floor grid over a spot with
        // patch-sharp edges).
        assert!((diag.flux / (tau * through) - 1.0).abs() < 0.03, "diag flux {} vs {}", diag.flux, tau * through);
        let d = ((diag.centroid.0 - gx).powi(2) + (diag.centroid.1 - gy).powi(2)).sqrt();
        assert!(d < 0.3, "BSDF spot centroid {:?} is {d:.2} m from the open-window spot ({gx}, {gy})", diag.centroid);
        // The mirrored column assignment would put it on the other side of the window axis.
        let (mx, _) = geometric_centroid(theta, 540.0 - phi);
        if (mx - gx).abs() > 1.0 {
            assert!((diag.centroid.0 - mx).abs() > 1.0, "x {} too close to the mirrored spot {mx}", diag.centroid.0);
        }
    }
}

#[test]
fn constant_matrix_is_a_lambertian_window_of_transmittance_tau() {
    let dir = tempfile::tempdir().unwrap();
    let tr = basis::standard(EPFL_TREGENZA);
    let tau = 0.6;
    let mut m = Matrix::zeros(tr.clone(), tr.clone());
    m.data.iter_mut().for_each(|v| *v = tau / PI);
    let f = file_of(vec![(Direction::TransmissionFront, m)]);
    let report = bsdf::analysis::analyse(&f.components[0], &Default::default());
    assert!(report.hemispherical.iter().all(|t| (t - tau).abs() < 1e-6), "τ(i) = τ for every incidence");
    bsdf::write_file(&dir.path().join("const.xml"), &f, &WriteOptions::default()).unwrap();
    for (theta, phi) in [(36.0, 300.0), (0.0, 0.0), (60.0, 200.0)] {
        let oct = scene(dir.path(), "const", Some("const.xml"), theta, phi);
        // The window seen from the room in three directions: L = τ E cosθ / π in all.
        let input = "3.75 1 2 0 -1 0\n3.75 2 1 0.3 -2 1\n2 3 0.5 1.75 -3 1.5\n";
        let l = rtrace(dir.path(), &oct, &["-ab", "0"], input);
        let want = tau / PI * sun_normal_irradiance() * theta.to_radians().cos();
        for v in l {
            assert!((v / want - 1.0).abs() < 1e-3, "incidence ({theta}, {phi}): L = {v}, expected {want}");
        }
    }
}
