//! Installing the pinned engine: pip download, sha256 check, extraction, rename into place.

use super::pin::Pin;
use crate::wheel::{self, FetchError};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum InstallError {
    #[error("the pinned engine has no wheel for {os}/{arch}; install Radiance yourself and set RADIANCE_ROOT (a directory with bin/ and lib/), or put its programs on PATH")]
    NoWheel { os: String, arch: String },
    #[error("cannot run `{python} -m pip` to fetch the Radiance engine: {what}\nhint: install Python 3 with pip (Debian: apt-get install python3-pip), set CFSRAD_PYTHON to a python that has pip, or set RADIANCE_ROOT to a Radiance you already have")]
    NoPip { python: String, what: String },
    #[error("pip could not download {file} ({status}):\n{stderr}\nhint: check that PyPI is reachable, or download the wheel yourself and set CFSRAD_ENGINE_WHEEL=/path/to/it")]
    Download { file: String, status: String, stderr: String },
    #[error("checksum mismatch for {file}:\n  expected sha256 {expected}\n  found    sha256 {found}\nthe file is not the pinned engine; nothing was installed")]
    Checksum { file: PathBuf, expected: String, found: String },
    #[error("{file} is not a usable wheel: {what}")]
    BadWheel { file: PathBuf, what: String },
    #[error("installing the engine into {dir}: {source}")]
    Io { dir: PathBuf, source: io::Error },
}

/// `$CFSRAD_HOME`, else `$XDG_CACHE_HOME/cfsrad`, else `~/.cache/cfsrad`.
pub fn cfsrad_home() -> PathBuf {
    let var = |k: &str| std::env::var_os(k).filter(|s| !s.is_empty()).map(PathBuf::from);
    if let Some(h) = var("CFSRAD_HOME") {
        return h;
    }
    if let Some(x) = var("XDG_CACHE_HOME") {
        return x.join("cfsrad");
    }
    var("HOME").unwrap_or_else(std::env::temp_dir).join(".cache").join("cfsrad")
}

const MARKER: &str = ".cfsrad-installed";

pub(crate) fn is_complete(root: &Path) -> bool {
    root.join(MARKER).is_file() && root.join("bin").join("rtrace").is_file()
}

/// Installs `pin` under `home/engine/<id>/` unless already there; returns that root.
/// Safe to call from several processes at once: a file lock serialises them.
pub fn install_pin(pin: &Pin, home: &Path) -> Result<PathBuf, InstallError> {
    let engines = home.join("engine");
    let io_err = |dir: &Path, source| InstallError::Io { dir: dir.to_path_buf(), source };
    wheel::install_dir(&engines, &pin.id, is_complete, io_err, |stage| {
        let w = pin.wheel_for_host().ok_or_else(|| InstallError::NoWheel {
            os: std::env::consts::OS.into(),
            arch: std::env::consts::ARCH.into(),
        })?;
        eprintln!("cfsrad: installing upstream Radiance {} ({} {}) into {}", pin.radiance_version, pin.package, pin.package_version, engines.join(&pin.id).display());
        let download = tempfile::Builder::new().prefix(".download-").tempdir_in(&engines).map_err(|e| io_err(&engines, e))?;
        let whl = match std::env::var_os("CFSRAD_ENGINE_WHEEL").filter(|s| !s.is_empty()) {
            Some(p) => PathBuf::from(p),
            None => {
                let req = wheel::Request {
                    package: &pin.package,
                    version: &pin.package_version,
                    file: &w.file,
                    platform: Some((&w.platform, &w.python_version, &w.implementation)),
                };
                wheel::pip_download(&req, download.path()).map_err(InstallError::from)?
            }
        };
        wheel::verify_sha256(&whl, &w.sha256)?;
        extract(pin, &whl, stage)?;
        fs::write(stage.join(MARKER), format!("{}\n{}\n", pin.id, w.sha256)).map_err(|e| io_err(stage, e))
    })
}

impl From<FetchError> for InstallError {
    fn from(e: FetchError) -> Self {
        match e {
            FetchError::NoPip { python, what } => InstallError::NoPip { python, what },
            FetchError::Download { file, status, stderr } => InstallError::Download { file, status, stderr },
            FetchError::Checksum { file, expected, found } => InstallError::Checksum { file, expected, found },
            FetchError::Unreadable { file, what } => InstallError::BadWheel { file, what },
        }
    }
}

fn extract(pin: &Pin, whl: &Path, stage: &Path) -> Result<(), InstallError> {
    let bad = |what: String| InstallError::BadWheel { file: whl.to_path_buf(), what };
    let f = fs::File::open(whl).map_err(|e| bad(e.to_string()))?;
    let mut zip = zip::ZipArchive::new(f).map_err(|e| bad(e.to_string()))?;
    let mut nbin = 0;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| bad(e.to_string()))?;
        let name = entry.name().to_string();
        let (sub, rest) = if let Some(r) = name.strip_prefix(&pin.bin_prefix) {
            ("bin", r)
        } else if let Some(r) = name.strip_prefix(&pin.lib_prefix) {
            ("lib", r)
        } else {
            continue;
        };
        if rest.is_empty() || rest.ends_with('/') || rest.split('/').any(|c| c == ".." || c.is_empty()) {
            continue;
        }
        let dest = stage.join(sub).join(rest);
        let io = |e: io::Error| InstallError::Io { dir: dest.clone(), source: e };
        fs::create_dir_all(dest.parent().unwrap()).map_err(io)?;
        let mut out = fs::File::create(&dest).map_err(io)?;
        io::copy(&mut entry, &mut out).map_err(io)?;
        if sub == "bin" {
            nbin += 1;
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                fs::set_permissions(&dest, fs::Permissions::from_mode(0o755)).map_err(io)?;
            }
        }
    }
    if nbin == 0 || !stage.join("bin").join(exe("rtrace")).is_file() {
        return Err(bad(format!("it holds no {}rtrace", pin.bin_prefix)));
    }
    Ok(())
}

fn exe(name: &str) -> String {
    format!("{name}{}", std::env::consts::EXE_SUFFIX)
}
