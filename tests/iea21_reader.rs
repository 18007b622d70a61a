//! The IEA 21 reader: format variants read the same; every bad input is an error (or a
//! warning) that names the file and the line.

use cfsrad::iea21::reader::{ReadOptions, parse};
use cfsrad::iea21::synth::{Kind, SynthParams, samples};
use cfsrad::iea21::{ConvertOptions, Error, MeasuredFile, convert_files, convert_measured};
use std::f64::consts::PI;
use std::path::PathBuf;

const NAME: &str = "data/sample.txt";

/// A file as the instrument writes it: header, then φ2 θ2 BTDF lines (tabs), END.
fn text(theta1: f64, phi1: f64, isym: u8, material: &str) -> String {
    let mut s =
        format!("#material: {material}\n#theta_1: {theta1}°\n#phi_1: {phi1}°\n#Isym = {isym}\n");
    for (p, t, v) in samples(Kind::Clear, &SynthParams::default(), theta1, phi1).unwrap() {
        s.push_str(&format!("{p}\t{t}\t{v}\n"));
    }
    s.push_str("END\n");
    s
}

fn read(s: &str) -> Result<MeasuredFile, Error> {
    parse(s.as_bytes(), NAME, &ReadOptions::default())
}

/// The error message, which must start with "NAME:LINE:".
fn err_at(s: &str, line: usize) -> String {
    let e = read(s).expect_err("must be rejected").to_string();
    assert!(
        e.starts_with(&format!("{NAME}:{line}: ")),
        "message should name {NAME}:{line}: {e}"
    );
    e
}

/// Line number (1-based) of the first line containing `pat`.
fn line_of(s: &str, pat: &str) -> usize {
    s.lines().position(|l| l.contains(pat)).unwrap() + 1
}

#[test]
fn variants_read_the_same() {
    let base = text(24.0, 30.0, 0, "Lumitop");
    let a = read(&base).unwrap();
    assert_eq!((a.incidence.theta1, a.incidence.phi1), (24.0, 30.0));
    assert_eq!(a.cells.len(), 17 * 72 + 1);
    assert_eq!((a.grid.dphi, a.grid.dtheta, a.grid.cap), (5.0, 5.0, true));
    assert_eq!(a.material.as_ref().unwrap().0, "Lumitop");
    // Latin-1 degree sign (a lone B0 byte), CRLF, spaces, no END, no degree sign at all.
    let latin1: Vec<u8> = base
        .replace('°', "\u{1}")
        .bytes()
        .map(|b| if b == 1 { 0xB0 } else { b })
        .collect();
    let crlf = base.replace('\n', "\r\n");
    let spaces = base.replace('\t', "   ");
    let no_end = base.replace("END\n", "");
    let no_deg = base.replace('°', "");
    let commented = base.replacen("#Isym", "# measured 2004, LESO-PB\n\n#Isym", 1);
    for (what, bytes) in [
        ("latin1", latin1),
        ("crlf", crlf.into_bytes()),
        ("spaces", spaces.into_bytes()),
        ("no END", no_end.into_bytes()),
        ("no degree sign", no_deg.into_bytes()),
        ("comments", commented.into_bytes()),
    ] {
        let b =
            parse(&bytes, NAME, &ReadOptions::default()).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(b.cells, a.cells, "{what}");
        assert_eq!(b.incidence, a.incidence, "{what}");
    }
    // A Latin-1 material name (é as byte E9) is decoded, not rejected.
    let mut bytes = b"#material: Verre tremp\xE9\n".to_vec();
    bytes.extend_from_slice(base.split_once('\n').unwrap().1.as_bytes());
    let c = parse(&bytes, NAME, &ReadOptions::default()).unwrap();
    assert_eq!(c.material.unwrap().0, "Verre trempé");
}

#[test]
fn grid_is_inferred_not_assumed() {
    // A 10° × 10° grid (θ2 = 100 ... 170, cap at 180).
    let mut s = String::from("#theta_1: 0\n#phi_1: 0\n#Isym = 4\n");
    for t in (100..=170).step_by(10) {
        for p in (0..360).step_by(10) {
            s.push_str(&format!("{p} {t} 0.1\n"));
        }
    }
    s.push_str("0 180 0.1\n");
    let f = read(&s).unwrap();
    assert_eq!((f.grid.dphi, f.grid.dtheta), (10.0, 10.0));
    assert_eq!(f.grid.thetas.first(), Some(&100.0));
    // The cells tile the hemisphere down to θ2 = 95°: unmeasured share cos²85°.
    let expect = 85f64.to_radians().cos().powi(2);
    assert!(
        (f.unmeasured_share() - expect).abs() < 1e-12,
        "{}",
        f.unmeasured_share()
    );
    // Σ f Ω = 0.1 · π · (1 − cos²85°).
    assert!((f.tau() - 0.1 * std::f64::consts::PI * (1.0 - expect)).abs() < 1e-12);
}

#[test]
fn missing_sample_is_a_non_regular_grid() {
    let s = text(12.0, 60.0, 0, "x");
    let victim = "35\t120\t";
    let start = line_of(&s, "0\t120\t");
    let s2: String = s
        .lines()
        .filter(|l| !l.starts_with(victim))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = err_at(&s2, start);
    assert!(
        e.contains("non-regular grid") && e.contains("φ2 = 35°") && e.contains("θ2 = 120°"),
        "{e}"
    );
}

#[test]
fn off_grid_values() {
    let s = text(12.0, 60.0, 0, "x");
    let l = line_of(&s, "35\t120\t");
    let e = err_at(&s.replacen("35\t120\t", "37\t120\t", 1), l);
    assert!(e.contains("non-regular grid") && e.contains("37"), "{e}");
    // A whole band at an odd θ2.
    let s2 = s.replace("\t120\t", "\t121\t");
    let e = err_at(&s2, line_of(&s2, "\t121\t"));
    assert!(e.contains("non-regular grid") && e.contains("121"), "{e}");
}

#[test]
fn duplicate_sample() {
    let s = text(12.0, 60.0, 0, "x");
    let first = line_of(&s, "35\t120\t");
    let dup_line = s.lines().nth(first - 1).unwrap().to_string();
    let s2 = s.replacen("END", &format!("{dup_line}\nEND"), 1);
    let at = s2.lines().count() - 1;
    let e = err_at(&s2, at);
    assert!(
        e.contains("duplicate") && e.contains(&format!("line {first}")),
        "{e}"
    );
    // Two straight-through samples.
    let s3 = s.replacen("END", "90\t180\t1.0\nEND", 1);
    let e = err_at(&s3, s3.lines().count() - 1);
    assert!(e.contains("180"), "{e}");
}

#[test]
fn nan_and_infinite_values() {
    let s = text(12.0, 60.0, 0, "x");
    let l = line_of(&s, "35\t120\t");
    let old = s.lines().nth(l - 1).unwrap();
    for bad in ["NaN", "nan", "inf", "-inf"] {
        let s2 = s.replacen(old, &format!("35\t120\t{bad}"), 1);
        let e = err_at(&s2, l);
        assert!(e.contains("NaN") || e.contains("infinite"), "{e}");
    }
    let s2 = s.replacen(old, "35\t120\t0.1x", 1);
    assert!(err_at(&s2, l).contains("not a number"));
    let s3 = s.replacen(old, "35\t120", 1);
    assert!(err_at(&s3, l).contains("three numbers"));
}

#[test]
fn theta2_must_be_transmission() {
    let s = text(12.0, 60.0, 0, "x");
    let l = line_of(&s, "35\t120\t");
    let old = s.lines().nth(l - 1).unwrap();
    for bad in ["35\t90\t0.1", "35\t45\t0.1", "35\t181\t0.1"] {
        let e = err_at(&s.replacen(old, bad, 1), l);
        assert!(e.contains("θ2"), "{e}");
    }
    assert!(err_at(&s.replacen(old, "360\t120\t0.1", 1), l).contains("φ2"));
}

#[test]
fn negative_values_warn_and_count_clamp_only_on_request() {
    let s = text(12.0, 60.0, 0, "x");
    let l1 = line_of(&s, "35\t95\t");
    let l2 = line_of(&s, "40\t95\t");
    let s2 = s
        .replacen(s.lines().nth(l1 - 1).unwrap(), "35\t95\t-0.002", 1)
        .replacen(s.lines().nth(l2 - 1).unwrap(), "40\t95\t-0.001", 1);
    let kept = read(&s2).unwrap();
    assert_eq!(kept.negatives, 2);
    let w = kept.warnings[0].to_string();
    assert!(w.starts_with(&format!("{NAME}:{l1}: 2 negative")), "{w}");
    assert!(kept.cells.iter().any(|c| c.value == -0.002));
    let clamped = parse(
        s2.as_bytes(),
        NAME,
        &ReadOptions {
            clamp_negative: true,
        },
    )
    .unwrap();
    assert_eq!(clamped.negatives, 2);
    assert!(clamped.cells.iter().all(|c| c.value >= 0.0));
    assert!(clamped.warnings[0].to_string().contains("clamped"));
    // The τ difference is exactly the removed negative flux.
    let omega = kept.cells[l1 - 5].proj_solid_angle();
    assert!((clamped.tau() - kept.tau() - 0.003 * omega).abs() < 1e-15);
}

#[test]
fn incidence_not_a_tregenza_centre() {
    let s = text(12.0, 60.0, 0, "x");
    let e = err_at(&s.replacen("#theta_1: 12°", "#theta_1: 13°", 1), 2);
    assert!(e.contains("Tregenza") && e.contains("13"), "{e}");
    let e = err_at(&s.replacen("#phi_1: 60°", "#phi_1: 61°", 1), 3);
    assert!(e.contains("Tregenza") && e.contains("61"), "{e}");
    // Within 0.5° is accepted and snapped to the centre.
    let f = read(&s.replacen("#phi_1: 60°", "#phi_1: 60.4°", 1)).unwrap();
    assert_eq!(f.incidence.phi1, 60.0);
    let e = err_at(&s.replacen("#theta_1: 12°", "#theta_1: twelve", 1), 2);
    assert!(e.contains("theta_1"), "{e}");
    let missing = read(&s.replacen("#phi_1: 60°\n", "", 1))
        .unwrap_err()
        .to_string();
    assert!(
        missing.starts_with(NAME) && missing.contains("#phi_1"),
        "{missing}"
    );
}

#[test]
fn data_after_end_and_bad_isym() {
    let s = text(12.0, 60.0, 0, "x");
    let n = s.lines().count();
    err_at(&format!("{s}0\t95\t1\n"), n + 1);
    assert!(err_at(&s.replacen("#Isym = 0", "#Isym = 7", 1), 4).contains("Isym"));
}

fn write(dir: &std::path::Path, name: &str, s: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn files_that_disagree() {
    let d = tempfile::tempdir().unwrap();
    let a = write(d.path(), "a.txt", &text(0.0, 0.0, 4, "Lumitop"));
    let b = write(d.path(), "b.txt", &text(12.0, 0.0, 0, "Lumitop"));
    let c = write(d.path(), "c.txt", &text(12.0, 0.0, 4, "Other"));
    let a2 = write(d.path(), "a2.txt", &text(0.0, 0.0, 4, "Lumitop"));
    let opts = ConvertOptions::default();
    let (an, bn, cn, a2n) = (
        a.display().to_string(),
        b.display().to_string(),
        c.display().to_string(),
        a2.display().to_string(),
    );

    let e = convert_files(&[a.clone(), b], &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("{bn}:4: ")) && e.contains(&format!("{an}:4")) && e.contains("Isym"),
        "{e}"
    );
    let e = convert_files(&[a.clone(), c], &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("{cn}:1: "))
            && e.contains(&format!("{an}:1"))
            && e.contains("material"),
        "{e}"
    );
    let e = convert_files(&[a, a2], &opts).unwrap_err().to_string();
    assert!(
        e.contains("two files")
            && e.contains(&format!("{an}:2"))
            && e.contains(&format!("{a2n}:2")),
        "{e}"
    );
    let e = convert_files(&[d.path().join("nope.txt")], &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.txt"), "{e}");
}

#[test]
fn missing_incidences_are_listed() {
    // Isym 4 needs the 42 with φ1 in [0°, 90°]: drop one, and one derivable set member.
    let all: Vec<MeasuredFile> = cfsrad::iea21::synth::incidences_for(4)
        .iter()
        .filter(|i| !(i.theta1 == 36.0 && i.phi1 == 40.0))
        .map(|i| read(&text(i.theta1, i.phi1, 4, "x")).unwrap())
        .collect();
    assert_eq!(all.len(), 41);
    let e = convert_measured(&all, &ConvertOptions::default())
        .unwrap_err()
        .to_string();
    // (36, 40) and its images (36, 320), (36, 140), (36, 220).
    assert!(e.starts_with("4 incidence(s)"), "{e}");
    for m in ["(36°, 40°)", "(36°, 320°)", "(36°, 140°)", "(36°, 220°)"] {
        assert!(e.contains(m), "{m} in {e}");
    }
}

#[test]
fn instrument_style_fixture() {
    // Latin-1 degree signs and material, CRLF, tabs, END, background-subtraction negatives
    // at θ2 = 95° (−0.0005 at even φ2 steps, +0.0005 at odd), f = 0.1 + 0.002·(175 − θ2).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/iea21/instrument_latin1_crlf.txt");
    let f = cfsrad::iea21::reader::read_path(&path, &ReadOptions::default()).unwrap();
    assert_eq!(
        f.material.as_ref().unwrap().0,
        "Test sample é (synthetic fixture)"
    );
    assert_eq!(
        (f.incidence.theta1, f.incidence.phi1, f.isym.unwrap().0),
        (24.0, 30.0, 4)
    );
    assert_eq!(f.negatives, 36);
    assert!(
        f.warnings[0]
            .to_string()
            .starts_with(&format!("{}:6: 36 negative", path.display())),
        "{}",
        f.warnings[0]
    );
    // τ by hand: full bands of projected solid angle π(sin²θ''hi − sin²θ''lo).
    let s2 = |d: f64| d.to_radians().sin().powi(2);
    let mut want = 0.1 * PI * s2(2.5);
    for t in (100..=175).step_by(5) {
        let c = 180.0 - t as f64;
        want += (0.1 + 0.002 * (175 - t) as f64) * PI * (s2(c + 2.5) - s2(c - 2.5));
    }
    assert!((f.tau() - want).abs() < 1e-12, "{} vs {want}", f.tau());
    let cell95 = PI * (s2(87.5) - s2(82.5)) / 72.0;
    let c = cfsrad::iea21::reader::read_path(
        &path,
        &ReadOptions {
            clamp_negative: true,
        },
    )
    .unwrap();
    assert!((c.tau() - (want + 36.0 * 0.0005 * cell95)).abs() < 1e-12);
}
