//! Converts a Radiance picture to a tone-mapped PNG and a false-colour PNG (cd/m²).
//! `cargo run --example hdr2png -- in.hdr out_prefix`
use cfsrad::picture::{FalseColor, Picture};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut a = std::env::args().skip(1);
    let (Some(input), Some(prefix)) = (a.next(), a.next()) else {
        anyhow::bail!("usage: hdr2png IN.hdr OUT_PREFIX");
    };
    let pic = Picture::read(&PathBuf::from(&input))?;
    let e = pic.write_png(&PathBuf::from(format!("{prefix}.png")), None)?;
    let s = pic.write_falsecolor_png(
        &PathBuf::from(format!("{prefix}_fc.png")),
        &FalseColor::default(),
    )?;
    println!(
        "{input}: {} x {}, exposure {e:.4}, false colour up to {} cd/m²",
        pic.width, pic.height, s.max
    );
    Ok(())
}
