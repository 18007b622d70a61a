//! `cfsrad synth`: a synthetic IEA 21 data set from an analytic BTDF (see `iea21::synth`).

use crate::iea21::synth::{self, Kind, SynthParams};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The analytic model.
    #[arg(long, value_enum)]
    pub kind: Kind,
    /// Hemispherical transmittance (default: lambert 0.5, clear 0.8, redirect 0.6, lumitop 0.6).
    #[arg(long)]
    pub tau: Option<f64>,
    /// Lobe width in degrees (default: clear 2, redirect 6, lumitop 10).
    #[arg(long)]
    pub sigma: Option<f64>,
    /// #Isym of the set: 0 writes all 145 incidences, 4 the 42 with φ1 in [0°, 90°],
    /// 1 one per band, 2 φ1 in [0°, 180°], 3 φ1 in [−90°, 90°].
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=4))]
    pub sym: u8,
    /// Directory to write into.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<i32> {
    let params = SynthParams {
        tau: args.tau,
        sigma: args.sigma,
        sym: args.sym,
    };
    let files = synth::write_set(args.kind, &params, &args.out)?;
    eprintln!(
        "wrote {} synthetic IEA 21 file(s) ({}, Isym {}) into {}",
        files.len(),
        args.kind.name(),
        args.sym,
        args.out.display()
    );
    Ok(0)
}
