//! The stages put together: the model and its CFS data loaded, the year of every method
//! (each CFS window's contribution, the plain glazing's, their sum per grid), the variants.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};

use super::cfs::{self, Cfs};
use super::stages::{self, Ctx, KlemsTerms, Operands, SensorRuns, Skies, Term, VariantT, WindowDc, WindowKlems};
use super::{Clock, Options, add};
use crate::basis::Basis;
use crate::engine::Engine;
use crate::model::Model;

/// The model with its room side found, and the CFS data of each CFS window (model order).
pub struct Loaded {
    pub model: Model,
    pub cfs: Vec<Cfs>,
    /// More CFS files for a window (its index among the CFS windows), run as variants.
    pub extra: Vec<(usize, Cfs)>,
    pub check: crate::model::check::Report,
}

/// Reads the model (or writes the LESO office with its CFS into `work`), checks it, reads
/// every CFS file.
pub fn load(opts: &Options, engine: &Engine, work: &Path) -> anyhow::Result<Loaded> {
    let (mut model, demo) = match &opts.model {
        Some(m) => (Model::load(m)?, None),
        None => {
            let c = match &opts.xml {
                Some(x) => cfs::load(x)?,
                None => cfs::demo_sample(work)?,
            };
            (crate::model::leso::write(&work.join("model"), &c.xml)?, Some(c))
        }
    };
    let check = crate::model::check::run(&mut model, engine, work)?;
    let names: Vec<String> = model.cfs_windows().map(|w| w.name.clone()).collect();
    for (name, files) in &opts.variants {
        if !names.contains(name) {
            bail!("--variant {name}=...: the model has no CFS window '{name}' (its CFS windows: {})", names.join(", "));
        }
        if files.is_empty() {
            bail!("--variant {name}=: give one or more CFS files");
        }
    }
    let files_of = |name: &str| opts.variants.iter().find(|(n, _)| n == name).map(|(_, f)| f.clone());
    let mut list = Vec::new();
    let mut extra = Vec::new();
    for (k, w) in model.cfs_windows().enumerate() {
        let given = files_of(&w.name);
        let first = given.as_ref().map(|f| f[0].clone()).or_else(|| w.bsdf.clone()).context("a CFS window without a BSDF file")?;
        let c = match (&demo, &given) {
            (Some(d), None) => Cfs { xml: first, file: d.file.clone(), synthetic: d.synthetic, description: d.description.clone() },
            _ => cfs::load(&first)?,
        };
        list.push(c);
        for f in given.iter().flat_map(|g| g.iter().skip(1)) {
            extra.push((k, cfs::load(f)?));
        }
    }
    if list.is_empty() {
        bail!("{}: the model has no CFS window (a [[window]] with bsdf = \"...\"); cfsrad annual compares CFS methods", model.path.display());
    }
    // The variants' files replace the model's own in the truth scene.
    for (w, c) in model.windows.iter_mut().filter(|w| w.is_cfs()).zip(&list) {
        w.bsdf = Some(c.xml.clone());
    }
    Ok(Loaded { model, cfs: list, extra, check })
}

/// Wall and CPU seconds.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Cost {
    pub wall_s: f64,
    pub cpu_s: f64,
}

impl Cost {
    fn of(c: &Clock) -> Cost {
        let (wall_s, cpu_s) = c.read();
        Cost { wall_s, cpu_s }
    }
    pub fn plus(self, o: Cost) -> Cost {
        Cost { wall_s: self.wall_s + o.wall_s, cpu_s: self.cpu_s + o.cpu_s }
    }
}

/// Everything shared by the CFS windows and their variants, with what it cost.
pub struct Shared {
    pub skies: Skies,
    pub runs: SensorRuns,
    pub plain: Operands,
    pub bases: Vec<(Arc<Basis>, Arc<Basis>)>,
    pub dc: Vec<WindowDc>,
    pub klems: Vec<WindowKlems>,
    pub cost: Cost,
    /// Per window: cfsrad's D and shadowing, three-phase's rfluxmtx.
    pub dc_cost: Vec<Cost>,
    pub klems_cost: Vec<Cost>,
}

/// Stages 1–4: skies and suns, octrees, sensor runs, each window's D, V (Klems) and shadowing.
pub fn shared(ctx: &Ctx, w: &super::weather::Weather, cfs: &[Cfs]) -> anyhow::Result<Shared> {
    let c = Clock::start();
    let oct = stages::octrees(ctx)?;
    let bases = bases_of(cfs);
    let rows: Vec<&Basis> = bases.iter().map(|b| b.0.as_ref()).collect();
    let blocks = stages::sensor_blocks(ctx.sensors.len(), ctx.st.sensor_block);
    // The skies (two gendaymtx runs) beside the sensor runs that need no sun.
    let (skies, views) = std::thread::scope(|sc| {
        let skies = sc.spawn(|| stages::skies(ctx, w));
        let views: anyhow::Result<Vec<_>> = blocks.iter().map(|b| stages::sensor_views(ctx, &oct, &rows, b.clone())).collect();
        (skies.join().unwrap_or_else(|p| std::panic::resume_unwind(p)), views)
    });
    let (skies, mut views) = (skies?, views?);
    for (v, b) in views.iter_mut().zip(&blocks) {
        v.plain_sun = stages::plain_sun(ctx, &oct, &skies, b.clone())?;
    }
    let runs = stages::SensorRuns::stitch(views);
    let cost = Cost::of(&c);
    let (mut dc, mut klems, mut dc_cost, mut klems_cost) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, b) in bases.iter().enumerate() {
        let c = Clock::start();
        dc.push(stages::window_dc(ctx, &oct, k, &b.1, &skies)?);
        dc_cost.push(Cost::of(&c));
        let c = Clock::start();
        klems.push(stages::window_klems(ctx, k)?);
        klems_cost.push(Cost::of(&c));
    }
    let mut sh = Shared::of(skies, runs, bases, dc, klems);
    (sh.cost, sh.dc_cost, sh.klems_cost) = (cost, dc_cost, klems_cost);
    Ok(sh)
}

/// Each CFS window's bases (outgoing, incident): V and D are made in them.
pub fn bases_of(cfs: &[Cfs]) -> Vec<(Arc<Basis>, Arc<Basis>)> {
    cfs.iter().map(|c| (c.matrix().rows.clone(), c.matrix().cols.clone())).collect()
}

impl Shared {
    /// The shared matrices put together (costs zero: a plan's stamps have them).
    pub fn of(skies: Skies, runs: SensorRuns, bases: Vec<(Arc<Basis>, Arc<Basis>)>, dc: Vec<WindowDc>, klems: Vec<WindowKlems>) -> Shared {
        let plain = stages::plain_operands(&runs, &skies);
        let n = dc.len();
        Shared { skies, runs, plain, bases, dc, klems, cost: Cost::default(), dc_cost: vec![Cost::default(); n], klems_cost: vec![Cost::default(); n] }
    }
}

/// One variant of one window through every method, and what it cost (cfsrad's part, the
/// Klems part).
pub struct WindowParts {
    pub ops: Operands,
    pub t: VariantT,
    pub klems: KlemsTerms,
    pub cost: [Cost; 2],
}

/// Stage 5 for window `k` with CFS data `c`.
pub fn window_parts(sh: &Shared, k: usize, c: &Cfs, tag: &str) -> anyhow::Result<WindowParts> {
    let clock = Clock::start();
    let (b0, b1) = (&sh.bases[k].0, &sh.bases[k].1);
    let (ours, ours_dir, t) = stages::variant_ours(k, &sh.dc[k], &sh.runs, &sh.skies, c, (b0, b1));
    let c0 = Cost::of(&clock);
    let clock = Clock::start();
    let mut kt = stages::variant_klems(k, &sh.dc[k], &sh.klems[k], &sh.runs, &sh.skies, c, &t.t, tag)?;
    let c1 = Cost::of(&clock);
    let take = |v: &mut Vec<Term>| std::mem::take(v);
    let ops = Operands {
        total: [ours, take(&mut kt.three), take(&mut kt.five)],
        direct: [ours_dir, take(&mut kt.three_dir), take(&mut kt.five_dir)],
    };
    Ok(WindowParts { ops, t, klems: kt, cost: [c0, c1] })
}

/// One method's year: sensor × hour lux of every sensor (grids one after another), its
/// direct part (ASE), each CFS window's contribution and the plain glazing's.
pub struct MethodYear {
    pub lux: Vec<f32>,
    pub direct: Vec<f32>,
    pub windows: Vec<Vec<f32>>,
    pub plain: Vec<f32>,
    pub cost: Cost,
}

/// Stage 6 for method `m`: the time step grid by grid, rows stitched in grid order.
pub fn method_year(ctx: &Ctx, m: usize, plain: &Operands, wins: &[&Operands], hours: usize) -> anyhow::Result<MethodYear> {
    let c = Clock::start();
    let mut y = MethodYear { lux: Vec::new(), direct: Vec::new(), windows: vec![Vec::new(); wins.len()], plain: Vec::new(), cost: Cost::default() };
    for (_, rows) in &ctx.grids {
        let (g, d) = grid_step(ctx, m, plain, wins, rows, hours)?;
        y.plain.extend_from_slice(&g[0].v);
        let mut total = g[0].clone();
        for (k, gw) in g[1..].iter().enumerate() {
            y.windows[k].extend_from_slice(&gw.v);
            total = add(&total, gw);
        }
        y.lux.extend_from_slice(&total.v);
        y.direct.extend_from_slice(&d.v);
    }
    y.cost = Cost::of(&c);
    Ok(y)
}

/// One grid's time step for method `m`: [plain, window 0, window 1, ...] and the direct part.
fn grid_step(ctx: &Ctx, m: usize, plain: &Operands, wins: &[&Operands], rows: &Range<usize>, hours: usize) -> anyhow::Result<(Vec<super::Mat>, super::Mat)> {
    let mut parts = vec![stages::timestep(ctx, &plain.total[m], rows, hours)?];
    let mut direct = stages::timestep(ctx, &plain.direct[m], rows, hours)?;
    for w in wins {
        parts.push(stages::timestep(ctx, &w.total[m], rows, hours)?);
        direct = add(&direct, &stages::timestep(ctx, &w.direct[m], rows, hours)?);
    }
    Ok((parts, direct))
}

/// A file name for a variant: the window and the CFS file's stem.
pub fn variant_tag(window: &str, xml: &Path) -> String {
    let stem = xml.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let clean: String = stem.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' { c } else { '_' }).collect();
    format!("{window}-{clean}")
}

/// The CFS files in use, for the truth scene.
pub fn bsdf_of(model: &Model) -> impl Fn(&crate::model::Window) -> Option<PathBuf> + '_ {
    move |w| model.window(&w.name).and_then(|x| x.bsdf.clone())
}
