//! `cfsrad convert` (not yet implemented).

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Arguments (not yet used).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: Args) -> anyhow::Result<i32> {
    anyhow::bail!("`cfsrad convert` is not implemented yet")
}

/// Entry point of the `btdf2radiance` binary.
pub fn main_as_btdf2radiance() -> i32 {
    eprintln!("btdf2radiance: not implemented yet");
    1
}
