//! `cfsrad rebin IN.xml -o OUT.xml [--basis B] [--rows B]`: a BSDF file (matrix or tensor
//! tree) as a matrix file in one of our bases. Matrices are rebinned exactly (flux-
//! conserving); tensor trees are integrated over the patches so that every column keeps the
//! tree's hemispherical transmittance (docs/bsdf-files.md). Transmission and, for matrix
//! input, reflection blocks are written; the output is written atomically.

use crate::basis::{self, Basis, Registry};
use crate::bsdf::{self, AnyBsdf, Direction};
use anyhow::{Context, bail};
use std::path::PathBuf;
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The BSDF XML file (matrix or tensor tree).
    pub file: PathBuf,
    /// Output XML file.
    #[arg(short = 'o', long = "output", value_name = "OUT.xml")]
    pub output: PathBuf,
    /// Basis of the columns (and of the rows unless --rows): kf, kh, kq (LBNL/Klems Full,
    /// Half, Quarter), tregenza (EPFL/Tregenza Full), 5deg (EPFL/5deg Full), or a full name.
    #[arg(long, default_value = "kf", value_name = "BASIS")]
    pub basis: String,
    /// Basis of the rows (outgoing directions).
    #[arg(long, value_name = "BASIS")]
    pub rows: Option<String>,
}

/// A basis by its short or full name.
pub fn basis_named(s: &str) -> anyhow::Result<Arc<Basis>> {
    let full = match s.to_ascii_lowercase().as_str() {
        "kf" | "klems" | "klems-full" => basis::KLEMS_FULL,
        "kh" | "klems-half" => basis::KLEMS_HALF,
        "kq" | "klems-quarter" => basis::KLEMS_QUARTER,
        "tregenza" | "epfl-tregenza" => basis::EPFL_TREGENZA,
        "5deg" | "epfl-5deg" => basis::EPFL_5DEG,
        _ => s,
    };
    match Registry::global().get(full) {
        Some(b) => Ok(b),
        None => bail!("unknown basis '{s}': expected kf, kh, kq, tregenza, 5deg or one of: {}", Registry::global().names().collect::<Vec<_>>().join(", ")),
    }
}

pub fn run(args: Args) -> anyhow::Result<i32> {
    let cols = basis_named(&args.basis)?;
    let rows = match &args.rows {
        Some(r) => basis_named(r)?,
        None => cols.clone(),
    };
    let (any, notes) = bsdf::read_any(&args.file).with_context(|| format!("cannot load BSDF {}", args.file.display()))?;
    for n in &notes {
        eprintln!("cfsrad: note: {}: {n}", args.file.display());
    }
    let (out, more) = rebin_any(any, &cols, &rows, &args.file.display().to_string())?;
    for n in more {
        eprintln!("cfsrad: note: {}: {n}", args.file.display());
    }
    bsdf::write_file(&args.output, &out, &Default::default())
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    Ok(0)
}

/// A matrix or tensor-tree file as a matrix file with columns `cols` and (transmission) rows
/// `rows`, with notes on what a tree left out. `name` names the file in errors.
pub fn rebin_any(any: AnyBsdf, cols: &Arc<Basis>, rows: &Arc<Basis>, name: &str) -> anyhow::Result<(bsdf::BsdfFile, Vec<String>)> {
    Ok(match any {
        AnyBsdf::Tree(t) => {
            let (f, more) = t.to_bsdf_file(cols, rows);
            if f.components.is_empty() {
                bail!("{name}: no transmission tree to convert");
            }
            (f, more)
        }
        AnyBsdf::Matrix(mut f) => {
            for c in &mut f.components {
                let (cc, rr) = match c.direction {
                    Direction::TransmissionFront | Direction::TransmissionBack => (cols.clone(), rows.clone()),
                    // A reflection keeps one basis on both axes (its reciprocity needs it).
                    _ => (cols.clone(), cols.clone()),
                };
                c.matrix = bsdf::rebin(&c.matrix, cc, rr);
            }
            (f, Vec::new())
        }
    })
}
