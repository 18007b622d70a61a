//! The BSDF mode on awkward cases: suns on patch boundaries and at grazing incidence, a
//! 1 cm × 3 m window, an all-zero BSDF, missing and broken files, bad input. No NaN, no
//! panic, clear messages, upstream's exit codes, nothing half-written.
#![allow(dead_code)]

#[path = "common/mkillum.rs"]
mod common;

use cfsrad::basis::{Basis, KLEMS_FULL, standard};
use std::sync::Arc;
use cfsrad::mkillum::geometry::Frame;
use common::*;
use std::path::Path;

const LSUN: f64 = 1.0e6;
const WIN: &str = "void polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";

/// The sun whose light propagates along (θ, φ) of the window's BSDF frame.
fn sun_for(theta: f64, phi: f64, diam: f64) -> (String, [f64; 3]) {
    let f = Frame::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let p = f.to_world(cfsrad::basis::angles_to_vec(theta, phi));
    let s = [-p[0], -p[1], -p[2]];
    (
        format!(
            "void light solar 0 0 3 {LSUN} {LSUN} {LSUN}\nsolar source sun 0 0 4 {} {} {} {diam}\n",
            s[0], s[1], s[2]
        ),
        s,
    )
}

/// Checks that every data file is finite and returns the names of the files written.
fn data_files_are_finite(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    for f in std::fs::read_dir(dir).unwrap() {
        let p = f.unwrap().path();
        let n = p.file_name().unwrap().to_string_lossy().into_owned();
        if n.ends_with(".dat") {
            let t = std::fs::read_to_string(&p).unwrap();
            // Ours are one-dimensional (header "1", "0 n-1 n"): values are radiances, >= 0.
            let ours = t.starts_with("1\n");
            for (k, w) in t.split_whitespace().enumerate() {
                let v: f64 = w
                    .parse()
                    .unwrap_or_else(|_| panic!("{n}: '{w}' is not a number"));
                assert!(v.is_finite(), "{n}: {v}");
                assert!(!ours || k < 4 || v >= 0.0, "{n}: {v}");
            }
        }
        names.push(n);
    }
    names
}

fn exitance_ratio(text: &str, tau: f64, s: [f64; 3], diam: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * (1.0 - (0.5 * diam).to_radians().cos());
    let e = LSUN * omega * (-s[1]);
    illum_colour(text) * std::f64::consts::PI / (tau * e)
}

#[test]
fn suns_on_patch_boundaries_and_corners() {
    let k = standard(KLEMS_FULL);
    // Klems Full: band edges at 5°, 15°, 25° ...; band 15–25° has 16 patches, edges at 11.25° + 22.5° k.
    for (theta, phi) in [
        (15.0, 0.0),
        (20.0, 11.25),
        (15.0, 11.25),
        (5.0, 22.5),
        (0.0, 0.0),
        (45.0, 90.0 + 7.5),
    ] {
        let r = clear_pane_exitance_ratio(&k, theta, phi, "d");
        assert!(
            (r - 1.0).abs() < 0.02,
            "sun at ({theta}, {phi}): exitance / (τ E) = {r}"
        );
    }
}

/// mkillum (`c=colour`, s=8, -u-) on a clear pane (τ = 0.8, basis `k`) lit by a 0.533° sun at
/// (θ, φ): exitance / (τ E), after checking the run succeeded and its data files are finite.
fn clear_pane_exitance_ratio(k: &Arc<Basis>, theta: f64, phi: f64, colour: &str) -> f64 {
    let d = tempfile::tempdir().unwrap();
    write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
    let (sun, s) = sun_for(theta, phi, 0.533);
    let input = format!("#@mkillum i=void c={colour} d=clear.xml s=8\n{WIN}");
    let out = mkillum_in(d.path(), &[&sun, &input], &input, &["-u-", "-ab", "0"]);
    assert!(out.status.success(), "({theta}, {phi}): {}", String::from_utf8_lossy(&out.stderr));
    data_files_are_finite(d.path());
    exitance_ratio(&String::from_utf8_lossy(&out.stdout), 0.8, s, 0.533)
}

#[test]
fn grazing_sun_and_sun_behind() {
    let k = standard(KLEMS_FULL);
    let r = clear_pane_exitance_ratio(&k, 89.0, 200.0, "n");
    assert!(
        (r - 1.0).abs() < 0.05,
        "grazing sun: exitance / (τ E) = {r}"
    );

    // The sun on the room side: nothing comes in; the void window is left out, with a word.
    let d = tempfile::tempdir().unwrap();
    write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
    let sun = "void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 0 0.7 0.7 0.533\n";
    let input = format!("#@mkillum i=void c=n d=clear.xml s=8\n{WIN}");
    let out = mkillum_in(d.path(), &[sun, &input], &input, &["-u-", "-ab", "0"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("polygon win"), "{text}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("no light leaves it"));
}

#[test]
fn thin_window_and_all_zero_bsdf() {
    let k = standard(KLEMS_FULL);
    let d = tempfile::tempdir().unwrap();
    write_bsdf(
        &d.path().join("lambert.xml"),
        k.clone(),
        k.clone(),
        |_, _| 0.5 / std::f64::consts::PI,
    );
    write_bsdf(&d.path().join("zero.xml"), k.clone(), k.clone(), |_, _| 0.0);
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    let input = "#@mkillum i=void d=lambert.xml s=16\nvoid polygon slit 0 0 12  0 0 1  0 0 1.01  3 0 1.01  3 0 1\n\
                 #@mkillum d=zero.xml\nvoid polygon dark 0 0 12  0 0 2  0 0 3  1 0 3  1 0 2\n";
    let out = mkillum_in(d.path(), &[sky], input, &["-u-", "-ab", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // Vertical, uniform sky of radiance 1: E = π/2, L = τ/2 = 0.25, also through a slit.
    let c = illum_colour(&text);
    assert!((c - 0.25).abs() < 0.0025, "slit: {c}\n{text}");
    assert!(
        text.contains("polygon slit") && !text.contains("polygon dark"),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("'dark': no light leaves it"));
    data_files_are_finite(d.path());
}

#[test]
fn missing_or_broken_bsdf_fails_cleanly_with_nothing_written() {
    let k = standard(KLEMS_FULL);
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    for (what, file, want) in [
        (
            "missing",
            "nothere.xml",
            "cannot find BSDF file 'nothere.xml'",
        ),
        ("broken", "broken.xml", "broken.xml:"),
        ("not xml", "text.xml", "text.xml"),
    ] {
        let d = tempfile::tempdir().unwrap();
        write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
        std::fs::write(
            d.path().join("broken.xml"),
            "<WindowElement><Optical><Layer>\n<WavelengthData>\n<Wavel",
        )
        .unwrap();
        std::fs::write(d.path().join("text.xml"), "just some words\n").unwrap();
        // The first window is fine and computed; the second fails: nothing may remain.
        let input = format!(
            "#@mkillum d=clear.xml s=4\n{WIN}#@mkillum d={file}\nvoid polygon w2 0 0 12  1 0 3  1 0 4  3 0 4  3 0 3\n"
        );
        let out = mkillum_in(d.path(), &[sky], &input, &["-u-", "-ab", "0"]);
        assert_eq!(out.status.code(), Some(1), "{what}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.starts_with("mkillum: fatal - (standard input), line 4: "),
            "{what}: {err}"
        );
        assert!(
            err.contains("d= on (standard input), line 3"),
            "{what}: {err}"
        );
        assert!(err.contains(want), "{what}: {err}");
        assert!(out.stdout.is_empty(), "{what}: partial output");
        let left: Vec<String> = data_files_are_finite(d.path())
            .into_iter()
            .filter(|n| n.ends_with(".dat") || n.ends_with(".cal") || n.starts_with('.'))
            .collect();
        assert!(left.is_empty(), "{what}: left behind {left:?}");
    }
}

#[test]
fn bad_input_bad_options_and_unusable_up() {
    let k = standard(KLEMS_FULL);
    let d = tempfile::tempdir().unwrap();
    write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    let input = "#@mkillum d=clear.xml\nvoid polygon w 0 0 12 1 0 1 1 0 2 3 0 zz 3 0 1\n";
    let out = mkillum_in(d.path(), &[sky], input, &["-u-", "-ab", "0"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 2") && err.contains("'zz'"), "{err}");

    // A horizontal skylight with the default up (+Z): the BSDF's azimuth is undefined.
    let input = "#@mkillum d=clear.xml\nvoid polygon sky_light 0 0 12 0 0 3 1 0 3 1 1 3 0 1 3\n";
    let out = mkillum_in(d.path(), &[sky], input, &["-u-", "-ab", "0"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sky_light") && err.contains("u=+Z"), "{err}");
    // With u=+Y it works.
    let input =
        "#@mkillum d=clear.xml u=+Y s=4\nvoid polygon sky_light 0 0 12 0 0 3 1 0 3 1 1 3 0 1 3\n";
    let out = mkillum_in(d.path(), &[sky], input, &["-u-", "-ab", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Option errors are reported as upstream does, and the good options still apply.
    let input = format!("#@mkillum d=clear.xml s=4 c=q u=W zz l+\n{WIN}");
    let out = mkillum_in(d.path(), &[sky], &input, &["-u-", "-ab", "0"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mkillum: warning - (standard input), line 1: 3 error(s) in option line:"),
        "{err}"
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("# mkillum: the following option line has 3 error(s):")
            && text.contains(" light illum_mat"),
        "{text}"
    );
}

#[test]
fn spheres_and_integer_surfaces_go_to_upstream_in_a_bsdf_run() {
    let k = standard(KLEMS_FULL);
    let d = tempfile::tempdir().unwrap();
    write_bsdf(
        &d.path().join("lambert.xml"),
        k.clone(),
        k.clone(),
        |_, _| 0.5 / std::f64::consts::PI,
    );
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    let input = format!(
        "#@mkillum d=8 s=4 c=n\nvoid polygon plain 0 0 12  1 0 3  1 0 4  3 0 4  3 0 3\n\
         #@mkillum d=lambert.xml s=8\n{WIN}void sphere ball 0 0 4 5 -3 1 0.5\n"
    );
    let out = mkillum_in(d.path(), &[sky], &input, &["-u-", "-ab", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sphere 'ball': BSDF ignored"), "{err}");
    let text = String::from_utf8_lossy(&out.stdout);
    // Upstream's distribution for the plain window and the sphere, under our file names.
    assert!(
        text.contains("5 noneg illum.dat")
            && text.contains("illum.cal il_alt il_azi")
            && text.contains("sphere ball"),
        "{text}"
    );
    let files = data_files_are_finite(d.path());
    assert!(files.iter().all(|f| !f.starts_with(".cfsrad")), "{files:?}");
    for f in text.split_whitespace().filter(|w| w.ends_with(".dat")) {
        assert!(
            files.contains(&f.to_string()),
            "{f} is referred to but not written: {files:?}"
        );
    }
    // A second run in the same directory does not overwrite the first one's data.
    let before = std::fs::read(d.path().join("illum.dat")).unwrap();
    let out2 = run_ours(d.path(), &["-u-", "-ab", "0"], "s.oct", "input.rad");
    assert!(out2.status.success());
    assert_eq!(std::fs::read(d.path().join("illum.dat")).unwrap(), before);
    assert!(String::from_utf8_lossy(&out2.stdout).contains("illum2.dat"));
}

#[test]
fn same_input_same_bytes() {
    let k = standard(KLEMS_FULL);
    let mut outs = Vec::new();
    for _ in 0..2 {
        let d = tempfile::tempdir().unwrap();
        write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
        let (sun, _) = sun_for(30.0, 100.0, 4.0);
        let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
        let input = format!("#@mkillum i=void c=d d=clear.xml s=32\n{WIN}");
        let out = mkillum_in(
            d.path(),
            &[&sun, sky, &input],
            &input,
            &["-u-", "-ab", "1", "-ad", "64"],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|f| f.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "dat" || e == "cal"))
            .map(|p| {
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        files.sort();
        outs.push((out.stdout, files));
    }
    assert!(outs[0] == outs[1], "two runs with -u- differ");
}

#[test]
fn an_octree_that_refers_to_its_scene_files() {
    // oconv without -f: the octree names the scene files; their words are the candidates.
    let k = standard(KLEMS_FULL);
    let d = tempfile::tempdir().unwrap();
    write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
    let (sun, s) = sun_for(30.0, 40.0, 0.533);
    std::fs::write(d.path().join("sun.rad"), &sun).unwrap();
    let input = format!("#@mkillum i=void c=d d=clear.xml s=8\n{WIN}");
    std::fs::write(d.path().join("input.rad"), &input).unwrap();
    let o = std::process::Command::new(engine().program("oconv"))
        .args(["sun.rad", "input.rad"])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    std::fs::write(d.path().join("s.oct"), o.stdout).unwrap();
    let out = run_ours(d.path(), &["-u-", "-ab", "0"], "s.oct", "input.rad");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = exitance_ratio(&String::from_utf8_lossy(&out.stdout), 0.8, s, 0.533);
    assert!((r - 1.0).abs() < 0.02, "exitance / (τ E) = {r}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("warning"), "mkillum warned: {err}");
}

/// A sun behind the façade lights nothing through the CFS: mkillum drops the window (writes
/// nothing) and the scene still builds, with no light in the closed room.
#[test]
fn a_window_the_sun_cannot_reach_builds_a_dark_room() {
    use cfsrad::radiance::RenderOptions;
    use cfsrad::scene::{BuildOptions, Grid, MkillumSettings, Pane, Room, Scene, Window};
    let d = tempfile::tempdir().unwrap();
    let xml = d.path().join("clear.xml");
    let k = standard(KLEMS_FULL);
    write_clear(&xml, k.clone(), k, 0.8);
    // the room is on +y: a sun toward +y stands behind the façade
    let sun = "void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 0 1 0.5 0.5\n";
    let room = Room::leso();
    let settings = MkillumSettings { samples: 16, ..Default::default() };
    let scene = Scene::new()
        .room(room.clone())
        .window(Window::new("upper", 0.1, 3.35, 2.1, 2.7, Pane::Cfs { xml: xml.clone(), settings }))
        .add_text("sun", sun);
    let opts = BuildOptions { mkillum: Some(ours()), mkillum_options: RenderOptions { ab: Some(0), ..Default::default() }, ..Default::default() };
    let built = scene.build(engine(), &d.path().join("s"), &opts).unwrap_or_else(|e| panic!("{e}"));
    let text = std::fs::read_to_string(built.dir.join("upper_illum.rad")).unwrap();
    assert!(!text.contains("polygon"), "{text}");
    let g = Grid::work_plane(&room, 0.8, 1.0, 0.5);
    let v = built.illuminance(engine(), &g, &RenderOptions { ab: Some(0), ..Default::default() }).unwrap();
    assert_eq!(v.max(), 0.0, "{:?}", v.values);
}
