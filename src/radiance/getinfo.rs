//! getinfo: the header of a Radiance file (picture, octree, ...).

use super::{Error, Run};
use crate::engine::Engine;
use std::path::Path;

/// The header lines of `file`, as upstream getinfo prints them (first line is the file name).
pub fn getinfo(engine: &Engine, file: &Path) -> Result<String, Error> {
    let o = Run::new(engine, "getinfo").arg(file).output(None)?;
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}
