//! Helpers shared by the bsdf_* tests (included with `#[path]`; as a test target of its
//! own it has no tests).
#![allow(dead_code, clippy::needless_range_loop)]

use cfsrad::basis::Basis;
use cfsrad::bsdf::{BsdfFile, Component, Direction, Material, Matrix, Wavelength};
use cfsrad::engine::Engine;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

pub fn engine() -> &'static Engine {
    Engine::ensure().expect("the pinned Radiance engine (set CFSRAD_HOME)")
}

pub fn run(mut cmd: Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(out.status.success(), "{cmd:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// One line of checkBSDF's component table: (Lambertian Y %, Max. Tot. Dir %).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Upstream {
    pub lambertian_pct: f64,
    pub max_total_pct: f64,
}

/// Runs upstream checkBSDF; returns the rows for the four components, keyed by the XML's
/// WavelengthDataDirection (checkBSDF's "Ext->Int Trans" is Transmission Front, ...).
pub fn check_bsdf(path: &Path) -> Vec<(Direction, Upstream)> {
    let mut cmd = engine().command("checkBSDF");
    cmd.arg(path);
    let text = run(cmd);
    let mut out = Vec::new();
    for line in text.lines() {
        let (label, rest) = match line.split_once('\t') {
            Some(x) => x,
            None => continue,
        };
        let dir = match label {
            "Ext->Int Trans" => Direction::TransmissionFront,
            "Int->Ext Trans" => Direction::TransmissionBack,
            "Exterior Refl" => Direction::ReflectionFront,
            "Interior Refl" => Direction::ReflectionBack,
            _ => continue,
        };
        let f: Vec<&str> = rest.split_whitespace().collect();
        if f.len() < 4 || !f[3].ends_with('%') {
            continue; // the reciprocity table uses the same labels
        }
        let lam: f64 = f[1].parse().unwrap();
        let max: f64 = f[3].trim_end_matches('%').parse().unwrap();
        out.push((dir, Upstream { lambertian_pct: lam, max_total_pct: max }));
    }
    assert!(!out.is_empty(), "no component table in checkBSDF output:\n{text}");
    out
}

pub fn seeded(seed: u64) -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(seed)
}

/// A matrix with a clear-pane diagonal (τ_d), a Lambertian floor (τ_l) and seeded random
/// scatter (up to τ_r per column on average).
pub fn test_matrix(cols: Arc<Basis>, rows: Arc<Basis>, tau_d: f64, tau_l: f64, tau_r: f64, seed: u64) -> Matrix {
    let mut m = Matrix::zeros(cols.clone(), rows.clone());
    let mut rng = seeded(seed);
    let w = rows.proj_solid_angles();
    let pi = std::f64::consts::PI;
    for i in 0..cols.len() {
        let c = cols.centre(i);
        let o_straight = rows.patch_of(c);
        for o in 0..rows.len() {
            let mut v = tau_l / pi + tau_r / pi * 2.0 * rng.r#gen::<f64>();
            if Some(o) == o_straight {
                v += tau_d / w[o];
            }
            m.set(o, i, v);
        }
    }
    m
}

pub fn file_of(components: Vec<(Direction, Matrix)>) -> BsdfFile {
    BsdfFile {
        material: Material {
            name: "cfsrad test".into(),
            manufacturer: "cfsrad".into(),
            device_type: "Other".into(),
            thickness: Some(0.004),
            width: Some(1.0),
            height: Some(1.0),
        },
        components: components
            .into_iter()
            .map(|(direction, matrix)| Component { direction, wavelength: Wavelength::Visible, matrix })
            .collect(),
    }
}

/// Writes a Klems matrix file with upstream `wrapBSDF` (so the file is upstream's own).
/// `kind` is wrapBSDF's -a argument (kf, kh, kq).
pub fn wrap_bsdf(dir: &Path, name: &str, kind: &str, comps: &[(Direction, &Matrix)]) -> PathBuf {
    let mut cmd = engine().command("wrapBSDF");
    cmd.arg("-a").arg(kind);
    for (d, m) in comps {
        let flag = match d {
            Direction::TransmissionFront => "-tf",
            Direction::TransmissionBack => "-tb",
            Direction::ReflectionFront => "-rf",
            Direction::ReflectionBack => "-rb",
        };
        let p = dir.join(format!("{name}{flag}.dat"));
        write_dat(&p, m);
        cmd.arg(flag).arg(&p);
    }
    cmd.arg("-U");
    let xml = run(cmd);
    let path = dir.join(format!("{name}.xml"));
    std::fs::write(&path, xml).unwrap();
    path
}

/// checkBSDF's "Reciprocity Error" rows: (label, [min, avg, max] %), label one of
/// "Interior Refl", "Exterior Refl", "Transmission" ("0" for a missing block reads as 0).
pub fn check_bsdf_reciprocity(path: &Path) -> Vec<(String, [f64; 3])> {
    let mut c = engine().command("checkBSDF");
    c.arg(path);
    let text = run(c);
    let table = text.split("Reciprocity Error").nth(1).unwrap_or_else(|| panic!("no reciprocity table in\n{text}"));
    table
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split('\t').map(str::trim).collect();
            (f.len() == 4).then(|| (f[0].to_string(), [1, 2, 3].map(|k| f[k].parse().unwrap())))
        })
        .collect()
}

/// A clear pane in Klems Full: f(i, i) = 0.8 / Ω_proj(i), so τ(i) = 0.8 for every incidence
/// (a diagonal matrix, conventions.md §4).
pub fn write_clear_klems(path: &Path) {
    let k = cfsrad::basis::standard(cfsrad::basis::KLEMS_FULL);
    let mut m = Matrix::zeros(k.clone(), k.clone());
    for i in 0..k.len() {
        m.set(i, i, 0.8 / k.proj_solid_angle(i));
    }
    let c = Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m };
    let file = BsdfFile { components: vec![c], ..Default::default() };
    cfsrad::bsdf::write_file(path, &file, &Default::default()).unwrap();
}

/// A matrix as wrapBSDF reads it: a row per outgoing patch, `{:.9e}` values.
pub fn write_dat(p: &Path, m: &Matrix) {
    let mut s = String::new();
    for o in 0..m.nout() {
        for i in 0..m.ninc() {
            s.push_str(&format!("{:.9e} ", m.get(o, i)));
        }
        s.push('\n');
    }
    std::fs::write(p, s).unwrap();
}
