//! The CFS data of a window: a BSDF file read for its visible front transmission, or the
//! demo's synthetic sample (made here, not shipped).

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};

use crate::bsdf::{BsdfFile, Direction, Matrix, Wavelength};

/// The CFS data in use.
pub struct Cfs {
    pub xml: PathBuf,
    pub file: BsdfFile,
    pub synthetic: bool,
    pub description: String,
}

impl Cfs {
    pub fn matrix(&self) -> &Matrix {
        &self.file.component(Direction::TransmissionFront, Wavelength::Visible).expect("checked on load").matrix
    }
}

/// Reads a user's XML file (visible Transmission Front needed).
pub fn load(xml: &Path) -> anyhow::Result<Cfs> {
    let file = crate::bsdf::read_file(xml).with_context(|| format!("reading the CFS file {}", xml.display()))?;
    if file.component(Direction::TransmissionFront, Wavelength::Visible).is_none() {
        bail!("{}: no visible `Transmission Front` matrix (light entering the room); give a file that has one", xml.display());
    }
    // Absolute: mkillum and rfluxmtx run in the model's directory.
    let abs = xml.canonicalize().unwrap_or_else(|_| xml.to_path_buf());
    Ok(Cfs { xml: abs, file, synthetic: false, description: format!("{} (given by the user)", xml.display()) })
}

/// The demo's sample: `cfsrad synth --kind lumitop --sym 3`, converted to 145 × 1297, in
/// `dir`. Synthetic, not measured.
pub fn demo_sample(dir: &Path) -> anyhow::Result<Cfs> {
    use crate::iea21::synth::{Kind, SynthParams, write_set};
    let data = dir.join("iea21");
    if data.exists() {
        std::fs::remove_dir_all(&data).with_context(|| format!("cannot clear {}", data.display()))?;
    }
    std::fs::create_dir_all(&data).with_context(|| format!("cannot create {}", data.display()))?;
    let files = write_set(Kind::Lumitop, &SynthParams { tau: None, sigma: None, sym: 3 }, &data)?;
    let (file, _) = crate::iea21::convert_files(&files, &Default::default()).map_err(|e| anyhow!("converting the synthetic sample: {e}"))?;
    let xml = dir.join("lumitop_synthetic_145x1297.xml");
    crate::bsdf::write_file(&xml, &file, &Default::default())?;
    Ok(Cfs {
        xml,
        file,
        synthetic: true,
        description: "synthetic Lumitop-like sample (`cfsrad synth --kind lumitop --sym 3`, 145 × 1297): NOT measured data".into(),
    })
}
