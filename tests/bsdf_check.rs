//! `cfsrad check`: the report, its JSON, its exit status.

#[path = "common/bsdf.rs"]
mod common;

use cfsrad::basis::{self, EPFL_5DEG, EPFL_TREGENZA, KLEMS_FULL};
use cfsrad::bsdf::{self, Direction, WriteOptions};
use common::*;
use std::path::Path;
use std::process::Command;

fn check(args: &[&str], file: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cfsrad")).arg("check").args(args).arg(file).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8(out.stdout).unwrap(), String::from_utf8(out.stderr).unwrap())
}

#[test]
fn json_report_matches_the_matrix_and_upstream() {
    let dir = tempfile::tempdir().unwrap();
    let (tr, d5) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG));
    let mut m = test_matrix(tr.clone(), d5.clone(), 0.6, 0.05, 0.1, 21);
    // A few negative values, as background subtraction leaves them near grazing.
    for k in 0..40 {
        m.data[k * 4001] = -0.003 * (k + 1) as f64;
    }
    let path = dir.path().join("epfl.xml");
    bsdf::write_file(&path, &file_of(vec![(Direction::TransmissionFront, m.clone())]), &WriteOptions::default()).unwrap();

    let (code, out, err) = check(&["--json"], &path);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["file"], path.display().to_string());
    let c = &j["components"][0];
    assert_eq!(c["direction"], "Transmission Front");
    assert_eq!((c["column_basis"].as_str().unwrap(), c["row_basis"].as_str().unwrap()), (EPFL_TREGENZA, EPFL_5DEG));
    assert_eq!((c["ninc"].as_u64().unwrap(), c["nout"].as_u64().unwrap()), (145, 1297));
    assert_eq!(c["negative_values"].as_u64().unwrap(), 40);
    let h: Vec<f64> = c["hemispherical"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(h.len(), 145);
    // Independent sum, in column order, from the f32-rounded values the file holds.
    let w = d5.proj_solid_angles();
    for (i, hi) in h.iter().enumerate() {
        let want: f64 = (0..d5.len()).map(|o| (m.get(o, i) as f32) as f64 * w[o]).sum();
        assert!((hi - want).abs() < 1e-12, "column {i}: {hi} vs {want}");
    }
    let max = c["max_hemispherical"].as_f64().unwrap();
    assert_eq!(max, h.iter().copied().fold(f64::MIN, f64::max));

    // Upstream drops negative values on load: with --clamp-negative we agree with it.
    let (_, out, _) = check(&["--json", "--clamp-negative"], &path);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let clamped = j["components"][0]["max_hemispherical"].as_f64().unwrap();
    let up = check_bsdf(&path);
    let (_, u) = up.iter().find(|(d, _)| *d == Direction::TransmissionFront).unwrap();
    assert!((100.0 * clamped - u.max_total_pct).abs() <= 0.1, "{clamped} vs {}%", u.max_total_pct);

    let (code, text, _) = check(&[], &path);
    assert_eq!(code, 0);
    assert!(text.contains("Transmission Front (Visible)") && text.contains("negative values: 40"), "{text}");
}

#[test]
fn exit_status_for_energy_violations_and_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let kf = basis::standard(KLEMS_FULL);
    let mut m = test_matrix(kf.clone(), kf.clone(), 0.5, 0.1, 0.1, 3);
    m.set(20, 33, 1.0 / kf.proj_solid_angle(20)); // column 33 now sends out τ + 1
    let path = dir.path().join("hot.xml");
    bsdf::write_file(&path, &file_of(vec![(Direction::TransmissionFront, m)]), &WriteOptions::default()).unwrap();
    let (code, text, err) = check(&[], &path);
    assert_eq!(code, 2, "{text}{err}");
    assert!(text.contains("ENERGY: column 33"), "{text}");
    assert!(err.contains("energy is not conserved"), "{err}");
    let (_, out, _) = check(&["--json"], &path);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let v = &j["components"][0]["energy_violations"];
    assert_eq!(v.as_array().unwrap().len(), 1);
    assert_eq!(v[0]["column"], 33);

    let bad = dir.path().join("bad.xml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&bad, &text[..text.len() / 2]).unwrap();
    let (code, out, err) = check(&["--json"], &bad);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert!(err.contains("bad.xml:") && err.contains("file ends inside <ScatteringData>"), "{err}");
}
