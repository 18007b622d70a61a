//! `cfsrad demo [--quick] [--out DIR]`: the paper's LESO office end to end.

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Small pictures and few samples (about a minute instead of ten).
    #[arg(long)]
    pub quick: bool,
    /// Output directory (pictures, grids, summary.json, index.html).
    #[arg(long, default_value = "cfsrad-demo")]
    pub out: PathBuf,
    /// No progress bars.
    #[arg(long)]
    pub no_progress: bool,
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let opts = crate::demo::Options {
        quick: a.quick,
        out: a.out.clone(),
        progress: !a.no_progress,
    };
    let (summary, complete) = crate::demo::run(&opts)?;
    println!("{}", summary["title"].as_str().unwrap_or(""));
    if let Some(t) = summary["sample"]["tau_normal"].as_f64() {
        println!(
            "sample (SYNTHETIC Lumitop-like): {} files -> 145 x 1297 XML, transmittance at normal incidence {t:.3}",
            summary["sample"]["files"]
        );
    }
    if let Some(e) = summary["sample"]["error"].as_str() {
        println!("sample: FAILED: {e}");
    }
    println!(
        "{:<8} {:>6} {:<6} {:>10} {:>10} {:>8} {:>10}",
        "date", "sun°", "upper", "E_wp mean", "E_ceiling", "share", "sun lm"
    );
    for d in summary["dates"].as_array().into_iter().flatten() {
        for vk in ["cfs", "glass"] {
            let v = &d["variants"][vk];
            let f = |x: &serde_json::Value, p: usize| {
                x.as_f64()
                    .map(|x| format!("{x:.p$}"))
                    .unwrap_or_else(|| "-".into())
            };
            println!(
                "{:<8} {:>6} {:<6} {:>10} {:>10} {:>8} {:>10}",
                d["key"].as_str().unwrap_or(""),
                f(&d["sun_altitude_deg"], 1),
                vk,
                f(&v["workplane"]["mean_lux"], 0),
                f(&v["ceiling"]["mean_lux"], 0),
                f(&v["ceiling_share"], 3),
                f(&v["sun_through_upper_window_lm"], 0)
            );
            if let Some(e) = v["error"].as_str() {
                println!("         {vk} FAILED: {}", e.lines().next().unwrap_or(""));
            }
        }
    }
    println!(
        "total {:.1} s; open {}",
        summary["total_seconds"].as_f64().unwrap_or(0.0),
        a.out.join("index.html").display()
    );
    if !complete {
        eprintln!("cfsrad: demo incomplete: some steps failed (see above and index.html)");
        return Ok(1);
    }
    Ok(0)
}
