//! Without a BSDF our mkillum is upstream's: same scene text, same data files, same
//! messages and exit code, byte for byte (each run in a clean directory, with -u-).

use cfsrad::engine::Engine;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/mkillum")
}

fn raypath(e: &Engine) -> std::ffi::OsString {
    let mut d = vec![PathBuf::from(".")];
    d.extend(e.lib_dirs().iter().cloned());
    std::env::join_paths(d).unwrap()
}

/// A clean directory holding the case's files, room.rad and the octree of both.
fn setup(case: &str) -> tempfile::TempDir {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(scenes().join("room.rad"), d.path().join("room.rad")).unwrap();
    for f in std::fs::read_dir(scenes().join(case)).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, d.path().join(f.file_name().unwrap())).unwrap();
    }
    let oct = Command::new(e.program("oconv"))
        .args(["-f", "room.rad", "input.rad"])
        .env("RAYPATH", raypath(e))
        .env(
            "PATH",
            format!(
                "{}:{}",
                e.bin_dir().display(),
                std::env::var("PATH").unwrap_or_default()
            ),
        )
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(
        oct.status.success(),
        "{}",
        String::from_utf8_lossy(&oct.stderr)
    );
    std::fs::write(d.path().join("s.oct"), oct.stdout).unwrap();
    d
}

fn run(program: &Path, dir: &Path, args: &[String], stdin_file: Option<&str>) -> Output {
    let e = Engine::ensure().unwrap();
    let mut c = Command::new(program);
    c.args(args)
        .current_dir(dir)
        .env("RAYPATH", raypath(e))
        .env(
            "PATH",
            format!(
                "{}:{}",
                e.bin_dir().display(),
                std::env::var("PATH").unwrap_or_default()
            ),
        )
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    match stdin_file {
        Some(f) => c.stdin(std::fs::File::open(dir.join(f)).unwrap()),
        None => c.stdin(Stdio::null()),
    };
    c.output().unwrap()
}

/// Every file of a directory but the inputs, with its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for f in std::fs::read_dir(dir).unwrap() {
        let p = f.unwrap().path();
        m.insert(
            p.file_name().unwrap().to_string_lossy().into_owned(),
            std::fs::read(&p).unwrap(),
        );
    }
    m
}

fn ours() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_mkillum"))
}

/// Runs upstream and ours the same way in two clean directories and compares everything.
fn compare(
    case: &str,
    extra_args: &[&str],
    input_as_file: bool,
) -> (Output, BTreeMap<String, Vec<u8>>) {
    let e = Engine::ensure().unwrap();
    let (du, dc) = (setup(case), setup(case));
    let mut args: Vec<String> = extra_args.iter().map(|s| s.to_string()).collect();
    if args.is_empty() {
        let a = std::fs::read_to_string(scenes().join(case).join("args")).unwrap();
        args = a.split_whitespace().map(String::from).collect();
        args.push("s.oct".into());
    }
    let stdin = if input_as_file {
        args.extend(["<".to_string(), "input.rad".to_string()]);
        None
    } else {
        Some("input.rad")
    };
    let up = run(&e.program("mkillum"), du.path(), &args, stdin);
    let me = run(&ours(), dc.path(), &args, stdin);
    assert_eq!(
        me.status.code(),
        up.status.code(),
        "{case}: exit codes differ"
    );
    assert_eq!(
        String::from_utf8_lossy(&me.stderr),
        String::from_utf8_lossy(&up.stderr),
        "{case}: messages differ"
    );
    let nproc = args.iter().any(|a| a == "-n");
    assert!(
        same(&me.stdout, &up.stdout, nproc),
        "{case}: output differs:\n--- upstream\n{}\n--- ours\n{}",
        String::from_utf8_lossy(&up.stdout),
        String::from_utf8_lossy(&me.stdout)
    );
    let (fu, fc) = (files(du.path()), files(dc.path()));
    assert_eq!(
        fc.keys().collect::<Vec<_>>(),
        fu.keys().collect::<Vec<_>>(),
        "{case}: different files"
    );
    for (k, v) in &fu {
        assert!(same(&fc[k], v, nproc), "{case}: {k} differs");
    }
    (up, fu)
}

/// Byte for byte; with `-n N` (N > 1), upstream mkillum sums the values as its processes
/// return them, so the last digits depend on timing even between two upstream runs (seen in
/// CI: 112.088516 against 112.088509): then the same words, numbers within 1e-6 relative.
fn same(a: &[u8], b: &[u8], nproc: bool) -> bool {
    if a == b {
        return true;
    }
    if !nproc {
        return false;
    }
    let (a, b) = (String::from_utf8_lossy(a), String::from_utf8_lossy(b));
    let (wa, wb): (Vec<&str>, Vec<&str>) = (a.split_whitespace().collect(), b.split_whitespace().collect());
    wa.len() == wb.len()
        && wa.iter().zip(&wb).all(|(x, y)| {
            x == y
                || match (x.parse::<f64>(), y.parse::<f64>()) {
                    (Ok(p), Ok(q)) => (p - q).abs() <= 1e-6 * p.abs().max(q.abs()),
                    _ => false,
                }
        })
}

#[test]
fn basic_windows_c_d_l_plus_and_minus() {
    let (out, files) = compare("basic", &[], false);
    let text = String::from_utf8_lossy(&out.stdout);
    // The case must exercise what it claims: colour data, an illum and a light.
    assert!(
        text.contains("colordata")
            && text.contains(" illum ")
            && text.contains("win_light.dist light win_light"),
        "{text}"
    );
    assert!(files.contains_key("illumR1.dat") && files.contains_key("win_light.dat"));
}

#[test]
fn names_average_colour_errors_ring_sphere_command() {
    let (out, files) = compare("names", &[], false);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("ring skylight")
            && text.contains("sphere orb")
            && text.contains("polygon win_b"),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("2 error(s)"));
    assert!(
        files.contains_key("ff.dat")
            && files.contains_key("ff2.dat")
            && files.contains_key("ffR3.dat"),
        "{:?}",
        files.keys()
    );
}

#[test]
fn glass_trans2_transfunc_include_exclude_none() {
    let (out, _) = compare("select", &[], false);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("1 clear_glass")
            && text.contains("frosted polygon pane_b")
            && !text.contains(" gone"),
        "{text}"
    );
}

/// `-n 2`: upstream mkillum hands rays to whichever rtrace process is free, so any random
/// step of the direct calculation (source subdivision, jitter, statistical source tests)
/// makes two upstream runs differ under load (seen in CI). The case's args turn those off
/// (`-ds 0 -dj 0 -dt 0 -dc 1`, no ambient), so the values cannot depend on the assignment.
#[test]
fn two_processes_and_input_files() {
    compare("nproc", &[], false);
    compare("basic", &[], true);
}

#[test]
fn defaults_and_bad_command_lines() {
    compare("basic", &["-defaults"], false);
    compare("basic", &["-ab", "2", "-defaults"], false);
    let (o, _) = compare("basic", &["-u-"], false);
    assert_ne!(o.status.code(), Some(0));
    let (o, _) = compare("basic", &["-u-", "missing.oct"], false);
    assert_ne!(o.status.code(), Some(0));
    let (o, _) = compare(
        "basic",
        &["-u-", "-ab", "0", "s.oct", "<", "nothere.rad"],
        false,
    );
    assert_ne!(o.status.code(), Some(0));
}
