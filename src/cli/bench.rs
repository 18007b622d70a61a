//! `cfsrad bench ...`: measurements that report ratios against a baseline from the same run.

use crate::bench::Part;
use crate::engine::Engine;
use std::path::PathBuf;
use crate::radiance::oconv::Oconv;
use crate::radiance::rtrace::{Ray, Rtrace};
use crate::radiance::RenderOptions;
use std::process::Stdio;
use std::time::Instant;

#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    pub what: Option<What>,
    /// With no subcommand: the study (same as `cfsrad bench study`).
    #[command(flatten)]
    pub study: StudyArgs,
}

/// `cfsrad bench [study] [--quick] [--out DIR] [--only PART ...]`.
#[derive(clap::Args, Debug, Clone)]
pub struct StudyArgs {
    /// Small grids, low settings, fewer methods: half an hour or more on 2 cores (office and simple alone: 27 min).
    #[arg(long)]
    pub quick: bool,
    /// Output directory (results.json, pareto.svg/png, report.html, study.json).
    #[arg(long, default_value = "cfsrad-bench")]
    pub out: PathBuf,
    /// Run only these parts (repeatable; default all).
    #[arg(long, value_enum)]
    pub only: Vec<Part>,
    /// No progress bars.
    #[arg(long)]
    pub no_progress: bool,
    /// The direct part's work plane as a grid of this spacing (m), e.g. 0.25, instead of six
    /// sensors on the axis: a realistic sensor count for its timings.
    #[arg(long, value_name = "M")]
    pub direct_grid: Option<f64>,
    /// rtrace -ds for the methods' sensor grids (default: rtrace's 0.2), to study how the
    /// renderer samples mkillum's output source; the references keep the default.
    #[arg(long, value_name = "DS")]
    pub ds: Option<f64>,
    /// The direct part's `-ad` ladder for the BSDF material (comma-separated, e.g.
    /// 4096,16384,65536,262144), to follow it further down than the default ladder.
    #[arg(long, value_name = "AD,AD,...", value_delimiter = ',')]
    pub direct_ads: Vec<u32>,
}

#[derive(clap::Subcommand, Debug)]
pub enum What {
    /// Speed against accuracy on the demo office and a simpler scene, the stability
    /// studies and `auto` (the default).
    Study(StudyArgs),
    /// Rays per second through the persistent rtrace wrapper against piping the same rays
    /// through upstream rtrace directly.
    Rtrace {
        /// Rays per measurement.
        #[arg(long, default_value_t = 200_000)]
        rays: usize,
        /// Rays per batch sent to the persistent process.
        #[arg(long, default_value_t = 10_000)]
        batch: usize,
        /// Repetitions (the best of each is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Ambient bounces (0: the cheapest rays, where the I/O path weighs most).
        #[arg(long, default_value_t = 0)]
        ab: u32,
        /// Ambient divisions, with the ambient cache off (-aa 0), when --ab > 0: rays as
        /// costly as mkillum's or a sensor grid's.
        #[arg(long, default_value_t = 64)]
        ad: u32,
    },
}

pub fn run(args: Args) -> anyhow::Result<i32> {
    match args.what {
        Some(What::Rtrace { rays, batch, repeat, ab, ad }) => bench_rtrace(rays, batch.max(1), repeat.max(1), ab, ad),
        Some(What::Study(a)) => study(a),
        None => study(args.study),
    }
}

fn bench_rtrace(nrays: usize, batch: usize, repeat: usize, ab: u32, ad: u32) -> anyhow::Result<i32> {
    let engine = Engine::ensure()?;
    let dir = tempfile::tempdir()?;
    let oct = dir.path().join("bench.oct");
    // A room open to the south under a winter sky with sun: with -ab 0 the cheapest rays
    // that still see light, so the I/O path weighs as much as it can; --ab 1 for rays as
    // costly as mkillum's or a sensor grid's.
    let scene = "!gensky 12 21 12 -a 46.52 -o -6.57 -m -15\n\
        skyfunc glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n\
        skyfunc glow groundglow 0 0 4 1 1 1 0\ngroundglow source ground 0 0 4 0 0 -1 180\n\
        void plastic grey 0 0 5 .5 .5 .5 0 0\n\
        grey polygon floor 0 0 12 0 0 0 4 0 0 4 6 0 0 6 0\n\
        grey polygon ceiling 0 0 12 0 0 3 0 6 3 4 6 3 4 0 3\n\
        grey polygon north 0 0 12 0 6 0 4 6 0 4 6 3 0 6 3\n\
        grey polygon west 0 0 12 0 0 0 0 6 0 0 6 3 0 0 3\n\
        grey polygon east 0 0 12 4 0 0 4 0 3 4 6 3 4 6 0\n";
    Oconv::new().text(scene).cwd(dir.path()).build(engine, &oct)?;
    let rays: Vec<Ray> = (0..nrays)
        .map(|k| {
            let a = k as f64 * 0.618_034;
            Ray::new([2.0, 3.0, 1.5], [a.cos(), a.sin(), ((k % 13) as f64 - 6.0) / 6.0])
        })
        .collect();
    let mut bin = Vec::with_capacity(nrays * 24);
    for r in &rays {
        for v in r.org.iter().chain(&r.dir) {
            bin.extend_from_slice(&(*v as f32).to_ne_bytes());
        }
    }
    let rt = Rtrace::new(&oct).options(if ab == 0 {
        RenderOptions { ab: Some(0), ..Default::default() }
    } else {
        RenderOptions { ab: Some(ab), ad: Some(ad), aa: Some(0.0), ..Default::default() }
    });

    let mut best_direct = f64::INFINITY;
    let mut best_wrapper = f64::INFINITY;
    for _ in 0..repeat {
        let t = Instant::now();
        let mut child = engine
            .command("rtrace")
            .args(rt.args())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()?;
        let mut stdin = child.stdin.take().expect("piped");
        let feed = std::thread::scope(|s| {
            let bin = &bin;
            // Moved in, so that stdin closes when written and rtrace sees the end.
            let w = s.spawn(move || std::io::Write::write_all(&mut stdin, bin));
            let mut out = Vec::with_capacity(nrays * 12);
            let r = std::io::Read::read_to_end(child.stdout.as_mut().expect("piped"), &mut out);
            (w.join(), r, out)
        });
        let status = child.wait()?;
        anyhow::ensure!(status.success() && feed.2.len() == nrays * 12, "direct rtrace failed");
        best_direct = best_direct.min(t.elapsed().as_secs_f64());

        let t = Instant::now();
        let mut p = rt.spawn(engine)?;
        let mut n = 0;
        for chunk in rays.chunks(batch) {
            n += p.trace(chunk)?.len();
        }
        p.finish()?;
        anyhow::ensure!(n == nrays);
        best_wrapper = best_wrapper.min(t.elapsed().as_secs_f64());
    }
    let (rd, rw) = (nrays as f64 / best_direct, nrays as f64 / best_wrapper);
    println!("rays: {nrays}, batch: {batch}, -ab {ab}{}, best of {repeat}", if ab > 0 { format!(" -ad {ad} -aa 0") } else { String::new() });
    println!("upstream rtrace, rays piped in:   {:>10.0} rays/s ({best_direct:.3} s)", rd);
    println!("persistent wrapper, batched:   {:>10.0} rays/s ({best_wrapper:.3} s)", rw);
    println!("ratio wrapper/direct: {:.3}", rw / rd);
    Ok(0)
}

fn study(a: StudyArgs) -> anyhow::Result<i32> {
    let mut command = String::from("cfsrad bench");
    if a.quick {
        command += " --quick";
    }
    for p in &a.only {
        command += &format!(" --only {}", p.name());
    }
    if let Some(h) = a.direct_grid {
        anyhow::ensure!(h.is_finite() && h >= 0.05, "--direct-grid {h}: expected a spacing of at least 0.05 m");
        command += &format!(" --direct-grid {h}");
    }
    if let Some(ds) = a.ds {
        anyhow::ensure!(ds.is_finite() && ds >= 0.0, "--ds {ds}: expected a non-negative number (rtrace -ds)");
        command += &format!(" --ds {ds}");
    }
    if !a.direct_ads.is_empty() {
        anyhow::ensure!(a.direct_ads.iter().all(|&ad| ad >= 16), "--direct-ads {:?}: expected -ad values of at least 16", a.direct_ads);
        command += &format!(" --direct-ads {}", a.direct_ads.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","));
    }
    command += &format!(" --out {}", a.out.display());
    let mut config = if a.quick { crate::bench::Config::quick() } else { crate::bench::Config::full() };
    config.direct_grid = a.direct_grid;
    config.grid_ds = a.ds;
    if !a.direct_ads.is_empty() {
        config.direct_ads = a.direct_ads.clone();
    }
    let opts = crate::bench::Options {
        config,
        out: a.out.clone(),
        parts: if a.only.is_empty() { crate::bench::ALL_PARTS.to_vec() } else { a.only.clone() },
        progress: !a.no_progress && std::io::IsTerminal::is_terminal(&std::io::stderr()),
        command,
    };
    let s = crate::bench::run(&opts)?;
    print!("{}", crate::bench::summary_text(&s));
    println!("report: {}", a.out.join("report.html").display());
    Ok(0)
}
