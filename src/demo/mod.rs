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
pub mod page;
pub mod sample;

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{Value, json};

use crate::engine::Engine;
use crate::picture::{self, FalseColor, GridMap, Unit};
use crate::run::Settings;
use crate::scene::GridValues;

use job::{JobResult, run_job};
use page::assumptions;
use sample::make_sample;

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

fn stats(g: &Option<GridValues>) -> Value {
    match g {
        Some(g) => {
            json!({"mean_lux": round1(g.mean()), "min_lux": round1(g.min()), "max_lux": round1(g.max()), "uniformity": round3(g.uniformity()), "nx": g.nx, "ny": g.ny})
        }
        None => Value::Null,
    }
}

fn round1(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}
fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// Share of light on the ceiling: mean ceiling illuminance / (mean ceiling + mean work plane).
pub fn ceiling_share(ceiling: f64, workplane: f64) -> f64 {
    if ceiling + workplane > 0.0 {
        ceiling / (ceiling + workplane)
    } else {
        0.0
    }
}

/// Progress bars draw only on a terminal; in a log (CI, `2> file`) each step gets a line.
fn log_line(progress: bool, pb: &ProgressBar, msg: &str) {
    use std::io::IsTerminal;
    if progress && !std::io::stderr().is_terminal() {
        eprintln!("cfsrad demo: {}: {msg} (t = {:.1} s)", pb.prefix(), pb.elapsed().as_secs_f64());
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
    let mp = MultiProgress::with_draw_target(if opts.progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let style = ProgressStyle::with_template(
        "{spinner} {prefix:<22} [{bar:20}] {pos}/{len} {elapsed:>4} {msg}",
    )
    .unwrap()
    .progress_chars("=> ");

    // Suns first (gensky is instant): the sample report gives τ for each noon sun.
    let suns: Vec<Option<[f64; 3]>> = DATES
        .iter()
        .map(|&(_, _, m, d)| sky(m, d).run(engine).ok().and_then(|s| s.sun_direction))
        .collect();

    let pb = mp.add(
        ProgressBar::new(2)
            .with_style(style.clone())
            .with_prefix("sample (synth+convert)"),
    );
    pb.enable_steady_tick(Duration::from_millis(200));
    let t = Instant::now();
    let sample = make_sample(&out, &suns);
    let t_sample = secs(t.elapsed());
    crate::interrupt::check()?;
    pb.set_position(2);
    let msg = match &sample.error {
        None => format!("τ(normal) = {:.3}", sample.tau_normal),
        Some(e) => format!("FAILED: {e}"),
    };
    log_line(opts.progress, &pb, &msg);
    pb.finish_with_message(msg);

    let work_root = out.join("work");
    let jobs: Vec<(usize, usize)> = (0..DATES.len())
        .flat_map(|d| (0..VARIANTS.len()).map(move |v| (d, v)))
        .collect();
    let results: Mutex<Vec<Option<JobResult>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    // popped from the end: reversed so the jobs run in the order of the bars
    let queue = Mutex::new(jobs.iter().rev().copied().collect::<Vec<_>>());
    let bars: Vec<ProgressBar> = jobs
        .iter()
        .map(|&(d, v)| {
            mp.add(
                ProgressBar::new(4)
                    .with_style(style.clone())
                    .with_prefix(format!("{} / {}", DATES[d].0, VARIANTS[v].0)),
            )
        })
        .collect();
    let xml = sample.error.is_none().then_some(sample.xml.as_path());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    if crate::interrupt::interrupted() {
                        break;
                    }
                    let Some((d, v)) = queue.lock().unwrap().pop() else {
                        break;
                    };
                    let k = jobs.iter().position(|&j| j == (d, v)).unwrap();
                    let pb = &bars[k];
                    pb.enable_steady_tick(Duration::from_millis(200));
                    let (key, _, m, day) = DATES[d];
                    let work = work_root.join(format!("{key}_{}", VARIANTS[v].0));
                    let r = run_job(engine, &st, spacing(opts.quick), &work, m, day, VARIANTS[v].0, xml, pb);
                    match &r.error {
                        None => {
                            log_line(opts.progress, pb, "done");
                            pb.finish_with_message("done")
                        }
                        Some(e) => {
                            let msg = format!("FAILED: {}", e.lines().next().unwrap_or(""));
                            log_line(opts.progress, pb, &msg);
                            pb.abandon_with_message(msg)
                        }
                    }
                    results.lock().unwrap()[k] = Some(r);
                }
            });
        }
    });
    // Ctrl-C: stop here, before any picture, grid or page is written.
    crate::interrupt::check()?;
    let results: Vec<JobResult> = results
        .into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.unwrap_or_default())
        .collect();

    let pw = mp.add(
        ProgressBar::new(DATES.len() as u64)
            .with_style(style.clone())
            .with_prefix("pictures and page"),
    );
    let mut dates_json = Vec::new();
    let mut complete = sample.error.is_none();
    for (d, &(key, label, month, day)) in DATES.iter().enumerate() {
        let rs: Vec<&JobResult> = (0..VARIANTS.len())
            .map(|v| &results[jobs.iter().position(|&j| j == (d, v)).unwrap()])
            .collect();
        // Shared exposure and scales, so the two variants compare at a glance.
        let exposure = rs
            .iter()
            .rev()
            .find_map(|r| r.picture.as_ref().map(|p| p.auto_exposure()));
        let lum: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.picture.as_ref())
            .flat_map(|p| p.luminance().into_iter().map(|v| v as f64))
            .collect();
        let lum_fc = FalseColor {
            unit: Unit::CdM2,
            decades: 3,
            title: "luminance".into(),
            ..Default::default()
        };
        let lum_scale = lum_fc.scale_for(&lum);
        let wp: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.workplane.as_ref())
            .flat_map(|g| g.values.iter().copied())
            .collect();
        let wp_fc = FalseColor {
            unit: Unit::Lux,
            decades: 3,
            title: "illuminance".into(),
            ..Default::default()
        };
        let wp_scale = wp_fc.scale_for(&wp);
        let mut vjson = serde_json::Map::new();
        for (v, r) in rs.iter().enumerate() {
            let vk = VARIANTS[v].0;
            let stem = format!("{key}_{vk}");
            let mut files = serde_json::Map::new();
            let mut err = r.error.clone();
            let mut write = || -> anyhow::Result<()> {
                if let Some(p) = &r.picture {
                    let hdr = out.join(format!("{stem}.hdr"));
                    p.write_hdr(&hdr)?;
                    p.write_png(&out.join(format!("{stem}.png")), exposure)?;
                    p.write_falsecolor_png(
                        &out.join(format!("{stem}_luminance.png")),
                        &FalseColor {
                            max: Some(lum_scale.max),
                            ..lum_fc.clone()
                        },
                    )?;
                    files.insert("hdr".into(), json!(format!("{stem}.hdr")));
                    files.insert("png".into(), json!(format!("{stem}.png")));
                    files.insert(
                        "luminance_png".into(),
                        json!(format!("{stem}_luminance.png")),
                    );
                }
                for (name, g) in [
                    ("workplane", &r.workplane),
                    ("ceiling", &r.ceiling),
                    ("floor", &r.floor),
                ] {
                    if let Some(g) = g {
                        let csv = format!("{stem}_{name}.csv");
                        g.write_csv(&out.join(&csv))?;
                        files.insert(format!("{name}_csv"), json!(csv));
                    }
                }
                if let Some(g) = &r.workplane {
                    // Row 0 of the map is the façade side; flip so the window is at the bottom.
                    let mut vals = Vec::with_capacity(g.values.len());
                    for j in (0..g.ny).rev() {
                        vals.extend_from_slice(&g.values[j * g.nx..(j + 1) * g.nx]);
                    }
                    let png = format!("{stem}_workplane.png");
                    picture::write_grid_falsecolor(
                        &out.join(&png),
                        &GridMap {
                            values: &vals,
                            nx: g.nx,
                            ny: g.ny,
                            cell: if opts.quick { 40 } else { 24 },
                            caption: Some("plan, façade (south) at the bottom, west left".into()),
                            numbers: opts.quick,
                        },
                        &FalseColor {
                            max: Some(wp_scale.max),
                            ..wp_fc.clone()
                        },
                    )?;
                    files.insert("workplane_png".into(), json!(png));
                }
                Ok(())
            };
            if let Err(e) = write() {
                err = Some(format!("writing outputs: {e:#}"));
            }
            if err.is_some() {
                complete = false;
            }
            let share = match (&r.ceiling, &r.workplane) {
                (Some(c), Some(w)) => Some(round3(ceiling_share(c.mean(), w.mean()))),
                _ => None,
            };
            vjson.insert(
                vk.into(),
                json!({
                    "label": VARIANTS[v].1,
                    "error": err,
                    "workplane": stats(&r.workplane),
                    "ceiling": stats(&r.ceiling),
                    "floor": stats(&r.floor),
                    "ceiling_share": share,
                    "sun_through_upper_window_lm": r.sun_flux_upper.map(round1),
                    "workplane_centroid_m": r.workplane.as_ref().map(|g| g.centroid().map(round3)),
                    "floor_centroid_m": r.floor.as_ref().map(|g| g.centroid().map(round3)),
                    "times_s": r.times.iter().map(|(k, t)| json!({"step": k, "seconds": t})).collect::<Vec<_>>(),
                    "files": files,
                }),
            );
        }
        let r0 = rs.iter().find(|r| r.sun_altitude.is_some());
        dates_json.push(json!({
            "key": key,
            "label": label,
            "month": month,
            "day": day,
            "time": "12:00 CET (UTC+1)",
            "gensky": sky(month, day).args().join(" "),
            "sun_altitude_deg": r0.and_then(|r| r.sun_altitude),
            "sun_azimuth_deg_west_of_south": r0.and_then(|r| r.sun_azimuth),
            "sun_direction": r0.and_then(|r| r.sun_direction),
            "tau_sample_for_sun": sample.tau_sun[d].map(round3),
            "sun_on_upper_window_lm": r0.and_then(|r| r.sun_incident_upper).map(round1),
            "exposure": exposure,
            "luminance_scale_max_cd_m2": lum_scale.max,
            "workplane_scale_max_lux": wp_scale.max,
            "variants": Value::Object(vjson),
        }));
        pw.inc(1);
    }
    let summary = json!({
        "title": "cfsrad demo: the LESO office of Kämpf & Scartezzini (CISBAT 2011)",
        "quick": opts.quick,
        "complete": complete,
        "engine": engine.version().unwrap_or_else(|e| e.to_string()),
        "sample": {
            "synthetic": true,
            "description": "Lumitop-like sample made by `cfsrad synth --kind lumitop --sym 3` (NOT measured data)",
            "files": sample.files,
            "xml": sample.xml.strip_prefix(&out).unwrap_or(&sample.xml).display().to_string(),
            "matrix": "145 × 1297 (EPFL/Tregenza Full columns × EPFL/5deg Full rows, bases inline)",
            "tau_normal": if sample.tau_normal.is_finite() { json!(round3(sample.tau_normal)) } else { Value::Null },
            "error": sample.error,
            "seconds": t_sample,
        },
        "assumptions": assumptions(&st, spacing(opts.quick)),
        "share_definition": "ceiling share = mean illuminance on the ceiling (sensors 5 mm under it, facing down) / (that + mean work-plane illuminance at 0.8 m), both from rtrace -I over the same grid",
        "sun_definition": "sun through upper window = light flux (lm) from the sun alone (sky and ground glows removed, lower window closed) landing directly (-ab 0) on floor, ceiling and walls, summed over 5 cm sensor cells",
        "dates": dates_json,
        "total_seconds": secs(t_all.elapsed()),
    });
    let sj = out.join("summary.json");
    crate::fsutil::write_bytes_atomic(&sj, serde_json::to_string_pretty(&summary)?.as_bytes())
        .with_context(|| format!("writing {}", sj.display()))?;
    let html = out.join("index.html");
    crate::fsutil::write_bytes_atomic(&html, page(&summary).as_bytes())
        .with_context(|| format!("writing {}", html.display()))?;
    log_line(opts.progress, &pw, &html.display().to_string());
    pw.finish_with_message(format!("{}", html.display()));
    Ok((summary, complete))
}

