//! Runs every case of the bad-input corpus in `tests/bad/*.toml`: each names a command of
//! this crate, its arguments and input files, the exit code it must give, words its message
//! must contain (file, line, what was expected), and outputs that must not exist afterwards.
//!
//! Case format:
//! ```toml
//! cmd = "btdf2radiance"            # cfsrad | btdf2radiance | mkillum
//! args = ["-o", "{tmp}/out.xml", "{tmp}/a.txt"]
//! stdin = "..."                    # optional
//! exit = 1
//! stderr = ["a.txt", "line 3"]     # all must appear in stderr
//! absent = ["{tmp}/out.xml"]       # must not exist afterwards
//! [files]                          # written into {tmp} first
//! "a.txt" = "..."
//! [files_hex]                      # the same, for bytes TOML strings cannot hold
//! "b.txt" = "23b0"
//! [env]
//! RADIANCE_ROOT = "{tmp}/nowhere"
//! ```
//!
//! More keys: `stdout = [...]` (words standard output must contain), `octree = ["a.rad"]`
//! (makes `{tmp}/scene.oct` from those files with the engine's oconv first), `created =
//! [...]` (files the run may add to `{tmp}`: any other new file is a partial output left
//! behind). Every case runs with `TMPDIR={tmp}/.tmp`, which must be empty afterwards.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    cmd: String,
    #[serde(default)]
    args: Vec<String>,
    stdin: Option<String>,
    exit: i32,
    #[serde(default)]
    stderr: Vec<String>,
    #[serde(default)]
    absent: Vec<String>,
    #[serde(default)]
    files: BTreeMap<String, String>,
    #[serde(default)]
    files_hex: BTreeMap<String, String>,
    /// Environment variables for the run.
    #[serde(default)]
    env: BTreeMap<String, String>,
    /// Why the case exists (shown on failure).
    #[serde(default)]
    about: String,
    #[serde(default)]
    stdout: Vec<String>,
    /// Scene files for `{tmp}/scene.oct`.
    #[serde(default)]
    octree: Vec<String>,
    /// Files the run may create in `{tmp}`.
    #[serde(default)]
    created: Vec<String>,
}

fn binary(cmd: &str) -> &'static str {
    match cmd {
        "cfsrad" => env!("CARGO_BIN_EXE_cfsrad"),
        "btdf2radiance" => env!("CARGO_BIN_EXE_btdf2radiance"),
        "mkillum" => env!("CARGO_BIN_EXE_mkillum"),
        other => panic!("unknown cmd '{other}'"),
    }
}

fn hex(s: &str) -> Vec<u8> {
    let s: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex")).collect()
}

fn run_case(path: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let case: Case = toml::from_str(&text).map_err(|e| format!("bad case file: {e}"))?;
    let tmp = tempfile::tempdir().map_err(|e| e.to_string())?;
    let subst = |s: &str| s.replace("{tmp}", &tmp.path().to_string_lossy());
    let put = |name: &str, bytes: &[u8]| -> Result<(), String> {
        let p = tmp.path().join(name);
        std::fs::create_dir_all(p.parent().unwrap()).map_err(|e| e.to_string())?;
        std::fs::write(p, bytes).map_err(|e| e.to_string())
    };
    for (name, content) in &case.files {
        put(name, content.as_bytes())?;
    }
    for (name, content) in &case.files_hex {
        put(name, &hex(content))?;
    }
    if !case.octree.is_empty() {
        let engine = cfsrad::engine::Engine::ensure().map_err(|e| e.to_string())?;
        let o = engine.command("oconv").args(&case.octree).current_dir(tmp.path()).output().map_err(|e| e.to_string())?;
        if !o.status.success() {
            return Err(format!("oconv failed: {}", String::from_utf8_lossy(&o.stderr)));
        }
        std::fs::write(tmp.path().join("scene.oct"), &o.stdout).map_err(|e| e.to_string())?;
    }
    let before: Vec<String> = names_in(tmp.path());
    let scratch = tmp.path().join(".tmp");
    std::fs::create_dir(&scratch).map_err(|e| e.to_string())?;
    let mut c = Command::new(binary(&case.cmd));
    c.args(case.args.iter().map(|a| subst(a))).current_dir(tmp.path()).env("TMPDIR", &scratch);
    for (k, v) in &case.env {
        c.env(k, subst(v));
    }
    c.stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = c.spawn().map_err(|e| e.to_string())?;
    let input = case.stdin.as_deref().map(subst).unwrap_or_default();
    let mut pipe = child.stdin.take().unwrap();
    let w = std::thread::spawn(move || {
        let _ = pipe.write_all(input.as_bytes());
    });
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let _ = w.join();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut problems = Vec::new();
    for word in &case.stdout {
        if !stdout.contains(&subst(word)) {
            problems.push(format!("stdout lacks {word:?}"));
        }
    }
    let left: Vec<String> = names_in(&scratch);
    if !left.is_empty() {
        problems.push(format!("temporary files left in TMPDIR: {left:?}"));
    }
    let _ = std::fs::remove_dir_all(&scratch);
    for n in names_in(tmp.path()) {
        if !before.contains(&n) && !case.created.contains(&n) {
            problems.push(format!("{n} appeared in the working directory (a partial output?)"));
        }
    }
    if out.status.code() != Some(case.exit) {
        problems.push(format!("exit {:?}, expected {}", out.status.code(), case.exit));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        problems.push("it panicked".into());
    }
    for word in &case.stderr {
        if !stderr.contains(&subst(word)) {
            problems.push(format!("stderr lacks {word:?}"));
        }
    }
    for p in &case.absent {
        if Path::new(&subst(p)).exists() {
            problems.push(format!("{p} was left behind"));
        }
    }
    // Nothing half-written: no temporary files of ours in the working directory.
    for e in std::fs::read_dir(tmp.path()).map_err(|e| e.to_string())?.flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        if n.ends_with(".part") {
            problems.push(format!("temporary file {n} was left behind"));
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{} ({})\n  stderr was: {}", problems.join("; "), case.about, stderr.trim().replace('\n', "\n    ")))
    }
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).map(|r| r.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect()).unwrap_or_default();
    v.sort();
    v
}

#[test]
fn corpus_of_bad_inputs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let mut cases: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect();
    cases.sort();
    let mut failed = Vec::new();
    for c in &cases {
        if let Err(e) = run_case(c) {
            failed.push(format!("{}: {e}", c.file_name().unwrap().to_string_lossy()));
        }
    }
    assert!(!cases.is_empty());
    assert!(failed.is_empty(), "{} of {} cases failed:\n{}", failed.len(), cases.len(), failed.join("\n"));
    eprintln!("{} bad-input cases refused as expected", cases.len());
}
