//! The built-in office: `examples/leso/` (embedded), written out beside a CFS file and read
//! back as any user's model is, so that `demo`, `annual` and `bench` without `--model` run the
//! same code as a user's building.

use std::path::{Path, PathBuf};

use super::{Error, Model, Origin};

const FILES: [(&str, &str); 7] = [
    ("cfsrad.toml", include_str!("../../examples/leso/cfsrad.toml")),
    ("materials.rad", include_str!("../../examples/leso/materials.rad")),
    ("room.rad", include_str!("../../examples/leso/room.rad")),
    ("lower.rad", include_str!("../../examples/leso/lower.rad")),
    ("upper.rad", include_str!("../../examples/leso/upper.rad")),
    ("workplane.pts", include_str!("../../examples/leso/workplane.pts")),
    ("inside.vf", include_str!("../../examples/leso/inside.vf")),
];

/// The CFS file's name in the model.
pub const CFS_XML: &str = "lumitop_synthetic_145x1297.xml";

/// Writes the office into `dir` with `xml` as its upper window's CFS, and loads it.
pub fn write(dir: &Path, xml: &Path) -> Result<Model, Error> {
    let io = |p: &Path, e: std::io::Error| Error::at(&Origin::new(p, 0), format!("cannot write: {e}"));
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    for (name, text) in FILES {
        let p = dir.join(name);
        crate::fsutil::write_bytes_atomic(&p, text.as_bytes()).map_err(|e| io(&p, e))?;
    }
    let target = dir.join(CFS_XML);
    if xml.canonicalize().ok() != target.canonicalize().ok() {
        std::fs::copy(xml, &target).map_err(|e| io(&target, e))?;
    }
    Model::load(&dir.join("cfsrad.toml"))
}

/// The office's directory in a source checkout (for tests and examples).
pub fn source_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/leso")
}
