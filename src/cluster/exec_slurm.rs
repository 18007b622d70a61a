//! The plan as Slurm jobs: one `sbatch --parsable` per stage (a job array for a chunked
//! one) running `cfsrad stage run DIR NAME`, `--dependency=afterok:…` on the stages it waits
//! for, `--time`/`--mem`/`--cpus-per-task` from the plan's estimates. The run then waits,
//! polling `squeue`: a task that left the queue succeeded when it wrote its stamp.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::process::Command;
use std::time::Duration;

use anyhow::Context;

use super::exec_local::{progress, say};
use super::plan::{Plan, Stage, Task};
use super::{Failure, RunOptions, resume};

fn slurm(prog: &str, args: &[String]) -> anyhow::Result<String> {
    let out = Command::new(prog).args(args).output().with_context(|| format!("cannot run {prog}: is Slurm installed (sbatch, squeue on PATH)?"))?;
    if !out.status.success() {
        anyhow::bail!("{prog} {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Wall-time limit: three times the CPU estimate over the threads, at least 10 minutes.
fn time_limit(s: &Stage) -> String {
    let min = ((3.0 * s.cost.cpu_s / s.cost.threads.max(1) as f64) / 60.0).ceil().max(10.0) as u64;
    format!("{}:{:02}:00", min / 60, min % 60)
}

/// The script one job runs (kept in DIR/jobs/ for a reader).
fn script(plan: &Plan, s: &Stage) -> anyhow::Result<std::path::PathBuf> {
    let dir = plan.dir.join("jobs");
    std::fs::create_dir_all(&dir)?;
    let f = dir.join(format!("{}.sh", s.name));
    let quoted: Vec<String> = s.argv.iter().map(|a| format!("'{}'", a.replace('\'', "'\\''"))).collect();
    let text = format!("#!/bin/sh\n# cfsrad plan {}: stage {}\nexec {}\n", plan.dir.display(), s.name, quoted.join(" "));
    crate::fsutil::write_bytes_atomic(&f, text.as_bytes())?;
    Ok(f)
}

/// Submits the stages of `tasks`; returns stage index → job id.
fn submit(plan: &Plan, tasks: &[Task], o: &RunOptions, pb: &indicatif::ProgressBar) -> anyhow::Result<HashMap<usize, String>> {
    let mut chunks: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
    for t in tasks {
        chunks.entry(t.stage).or_default().push(t.chunk);
    }
    let index: HashMap<&str, usize> = plan.stages.iter().enumerate().map(|(i, s)| (s.name.as_str(), i)).collect();
    let mut jobs: HashMap<usize, String> = HashMap::new();
    for i in plan.order()? {
        let Some(cs) = chunks.get(&i) else { continue };
        let s = &plan.stages[i];
        for &c in cs {
            resume::clear(plan, Task { stage: i, chunk: c });
        }
        let log = if s.chunks > 1 { plan.logs_dir().join(format!("{}.%a.log", s.name)) } else { plan.log_of(Task { stage: i, chunk: 0 }) };
        let mut a: Vec<String> = vec!["--parsable".into(), format!("--job-name=cfsrad-{}", s.name), format!("--chdir={}", plan.dir.display()), format!("--output={}", log.display())];
        a.push(format!("--cpus-per-task={}", s.cost.threads.max(1)));
        a.push(format!("--mem={}M", s.cost.mem_mb.max(1)));
        a.push(format!("--time={}", time_limit(s)));
        if let Some(p) = &o.partition {
            a.push(format!("--partition={p}"));
        }
        if s.chunks > 1 {
            a.push(format!("--array={}", cs.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(",")));
        }
        let deps: Vec<&String> = s.after.iter().filter_map(|d| jobs.get(&index[d.as_str()])).collect();
        if !deps.is_empty() {
            a.push(format!("--dependency=afterok:{}", deps.iter().map(|d| d.as_str()).collect::<Vec<_>>().join(":")));
            a.push("--kill-on-invalid-dep=yes".into());
        }
        a.extend(o.sbatch_args.iter().cloned());
        a.push(script(plan, s)?.display().to_string());
        let id = slurm("sbatch", &a)?;
        let id = id.trim().split(';').next().unwrap_or("").to_string();
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
            anyhow::bail!("sbatch gave no job id for stage {} ({id:?})", s.name);
        }
        say(pb, &format!("submitted {}: job {id}", s.name));
        jobs.insert(i, id);
    }
    let list: BTreeMap<&str, &str> = jobs.iter().map(|(i, j)| (plan.stages[*i].name.as_str(), j.as_str())).collect();
    crate::fsutil::write_bytes_atomic(&plan.dir.join("jobs.json"), serde_json::to_string_pretty(&list)?.as_bytes())?;
    Ok(jobs)
}

/// The Slurm id of one task: `JOB` or `JOB_K` for an array chunk.
fn task_id(plan: &Plan, jobs: &HashMap<usize, String>, t: Task) -> String {
    if plan.stages[t.stage].chunks > 1 { format!("{}_{}", jobs[&t.stage], t.chunk) } else { jobs[&t.stage].clone() }
}

/// Our jobs in the queue: id → state.
fn queue() -> anyhow::Result<HashMap<String, String>> {
    let mut last = None;
    for _ in 0..5 {
        match slurm("squeue", &["-h".into(), "-r".into(), "-o".into(), "%i %T".into()]) {
            Ok(t) => return Ok(t.lines().filter_map(|l| l.split_once(' ')).map(|(a, b)| (a.trim().to_string(), b.trim().to_string())).collect()),
            Err(e) => last = Some(e),
        }
        std::thread::sleep(Duration::from_secs(2));
    }
    Err(last.unwrap())
}

/// Why a job ended, if the controller still knows it (`scontrol show job`).
fn job_state(id: &str) -> String {
    let t = slurm("scontrol", &["-o".into(), "show".into(), "job".into(), id.into()]).unwrap_or_default();
    let field = |k: &str| t.split_whitespace().find_map(|w| w.strip_prefix(k)).map(String::from);
    match (field("JobState="), field("Reason="), field("ExitCode=")) {
        (Some(s), r, e) => format!("job {id} {s} (exit {}, reason {})", e.unwrap_or_default(), r.unwrap_or_default()),
        _ => format!("job {id} left the queue without finishing"),
    }
}

pub fn run(plan: &Plan, tasks: &[Task], o: &RunOptions) -> anyhow::Result<(Vec<Failure>, Vec<String>)> {
    if tasks.is_empty() {
        return Ok((vec![], vec![]));
    }
    let pb = progress(tasks.len());
    let jobs = submit(plan, tasks, o, &pb)?;
    let index: HashMap<&str, usize> = plan.stages.iter().enumerate().map(|(i, s)| (s.name.as_str(), i)).collect();
    let mut open: Vec<Task> = tasks.to_vec();
    let (mut failures, mut blocked, mut failed_stages) = (Vec::new(), Vec::new(), HashSet::new());
    while !open.is_empty() {
        if crate::interrupt::interrupted() {
            let ids: Vec<String> = jobs.values().cloned().collect();
            let _ = slurm("scancel", &ids);
            anyhow::bail!("interrupted: the study's jobs were cancelled ({})", ids.join(" "));
        }
        let q = queue()?;
        let running = open.iter().filter(|t| q.get(&task_id(plan, &jobs, **t)).is_some_and(|s| s == "RUNNING")).count();
        pb.set_message(format!("{running} running, {} queued", open.len() - running));
        let mut still = Vec::new();
        // In dependency order, so a stage's failure is known before its dependents leave.
        for t in open {
            let id = task_id(plan, &jobs, t);
            if q.contains_key(&id) {
                still.push(t);
                continue;
            }
            pb.inc(1);
            let s = &plan.stages[t.stage];
            let name = s.task_name(t.chunk);
            if resume::read_stamp(plan, t).is_some() {
                say(&pb, &format!("done {name} (job {id})"));
            } else if s.after.iter().any(|a| failed_stages.contains(&index[a.as_str()])) {
                blocked.push(name);
                failed_stages.insert(t.stage);
            } else {
                let why = job_state(&id);
                say(&pb, &format!("FAILED {name}: {why}"));
                failed_stages.insert(t.stage);
                failures.push(Failure { task: name, why, log: plan.log_of(t) });
            }
        }
        open = still;
        if !open.is_empty() {
            std::thread::sleep(Duration::from_secs_f64(o.poll_s.max(0.2)));
        }
    }
    pb.finish_and_clear();
    Ok((failures, blocked))
}

