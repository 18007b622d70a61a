//! `cfsrad stage run DIR NAME`: one stage of a plan (what every executor runs per task).

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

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
