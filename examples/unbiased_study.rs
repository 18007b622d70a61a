//! Study of mkillum's output forms (docs/mkillum-output.md).
//!
//! `cargo run --release --example unbiased_study -- direct [lumitop|clear|lambert|flat]
//! [rtrace options]`: black-room sensors (src/mkillum/emit_blackroom.rs) against the exact
//! view-factor answer (`cfsrad::reference`), per basis, uniform sky and sun, for r=p and r=c,
//! at rtrace's default source sampling (plus the options given). `TILES=NUxNV` cuts the window
//! into that many sources.
//!
//! `cargo run --release --example unbiased_study -- office [epfl|klems|tregenza] [AD] [PX]
//! [forms..]`: the demo office with the CFS upper window, mkillum once per form, then rtrace
//! `-ab 7 -ad AD` (`AB=n` to change) on 55 work-plane sensors and a PX × PX rpict picture,
//! CPU seconds of each, as ratios to the first form (default r=p r=c). A form `r=c/N` cuts
//! the upper window into N horizontal strips, each its own r=c source (the grazing far
//! work plane's fix, docs/mkillum-output.md).

use cfsrad::engine::Engine;
use cfsrad::iea21::synth::{self, Kind, SynthParams};
use cfsrad::iea21::{self, ConvertOptions, OutputBasis, ReadOptions};
use cfsrad::mkillum::emit_blackroom::{self as br, Incoming};
use cfsrad::mkillum::options::OutputForm;
use std::fmt::Write as _;

fn synth_matrix(kind: Kind, basis: OutputBasis) -> anyhow::Result<cfsrad::bsdf::Matrix> {
    let params = SynthParams::default();
    let mut files = Vec::new();
    for inc in synth::incidences_for(0) {
        let data = synth::samples(kind, &params, inc.theta1, inc.phi1)?;
        let mut t = format!("#theta_1: {}\n#phi_1: {}\n#Isym = 0\n", inc.theta1, inc.phi1);
        for (p2, t2, v) in data {
            let _ = writeln!(t, "{p2}\t{t2}\t{v:e}");
        }
        files.push(iea21::reader::parse(t.as_bytes(), "synthetic", &ReadOptions { clamp_negative: false })?);
    }
    let (f, _) = iea21::convert_measured(&files, &ConvertOptions { basis, ..Default::default() })?;
    Ok(f.components[0].matrix.clone())
}

fn direct(args: &[String]) -> anyhow::Result<()> {
    let engine = Engine::ensure()?;
    let kind = match args.first().map(String::as_str) {
        Some("clear") => Kind::Clear,
        Some("lambert") => Kind::Lambert,
        _ => Kind::Lumitop,
    };
    let extra: Vec<&str> = args.iter().skip(1).map(String::as_str).collect();
    let sensors = br::sensors();
    // A winter-noon sun 25° high, 20° east of the normal.
    let (alt, az) = (25f64.to_radians(), 20f64.to_radians());
    let sun = [-az.sin() * alt.cos(), -az.cos() * alt.cos(), alt.sin()];
    for basis in [OutputBasis::KlemsFull, OutputBasis::Tregenza, OutputBasis::Epfl] {
        let m = synth_matrix(kind, basis)?;
        for (iname, inc) in [("uniform", Incoming::UniformSky), ("sun", Incoming::Sun { toward: sun })] {
            let l = if args.first().map(String::as_str) == Some("flat") { vec![1.0; m.nout()] } else { br::radiance(&m, inc) };
            let win = cfsrad::reference::Window::new(&br::window_vertices(), [0.0, 0.0, 1.0])?;
            let em = cfsrad::reference::Emitter::new(win, cfsrad::reference::Distribution::Patches { basis: m.rows.clone(), radiance: l.clone() });
            let ex: Vec<f64> = sensors.iter().map(|s| em.irradiance(s.p, s.n)).collect();
            for (fname, form) in [("r=p", OutputForm::Plain), ("r=c", OutputForm::CellMean)] {
                let d = tempfile::tempdir()?;
                let (nu, nv) = std::env::var("TILES").ok().and_then(|t| t.split_once('x').map(|(a, b)| (a.parse().unwrap(), b.parse().unwrap()))).unwrap_or((1, 1));
                br::write_tiled(d.path(), &m.rows, &l, form, nu, nv)?;
                let t0 = std::time::Instant::now();
                let got = br::render(engine, d.path(), &sensors, &extra)?;
                let dt = t0.elapsed().as_secs_f64();
                let mut worst: f64 = 0.0;
                let mut line = String::new();
                for ((s, g), e) in sensors.iter().zip(&got).zip(&ex) {
                    let r = if *e > 1e-9 { g / e - 1.0 } else { 0.0 };
                    if *e > 1e-3 * ex.iter().cloned().fold(0.0, f64::max) {
                        worst = worst.max(r.abs());
                    }
                    let _ = write!(line, " {}{:+.1}", &s.group[..1], 100.0 * r);
                }
                println!("{:?} {iname:8} {fname}: worst {:5.1} %  ({dt:.2} s)\n   {line}", basis, 100.0 * worst);
            }
        }
    }
    Ok(())
}

/// The demo office (upper window a CFS, lower window glass, a clear sky with sun): mkillum
/// once per output form, then rtrace -ab 7 on 55 work-plane sensors and an rpict picture,
/// timed in the same run.
/// CPU seconds (user + system) used by finished children so far: the machine is shared, so
/// wall time says little.
fn child_cpu() -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

fn office(args: &[String]) -> anyhow::Result<()> {
    use cfsrad::bsdf::{self, BsdfFile, Component, Direction, Material, Wavelength};
    use cfsrad::radiance::RenderOptions;
    use cfsrad::scene::{BuildOptions, Grid, MkillumSettings, Pane, Scene};
    let engine = Engine::ensure()?;
    let basis = match args.first().map(String::as_str) {
        Some("klems") => OutputBasis::KlemsFull,
        Some("tregenza") => OutputBasis::Tregenza,
        _ => OutputBasis::Epfl,
    };
    let ad: u32 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1024);
    let px: u32 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(128);
    let forms: Vec<String> = if args.len() > 3 { args[3..].to_vec() } else { vec!["r=p".into(), "r=c".into()] };
    let work = tempfile::tempdir()?;
    let xml = work.path().join("lumitop.xml");
    let m = synth_matrix(Kind::Lumitop, basis)?;
    let file = BsdfFile {
        material: Material { name: "Lumitop-like (synthetic)".into(), manufacturer: "cfsrad study".into(), device_type: "Other".into(), thickness: Some(0.005), width: Some(1.0), height: Some(1.0) },
        components: vec![Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m }],
    };
    bsdf::write_file(&xml, &file, &bsdf::WriteOptions::default())?;
    let room = cfsrad::demo::room();
    let grid = Grid::work_plane(&room, 0.8, 0.5, 0.25);
    let ab: u32 = std::env::var("AB").ok().and_then(|v| v.parse().ok()).unwrap_or(7);
    let opts = RenderOptions { ab: Some(ab), ad: Some(ad), uncorrelated: Some(false), ..Default::default() };
    eprintln!("office, {basis:?}, Lumitop-like, -ab {ab} -ad {ad}, {} sensors, picture {px}x{px}", grid.nx * grid.ny);
    let mut base = None;
    for form in &forms {
        let (f, strips) = match form.split_once('/') {
            Some((f, n)) => (f.to_string(), n.parse::<usize>().map_err(|_| anyhow::anyhow!("form {form}: expected r=c/N with N strips"))?),
            None => (form.clone(), 1),
        };
        let settings = MkillumSettings { samples: 2000, extra: vec![f], ..Default::default() };
        let mut scene = Scene::new().room(room.clone()).window(cfsrad::demo::lower_window()).sky(cfsrad::demo::sky(12, 21));
        let up = cfsrad::demo::upper_window(Pane::Cfs { xml: xml.clone(), settings });
        let h = (up.z1 - up.z0) / strips as f64;
        for k in 0..strips {
            let mut w = up.clone();
            if strips > 1 {
                w.name = format!("upper{k}");
                w.z0 = up.z0 + k as f64 * h;
                w.z1 = up.z0 + (k + 1) as f64 * h;
            }
            scene = scene.window(w);
        }
        let dir = work.path().join(form.replace(['=', '/'], "_"));
        let built = scene.build(engine, &dir, &BuildOptions { mkillum_options: RenderOptions { ab: Some(1), uncorrelated: Some(false), ..Default::default() }, ..Default::default() })?;
        let t0 = child_cpu();
        let v = built.illuminance(engine, &grid, &opts)?;
        let ts = child_cpu() - t0;
        let t1 = child_cpu();
        if px > 0 {
            built.render(engine, &cfsrad::demo::view(), px, px, &opts, &dir.join("view.hdr"))?;
        }
        let tp = (child_cpu() - t1).max(1e-3);
        let (b_s, b_p) = *base.get_or_insert((ts, tp));
        eprintln!("{form:6} sensors {ts:7.1} s cpu ({:.2}x)  picture {tp:7.1} s ({:.2}x)  total {:.2}x   mean {:.1} lx", ts / b_s, tp / b_p, (ts + tp) / (b_s + b_p), v.mean());
    }
    Ok(())
}

/// Panes of one façade window (x 0–2 m, z 1–2 m): `row` four side by side, `grid` 2 × 2,
/// both with 6 cm mullions; `touch` 2 × 2 without mullions.
fn panes(layout: &str) -> Vec<[[f64; 3]; 4]> {
    let rect = |x0: f64, x1: f64, z0: f64, z1: f64| [[x0, 0.0, z1], [x1, 0.0, z1], [x1, 0.0, z0], [x0, 0.0, z0]];
    match layout {
        "row" => (0..4).map(|k| rect(0.5 * k as f64 + 0.03, 0.5 * (k + 1) as f64 - 0.03, 1.0, 2.0)).collect(),
        "touch" => vec![rect(0.0, 1.0, 1.0, 1.5), rect(1.0, 2.0, 1.0, 1.5), rect(0.0, 1.0, 1.5, 2.0), rect(1.0, 2.0, 1.5, 2.0)],
        _ => vec![rect(0.0, 0.97, 1.0, 1.47), rect(1.03, 2.0, 1.0, 1.47), rect(0.0, 0.97, 1.53, 2.0), rect(1.03, 2.0, 1.53, 2.0)],
    }
}

/// Sensors close under the panes (0.39 m in, 0.23 m below the sill, facing up), further in,
/// and facing the window.
fn pane_sensors() -> Vec<br::Sensor> {
    let mut s = Vec::new();
    for x in [0.25, 0.75, 1.0, 1.25, 1.75] {
        s.push(br::Sensor { group: "near", p: [x, 0.39, 0.77], n: [0.0, 0.0, 1.0] });
    }
    for y in [1.0, 2.0] {
        s.push(br::Sensor { group: "workplane", p: [0.9, y, 0.77], n: [0.0, 0.0, 1.0] });
    }
    s.push(br::Sensor { group: "facing", p: [0.6, 1.0, 1.5], n: [0.0, -1.0, 0.0] });
    s
}

/// `panes [row|grid|touch] [rtrace options]`: the panes, each its own source, r=p and r=c
/// against the exact answer (sum over the panes), per basis, uniform sky and sun.
fn panes_study(args: &[String]) -> anyhow::Result<()> {
    use cfsrad::mkillum::options::Colour;
    let engine = Engine::ensure()?;
    let layout = args.first().map(String::as_str).unwrap_or("grid");
    let extra: Vec<&str> = args.iter().skip(1).map(String::as_str).collect();
    let ps = panes(layout);
    let sensors = pane_sensors();
    let (alt, az) = (25f64.to_radians(), 20f64.to_radians());
    let sun = [-az.sin() * alt.cos(), -az.cos() * alt.cos(), alt.sin()];
    for basis in [OutputBasis::KlemsFull, OutputBasis::Epfl] {
        let m = synth_matrix(Kind::Lumitop, basis)?;
        for (iname, inc) in [("uniform", Incoming::UniformSky), ("sun", Incoming::Sun { toward: sun })] {
            let l = br::radiance(&m, inc);
            let mut ems = Vec::new();
            for p in &ps {
                let win = cfsrad::reference::Window::new(p, [0.0, 0.0, 1.0])?;
                ems.push(cfsrad::reference::Emitter::new(win, cfsrad::reference::Distribution::Patches { basis: m.rows.clone(), radiance: l.clone() }));
            }
            let ex: Vec<f64> = sensors.iter().map(|s| cfsrad::reference::direct::irradiance(&ems, s.p, s.n)).collect();
            for (fname, form) in [("r=p", OutputForm::Plain), ("r=c", OutputForm::CellMean)] {
                let d = tempfile::tempdir()?;
                br::write_panes(d.path(), &m.rows, &l, form, &ps, Colour::None)?;
                let got = br::render(engine, d.path(), &sensors, &extra)?;
                let mut line = String::new();
                for ((s, g), e) in sensors.iter().zip(&got).zip(&ex) {
                    let _ = write!(line, " {}{:+.1}", &s.group[..1], 100.0 * (g / e - 1.0));
                }
                println!("{layout} {basis:?} {iname:8} {fname}:{line}");
            }
        }
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("direct") => direct(&args[1..]),
        Some("office") => office(&args[1..]),
        Some("panes") => panes_study(&args[1..]),
        _ => anyhow::bail!("usage: unbiased_study direct [lumitop|clear|lambert] [rtrace options] | office"),
    }
}
