//! The stages of one (model, weather) group written into a plan: `skies-G`, `sensors-G`
//! (a job array of sensor blocks), `window-G-W` per CFS window, `unit-…` per variant; with
//! their files (`staged::Files`), dependencies and estimated costs.

use std::path::PathBuf;

use super::plan::{Cost, Plan, Work};
use super::staged::{Files, StageWork};
use super::study::{UnitRef, UnitWork};
use crate::annual::{METHODS, Settings};

/// What the plan needs of a group: its name, the model's grids, CFS windows, sensor count,
/// and the weather's hours.
pub struct Group {
    pub name: String,
    pub grids: Vec<String>,
    pub windows: Vec<String>,
    pub sensors: usize,
    pub hours: usize,
}

/// Estimated CPU seconds of each stage from its size, fitted to the stamps of a small
/// study (one day, 55 sensors in blocks of 20, `-ad 1024 -ab 3`: skies 0.2 s, a block
/// 0.6–0.9 s, the window 2.0 s, the unit 0.2 s; docs/cluster.md): rcontrib's time grows
/// with sensors × -ad × -ab, D with rays × patches, the time step with sensors × hours, the
/// check hours' truth per hour (docs/annual.md: about 20 s a quick hour).
pub struct Estimate;

impl Estimate {
    pub fn skies(hours: usize) -> f64 {
        0.2 + 0.01 * hours as f64
    }
    pub fn sensors(st: &Settings, sensors: usize) -> f64 {
        0.2 + 0.005 * sensors as f64 * st.ad as f64 / 1024.0 * (st.ab + st.v_ab) as f64
    }
    pub fn window(st: &Settings, sensors: usize) -> f64 {
        let patches = crate::annual::sky::reinhart_patches(st.mf) as f64;
        0.2 + 4e-5 * st.d_rays as f64 * patches + 0.003 * sensors as f64 * st.ad as f64 / 1024.0 * st.v_ab as f64
    }
    pub fn unit(sensors: usize, hours: usize, windows: usize) -> f64 {
        0.2 + 2e-6 * (sensors * hours * (windows + 1) * METHODS.len()) as f64
    }
    /// One check hour's truth.
    pub fn truth(quick: bool) -> f64 {
        if quick { 20.0 } else { 200.0 }
    }
}

fn cost(cpu_s: f64, mem_mb: u64) -> Cost {
    Cost { cpu_s, mem_mb, threads: 1 }
}

/// Adds the group's shared stages and its units' stages (`works`, named as `refs`).
pub fn push(plan: &mut Plan, g: &Group, works: &[UnitWork], refs: &[UnitRef]) -> anyhow::Result<()> {
    let first = &works[0];
    let st = &first.settings;
    let blocks = crate::annual::stages::sensor_blocks(g.sensors, st.sensor_block);
    let files = Files { dir: PathBuf::from("groups").join(&g.name), windows: g.windows.clone(), chunks: blocks.len() as u32 };
    let shared = |window: Option<usize>| StageWork { dir: files.dir.clone(), group: first.clone(), unit: None, window };
    let inputs = |u: &UnitWork| -> Vec<PathBuf> { [u.model.clone(), Some(u.weather.clone()), u.xml.clone()].into_iter().flatten().filter(|p| p.is_file()).collect() };
    let skies = format!("skies-{}", g.name);
    plan.push(&skies, Work::AnnualSkies(shared(None)), inputs(first), files.skies(), vec![], cost(Estimate::skies(g.hours), 200));
    let sensors = format!("sensors-{}", g.name);
    let mem = 200 + (st.sensor_block.min(g.sensors) * 2000 * 4 / 1_000_000) as u64;
    let mut after_skies = files.skies();
    after_skies.extend(inputs(first));
    plan.push(&sensors, Work::AnnualSensors(shared(None)), after_skies.clone(), files.sensors("{chunk}"), vec![skies.clone()], cost(Estimate::sensors(st, st.sensor_block.min(g.sensors)), mem));
    plan.stages.last_mut().expect("pushed").chunks = files.chunks;
    let mut shared_stages = vec![sensors];
    for (k, w) in g.windows.iter().enumerate() {
        let name = format!("window-{}-{w}", g.name);
        plan.push(&name, Work::AnnualWindow(shared(Some(k))), after_skies.clone(), files.window(k), vec![skies.clone()], cost(Estimate::window(st, g.sensors), 300));
        shared_stages.push(name);
    }
    for (u, r) in works.iter().zip(refs) {
        let mut outputs = vec![u.out.join("annual.json")];
        for k in METHODS {
            outputs.extend(g.grids.iter().map(|grid| u.out.join(k).join(format!("{grid}.csv"))));
        }
        let mut ins = files.all();
        ins.extend(inputs(u));
        let work = StageWork { dir: files.dir.clone(), group: first.clone(), unit: Some(u.clone()), window: None };
        let mut after = shared_stages.clone();
        let checks = super::staged::checks_asked(u);
        if checks > 0 {
            let name = r.name.replacen("unit-", "truth-", 1);
            let truth = |c: &str| files.dir.join(super::staged::truth_file(u, c));
            plan.push(&name, Work::AnnualTruth(work.clone()), inputs(u), vec![truth("{chunk}")], vec![], cost(Estimate::truth(u.quick), 400));
            plan.stages.last_mut().expect("pushed").chunks = checks;
            ins.extend((0..checks).map(|c| truth(&c.to_string())));
            after.push(name);
        }
        let mem = 300 + (g.sensors * g.hours * 4 * 24 / 1_000_000) as u64;
        plan.push(&r.name, Work::AnnualUnit(work), ins, outputs, after, cost(Estimate::unit(g.sensors, g.hours, g.windows.len()), mem));
        plan.stages.last_mut().expect("pushed").equivalent = Some(super::study::equivalent(u, &plan.dir));
    }
    Ok(())
}
