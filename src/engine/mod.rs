//! Finding, installing and running the upstream Radiance engine.
//!
//! Discovery order: `RADIANCE_ROOT` (a directory with `bin/` and `lib/`), the project's
//! installed pin (`$CFSRAD_HOME/engine/<id>/`), the programs on `PATH` with the user's
//! `RAYPATH`. [`Engine::ensure`] installs the pin when none is found.

mod install;
mod pin;

pub use install::{cfsrad_home, install_pin, InstallError};
pub use pin::{Pin, Wheel};

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Where an engine came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// `RADIANCE_ROOT` pointed at it.
    RadianceRoot,
    /// The pinned build, installed by cfsrad.
    Pin,
    /// Found on `PATH`; its library path is the user's `RAYPATH`.
    Path,
}

/// A usable Radiance: where its programs and library files are.
#[derive(Debug, Clone)]
pub struct Engine {
    bin: PathBuf,
    /// The engine's library directories (rayinit.cal, illum.cal ...), searched last.
    lib: Vec<PathBuf>,
    source: Source,
    root: Option<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("RADIANCE_ROOT={root} is not a Radiance installation: {what}")]
    BadRoot { root: PathBuf, what: String },
    #[error(transparent)]
    Install(#[from] InstallError),
    #[error("{program} (in {dir}) is missing or cannot run: {what}\nhint: `cfsrad engine install` reinstalls the pinned engine; or set RADIANCE_ROOT")]
    Broken { program: String, dir: PathBuf, what: String },
    #[error("rtrace in {dir}: {what}\nhint: `cfsrad engine install` installs the pinned Radiance 6.0a; or point RADIANCE_ROOT at Radiance 5.3 or later")]
    Version { dir: PathBuf, what: String },
}

impl Engine {
    /// The engine cfsrad uses, installed on first call if needed. Cached per process.
    pub fn ensure() -> Result<&'static Engine, EngineError> {
        static ENGINE: OnceLock<Engine> = OnceLock::new();
        if let Some(e) = ENGINE.get() {
            return Ok(e);
        }
        let e = match Engine::discover()? {
            Some(e) => e,
            None => {
                let root = install_pin(&Pin::builtin(), &cfsrad_home())?;
                Engine::from_root(&root, Source::Pin)
            }
        };
        Ok(ENGINE.get_or_init(|| e))
    }

    /// Looks for an engine without installing anything.
    pub fn discover() -> Result<Option<Engine>, EngineError> {
        if let Some(root) = std::env::var_os("RADIANCE_ROOT").filter(|s| !s.is_empty()) {
            let root = PathBuf::from(root);
            for sub in ["bin", "lib"] {
                if !root.join(sub).is_dir() {
                    return Err(EngineError::BadRoot { root, what: format!("it has no {sub}/ directory") });
                }
            }
            return Ok(Some(Engine::from_root(&root, Source::RadianceRoot)));
        }
        let pinned = cfsrad_home().join("engine").join(&Pin::builtin().id);
        if install::is_complete(&pinned) {
            return Ok(Some(Engine::from_root(&pinned, Source::Pin)));
        }
        if let Some(bin) = find_on_path("rtrace") {
            let lib = std::env::var_os("RAYPATH")
                .map(|p| std::env::split_paths(&p).filter(|d| d.as_os_str() != ".").collect())
                .unwrap_or_default();
            return Ok(Some(Engine { bin, lib, source: Source::Path, root: None }));
        }
        Ok(None)
    }

    /// An engine rooted at a directory with `bin/` and `lib/`.
    pub fn from_root(root: &Path, source: Source) -> Engine {
        Engine { bin: root.join("bin"), lib: vec![root.join("lib")], source, root: Some(root.to_path_buf()) }
    }

    pub fn source(&self) -> &Source {
        &self.source
    }
    /// The installation root (`bin/`, `lib/`), if it has one.
    pub fn root(&self) -> Option<&Path> {
        self.root.as_deref()
    }
    pub fn bin_dir(&self) -> &Path {
        &self.bin
    }
    pub fn lib_dirs(&self) -> &[PathBuf] {
        &self.lib
    }

    /// Full path of one of the engine's programs.
    pub fn program(&self, name: &str) -> PathBuf {
        self.bin.join(name)
    }

    /// `RAYPATH` for a run: `.`, then the caller's directories, then the engine's library.
    pub fn raypath(&self, extra: &[&Path]) -> OsString {
        let mut dirs: Vec<PathBuf> = vec![PathBuf::from(".")];
        dirs.extend(extra.iter().map(|p| p.to_path_buf()));
        dirs.extend(self.lib.iter().cloned());
        std::env::join_paths(dirs).unwrap_or_default()
    }

    /// A command for one of the engine's programs with `RAYPATH` set to `.` + the engine's
    /// library. Add directories with [`Engine::command_with`].
    pub fn command(&self, name: &str) -> Command {
        self.command_with(name, &[])
    }

    /// As [`Engine::command`], with `extra` directories searched before the engine's library.
    pub fn command_with(&self, name: &str, extra: &[&Path]) -> Command {
        let mut c = Command::new(self.program(name));
        c.env("RAYPATH", self.raypath(extra));
        // Engine programs start each other (`!gensky` in a scene, mkillum's rtrace), by name.
        c.env("PATH", self.search_path());
        c
    }

    /// `PATH` with the engine's `bin/` first: for engine programs and for shell commands
    /// that call them (`!genbox ...` lines of a scene).
    pub fn search_path(&self) -> std::ffi::OsString {
        let mut dirs = vec![self.bin.clone()];
        dirs.extend(std::env::var_os("PATH").iter().flat_map(std::env::split_paths));
        std::env::join_paths(dirs).unwrap_or_default()
    }

    /// The first line `rtrace -version` prints, e.g. `RADIANCE 6.0a`.
    pub fn version(&self) -> Result<String, EngineError> {
        let broken = |what: String| EngineError::Broken { program: "rtrace".into(), dir: self.bin.clone(), what };
        let out = self.command("rtrace").arg("-version").output().map_err(|e| broken(e.to_string()))?;
        if !out.status.success() {
            return Err(broken(format!("`rtrace -version` exited with {}: {}", out.status, String::from_utf8_lossy(&out.stderr).trim())));
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text.lines().next().unwrap_or("").trim().to_string();
        if line.is_empty() {
            return Err(broken("`rtrace -version` printed nothing".into()));
        }
        Ok(line)
    }
}

impl Engine {
    /// [`Engine::version`], refused unless it reads `RADIANCE X.Y...` with X.Y at least 5.3
    /// (the oldest release with the matrix BSDF support cfsrad relies on).
    pub fn checked_version(&self) -> Result<String, EngineError> {
        let v = self.version()?;
        let bad = |what: String| EngineError::Version { dir: self.bin.clone(), what };
        let mut w = v.split_whitespace();
        let named = w.next() == Some("RADIANCE");
        let num = w.next().and_then(|s| {
            let (maj, rest) = s.split_once('.')?;
            let min: String = rest.chars().take_while(char::is_ascii_digit).collect();
            Some((maj.parse::<u32>().ok()?, min.parse::<u32>().ok()?))
        });
        match (named, num) {
            (true, Some(n)) if n >= (5, 3) => Ok(v),
            (true, Some(_)) => Err(bad(format!("`rtrace -version` says '{v}': cfsrad needs Radiance 5.3 or later"))),
            _ => Err(bad(format!(
                "`rtrace -version` printed '{v}', which is not a Radiance version line (expected 'RADIANCE 5.3' or later)"
            ))),
        }
    }
}

fn find_on_path(prog: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(prog)).find(|p| p.is_file()).and_then(|p| p.parent().map(Path::to_path_buf))
}
