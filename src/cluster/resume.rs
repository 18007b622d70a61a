//! Which tasks still have to run. A task that finished writes a stamp
//! (`DIR/stamps/TASK.json`: the sha256 of its definition and of each input, and what it
//! cost); it is skipped next time when its outputs exist, the hashes still match and none
//! of the stages it waits for runs again. `--force` runs everything.

use std::collections::{BTreeMap, HashSet};
use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::plan::{Plan, Task};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Stamp {
    /// sha256 of the stage's definition (work, argv, chunk) and cfsrad's version.
    pub definition: String,
    /// Input path → sha256.
    pub inputs: BTreeMap<String, String>,
    /// What it cost (measured by `stage run`).
    pub wall_s: f64,
    pub cpu_s: f64,
    /// Slurm job id (or "local").
    pub job: String,
}

pub fn stamps_dir(plan: &Plan) -> PathBuf {
    plan.dir.join("stamps")
}

pub fn stamp_path(plan: &Plan, t: Task) -> PathBuf {
    stamps_dir(plan).join(format!("{}.json", plan.stages[t.stage].task_name(t.chunk)))
}

fn sha256_file(p: &Path) -> anyhow::Result<String> {
    let mut f = std::fs::File::open(p).with_context(|| format!("cannot read {}", p.display()))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf).with_context(|| format!("cannot read {}", p.display()))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(hex(&h.finalize()))
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// The task's definition and inputs as hashes; an error names a missing input.
pub fn fingerprint(plan: &Plan, t: Task) -> anyhow::Result<(String, BTreeMap<String, String>)> {
    let s = &plan.stages[t.stage];
    let def = serde_json::to_string(&(&s.work, &s.argv, t.chunk, &plan.version))?;
    let mut inputs = BTreeMap::new();
    for i in &s.inputs {
        let p = plan.path(&PathBuf::from(i.display().to_string().replace("{chunk}", &t.chunk.to_string())));
        inputs.insert(p.display().to_string(), sha256_file(&p)?);
    }
    Ok((hex(&Sha256::digest(def.as_bytes())), inputs))
}

pub fn read_stamp(plan: &Plan, t: Task) -> Option<Stamp> {
    serde_json::from_str(&std::fs::read_to_string(stamp_path(plan, t)).ok()?).ok()
}

/// Finished and still valid: a stamp, every output present, the same hashes.
pub fn is_done(plan: &Plan, t: Task) -> bool {
    let Some(st) = read_stamp(plan, t) else { return false };
    if !plan.stages[t.stage].outputs_of(plan, t.chunk).iter().all(|o| o.exists()) {
        return false;
    }
    matches!(fingerprint(plan, t), Ok((d, i)) if d == st.definition && i == st.inputs)
}

/// Written by `stage run` after the work succeeded (the fingerprint is taken before the work,
/// so an input changed meanwhile makes the next run redo it).
pub fn write_stamp(plan: &Plan, t: Task, fp: (String, BTreeMap<String, String>), wall_s: f64, cpu_s: f64) -> anyhow::Result<()> {
    let job = match (std::env::var("SLURM_JOB_ID"), std::env::var("SLURM_ARRAY_JOB_ID")) {
        (_, Ok(a)) => format!("{a}_{}", std::env::var("SLURM_ARRAY_TASK_ID").unwrap_or_default()),
        (Ok(j), _) => j,
        _ => "local".into(),
    };
    let st = Stamp { definition: fp.0, inputs: fp.1, wall_s, cpu_s, job };
    let p = stamp_path(plan, t);
    std::fs::create_dir_all(stamps_dir(plan))?;
    crate::fsutil::write_bytes_atomic(&p, serde_json::to_string_pretty(&st)?.as_bytes()).with_context(|| format!("writing {}", p.display()))
}

/// A task about to run loses its stamp: killed half-way, it is not taken for finished.
pub fn clear(plan: &Plan, t: Task) {
    let _ = std::fs::remove_file(stamp_path(plan, t));
}

/// The tasks to run and the ones skipped, in dependency order.
#[derive(Debug, Default)]
pub struct Decision {
    pub run: Vec<Task>,
    pub skipped: Vec<Task>,
}

pub fn decide(plan: &Plan, force: bool) -> anyhow::Result<Decision> {
    let mut d = Decision::default();
    let mut rerun: HashSet<&str> = HashSet::new();
    for i in plan.order()? {
        let s = &plan.stages[i];
        let upstream = s.after.iter().any(|a| rerun.contains(a.as_str()));
        for c in 0..s.chunks {
            let t = Task { stage: i, chunk: c };
            if !force && !upstream && is_done(plan, t) {
                d.skipped.push(t);
            } else {
                d.run.push(t);
                rerun.insert(s.name.as_str());
            }
        }
    }
    Ok(d)
}

/// Any stamp at all: a study that ran (part of it) before.
pub fn any_stamp(plan: &Plan) -> bool {
    plan.tasks().into_iter().any(|t| stamp_path(plan, t).exists())
}
