//! `cfsrad check FILE.xml [--json]`: what a BSDF file holds and whether it conserves energy,
//! in the spirit of upstream `checkBSDF`.
//!
//! Exit status: 0 for a good file, 1 when the file cannot be read, 2 when a component
//! transmits or reflects more than it receives (τ > 1 + tolerance for some incidence).

use crate::bsdf::{self, analysis};
use anyhow::Context;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The BSDF XML file.
    pub file: PathBuf,
    /// One JSON object on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,
    /// Replace negative values by 0 before computing (what Radiance does when it loads).
    #[arg(long)]
    pub clamp_negative: bool,
    /// Energy-conservation tolerance: τ > 1 + TOL is flagged.
    #[arg(long, default_value_t = 1e-3, value_name = "TOL")]
    pub tolerance: f64,
}

/// Directions per side of the Shirley–Chiu square for a tree's reciprocity table (48² × 48²
/// pairs: the average settles to a few hundredths of a point, docs/bsdf-files.md).
const TREE_PAIR_GRID: usize = 48;

/// What `check` says about a tensor-tree block, computed on the tree itself.
struct TreeInfo {
    direction: bsdf::Direction,
    ndim: usize,
    leaves: usize,
    /// Hemispherical value over a fine grid of incidences (as checkBSDF's "Max. Tot. Dir").
    max: f64,
    min: f64,
    max_theta: f64,
}

/// Everything `check` reports on a file, computed once for the text and the JSON.
pub struct Checked {
    file: bsdf::BsdfFile,
    trees: Vec<TreeInfo>,
    notes: Vec<String>,
    reports: Vec<analysis::Report>,
    recip: analysis::FileReciprocity,
    disagreement: Option<analysis::BlockDisagreement>,
    /// Whether the file itself holds both transmission blocks (a one-sided tree does not).
    both_given: bool,
}

impl Checked {
    /// Whether some component transmits or reflects more than it receives (exit status 2).
    pub fn energy_violated(&self) -> bool {
        self.reports.iter().any(|r| !r.energy_violations.is_empty())
    }
}

/// Analyses a loaded file (`notes`: what the reader left out). The library side of `check`.
pub fn analyse(any: bsdf::AnyBsdf, mut notes: Vec<String>, tolerance: f64, clamp_negative: bool) -> Checked {
    let mut trees = Vec::new();
    let mut tree_recip = None;
    // Whether the file itself holds both transmission blocks (a one-sided tree does not).
    let mut both_given = true;
    let file = match any {
        bsdf::AnyBsdf::Matrix(f) => f,
        bsdf::AnyBsdf::Tree(t) => {
            tree_recip = Some(analysis::tree_reciprocity(&t, TREE_PAIR_GRID));
            both_given = t.block(bsdf::Direction::TransmissionFront).is_some() && t.block(bsdf::Direction::TransmissionBack).is_some();
            // Per-incidence figures in Klems Full, from the tree integrated over its patches.
            let k = crate::basis::standard(crate::basis::KLEMS_FULL);
            let (f, more) = t.to_bsdf_file(&k, &k);
            notes.extend(more);
            for b in &t.blocks {
                let (max, min, max_theta) = bsdf::ttree::hemispherical_extrema(b);
                trees.push(TreeInfo { direction: b.direction, ndim: b.tree.ndim, leaves: b.tree.leaves(), max, min, max_theta });
            }
            f
        }
    };
    let opts = analysis::Options { tolerance, clamp_negative };
    let reports: Vec<analysis::Report> = file.components.iter().map(|c| analysis::analyse(c, &opts)).collect();
    let recip = tree_recip.unwrap_or_else(|| analysis::file_reciprocity(&file, bsdf::Wavelength::Visible));
    // A block made from the other by reciprocity (a one-sided tree) is ours, not the user's:
    // nothing to warn about.
    let disagreement = analysis::block_disagreement(&file).filter(|_| both_given);
    Checked { file, trees, notes, reports, recip, disagreement, both_given }
}

/// The object `cfsrad check --json` prints (`name`: its "file" field).
pub fn to_json(name: &str, c: &Checked) -> serde_json::Value {
    let Checked { file, trees, notes, reports, recip, disagreement, .. } = c;
    let comps: Vec<serde_json::Value> = reports
        .iter()
        .map(|r| {
            serde_json::json!({
                "direction": r.direction.as_str(),
                "wavelength": r.wavelength.as_str(),
                "column_basis": r.column_basis,
                "row_basis": r.row_basis,
                "ninc": r.ninc,
                "nout": r.nout,
                "hemispherical": r.hemispherical,
                "max_hemispherical": r.max_hemispherical,
                "max_at": r.max_at,
                "min_hemispherical": r.min_hemispherical,
                "lambertian": r.lambertian,
                "negative_values": r.negative_values,
                "most_negative": r.most_negative,
                "energy_violations": r.energy_violations.iter().map(|(i, t)| serde_json::json!({"column": i, "hemispherical": t})).collect::<Vec<_>>(),
                "symmetry": r.symmetry.map(stats_json),
            })
        })
        .collect();
    let m = &file.material;
    let dis = disagreement.as_ref().map(|d| {
        serde_json::json!({"uniform_sky_front": d.uniform_front, "uniform_sky_back": d.uniform_back,
                           "uniform_sky_pct": d.uniform_pct(), "max_abs": d.max_abs, "max_at": d.max_at,
                           "significant": d.significant()})
    });
    serde_json::json!({
        "file": name,
        "material": {"name": m.name, "manufacturer": m.manufacturer, "device_type": m.device_type,
                     "thickness_m": m.thickness, "width_m": m.width, "height_m": m.height},
        "components": comps,
        "reciprocity": {
            "method": if trees.is_empty() { "patch pairs" } else { "tree direction pairs" },
            "transmission": recip.transmission.map(stats_json),
            "reflection_front": recip.reflection_front.map(stats_json),
            "reflection_back": recip.reflection_back.map(stats_json),
        },
        "transmission_blocks": dis,
        "tensor_tree": (!trees.is_empty()).then(|| trees.iter().map(|t| serde_json::json!({
            "direction": t.direction.as_str(), "ndim": t.ndim, "leaves": t.leaves,
            "max_hemispherical": t.max, "min_hemispherical": t.min, "max_at_theta": t.max_theta,
        })).collect::<Vec<_>>()),
        "notes": notes,
    })
}

pub fn run(args: Args) -> anyhow::Result<i32> {
    let (any, notes) =
        bsdf::read_any(&args.file).with_context(|| format!("cannot load BSDF {}", args.file.display()))?;
    for n in &notes {
        eprintln!("cfsrad: note: {}: {n}", args.file.display());
    }
    let c = analyse(any, notes, args.tolerance, args.clamp_negative);
    let Checked { file, trees, reports, recip, disagreement, .. } = &c;
    let bad = c.energy_violated();
    if args.json {
        println!("{}", to_json(&args.file.display().to_string(), &c));
    } else {
        for t in trees {
            println!(
                "Tensor tree ({}-D) '{}': {} leaves; hemispherical over a fine grid of incidences: max {:.4} (theta {:.1}), min {:.4}",
                t.ndim,
                t.direction.as_str(),
                t.leaves,
                t.max,
                t.max_theta,
                t.min
            );
        }
        if !trees.is_empty() {
            println!("(the blocks below are the trees integrated over LBNL/Klems Full patches)");
        }
        print_text(&args, file, reports);
        print_reciprocity(recip);
        if !trees.is_empty() {
            println!("(tensor tree: the table is computed on the trees, {TREE_PAIR_GRID}^2 x {TREE_PAIR_GRID}^2 direction pairs; checkBSDF samples its own)");
            if !c.both_given {
                println!("(one transmission tree: the other block is made from it by reciprocity, so transmission is not compared, as checkBSDF)");
            }
        }
    }
    if let Some(d) = disagreement.as_ref().filter(|d| d.significant()) {
        let cols = &file.component(bsdf::Direction::TransmissionFront, bsdf::Wavelength::Visible).unwrap().matrix.cols;
        eprintln!(
            "cfsrad: warning: {}: {}; our mkillum uses the front block (w= chooses), so the BSDF material will give a different answer from the same file",
            args.file.display(),
            d.describe(cols)
        );
    }
    if bad {
        eprintln!(
            "cfsrad: {}: energy is not conserved (hemispherical value > 1 + {} for some incidence)",
            args.file.display(),
            args.tolerance
        );
        return Ok(2);
    }
    Ok(0)
}

fn print_text(args: &Args, file: &bsdf::BsdfFile, reports: &[analysis::Report]) {
    let m = &file.material;
    let dim = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x} m"));
    println!("File: {}", args.file.display());
    println!("Name: '{}'  Manufacturer: '{}'  DeviceType: '{}'", m.name, m.manufacturer, m.device_type);
    println!("Width x Height x Thickness: {} x {} x {}", dim(m.width), dim(m.height), dim(m.thickness));
    for (c, r) in file.components.iter().zip(reports) {
        let what = match r.direction {
            bsdf::Direction::TransmissionFront | bsdf::Direction::TransmissionBack => "transmittance",
            _ => "reflectance",
        };
        let (t, p) = c.matrix.cols.centre_angles(r.max_at);
        println!();
        println!("{} ({})", r.direction.as_str(), r.wavelength.as_str());
        println!("  columns (incidence): {} ({} patches)", r.column_basis, r.ninc);
        println!("  rows (outgoing):     {} ({} patches)", r.row_basis, r.nout);
        println!(
            "  hemispherical {what}: max {:.4} (column {}, centre theta {t:.1} phi {p:.1}), min {:.4}",
            r.max_hemispherical, r.max_at, r.min_hemispherical
        );
        println!("  Lambertian part (as checkBSDF: pi x smallest value, 0 below 1 %): {:.4}", r.lambertian);
        if r.negative_values > 0 {
            println!(
                "  negative values: {} (most negative {}){}",
                r.negative_values,
                r.most_negative,
                if args.clamp_negative { ", clamped to 0" } else { "; Radiance replaces them by 0" }
            );
        } else {
            println!("  negative values: 0");
        }
        if let Some(x) = r.symmetry {
            println!(
                "  symmetry within the block, f(o,i) vs f(i,o) (min avg max %): {:.3} {:.3} {:.3} over {} pairs",
                x.min_pct, x.avg_pct, x.max_pct, x.pairs
            );
        }
        for (i, tv) in r.energy_violations.iter().take(10) {
            let (t, p) = c.matrix.cols.centre_angles(*i);
            println!("  ENERGY: column {i} (theta {t:.1} phi {p:.1}) has {what} {tv:.4} > 1");
        }
        if r.energy_violations.len() > 10 {
            println!("  ENERGY: ... {} columns in all", r.energy_violations.len());
        }
    }
}

fn stats_json(x: analysis::Reciprocity) -> serde_json::Value {
    serde_json::json!({"min_pct": x.min_pct, "avg_pct": x.avg_pct, "max_pct": x.max_pct, "pairs": x.pairs})
}

/// checkBSDF's table, its labels and its format (one decimal, tab-separated).
fn print_reciprocity(r: &analysis::FileReciprocity) {
    println!();
    println!("Component\tReciprocity Error (min avg max %)");
    for (label, x) in [
        ("Interior Refl", r.reflection_back),
        ("Exterior Refl", r.reflection_front),
        ("Transmission", r.transmission),
    ] {
        // checkBSDF prints "0" where no pair counts (a missing block included).
        match x {
            Some(x) if x.pairs > 0 => println!("{label}\t{:5.1}\t{:5.1}\t{:5.1}", x.min_pct, x.avg_pct, x.max_pct),
            _ => println!("{label}\t  0\t  0\t  0"),
        }
    }
}
