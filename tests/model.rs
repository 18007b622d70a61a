//! The model a user brings: loading, the room side of each window, checks, one moment.

use std::path::Path;

#[path = "common/bsdf.rs"]
mod cb;

use cfsrad::engine::Engine;
use cfsrad::model::{self, Model};

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// A clear pane in Klems Full, `dir/clear.xml`.
fn clear_xml(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("clear.xml");
    cb::write_clear_klems(&p);
    p
}

/// A 4 × 5 × 3 box room (units as given), one façade window at y = 0, reversed polygon
/// (its right-hand normal points out of the room), a floor grid.
fn box_model(dir: &Path, units: &str, s: f64) {
    let mats = "void plastic white\n0\n0\n5 .6 .6 .6 0 0\n\nvoid glass pane\n0\n0\n3 .9 .9 .9\n";
    write(dir, "materials.rad", mats);
    let (w, d) = (4.0 * s, 5.0 * s);
    // The room facing in, its south wall (y = 0) with an opening for the window (x 1..3,
    // z 1..2): the outer loop, then the hole the other way round, joined by a seam.
    let v = |x: f64, y: f64, z: f64| format!(" {} {} {}", x * s, y * s, z * s);
    let p = |name: &str, pts: &[(f64, f64, f64)]| format!("white polygon {name}\n0\n0\n{}{}\n", pts.len() * 3, pts.iter().map(|&(x, y, z)| v(x, y, z)).collect::<String>());
    let room = [
        p("floor", &[(0., 0., 0.), (4., 0., 0.), (4., 5., 0.), (0., 5., 0.)]),
        p("ceiling", &[(0., 0., 3.), (0., 5., 3.), (4., 5., 3.), (4., 0., 3.)]),
        p("north", &[(0., 5., 0.), (4., 5., 0.), (4., 5., 3.), (0., 5., 3.)]),
        p("west", &[(0., 0., 0.), (0., 5., 0.), (0., 5., 3.), (0., 0., 3.)]),
        p("east", &[(4., 0., 0.), (4., 0., 3.), (4., 5., 3.), (4., 5., 0.)]),
        p("south", &[(0., 0., 0.), (0., 0., 3.), (4., 0., 3.), (4., 0., 0.), (1., 0., 1.), (3., 0., 1.), (3., 0., 2.), (1., 0., 2.), (1., 0., 1.), (4., 0., 0.)]),
    ]
    .concat();
    write(dir, "room.rad", &room);
    // The window's polygon lies in the façade wall's plane, just inside.
    let y = 0.001 * s;
    let win = format!("void polygon win\n0\n0\n12 {a} {y} {b}  {c} {y} {b}  {c} {y} {e}  {a} {y} {e}\n", a = 1.0 * s, b = 1.0 * s, c = 3.0 * s, e = 2.0 * s);
    write(dir, "win.rad", &win);
    let floor = format!("void polygon f\n0\n0\n12 0 0 0 {w} 0 0 {w} {d} 0 0 {d} 0\n");
    write(dir, "floor.rad", &floor);
    clear_xml(dir);
    let toml = format!(
        "[model]\nunits = \"{units}\"\nmaterials = [\"materials.rad\"]\nscene = [\"room.rad\"]\n\n[[window]]\nname = \"south\"\nfile = \"win.rad\"\nbsdf = \"clear.xml\"\n\n[[grid]]\nname = \"floor\"\nsurface = \"floor.rad\"\nheight = {}\nspacing = {}\n",
        0.8 * s,
        1.0 * s
    );
    write(dir, "cfsrad.toml", &toml);
}

#[test]
fn a_box_model_loads_and_its_room_side_is_found() {
    let engine = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    box_model(d.path(), "m", 1.0);
    let mut m = Model::load(&d.path().join("cfsrad.toml")).unwrap();
    assert_eq!(m.windows.len(), 1);
    assert_eq!(m.grids[0].sensors.len(), 20);
    // The polygon as written faces -y, out of the room; the geometry says the room is +y.
    assert!(m.windows[0].polygons[0].normal()[1] < -0.99);
    let rep = model::check::run(&mut m, engine, d.path()).unwrap();
    assert!(m.windows[0].room_normal[1] > 0.99, "{:?} {}", m.windows[0].room_normal, m.windows[0].orientation_note);
    assert!(rep.warnings.is_empty(), "{:?}", rep.warnings);
    assert!((m.windows[0].area() - 2.0).abs() < 1e-12);
}

#[test]
fn a_bad_model_says_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    box_model(d.path(), "m", 1.0);
    let t = std::fs::read_to_string(d.path().join("cfsrad.toml")).unwrap().replace("file = \"win.rad\"", "file = \"nowhere.rad\"");
    write(d.path(), "cfsrad.toml", &t);
    let e = Model::load(&d.path().join("cfsrad.toml")).unwrap_err().to_string();
    let line = t.lines().position(|l| l.contains("nowhere")).unwrap() + 1;
    assert!(e.contains(&format!("cfsrad.toml:{line}:")) && e.contains("nowhere.rad"), "{e}");
}
