//! `cfsrad plan run|show DIR`: a study's plan (cfsrad::cluster, docs/cluster.md) run here or on Slurm.

use std::path::PathBuf;

use crate::cluster::{self, plan::Plan, resume};

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Executor {
    /// Here, tasks in parallel on the cores.
    Local,
    /// Each stage a Slurm job (sbatch), outputs in the plan's folder (a shared file system).
    Slurm,
}

/// How to run a plan (also `cfsrad annual --plan DIR --executor ...`).
#[derive(clap::Args, Debug, Clone)]
pub struct RunFlags {
    /// Where the stages run.
    #[arg(long, value_enum)]
    pub executor: Option<Executor>,
    /// Keep the stages that finished before (their outputs there, their inputs unchanged).
    #[arg(long)]
    pub resume: bool,
    /// Rerun every stage.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Local: tasks at once (default: the cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Slurm: the partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm: one more sbatch option (e.g. --sbatch-arg=--account=proj); repeatable.
    #[arg(long = "sbatch-arg", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// Slurm: seconds between queue polls.
    #[arg(long, default_value_t = 2.0)]
    pub poll: f64,
}

impl RunFlags {
    pub fn options(&self) -> cluster::RunOptions {
        let d = cluster::RunOptions::default();
        cluster::RunOptions {
            slurm: self.executor == Some(Executor::Slurm),
            resume: self.resume,
            force: self.force,
            jobs: self.jobs.unwrap_or(d.jobs),
            partition: self.partition.clone(),
            sbatch_args: self.sbatch_args.clone(),
            poll_s: self.poll,
        }
    }
}

pub type Args = super::Group<What>;

#[derive(clap::Subcommand, Debug)]
pub enum What {
    /// Run the plan in DIR (default executor: local).
    Run {
        dir: PathBuf,
        #[command(flatten)]
        flags: RunFlags,
    },
    /// Each task: finished or not, and what it cost (from its stamp).
    Show {
        dir: PathBuf,
        /// As JSON.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    match a.what {
        What::Run { dir, flags } => {
            cluster::run_plan(&dir, &flags.options())?;
            Ok(0)
        }
        What::Show { dir, json } => show(&dir, json),
    }
}

fn show(dir: &std::path::Path, json: bool) -> anyhow::Result<i32> {
    let plan = Plan::read(dir)?;
    let mut rows = Vec::new();
    for t in plan.tasks() {
        let s = &plan.stages[t.stage];
        let st = resume::read_stamp(&plan, t);
        let done = resume::is_done(&plan, t);
        rows.push(serde_json::json!({
            "task": s.task_name(t.chunk), "done": done, "job": st.as_ref().map(|x| x.job.clone()),
            "wall_s": st.as_ref().map(|x| x.wall_s), "cpu_s": st.as_ref().map(|x| x.cpu_s),
            "estimate_cpu_s": s.cost.cpu_s, "estimate_mem_mb": s.cost.mem_mb,
        }));
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(0);
    }
    println!("{:<40} {:>5} {:>9} {:>9} {:>12}", "task", "done", "wall s", "cpu s", "estimate s");
    for r in &rows {
        let f = |k: &str| r[k].as_f64().map_or("-".into(), |x| format!("{x:.1}"));
        println!("{:<40} {:>5} {:>9} {:>9} {:>12.0}", r["task"].as_str().unwrap_or(""), if r["done"].as_bool() == Some(true) { "yes" } else { "no" }, f("wall_s"), f("cpu_s"), r["estimate_cpu_s"].as_f64().unwrap_or(0.0));
    }
    Ok(0)
}

/// `cfsrad annual --plan DIR ...`: the study's plan written; run too when --executor is given.
#[allow(clippy::too_many_arguments)]
pub fn annual(dir: &std::path::Path, weathers: &[PathBuf], models: &[PathBuf], variants: &[String], xml: Option<&std::path::Path>, quick: bool, settings: crate::annual::Settings, flags: &RunFlags) -> anyhow::Result<i32> {
    let weathers = weathers.iter().map(|w| crate::annual::weather::fetch::resolve(w).map_err(anyhow::Error::from)).collect::<anyhow::Result<Vec<_>>>()?;
    let mut list: Vec<(Option<String>, PathBuf)> = xml.map(|x| (None, x.to_path_buf())).into_iter().collect();
    for v in variants {
        if models.is_empty() {
            list.push((None, PathBuf::from(v)));
            continue;
        }
        // A model's CFS windows are named: each file of WINDOW=a.xml,b.xml is one unit.
        let (w, files) = super::annual::parse_variant(v).map_err(|e| anyhow::anyhow!("{e} (with --model, a plan's variant names its window)"))?;
        list.extend(files.into_iter().map(|f| (Some(w.clone()), f)));
    }
    let spec = cluster::study::Spec { models: models.to_vec(), weathers, variants: list, quick, settings };
    let plan = cluster::study::build(&spec, dir)?;
    eprintln!("wrote {} ({} stages)", plan.dir.join(cluster::plan::PLAN_FILE).display(), plan.stages.len());
    if flags.executor.is_none() {
        eprintln!("run it with: cfsrad plan run {} --executor local|slurm", plan.dir.display());
        return Ok(0);
    }
    cluster::run_plan(&plan.dir, &flags.options())?;
    eprintln!("study: {}", plan.dir.join("study.csv").display());
    Ok(0)
}
