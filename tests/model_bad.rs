//! Bad models through `cfsrad model check`: each says `file:line: what was expected`, exits 1
//! and writes nothing; sensors outside the model or inside a solid are warnings that say how
//! many and where; a window's room side is found whichever way its polygon turns.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "common/bsdf.rs"]
mod cb;

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}


/// A polygon's text from vertices scaled by `s` and moved by `t`.
fn poly(modifier: &str, name: &str, v: &[[f64; 3]], s: f64, t: [f64; 3]) -> String {
    let mut x = format!("{modifier} polygon {name}\n0\n0\n{}", v.len() * 3);
    for p in v {
        x += &format!("  {} {} {}", p[0] * s + t[0], p[1] * s + t[1], p[2] * s + t[2]);
    }
    x + "\n"
}

/// A wall with a rectangular opening: the outer loop, then the hole the other way round,
/// joined by a seam (as honeybee writes them).
fn holed(o: [[f64; 3]; 4], h: [[f64; 3]; 4]) -> Vec<[f64; 3]> {
    vec![o[0], o[1], o[2], o[3], h[0], h[3], h[2], h[1], h[0], o[3]]
}

/// The 4 × 5 × 3 room (units of `s`, moved by `t`), surfaces facing in, with openings for
/// the south window (x 1..3, z 1..2 at y = 0) and the east one (y 1..3, z 1..2 at x = 4).
fn room_text(s: f64, t: [f64; 3]) -> String {
    let south = holed([[0., 0., 0.], [0., 0., 3.], [4., 0., 3.], [4., 0., 0.]], [[1., 0., 1.], [1., 0., 2.], [3., 0., 2.], [3., 0., 1.]]);
    let east = holed([[4., 0., 0.], [4., 0., 3.], [4., 5., 3.], [4., 5., 0.]], [[4., 1., 1.], [4., 1., 2.], [4., 3., 2.], [4., 3., 1.]]);
    [
        poly("white", "floor", &[[0., 0., 0.], [4., 0., 0.], [4., 5., 0.], [0., 5., 0.]], s, t),
        poly("white", "ceiling", &[[0., 0., 3.], [0., 5., 3.], [4., 5., 3.], [4., 0., 3.]], s, t),
        poly("white", "north", &[[0., 5., 0.], [4., 5., 0.], [4., 5., 3.], [0., 5., 3.]], s, t),
        poly("white", "west", &[[0., 0., 0.], [0., 5., 0.], [0., 5., 3.], [0., 0., 3.]], s, t),
        poly("white", "south", &south, s, t),
        poly("white", "east", &east, s, t),
    ]
    .concat()
}

/// That room, a CFS window in the south opening whose polygon faces out of the room (-y),
/// a plain window in the east one facing into the room (-x), a floor grid of 1 m cells at
/// 0.8 m.
fn good(dir: &Path) -> String {
    good_at(dir, 1.0, [0.0; 3], "m")
}

fn good_at(dir: &Path, s: f64, t: [f64; 3], units: &str) -> String {
    write(dir, "materials.rad", "void plastic white\n0\n0\n5 .6 .6 .6 0 0\n\nvoid glass pane\n0\n0\n3 .9 .9 .9\n");
    write(dir, "room.rad", &room_text(s, t));
    write(dir, "win.rad", &poly("void", "win", &[[1., 0., 1.], [3., 0., 1.], [3., 0., 2.], [1., 0., 2.]], s, t));
    write(dir, "east.rad", &poly("pane", "east", &[[4., 1., 1.], [4., 1., 2.], [4., 3., 2.], [4., 3., 1.]], s, t));
    write(dir, "floor.rad", &poly("void", "f", &[[0., 0., 0.], [4., 0., 0.], [4., 5., 0.], [0., 5., 0.]], s, t));
    cb::write_clear_klems(&dir.join("clear.xml"));
    let toml = format!("[model]\nunits = \"{units}\"\nmaterials = [\"materials.rad\"]\nscene = [\"room.rad\"]\n\n[[window]]\nname = \"south\"\nfile = \"win.rad\"\nbsdf = \"clear.xml\"\n\n[[window]]\nname = \"east\"\nfile = \"east.rad\"\n\n[[grid]]\nname = \"floor\"\nsurface = \"floor.rad\"\nheight = 0.8\nspacing = 1.0\n");
    write(dir, "cfsrad.toml", &toml);
    toml
}

/// Every file under `dir` (relative), sorted.
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p.clone());
            }
            v.push(p.strip_prefix(dir).unwrap().to_path_buf());
        }
    }
    v.sort();
    v
}

struct Outcome {
    code: i32,
    stdout: String,
    stderr: String,
}

/// `cfsrad model check` run in the model's directory with a TMPDIR of its own; asserts that
/// neither gained a file.
fn check(dir: &Path, json: bool) -> Outcome {
    cfsrad::engine::Engine::ensure().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let before = listing(dir);
    let mut c = Command::new(env!("CARGO_BIN_EXE_cfsrad"));
    c.args(["model", "check", "cfsrad.toml"]).current_dir(dir).env("TMPDIR", tmp.path());
    if json {
        c.arg("--json");
    }
    let o = c.output().unwrap();
    assert_eq!(listing(dir), before, "model check wrote into the model's directory");
    assert!(listing(tmp.path()).is_empty(), "model check left files in TMPDIR: {:?}", listing(tmp.path()));
    Outcome { code: o.status.code().unwrap_or(-1), stdout: String::from_utf8_lossy(&o.stdout).into(), stderr: String::from_utf8_lossy(&o.stderr).into() }
}

/// The 1-based line of the first line of `text` containing `needle`.
fn line(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap_or_else(|| panic!("{needle} not in the text")) + 1
}

/// The model, changed by `edit`, must fail with `file:line:` and every word of `what`.
fn refused(edit: impl FnOnce(&Path, &str), place: impl FnOnce(&Path) -> String, what: &[&str]) {
    let d = tempfile::tempdir().unwrap();
    let toml = good(d.path());
    edit(d.path(), &toml);
    let o = check(d.path(), false);
    assert_eq!(o.code, 1, "exit code; stderr: {}", o.stderr);
    let at = place(d.path());
    assert!(o.stderr.contains(&at), "expected '{at}' in: {}", o.stderr);
    for w in what {
        assert!(o.stderr.contains(w), "expected '{w}' in: {}", o.stderr);
    }
    assert!(o.stdout.is_empty(), "a refused model printed a report: {}", o.stdout);
}

fn toml_line(dir: &Path, needle: &str) -> String {
    let t = std::fs::read_to_string(dir.join("cfsrad.toml")).unwrap();
    format!("cfsrad.toml:{}: ", line(&t, needle))
}

fn set_toml(dir: &Path, from: &str, to: &str) {
    let t = std::fs::read_to_string(dir.join("cfsrad.toml")).unwrap();
    assert!(t.contains(from), "{from}");
    write(dir, "cfsrad.toml", &t.replacen(from, to, 1));
}

#[test]
fn the_good_model_passes_and_says_what_it_holds() {
    let d = tempfile::tempdir().unwrap();
    good(d.path());
    let o = check(d.path(), true);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    assert_eq!(v["ok"], true);
    assert_eq!(v["units"], "m");
    let w = &v["windows"];
    assert_eq!(w[0]["name"], "south");
    assert_eq!(w[0]["kind"], "cfs");
    assert!((w[0]["area"].as_f64().unwrap() - 2.0).abs() < 1e-12);
    // Its polygon faces -y (out); the room is +y.
    assert_eq!(w[0]["room_normal"][1].as_f64().unwrap(), 1.0, "{}", w[0]);
    assert!(w[0]["orientation"].as_str().unwrap().contains("by geometry"), "{}", w[0]);
    // The east pane's polygon faces -x, into the room: kept.
    assert_eq!(w[1]["kind"], "plain");
    assert_eq!(w[1]["room_normal"][0].as_f64().unwrap(), -1.0, "{}", w[1]);
    // The clear pane transmits 0.8 at every incidence (the matrix was made so).
    let c = &w[0]["cfs"];
    assert_eq!(c["basis"], "LBNL/Klems Full x LBNL/Klems Full");
    assert_eq!(c["size"], "145 x 145");
    assert_eq!(c["room_block"], "Transmission Front");
    for k in ["min_transmittance", "max_transmittance"] {
        assert!((c[k].as_f64().unwrap() - 0.8).abs() < 1e-6, "{k}: {c}");
    }
    assert_eq!(c["blocks"], serde_json::json!(["Transmission Front"]));
    let g = &v["grids"][0];
    assert_eq!(g["sensors"], 20);
    assert_eq!(g["bounds"], serde_json::json!([[0.5, 0.5, 0.8], [3.5, 4.5, 0.8]]));
    assert_eq!(v["bounds"], serde_json::json!([[0.0, 0.0, 0.0], [4.0, 5.0, 3.0]]));
    assert!(v["warnings"].as_array().unwrap().is_empty(), "{}", v["warnings"]);
    // The text report says the same.
    let t = check(d.path(), false);
    assert_eq!(t.code, 0);
    assert!(t.stdout.contains("Window 'south' (cfs") && t.stdout.contains("min 0.8000 max 0.8000") && t.stdout.contains("20 sensors"), "{}", t.stdout);
}

#[test]
fn a_window_polygon_facing_into_or_out_of_the_room_gets_the_same_room_normal() {
    for flip in [false, true] {
        let d = tempfile::tempdir().unwrap();
        good(d.path());
        if flip {
            write(d.path(), "win.rad", &poly("void", "win", &[[1., 0., 1.], [1., 0., 2.], [3., 0., 2.], [3., 0., 1.]], 1.0, [0.0; 3]));
            write(d.path(), "east.rad", &poly("pane", "east", &[[4., 1., 1.], [4., 3., 1.], [4., 3., 2.], [4., 1., 2.]], 1.0, [0.0; 3]));
        }
        let o = check(d.path(), true);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        assert_eq!(v["windows"][0]["room_normal"], serde_json::json!([0.0, 1.0, 0.0]), "flip {flip}");
        assert_eq!(v["windows"][1]["room_normal"], serde_json::json!([-1.0, 0.0, 0.0]), "flip {flip}");
    }
}

#[test]
fn a_missing_file_is_named_at_its_line() {
    refused(|d, _| set_toml(d, "scene = [\"room.rad\"]", "scene = [\"room.rad\", \"furniture.rad\"]"), |d| toml_line(d, "furniture"), &["scene file 'furniture.rad' not found"]);
    refused(|d, _| set_toml(d, "file = \"win.rad\"", "file = \"nowhere.rad\""), |d| toml_line(d, "nowhere"), &["window file 'nowhere.rad' not found"]);
}

#[test]
fn an_undefined_modifier_is_found_in_its_file() {
    refused(|d, _| write(d, "room.rad", &format!("!genbox white box 1 1 1 | xform -t 1 3 0\n{}\nwood polygon shelf\n0\n0\n12 0 1 1 1 1 1 1 2 1 0 2 1\n", room_text(1.0, [0.0; 3]))), |_| "room.rad:27: ".into(), &["undefined modifier 'wood'"]);
}

#[test]
fn a_non_planar_or_zero_area_window_is_refused() {
    refused(|d, _| write(d, "win.rad", "void polygon win\n0\n0\n12 1 0 1  3 0 1  3 0.3 2  1 0 2\n"), |_| "win.rad:1: ".into(), &["is not planar", "vertex"]);
    refused(|d, _| write(d, "win.rad", "void polygon win\n0\n0\n12 1 0 1  2 0 1  3 0 1  4 0 1\n"), |_| "win.rad:1: ".into(), &["has no area"]);
}

#[test]
fn a_window_facing_away_from_every_sensor_is_refused() {
    // The grid stands outdoors, in front of the façade.
    refused(
        |d, _| {
            write(d, "out.pts", "1 -2 1 0 1 0\n2 -2 1 0 1 0\n");
            set_toml(d, "surface = \"floor.rad\"\nheight = 0.8\nspacing = 1.0", "file = \"out.pts\"");
        },
        |d| toml_line(d, "[[window]]"),
        &["window 'south' faces away from every sensor"],
    );
}

#[test]
fn an_empty_grid_is_refused() {
    refused(
        |d, _| {
            write(d, "empty.pts", "# no sensors\n\n");
            set_toml(d, "surface = \"floor.rad\"\nheight = 0.8\nspacing = 1.0", "file = \"empty.pts\"");
        },
        |d| toml_line(d, "[[grid]]"),
        &["grid 'floor' has no sensors"],
    );
    // A surface too small for one cell of the spacing.
    refused(|d, _| set_toml(d, "spacing = 1.0", "spacing = 10.0"), |d| toml_line(d, "[[grid]]"), &["grid 'floor' has no sensors"]);
}

#[test]
fn a_cfs_file_that_does_not_load_is_refused() {
    refused(
        |d, _| {
            let t = std::fs::read_to_string(d.join("clear.xml")).unwrap();
            write(d, "clear.xml", &t[..t.len() / 2]);
        },
        |d| toml_line(d, "[[window]]"),
        &["window 'south': BSDF file", "clear.xml"],
    );
}

#[test]
fn units_missing_where_a_distance_is_needed_are_refused() {
    // A grid on a surface without height and spacing takes cfsrad's defaults (0.8 m above,
    // 0.5 m cells): metres that mean nothing until the model says its units.
    refused(
        |d, _| {
            set_toml(d, "units = \"m\"\n", "");
            set_toml(d, "height = 0.8\nspacing = 1.0\n", "");
        },
        |d| toml_line(d, "[model]"),
        &["does not say its units", "grid 'floor'", "units = \"m\""],
    );
}

#[test]
fn grid_defaults_are_metres_in_model_units() {
    for (units, s) in [("m", 1.0), ("ft", 1.0 / 0.3048)] {
        let d = tempfile::tempdir().unwrap();
        good(d.path());
        set_toml(d.path(), "units = \"m\"", &format!("units = \"{units}\""));
        set_toml(d.path(), "height = 0.8\nspacing = 1.0\n", "");
        let m = cfsrad::model::Model::load(&d.path().join("cfsrad.toml")).unwrap();
        let g = &m.grids[0].sensors;
        // 0.5 m cells over the 4 × 5 floor: 8 × 10 in metres; in feet the floor is 4 × 5 ft.
        let expect = if units == "m" { 80 } else { ((4.0 / (0.5 * s)) as usize) * ((5.0 / (0.5 * s)) as usize) };
        assert_eq!(g.len(), expect, "{units}");
        assert!(g.iter().all(|p| (p[2] - 0.8 * s).abs() < 1e-12), "{units}: {:?}", g[0]);
    }
}

#[test]
fn a_toml_syntax_error_and_an_unknown_key_are_placed() {
    refused(|d, _| set_toml(d, "name = \"east\"", "name = \"east"), |d| toml_line(d, "name = \"east"), &["(schema: docs/model.md)"]);
    refused(|d, _| set_toml(d, "bsdf = \"clear.xml\"", "bsdf = \"clear.xml\"\ntransmission = 0.5"), |d| toml_line(d, "transmission"), &["unknown field `transmission`"]);
}

#[test]
fn sensors_outside_the_model_are_a_warning_that_says_how_many_and_where() {
    // The geometry in feet, away from the origin (site coordinates); the grid beside it
    // in metres, as it shipped.
    let d = tempfile::tempdir().unwrap();
    good_at(d.path(), 1.0 / 0.3048, [30.0, 30.0, 0.0], "ft");
    write(d.path(), "metres.pts", &(0..6).map(|k| format!("{} {} 0.76 0 0 1\n", 9.5 + 0.5 * k as f64, 10.0)).collect::<String>());
    write(d.path(), "feet.pts", "35 35 2.5 0 0 1\n38 40 2.5 0 0 1\n");
    set_toml(d.path(), "surface = \"floor.rad\"\nheight = 0.8\nspacing = 1.0", "file = \"feet.pts\"\n\n[[grid]]\nname = \"metres\"\nfile = \"metres.pts\"");
    let o = check(d.path(), false);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let toml = std::fs::read_to_string(d.path().join("cfsrad.toml")).unwrap();
    let at = format!("cfsrad.toml:{}: grid 'metres': 6 of 6 sensors lie outside the model's bounds", line(&toml, "name = \"metres\"") - 1);
    let warn = o.stderr.lines().find(|l| l.contains("grid 'metres'")).unwrap_or_else(|| panic!("{}", o.stderr));
    assert!(warn.contains(&at) && warn.contains("in metres beside geometry in feet"), "{warn}");
    // Where: the sensors' own extent, and the first of them.
    assert!(warn.contains("(9.5, 10, 0.76)..(12, 10, 0.76)") && warn.contains("sensor 1 at (9.5, 10, 0.76)"), "{warn}");
    assert!(!o.stderr.contains("grid 'floor'"), "{}", o.stderr);
}

#[test]
fn sensors_inside_a_solid_are_a_warning_that_says_how_many_and_where() {
    let d = tempfile::tempdir().unwrap();
    good(d.path());
    // A 0.5 m column from floor to ceiling around the sensor at (2.5, 2.5); another at the
    // far end holding no sensor.
    write(d.path(), "room.rad", &format!("{}!genbox white column 0.5 0.5 3 | xform -t 2.25 2.25 0\n!genbox white column2 0.3 0.3 3 | xform -t 0.1 4.6 0\n", room_text(1.0, [0.0; 3])));
    let o = check(d.path(), false);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let warn = o.stderr.lines().find(|l| l.contains("grid 'floor'")).unwrap_or_else(|| panic!("{}", o.stderr));
    assert!(warn.contains("1 of 20 sensors") && warn.contains("inside") && warn.contains("sensor 11 at (2.5, 2.5, 0.8)"), "{warn}");
}
