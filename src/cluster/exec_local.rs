//! The plan run here: each task is the same `cfsrad stage run DIR NAME` a Slurm job runs,
//! as a child process, up to `jobs` at once, each as soon as the stages it waits for are done.
//! A failed task stops only the tasks that wait for it.

use std::collections::{HashMap, HashSet};
use std::process::{Command, Stdio};
use std::sync::mpsc;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use super::plan::{Plan, Task};
use super::{Failure, RunOptions};

pub fn progress(n: usize) -> ProgressBar {
    let pb = ProgressBar::new(n as u64);
    pb.set_style(ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} tasks {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()).progress_chars("=> "));
    pb
}

/// A line above the bar, or on stderr when the bar is hidden (no terminal).
pub fn say(pb: &ProgressBar, line: &str) {
    if pb.is_hidden() { eprintln!("{line}") } else { pb.println(line) }
}

/// Runs `tasks`; returns the failed ones and the names of those left unrun because of them.
pub fn run(plan: &Plan, tasks: &[Task], o: &RunOptions) -> anyhow::Result<(Vec<Failure>, Vec<String>)> {
    let todo: HashSet<usize> = tasks.iter().map(|t| t.stage).collect();
    // A stage is ready when every task of each stage it waits for (among those to run) succeeded.
    let mut left: HashMap<usize, usize> = HashMap::new();
    for t in tasks {
        *left.entry(t.stage).or_default() += 1;
    }
    let index: HashMap<&str, usize> = plan.stages.iter().enumerate().map(|(i, s)| (s.name.as_str(), i)).collect();
    let waits = |i: usize| plan.stages[i].after.iter().map(|a| index[a.as_str()]).filter(|d| todo.contains(d)).collect::<Vec<_>>();
    let mut queue: Vec<Task> = tasks.to_vec();
    let (tx, rx) = mpsc::channel();
    let (mut running, mut failures, mut failed_stages) = (0usize, Vec::new(), HashSet::new());
    let mut blocked = Vec::new();
    let pb = progress(tasks.len());
    loop {
        // Drop tasks that wait for a failed stage; start the ready ones.
        queue.retain(|t| {
            let dead = waits(t.stage).iter().any(|d| failed_stages.contains(d));
            if dead {
                blocked.push(plan.stages[t.stage].task_name(t.chunk));
                pb.inc(1);
            }
            !dead
        });
        let mut k = 0;
        while k < queue.len() && running < o.jobs.max(1) {
            let t = queue[k];
            if waits(t.stage).iter().all(|d| left.get(d).copied().unwrap_or(0) == 0) {
                queue.remove(k);
                spawn(plan, t, tx.clone())?;
                running += 1;
            } else {
                k += 1;
            }
        }
        pb.set_message(format!("{running} running, {} waiting", queue.len()));
        if running == 0 {
            break;
        }
        let (t, r): (Task, Result<(), String>) = rx.recv().context("a task's thread vanished")?;
        running -= 1;
        pb.inc(1);
        let name = plan.stages[t.stage].task_name(t.chunk);
        match r {
            Ok(()) => {
                *left.get_mut(&t.stage).unwrap() -= 1;
                say(&pb, &format!("done {name}"));
            }
            Err(why) => {
                say(&pb, &format!("FAILED {name}: {why}"));
                failed_stages.insert(t.stage);
                failures.push(Failure { task: name, why, log: plan.log_of(t) });
            }
        }
        if crate::interrupt::interrupted() {
            anyhow::bail!("interrupted");
        }
    }
    pb.finish_and_clear();
    Ok((failures, blocked))
}

/// The task as a child process, its output in its log; the result comes back on `tx`.
fn spawn(plan: &Plan, t: Task, tx: mpsc::Sender<(Task, Result<(), String>)>) -> anyhow::Result<()> {
    let argv = plan.stages[t.stage].argv_of(t.chunk);
    let log = plan.log_of(t);
    let f = std::fs::File::create(&log).with_context(|| format!("cannot write {}", log.display()))?;
    let mut c = Command::new(&argv[0]);
    c.args(&argv[1..]).current_dir(&plan.dir).stdin(Stdio::null()).stdout(f.try_clone()?).stderr(f);
    let mut child = c.spawn().with_context(|| format!("cannot run {}", argv[0]))?;
    std::thread::spawn(move || {
        let r = match child.wait() {
            Ok(s) if s.success() => Ok(()),
            Ok(s) => Err(format!("exit {}", s.code().map_or("by a signal".into(), |c| c.to_string()))),
            Err(e) => Err(e.to_string()),
        };
        let _ = tx.send((t, r));
    });
    Ok(())
}
