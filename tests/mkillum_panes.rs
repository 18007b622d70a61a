//! CFS windows made of several coplanar panes, rendered from mkillum's output at rtrace's
//! default source sampling (`-ab 0 -ds 0.2 -dj 0 -u-`) in a black room, against the exact
//! view-factor answer of `cfsrad::reference` (issue 24: `r=c` was +31 % at sensors close
//! under a façade of two four-pane CFS windows).
//!
//! Goal as in tests/mkillum_unbiased.rs: every sensor within 2 % under a uniform sky, 5 %
//! with a sun. The sensors: a row 0.39 m from the glass and 0.23 m below the sill (facing
//! up), the work plane further in, sensors facing the panes.

#[path = "common/synth.rs"]
mod synth;

use cfsrad::basis::Basis;
use cfsrad::bsdf::{self, BsdfFile, Component, Direction, Material, Matrix, Wavelength};
use cfsrad::engine::Engine;
use cfsrad::iea21::OutputBasis;
use cfsrad::iea21::synth::Kind;
use cfsrad::mkillum::emit_blackroom::{self as br, Incoming, Sensor};
use cfsrad::mkillum::options::{Colour, OutputForm};
use cfsrad::radiance::RenderOptions;
use cfsrad::radiance::rtrace::{Ray, Rtrace};
use cfsrad::reference::{Distribution, Emitter, Window};
use cfsrad::scene::{BuildOptions, Scene};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use synth::converted;

type V3 = [f64; 3];

fn engine() -> &'static Engine {
    Engine::ensure().expect("the pinned Radiance engine (set CFSRAD_HOME)")
}

/// A façade rectangle (y = 0), vertices in the order that makes the normal +y (the room).
fn rect(x0: f64, x1: f64, z0: f64, z1: f64) -> [V3; 4] {
    [[x0, 0.0, z1], [x1, 0.0, z1], [x1, 0.0, z0], [x0, 0.0, z0]]
}

/// Four panes of a 2 m × 1 m window (sill at 1 m), 2 × 2 with 6 cm mullions, offset `dx`.
fn four_panes(dx: f64) -> Vec<[V3; 4]> {
    vec![
        rect(dx, dx + 0.97, 1.0, 1.47),
        rect(dx + 1.03, dx + 2.0, 1.0, 1.47),
        rect(dx, dx + 0.97, 1.53, 2.0),
        rect(dx + 1.03, dx + 2.0, 1.53, 2.0),
    ]
}

/// Sensors close under a window starting at x = `dx` (0.39 m in, 0.23 m below the sill,
/// facing up), the work plane further in, and facing the panes.
fn sensors(dx: f64) -> Vec<Sensor> {
    let mut s = Vec::new();
    for x in [0.25, 0.75, 1.0, 1.25, 1.75] {
        s.push(Sensor { group: "near", p: [dx + x, 0.39, 0.77], n: [0.0, 0.0, 1.0] });
    }
    for y in [1.0, 2.0] {
        s.push(Sensor { group: "workplane", p: [dx + 0.9, y, 0.77], n: [0.0, 0.0, 1.0] });
    }
    s.push(Sensor { group: "facing", p: [dx + 0.6, 1.0, 1.5], n: [0.0, -1.0, 0.0] });
    s
}

fn exact(rows: &Arc<Basis>, l: &[f64], panes: &[[V3; 4]], s: &Sensor) -> f64 {
    let em: Vec<Emitter> = panes
        .iter()
        .map(|p| Emitter::new(Window::new(p, [0.0, 0.0, 1.0]).unwrap(), Distribution::Patches { basis: rows.clone(), radiance: l.to_vec() }))
        .collect();
    cfsrad::reference::direct::irradiance(&em, s.p, s.n)
}

/// Relative errors and a report line per sensor.
fn judge(sensors: &[Sensor], got: &[f64], want: &[f64], goal: f64, what: &str) {
    let mut report = String::new();
    let mut bad = Vec::new();
    for ((s, g), w) in sensors.iter().zip(got).zip(want) {
        let e = g / w - 1.0;
        let _ = writeln!(report, "  {:9} {:?}: {g:.5} against {w:.5} ({:+.2} %)", s.group, s.p, 100.0 * e);
        if e.abs() > goal {
            bad.push(format!("{} at {:?}: {:+.2} %", s.group, s.p, 100.0 * e));
        }
    }
    assert!(bad.is_empty(), "{what}: beyond {} %: {}\n{report}", 100.0 * goal, bad.join("; "));
    eprintln!("figure {what}:\n{report}");
}

/// A sun 25° high, 20° off the window's normal.
fn sun() -> Incoming {
    let (alt, az) = (25f64.to_radians(), 20f64.to_radians());
    Incoming::Sun { toward: [-az.sin() * alt.cos(), -az.cos() * alt.cos(), alt.sin()] }
}

/// One window of four panes, each its own `r=c` source (the output written directly).
#[test]
fn four_coplanar_panes_render_within_the_goal() {
    let panes = four_panes(0.0);
    let ss = sensors(0.0);
    for basis in [OutputBasis::KlemsFull, OutputBasis::Epfl] {
        let m = converted(Kind::Lumitop, basis);
        for (name, inc, goal) in [("uniform sky", Incoming::UniformSky, 0.02), ("sun", sun(), 0.05)] {
            let l = br::radiance(&m, inc);
            let want: Vec<f64> = ss.iter().map(|s| exact(&m.rows, &l, &panes, s)).collect();
            let d = tempfile::tempdir().unwrap();
            br::write_panes(d.path(), &m.rows, &l, OutputForm::CellMean, &panes, Colour::None).unwrap();
            let got = br::render(engine(), d.path(), &ss, &[]).unwrap();
            judge(&ss, &got, &want, goal, &format!("{basis:?}, {name}, four panes, r=c"));
        }
    }
}

fn write_xml(path: &Path, m: Matrix) {
    let file = BsdfFile {
        material: Material { name: "synthetic".into(), manufacturer: "cfsrad test".into(), device_type: "Other".into(), thickness: Some(0.005), width: Some(1.0), height: Some(1.0) },
        components: vec![Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m }],
    };
    bsdf::write_file(path, &file, &bsdf::WriteOptions::default()).unwrap();
}

/// The mkillum input of a window: its panes as void polygons facing the room.
fn cfs_input(name: &str, xml: &Path, panes: &[[V3; 4]], form: &str) -> String {
    let mut s = format!("#@mkillum i=void c=d d={} s=16 l+ u=+Z {form}\n", xml.display());
    for (k, p) in panes.iter().enumerate() {
        let _ = writeln!(s, "void polygon {name}.{k}\n0\n0\n12");
        for v in p {
            let _ = writeln!(s, "  {} {} {}", v[0], v[1], v[2]);
        }
    }
    s
}

/// Two CFS windows of four panes each with different samples, each run through mkillum on
/// its own (as the scene and the model tool do), under a uniform sky of radiance 1 (every
/// mkillum ray sees 1: E(i) = Ω_proj(i) exactly).
#[test]
fn two_four_pane_windows_through_mkillum_give_the_exact_direct_light() {
    let d = tempfile::tempdir().unwrap();
    let kinds = [("a", Kind::Lumitop, 0.0), ("b", Kind::Lambert, 2.6)];
    let mut all = Vec::new();
    for form in ["r=c", "r=p"] {
        let mut scene = Scene::new().root(d.path()).add_text("sky", "void glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 360\n");
        let mut windows = Vec::new();
        for (name, kind, dx) in kinds {
            let m = converted(kind, OutputBasis::KlemsFull);
            let xml = d.path().join(format!("{name}.xml"));
            write_xml(&xml, m.clone());
            let panes = four_panes(dx);
            scene = scene.cfs_input(name, &cfs_input(name, &xml, &panes, form));
            windows.push((m.rows.clone(), br::radiance(&m, Incoming::UniformSky), panes));
        }
        let bo = BuildOptions { mkillum_options: RenderOptions { ab: Some(0), uncorrelated: Some(false), ..Default::default() }, ..Default::default() };
        let built = scene.build(engine(), &d.path().join(form.replace('=', "_")), &bo).unwrap_or_else(|e| panic!("{e}"));
        let ss: Vec<Sensor> = sensors(0.0).into_iter().chain(sensors(2.6)).collect();
        let rays: Vec<Ray> = ss.iter().map(|s| Ray::new(s.p, s.n)).collect();
        let mut rt = Rtrace::new(&built.octree).options(RenderOptions { ab: Some(0), uncorrelated: Some(false), ..Default::default() }).irradiance(true).cwd(&built.dir);
        for s in &built.search {
            rt = rt.search(s.clone());
        }
        let got: Vec<f64> = rt.run(engine(), &rays).unwrap().iter().map(|c| 0.265 * c[0] as f64 + 0.670 * c[1] as f64 + 0.065 * c[2] as f64).collect();
        let want: Vec<f64> = ss.iter().map(|s| windows.iter().map(|(rows, l, p)| exact(rows, l, p, s)).sum()).collect();
        all.push((form, ss, got, want));
    }
    for (form, ss, got, want) in &all {
        // The plain output's own sampling bias near the window (tests/mkillum_unbiased.rs) is
        // not this test's subject: r=p is held to 10 %, r=c to the goal.
        let goal = if *form == "r=c" { 0.02 } else { 0.10 };
        judge(ss, got, want, goal, &format!("two four-pane windows, uniform sky, {form}"));
    }
}
