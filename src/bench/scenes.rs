//! The study's scenes (the demo office, the simple scene) and their samples.

use super::*;


pub(super) fn write_sample(path: &Path, name: &str, m: Matrix) -> anyhow::Result<()> {
    let f = BsdfFile {
        material: Material { name: name.into(), device_type: "Other".into(), ..Default::default() },
        components: vec![Component {
            direction: bsdf::Direction::TransmissionFront,
            wavelength: bsdf::Wavelength::Visible,
            matrix: m,
        }],
    };
    bsdf::write_file(path, &f, &bsdf::WriteOptions::default()).with_context(|| format!("writing {}", path.display()))
}

/// The sample in the three bases, as files: (basis, path), and its EPFL matrix.
pub(super) fn samples(dir: &Path, stem: &str, kind: Kind) -> anyhow::Result<(Vec<(OutputBasis, PathBuf)>, Matrix)> {
    std::fs::create_dir_all(dir)?;
    let epfl = stability::synth_matrix(kind, &SynthParams { sym: 0, ..Default::default() }, None)?;
    let mut out = Vec::new();
    for b in stability::BASES {
        let p = dir.join(format!("{stem}_{}.xml", methods::basis_key(b)));
        let m = if b == OutputBasis::Epfl { epfl.clone() } else { auto::in_basis(&epfl, b) };
        write_sample(&p, &format!("{stem} (SYNTHETIC, cfsrad synth --kind {})", kind.name()), m)?;
        out.push((b, p));
    }
    Ok((out, epfl))
}

/// The demo office at the equinox noon (clear sky with sun), synthetic Lumitop-like CFS.
pub fn office() -> SceneSpec {
    SceneSpec {
        key: "office",
        label: "LESO office (demo), 20 March 12:00 CET, CIE clear sky with sun, synthetic Lumitop-like CFS, lower double glazing".into(),
        room: Room::leso(),
        lower: Some(crate::demo::lower_window()),
        upper: crate::demo::upper_window(Pane::Open),
        sky: SkySpec::Gensky(crate::demo::sky(3, 20)),
        cfs_only: false,
    }
}

/// The simpler scene: the same room, CFS only (no lower window), Lambertian sample
/// (τ = 0.5), CIE overcast sky.
pub fn simple() -> SceneSpec {
    SceneSpec {
        key: "simple",
        label: "Same room, CFS only, synthetic Lambertian diffuser (τ = 0.5), CIE overcast sky, 20 March 12:00 CET".into(),
        room: Room::leso(),
        lower: None,
        upper: crate::demo::upper_window(Pane::Open),
        sky: SkySpec::Gensky(Gensky::new(3, 20, 12.0, crate::radiance::gensky::Site::LAUSANNE, SkyType::Overcast)),
        cfs_only: true,
    }
}

