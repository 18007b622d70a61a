//! Typed wrappers around upstream programs: option structs in, values or files out, and
//! errors that carry the program, its arguments, its exit status and its stderr.
//!
//! A sensor under a uniform sky of radiance L reads π·L (the analytic answer), through a
//! frozen octree and a persistent rtrace fed binary rays:
//!
//! ```
//! use cfsrad::engine::Engine;
//! use cfsrad::radiance::{RenderOptions, oconv::Oconv, rtrace::{Ray, Rtrace}};
//!
//! let engine = Engine::ensure()?;
//! let dir = tempfile::tempdir()?;
//! let oct = dir.path().join("sky.oct");
//! Oconv::new()
//!     .text("void glow sky_glow 0 0 4 2 2 2 0\nsky_glow source sky 0 0 4 0 0 1 180\n")
//!     .build(engine, &oct)?;
//! let mut rt = Rtrace::new(&oct)
//!     .irradiance(true)
//!     .options(RenderOptions { ab: Some(1), ad: Some(2048), aa: Some(0.0), ..Default::default() })
//!     .spawn(engine)?;
//! let e = rt.trace(&[Ray::new([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])])?;
//! assert!((e[0][0] as f64 / (std::f64::consts::PI * 2.0) - 1.0).abs() < 0.02);
//! rt.finish()?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

/// The builder methods the wrappers share: `search` (a directory on RAYPATH, before the
/// engine's library) and `cwd` (where the program runs).
macro_rules! search_and_cwd {
    () => {
        pub fn search(mut self, dir: impl Into<PathBuf>) -> Self {
            self.search.push(dir.into());
            self
        }
        pub fn cwd(mut self, dir: impl Into<PathBuf>) -> Self {
            self.cwd = Some(dir.into());
            self
        }
    };
}

pub mod gensky;
pub mod getinfo;
pub mod oconv;
pub mod octree;
pub mod options;
pub mod rpict;
pub mod rtrace;

pub use options::RenderOptions;

use crate::engine::Engine;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A failed run of an upstream program.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot start {program}: {source}\nhint: `cfsrad engine check` tells whether the engine works")]
    Spawn { program: String, source: std::io::Error },
    #[error("{program} {args} failed ({status}){}", stderr_tail(.stderr))]
    Failed { program: String, args: String, status: String, stderr: String },
    #[error("{program}: {what}")]
    Protocol { program: String, what: String },
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Engine(#[from] crate::engine::EngineError),
}

fn stderr_tail(s: &str) -> String {
    let s = s.trim();
    if s.is_empty() { String::new() } else { format!(":\n{s}") }
}

/// Shell-like rendering of arguments for messages.
pub(crate) fn show_args<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> String {
    args.iter()
        .map(|a| {
            let a = a.as_ref().to_string_lossy();
            if a.is_empty() || a.contains(char::is_whitespace) { format!("'{a}'") } else { a.into_owned() }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// What a finished program produced.
#[derive(Debug)]
pub struct Output {
    pub stdout: Vec<u8>,
    pub stderr: String,
}

/// One invocation of an engine program.
#[derive(Debug, Clone)]
pub struct Run<'a> {
    engine: &'a Engine,
    program: String,
    args: Vec<std::ffi::OsString>,
    raypath: Vec<PathBuf>,
    cwd: Option<PathBuf>,
}

impl<'a> Run<'a> {
    pub fn new(engine: &'a Engine, program: &str) -> Run<'a> {
        Run { engine, program: program.to_string(), args: Vec::new(), raypath: Vec::new(), cwd: None }
    }
    pub fn arg(mut self, a: impl Into<std::ffi::OsString>) -> Self {
        self.args.push(a.into());
        self
    }
    pub fn args<I, S>(mut self, it: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<std::ffi::OsString>,
    {
        self.args.extend(it.into_iter().map(Into::into));
        self
    }
    /// A directory searched (RAYPATH) before the engine's library.
    pub fn search(mut self, dir: &Path) -> Self {
        self.raypath.push(dir.to_path_buf());
        self
    }
    pub fn cwd(mut self, dir: &Path) -> Self {
        self.cwd = Some(dir.to_path_buf());
        self
    }
    /// A wrapper's search directories and working directory.
    pub fn place(mut self, search: &[PathBuf], cwd: Option<&Path>) -> Self {
        for d in search {
            self = self.search(d);
        }
        match cwd {
            Some(c) => self.cwd(c),
            None => self,
        }
    }

    pub fn command(&self) -> Command {
        let extra: Vec<&Path> = self.raypath.iter().map(PathBuf::as_path).collect();
        let mut c = self.engine.command_with(&self.program, &extra);
        c.args(&self.args);
        if let Some(d) = &self.cwd {
            c.current_dir(d);
        }
        c
    }

    fn failed(&self, status: String, stderr: String) -> Error {
        Error::Failed { program: self.program.clone(), args: show_args(&self.args), status, stderr }
    }

    /// Runs to completion with `stdin` as input; a non-zero exit is an error.
    pub fn output(&self, stdin: Option<&[u8]>) -> Result<Output, Error> {
        let mut c = self.command();
        c.stdin(if stdin.is_some() { Stdio::piped() } else { Stdio::null() }).stdout(Stdio::piped()).stderr(Stdio::piped());
        let child = c.spawn().map_err(|source| Error::Spawn { program: self.program.clone(), source })?;
        let _guard = crate::interrupt::ChildGuard::new(child.id());
        let out = match stdin {
            Some(data) => feed_and_wait(child, data.to_vec()),
            None => child.wait_with_output(),
        }
        .map_err(|source| Error::Spawn { program: self.program.clone(), source })?;
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        if !out.status.success() {
            return Err(self.failed(describe_status(out.status), stderr));
        }
        Ok(Output { stdout: out.stdout, stderr })
    }
}

/// Writes `input` to the child's piped stdin from a separate thread while collecting its
/// output, so that a program that writes a lot before reading all its input cannot deadlock
/// against us; then waits for it.
pub fn feed_and_wait(mut child: std::process::Child, input: Vec<u8>) -> std::io::Result<std::process::Output> {
    let writer = child.stdin.take().map(|mut pipe| {
        std::thread::spawn(move || {
            let _ = pipe.write_all(&input);
        })
    });
    let out = child.wait_with_output();
    if let Some(w) = writer {
        let _ = w.join();
    }
    out
}

/// "exit status 1", or "killed by signal 9".
pub(crate) fn describe_status(s: std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = s.signal() {
            return format!("killed by signal {sig}");
        }
    }
    match s.code() {
        Some(c) => format!("exit status {c}"),
        None => s.to_string(),
    }
}
