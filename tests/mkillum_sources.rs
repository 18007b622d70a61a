//! Light sources are sampled explicitly in every kind of scene: whatever the order of the
//! files given to oconv, frozen or not, gensky and gendaylit suns, odd modifier names, two
//! suns, sources inside instances, a glow with a radius, the demo's sun-only room. Each
//! asserts that the written exitance is τ × the sources' irradiance on the window (exact:
//! L·Ω·cos θ for a distant source, the view-factor integral for a sphere) within 1 %, with
//! `s=64` and `-u-` (few random rays: a source left to them would be visibly lost) and no
//! warning. A clear Klems pane (τ = 0.8) behind a black sky.
#![allow(dead_code)]

#[path = "common/mkillum.rs"]
mod common;

use cfsrad::basis::{KLEMS_FULL, standard};
use common::*;
use std::path::Path;
use std::process::{Command, Output};

const TAU: f64 = 0.8;
/// Window x 1..3, z 1..2 in the plane y = 0, normal +Y into the room; outside is -Y.
const WIN: &str = "void polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
/// Black walls around the window: the room of the issue (one plastic modifier).
const ROOM: &str = "void plastic black 0 0 5 0 0 0 0 0
black polygon s_low 0 0 12  -8 0 0  10 0 0  10 0 1  -8 0 1
black polygon s_high 0 0 12  -8 0 2  10 0 2  10 0 3  -8 0 3
black polygon s_w 0 0 12  -8 0 1  1 0 1  1 0 2  -8 0 2
black polygon s_e 0 0 12  3 0 1  10 0 1  10 0 2  3 0 2
black polygon ceil 0 0 12  -8 0 3  10 0 3  10 9 3  -8 9 3
black polygon north 0 0 12  -8 9 0  10 9 0  10 9 3  -8 9 3
";
/// A sky that sends nothing: random rays find no light, so what arrives is the sources'.
const BLACK_SKY: &str = "void glow sky_glow 0 0 4 0 0 0 0\nsky_glow source sky 0 0 4 0 0 1 180\n";
const GENSKY: &str = "gensky 6 21 11 -a 46.5 -o -6.6 -m -15 +s";
const GENDAYLIT: &str = "gendaylit 6 21 11 -a 46.5 -o -6.6 -m -15 -W 700 120";

fn input() -> String {
    format!("#@mkillum i=void c=d d=clear.xml s=64\n{WIN}")
}

fn engine_output(dir: &Path, prog: &str, args: &[&str]) -> String {
    let o = Command::new(engine().program(prog))
        .args(args)
        .current_dir(dir)
        .env("RAYPATH", raypath())
        .output()
        .unwrap();
    assert!(o.status.success(), "{prog}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// Writes `files` into `dir`, the clear pane, an octree of `order` (frozen or not), and runs
/// our mkillum on the window.
fn run(dir: &Path, files: &[(&str, &str)], order: &[&str], frozen: bool) -> Output {
    for (n, t) in files {
        std::fs::write(dir.join(n), t).unwrap();
    }
    let k = standard(KLEMS_FULL);
    write_clear(&dir.join("clear.xml"), k.clone(), k, TAU);
    let mut args: Vec<&str> = if frozen { vec!["-f"] } else { vec![] };
    args.extend(order);
    let oct = Command::new(engine().program("oconv"))
        .args(&args)
        .current_dir(dir)
        .env("RAYPATH", raypath())
        .env("PATH", engine().search_path())
        .output()
        .unwrap();
    assert!(oct.status.success(), "oconv: {}", String::from_utf8_lossy(&oct.stderr));
    std::fs::write(dir.join("s.oct"), oct.stdout).unwrap();
    std::fs::write(dir.join("input.rad"), input()).unwrap();
    run_ours(dir, &["-u-", "-ab", "0"], "s.oct", "input.rad")
}

/// Irradiance on the window's outer side from the distant sources in `text`: for every
/// `M source` whose M is a `light` in `text`, L·Ω·cos θ (Ω of the disk as Radiance takes it).
fn distant_irradiance(text: &str) -> f64 {
    let t: Vec<&str> = text.split_whitespace().collect();
    let num = |i: usize| t[i].parse::<f64>().unwrap();
    let mut e = 0.0;
    for i in 1..t.len() {
        if t[i] == "source" && i + 8 < t.len() {
            let m = t[i - 1];
            let Some(l) = (1..t.len()).find(|&j| t[j] == m && t[j - 1] == "light") else { continue };
            let grey = 0.265 * num(l + 4) + 0.670 * num(l + 5) + 0.065 * num(l + 6);
            let d = [num(i + 5), num(i + 6), num(i + 7)];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let omega = 2.0 * std::f64::consts::PI * (1.0 - (0.5 * num(i + 8)).to_radians().cos());
            e += grey * omega * (-d[1] / n).max(0.0);
        }
    }
    e
}

/// Mean irradiance over the window from a sphere of radiance `l`, centre `c`, radius `r`
/// outside it: π L (r/d)² cos θ at each point (exact for a sphere wholly in front), averaged
/// on a 200 × 100 grid.
fn sphere_irradiance(l: f64, c: [f64; 3], r: f64) -> f64 {
    let (nx, nz) = (200, 100);
    let mut e = 0.0;
    for i in 0..nx {
        for j in 0..nz {
            let p = [1.0 + 2.0 * (i as f64 + 0.5) / nx as f64, 0.0, 1.0 + (j as f64 + 0.5) / nz as f64];
            let d = [c[0] - p[0], c[1] - p[1], c[2] - p[2]];
            let dd = norm(d);
            e += std::f64::consts::PI * l * (r / dd).powi(2) * (-d[1] / dd);
        }
    }
    e / (nx * nz) as f64
}

/// The run succeeded without a warning and wrote τ E within 1 %.
fn check(out: &Output, e: f64, what: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{what}: {err}");
    assert!(!err.contains("warning"), "{what}: {err}");
    let text = String::from_utf8_lossy(&out.stdout);
    let r = illum_colour(&text) * std::f64::consts::PI / (TAU * e);
    eprintln!("{what}: exitance / (τ E) = {r:.5}");
    assert!((r - 1.0).abs() < 0.01, "{what}: exitance / (τ E) = {r}\n{err}\n{text}");
}

#[test]
fn gensky_sun_with_the_room_before_or_after_the_sky() {
    let d = tempfile::tempdir().unwrap();
    let sky = engine_output(d.path(), "gensky", &GENSKY.split(' ').collect::<Vec<_>>()[1..]) + BLACK_SKY;
    let e = distant_irradiance(&sky);
    assert!(e > 0.0, "the sun must face the window:\n{sky}");
    for (order, frozen) in [
        (["room.rad", "sky.rad"], true),
        (["sky.rad", "room.rad"], true),
        (["room.rad", "sky.rad"], false),
        (["sky.rad", "room.rad"], false),
    ] {
        let d = tempfile::tempdir().unwrap();
        let out = run(d.path(), &[("room.rad", ROOM), ("sky.rad", &sky)], &order, frozen);
        check(&out, e, &format!("gensky sun, oconv {}{order:?}", if frozen { "-f " } else { "" }));
    }
}

#[test]
fn gendaylit_sun_from_a_command_in_a_scene_file() {
    // Not frozen: the octree names sky.rad, whose sun comes from a `!gendaylit` line.
    let d = tempfile::tempdir().unwrap();
    let sky = engine_output(d.path(), "gendaylit", &GENDAYLIT.split(' ').collect::<Vec<_>>()[1..]);
    let e = distant_irradiance(&sky);
    assert!(e > 0.0, "{sky}");
    let text = format!("!{GENDAYLIT}\n{BLACK_SKY}");
    let out = run(d.path(), &[("room.rad", ROOM), ("sky.rad", &text)], &["room.rad", "sky.rad"], false);
    check(&out, e, "gendaylit sun, !command, octree not frozen");
}

#[test]
fn odd_modifier_names_and_two_suns() {
    let suns = "void light sun.2-x_9 0 0 3 1e6 1e6 1e6\n\
                sun.2-x_9 source s1 0 0 4 0.3 -0.8 0.5 0.533\n\
                void light 2nd.sun-b 0 0 3 4e5 4e5 4e5\n\
                2nd.sun-b source s2 0 0 4 -0.5 -0.6 0.6 2\n";
    let e = distant_irradiance(suns);
    let d = tempfile::tempdir().unwrap();
    let out = run(d.path(), &[("room.rad", ROOM), ("suns.rad", suns)], &["room.rad", "suns.rad"], true);
    check(&out, e, "two suns with dots, dashes and digits in their names");
}

#[test]
fn sun_through_an_alias_and_a_pattern() {
    // `inherit alias` keeps the pattern (half the light), `void alias` drops it (as upstream).
    let sun = "void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 0.3 -0.8 0.5 0.533\n";
    for (alias, scale, frozen) in [("inherit", 0.5, true), ("void", 1.0, true), ("inherit", 0.5, false)] {
        let suns = format!(
            "void brightfunc dim 2 half half.cal 0\n0\n\
             dim light solar 0 0 3 2e6 2e6 2e6\n\
             {alias} alias sol-alias solar\n\
             sol-alias source sun 0 0 4 0.3 -0.8 0.5 0.533\n"
        );
        let d = tempfile::tempdir().unwrap();
        let out = run(d.path(), &[("room.rad", ROOM), ("suns.rad", &suns), ("half.cal", "half = 0.5;\n")], &["room.rad", "suns.rad"], frozen);
        check(&out, 2.0 * scale * distant_irradiance(sun), &format!("sun through '{alias} alias' of a patterned light, frozen {frozen}"));
    }
}

#[test]
fn a_glow_with_a_radius() {
    let (c, r, l) = ([2.2, -4.0, 1.8], 0.3, 50.0);
    let glow = format!(
        "void glow lamp-glow.1 0 0 4 {l} {l} {l} 10\nlamp-glow.1 sphere ball 0 0 4 {} {} {} {r}\n",
        c[0], c[1], c[2]
    );
    let d = tempfile::tempdir().unwrap();
    let out = run(d.path(), &[("room.rad", ROOM), ("glow.rad", &glow), ("sky.rad", BLACK_SKY)], &["room.rad", "glow.rad", "sky.rad"], true);
    check(&out, sphere_irradiance(l, c, r), "glow of radius 10 m, 4 m away");
}

#[test]
fn a_lamp_inside_an_instance() {
    // Upstream does not sample it as a source (rtrace -I sees nothing of it): rays aimed at it.
    let (c, r, l) = ([2.2, -4.0, 1.8], 0.3, 50.0);
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("lamp.rad"), format!("void light lamp 0 0 3 {l} {l} {l}\nlamp sphere ball 0 0 4 0 0 0 {r}\n")).unwrap();
    let lamp = engine_output(d.path(), "oconv", &["lamp.rad"]);
    std::fs::write(d.path().join("lamp.oct"), lamp).unwrap();
    let inst = format!("void instance lamp-inst 5 lamp.oct -t {} {} {} 0 0\n", c[0], c[1], c[2]);
    let out = run(d.path(), &[("room.rad", ROOM), ("inst.rad", &inst), ("sky.rad", BLACK_SKY)], &["room.rad", "inst.rad", "sky.rad"], true);
    check(&out, sphere_irradiance(l, c, r), "sphere lamp inside a translated instance");
}

/// Mean irradiance over the window from a rectangle of radiance `l` in the plane y = `y`
/// (x0..x1, z0..z1, facing the window): the view-factor integral on 100 × 50 window points
/// and 60 × 60 lamp cells.
fn rect_irradiance(l: f64, y: f64, x: [f64; 2], z: [f64; 2]) -> f64 {
    let (n, m) = ((100, 50), 60);
    let da = (x[1] - x[0]) * (z[1] - z[0]) / (m * m) as f64;
    let mut e = 0.0;
    for i in 0..n.0 {
        for j in 0..n.1 {
            let p = [1.0 + 2.0 * (i as f64 + 0.5) / n.0 as f64, 0.0, 1.0 + (j as f64 + 0.5) / n.1 as f64];
            for a in 0..m {
                for b in 0..m {
                    let q = [x[0] + (x[1] - x[0]) * (a as f64 + 0.5) / m as f64, y, z[0] + (z[1] - z[0]) * (b as f64 + 0.5) / m as f64];
                    let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                    let r2 = dot(d, d);
                    let c = -d[1] / r2.sqrt();
                    e += l * c * c / r2 * da;
                }
            }
        }
    }
    e / (n.0 * n.1) as f64
}

#[test]
fn a_light_mesh() {
    // obj2mesh -a puts the light material in the mesh; upstream does not sample its faces.
    // Rays aimed into the mesh's bounding sphere: measured 0.994 / 0.996 / 1.006 / 1.003 of
    // the exact value with 16 / 64 / 256 / 1024 rays per point (hit-or-miss at the edges).
    let d = tempfile::tempdir().unwrap();
    let l = 40.0;
    std::fs::write(d.path().join("lamp.mat"), format!("void light lamp.mat-1 0 0 3 {l} {l} {l}\n")).unwrap();
    std::fs::write(
        d.path().join("lamp.obj"),
        "v 1.6 -3 1.1\nv 2.4 -3 1.1\nv 2.4 -3 1.9\nv 1.6 -3 1.9\nusemtl lamp.mat-1\nf 4 3 2 1\n",
    )
    .unwrap();
    engine_output(d.path(), "obj2mesh", &["-a", "lamp.mat", "lamp.obj", "lamp.rtm"]);
    let out = run(d.path(), &[("room.rad", ROOM), ("mesh.rad", "void mesh panel 1 lamp.rtm 0 0\n"), ("sky.rad", BLACK_SKY)], &["room.rad", "mesh.rad", "sky.rad"], true);
    check(&out, rect_irradiance(l, -3.0, [1.6, 2.4], [1.1, 1.9]), "light mesh (a 0.8 m square panel 3 m away)");
}

#[test]
fn a_sun_inside_an_instance_is_refused_with_the_reason() {
    // Upstream ignores a distant source inside an instance: no ray ever reaches it.
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("sun.rad"), "void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 0.3 -0.8 0.5 0.533\n").unwrap();
    let sun = engine_output(d.path(), "oconv", &["sun.rad"]);
    std::fs::write(d.path().join("sun.oct"), sun).unwrap();
    let out = run(d.path(), &[("room.rad", ROOM), ("inst.rad", "void instance isun 1 sun.oct 0 0\n")], &["room.rad", "inst.rad"], true);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    for w in ["source 'sun'", "solar", "instance 'isun'", "top-level scene"] {
        assert!(err.contains(w), "'{w}' missing in: {err}");
    }
    assert!(out.stdout.is_empty());
}

#[test]
fn the_demo_sun_only_room() {
    use cfsrad::scene::{BuildOptions, MkillumSettings, Pane, Scene};
    let d = tempfile::tempdir().unwrap();
    let k = standard(KLEMS_FULL);
    let xml = d.path().join("clear.xml");
    write_clear(&xml, k.clone(), k, TAU);
    let pane = Pane::Cfs {
        xml,
        settings: MkillumSettings {
            samples: 64,
            lights: false,
            up: "+Z".into(),
            extra: vec![],
        },
    };
    let w = cfsrad::demo::upper_window(pane);
    let area = (w.x1 - w.x0) * (w.z1 - w.z0);
    let scene = Scene::new()
        .room(cfsrad::demo::room())
        .window(w.clone())
        .sky(cfsrad::demo::sky(6, 21))
        .sun_only(true);
    let opts = BuildOptions {
        mkillum: Some(ours()),
        mkillum_options: cfsrad::radiance::RenderOptions {
            ab: Some(0),
            extra: vec!["-u-".into()],
            ..Default::default()
        },
        ..Default::default()
    };
    let built = scene.build(engine(), &d.path().join("sun_only"), &opts).unwrap();
    for (win, log) in &built.mkillum_log {
        assert!(!log.contains("warning"), "{win}: {log}");
    }
    let sky = built.sky.as_ref().unwrap();
    let e = cfsrad::demo::sun_on_upper_window(&sky.text).unwrap() / 179.0 / area;
    let text = std::fs::read_to_string(built.dir.join(format!("{}_illum.rad", w.name))).unwrap();
    let r = illum_colour(&text) * std::f64::consts::PI / (TAU * e);
    eprintln!("demo sun-only room, 21 June: exitance / (τ E) = {r:.5}");
    assert!((r - 1.0).abs() < 0.01, "exitance / (τ E) = {r}");
}

#[test]
fn the_octree_reader_agrees_with_oconv() {
    // What oconv -f stores, read back: types, modifiers, names, string and real arguments.
    let d = tempfile::tempdir().unwrap();
    let text = "void brightfunc dim 2 half half.cal 0\n0\n\
                dim light solar 0 0 3 123456.789 0.001 -2.5e-7\n\
                inherit alias sol-alias solar\n\
                sol-alias source sun 0 0 4 0.3 -0.8 0.5 0.533\n\
                void plastic grey 0 0 5 0.5 0.5 0.5 0 0\n\
                grey polygon floor 0 0 12 -1 -1 0  1 -1 0  1 1 0  -1 1 0\n";
    std::fs::write(d.path().join("a.rad"), text).unwrap();
    std::fs::write(d.path().join("half.cal"), "half = 0.5;\n").unwrap();
    let oct = d.path().join("a.oct");
    let o = Command::new(engine().program("oconv")).args(["-f", "a.rad"]).current_dir(d.path()).env("RAYPATH", raypath()).output().unwrap();
    assert!(o.status.success());
    std::fs::write(&oct, o.stdout).unwrap();
    let t = cfsrad::radiance::octree::read(&oct).unwrap();
    assert!(t.frozen());
    let got: Vec<(&str, Option<usize>, &str)> = t.objects.iter().map(|o| (o.otype.as_str(), o.modifier, o.name.as_str())).collect();
    assert_eq!(
        got,
        vec![
            ("brightfunc", None, "dim"),
            ("light", Some(0), "solar"),
            ("alias", Some(1), "sol-alias"),
            ("source", Some(2), "sun"),
            ("plastic", None, "grey"),
            ("polygon", Some(4), "floor"),
        ]
    );
    assert_eq!(t.objects[0].sargs, vec!["half", "half.cal"]);
    for (v, want) in t.objects[1].rargs.iter().zip([123456.789, 0.001, -2.5e-7]) {
        // 31 bits of mantissa
        assert!((v - want).abs() <= 1e-9 * want.abs(), "{v} vs {want}");
    }
    assert_eq!(t.objects[5].rargs.len(), 12);
    // Without -f: the scene file's name, no objects.
    let o = Command::new(engine().program("oconv")).args(["a.rad"]).current_dir(d.path()).env("RAYPATH", raypath()).output().unwrap();
    std::fs::write(&oct, o.stdout).unwrap();
    let t = cfsrad::radiance::octree::read(&oct).unwrap();
    assert_eq!(t.files, vec!["a.rad"]);
    assert!(t.objects.is_empty() && t.object_count == 6);
}
