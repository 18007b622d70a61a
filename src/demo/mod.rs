//! `cfsrad demo`: the paper's LESO office end to end.
//!
//! A synthetic Lumitop-like sample (`cfsrad synth`) is converted with `btdf2radiance`
//! (145 × 1297, EPFL bases inline); the office (south façade, lower double glazing, upper
//! CFS as in the paper's Table 2) is lit by a CIE clear sky with sun at 12:00 CET in Lausanne
//! on the winter solstice, an equinox and the summer solstice; our mkillum turns the CFS into
//! a light source; rpict renders a view and rtrace computes sensor grids. The same office with
//! plain double glazing in the upper window is the reference.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{Value, json};

use crate::engine::Engine;
use crate::picture::{self, FalseColor, GridMap, Picture, Unit};
use crate::radiance::RenderOptions;
use crate::radiance::gensky::{Gensky, Site, SkyType};
use crate::radiance::rpict::View;
use crate::scene::{self, Grid, GridValues, MkillumSettings, Pane, Room, Scene, Window};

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

struct Settings {
    x: u32,
    y: u32,
    render: RenderOptions,
    grid: RenderOptions,
    spacing: f64,
    samples: u32,
    mkillum: RenderOptions,
}

impl Settings {
    fn new(quick: bool) -> Settings {
        let amb = |ab, ad, as_, aa, ar| RenderOptions {
            ab: Some(ab),
            ad: Some(ad),
            as_: Some(as_),
            aa: Some(aa),
            ar: Some(ar),
            lw: Some(1e-4),
            ..Default::default()
        };
        let mk = RenderOptions {
            ab: Some(0),
            ..Default::default()
        };
        if quick {
            Settings {
                x: 200,
                y: 150,
                render: amb(1, 256, 64, 0.2, 32),
                grid: amb(2, 256, 64, 0.15, 64),
                spacing: 0.5,
                samples: 500,
                mkillum: mk,
            }
        } else {
            Settings {
                x: 400,
                y: 300,
                render: amb(2, 512, 128, 0.15, 64),
                grid: amb(2, 1024, 256, 0.1, 128),
                spacing: 0.25,
                samples: 40000,
                mkillum: mk,
            }
        }
    }
}

/// The office as assumed (the paper gives only the upper window).
pub fn room() -> Room {
    Room::leso()
}

pub fn lower_window() -> Window {
    Window::new(
        "lower",
        0.1,
        3.35,
        0.8,
        2.05,
        Pane::Glass {
            transmittance: GLASS_T,
        },
    )
}

/// The paper's Table 2 upper window with the given pane.
pub fn upper_window(pane: Pane) -> Window {
    Window::new("upper", 0.1, 3.35, 2.1, 2.7, pane)
}

/// The interior view: from just inside the façade into the room (north), so that the
/// ceiling near the window, the floor's sun patches and the back wall are in view; east is
/// on the right.
pub fn view() -> View {
    View::perspective([1.725, 0.3, 1.35], [0.0, 1.0, 0.08], 95.0, 78.0)
}

pub fn sky(month: u32, day: u32) -> Gensky {
    Gensky::new(month, day, 12.0, Site::LAUSANNE, SkyType::ClearWithSun)
}

fn find_sibling(name: &str) -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot locate the running program")?;
    let file = format!("{name}{}", std::env::consts::EXE_SUFFIX);
    let dir = exe
        .parent()
        .ok_or_else(|| anyhow!("{} has no directory", exe.display()))?;
    for d in [Some(dir), dir.parent()].into_iter().flatten() {
        if d.join(&file).is_file() {
            return Ok(d.join(&file));
        }
    }
    bail!("cannot find the {name} program next to {}", exe.display())
}

fn run_tool(prog: &Path, args: &[&std::ffi::OsStr], what: &str) -> anyhow::Result<String> {
    let child = std::process::Command::new(prog)
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot run {}", prog.display()))?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    let out = child
        .wait_with_output()
        .with_context(|| format!("cannot run {}", prog.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if !out.status.success() {
        bail!("{what} failed ({}): {}", out.status, stderr.trim());
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned() + &stderr)
}

/// The synthetic sample: IEA 21 files and the converted XML.
struct Sample {
    xml: PathBuf,
    files: usize,
    tau_normal: f64,
    /// Transmittance of the column that holds each date's noon sun.
    tau_sun: Vec<Option<f64>>,
    log: String,
    error: Option<String>,
}

/// Transmittance of the column of the sun's propagation direction, in the upper window's
/// BSDF frame (x = −X, y = +Z, z = +Y; conventions.md §1).
fn tau_for_sun(file: &crate::bsdf::BsdfFile, s: [f64; 3]) -> Option<f64> {
    let c = file.component(
        crate::bsdf::Direction::TransmissionFront,
        crate::bsdf::Wavelength::Visible,
    )?;
    let v = [s[0], -s[2], -s[1]];
    let i = c.matrix.cols.patch_of(v)?;
    Some(c.matrix.hemispherical(i))
}

fn make_sample(out: &Path, suns: &[Option<[f64; 3]>]) -> Sample {
    let dir = out.join("sample");
    let data = dir.join("iea21");
    let xml = dir.join("lumitop_synthetic_145x1297.xml");
    let mut s = Sample {
        xml: xml.clone(),
        files: 0,
        tau_normal: f64::NAN,
        tau_sun: vec![None; suns.len()],
        log: String::new(),
        error: None,
    };
    let r = (|| -> anyhow::Result<()> {
        if data.exists() {
            std::fs::remove_dir_all(&data)
                .with_context(|| format!("cannot clear {}", data.display()))?;
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let cfsrad = find_sibling("cfsrad")?;
        s.log += &run_tool(
            &cfsrad,
            &[
                "synth".as_ref(),
                "--kind".as_ref(),
                "lumitop".as_ref(),
                "--sym".as_ref(),
                "3".as_ref(),
                "--out".as_ref(),
                data.as_os_str(),
            ],
            "cfsrad synth",
        )?;
        let mut files: Vec<PathBuf> = std::fs::read_dir(&data)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        files.sort();
        s.files = files.len();
        let b2r = find_sibling("btdf2radiance")?;
        let report = dir.join("conversion-report.json");
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "--report".as_ref(),
            report.as_os_str(),
            "-o".as_ref(),
            xml.as_os_str(),
        ];
        args.extend(files.iter().map(|p| p.as_os_str()));
        s.log += &run_tool(&b2r, &args, "btdf2radiance")?;
        let f = crate::bsdf::read_file(&xml)
            .with_context(|| format!("reading back {}", xml.display()))?;
        let c = f
            .component(
                crate::bsdf::Direction::TransmissionFront,
                crate::bsdf::Wavelength::Visible,
            )
            .ok_or_else(|| anyhow!("{}: no visible front transmission", xml.display()))?;
        if (c.matrix.ninc(), c.matrix.nout()) != (145, 1297) {
            bail!(
                "{}: matrix is {} × {}, expected 145 × 1297",
                xml.display(),
                c.matrix.ninc(),
                c.matrix.nout()
            );
        }
        s.tau_normal = c.matrix.hemispherical(0);
        for (k, sun) in suns.iter().enumerate() {
            s.tau_sun[k] = sun.and_then(|v| tau_for_sun(&f, v));
        }
        Ok(())
    })();
    if let Err(e) = r {
        s.error = Some(format!("{e:#}"));
    }
    s
}

/// What one (date, variant) run produced.
#[derive(Default)]
struct JobResult {
    error: Option<String>,
    picture: Option<Picture>,
    workplane: Option<GridValues>,
    ceiling: Option<GridValues>,
    floor: Option<GridValues>,
    /// Light from the sun alone sent into the room by the upper window (lm).
    sun_flux_upper: Option<f64>,
    times: Vec<(String, f64)>,
    sun_altitude: Option<f64>,
    sun_azimuth: Option<f64>,
    sun_direction: Option<[f64; 3]>,
    sun_incident_upper: Option<f64>,
}

/// The sun's luminous flux (lm) falling on the upper window from outside, from gensky's own
/// `solar` light and `sun` source: 179·L·Ω·cos(incidence)·area.
pub fn sun_on_upper_window(sky_text: &str) -> Option<f64> {
    let t: Vec<&str> = sky_text.split_whitespace().collect();
    let num = |i: usize| t.get(i).and_then(|s| s.parse::<f64>().ok());
    let l = (1..t.len()).find(|&i| t[i] == "solar" && t[i - 1] == "light")?;
    let rgb = [num(l + 4)?, num(l + 5)?, num(l + 6)?];
    let s = (1..t.len()).find(|&i| t[i] == "source" && t[i - 1] == "solar")?;
    let dir = [num(s + 5)?, num(s + 6)?, num(s + 7)?];
    let angle = num(s + 8)?;
    let norm = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    let omega = 2.0 * std::f64::consts::PI * (1.0 - (angle / 2.0).to_radians().cos());
    let w = upper_window(Pane::Open);
    let cos_i = (-dir[1] / norm).max(0.0);
    Some(picture::luminance64(rgb) * omega * cos_i * (w.x1 - w.x0) * (w.z1 - w.z0))
}

fn secs(d: Duration) -> f64 {
    (d.as_secs_f64() * 1000.0).round() / 1000.0
}

fn run_job(
    engine: &Engine,
    st: &Settings,
    work: &Path,
    month: u32,
    day: u32,
    variant: &str,
    xml: Option<&Path>,
    pb: &ProgressBar,
) -> JobResult {
    let mut r = JobResult::default();
    let res = (|| -> anyhow::Result<()> {
        let pane = |samples| match variant {
            "cfs" => match xml {
                Some(x) => Ok(Pane::Cfs {
                    xml: x.to_path_buf(),
                    settings: MkillumSettings {
                        samples,
                        ..Default::default()
                    },
                }),
                None => Err(anyhow!(
                    "no BSDF file for the CFS (the sample could not be made)"
                )),
            },
            _ => Ok(Pane::Glass {
                transmittance: GLASS_T,
            }),
        };
        let bo = scene::BuildOptions {
            mkillum: None,
            mkillum_options: st.mkillum.clone(),
        };
        let scene = Scene::new()
            .room(room())
            .window(lower_window())
            .window(upper_window(pane(st.samples)?))
            .sky(sky(month, day));
        pb.set_message(format!(
            "{variant}: scene{}",
            if variant == "cfs" { " + mkillum" } else { "" }
        ));
        let built = scene.build(engine, &work.join("scene"), &bo)?;
        for (k, d) in &built.timings {
            r.times.push((k.clone(), secs(*d)));
        }
        if let Some(s) = &built.sky {
            r.sun_altitude = s.sun_altitude;
            r.sun_azimuth = s.sun_azimuth;
            r.sun_direction = s.sun_direction;
            r.sun_incident_upper = sun_on_upper_window(&s.text);
        }
        pb.inc(1);
        pb.set_message(format!("{variant}: rpict"));
        let t = Instant::now();
        let pic = built.render(
            engine,
            &view(),
            st.x,
            st.y,
            &st.render,
            &work.join("view.hdr"),
        )?;
        r.times.push(("rpict".into(), secs(t.elapsed())));
        r.picture = Some(pic);
        pb.inc(1);
        pb.set_message(format!("{variant}: rtrace grids"));
        let t = Instant::now();
        let rm = room();
        r.workplane = Some(built.illuminance(
            engine,
            &Grid::work_plane(&rm, 0.8, st.spacing, 0.5),
            &st.grid,
        )?);
        r.ceiling =
            Some(built.illuminance(engine, &Grid::ceiling(&rm, st.spacing, 0.5), &st.grid)?);
        r.floor = Some(built.illuminance(engine, &Grid::floor(&rm, st.spacing, 0.5), &st.grid)?);
        r.times.push(("rtrace grids".into(), secs(t.elapsed())));
        pb.inc(1);
        // The sun alone: no sky glows, direct calculation only.
        pb.set_message(format!("{variant}: sun only"));
        let t = Instant::now();
        // The lower window is closed here, so all light in the room came through the upper one.
        let sun_scene = Scene::new()
            .room(room())
            .window(upper_window(pane(st.samples.min(2000))?))
            .sky(sky(month, day))
            .sun_only(true);
        let sb = sun_scene.build(engine, &work.join("sun_only"), &bo)?;
        let grids = Grid::room_surfaces(&room(), 0.05);
        r.sun_flux_upper = Some(sb.flux(
            engine,
            &grids,
            &RenderOptions {
                ab: Some(0),
                ..Default::default()
            },
        )?);
        r.times.push(("sun-only run".into(), secs(t.elapsed())));
        pb.inc(1);
        Ok(())
    })();
    if let Err(e) = res {
        r.error = Some(format!("{e:#}"));
    }
    r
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
                    let r = run_job(engine, &st, &work, m, day, VARIANTS[v].0, xml, pb);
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
        "assumptions": assumptions(&st),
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

fn assumptions(st: &Settings) -> Value {
    let r = room();
    json!([
        format!("Room (assumed; the paper gives only the upper window): {} m wide (x, west→east), {} m deep (y, façade at y = 0 facing south), {} m high.", r.width, r.depth, r.height),
        format!("Materials (assumed): ceiling white, reflectance {}; walls {}; floor grey {}; all Lambertian (Radiance plastic).", r.ceiling, r.walls, r.floor),
        format!("Lower window (assumed): x 0.1–3.35 m, z 0.8–2.05 m, double glazing as one Radiance glass surface with normal transmittance {GLASS_T}."),
        "Upper window (paper, Table 2): (0.1,0,2.7) (3.35,0,2.7) (3.35,0,2.1) (0.1,0,2.1), normal into the room.".to_string(),
        format!("CFS: `#@mkillum i=void c=d d=<xml> s={} l+ u=+Z` (the paper's settings{}), run by cfsrad's mkillum.", st.samples, if st.samples < 40000 { ", samples scaled down for --quick" } else { "" }),
        "CFS data: SYNTHETIC Lumitop-like sample (part diffuse, part redirected upward for low and middle sun, little transmission for high sun); the measured Lumitop data are not available.".to_string(),
        "Sky: CIE clear sky with sun (gensky +s) for Lausanne, 46.52° N 6.57° E, 12:00 CET (UTC+1); ground reflectance 0.2 (gensky default); sky and ground as glow sources.".to_string(),
        format!("Reference: the same office with plain double glazing (transmittance {GLASS_T}) in the upper window."),
        format!("Rendering: rpict {} × {}, {}; sensor grids: rtrace -I, {} m spacing, 0.5 m from the walls, {}.", st.x, st.y, st.render.to_args().join(" "), st.spacing, st.grid.to_args().join(" ")),
    ])
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn num(v: &Value, digits: usize) -> String {
    match v.as_f64() {
        Some(x) => format!("{x:.digits$}"),
        None => "–".into(),
    }
}

/// index.html: everything side by side.
pub fn page(s: &Value) -> String {
    let mut h = String::new();
    h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>cfsrad demo: LESO office</title>\n<style>\n";
    h +=
        "body{font-family:DejaVu Sans,Arial,sans-serif;margin:1.5em;max-width:1400px;color:#222}\n";
    h += "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:4px 8px;vertical-align:top}\n";
    h += "th{background:#eee}.err{color:#b00;font-weight:bold;white-space:pre-wrap}.warn{background:#fff3cd;padding:0.6em;border:1px solid #e0c060}\n";
    h += "img{width:100%;max-width:660px;display:block}table.pair{table-layout:fixed;width:100%}figure{margin:0}figcaption{font-size:85%;color:#555}\n</style></head><body>\n";
    h += &format!("<h1>{}</h1>\n", esc(s["title"].as_str().unwrap_or("")));
    h += "<p class=\"warn\"><b>Synthetic sample.</b> The complex fenestration system shown here is a <b>synthetic Lumitop-like</b> BTDF data set generated by <code>cfsrad synth</code>, not EPFL's measured Lumitop data. Room, materials and sky are assumptions listed below.</p>\n";
    if s["quick"].as_bool() == Some(true) {
        h += "<p><b>Quick run</b> (<code>--quick</code>): small pictures, few samples; values are noisy.</p>\n";
    }
    if s["complete"].as_bool() != Some(true) {
        h += "<p class=\"err\">Some steps failed; see the messages below.</p>\n";
    }
    let sm = &s["sample"];
    h += "<h2>The sample</h2>\n<table>";
    h += &format!(
        "<tr><th>data</th><td>{} IEA 21 files ({})</td></tr>",
        sm["files"],
        esc(sm["description"].as_str().unwrap_or(""))
    );
    h += &format!(
        "<tr><th>converted</th><td><code>{}</code>, {}</td></tr>",
        esc(sm["xml"].as_str().unwrap_or("")),
        esc(sm["matrix"].as_str().unwrap_or(""))
    );
    h += &format!(
        "<tr><th>transmittance at normal incidence</th><td>{}</td></tr>",
        num(&sm["tau_normal"], 3)
    );
    for d in s["dates"].as_array().into_iter().flatten() {
        h += &format!(
            "<tr><th>transmittance for the noon sun, {}</th><td>{}</td></tr>",
            esc(d["label"].as_str().unwrap_or("")),
            num(&d["tau_sample_for_sun"], 3)
        );
    }
    if let Some(e) = sm["error"].as_str() {
        h += &format!("<tr><th>error</th><td class=\"err\">{}</td></tr>", esc(e));
    }
    h += "</table>\n";
    h += "<h2>Results at 12:00 CET</h2>\n";
    h += &format!(
        "<p>{}.<br>{}.</p>\n",
        esc(s["share_definition"].as_str().unwrap_or("")),
        esc(s["sun_definition"].as_str().unwrap_or(""))
    );
    h += "<table><tr><th>date</th><th>sun</th><th>variant</th><th>work plane mean / min / max (lx)</th><th>uniformity</th><th>ceiling mean (lx)</th><th>ceiling share</th><th>sun through upper window (lm)</th><th>share of the sun on it</th></tr>\n";
    for d in s["dates"].as_array().into_iter().flatten() {
        for (k, (vk, _)) in VARIANTS.iter().enumerate() {
            let v = &d["variants"][vk];
            h += "<tr>";
            if k == 0 {
                h += &format!(
                    "<td rowspan=\"2\">{}</td><td rowspan=\"2\">altitude {}°, azimuth {}° (west of south)</td>",
                    esc(d["label"].as_str().unwrap_or("")),
                    num(&d["sun_altitude_deg"], 1),
                    num(&d["sun_azimuth_deg_west_of_south"], 1)
                );
            }
            h += &format!(
                "<td>{vk}</td><td>{} / {} / {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                num(&v["workplane"]["mean_lux"], 0),
                num(&v["workplane"]["min_lux"], 0),
                num(&v["workplane"]["max_lux"], 0),
                num(&v["workplane"]["uniformity"], 3),
                num(&v["ceiling"]["mean_lux"], 0),
                num(&v["ceiling_share"], 3),
                num(&v["sun_through_upper_window_lm"], 0),
                match (
                    v["sun_through_upper_window_lm"].as_f64(),
                    d["sun_on_upper_window_lm"].as_f64()
                ) {
                    (Some(a), Some(b)) if b > 0.0 => format!("{:.3}", a / b),
                    _ => "–".into(),
                }
            );
        }
    }
    h += "</table>\n";
    for d in s["dates"].as_array().into_iter().flatten() {
        h += &format!(
            "<h2>{}</h2>\n<p><code>gensky {}</code>: sun at {}° altitude, {}° west of south; {} lm of direct sun fall on the upper window from outside.</p>\n<table class=\"pair\"><tr>",
            esc(d["label"].as_str().unwrap_or("")),
            esc(d["gensky"].as_str().unwrap_or("")),
            num(&d["sun_altitude_deg"], 1),
            num(&d["sun_azimuth_deg_west_of_south"], 1),
            num(&d["sun_on_upper_window_lm"], 0)
        );
        for (vk, label) in VARIANTS {
            h += &format!("<th>{}</th>", esc(label));
            let _ = vk;
        }
        h += "</tr>\n";
        for (file, cap) in [
            (
                "png",
                "interior view from the façade into the room, east on the right (same exposure for both)",
            ),
            ("luminance_png", "luminance, false colour (cd/m²)"),
            ("workplane_png", "work-plane illuminance at 0.8 m (lux)"),
        ] {
            h += "<tr>";
            for (vk, _) in VARIANTS {
                let v = &d["variants"][vk];
                match v["files"][file].as_str() {
                    Some(f) => {
                        h += &format!(
                            "<td><figure><img src=\"{}\" alt=\"{} {}\"><figcaption>{}</figcaption></figure></td>",
                            esc(f),
                            esc(vk),
                            esc(cap),
                            esc(cap)
                        )
                    }
                    None => match v["error"].as_str() {
                        Some(e) => h += &format!("<td class=\"err\">{}</td>", esc(e)),
                        None => h += "<td>–</td>",
                    },
                }
            }
            h += "</tr>\n";
        }
        h += "<tr>";
        for (vk, _) in VARIANTS {
            let v = &d["variants"][vk];
            let times: Vec<String> = v["times_s"]
                .as_array()
                .into_iter()
                .flatten()
                .map(|t| {
                    format!(
                        "{} {:.1} s",
                        t["step"].as_str().unwrap_or(""),
                        t["seconds"].as_f64().unwrap_or(0.0)
                    )
                })
                .collect();
            let links: Vec<String> = v["files"]
                .as_object()
                .into_iter()
                .flatten()
                .filter(|(k, _)| k.ends_with("csv") || *k == "hdr")
                .map(|(k, f)| {
                    format!(
                        "<a href=\"{}\">{}</a>",
                        esc(f.as_str().unwrap_or("")),
                        esc(k)
                    )
                })
                .collect();
            h += &format!(
                "<td><small>{}<br>files: {}</small></td>",
                esc(&times.join(", ")),
                links.join(" ")
            );
        }
        h += "</tr></table>\n";
    }
    h += "<h2>Assumptions</h2>\n<ul>\n";
    for a in s["assumptions"].as_array().into_iter().flatten() {
        h += &format!("<li>{}</li>\n", esc(a.as_str().unwrap_or("")));
    }
    h += &format!(
        "</ul>\n<p><small>Engine: {}. Total time {:.1} s. Data: <a href=\"summary.json\">summary.json</a>.</small></p>\n</body></html>\n",
        esc(s["engine"].as_str().unwrap_or("")),
        s["total_seconds"].as_f64().unwrap_or(0.0)
    );
    h
}
