//! oconv, always frozen (`-f`) so the octree does not depend on the scene files staying put.

use super::{Error, Run};
use crate::engine::Engine;
use std::path::{Path, PathBuf};

/// An octree to build from scene files (and scene text on standard input).
#[derive(Debug, Clone, Default)]
pub struct Oconv {
    pub inputs: Vec<PathBuf>,
    /// Scene text given on standard input, after the files.
    pub stdin_text: Option<String>,
    /// Directories searched for files the scene refers to (.cal, .dat, .xml).
    pub search: Vec<PathBuf>,
    /// Working directory (scene files' relative paths are resolved from it).
    pub cwd: Option<PathBuf>,
}

impl Oconv {
    pub fn new() -> Oconv {
        Oconv::default()
    }
    pub fn input(mut self, p: impl Into<PathBuf>) -> Self {
        self.inputs.push(p.into());
        self
    }
    pub fn text(mut self, t: impl Into<String>) -> Self {
        self.stdin_text = Some(t.into());
        self
    }
    search_and_cwd!();

    /// Writes the octree to `out` (atomically).
    pub fn build(&self, engine: &Engine, out: &Path) -> Result<(), Error> {
        let mut run = Run::new(engine, "oconv").arg("-f").place(&self.search, self.cwd.as_deref());
        run = run.args(self.inputs.iter().map(|p| p.as_os_str().to_os_string()));
        if self.stdin_text.is_some() {
            run = run.arg("-");
        }
        let o = run.output(self.stdin_text.as_deref().map(str::as_bytes))?;
        crate::fsutil::write_bytes_atomic(out, &o.stdout).map_err(|source| Error::Io { path: out.to_path_buf(), source })
    }
}
