//! `cfsrad model check M [--json]`: what a model holds (windows, grids, views, site, units,
//! each CFS file with `cfsrad check`'s summary) and every problem as `file:line: what`.
//!
//! Exit status (as Radiance programs): 0 when the model can be used (warnings are printed),
//! 1 when it cannot. Nothing is written outside a temporary directory.

use std::path::PathBuf;

use anyhow::Context;
use serde::Serialize;

use crate::bsdf::{self, analysis};
use crate::model::{self, Model};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: Sub,
}

#[derive(clap::Subcommand, Debug)]
pub enum Sub {
    /// What the model holds and what is wrong with it (exit 1 when it cannot be used).
    Check(CheckArgs),
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// A cfsrad.toml, or a directory with one or with a honeybee-radiance folder.cfg.
    pub model: PathBuf,
    /// One JSON object on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,
}

/// `cfsrad check`'s figures for a window's CFS file.
#[derive(Debug, Clone, Serialize)]
pub struct CfsSummary {
    pub file: String,
    /// "matrix" or "tensor tree".
    pub kind: String,
    /// Column × row basis names (a matrix), or "N-D tensor tree".
    pub basis: String,
    /// Incidences × outgoing patches (a matrix), or the tree's leaves.
    pub size: String,
    /// The block that carries daylight into the room (Transmission Front, conventions.md §4),
    /// and where it came from.
    pub room_block: String,
    pub min_transmittance: f64,
    pub max_transmittance: f64,
    /// Every block the file holds (Visible).
    pub blocks: Vec<String>,
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
struct WindowOut {
    name: String,
    kind: &'static str,
    origin: String,
    polygons: usize,
    area: f64,
    room_normal: [f64; 3],
    orientation: String,
    up: String,
    cfs: Option<CfsSummary>,
}

#[derive(Debug, Clone, Serialize)]
struct GridOut {
    name: String,
    origin: String,
    sensors: usize,
    bounds: ([f64; 3], [f64; 3]),
    outside: usize,
    in_solid: usize,
}

#[derive(Debug, Clone, Serialize)]
struct ViewOut {
    name: String,
    file: String,
    args: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
struct Out {
    ok: bool,
    model: String,
    name: String,
    units: Option<&'static str>,
    bounds: Option<([f64; 3], [f64; 3])>,
    windows: Vec<WindowOut>,
    grids: Vec<GridOut>,
    views: Vec<ViewOut>,
    site: model::Site,
    warnings: Vec<String>,
    problems: Vec<String>,
}

pub fn run(args: Args) -> anyhow::Result<i32> {
    match args.command {
        Sub::Check(a) => check(a),
    }
}

fn check(a: CheckArgs) -> anyhow::Result<i32> {
    let out = match examine(&a.model) {
        Ok(o) => o,
        Err(problem) => Out {
            ok: false,
            model: a.model.display().to_string(),
            name: String::new(),
            units: None,
            bounds: None,
            windows: Vec::new(),
            grids: Vec::new(),
            views: Vec::new(),
            site: model::Site::default(),
            warnings: Vec::new(),
            problems: vec![problem],
        },
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if out.ok {
        print_text(&out);
    }
    for w in &out.warnings {
        eprintln!("cfsrad: warning: {w}");
    }
    for p in &out.problems {
        eprintln!("cfsrad: {p}");
    }
    Ok(if out.ok { 0 } else { 1 })
}

/// Loads and checks the model; a problem that makes it unusable comes back as its message.
fn examine(path: &std::path::Path) -> Result<Out, String> {
    let mut m = Model::load(path).map_err(|e| e.to_string())?;
    let engine = crate::engine::Engine::ensure().map_err(|e| format!("the Radiance engine: {e}"))?;
    let tmp = tempfile::Builder::new().prefix("cfsrad-model-check").tempdir().map_err(|e| format!("cannot make a temporary directory: {e}"))?;
    let rep = model::check::run(&mut m, engine, tmp.path()).map_err(|e| e.to_string())?;
    let mut warnings = m.warnings.clone();
    if !m.units_given {
        warnings.push(format!("{}: the model does not say its units: commands that set distances of their own (grid defaults, offsets) will ask for `units = \"m\"` or `\"ft\"` in [model]", m.path.display()));
    }
    let mut windows = Vec::new();
    for w in &m.windows {
        let cfs = match &w.bsdf {
            Some(b) => Some(cfs_summary(b).map_err(|e| format!("{}: window '{}': {e:#}", w.origin, w.name))?),
            None => None,
        };
        windows.push(WindowOut {
            name: w.name.clone(),
            kind: if w.is_cfs() { "cfs" } else { "plain" },
            origin: w.origin.to_string(),
            polygons: w.polygons.len(),
            area: w.area(),
            room_normal: w.room_normal,
            orientation: w.orientation_note.clone(),
            up: w.up.clone(),
            cfs,
        });
    }
    let grids = m.grids.iter().zip(&rep.grids).map(|(g, r)| GridOut { name: g.name.clone(), origin: g.origin.to_string(), sensors: g.sensors.len(), bounds: sensor_bounds(&g.sensors), outside: r.outside, in_solid: r.in_solid }).collect();
    let views = m.views.iter().map(|v| ViewOut { name: v.name.clone(), file: v.file.display().to_string(), args: v.args.clone() }).collect();
    Ok(Out {
        ok: true,
        model: m.path.display().to_string(),
        name: m.name.clone(),
        units: m.units_given.then(|| m.units.as_str()),
        bounds: Some(rep.bounds),
        windows,
        grids,
        views,
        site: m.site.clone(),
        warnings,
        problems: Vec::new(),
    })
}

fn sensor_bounds(s: &[[f64; 6]]) -> ([f64; 3], [f64; 3]) {
    model::geometry::bounds(s.iter().map(|p| [p[0], p[1], p[2]])).unwrap_or(([0.0; 3], [0.0; 3]))
}

/// The figures `cfsrad check` gives for the block that lights the room.
pub fn cfs_summary(file: &std::path::Path) -> anyhow::Result<CfsSummary> {
    let (any, notes) = bsdf::read_any(file).with_context(|| format!("cannot load BSDF {}", file.display()))?;
    let (tf, tb) = (bsdf::Direction::TransmissionFront, bsdf::Direction::TransmissionBack);
    let file_s = file.display().to_string();
    match any {
        bsdf::AnyBsdf::Tree(t) => {
            let blocks: Vec<String> = t.blocks.iter().map(|b| b.direction.as_str().to_string()).collect();
            let (b, from) = match (t.block(tf), t.block(tb)) {
                (Some(b), _) => (b, "Transmission Front"),
                (None, Some(b)) => (b, "Transmission Back (the file has no front tree: these figures are the back block's)"),
                (None, None) => anyhow::bail!("{}: no transmission tree", file.display()),
            };
            let (max, min, _) = bsdf::ttree::hemispherical_extrema(b);
            Ok(CfsSummary { file: file_s, kind: "tensor tree".into(), basis: format!("{}-D tensor tree", t.ndim), size: format!("{} leaves", b.tree.leaves()), room_block: from.into(), min_transmittance: min, max_transmittance: max, blocks, notes })
        }
        bsdf::AnyBsdf::Matrix(f) => {
            let vis = bsdf::Wavelength::Visible;
            let blocks: Vec<String> = f.components.iter().filter(|c| c.wavelength == vis).map(|c| c.direction.as_str().to_string()).collect();
            let (c, from) = match (f.component(tf, vis), f.component(tb, vis)) {
                (Some(c), _) => (c.clone(), "Transmission Front".to_string()),
                (None, Some(c)) => {
                    let rev = bsdf::Component { direction: tf, wavelength: vis, matrix: analysis::reverse(&c.matrix) };
                    (rev, "Transmission Front made from Transmission Back by reciprocity (as Radiance)".to_string())
                }
                (None, None) => anyhow::bail!("{}: no Visible transmission block", file.display()),
            };
            let r = analysis::analyse(&c, &analysis::Options::default());
            Ok(CfsSummary { file: file_s, kind: "matrix".into(), basis: format!("{} x {}", r.column_basis, r.row_basis), size: format!("{} x {}", r.ninc, r.nout), room_block: from, min_transmittance: r.min_hemispherical, max_transmittance: r.max_hemispherical, blocks, notes })
        }
    }
}

fn print_text(o: &Out) {
    println!("Model: {} ('{}')", o.model, o.name);
    println!("Units: {}", o.units.unwrap_or("not given"));
    if let Some((lo, hi)) = o.bounds {
        println!("Bounds: {} .. {}", v3(lo), v3(hi));
    }
    for w in &o.windows {
        println!();
        println!("Window '{}' ({}, {}): {} polygon(s), area {:.4}", w.name, w.kind, w.origin, w.polygons, w.area);
        println!("  room normal {}: {}", v3(w.room_normal), w.orientation);
        println!("  up {}", w.up);
        if let Some(c) = &w.cfs {
            println!("  CFS {} ({}): {}, {}", c.file, c.kind, c.basis, c.size);
            println!("  {}: hemispherical transmittance min {:.4} max {:.4}", c.room_block, c.min_transmittance, c.max_transmittance);
            println!("  blocks: {}", c.blocks.join(", "));
            for n in &c.notes {
                println!("  note: {n}");
            }
        }
    }
    for g in &o.grids {
        println!();
        println!("Grid '{}' ({}): {} sensors in {} .. {}", g.name, g.origin, g.sensors, v3(g.bounds.0), v3(g.bounds.1));
    }
    for v in &o.views {
        println!("View '{}' ({}): {}", v.name, v.file, v.args.join(" "));
    }
    let s = &o.site;
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| v.to_string());
    println!();
    println!("Site: latitude {} longitude {} timezone {} elevation {} rotation {}", opt(s.latitude), opt(s.longitude), opt(s.timezone), opt(s.elevation), s.rotation);
    println!("{} warning(s)", o.warnings.len());
}

fn v3(v: [f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2])
}
