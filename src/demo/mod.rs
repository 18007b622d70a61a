//! `cfsrad demo`: the paper's LESO office end to end.
//!
//! A synthetic Lumitop-like sample (`cfsrad synth`) is converted with `btdf2radiance`
//! (145 × 1297, EPFL bases inline); the office (south façade, lower double glazing, upper
//! CFS as in the paper's Table 2) is lit by a CIE clear sky with sun at 12:00 CET in Lausanne
//! on the winter solstice, an equinox and the summer solstice; our mkillum turns the CFS into
//! a light source; rpict renders a view and rtrace computes sensor grids. The same office with
//! plain double glazing in the upper window is the reference.
//!
//! The office is the model `examples/leso/cfsrad.toml` (`model::leso`), run by `crate::run`
//! as a user's model is ([`job`]); [`office`] keeps its parts as `crate::scene` values for the
//! bench and the tests that script their own scenes; [`page`] writes index.html.

pub mod job;
pub mod office;
mod outputs;
pub mod page;
pub mod sample;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::Value;

use crate::engine::Engine;
use crate::run::Settings;

use job::{Job, JobResult};
use sample::{Sample, make_sample};

/// Work-plane, ceiling and floor grid spacing (m).
fn spacing(quick: bool) -> f64 {
    if quick { 0.5 } else { 0.25 }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub quick: bool,
    pub out: PathBuf,
    /// Draw progress bars (on standard error, when it is a terminal).
    pub progress: bool,
}

/// The dates of the paper's Figure 3, at 12:00 local winter time (CET).
pub const DATES: [(&str, &str, u32, u32); 3] = [
    ("winter", "Winter solstice, 21 December", 12, 21),
    ("equinox", "Equinox, 20 March", 3, 20),
    ("summer", "Summer solstice, 21 June", 6, 21),
];

/// The two variants of the upper window.
pub const VARIANTS: [(&str, &str); 2] = [
    ("cfs", "Upper window: CFS (synthetic Lumitop-like sample)"),
    ("glass", "Upper window: plain double glazing"),
];

/// Double glazing's normal transmittance, as assumed.
pub const GLASS_T: f64 = 0.78;

pub use office::{lower_window, room, sky, sun_on_upper_window, upper_window, view};
pub use page::page;

fn secs(d: Duration) -> f64 {
    (d.as_secs_f64() * 1000.0).round() / 1000.0
}

/// Share of light on the ceiling: mean ceiling illuminance / (mean ceiling + mean work plane).
pub fn ceiling_share(ceiling: f64, workplane: f64) -> f64 {
    if ceiling + workplane > 0.0 {
        ceiling / (ceiling + workplane)
    } else {
        0.0
    }
}

/// Runs the demo; returns the summary (also written to summary.json) and whether every
/// step succeeded.
pub fn run(opts: &Options) -> anyhow::Result<(Value, bool)> {
    let t_all = Instant::now();
    let st = Settings::new(opts.quick);
    let out = &opts.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let out = out.canonicalize()?;
    let engine = Engine::ensure()?;
    let bars = Bars::new(opts.progress);
    let (sample, t_sample) = sample_step(engine, &out, &bars)?;
    let jobs = Jobs { engine, st: &st, opts, work_root: out.join("work"), xml: sample.error.is_none().then_some(sample.xml.as_path()) };
    let results = jobs.run_all(&bars)?;
    let pw = bars.add(DATES.len() as u64, "pictures and page");
    let mut dates_json = Vec::new();
    let mut complete = sample.error.is_none();
    // Job k is date k / VARIANTS.len(), variant k % VARIANTS.len().
    for (d, rs) in results.chunks(VARIANTS.len()).enumerate() {
        let (date, ok) = outputs::date(&out, d, rs, &sample, opts.quick);
        complete &= ok;
        dates_json.push(date);
        pw.inc(1);
    }
    let sample_json = outputs::sample(&sample, &out, t_sample);
    let summary = outputs::summary(opts, &st, engine, sample_json, complete, dates_json, secs(t_all.elapsed()));
    let html = write_summary_and_page(&out, &summary)?;
    log_line(opts.progress, &pw, &html.display().to_string());
    pw.finish_with_message(format!("{}", html.display()));
    Ok((summary, complete))
}

/// The progress bars (drawn only with `--progress` on a terminal).
struct Bars {
    mp: MultiProgress,
    style: ProgressStyle,
    progress: bool,
}

impl Bars {
    fn new(progress: bool) -> Bars {
        let mp = MultiProgress::with_draw_target(if progress {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        });
        let style = ProgressStyle::with_template(
            "{spinner} {prefix:<22} [{bar:20}] {pos}/{len} {elapsed:>4} {msg}",
        )
        .unwrap()
        .progress_chars("=> ");
        Bars { mp, style, progress }
    }

    fn add(&self, len: u64, prefix: impl Into<std::borrow::Cow<'static, str>>) -> ProgressBar {
        self.mp.add(ProgressBar::new(len).with_style(self.style.clone()).with_prefix(prefix))
    }

}

/// Progress bars draw only on a terminal; in a log (CI, `2> file`) each step gets a line.
fn log_line(progress: bool, pb: &ProgressBar, msg: &str) {
    use std::io::IsTerminal;
    if progress && !std::io::stderr().is_terminal() {
        eprintln!("cfsrad demo: {}: {msg} (t = {:.1} s)", pb.prefix(), pb.elapsed().as_secs_f64());
    }
}

/// The sample (synth + convert) and how long it took; the suns come first (gensky is
/// instant), as the sample's report gives τ for each noon sun.
fn sample_step(engine: &Engine, out: &Path, bars: &Bars) -> anyhow::Result<(Sample, f64)> {
    let suns: Vec<Option<[f64; 3]>> = DATES
        .iter()
        .map(|&(_, _, m, d)| sky(m, d).run(engine).ok().and_then(|s| s.sun_direction))
        .collect();
    let pb = bars.add(2, "sample (synth+convert)");
    pb.enable_steady_tick(Duration::from_millis(200));
    let t = Instant::now();
    let sample = make_sample(out, &suns);
    let t_sample = secs(t.elapsed());
    crate::interrupt::check()?;
    pb.set_position(2);
    let msg = match &sample.error {
        None => format!("τ(normal) = {:.3}", sample.tau_normal),
        Some(e) => format!("FAILED: {e}"),
    };
    log_line(bars.progress, &pb, &msg);
    pb.finish_with_message(msg);
    Ok((sample, t_sample))
}

/// Every (date, variant) run, two at a time.
struct Jobs<'a> {
    engine: &'a Engine,
    st: &'a Settings,
    opts: &'a Options,
    work_root: PathBuf,
    /// The sample's BSDF file, None when it could not be made.
    xml: Option<&'a Path>,
}

impl Jobs<'_> {
    /// The results in the order (date, variant), date first.
    fn run_all(&self, bars: &Bars) -> anyhow::Result<Vec<JobResult>> {
        let jobs: Vec<(usize, usize)> = (0..DATES.len())
            .flat_map(|d| (0..VARIANTS.len()).map(move |v| (d, v)))
            .collect();
        let results: Mutex<Vec<Option<JobResult>>> =
            Mutex::new((0..jobs.len()).map(|_| None).collect());
        // popped from the end: reversed so the jobs run in the order of the bars
        let queue = Mutex::new(jobs.iter().copied().enumerate().rev().collect::<Vec<_>>());
        let bars: Vec<ProgressBar> = jobs
            .iter()
            .map(|&(d, v)| bars.add(4, format!("{} / {}", DATES[d].0, VARIANTS[v].0)))
            .collect();
        std::thread::scope(|s| {
            for _ in 0..2 {
                s.spawn(|| {
                    while !crate::interrupt::interrupted() {
                        let Some((k, (d, v))) = queue.lock().unwrap().pop() else {
                            break;
                        };
                        let r = self.run(d, v, &bars[k]);
                        results.lock().unwrap()[k] = Some(r);
                    }
                });
            }
        });
        // Ctrl-C: stop here, before any picture, grid or page is written.
        crate::interrupt::check()?;
        Ok(results.into_inner().unwrap().into_iter().map(|r| r.unwrap_or_default()).collect())
    }

    fn run(&self, d: usize, v: usize, pb: &ProgressBar) -> JobResult {
        pb.enable_steady_tick(Duration::from_millis(200));
        let (key, _, m, day) = DATES[d];
        let work = self.work_root.join(format!("{key}_{}", VARIANTS[v].0));
        let job = Job { engine: self.engine, settings: self.st, spacing: spacing(self.opts.quick), work, month: m, day, variant: VARIANTS[v].0, xml: self.xml };
        let r = job.run(pb);
        let log = |msg: &str| log_line(self.opts.progress, pb, msg);
        match &r.error {
            None => {
                log("done");
                pb.finish_with_message("done")
            }
            Some(e) => {
                let msg = format!("FAILED: {}", e.lines().next().unwrap_or(""));
                log(&msg);
                pb.abandon_with_message(msg)
            }
        }
        r
    }
}

/// summary.json and index.html; returns the page's path.
fn write_summary_and_page(out: &Path, summary: &Value) -> anyhow::Result<PathBuf> {
    let sj = out.join("summary.json");
    crate::fsutil::write_bytes_atomic(&sj, serde_json::to_string_pretty(summary)?.as_bytes())
        .with_context(|| format!("writing {}", sj.display()))?;
    let html = out.join("index.html");
    let text = page(summary).context("making index.html")?;
    crate::fsutil::write_bytes_atomic(&html, text.as_bytes())
        .with_context(|| format!("writing {}", html.display()))?;
    Ok(html)
}
