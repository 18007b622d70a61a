//! A study as a plan of stages, run here (`exec_local`) or as Slurm jobs (`exec_slurm`),
//! resumable (`resume`). Both executors run the same command per task,
//! `cfsrad stage run DIR NAME`, so a plan gives the same files either way. docs/cluster.md.

pub mod exec_local;
pub mod exec_slurm;
pub mod group;
pub mod matfile;
pub mod plan;
pub mod resume;
pub mod staged;
pub mod study;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use crate::cputime::cpu_seconds;
use plan::{Plan, Task, Work};

/// How a plan is run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub slurm: bool,
    /// Keep finished stages (a study that ran before needs --resume or --force).
    pub resume: bool,
    pub force: bool,
    /// Tasks at once (local; default: the cores).
    pub jobs: usize,
    pub partition: Option<String>,
    /// More sbatch options, after ours (so they win).
    pub sbatch_args: Vec<String>,
    /// Seconds between queue polls (Slurm).
    pub poll_s: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { slurm: false, resume: false, force: false, jobs: cores(), partition: None, sbatch_args: vec![], poll_s: 2.0 }
    }
}

pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// What a run did, also written as `DIR/run.json`.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Outcome {
    pub executor: String,
    pub ran: usize,
    pub skipped: usize,
    pub failed: Vec<String>,
    /// Not run because a task they wait for failed.
    pub blocked: Vec<String>,
    pub wall_s: f64,
}

/// One failed task: its name and what it said.
pub struct Failure {
    pub task: String,
    pub why: String,
    pub log: PathBuf,
}

/// Runs the plan in `dir`; Err when any task failed (each with its log's last lines).
pub fn run_plan(dir: &Path, o: &RunOptions) -> anyhow::Result<Outcome> {
    let plan = Plan::read(dir)?;
    if !o.resume && !o.force && resume::any_stamp(&plan) {
        anyhow::bail!("{}: stages of this plan ran before: --resume keeps the finished ones, --force reruns everything", plan.dir.display());
    }
    let d = resume::decide(&plan, o.force)?;
    std::fs::create_dir_all(plan.logs_dir())?;
    let t0 = Instant::now();
    let (failures, blocked) = if o.slurm { exec_slurm::run(&plan, &d.run, o)? } else { exec_local::run(&plan, &d.run, o)? };
    let out = Outcome {
        executor: if o.slurm { "slurm" } else { "local" }.into(),
        ran: d.run.len() - failures.len() - blocked.len(),
        skipped: d.skipped.len(),
        failed: failures.iter().map(|f| f.task.clone()).collect(),
        blocked: blocked.clone(),
        wall_s: t0.elapsed().as_secs_f64(),
    };
    crate::fsutil::write_bytes_atomic(&plan.dir.join("run.json"), serde_json::to_string_pretty(&out)?.as_bytes())?;
    eprintln!("study: {} tasks ran, {} skipped (finished before), {} failed, {} not run ({:.1} s, {})", out.ran, out.skipped, out.failed.len(), blocked.len(), out.wall_s, out.executor);
    if failures.is_empty() {
        return Ok(out);
    }
    let mut msg = format!("{} of the study's tasks failed:", failures.len());
    for f in &failures {
        msg += &format!("\n  {}: {}\n    log {}:", f.task, f.why, f.log.display());
        for l in log_tail(&f.log, 8) {
            msg += &format!("\n    | {l}");
        }
    }
    if !blocked.is_empty() {
        msg += &format!("\n  not run (they wait for a failed task): {}", blocked.join(", "));
    }
    anyhow::bail!(msg)
}

/// The last `n` lines of a log (progress-bar redraws and blanks left out).
pub fn log_tail(p: &Path, n: usize) -> Vec<String> {
    let t = std::fs::read(p).map(|b| String::from_utf8_lossy(&b).into_owned()).unwrap_or_default();
    let lines: Vec<String> = t.split(['\n', '\r']).map(str::trim_end).filter(|l| !l.trim().is_empty()).map(String::from).collect();
    lines[lines.len().saturating_sub(n)..].to_vec()
}

/// `cfsrad stage run DIR NAME [--chunk K]`: one task's work, then its stamp.
pub fn run_stage(dir: &Path, name: &str, chunk: Option<u32>) -> anyhow::Result<()> {
    let plan = Plan::read(dir)?;
    let i = plan.stages.iter().position(|s| s.name == name).ok_or_else(|| anyhow::anyhow!("{}: no stage named {name:?}", plan.dir.join(plan::PLAN_FILE).display()))?;
    let s = &plan.stages[i];
    let chunk = match chunk.or_else(|| std::env::var("SLURM_ARRAY_TASK_ID").ok().and_then(|v| v.parse().ok())) {
        Some(c) if c < s.chunks => c,
        Some(c) => anyhow::bail!("stage {name}: chunk {c} of {}", s.chunks),
        None if s.chunks == 1 => 0,
        None => anyhow::bail!("stage {name} has {} chunks: --chunk K is needed", s.chunks),
    };
    let t = Task { stage: i, chunk };
    let fp = resume::fingerprint(&plan, t).with_context(|| format!("stage {name}: an input is missing"))?;
    resume::clear(&plan, t);
    let (w0, c0) = (Instant::now(), cpu_seconds());
    match &s.work {
        Work::Annual(u) => study::run_unit(&plan, u)?,
        Work::AnnualSkies(w) => staged::run_skies(&plan, w)?,
        Work::AnnualSensors(w) => staged::run_sensors(&plan, w, chunk)?,
        Work::AnnualWindow(w) => staged::run_window(&plan, w)?,
        Work::AnnualTruth(w) => staged::run_truth(&plan, w, chunk)?,
        Work::AnnualUnit(w) => {
            let chunks = plan.stages.iter().find(|x| matches!(&x.work, Work::AnnualSensors(g) if g.dir == w.dir)).map_or(1, |x| x.chunks);
            crate::annual::output::print_metrics(&staged::run_unit(&plan, w, chunks)?);
        }
        Work::Summary(sw) => study::run_summary(&plan, sw)?,
        Work::Command { program } => run_command(&plan, program, chunk)?,
    }
    for o in s.outputs_of(&plan, chunk) {
        if !o.exists() {
            anyhow::bail!("stage {name}: finished without writing {}", o.display());
        }
    }
    resume::write_stamp(&plan, t, fp, w0.elapsed().as_secs_f64(), cpu_seconds() - c0)
}

fn run_command(plan: &Plan, program: &[String], chunk: u32) -> anyhow::Result<()> {
    let Some((p, args)) = program.split_first() else { anyhow::bail!("a command stage needs a program") };
    let st = std::process::Command::new(p).args(args).current_dir(&plan.dir).env("CFSRAD_CHUNK", chunk.to_string()).status().with_context(|| format!("cannot run {p}"))?;
    if !st.success() {
        anyhow::bail!("{p} failed ({st})");
    }
    Ok(())
}
