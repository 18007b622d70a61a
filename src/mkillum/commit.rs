//! The end of a run: the data files and scene text written all together, or none of them.

use std::io::Write;
use std::path::PathBuf;

use super::Error;
use super::session::Mkillum;

/// A file to write when the run has succeeded.
pub(super) enum Staged {
    Text(String),
    Move(PathBuf),
}

impl Mkillum<'_> {
    /// Removes what a failed run left (upstream's data files under temporary names).
    pub(super) fn discard(&mut self) {
        for (_, s) in &self.staged {
            if let Staged::Move(t) = s {
                let _ = std::fs::remove_file(t);
            }
        }
        self.staged.clear();
    }

    /// Writes the staged files and the scene text; on a failure (a full disk, Ctrl-C) the
    /// files this run already wrote are removed again, so that no partial set remains.
    pub(super) fn commit(&mut self) -> Result<(), Error> {
        let mut written: Vec<PathBuf> = Vec::new();
        let r = self.commit_into(&mut written);
        if r.is_err() {
            for p in &written {
                let _ = std::fs::remove_file(p);
            }
            self.discard();
        }
        r
    }

    fn commit_into(&mut self, written: &mut Vec<PathBuf>) -> Result<(), Error> {
        crate::interrupt::check().map_err(|e| Error::Upstream(e.to_string()))?;
        while !self.staged.is_empty() {
            let (dest, s) = self.staged.remove(0);
            match s {
                Staged::Text(t) => {
                    crate::fsutil::write_bytes_atomic(&dest, t.as_bytes()).map_err(|source| {
                        Error::Io {
                            path: dest.clone(),
                            source,
                        }
                    })?
                }
                Staged::Move(t) => std::fs::rename(&t, &dest).map_err(|source| {
                    let _ = std::fs::remove_file(&t);
                    Error::Io {
                        path: dest.clone(),
                        source,
                    }
                })?,
            }
            written.push(dest);
        }
        let mut stdout_text = None;
        for (dest, text) in std::mem::take(&mut self.outputs) {
            match dest {
                None => stdout_text = Some(text),
                Some(f) => {
                    let p = PathBuf::from(&f);
                    crate::fsutil::write_bytes_atomic(&p, text.as_bytes()).map_err(|source| {
                        Error::Io {
                            path: p.clone(),
                            source,
                        }
                    })?;
                    written.push(p);
                }
            }
        }
        if let Some(t) = stdout_text {
            let mut so = std::io::stdout().lock();
            so.write_all(t.as_bytes())
                .and_then(|_| so.flush())
                .map_err(|source| Error::Io {
                    path: "(standard output)".into(),
                    source,
                })?;
        }
        Ok(())
    }
}
