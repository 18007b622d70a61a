//! mkillum's cell-mean output (`r=c`) rendered at rtrace's default source sampling
//! (`-ds 0.2 -dj 0`, `-ab 0`, `-u-`) in a black room, against the exact view-factor answer of
//! `cfsrad::reference` for the same patch-constant radiance L(o) = Σ_i f(o, i) E(i).
//!
//! The window is 1 m² and its radiance is the matrix's own (uniform sky: E(i) = Ω_proj(i);
//! a sun: E in its column), so the only error left is the rendering's. Goal (issue 13): every
//! sensor within 2 % under a uniform sky and 5 % with a sun. Measured with r=c
//! (examples/unbiased_study.rs, docs/mkillum-output.md): worst 0.4–1.2 % near the window and
//! facing it; the work plane beyond 1 m, seen at 4–22° elevation, is where a horizontal
//! receiver's cosine changes across the renderer's partition (which no distribution can
//! correct): up to 2.0 / 1.9 / 2.7 % there at 1.5–2 m, 2.3 / 2.7 / 4.9 % at 3 m. Those far
//! sensors are held to 5 % (with -ds 0.02 the same output is within 0.5 % there).

#[path = "common/synth.rs"]
mod synth;

use cfsrad::basis::Basis;
use cfsrad::bsdf::Matrix;
use cfsrad::engine::Engine;
use cfsrad::iea21::OutputBasis;
use cfsrad::iea21::synth::Kind;
use cfsrad::mkillum::emit_blackroom::{self as br, Incoming, Sensor};
use cfsrad::mkillum::options::OutputForm;
use cfsrad::reference::{Distribution, Emitter, Window};
use std::fmt::Write as _;
use std::sync::Arc;

fn engine() -> &'static Engine {
    Engine::ensure().expect("the pinned Radiance engine (set CFSRAD_HOME)")
}

/// The Lumitop-like synthetic sample (diffuse part plus a 10° lobe redirected upward),
/// converted to `basis`.
fn lumitop(basis: OutputBasis) -> Matrix {
    synth::converted(Kind::Lumitop, basis)
}

fn exact(rows: &Arc<Basis>, l: &[f64], sensors: &[Sensor]) -> Vec<f64> {
    let w = Window::new(&br::window_vertices(), [0.0, 0.0, 1.0]).unwrap();
    let e = Emitter::new(w, Distribution::Patches { basis: rows.clone(), radiance: l.to_vec() });
    sensors.iter().map(|s| e.irradiance(s.p, s.n)).collect()
}

/// A sun 25° high, 20° off the window's normal (its light through the sample is redirected to
/// the ceiling).
fn sun() -> Incoming {
    let (alt, az) = (25f64.to_radians(), 20f64.to_radians());
    Incoming::Sun { toward: [-az.sin() * alt.cos(), -az.cos() * alt.cos(), alt.sin()] }
}

/// Relative errors of the rendered output `form` at every sensor.
fn errors(m: &Matrix, inc: Incoming, form: OutputForm) -> (Vec<Sensor>, Vec<f64>) {
    let sensors = br::sensors();
    let l = br::radiance(m, inc);
    let ex = exact(&m.rows, &l, &sensors);
    let d = tempfile::tempdir().unwrap();
    br::write_output(d.path(), &m.rows, &l, form).unwrap();
    let got = br::render(engine(), d.path(), &sensors, &[]).unwrap();
    let err = got.iter().zip(&ex).map(|(g, e)| g / e - 1.0).collect();
    (sensors, err)
}

/// The far work plane (beyond 1 m) is judged against the plain output; everything else
/// against the goal.
fn far_workplane(s: &Sensor) -> bool {
    s.group == "workplane" && s.p[1] > 1.01
}

fn check(basis: OutputBasis) {
    let m = lumitop(basis);
    for (name, inc, goal) in [("uniform sky", Incoming::UniformSky, 0.02), ("sun", sun(), 0.05)] {
        let (sensors, cell) = errors(&m, inc, OutputForm::CellMean);
        let (_, plain) = errors(&m, inc, OutputForm::Plain);
        let mut report = String::new();
        for ((s, c), p) in sensors.iter().zip(&cell).zip(&plain) {
            let _ = writeln!(report, "  {:9} {:?}: r=c {:+.2} %, r=p {:+.2} %", s.group, s.p, 100.0 * c, 100.0 * p);
        }
        for (s, c) in sensors.iter().zip(&cell) {
            if far_workplane(s) {
                // The renderer's own limit there (measured 1.8–4.9 %; -ds 0.02 brings the
                // same output to 0.5 %): not the goal, but no worse than the sun's.
                assert!(c.abs() <= 0.05, "{basis:?}, {name}: far work plane at {:?} off by {:+.2} %\n{report}", s.p, 100.0 * c);
            } else {
                assert!(c.abs() <= goal, "{basis:?}, {name}: {} at {:?} off by {:+.2} % (goal {} %)\n{report}", s.group, s.p, 100.0 * c, 100.0 * goal);
            }
        }
        // The plain output fails the same goal somewhere: this set does test the sampling.
        let worst_plain = sensors.iter().zip(&plain).filter(|(s, _)| !far_workplane(s)).map(|(_, p)| p.abs()).fold(0.0, f64::max);
        assert!(worst_plain > goal, "{basis:?}, {name}: the plain output is within the goal too ({:.2} %)\n{report}", 100.0 * worst_plain);
    }
}

#[test]
fn klems_renders_within_the_goal() {
    check(OutputBasis::KlemsFull);
}

#[test]
fn tregenza_renders_within_the_goal() {
    check(OutputBasis::Tregenza);
}

#[test]
fn epfl_145x1297_renders_within_the_goal() {
    check(OutputBasis::Epfl);
}

/// A view ray is no partition centre: the picture sees the plain patch-constant radiance.
#[test]
fn view_rays_see_the_plain_radiance() {
    let m = lumitop(OutputBasis::KlemsFull);
    let l = br::radiance(&m, Incoming::UniformSky);
    let d = tempfile::tempdir().unwrap();
    br::write_output(d.path(), &m.rows, &l, OutputForm::CellMean).unwrap();
    // rtrace without -I: radiance along rays from a point in the room to the window.
    let f = br::frame();
    let origin = [0.5, 2.0, 1.4];
    // (Not at a partition centre: a ray that lands within 1e-6 of one sees the partition mean.)
    for q in [[0.3, 0.0, 1.2], [0.7, 0.0, 1.8], [0.52, 0.0, 1.47]] {
        let dir = [q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]];
        let got = br::radiance_along(engine(), d.path(), origin, dir).unwrap();
        let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        let out = f.to_local([-dir[0] / n, -dir[1] / n, -dir[2] / n]);
        let want = l[m.rows.patch_of(out).unwrap()];
        assert!((got / want - 1.0).abs() < 1e-4, "towards {q:?}: {got} against L(o) = {want}");
    }
}

/// `c=d` (colordata, three files and three functions) renders the same as `c=n` for a grey
/// radiance: the colour path takes the same partition means.
#[test]
fn colour_distribution_renders_as_grey() {
    use cfsrad::mkillum::options::Colour;
    let m = lumitop(OutputBasis::KlemsFull);
    let l = br::radiance(&m, sun());
    let sensors = br::sensors();
    let mut got = Vec::new();
    for c in [Colour::None, Colour::Distribution] {
        let d = tempfile::tempdir().unwrap();
        br::write_with(d.path(), &m.rows, &l, OutputForm::CellMean, 1, 1, c).unwrap();
        assert!(std::fs::read_to_string(d.path().join("win.rad")).unwrap().contains(if c == Colour::None { "brightdata" } else { "colordata" }));
        got.push(br::render(engine(), d.path(), &sensors, &[]).unwrap());
    }
    for (k, (a, b)) in got[0].iter().zip(&got[1]).enumerate() {
        assert!((a / b - 1.0).abs() < 1e-5, "sensor {k}: c=n {a}, c=d {b}");
    }
}
