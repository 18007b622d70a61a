//! `cfsrad run --model M (--sky SKY.rad | --weather W --at M/D/H)`: one moment in a model
//! (see `cfsrad::run`).

use std::path::PathBuf;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::run::{self, Method, Options, Settings};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model: a cfsrad.toml, or a directory holding one (or a honeybee folder.cfg).
    #[arg(long)]
    pub model: PathBuf,
    /// A Radiance sky file in the model's axes (sky function, sun, glows).
    #[arg(long, conflicts_with_all = ["weather", "at"], required_unless_present = "weather")]
    pub sky: Option<PathBuf>,
    /// A weather file (EPW, WEA, TMY3 CSV): the sky is gendaylit's for the hour --at.
    #[arg(long, requires = "at")]
    pub weather: Option<PathBuf>,
    /// MONTH/DAY/HOUR of the weather file (its hour label, 1..24), e.g. 6/21/12.
    #[arg(long, requires = "weather")]
    pub at: Option<String>,
    /// mkillum (our mkillum for each CFS window), bsdf (upstream's BSDF material), auto.
    #[arg(long, default_value = "mkillum")]
    pub method: String,
    /// Output directory (written whole at the end, or not at all).
    #[arg(long, default_value = "run-out")]
    pub out: PathBuf,
    /// Another BSDF file for a CFS window: WINDOW=FILE.xml (repeatable).
    #[arg(long)]
    pub variant: Vec<String>,
    /// Small pictures and few samples.
    #[arg(long)]
    pub quick: bool,
    /// Ambient bounces (-ab) of the grids' rtrace and the pictures' rpict (default: 2 and 2,
    /// --quick 2 and 1; the BSDF method adds one).
    #[arg(long)]
    pub ab: Option<u32>,
    /// Ambient divisions (-ad) of the grids' rtrace and the pictures' rpict (default: 1024
    /// and 512, --quick 256 and 256).
    #[arg(long)]
    pub ad: Option<u32>,
    /// How a CFS window reflects the room's light (its file's Reflection Back): layer (a
    /// reflecting surface in front of mkillum's output) or emitter (the output carries it,
    /// from a second mkillum pass: the render costs what it does without reflection).
    #[arg(long, default_value = "layer")]
    pub reflection: String,
    /// No progress on standard error.
    #[arg(long)]
    pub no_progress: bool,
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let method = Method::parse(&a.method).ok_or_else(|| anyhow::anyhow!("--method {}: expected mkillum, bsdf or auto", a.method))?;
    let settings = Settings::new(a.quick).ambient(a.ab, a.ad).reflection(&a.reflection);
    let settings = settings.ok_or_else(|| anyhow::anyhow!("--reflection {}: expected layer or emitter", a.reflection))?;
    let engine = crate::engine::Engine::ensure()?;
    let mut model = crate::model::Model::load(&a.model)?;
    let sky = match (&a.sky, &a.weather, &a.at) {
        (Some(s), _, _) => run::sky::from_file(s)?,
        (None, Some(w), Some(at)) => run::sky::from_weather(engine, &model, w, at)?,
        _ => anyhow::bail!("give --sky SKY.rad, or --weather FILE --at M/D/H"),
    };
    let variants = run::parse_variants(&model, &a.variant)?;
    let opts = Options { method, settings, variants };
    let pb = ProgressBar::with_draw_target(None, if a.no_progress { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() });
    pb.set_style(ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}").unwrap());
    pb.enable_steady_tick(Duration::from_millis(200));
    let r = run::output::run_to(engine, &mut model, &sky, &opts, &a.out, &|m: &str| pb.set_message(m.to_string()));
    pb.finish_and_clear();
    let results = r?;
    for w in results["warnings"].as_array().into_iter().flatten() {
        eprintln!("cfsrad: warning: {}", w.as_str().unwrap_or(""));
    }
    println!("{} ({}), method {}; sky: {}", results["name"].as_str().unwrap_or(""), results["model"].as_str().unwrap_or(""), results["method"].as_str().unwrap_or(""), results["sky"]["source"].as_str().unwrap_or(""));
    println!("{:<16} {:>8} {:>10} {:>10} {:>10}", "grid", "sensors", "mean lx", "min lx", "max lx");
    for g in results["grids"].as_array().into_iter().flatten() {
        let f = |k: &str| g[k].as_f64().map(|x| format!("{x:.1}")).unwrap_or_else(|| "-".into());
        println!("{:<16} {:>8} {:>10} {:>10} {:>10}", g["name"].as_str().unwrap_or(""), g["sensors"], f("mean_lux"), f("min_lux"), f("max_lux"));
    }
    for v in results["views"].as_array().into_iter().flatten() {
        println!("view {}: {}", v["name"].as_str().unwrap_or(""), a.out.join(v["png"].as_str().unwrap_or("")).display());
    }
    println!("results: {}", a.out.join("results.json").display());
    Ok(0)
}
