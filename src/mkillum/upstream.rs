//! The engine's own mkillum: whole runs without a BSDF are handed to it unchanged (so the
//! output is upstream's, byte for byte), and so are single non-BSDF surfaces of a BSDF run.

use super::Error;
use super::options::{MkillumArgs, Settings};
use super::scene::{Prim, prim_text};
use crate::engine::Engine;
use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// The library path for our runs: the user's RAYPATH (or `.`), then the engine's library.
pub fn raypath(engine: &Engine) -> OsString {
    let mut dirs: Vec<PathBuf> = match std::env::var_os("RAYPATH").filter(|s| !s.is_empty()) {
        Some(p) => std::env::split_paths(&p).collect(),
        None => vec![PathBuf::from(".")],
    };
    for l in engine.lib_dirs() {
        if !dirs.contains(l) {
            dirs.push(l.clone());
        }
    }
    std::env::join_paths(dirs).unwrap_or_default()
}

/// Directories a `d=file.xml` is searched in (the user's RAYPATH, or `.`).
pub fn search_dirs(engine: &Engine) -> Vec<PathBuf> {
    std::env::split_paths(&raypath(engine)).collect()
}

pub fn command(engine: &Engine, program: &str) -> Command {
    let mut c = Command::new(engine.program(program));
    c.env("RAYPATH", raypath(engine));
    c
}

/// Runs a prepared engine command with `input` on its standard input and what it prints
/// captured (ended with us on Ctrl-C); the caller judges its exit status.
pub fn pipe(mut c: Command, program: &str, input: Vec<u8>) -> Result<std::process::Output, Error> {
    c.stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let child = c
        .spawn()
        .map_err(|e| Error::Upstream(format!("cannot start {program}: {e}")))?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    crate::radiance::feed_and_wait(child, input)
        .map_err(|e| Error::Upstream(e.to_string()))
}

/// Runs upstream mkillum with the given arguments; `stdin` None inherits ours.
pub fn run_whole(engine: &Engine, argv: &[String], stdin: Option<&[u8]>) -> Result<i32, Error> {
    let mut c = command(engine, "mkillum");
    c.args(argv);
    if stdin.is_some() {
        c.stdin(Stdio::piped());
    }
    let mut child = c.spawn().map_err(|e| {
        Error::Upstream(format!(
            "cannot start {}: {e}",
            engine.program("mkillum").display()
        ))
    })?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    if let Some(data) = stdin {
        let mut pipe = child.stdin.take().expect("piped stdin");
        let data = data.to_vec();
        let w = std::thread::spawn(move || {
            let _ = pipe.write_all(&data);
        });
        let status = child.wait().map_err(|e| Error::Upstream(e.to_string()))?;
        let _ = w.join();
        return Ok(exit_code(status));
    }
    let status = child.wait().map_err(|e| Error::Upstream(e.to_string()))?;
    Ok(exit_code(status))
}

fn exit_code(s: std::process::ExitStatus) -> i32 {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = s.signal() {
            return 128 + sig;
        }
    }
    s.code().unwrap_or(1)
}

/// What upstream made of one surface: its scene text (header stripped) and the data files
/// it wrote, under temporary names that the caller renames.
pub struct Delegated {
    pub text: String,
    pub files: Vec<String>,
    pub stderr: String,
}

/// Hands one surface to upstream with the current settings (integer `d=`). Its data files
/// get the temporary base `tmp_base` (in the working directory).
pub fn delegate(
    engine: &Engine,
    args: &MkillumArgs,
    st: &Settings,
    prim: &Prim,
    tmp_base: &str,
) -> Result<Delegated, Error> {
    let mut input = format!(
        "#@mkillum a m={} f={} c={} d={} s={} b={} {}\n",
        st.material,
        tmp_base,
        st.colour.letter(),
        st.density,
        st.samples,
        st.min_bright,
        if st.light { "l+" } else { "l-" }
    );
    input.push_str(&prim_text(prim));
    let mut c = command(engine, "mkillum");
    if args.nproc > 1 {
        c.args(["-n".to_string(), args.nproc.to_string()]);
    }
    c.args(&args.rtrace_opts).arg(&args.octree);
    let out = pipe(c, "mkillum", input.into_bytes())?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if !out.status.success() {
        return Err(Error::Upstream(format!(
            "the engine's mkillum failed on {} '{}' ({}): {}",
            prim.ptype,
            prim.name,
            prim.origin,
            stderr.trim()
        )));
    }
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    // Its header: the command line, "#@mkillum !", the echo of our option line.
    let mut lines = stdout.splitn(4, '\n');
    for _ in 0..3 {
        lines.next();
    }
    let text = lines.next().unwrap_or("").to_string();
    let files = text
        .split_whitespace()
        .filter(|w| w.starts_with(tmp_base) && w.ends_with(".dat"))
        .map(str::to_string)
        .collect();
    Ok(Delegated {
        text: format!("\n{}", text.trim_start_matches('\n')),
        files,
        stderr,
    })
}

/// A temporary base for delegated data files, unique to this process.
pub fn tmp_base(k: usize) -> String {
    format!(".cfsrad-mkillum-{}-{k}-", std::process::id())
}
