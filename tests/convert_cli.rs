//! The `btdf2radiance` / `cfsrad convert` / `cfsrad synth` command lines: outputs read back
//! (our reader and upstream checkBSDF), every basis, --matrix, --identity, --legacy, the
//! JSON report, and no partial output on error.

use cfsrad::basis::{self, standard};
use cfsrad::bsdf::{self, Direction, Wavelength};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn synth(dir: &Path, kind: &str, extra: &[&str]) -> Vec<PathBuf> {
    let out = Command::new(env!("CARGO_BIN_EXE_cfsrad"))
        .args(["synth", "--kind", kind])
        .args(extra)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

fn b2r(args: &[&str], files: &[PathBuf]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_btdf2radiance"))
        .args(args)
        .args(files)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{e}");
    e
}

#[test]
fn lambert_set_through_the_cli() {
    let d = tempfile::tempdir().unwrap();
    let files = synth(
        &d.path().join("in"),
        "lambert",
        &["--tau", "0.5", "--sym", "4"],
    );
    assert_eq!(files.len(), 42);
    let head = std::fs::read_to_string(&files[0]).unwrap();
    assert!(
        head.starts_with("#material: Lambertian diffuser (synthetic)\n# SYNTHETIC"),
        "{head}"
    );
    let xml = d.path().join("out.xml");
    let rep = d.path().join("r.json");
    let err = ok(&b2r(
        &[
            "--report",
            rep.to_str().unwrap(),
            "-o",
            xml.to_str().unwrap(),
        ],
        &files,
    ));
    assert!(
        err.contains("Isym 4: 42 incidences measured, 103 derived") && err.contains("0.1903%"),
        "{err}"
    );

    let f = bsdf::read_file(&xml).unwrap();
    assert_eq!(f.material.name, "Lambertian diffuser (synthetic)");
    let c = f
        .component(Direction::TransmissionFront, Wavelength::Visible)
        .unwrap();
    assert_eq!(
        (c.matrix.cols.name(), c.matrix.rows.name()),
        (basis::EPFL_TREGENZA, basis::EPFL_5DEG)
    );
    let want = 0.5 / PI;
    for o in 0..1297 - 72 {
        for i in 0..145 {
            // The file holds f32, as Radiance does.
            assert!((c.matrix.get(o, i) / want - 1.0).abs() < 1e-7, "{o} {i}");
        }
    }
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    assert_eq!(r["incidences"].as_array().unwrap().len(), 145);
    assert_eq!(r["derived"].as_array().unwrap().len(), 103);
    assert!(
        (r["unmeasured_share"].as_f64().unwrap() - 87.5f64.to_radians().cos().powi(2)).abs()
            < 1e-12
    );
    assert!(r["max_rel_diff"].as_f64().unwrap() < 1e-6);
    let d0 = &r["derived"][0];
    assert!(
        d0["from_file"].as_str().unwrap().ends_with(".txt") && d0["map"].as_str().is_some(),
        "{d0}"
    );

    // `cfsrad convert` is the same program.
    let xml2 = d.path().join("out2.xml");
    let o = Command::new(env!("CARGO_BIN_EXE_cfsrad"))
        .args(["convert", "-q", "-o", xml2.to_str().unwrap()])
        .args(&files)
        .output()
        .unwrap();
    ok(&o);
    assert_eq!(std::fs::read(&xml).unwrap(), std::fs::read(&xml2).unwrap());

    // Upstream loads the inline bases and finds τ = 0.5 less the unmeasured 0.19%.
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    let out = engine.command("checkBSDF").arg(&xml).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = text
        .lines()
        .find(|l| l.starts_with("Ext->Int Trans"))
        .unwrap_or_else(|| panic!("{text}"));
    let pct: f64 = line
        .split_whitespace()
        .find(|w| w.ends_with('%'))
        .unwrap()
        .trim_end_matches('%')
        .parse()
        .unwrap();
    assert!((pct - 49.9).abs() < 0.051, "{line}");
}

#[test]
fn every_output_basis() {
    let d = tempfile::tempdir().unwrap();
    let files = synth(&d.path().join("in"), "clear", &["--sym", "4"]);
    for (b, cols, rows, n) in [
        ("epfl", basis::EPFL_TREGENZA, basis::EPFL_5DEG, 1297),
        ("tregenza", basis::EPFL_TREGENZA, basis::EPFL_TREGENZA, 145),
        ("klems-full", basis::KLEMS_FULL, basis::KLEMS_FULL, 145),
    ] {
        let xml = d.path().join(format!("{b}.xml"));
        ok(&b2r(
            &["-q", "--basis", b, "-o", xml.to_str().unwrap()],
            &files,
        ));
        let f = bsdf::read_file(&xml).unwrap();
        let m = &f.components[0].matrix;
        assert_eq!(
            (m.cols.name(), m.rows.name(), m.nout()),
            (cols, rows, n),
            "{b}"
        );
        // The clear lobe keeps τ = 0.8 wherever it is not cut by the grazing band.
        let tb = standard(cols);
        for i in 0..145 {
            let (theta, _) = tb.centre_angles(i);
            if theta < 60.0 {
                assert!(
                    (m.hemispherical(i) - 0.8).abs() < 2e-6,
                    "{b} column {i}: {}",
                    m.hemispherical(i)
                );
            }
        }
    }
    // --legacy names the EPFL bases without defining them; the default defines them.
    let legacy = d.path().join("legacy.xml");
    ok(&b2r(
        &["-q", "--legacy", "-o", legacy.to_str().unwrap()],
        &files,
    ));
    let l = std::fs::read_to_string(&legacy).unwrap();
    let full = std::fs::read_to_string(d.path().join("epfl.xml")).unwrap();
    assert!(!l.contains("<AngleBasisBlock>") && l.contains("EPFL/5deg Full"));
    assert!(full.contains("<AngleBasisName>EPFL/5deg Full</AngleBasisName>"));
}

#[test]
fn identity_and_matrix_input() {
    let d = tempfile::tempdir().unwrap();
    let t = standard(basis::EPFL_TREGENZA);
    let xml = d.path().join("id.xml");
    ok(&Command::new(env!("CARGO_BIN_EXE_btdf2radiance"))
        .args([
            "-q",
            "--identity",
            "--basis",
            "tregenza",
            "-o",
            xml.to_str().unwrap(),
        ])
        .output()
        .unwrap());
    let m = bsdf::read_file(&xml).unwrap().components[0].matrix.clone();
    for o in 0..145 {
        for i in 0..145 {
            let want = if o == i {
                1.0 / t.proj_solid_angle(i)
            } else {
                0.0
            };
            assert!((m.get(o, i) - want).abs() <= 1e-7 * want, "{o} {i}");
        }
    }
    // Coefficients: incidence i sends 0.6 straight through and 0.2 into patch (i + 1) mod 145.
    let mut text = String::from("# test matrix\n");
    for i in 0..145 {
        let row: Vec<String> = (0..145)
            .map(|j| {
                if j == i {
                    "0.6".into()
                } else if j == (i + 1) % 145 {
                    "0.2".into()
                } else {
                    "0".into()
                }
            })
            .collect();
        text.push_str(&row.join(" "));
        text.push('\n');
    }
    let mf = d.path().join("coeffs.txt");
    std::fs::write(&mf, &text).unwrap();
    let xml = d.path().join("m.xml");
    ok(&Command::new(env!("CARGO_BIN_EXE_btdf2radiance"))
        .args([
            "-q",
            "--basis",
            "tregenza",
            "--matrix",
            mf.to_str().unwrap(),
            "-o",
            xml.to_str().unwrap(),
        ])
        .output()
        .unwrap());
    let m = bsdf::read_file(&xml).unwrap().components[0].matrix.clone();
    for i in 0..145 {
        let j = (i + 1) % 145;
        assert!((m.get(i, i) * t.proj_solid_angle(i) - 0.6).abs() < 1e-6);
        assert!((m.get(j, i) * t.proj_solid_angle(j) - 0.2).abs() < 1e-6);
        assert!((m.hemispherical(i) - 0.8).abs() < 1e-6);
    }
    // A short line: error naming the file and line, no output.
    let bad = text.replacen("0.6 0.2", "0.6", 1);
    std::fs::write(&mf, bad).unwrap();
    let out = d.path().join("bad.xml");
    let o = Command::new(env!("CARGO_BIN_EXE_btdf2radiance"))
        .args([
            "--matrix",
            mf.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains(&format!("{}:2: expected 145", mf.display())),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn bad_input_leaves_no_output() {
    let d = tempfile::tempdir().unwrap();
    let files = synth(&d.path().join("in"), "lambert", &["--sym", "4"]);
    let victim = &files[5];
    let text = std::fs::read_to_string(victim).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("10\t100\t"))
        .unwrap()
        + 1;
    let old = text.lines().nth(line - 1).unwrap();
    std::fs::write(victim, text.replacen(old, "10\t100\tNaN", 1)).unwrap();
    let outdir = d.path().join("out");
    std::fs::create_dir(&outdir).unwrap();
    let xml = outdir.join("o.xml");
    let o = b2r(&["-o", xml.to_str().unwrap()], &files);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains(&format!("{}:{line}:", victim.display())) && e.contains("NaN"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_dir(&outdir).unwrap().count(),
        0,
        "nothing written"
    );
    // Missing incidences: a reduced set declared Isym 0.
    let d2 = tempfile::tempdir().unwrap();
    let files = synth(d2.path(), "lambert", &["--sym", "4"]);
    for f in &files {
        let t = std::fs::read_to_string(f).unwrap();
        std::fs::write(f, t.replace("#Isym = 4", "#Isym = 0")).unwrap();
    }
    let o = b2r(&["-o", xml.to_str().unwrap()], &files);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("103 incidence(s)") && e.contains("(84°, 348°)"),
        "{e}"
    );
    assert!(!xml.exists());
    // The synthesiser refuses a symmetry the model lacks.
    let o = Command::new(env!("CARGO_BIN_EXE_cfsrad"))
        .args(["synth", "--kind", "lumitop", "--sym", "1", "--out"])
        .arg(d2.path().join("x"))
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("Isym 1"));
}
