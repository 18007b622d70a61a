//! The `cfsrad` command line: one module per subcommand, each with its `Args` and `run`.

pub mod annual;
pub mod bench;
pub mod check;
pub mod convert;
pub mod demo;
pub mod engine;
pub mod model;
pub mod plan;
pub mod rebin;
pub mod run;
pub mod stage;
pub mod synth;

use clap::{Parser, Subcommand};

/// A command that is a group of subcommands `W` (`cfsrad plan run`, `cfsrad stage run`).
#[derive(clap::Args, Debug)]
pub struct Group<W: Subcommand> {
    #[command(subcommand)]
    pub what: W,
}

#[derive(Parser, Debug)]
#[command(name = "cfsrad", version, about = "Complex fenestration systems in Radiance from measured BTDF data")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The paper's LESO office end to end: synthetic Lumitop data -> XML -> mkillum -> renderings.
    Demo(demo::Args),
    /// A year of daylight through the CFS from a weather file (EPW or WEA).
    Annual(annual::Args),
    /// One moment in a model: illuminance at its grids, a picture per view.
    Run(run::Args),
    /// Find, install or check the upstream Radiance engine.
    Engine(engine::Args),
    /// Measurements against a baseline from the same run.
    Bench(bench::Args),
    /// Report on a BSDF XML file (like upstream checkBSDF).
    Check(check::Args),
    /// Convert IEA 21 BTDF files to a Radiance BSDF XML file (same as `btdf2radiance`).
    Convert(convert::Args),
    /// Write a synthetic IEA 21 data set from an analytic BTDF.
    Synth(synth::Args),
    /// A BSDF file (matrix or tensor tree) as a matrix file in one of our bases.
    Rebin(rebin::Args),
    /// A model (cfsrad.toml or a honeybee-radiance folder): `cfsrad model check M`.
    Model(model::Args),
    /// A study's plan of stages (cfsrad annual --plan): run it here or on Slurm, or show it.
    Plan(plan::Args),
    /// One stage of a plan (what each executor runs).
    Stage(stage::Args),
}

/// Runs `cfsrad`; returns the process exit code.
pub fn main() -> i32 {
    crate::interrupt::install();
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Demo(a) => demo::run(a),
        Command::Annual(a) => annual::run(a),
        Command::Run(a) => run::run(a),
        Command::Engine(a) => engine::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Check(a) => check::run(a),
        Command::Convert(a) => convert::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Rebin(a) => rebin::run(a),
        Command::Model(a) => model::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Stage(a) => stage::run(a),
    };
    report(r)
}

/// Prints an error chain the way Radiance programs do (`cfsrad: ...`) and maps it to an exit code.
pub fn report(r: anyhow::Result<i32>) -> i32 {
    match r {
        Ok(code) => code,
        Err(_) if crate::interrupt::interrupted() => {
            eprintln!("cfsrad: interrupted");
            130
        }
        Err(e) => {
            print_error("cfsrad", &e);
            1
        }
    }
}

/// `PROG: message`, then each cause that the lines before do not already say (a typed
/// error often shows its source in its own message).
pub fn print_error(prog: &str, e: &anyhow::Error) {
    eprintln!("{prog}: {}", error_message(e));
}

/// The message [`print_error`] prints after `PROG: ` (the causes on lines of their own).
pub fn error_message(e: &anyhow::Error) -> String {
    let mut said = e.to_string();
    let mut text = said.clone();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !said.contains(&c) {
            text.push_str(&format!("\n  caused by: {c}"));
            said.push_str(&c);
        }
    }
    text
}
