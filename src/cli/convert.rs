//! `cfsrad convert` / `btdf2radiance`: IEA 21 BTDF files (or a matrix of transmission
//! coefficients, or the identity) to a Radiance BSDF XML file.

use crate::bsdf::{self, WriteOptions};
use crate::iea21::{self, ConvertOptions, OutputBasis};
use anyhow::Context;
use clap::Parser;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output angle bases: epfl = EPFL/Tregenza Full × EPFL/5deg Full (145 × 1297),
    /// tregenza = 145 × 145, klems-full = LBNL/Klems Full both ways.
    #[arg(long, value_enum, default_value_t = OutputBasis::Epfl)]
    pub basis: OutputBasis,
    /// Write the paper's Table 1 form: EPFL bases named but not defined (stock Radiance
    /// cannot load such a file).
    #[arg(long)]
    pub legacy: bool,
    /// Also write the conversion report as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// The XML file to write (written whole or not at all).
    #[arg(short = 'o', long = "output", value_name = "OUT.xml")]
    pub output: PathBuf,
    /// Input is one file of 145 lines of 145 transmission coefficients (flux fractions):
    /// line i = incidence i, value j = fraction leaving through outgoing patch j, both in
    /// EPFL/Tregenza Full order.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["identity", "files"])]
    pub matrix: Option<PathBuf>,
    /// A perfectly clear sample (τ = 1, all light straight through).
    #[arg(long, conflicts_with = "files")]
    pub identity: bool,
    /// Replace negative BTDF values by 0 (by default they are kept and counted).
    #[arg(long)]
    pub clamp_negative: bool,
    /// Material name for the XML (default: #material of the files).
    #[arg(long)]
    pub material: Option<String>,
    /// Print only the summary, not the per-incidence table.
    #[arg(short, long)]
    pub quiet: bool,
    /// IEA 21 files, one per incidence.
    #[arg(value_name = "FILE")]
    pub files: Vec<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<i32> {
    let opts = ConvertOptions {
        basis: args.basis,
        clamp_negative: args.clamp_negative,
        material: args.material.clone(),
    };
    let (file, report) = if args.identity {
        iea21::identity(&opts)?
    } else if let Some(m) = &args.matrix {
        let name = m.display().to_string();
        let text = std::fs::read_to_string(m).with_context(|| format!("cannot read {name}"))?;
        iea21::convert_matrix_text(&text, &name, &opts)?
    } else {
        if args.files.is_empty() {
            anyhow::bail!("no input: give IEA 21 files, --matrix FILE or --identity");
        }
        iea21::convert_files(&args.files, &opts)?
    };
    bsdf::write_file(
        &args.output,
        &file,
        &WriteOptions {
            legacy: args.legacy,
        },
    )?;
    if let Some(rp) = &args.report {
        let json = serde_json::to_vec_pretty(&report)?;
        crate::fsutil::write_bytes_atomic(rp, &json)
            .with_context(|| format!("cannot write the report {}", rp.display()))?;
    }
    let mut text = report.summary();
    if args.quiet {
        text = text
            .lines()
            .filter(|l| !l.starts_with("  "))
            .map(|l| format!("{l}\n"))
            .collect();
    }
    eprint!("{text}");
    let m = &file.components[0].matrix;
    eprintln!(
        "wrote {} ({} × {}: {} columns × {} rows)",
        args.output.display(),
        m.ninc(),
        m.nout(),
        m.cols.name(),
        m.rows.name()
    );
    Ok(0)
}

#[derive(Parser, Debug)]
#[command(
    name = "btdf2radiance",
    version,
    about = "Convert IEA 21 BTDF files to a Radiance BSDF XML file"
)]
struct Btdf2Radiance {
    #[command(flatten)]
    args: Args,
}

/// Entry point of the `btdf2radiance` binary.
pub fn main_as_btdf2radiance() -> i32 {
    crate::interrupt::install();
    let cli = Btdf2Radiance::parse();
    match run(cli.args) {
        Ok(c) => c,
        Err(_) if crate::interrupt::interrupted() => {
            eprintln!("btdf2radiance: interrupted");
            130
        }
        Err(e) => {
            super::print_error("btdf2radiance", &e);
            1
        }
    }
}
