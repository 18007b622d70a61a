//! `cfsrad synth` (not yet implemented).

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Arguments (not yet used).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: Args) -> anyhow::Result<i32> {
    anyhow::bail!("`cfsrad synth` is not implemented yet")
}
