//! `cfsrad run`: one moment in a model the test writes, checked against physics — the exact
//! view-factor answer (`cfsrad::reference::direct`) in black rooms, units, additivity of
//! windows, room side, shading and furniture — and its outputs (whole or nothing).
//!
//! Black rooms (every surface `plastic 0`), a uniform sky (a `glow` of radiance 1 over the
//! whole sphere) and rtrace -ab 0: the light at a sensor is the CFS windows' direct light
//! only. A clear pane (diagonal Klems, τ = 0.8) under that sky sends L(o) = τ in every
//! direction (f(o,o)·E(o) = τ/Ω(o) · Ω(o)), so the exact answer is a Lambertian emitter of
//! radiance τ over each polygon.
//!
//! Tolerances. Against the exact answer: docs/mkillum-output.md's for mkillum's `r=c` output
//! at rtrace's default source sampling (`-ds 0.2`, `-u-`): 2 % at every sensor under a
//! uniform sky, 5 % on the work plane farther than 1 m from the window (the renderer's
//! partition). Between runs of the same physics (two windows, feet/metres, reversed
//! polygons): the -u- noise measured on these scenes (figures at each test).

use std::path::{Path, PathBuf};

use cfsrad::engine::Engine;
use cfsrad::model::Model;
use cfsrad::radiance::RenderOptions;
use cfsrad::reference::{Distribution, Emitter, Window};
use cfsrad::run::{self, Method, Options, Settings};

const TAU: f64 = 0.8;
/// The tolerance for a work plane that sees a façade window at grazing angles (far from it, or
/// close under its sill) at rtrace's -ds 0.2: the renderer judges a partition's cosine at its
/// centre (docs/mkillum-output.md: +4.5 % far; +2.2 % measured here 0.5 m from the façade,
/// 0.2 m under the sill; issue 24 is the work to bring both under 2 %).
const FAR_TOL: f64 = 0.05;

fn engine() -> &'static Engine {
    Engine::ensure().expect("the pinned Radiance engine")
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// A clear pane in Klems Full (a diagonal matrix, conventions.md §4).
fn clear_xml(dir: &Path) {
    let k = cfsrad::basis::standard(cfsrad::basis::KLEMS_FULL);
    let mut m = cfsrad::bsdf::Matrix::zeros(k.clone(), k.clone());
    for i in 0..k.len() {
        m.set(i, i, TAU / k.proj_solid_angle(i));
    }
    let c = cfsrad::bsdf::Component { direction: cfsrad::bsdf::Direction::TransmissionFront, wavelength: cfsrad::bsdf::Wavelength::Visible, matrix: m };
    let file = cfsrad::bsdf::BsdfFile { components: vec![c], ..Default::default() };
    cfsrad::bsdf::write_file(&dir.join("clear.xml"), &file, &Default::default()).unwrap();
}

type Rect = [[f64; 3]; 4];

fn poly(m: &str, name: &str, v: &[[f64; 3]]) -> String {
    let mut s = format!("{m} polygon {name}\n0\n0\n{}\n", v.len() * 3);
    for p in v {
        s += &format!("  {} {} {}\n", p[0], p[1], p[2]);
    }
    s
}

/// The rectangle [0,a]×[0,b] cut around `holes` ((a0, a1, b0, b1) each): the cells of the grid
/// their edges make that no hole covers, mapped to 3D by `at`.
fn cut(a: f64, b: f64, holes: &[[f64; 4]], at: &dyn Fn(f64, f64) -> [f64; 3]) -> Vec<Rect> {
    let mut xa = vec![0.0, a];
    let mut xb = vec![0.0, b];
    for h in holes {
        xa.extend([h[0], h[1]]);
        xb.extend([h[2], h[3]]);
    }
    for v in [&mut xa, &mut xb] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let mut out = Vec::new();
    for i in 0..xa.len() - 1 {
        for j in 0..xb.len() - 1 {
            let (ca, cb) = ((xa[i] + xa[i + 1]) / 2.0, (xb[j] + xb[j + 1]) / 2.0);
            if holes.iter().any(|h| ca > h[0] && ca < h[1] && cb > h[2] && cb < h[3]) {
                continue;
            }
            out.push([at(xa[i], xb[j]), at(xa[i + 1], xb[j]), at(xa[i + 1], xb[j + 1]), at(xa[i], xb[j + 1])]);
        }
    }
    out
}

/// A black room W × D × H (metres, times `s` model units per metre) with openings in the façade
/// (y = 0: x0, x1, z0, z1) and in the ceiling (x0, x1, y0, y1).
fn black_room(dir: &Path, s: f64, facade: &[[f64; 4]], roof: &[[f64; 4]]) {
    let (w, d, h) = (4.0, 5.0, 3.0);
    let sc = |p: [f64; 3]| [p[0] * s, p[1] * s, p[2] * s];
    let mut t = String::from("void plastic black\n0\n0\n5 0 0 0 0 0\n\n");
    let mut add = |name: &str, r: Vec<Rect>| {
        for (k, q) in r.iter().enumerate() {
            t += &poly("black", &format!("{name}.{k}"), &q.map(sc));
        }
    };
    add("facade", cut(w, h, facade, &|x, z| [x, 0.0, z]));
    add("ceiling", cut(w, d, roof, &|x, y| [x, y, h]));
    add("floor", cut(w, d, &[], &|x, y| [x, y, 0.0]));
    add("back", cut(w, h, &[], &|x, z| [x, d, z]));
    add("west", cut(d, h, &[], &|y, z| [0.0, y, z]));
    add("east", cut(d, h, &[], &|y, z| [w, y, z]));
    write(dir, "room.rad", &t);
    write(dir, "sky.rad", "void glow white_glow\n0\n0\n4 1 1 1 0\n\nwhite_glow source sky\n0\n0\n4 0 0 1 360\n");
    clear_xml(dir);
}

/// A façade window's rectangle (metres), vertices in `order` (true: normal into the room, +y).
fn facade_rect(h: [f64; 4], into_room: bool) -> Vec<[f64; 3]> {
    let v = vec![[h[0], 0.0, h[3]], [h[1], 0.0, h[3]], [h[1], 0.0, h[2]], [h[0], 0.0, h[2]]];
    if into_room { v } else { v.into_iter().rev().collect() }
}

fn scaled(v: &[[f64; 3]], s: f64) -> Vec<[f64; 3]> {
    v.iter().map(|p| [p[0] * s, p[1] * s, p[2] * s]).collect()
}

/// A `[[window]]`: name, polygons (metres), up.
type WindowSpec<'a> = (&'a str, Vec<Vec<[f64; 3]>>, &'a str);

/// `[[window]]` entries (name, polygons in metres, up), written to `<name>.rad`.
fn model_toml(dir: &Path, units: &str, s: f64, windows: &[WindowSpec], grids: &str, extra_scene: &[&str]) -> PathBuf {
    let mut scene = vec!["\"room.rad\"".to_string()];
    scene.extend(extra_scene.iter().map(|f| format!("\"{f}\"")));
    let mut t = format!("[model]\nname = \"t\"\nunits = \"{units}\"\nmaterials = []\nscene = [{}]\n\n", scene.join(", "));
    for (name, polys, up) in windows {
        let text: String = polys.iter().enumerate().map(|(k, p)| poly("void", &format!("{name}_{k}"), &scaled(p, s)) + "\n").collect();
        write(dir, &format!("{name}.rad"), &text);
        t += &format!("[[window]]\nname = \"{name}\"\nfile = \"{name}.rad\"\nbsdf = \"clear.xml\"\nup = \"{up}\"\n\n");
    }
    t += grids;
    let p = dir.join("cfsrad.toml");
    write(dir, "cfsrad.toml", &t);
    p
}

/// A `.pts` grid (metres × s) named `name` at height z facing `n`, over x 0.5..3.5, y 0.5..4.5.
fn pts_grid(dir: &Path, name: &str, s: f64, z: f64, n: [f64; 3]) -> String {
    let mut t = String::new();
    for j in 0..5 {
        for i in 0..4 {
            let (x, y) = (0.5 + i as f64, 0.5 + j as f64);
            t += &format!("{} {} {} {} {} {}\n", x * s, y * s, z * s, n[0], n[1], n[2]);
        }
    }
    write(dir, &format!("{name}.pts"), &t);
    format!("[[grid]]\nname = \"{name}\"\nfile = \"{name}.pts\"\n\n")
}

/// The direct light only (-ab 0), mkillum's `r=c` output, few samples (a uniform sky needs
/// none: every sample sees radiance 1).
fn black_room_options() -> Options {
    let mut st = Settings::new(true);
    st.grid = RenderOptions { ab: Some(0), ..Default::default() };
    st.mkillum.samples = 64;
    st.mkillum.extra = vec!["r=c".into()];
    Options { method: Method::Mkillum, settings: st, variants: vec![] }
}

/// Runs the model's moment under `dir/sky.rad`; lux per grid.
fn run_model(toml: &Path, opts: &Options) -> Vec<(String, Vec<[f64; 6]>, Vec<f64>)> {
    let mut m = Model::load(toml).unwrap_or_else(|e| panic!("{e}"));
    let root = toml.parent().unwrap();
    let sky = run::sky::from_file(&root.join("sky.rad")).unwrap();
    let work = tempfile::tempdir().unwrap();
    let r = run::compute(engine(), &mut m, &sky, opts, work.path(), &|_| {}).unwrap_or_else(|e| panic!("{e:#}"));
    r.grids.into_iter().map(|g| (g.name, g.sensors, g.lux)).collect()
}

/// The exact direct light (lux) of Lambertian panes of radiance τ (sky radiance 1).
fn exact(panes: &[Vec<[f64; 3]>], up: [f64; 3], sensors: &[[f64; 6]]) -> Vec<f64> {
    let em: Vec<Emitter> = panes.iter().map(|p| Emitter::new(Window::new(p, up).unwrap(), Distribution::Lambertian(TAU))).collect();
    sensors.iter().map(|s| 179.0 * cfsrad::reference::direct::irradiance(&em, [s[0], s[1], s[2]], [s[3], s[4], s[5]])).collect()
}

fn check_exact(what: &str, got: &[f64], want: &[f64], sensors: &[[f64; 6]], far: &dyn Fn(&[f64; 6]) -> bool) {
    let mut report = String::new();
    let mut worst = 0.0f64;
    for ((g, w), s) in got.iter().zip(want).zip(sensors) {
        let e = g / w - 1.0;
        report += &format!("  {:?}: {g:.2} lx, exact {w:.2} lx ({:+.2} %)\n", &s[..3], 100.0 * e);
        let tol = if far(s) { FAR_TOL } else { 0.02 };
        assert!(e.abs() <= tol, "{what}: sensor {:?} off by {:+.2} % (tolerance {} %)\n{report}", &s[..3], 100.0 * e, 100.0 * tol);
        worst = worst.max(e.abs());
    }
    eprintln!("figure {what}: worst {:.2} %\n{report}", 100.0 * worst);
}

/// Reversed room polygon: the exact answer needs the vertices so the normal faces the room.
fn facing(v: &[[f64; 3]], n: [f64; 3]) -> Vec<[f64; 3]> {
    let e1 = [v[1][0] - v[0][0], v[1][1] - v[0][1], v[1][2] - v[0][2]];
    let e2 = [v[2][0] - v[1][0], v[2][1] - v[1][1], v[2][2] - v[1][2]];
    let c = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    if c[0] * n[0] + c[1] * n[1] + c[2] * n[2] >= 0.0 { v.to_vec() } else { v.iter().rev().copied().collect() }
}

const SOUTH: [f64; 4] = [1.0, 3.0, 1.0, 2.0];

fn work_plane(s: &[f64; 6]) -> bool {
    s[5] > 0.5
}

#[test]
fn a_facade_cfs_in_a_black_room_gives_the_exact_direct_light() {
    let d = tempfile::tempdir().unwrap();
    black_room(d.path(), 1.0, &[SOUTH], &[]);
    let grids = pts_grid(d.path(), "wp", 1.0, 0.8, [0.0, 0.0, 1.0]) + &pts_grid(d.path(), "back", 1.0, 1.5, [0.0, -1.0, 0.0]);
    let toml = model_toml(d.path(), "m", 1.0, &[("south", vec![facade_rect(SOUTH, false)], "+Z")], &grids, &[]);
    let r = run_model(&toml, &black_room_options());
    let pane = facing(&facade_rect(SOUTH, true), [0.0, 1.0, 0.0]);
    for (name, sensors, lux) in &r {
        let want = exact(std::slice::from_ref(&pane), [0.0, 0.0, 1.0], sensors);
        check_exact(&format!("facade {name}"), lux, &want, sensors, &work_plane);
    }
}

#[test]
fn a_roof_window_of_three_polygons_gives_the_exact_direct_light() {
    let d = tempfile::tempdir().unwrap();
    // Three panes side by side in the ceiling, each 0.6 × 1.2 m.
    let panes: Vec<[f64; 4]> = (0..3).map(|k| [1.0 + 0.6 * k as f64, 1.6 + 0.6 * k as f64, 2.0, 3.2]).collect();
    black_room(d.path(), 1.0, &[], &panes);
    let rect = |h: &[f64; 4]| vec![[h[0], h[2], 3.0], [h[1], h[2], 3.0], [h[1], h[3], 3.0], [h[0], h[3], 3.0]];
    let polys: Vec<Vec<[f64; 3]>> = panes.iter().map(rect).collect();
    let grids = pts_grid(d.path(), "wp", 1.0, 0.8, [0.0, 0.0, 1.0]);
    let toml = model_toml(d.path(), "m", 1.0, &[("roof", polys.clone(), "+Y")], &grids, &[]);
    let r = run_model(&toml, &black_room_options());
    let down: Vec<Vec<[f64; 3]>> = polys.iter().map(|p| facing(p, [0.0, 0.0, -1.0])).collect();
    let want = exact(&down, [0.0, 1.0, 0.0], &r[0].1);
    // The work plane 2.2 m under the roof is its near field (seen within 60° of the normal).
    check_exact("roof, 3 polygons", &r[0].2, &want, &r[0].1, &|_| false);
}

/// Mean of the relative differences |a/b − 1| and their worst.
fn rel(a: &[f64], b: &[f64]) -> (f64, f64) {
    let e: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x / y - 1.0).abs()).collect();
    (e.iter().sum::<f64>() / e.len() as f64, e.iter().copied().fold(0.0, f64::max))
}

#[test]
fn a_model_in_feet_gives_the_lux_of_the_same_model_in_metres() {
    let s = 1.0 / 0.3048;
    let mut lux = Vec::new();
    for (units, scale) in [("m", 1.0), ("ft", s)] {
        let d = tempfile::tempdir().unwrap();
        black_room(d.path(), scale, &[SOUTH], &[]);
        // The floor grid from a surface: 0.8 m up, 1 m spacing, in model units.
        write(d.path(), "floor.rad", &poly("void", "f", &scaled(&[[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.0, 5.0, 0.0], [0.0, 5.0, 0.0]], scale)));
        let grids = format!("[[grid]]\nname = \"floor\"\nsurface = \"floor.rad\"\nheight = {}\nspacing = {}\n", 0.8 * scale, scale);
        let toml = model_toml(d.path(), units, scale, &[("south", vec![facade_rect(SOUTH, true)], "+Z")], &grids, &[]);
        let r = run_model(&toml, &black_room_options());
        assert_eq!(r[0].1.len(), 20, "{units}: 4 × 5 sensors on the floor");
        for (a, b) in r[0].1.iter().zip(lux.first().map(|(s, _): &(Vec<[f64; 6]>, Vec<f64>)| s.clone()).unwrap_or_else(|| r[0].1.clone()).iter()) {
            let p = if units == "ft" { [b[0] * s, b[1] * s, b[2] * s] } else { [b[0], b[1], b[2]] };
            assert!((0..3).all(|k| (a[k] - p[k]).abs() < 1e-6 * s), "{units}: sensor {a:?} vs {p:?}");
        }
        lux.push((r[0].1.clone(), r[0].2.clone()));
    }
    let (mean, worst) = rel(&lux[1].1, &lux[0].1);
    eprintln!("figure feet/metres: mean {:.4} %, worst {:.4} %", 100.0 * mean, 100.0 * worst);
    // The same octree up to scale, the same rays: only float rounding differs.
    assert!(worst < 1e-3, "feet vs metres: mean {:.4} %, worst {:.4} %", 100.0 * mean, 100.0 * worst);
}

#[test]
fn a_window_polygon_facing_in_or_out_gives_the_same_lux() {
    let mut lux = Vec::new();
    for into_room in [true, false] {
        let d = tempfile::tempdir().unwrap();
        black_room(d.path(), 1.0, &[SOUTH], &[]);
        let grids = pts_grid(d.path(), "wp", 1.0, 0.8, [0.0, 0.0, 1.0]);
        let toml = model_toml(d.path(), "m", 1.0, &[("south", vec![facade_rect(SOUTH, into_room)], "+Z")], &grids, &[]);
        lux.push(run_model(&toml, &black_room_options()).remove(0).2);
    }
    let (mean, worst) = rel(&lux[1], &lux[0]);
    eprintln!("figure facing in/out: mean {:.4} %, worst {:.4} %", 100.0 * mean, 100.0 * worst);
    assert!(worst < 1e-3, "polygon facing in vs out: mean {:.4} %, worst {:.4} %", 100.0 * mean, 100.0 * worst);
}

#[test]
fn two_identical_cfs_windows_give_twice_one_windows_light() {
    let (a, b) = ([0.5, 1.5, 1.0, 2.0], [2.5, 3.5, 1.0, 2.0]);
    let mut runs = Vec::new();
    for wins in [vec![("a", a)], vec![("b", b)], vec![("a", a), ("b", b)]] {
        let d = tempfile::tempdir().unwrap();
        // A window left out is a black wall (its opening closed).
        let holes: Vec<[f64; 4]> = wins.iter().map(|w| w.1).collect();
        black_room(d.path(), 1.0, &holes, &[]);
        let grids = pts_grid(d.path(), "wp", 1.0, 0.8, [0.0, 0.0, 1.0]);
        let ws: Vec<WindowSpec> = wins.iter().map(|(n, h)| (*n, vec![facade_rect(*h, true)], "+Z")).collect();
        let toml = model_toml(d.path(), "m", 1.0, &ws, &grids, &[]);
        runs.push(run_model(&toml, &black_room_options()).remove(0));
    }
    let (ea, eb, both) = (&runs[0].2, &runs[1].2, &runs[2].2);
    let sum: Vec<f64> = ea.iter().zip(eb).map(|(x, y)| x + y).collect();
    let (mean, worst) = rel(both, &sum);
    // The grid is symmetric about x = 2 (the windows' mirror line): sensor (x, y) of b's run
    // sees what (4 − x, y) sees of a's.
    let mirror: Vec<f64> = (0..20).map(|k| eb[(k / 4) * 4 + 3 - k % 4]).collect();
    let (mmean, mworst) = rel(&mirror, ea);
    let mean_a = ea.iter().sum::<f64>() / 20.0;
    let ratio = both.iter().sum::<f64>() / 20.0 / mean_a;
    eprintln!("figure two windows: both vs a + b mean {:.3} % worst {:.3} %; b mirrored vs a mean {:.3} % worst {:.3} %; mean(both)/mean(a) {ratio:.5}", 100.0 * mean, 100.0 * worst, 100.0 * mmean, 100.0 * mworst);
    assert!(worst < TWO_WINDOWS_TOL, "both windows vs the sum of each alone: worst {:.3} %", 100.0 * worst);
    assert!(mworst < TWO_WINDOWS_TOL, "b mirrored vs a: worst {:.3} %", 100.0 * mworst);
    assert!((ratio - 2.0).abs() < 2.0 * TWO_WINDOWS_TOL, "mean(both) / mean(a) = {ratio}");
}

/// Per-sensor tolerance between runs of the same light (see the test's figure line).
const TWO_WINDOWS_TOL: f64 = 0.01;

/// A façade and a roof window under a sky that is bright only around the south at 45°: each
/// window's outgoing light is its own (non-uniform) distribution, written by mkillum into
/// data files that every illum finds by name on the search path. Both windows together
/// must give the sum of each alone (before the files were named after their window, the
/// roof read the façade's `illumG.dat`).
#[test]
fn a_facade_and_a_roof_window_of_different_light_add_up() {
    let roof: [f64; 4] = [1.5, 2.5, 3.0, 4.0];
    let rect = |h: &[f64; 4]| vec![[h[0], h[2], 3.0], [h[1], h[2], 3.0], [h[1], h[3], 3.0], [h[0], h[3], 3.0]];
    let mut runs = Vec::new();
    for (f, r) in [(true, false), (false, true), (true, true)] {
        let d = tempfile::tempdir().unwrap();
        let (fh, rh): (Vec<[f64; 4]>, Vec<[f64; 4]>) = (if f { vec![SOUTH] } else { vec![] }, if r { vec![roof] } else { vec![] });
        black_room(d.path(), 1.0, &fh, &rh);
        write(d.path(), "sky.rad", "void glow south_glow\n0\n0\n4 1 1 1 0\n\nsouth_glow source south_sky\n0\n0\n4 0 -1 1 90\n");
        let grids = pts_grid(d.path(), "wp", 1.0, 0.8, [0.0, 0.0, 1.0]);
        let mut ws: Vec<WindowSpec> = Vec::new();
        if f {
            ws.push(("south", vec![facade_rect(SOUTH, true)], "+Z"));
        }
        if r {
            ws.push(("roof", vec![rect(&roof)], "+Y"));
        }
        let toml = model_toml(d.path(), "m", 1.0, &ws, &grids, &[]);
        runs.push(run_model(&toml, &black_room_options()).remove(0).2);
    }
    let sum: Vec<f64> = runs[0].iter().zip(&runs[1]).map(|(x, y)| x + y).collect();
    let (mean, worst) = rel(&runs[2], &sum);
    let share = runs[1].iter().sum::<f64>() / sum.iter().sum::<f64>();
    eprintln!("figure façade + roof: both vs each alone mean {:.3} % worst {:.3} % (the roof's share {:.1} %)", 100.0 * mean, 100.0 * worst, 100.0 * share);
    assert!(share > 0.1 && share < 0.9, "the test needs both windows to matter: the roof's share {share}");
    assert!(worst < TWO_WINDOWS_TOL, "both windows vs the sum of each alone: worst {:.3} %", 100.0 * worst);
}

/// An `instance` of an octree made here with oconv.
fn cabinet(dir: &Path) {
    write(dir, "cabinet.rad", "void plastic cab_black\n0\n0\n5 0 0 0 0 0\n\n!genbox cab_black cab 1 0.6 0.75\n");
    let o = engine().command("oconv").current_dir(dir).args(["-f", "cabinet.rad"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(dir.join("cabinet.oct"), o.stdout).unwrap();
    // By its absolute path: named relative to the model, mkillum's rtrace (run in its own
    // directory) does not find it ("cannot find octree file"), an open issue.
    write(dir, "furniture.rad", &format!("void instance cabinet\n5 {} -t 1.5 2 0\n0\n0\n", dir.join("cabinet.oct").display()));
}

#[test]
fn furniture_as_an_instance_casts_its_shadow_and_an_overhang_shades_the_floor() {
    let d = tempfile::tempdir().unwrap();
    black_room(d.path(), 1.0, &[SOUTH], &[]);
    cabinet(d.path());
    // On the cabinet's top (open to the window) and on the floor behind it (hidden).
    write(d.path(), "probes.pts", "2 2.3 0.76 0 0 1\n2 2.8 0.01 0 0 1\n");
    let grids = "[[grid]]\nname = \"probes\"\nfile = \"probes.pts\"\n\n".to_string() + &pts_grid(d.path(), "floor", 1.0, 0.01, [0.0, 0.0, 1.0]) + &pts_grid(d.path(), "ceiling", 1.0, 2.99, [0.0, 0.0, -1.0]);
    let win = || vec![("south", vec![facade_rect(SOUTH, true)], "+Z")];
    let plain = run_model(&model_toml(d.path(), "m", 1.0, &win(), &grids, &["furniture.rad"]), &black_room_options());
    let probes = &plain[0];
    let pane = facing(&facade_rect(SOUTH, true), [0.0, 1.0, 0.0]);
    let top = exact(std::slice::from_ref(&pane), [0.0, 0.0, 1.0], &probes.1[..1]);
    check_exact("on the cabinet", &probes.2[..1], &top, &probes.1[..1], &|_| false);
    let behind_open = exact(std::slice::from_ref(&pane), [0.0, 0.0, 1.0], &probes.1[1..])[0];
    eprintln!("figure behind the cabinet: {:.4} lx (open: {behind_open:.1} lx)", probes.2[1]);
    assert!(probes.2[1] < 1e-3 * behind_open, "behind the cabinet {} lx, unshaded {behind_open} lx", probes.2[1]);
    // A black overhang 1.5 m deep above the window (by !xform): the sky above is gone, so the
    // light the pane sends downward (to the floor) drops; the light it sends up (to the
    // ceiling, from the ground half of the sky) stays.
    write(d.path(), "overhang.rad", "!genbox black overhang 3.4 1.5 0.05 | xform -t 0.3 -1.5 2.05\n");
    let shaded = run_model(&model_toml(d.path(), "m", 1.0, &win(), &grids, &["furniture.rad", "overhang.rad"]), &black_room_options());
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (f0, f1) = (mean(&plain[1].2), mean(&shaded[1].2));
    let (c0, c1) = (mean(&plain[2].2), mean(&shaded[2].2));
    eprintln!("figure overhang: floor {f0:.1} -> {f1:.1} lx ({:.3}), ceiling {c0:.1} -> {c1:.1} lx ({:.3})", f1 / f0, c1 / c0);
    assert!(f1 < 0.8 * f0, "floor under the overhang: {f0} -> {f1} lx");
    assert!((c1 / c0 - 1.0).abs() < 0.1, "ceiling with the overhang: {c0} -> {c1} lx");
}

#[test]
fn cfsrad_run_writes_its_outputs_whole_or_not_at_all() {
    let d = tempfile::tempdir().unwrap();
    black_room(d.path(), 1.0, &[SOUTH], &[]);
    write(d.path(), "in.vf", "rview -vtv -vp 2 4 1.5 -vd 0 -1 0 -vh 60 -vv 45\n");
    let grids = pts_grid(d.path(), "wp", 1.0, 0.8, [0.0, 0.0, 1.0]) + "[[view]]\nname = \"in\"\nfile = \"in.vf\"\n";
    model_toml(d.path(), "m", 1.0, &[("south", vec![facade_rect(SOUTH, true)], "+Z")], &grids, &[]);
    let out = d.path().join("out");
    let run = |extra: &[&str], out: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_cfsrad"))
            .args(["run", "--quick", "--no-progress", "--model"])
            .arg(d.path())
            .arg("--sky")
            .arg(d.path().join("sky.rad"))
            .arg("--out")
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(r["method"], "mkillum");
    assert_eq!(r["windows"][0]["name"], "south");
    // The CSV holds the lux the summary's mean is made of.
    let csv = std::fs::read_to_string(out.join("wp.csv")).unwrap();
    let lux: Vec<f64> = csv.lines().skip(1).map(|l| l.rsplit(',').next().unwrap().parse().unwrap()).collect();
    assert_eq!(lux.len(), 20);
    let mean = lux.iter().sum::<f64>() / 20.0;
    let m = r["grids"][0]["mean_lux"].as_f64().unwrap();
    assert!((mean - m).abs() < 0.01 * m && m > 1.0, "CSV mean {mean} vs results.json {m}");
    let pic = cfsrad::picture::Picture::read(&out.join("in.hdr")).unwrap();
    assert!(pic.view.as_deref().unwrap_or("").contains("-vp 2 4 1.5"));
    for f in ["in.png", "in_luminance.png"] {
        assert!(image::open(out.join(f)).is_ok(), "{f}");
    }
    // The emitter carrying the reflection, said in results.json; this file reflects nothing on
    // its room side, so the second mkillum pass is not run.
    let out3 = d.path().join("out3");
    let o = run(&["--reflection", "emitter"], &out3);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r3: serde_json::Value = serde_json::from_slice(&std::fs::read(out3.join("results.json")).unwrap()).unwrap();
    assert_eq!(r3["settings"]["reflection"]["emitter"]["passes"], 2, "{}", r3["settings"]);
    assert!(!r3["times_s"].as_array().unwrap().iter().any(|t| t["step"].as_str().unwrap_or("").contains("(pass 2)")), "{}", r3["times_s"]);
    assert_eq!(std::fs::read_to_string(out3.join("wp.csv")).unwrap(), csv, "no reflection to carry: the same lux");
    assert_eq!(r["settings"]["reflection"], "layer");
    let o = run(&["--reflection", "sideways"], &d.path().join("out4"));
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected layer or emitter"));
    assert!(!d.path().join("out4").exists());
    // A variant that does not load: an error naming it, and no output directory.
    write(d.path(), "bad.xml", "<WindowElement>");
    let out2 = d.path().join("out2");
    let o = run(&["--variant", &format!("south={}", d.path().join("bad.xml").display())], &out2);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.xml"), "{e}");
    assert!(!out2.exists());
    // A sky file oconv refuses (an undefined modifier): an error, and no partial output.
    write(d.path(), "bad_sky.rad", "nosuch_mat source sky\n0\n0\n4 0 0 1 360\n");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cfsrad")).args(["run", "--no-progress", "--model"]).arg(d.path()).arg("--sky").arg(d.path().join("bad_sky.rad")).arg("--out").arg(&out2).output().unwrap();
    assert!(!o.status.success());
    assert!(!out2.exists());
    let left: Vec<_> = std::fs::read_dir(d.path()).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| n.contains("tmp")).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Upstream's BSDF material on the same window: found by ambient rays (-ab 1 here, the run
/// adds one), so noisy; its mean over the work plane against the exact mean.
#[test]
fn the_bsdf_method_gives_the_exact_mean_within_its_noise() {
    let d = tempfile::tempdir().unwrap();
    black_room(d.path(), 1.0, &[SOUTH], &[]);
    let grids = pts_grid(d.path(), "wp", 1.0, 0.8, [0.0, 0.0, 1.0]);
    let toml = model_toml(d.path(), "m", 1.0, &[("south", vec![facade_rect(SOUTH, false)], "+Z")], &grids, &[]);
    let mut opts = black_room_options();
    opts.method = Method::Bsdf;
    opts.settings.grid = RenderOptions { ab: Some(0), ad: Some(4096), as_: Some(0), aa: Some(0.0), ..Default::default() };
    let r = run_model(&toml, &opts);
    let pane = facing(&facade_rect(SOUTH, true), [0.0, 1.0, 0.0]);
    let want = exact(std::slice::from_ref(&pane), [0.0, 0.0, 1.0], &r[0].1);
    let (g, w) = (r[0].2.iter().sum::<f64>() / 20.0, want.iter().sum::<f64>() / 20.0);
    let (mean, worst) = rel(&r[0].2, &want);
    eprintln!("figure bsdf method: mean {g:.2} lx, exact {w:.2} lx ({:+.2} %); per sensor mean |err| {:.2} %, worst {:.2} %", 100.0 * (g / w - 1.0), 100.0 * mean, 100.0 * worst);
    assert!((g / w - 1.0).abs() < BSDF_MEAN_TOL, "BSDF material: mean {g} lx vs exact {w} lx");
}

/// The BSDF material's work-plane mean at -ad 4096 (see the figure line).
const BSDF_MEAN_TOL: f64 = 0.05;
