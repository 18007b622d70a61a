//! The plan: a study as stages with files between them, written as `DIR/plan.json`
//! (format `cfsrad-plan/1`, docs/cluster.md). Each stage says the command that runs it
//! (`cfsrad stage run DIR NAME`), the files it reads and writes, the stages it waits for,
//! how many array chunks it has and what it costs; executors (local, Slurm) only read it.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::{Deserialize, Serialize};

pub const FORMAT: &str = "cfsrad-plan/1";
pub const PLAN_FILE: &str = "plan.json";

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Plan {
    /// `cfsrad-plan/1`.
    pub format: String,
    /// The plan's folder, absolute: every job reads and writes there (a shared file system
    /// on a cluster).
    pub dir: PathBuf,
    /// The cfsrad binary the stages run (it must be reachable at this path on the nodes).
    pub exe: PathBuf,
    /// cfsrad's version that wrote the plan (part of every stage's stamp).
    pub version: String,
    pub stages: Vec<Stage>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Stage {
    pub name: String,
    /// The command an executor runs for it (`EXE stage run DIR NAME`; a chunk adds
    /// `--chunk K`, or takes SLURM_ARRAY_TASK_ID in a Slurm array).
    pub argv: Vec<String>,
    /// Files read, relative to the plan's folder or absolute; their sha256 goes in the stamp.
    pub inputs: Vec<PathBuf>,
    /// Files written, relative to the plan's folder; `{chunk}` stands for the chunk index.
    pub outputs: Vec<PathBuf>,
    /// Stages that must have finished (their outputs are among this stage's inputs).
    pub after: Vec<String>,
    /// 1: one job; n > 1: an array of n chunks (0..n), each its own task.
    pub chunks: u32,
    pub cost: Cost,
    /// What `stage run` does.
    pub work: Work,
    /// The stand-alone command doing the same work, for a reader of the plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub equivalent: Option<String>,
}

/// Estimated cost of one chunk: CPU seconds, resident memory, threads it uses.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Cost {
    pub cpu_s: f64,
    pub mem_mb: u64,
    pub threads: u32,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Work {
    /// One (model, weather, CFS variant) year in one stage: what `cfsrad annual` does, into
    /// `out` (plans written before the unit was cut into stages).
    Annual(super::study::UnitWork),
    /// A group's skies and suns (`s.mtx`, `d.mtx`, `suns.mtx`) and octrees.
    AnnualSkies(super::staged::StageWork),
    /// A group's sensor runs, one chunk per sensor block (`sensors/K/*.mtx`).
    AnnualSensors(super::staged::StageWork),
    /// A group's CFS window: D, its shadowing, three-phase's V and D (`window-W/*.mtx`).
    AnnualWindow(super::staged::StageWork),
    /// A variant's check hours' ray-traced truth, one chunk per hour (`truth/UNIT/K.mtx`).
    AnnualTruth(super::staged::StageWork),
    /// A variant's T, its year, check hours and outputs, from its group's matrices.
    AnnualUnit(super::staged::StageWork),
    /// Each unit's annual.json metrics gathered into study.json and study.csv.
    Summary(super::study::SummaryWork),
    /// A program run as is (post-processing); CFSRAD_CHUNK holds the chunk index.
    Command { program: Vec<String> },
}

impl Plan {
    pub fn new(dir: &Path) -> anyhow::Result<Plan> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let dir = dir.canonicalize().with_context(|| format!("{}", dir.display()))?;
        let exe = std::env::current_exe().context("where is the cfsrad binary")?;
        Ok(Plan { format: FORMAT.into(), dir, exe, version: env!("CARGO_PKG_VERSION").into(), stages: Vec::new() })
    }

    /// Adds a stage; its argv is filled in here so that every stage runs the same way.
    pub fn push(&mut self, name: &str, work: Work, inputs: Vec<PathBuf>, outputs: Vec<PathBuf>, after: Vec<String>, cost: Cost) {
        let argv = vec![self.exe.display().to_string(), "stage".into(), "run".into(), self.dir.display().to_string(), name.into()];
        self.stages.push(Stage { name: name.into(), argv, inputs, outputs, after, chunks: 1, cost, work, equivalent: None });
    }

    pub fn stage(&self, name: &str) -> anyhow::Result<&Stage> {
        self.stages.iter().find(|s| s.name == name).ok_or_else(|| anyhow::anyhow!("{}: no stage named {name:?}", self.dir.join(PLAN_FILE).display()))
    }

    /// A path of the plan (relative ones are in its folder).
    pub fn path(&self, p: &Path) -> PathBuf {
        if p.is_absolute() { p.to_path_buf() } else { self.dir.join(p) }
    }

    pub fn write(&self) -> anyhow::Result<PathBuf> {
        self.check()?;
        let f = self.dir.join(PLAN_FILE);
        crate::fsutil::write_bytes_atomic(&f, (serde_json::to_string_pretty(self)? + "\n").as_bytes()).with_context(|| format!("writing {}", f.display()))?;
        Ok(f)
    }

    /// Reads `DIR/plan.json` (or the file itself).
    pub fn read(dir: &Path) -> anyhow::Result<Plan> {
        let f = if dir.is_dir() { dir.join(PLAN_FILE) } else { dir.to_path_buf() };
        let text = std::fs::read_to_string(&f).with_context(|| format!("cannot read {}", f.display()))?;
        let p: Plan = serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}:{}: {} (a cfsrad plan, {FORMAT}, was expected)", f.display(), e.line(), e))?;
        if p.format != FORMAT {
            anyhow::bail!("{}:1: format {:?}: {FORMAT:?} was expected", f.display(), p.format);
        }
        p.check().map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
        Ok(p)
    }

    /// Names unique, dependencies known, no cycle, chunks ≥ 1.
    pub fn check(&self) -> anyhow::Result<()> {
        let mut seen = HashSet::new();
        for s in &self.stages {
            if !seen.insert(s.name.as_str()) {
                anyhow::bail!("stage {:?} appears twice", s.name);
            }
            if s.chunks == 0 {
                anyhow::bail!("stage {:?}: chunks must be at least 1", s.name);
            }
            if s.name.is_empty() || !s.name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) {
                anyhow::bail!("stage {:?}: names are letters, digits, '-', '_' and '.'", s.name);
            }
        }
        for s in &self.stages {
            if let Some(d) = s.after.iter().find(|d| !seen.contains(d.as_str())) {
                anyhow::bail!("stage {:?} waits for {d:?}, which is not in the plan", s.name);
            }
        }
        self.order().map(|_| ())
    }

    /// Stages in an order where each comes after its dependencies.
    pub fn order(&self) -> anyhow::Result<Vec<usize>> {
        let index: HashMap<&str, usize> = self.stages.iter().enumerate().map(|(i, s)| (s.name.as_str(), i)).collect();
        let mut state = vec![0u8; self.stages.len()]; // 0 new, 1 on the path, 2 done
        let mut out = Vec::new();
        fn visit(i: usize, p: &Plan, index: &HashMap<&str, usize>, state: &mut [u8], out: &mut Vec<usize>) -> anyhow::Result<()> {
            match state[i] {
                2 => return Ok(()),
                1 => anyhow::bail!("stage {:?} depends on itself through its dependencies", p.stages[i].name),
                _ => {}
            }
            state[i] = 1;
            for d in &p.stages[i].after {
                visit(index[d.as_str()], p, index, state, out)?;
            }
            state[i] = 2;
            out.push(i);
            Ok(())
        }
        for i in 0..self.stages.len() {
            visit(i, self, &index, &mut state, &mut out)?;
        }
        Ok(out)
    }
}

impl Stage {
    /// The outputs of one chunk, as paths of the plan.
    pub fn outputs_of(&self, plan: &Plan, chunk: u32) -> Vec<PathBuf> {
        self.outputs.iter().map(|o| plan.path(Path::new(&o.display().to_string().replace("{chunk}", &chunk.to_string())))).collect()
    }

    /// The task's name: the stage's, with `.K` for a chunk of an array.
    pub fn task_name(&self, chunk: u32) -> String {
        if self.chunks > 1 { format!("{}.{chunk}", self.name) } else { self.name.clone() }
    }

    /// The command for one chunk, run outside Slurm.
    pub fn argv_of(&self, chunk: u32) -> Vec<String> {
        let mut a = self.argv.clone();
        if self.chunks > 1 {
            a.extend(["--chunk".to_string(), chunk.to_string()]);
        }
        a
    }
}

/// One stage chunk: what an executor runs and a stamp records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Task {
    pub stage: usize,
    pub chunk: u32,
}

impl Plan {
    pub fn tasks(&self) -> Vec<Task> {
        self.stages.iter().enumerate().flat_map(|(i, s)| (0..s.chunks).map(move |c| Task { stage: i, chunk: c })).collect()
    }
    pub fn logs_dir(&self) -> PathBuf {
        self.dir.join("logs")
    }
    pub fn log_of(&self, t: Task) -> PathBuf {
        self.logs_dir().join(format!("{}.log", self.stages[t.stage].task_name(t.chunk)))
    }
}
