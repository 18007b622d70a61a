//! `cfsrad stage run DIR NAME`: one stage of a plan (what every executor runs per task).

use std::path::PathBuf;

pub type Args = super::Group<What>;

#[derive(clap::Subcommand, Debug)]
pub enum What {
    /// Run stage NAME of the plan in DIR and stamp it.
    Run {
        dir: PathBuf,
        name: String,
        /// The chunk of an array stage (default: SLURM_ARRAY_TASK_ID).
        #[arg(long)]
        chunk: Option<u32>,
    },
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    match a.what {
        What::Run { dir, name, chunk } => crate::cluster::run_stage(&dir, &name, chunk)?,
    }
    Ok(0)
}
