//! The LBNL WindowElement XML (matrix BSDFs), as current Radiance reads it.
//!
//! Precision: Radiance stores matrix values as C `float`. The reader rounds every value to
//! the nearest f32 (so what we analyse is what Radiance renders), and the writer prints the
//! shortest decimal that reads back as the same f32. Hence read → write → read is exact and
//! write → read → write gives the same bytes; a matrix computed in f64 and written loses
//! what Radiance would lose anyway (relative 6e-8).

use super::{BsdfFile, Error};
use crate::basis::Registry;
use read::Parser;
use std::io::Write;
use std::path::Path;
use write::{check_writable, emit};

/// Options of the writer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// Leave out the AngleBasis definitions of non-Klems bases (the paper's Table 1 form).
    /// Such files load only where the EPFL bases are built in: stock Radiance rejects them.
    pub legacy: bool,
}

/// Reads a matrix BSDF file; bases defined in the file are checked against the standard
/// registry (Klems + the EPFL patch set).
pub fn read_file(path: &Path) -> Result<BsdfFile, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let name = path.display().to_string();
    let text = match std::str::from_utf8(&bytes) {
        Ok(t) => t,
        Err(e) => {
            let (line, col) = line_col(&bytes, e.valid_up_to());
            return Err(Error::parse(name, line, col, "not valid UTF-8 text"));
        }
    };
    let mut registry = Registry::global().clone();
    read_str(text, &name, &mut registry)
}

/// Reads a matrix BSDF from text. Bases the file defines are added to `registry`; a name
/// the registry knows with a different definition is an error showing both.
pub fn read_str(text: &str, source_name: &str, registry: &mut Registry) -> Result<BsdfFile, Error> {
    Parser::new(text, source_name, registry).run()
}

/// Writes `file` to `path` atomically (nothing is left behind on failure).
pub fn write_file(path: &Path, file: &BsdfFile, opts: &WriteOptions) -> Result<(), Error> {
    let name = path.display().to_string();
    check_writable(file, &name)?;
    crate::fsutil::write_atomic(path, |w| emit(w, file, opts)).map_err(|source| Error::Io { path: path.to_path_buf(), source })
}

/// Writes `file` as XML to any writer (validated first, so an invalid file writes nothing).
pub fn write_to(w: &mut dyn Write, file: &BsdfFile, opts: &WriteOptions) -> Result<(), Error> {
    check_writable(file, "<output>")?;
    emit(w, file, opts).map_err(|source| Error::Io { path: "<output>".into(), source })
}

mod elements;
mod read;
mod write;

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &[u8], at: usize) -> (usize, usize) {
    let at = at.min(text.len());
    let before = &text[..at];
    let line = 1 + before.iter().filter(|&&c| c == b'\n').count();
    let line_start = before.iter().rposition(|&c| c == b'\n').map_or(0, |p| p + 1);
    let col = 1 + before[line_start..].iter().filter(|&&c| (c & 0xC0) != 0x80).count();
    (line, col)
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column() {
        let t = "ab\ncdé\nf";
        assert_eq!(line_col(t.as_bytes(), 0), (1, 1));
        assert_eq!(line_col(t.as_bytes(), 3), (2, 1));
        assert_eq!(line_col(t.as_bytes(), 7), (2, 4));
        assert_eq!(line_col(t.as_bytes(), 8), (3, 1));
    }
}
