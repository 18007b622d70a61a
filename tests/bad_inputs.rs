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
    for (name, content) in &case.files {
        std::fs::write(tmp.path().join(name), content).map_err(|e| e.to_string())?;
    }
    for (name, content) in &case.files_hex {
        std::fs::write(tmp.path().join(name), hex(content)).map_err(|e| e.to_string())?;
    }
    let mut c = Command::new(binary(&case.cmd));
    c.args(case.args.iter().map(|a| subst(a))).current_dir(tmp.path());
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
    let mut problems = Vec::new();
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
