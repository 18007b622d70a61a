//! Helpers shared by the mkillum_* tests (included with `#[path]`).
#![allow(dead_code)]

use cfsrad::basis::Basis;
use cfsrad::bsdf::{self, BsdfFile, Component, Direction, Material, Matrix, Wavelength};
use cfsrad::engine::Engine;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Arc;

pub fn engine() -> &'static Engine {
    Engine::ensure().expect("the pinned Radiance engine (set CFSRAD_HOME)")
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub fn raypath() -> std::ffi::OsString {
    let mut d = vec![PathBuf::from(".")];
    d.extend(engine().lib_dirs().iter().cloned());
    std::env::join_paths(d).unwrap()
}

/// Writes a one-component (Transmission Front, Visible) BSDF with f(o, i) = `f(o, i)`.
pub fn write_bsdf(
    path: &Path,
    cols: Arc<Basis>,
    rows: Arc<Basis>,
    f: impl Fn(usize, usize) -> f64,
) {
    let mut m = Matrix::zeros(cols.clone(), rows.clone());
    for o in 0..rows.len() {
        for i in 0..cols.len() {
            m.set(o, i, f(o, i));
        }
    }
    let file = BsdfFile {
        material: Material {
            name: "mkillum test".into(),
            manufacturer: "cfsrad tests".into(),
            device_type: "Other".into(),
            thickness: Some(0.005),
            width: Some(1.0),
            height: Some(1.0),
        },
        components: vec![Component {
            direction: Direction::TransmissionFront,
            wavelength: Wavelength::Visible,
            matrix: m,
        }],
    };
    bsdf::write_file(path, &file, &bsdf::WriteOptions::default()).unwrap();
}

/// A clear pane of transmittance τ: each incident patch's light leaves through the rows whose
/// centres lie in that patch (the diagonal when rows = columns).
pub fn write_clear(path: &Path, cols: Arc<Basis>, rows: Arc<Basis>, tau: f64) {
    let w = rows.proj_solid_angles();
    let mut sets: Vec<Vec<usize>> = vec![Vec::new(); cols.len()];
    for o in 0..rows.len() {
        if let Some(i) = cols.patch_of(rows.centre(o)) {
            sets[i].push(o);
        }
    }
    for (i, s) in sets.iter_mut().enumerate() {
        if s.is_empty() {
            s.push(rows.patch_of(cols.centre(i)).unwrap());
        }
    }
    let sums: Vec<f64> = sets.iter().map(|s| s.iter().map(|o| w[*o]).sum()).collect();
    write_bsdf(path, cols, rows, |o, i| {
        if sets[i].contains(&o) {
            tau / sums[i]
        } else {
            0.0
        }
    });
}

pub fn oconv(dir: &Path, files: &[&str], out: &str) -> PathBuf {
    let o = Command::new(engine().program("oconv"))
        .arg("-f")
        .args(files)
        .current_dir(dir)
        .env("RAYPATH", raypath())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "oconv: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let p = dir.join(out);
    std::fs::write(&p, o.stdout).unwrap();
    p
}

pub fn ours() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_mkillum"))
}

/// Writes the scene parts, builds `s.oct` from them, runs our mkillum on `input` there.
pub fn mkillum_in(dir: &Path, scene: &[&str], input: &str, opts: &[&str]) -> Output {
    let mut names = Vec::new();
    for (k, s) in scene.iter().enumerate() {
        let n = format!("part{k}.rad");
        std::fs::write(dir.join(&n), s).unwrap();
        names.push(n);
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    oconv(dir, &refs, "s.oct");
    std::fs::write(dir.join("input.rad"), input).unwrap();
    run_ours(dir, opts, "s.oct", "input.rad")
}

pub fn run_ours(dir: &Path, opts: &[&str], octree: &str, input: &str) -> Output {
    Command::new(ours())
        .args(opts)
        .arg(octree)
        .current_dir(dir)
        .env("RAYPATH", raypath())
        .stdin(std::fs::File::open(dir.join(input)).unwrap())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

/// Irradiance (brightness of rtrace -I) at points with normals.
pub fn irradiance(dir: &Path, oct: &Path, pts: &[([f64; 3], [f64; 3])], opts: &[&str]) -> Vec<f64> {
    let mut input = String::new();
    for (p, n) in pts {
        input.push_str(&format!(
            "{} {} {} {} {} {}\n",
            p[0], p[1], p[2], n[0], n[1], n[2]
        ));
    }
    let mut c = Command::new(engine().program("rtrace"));
    c.args(["-h", "-I+", "-ov", "-u-"])
        .args(opts)
        .arg(oct)
        .current_dir(dir)
        .env("RAYPATH", raypath());
    c.stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = c.spawn().unwrap();
    let mut pipe = child.stdin.take().unwrap();
    let w = std::thread::spawn(move || {
        use std::io::Write;
        pipe.write_all(input.as_bytes()).unwrap();
    });
    let out = child.wait_with_output().unwrap();
    w.join().unwrap();
    assert!(
        out.status.success(),
        "rtrace: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    assert_eq!(v.len(), 3 * pts.len());
    v.chunks(3)
        .map(|c| 0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2])
        .collect()
}

/// The first illum/light colour (the "3 r g b" line after it) of mkillum output; its grey value.
pub fn illum_colour(text: &str) -> f64 {
    let lines: Vec<&str> = text.lines().collect();
    for (k, l) in lines.iter().enumerate() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() == 3 && (w[1] == "illum" || w[1] == "light") {
            for l2 in &lines[k + 1..] {
                let v: Vec<&str> = l2.split_whitespace().collect();
                if v.len() == 4 && v[0] == "3" {
                    let c: Vec<f64> = v[1..].iter().map(|x| x.parse().unwrap()).collect();
                    return 0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2];
                }
            }
        }
    }
    panic!("no illum or light in:\n{text}")
}

/// Black walls around the window x 1..3, z 1..2 in the plane y = 0: the window is the only way in.
pub const BOX: &str = "void plastic black 0 0 5 0 0 0 0 0
black polygon s_low 0 0 12  -8 0 0  10 0 0  10 0 1  -8 0 1
black polygon s_high 0 0 12  -8 0 2  10 0 2  10 0 3  -8 0 3
black polygon s_w 0 0 12  -8 0 1  1 0 1  1 0 2  -8 0 2
black polygon s_e 0 0 12  3 0 1  10 0 1  10 0 2  3 0 2
black polygon ceil 0 0 12  -8 0 3  10 0 3  10 9 3  -8 9 3
black polygon north 0 0 12  -8 9 0  10 9 0  10 9 3  -8 9 3
black polygon west 0 0 12  -8 0 0  -8 9 0  -8 9 3  -8 0 3
black polygon east 0 0 12  10 0 0  10 9 0  10 9 3  10 0 3
";

/// rtrace -I at `pts` (`-u-`), and the CPU seconds it took (`cfsrad::cputime`). With `RUNS=N`
/// (N > 1) the mean of N uncorrelated (`-u+`) runs, since at `-aa 0` every ambient level past
/// the first is a hemisphere of about one sample, which correlated sampling biases
/// (docs/mkillum.md, "Indirect light"); the time is per run.
pub fn irradiance_runs(dir: &Path, oct: &Path, pts: &[([f64; 3], [f64; 3])], opts: &[&str]) -> (Vec<f64>, f64) {
    let runs: usize = std::env::var("RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(1).max(1);
    let mut opts: Vec<&str> = opts.to_vec();
    if runs > 1 {
        opts.push("-u+");
    }
    let t0 = cfsrad::cputime::cpu_seconds();
    let mut e = vec![0.0; pts.len()];
    for _ in 0..runs {
        let r = irradiance(dir, oct, pts, &opts);
        e.iter_mut().zip(r).for_each(|(a, b)| *a += b / runs as f64);
    }
    (e, (cfsrad::cputime::cpu_seconds() - t0) / runs as f64)
}
