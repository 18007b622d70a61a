//! A honeybee-radiance model folder (`folder.cfg`): scene, apertures, aperture groups with
//! their BSDFs, grids and views, read as a [`Model`].

use std::path::Path;

use super::{Error, Model, Origin};

/// Reads the folder at `dir`.
pub fn load(dir: &Path) -> Result<Model, Error> {
    Err(Error::at(&Origin::new(&dir.join("folder.cfg"), 0), "honeybee-radiance folders are not read yet"))
}
