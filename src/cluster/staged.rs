//! A unit of a study as stages of the plan. For each (model, weather) — a **group** — the
//! shared stages: `skies` (gendaymtx's skies, the suns, the octrees), `sensors` (the sensor
//! runs: V of every CFS window and the plain glazing's coefficients, a job array of sensor
//! blocks) and one `window` stage per CFS window (its D, its shadowing, three-phase's V and
//! D); per variant a `truth` stage (a job array: one chunk per check hour, its ray-traced
//! truth, the costliest part of a full year) and one `unit` stage (its T, the time step of
//! every grid and method, the check hours against that truth, annual.json,
//! `<method>/<grid>.csv`, the report). Every variant of a
//! group shares the group's stages. The stages call `annual`'s stage functions, the same
//! ones the one-process `cfsrad annual` calls in sequence, with the matrices between them as
//! files (`matfile`: Radiance binary matrices, exact).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::matfile::{read_f32, read_f64, write_f32, write_f64};
use super::plan::Plan;
use super::study::UnitWork;
use crate::annual::dc::Mat;
use crate::annual::pipeline::{self, Shared};
use crate::annual::sky::Sun;
use crate::annual::checks;
use crate::annual::stages::{self, Octrees, SensorRuns, Skies, WindowDc, WindowKlems};
use crate::annual::truth::TruthHour;
use crate::annual::{Options, Session};
use crate::basis::Basis;

/// One stage of a unit's method. `group`: the (model, weather) whose shared matrices it
/// reads or writes; `unit`: what it loads (for the shared stages the group's first
/// variant, whose CFS bases V and D are made in).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StageWork {
    /// The shared matrices' folder, relative to the plan's.
    pub dir: PathBuf,
    pub group: UnitWork,
    /// The unit stage's own unit (None: a shared stage).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<UnitWork>,
    /// The window stage's CFS window (index among the model's CFS windows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<usize>,
}

/// The files of a group's stages, relative to the plan's folder.
pub struct Files {
    pub dir: PathBuf,
    pub windows: Vec<String>,
    pub chunks: u32,
}

impl Files {
    pub fn skies(&self) -> Vec<PathBuf> {
        ["skies/s.mtx", "skies/d.mtx", "skies/suns.mtx", "skies/work/dc.oct", "skies/work/closed.oct"].iter().map(|f| self.dir.join(f)).collect()
    }
    /// The sensor run's matrices of chunk `c` ("{chunk}" for the plan's pattern).
    pub fn sensors(&self, c: &str) -> Vec<PathBuf> {
        let mut names: Vec<String> = ["c", "c_v", "c_dir", "c_ind", "plain_sun"].iter().map(|s| s.to_string()).collect();
        for k in 0..self.windows.len() {
            names.extend([format!("v{k}"), format!("v_dir{k}"), format!("v_dir_k{k}")]);
        }
        names.iter().map(|n| self.dir.join("sensors").join(c).join(format!("{n}.mtx"))).collect()
    }
    pub fn window(&self, k: usize) -> Vec<PathBuf> {
        let d = self.dir.join(format!("window-{}", self.windows[k]));
        ["d.mtx", "visible.mtx", "v_klems.mtx", "d_klems.mtx"].iter().map(|f| d.join(f)).collect()
    }
    /// Everything a unit stage reads from its group.
    pub fn all(&self) -> Vec<PathBuf> {
        let mut v = self.skies();
        for c in 0..self.chunks {
            v.extend(self.sensors(&c.to_string()));
        }
        for k in 0..self.windows.len() {
            v.extend(self.window(k));
        }
        v
    }
}

/// `cfsrad annual`'s options for a unit (its output folder `out`).
pub fn options(u: &UnitWork, out: PathBuf) -> Options {
    // A model's variant names its window; the LESO office's replaces its one CFS.
    let (xml, variants) = match (&u.xml, &u.window) {
        (Some(x), Some(w)) => (None, vec![(w.clone(), vec![x.clone()])]),
        (x, _) => (x.clone(), vec![]),
    };
    Options { weather: u.weather.clone(), model: u.model.clone(), xml, variants, quick: u.quick, out, bench: false, settings: Some(u.settings.clone()) }
}

fn octrees(plan: &Plan, dir: &Path) -> Octrees {
    let w = plan.path(&dir.join("skies/work"));
    Octrees { dc: w.join("dc.oct"), closed: w.join("closed.oct") }
}

fn session<T>(plan: &Plan, s: &StageWork, work: &str, f: impl FnOnce(&Session, &Path) -> anyhow::Result<T>) -> anyhow::Result<T> {
    let dir = plan.path(&s.dir);
    crate::annual::session(&options(&s.group, dir.clone()), &dir.join(work), |x| f(x, &dir))
}

/// `skies`: the skies and suns, the octrees.
pub fn run_skies(plan: &Plan, s: &StageWork) -> anyhow::Result<()> {
    session(plan, s, "skies/work", |x, dir| {
        let sk = stages::skies(&x.ctx, &x.w)?;
        stages::octrees(&x.ctx)?;
        save_skies(&dir.join("skies"), &sk)
    })
}

/// `sensors`, chunk `c`: the sensor runs of block `c`.
pub fn run_sensors(plan: &Plan, s: &StageWork, c: u32) -> anyhow::Result<()> {
    session(plan, s, &format!("sensors/work{c}"), |x, dir| {
        let blocks = stages::sensor_blocks(x.ctx.sensors.len(), x.ctx.st.sensor_block);
        let block = blocks.get(c as usize).cloned().with_context(|| format!("sensor block {c} of {}: the model's sensors changed since the plan was written", blocks.len()))?;
        let skies = load_skies(&dir.join("skies"))?;
        let bases = pipeline::bases_of(&x.loaded.cfs);
        let rows: Vec<&Basis> = bases.iter().map(|b| b.0.as_ref()).collect();
        let runs = stages::sensor_runs(&x.ctx, &octrees(plan, &s.dir), &rows, &skies, block)?;
        save_runs(&dir.join("sensors").join(c.to_string()), &runs)
    })
}

/// `window`: one CFS window's D, shadowing and three-phase matrices.
pub fn run_window(plan: &Plan, s: &StageWork) -> anyhow::Result<()> {
    let k = s.window.context("a window stage without its window")?;
    session(plan, s, &format!("window{k}-work"), |x, dir| {
        let skies = load_skies(&dir.join("skies"))?;
        let bases = pipeline::bases_of(&x.loaded.cfs);
        let b = bases.get(k).with_context(|| format!("the model has no CFS window {k}"))?;
        let wdc = stages::window_dc(&x.ctx, &octrees(plan, &s.dir), k, &b.1, &skies)?;
        let wk = stages::window_klems(&x.ctx, k)?;
        let d = dir.join(format!("window-{}", wdc.name));
        write_f32(&d.join("d.mtx"), &wdc.d)?;
        write_f64(&d.join("visible.mtx"), 1, wdc.visible.len(), &wdc.visible)?;
        write_f32(&d.join("v_klems.mtx"), &wk.v)?;
        write_f32(&d.join("d_klems.mtx"), &wk.d)
    })
}

/// `unit`: the variant's T, its year of every method, check hours and outputs, from the
/// group's matrices; what `cfsrad annual` writes, into the unit's folder.
pub fn run_unit(plan: &Plan, s: &StageWork, chunks: u32) -> anyhow::Result<serde_json::Value> {
    let u = s.unit.as_ref().context("a unit stage without its unit")?;
    let out = crate::annual::out_dir(&plan.path(&u.out))?;
    let opts = options(u, out.clone());
    let dir = plan.path(&s.dir);
    crate::annual::session(&opts, &out.join("work"), |x| {
        let bases = group_bases(x, &s.group, u)?;
        let skies = load_skies(&dir.join("skies"))?;
        let parts = (0..chunks).map(|c| load_runs(&dir.join("sensors").join(c.to_string()), bases.len())).collect::<anyhow::Result<Vec<_>>>()?;
        let runs = SensorRuns::stitch(parts);
        if runs.c.rows != x.ctx.sensors.len() {
            anyhow::bail!("{}: {} sensors in the group's sensor runs, the model has {}", dir.display(), runs.c.rows, x.ctx.sensors.len());
        }
        let (mut dc, mut klems) = (Vec::new(), Vec::new());
        for w in x.ctx.cfs_windows() {
            let d = dir.join(format!("window-{}", w.name));
            let frame = w.frame().with_context(|| format!("window '{}': no BSDF frame", w.name))?;
            dc.push(WindowDc { name: w.name.clone(), frame, d: read_f32(&d.join("d.mtx"))?, visible: read_f64(&d.join("visible.mtx"))?.2 });
            // Three-phase's files (dctimestep's inputs, the Klems XML) in the unit's own folder.
            let own = x.ctx.work.join(format!("three-phase-{}", w.name));
            std::fs::create_dir_all(&own).with_context(|| format!("creating {}", own.display()))?;
            klems.push(WindowKlems { v: read_f32(&d.join("v_klems.mtx"))?, d: read_f32(&d.join("d_klems.mtx"))?, dir: own });
        }
        let truth = match checks_asked(u) {
            0 => None,
            _ => Some(load_truth(&dir, u, checks::hours(&x.ctx, &x.w).len(), x.ctx.cfs_windows().len())?),
        };
        crate::annual::finish(x, Shared::of(skies, runs, bases, dc, klems), truth, &opts, &out)
    })
}

/// How many check hours a unit asks for (its truth stage's chunks; 0: no truth stage).
pub fn checks_asked(u: &UnitWork) -> u32 {
    (u.settings.sunny_checks + u.settings.overcast_checks) as u32
}

/// The truth stage's file of check hour `c` ("{chunk}" for the plan's pattern), relative to
/// the group's folder: one row for the whole model, one per CFS window alone, a column per
/// sensor.
pub fn truth_file(u: &UnitWork, c: &str) -> PathBuf {
    let key = u.out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    PathBuf::from("truth").join(key).join(format!("{c}.mtx"))
}

/// `truth`, chunk `c`: the c-th check hour's ray-traced truth through the unit's CFS files
/// (an empty matrix when the weather gives fewer check hours than asked).
pub fn run_truth(plan: &Plan, s: &StageWork, c: u32) -> anyhow::Result<()> {
    let u = s.unit.as_ref().context("a truth stage without its unit")?;
    let dir = plan.path(&s.dir);
    let file = dir.join(truth_file(u, &c.to_string()));
    let work = dir.join(truth_file(u, &format!("work{c}"))).with_extension("");
    crate::annual::session(&options(u, dir.clone()), &work, |x| {
        let hours = checks::hours(&x.ctx, &x.w);
        let Some(&h) = hours.get(c as usize) else { return write_f64(&file, 0, 0, &[]) };
        let t = checks::traced(&x.ctx, &x.w, &[h])?.remove(0);
        let v: Vec<f64> = t.total.iter().chain(t.windows.iter().flatten()).copied().collect();
        write_f64(&file, 1 + t.windows.len(), t.total.len(), &v)
    })
}

/// The unit's check hours' truth from its truth stage's files, in the hours' order.
fn load_truth(dir: &Path, u: &UnitWork, hours: usize, windows: usize) -> anyhow::Result<Vec<TruthHour>> {
    (0..hours).map(|c| {
        let p = dir.join(truth_file(u, &c.to_string()));
        let (rows, cols, v) = read_f64(&p)?;
        if rows != 1 + windows {
            anyhow::bail!("{}: {rows} rows, expected {} (the model and each of its {windows} CFS windows alone)", p.display(), 1 + windows);
        }
        let row = |r: usize| v[r * cols..(r + 1) * cols].to_vec();
        Ok(TruthHour { total: row(0), windows: (1..rows).map(row).collect() })
    }).collect()
}

/// The bases V and D were made in: per CFS window, the CFS file the group's stages loaded
/// (its variant's for its window, the model's own for the others).
fn group_bases(x: &Session, g: &UnitWork, u: &UnitWork) -> anyhow::Result<Vec<(Arc<Basis>, Arc<Basis>)>> {
    let mut b = pipeline::bases_of(&x.loaded.cfs);
    if g.xml == u.xml && g.window == u.window {
        return Ok(b);
    }
    let own = match &g.model {
        Some(m) => Some(crate::model::Model::load(m)?),
        None => None,
    };
    for (k, w) in x.ctx.cfs_windows().into_iter().enumerate() {
        let file = match (&own, &g.window) {
            (None, _) => g.xml.clone(),
            (Some(_), Some(gw)) if gw == &w.name => g.xml.clone(),
            (Some(m), _) => m.window(&w.name).and_then(|x| x.bsdf.clone()),
        };
        let c = match file {
            Some(f) if f == x.loaded.cfs[k].xml => continue,
            Some(f) => crate::annual::cfs::load(&f)?,
            None if own.is_none() && u.xml.is_none() => continue,
            None => crate::annual::cfs::demo_sample(&x.ctx.work)?,
        };
        b[k] = pipeline::bases_of(std::slice::from_ref(&c)).remove(0);
    }
    Ok(b)
}

fn save_skies(d: &Path, s: &Skies) -> anyhow::Result<()> {
    write_f32(&d.join("s.mtx"), &s.s)?;
    write_f32(&d.join("d.mtx"), &s.d)?;
    // Hour × (up, direction x y z, radiance, solid angle).
    let v: Vec<f64> = s.suns.iter().flat_map(|x| match x {
        Some(x) => [1.0, x.dir[0], x.dir[1], x.dir[2], x.radiance, x.solid_angle],
        None => [0.0; 6],
    }).collect();
    write_f64(&d.join("suns.mtx"), s.suns.len(), 6, &v)
}

fn load_skies(d: &Path) -> anyhow::Result<Skies> {
    let (rows, cols, v) = read_f64(&d.join("suns.mtx"))?;
    if cols != 6 {
        anyhow::bail!("{}: 6 columns were expected", d.join("suns.mtx").display());
    }
    let suns = (0..rows).map(|h| {
        let r = &v[h * 6..h * 6 + 6];
        (r[0] != 0.0).then(|| Sun { dir: [r[1], r[2], r[3]], radiance: r[4], solid_angle: r[5] })
    }).collect();
    Ok(Skies { s: read_f32(&d.join("s.mtx"))?, d: read_f32(&d.join("d.mtx"))?, suns })
}

fn save_runs(d: &Path, r: &SensorRuns) -> anyhow::Result<()> {
    for (n, m) in [("c", &r.c), ("c_v", &r.c_v), ("c_dir", &r.c_dir), ("c_ind", &r.c_ind), ("plain_sun", &r.plain_sun)] {
        write_f32(&d.join(format!("{n}.mtx")), m)?;
    }
    for k in 0..r.v.len() {
        write_f32(&d.join(format!("v{k}.mtx")), &r.v[k])?;
        write_f32(&d.join(format!("v_dir{k}.mtx")), &r.v_dir[k])?;
        write_f32(&d.join(format!("v_dir_k{k}.mtx")), &r.v_dir_k[k])?;
    }
    Ok(())
}

fn load_runs(d: &Path, windows: usize) -> anyhow::Result<SensorRuns> {
    let m = |n: &str| read_f32(&d.join(format!("{n}.mtx")));
    let per = |p: &str| (0..windows).map(|k| m(&format!("{p}{k}"))).collect::<anyhow::Result<Vec<Mat>>>();
    Ok(SensorRuns { c: m("c")?, c_v: m("c_v")?, c_dir: m("c_dir")?, c_ind: m("c_ind")?, plain_sun: m("plain_sun")?, v: per("v")?, v_dir: per("v_dir")?, v_dir_k: per("v_dir_k")? })
}
