//! The window as the room sees it (issue 25): a `d=file.xml` surface reflects the room's
//! light with the file's room-side block, as upstream's BSDF material does.
//!
//! - Which block: upstream's BSDF material reflects light arriving on the side its normal
//!   points to (the room) with `Reflection Back`, not `Reflection Front`.
//! - Why not the illum's alternate material: the renderer shows it to eye rays only; an
//!   ambient ray that hits an `illum` sees black, so the reflection would be lost.
//! - The reflecting layer mkillum writes: against an exact one-bounce answer (a Lambertian
//!   reflection block lit by a small lamp), against the BSDF material with its transmission
//!   removed, for eye rays and for the sun's shadow rays.
//! - Files without a room-side block: the output is exactly what it was.
#![allow(dead_code, clippy::needless_range_loop)]

#[path = "common/bsdf.rs"]
mod cb;
#[path = "common/mkillum.rs"]
mod cm;
#[path = "common/layer.rs"]
mod layer;

use layer::{lambertian, without_layer};

use cfsrad::basis::{self, KLEMS_FULL};
use cfsrad::bsdf::{Direction, Matrix};
use std::f64::consts::PI;
use std::path::Path;

const WINDOW: &str = "polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
const SKY: &str = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
/// Black walls, floor and ceiling around the window x 1..3, z 1..2 in the plane y = 0.
const ROOM: &str = "void plastic black 0 0 5 0 0 0 0 0
black polygon s_low 0 0 12  -4 0 0  8 0 0  8 0 1  -4 0 1
black polygon s_high 0 0 12  -4 0 2  8 0 2  8 0 3  -4 0 3
black polygon s_w 0 0 12  -4 0 1  1 0 1  1 0 2  -4 0 2
black polygon s_e 0 0 12  3 0 1  8 0 1  8 0 2  3 0 2
black polygon floor 0 0 12  -4 0 0  -4 6 0  8 6 0  8 0 0
black polygon ceil 0 0 12  -4 0 3  8 0 3  8 6 3  -4 6 3
black polygon north 0 0 12  -4 6 0  8 6 0  8 6 3  -4 6 3
black polygon west 0 0 12  -4 0 0  -4 6 0  -4 6 3  -4 0 3
black polygon east 0 0 12  8 0 0  8 6 0  8 6 3  8 0 3
";
/// A small lamp 2 m in front of the window, lighting it (radiance L, radius A).
const LAMP_C: [f64; 3] = [2.0, 2.0, 1.5];
const LAMP_L: f64 = 1000.0;
const LAMP_A: f64 = 0.05;
const TAU: f64 = 0.6;
const RHO: f64 = 0.5;

fn lamp() -> String {
    format!(
        "void light lampm 0 0 3 {LAMP_L} {LAMP_L} {LAMP_L}\nlampm sphere lamp 0 0 4 {} {} {} {LAMP_A}\n",
        LAMP_C[0], LAMP_C[1], LAMP_C[2]
    )
}

/// Sensors facing the window; the lamp is behind each of them, so they see only the window.
fn sensors() -> Vec<([f64; 3], [f64; 3])> {
    [[2.0, 1.0, 1.5], [1.6, 0.6, 1.2], [2.5, 1.2, 1.8], [1.2, 0.8, 1.5]].iter().map(|p| (*p, [0.0, -1.0, 0.0])).collect()
}

/// Irradiance on the window plane (facing the room) at `x` from the lamp: L Ω cosθ.
fn lamp_on_window(x: [f64; 3]) -> f64 {
    let d = [LAMP_C[0] - x[0], LAMP_C[1] - x[1], LAMP_C[2] - x[2]];
    let r = cm::norm(d);
    let omega = 2.0 * PI * (1.0 - (1.0 - (LAMP_A / r).powi(2)).sqrt());
    LAMP_L * omega * d[1] / r
}

/// The exact one-bounce answer at a sensor: ∫ (ρ/π) E_lamp(x) cosθ_w cosθ_s / r² dA over the
/// window (midpoint grid of 400 × 200 cells, converged to 1e-5 here).
fn reflected_exact(p: [f64; 3], n: [f64; 3]) -> f64 {
    one_bounce(p, n, (400, 200), lamp_on_window)
}

/// ∫ (ρ/π) E(x) cosθ_w cosθ_s / r² dA over the window (x 1..3, z 1..2 at y = 0, facing +y)
/// for the irradiance `e` on it, a midpoint grid of `cells`.
fn one_bounce(p: [f64; 3], n: [f64; 3], cells: (usize, usize), e: impl Fn([f64; 3]) -> f64) -> f64 {
    let (nu, nv) = cells;
    let da = 2.0 / (nu * nv) as f64;
    let mut sum = 0.0;
    for i in 0..nu {
        for j in 0..nv {
            let x = [1.0 + 2.0 * (i as f64 + 0.5) / nu as f64, 0.0, 1.0 + (j as f64 + 0.5) / nv as f64];
            let d = [p[0] - x[0], p[1] - x[1], p[2] - x[2]];
            let r2 = cm::dot(d, d);
            let (cw, cs) = (d[1] / r2.sqrt(), -cm::dot(d, n) / r2.sqrt());
            if cw > 0.0 && cs > 0.0 {
                sum += RHO / PI * e(x) * cw * cs / r2 * da;
            }
        }
    }
    sum
}

/// The window's own (transmitted) light at a sensor: a Lambertian emitter of τ/2 (a vertical
/// window under a uniform sky of radiance 1).
fn transmitted_exact(p: [f64; 3], n: [f64; 3]) -> f64 {
    let poly = [[1.0, 0.0, 1.0], [1.0, 0.0, 2.0], [3.0, 0.0, 2.0], [3.0, 0.0, 1.0]];
    TAU / 2.0 * cfsrad::reference::projected_solid_angle(&poly, p, n)
}

/// Runs our mkillum on the window with `file` and `opts` (the #@mkillum line's extra
/// variables); returns the output text.
fn mkillum(dir: &Path, file: &str, vars: &str) -> String {
    let win = format!("#@mkillum i=void c=d d={file} s=64 {vars}\nvoid {WINDOW}");
    let out = cm::mkillum_in(dir, &[SKY, ROOM, &lamp()], &win, &["-u-", "-ab", "0"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

const RENDER: [&str; 12] = ["-ab", "1", "-ad", "8192", "-as", "0", "-aa", "0", "-lw", "1e-6", "-ds", "0.02"];

#[test]
fn the_bsdf_material_reflects_room_light_with_reflection_back() {
    let d = tempfile::tempdir().unwrap();
    let r = lambertian(RHO);
    cb::wrap_bsdf(d.path(), "rb", "kf", &[(Direction::ReflectionBack, &r)]);
    cb::wrap_bsdf(d.path(), "rf", "kf", &[(Direction::ReflectionFront, &r)]);
    let pts = sensors();
    let mut got = Vec::new();
    for (name, mat) in [
        ("rb", "void BSDF wm 6 0 rb.xml 0 0 1 . 0 0".to_string()),
        ("rf", "void BSDF wm 6 0 rf.xml 0 0 1 . 0 0".to_string()),
        ("plastic", format!("void plastic wm 0 0 5 {RHO} {RHO} {RHO} 0 0")),
        ("rf, the window turned round", "void BSDF wm 6 0 rf.xml 0 0 1 . 0 0".to_string()),
    ] {
        // Turned round: the same polygon with its vertices reversed (normal out of the room).
        let win = if name.contains("round") { "polygon win 0 0 12  3 0 1  3 0 2  1 0 2  1 0 1\n" } else { WINDOW };
        std::fs::write(d.path().join("w.rad"), format!("{mat}\nwm {win}")).unwrap();
        std::fs::write(d.path().join("room.rad"), ROOM).unwrap();
        std::fs::write(d.path().join("lamp.rad"), lamp()).unwrap();
        let oct = cm::oconv(d.path(), &["room.rad", "lamp.rad", "w.rad"], "w.oct");
        let e = cm::irradiance(d.path(), &oct, &pts, &RENDER);
        eprintln!("room-side reflection, window of {name}: {e:.5?}");
        got.push(e);
    }
    for k in 0..pts.len() {
        let exact = reflected_exact(pts[k].0, pts[k].1);
        eprintln!("sensor {k}: exact {exact:.5}, BSDF Reflection Back {:.5}, plastic {:.5}, turned round with Reflection Front {:.5}", got[0][k], got[2][k], got[3][k]);
        assert!((got[0][k] / exact - 1.0).abs() < 0.03, "Reflection Back {} vs exact {exact}", got[0][k]);
        assert!((got[2][k] / exact - 1.0).abs() < 0.03, "plastic {} vs exact {exact}", got[2][k]);
        assert!(got[1][k] < 1e-6 * exact, "Reflection Front reflects on the room side: {}", got[1][k]);
        assert!((got[3][k] / exact - 1.0).abs() < 0.03, "turned round, Reflection Front {} vs exact {exact}", got[3][k]);
    }
}

#[test]
fn an_illum_alternate_is_black_to_ambient_rays() {
    // Why the reflection cannot be the emitter's alternate material: the same illum with a
    // void and with a plastic (ρ = 0.5) alternate gives the same light at -ab 1.
    let d = tempfile::tempdir().unwrap();
    let pts = sensors();
    let mut got = Vec::new();
    for alt in ["0", "1 wallmat"] {
        let s = format!("void plastic wallmat 0 0 5 {RHO} {RHO} {RHO} 0 0\nvoid illum wm {alt} 0 3 0.3 0.3 0.3\nwm {WINDOW}");
        std::fs::write(d.path().join("w.rad"), s).unwrap();
        std::fs::write(d.path().join("room.rad"), ROOM).unwrap();
        std::fs::write(d.path().join("lamp.rad"), lamp()).unwrap();
        let oct = cm::oconv(d.path(), &["room.rad", "lamp.rad", "w.rad"], "w.oct");
        got.push(cm::irradiance(d.path(), &oct, &pts, &RENDER));
    }
    eprintln!("illum, void alternate {:.5?}; plastic alternate {:.5?}", got[0], got[1]);
    for k in 0..pts.len() {
        let r = reflected_exact(pts[k].0, pts[k].1);
        assert!((got[1][k] - got[0][k]).abs() < 1e-3 * r, "the alternate reflected: {} vs {}", got[1][k], got[0][k]);
    }
}

/// The window file: Lambertian transmission τ and, if `refl`, a room-side block `refl`.
fn window_file(dir: &Path, name: &str, refl: Option<(Direction, f64)>) {
    window_file_with(dir, name, &lambertian(TAU), refl)
}

fn window_file_with(dir: &Path, name: &str, t: &Matrix, refl: Option<(Direction, f64)>) {
    let r = refl.map(|(dir, v)| (dir, lambertian(v)));
    let mut comps = vec![(Direction::TransmissionFront, t)];
    if let Some((dir, m)) = &r {
        comps.push((*dir, m));
    }
    cb::wrap_bsdf(dir, name, "kf", &comps);
}

#[test]
fn the_output_reflects_as_the_exact_one_bounce_answer_and_the_bsdf_material() {
    let d = tempfile::tempdir().unwrap();
    window_file(d.path(), "win", Some((Direction::ReflectionBack, RHO)));
    let text = mkillum(d.path(), "win.xml", "l+");
    assert!(text.contains("void BRTDfunc illum_mat.refl\n10 0 0 0 1 1 1 0 0 0 .\n0\n9 0.500000 0.500000 0.500000 0 0 0 0 0 0\n"), "{text}");
    std::fs::write(d.path().join("out.rad"), &text).unwrap();
    std::fs::write(d.path().join("bare.rad"), without_layer(&text)).unwrap();
    let lit = cm::oconv(d.path(), &["part1.rad", "part2.rad", "out.rad"], "lit.oct");
    let bare = cm::oconv(d.path(), &["part1.rad", "part2.rad", "bare.rad"], "bare.oct");
    let pts = sensors();
    let with = cm::irradiance(d.path(), &lit, &pts, &RENDER);
    let today = cm::irradiance(d.path(), &bare, &pts, &RENDER);
    // (a) the BSDF material with the transmission removed, same room and lamp.
    cb::wrap_bsdf(d.path(), "rb", "kf", &[(Direction::ReflectionBack, &lambertian(RHO))]);
    std::fs::write(d.path().join("m.rad"), format!("void BSDF wm 6 0 rb.xml 0 0 1 . 0 0\nwm {WINDOW}")).unwrap();
    let mat = cm::oconv(d.path(), &["part1.rad", "part2.rad", "m.rad"], "mat.oct");
    let material = cm::irradiance(d.path(), &mat, &pts, &RENDER);
    for k in 0..pts.len() {
        let (p, n) = pts[k];
        let (t, r) = (transmitted_exact(p, n), reflected_exact(p, n));
        let ours = with[k] - today[k];
        eprintln!(
            "sensor {k}: transmitted exact {t:.5} rendered {:.5}; reflected exact {r:.5}, ours {ours:.5} ({:+.2} %), BSDF material {:.5} ({:+.2} %)",
            today[k],
            100.0 * (ours / r - 1.0),
            material[k],
            100.0 * (material[k] / r - 1.0)
        );
        assert!((today[k] / t - 1.0).abs() < 0.01, "transmitted {} vs {t}", today[k]);
        assert!((ours / r - 1.0).abs() < 0.02, "reflected {ours} vs exact {r}");
        assert!((ours / material[k] - 1.0).abs() < 0.03, "ours {ours} vs BSDF material {}", material[k]);
        assert!((with[k] / (t + r) - 1.0).abs() < 0.01, "total {} vs exact {}", with[k], t + r);
    }
}

/// Radiance seen along a ray (rtrace without -I), brightness.
fn radiance(dir: &Path, oct: &Path, org: [f64; 3], dirn: [f64; 3]) -> f64 {
    radiance_with(dir, oct, org, dirn, &["-ab", "0"])
}

fn radiance_with(dir: &Path, oct: &Path, org: [f64; 3], dirn: [f64; 3], opts: &[&str]) -> f64 {
    let mut c = cm::engine().command("rtrace");
    c.args(["-h", "-ov", "-u-"]).args(opts).arg(oct).current_dir(dir).env("RAYPATH", cm::raypath());
    c.stdin(std::process::Stdio::piped()).stdout(std::process::Stdio::piped());
    let mut child = c.spawn().unwrap();
    use std::io::Write;
    let line = format!("{} {} {} {} {} {}\n", org[0], org[1], org[2], dirn[0], dirn[1], dirn[2]);
    child.stdin.take().unwrap().write_all(line.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let v: Vec<f64> = String::from_utf8_lossy(&out.stdout).split_whitespace().map(|w| w.parse().unwrap()).collect();
    0.265 * v[0] + 0.670 * v[1] + 0.065 * v[2]
}

#[test]
fn eye_rays_see_emission_plus_reflection_and_the_sun_stays_blocked() {
    let d = tempfile::tempdir().unwrap();
    window_file(d.path(), "win", Some((Direction::ReflectionBack, RHO)));
    for l in ["l+", "l-"] {
        let text = mkillum(d.path(), "win.xml", l);
        std::fs::write(d.path().join("out.rad"), &text).unwrap();
        let lit = cm::oconv(d.path(), &["part0.rad", "part1.rad", "part2.rad", "out.rad"], "lit.oct");
        // Eye ray to the window's centre: the light's τ/2 (l+; an illum shows what is behind
        // it, the sky of radiance 1) plus ρ E / π, E the lamp's irradiance there.
        let c = [2.0, 0.0, 1.5];
        let seen = radiance(d.path(), &lit, [2.0, 1.0, 1.5], [0.0, -1.0, 0.0]);
        let behind = if l == "l+" { TAU / 2.0 } else { 1.0 };
        let exact = behind + RHO / PI * lamp_on_window(c);
        eprintln!("{l}: eye ray at the window centre {seen:.5}, exact {exact:.5}");
        assert!((seen / exact - 1.0).abs() < 0.005, "{seen} vs {exact}");
    }
    // The sun's shadow rays pass the layer and stop at the light (l+), as without it.
    let sun = "void light sunm 0 0 3 1e5 1e5 1e5\nsunm source sun 0 0 4 0 -1 1 0.533\n";
    let win = format!("#@mkillum i=void c=d d=win.xml s=64 l+\nvoid {WINDOW}");
    let out = cm::mkillum_in(d.path(), &[sun, ROOM], &win, &["-u-", "-ab", "0"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    std::fs::write(d.path().join("sun_out.rad"), &text).unwrap();
    std::fs::write(d.path().join("sun_bare.rad"), without_layer(&text)).unwrap();
    std::fs::write(d.path().join("sun.rad"), sun).unwrap();
    std::fs::write(d.path().join("room.rad"), ROOM).unwrap();
    let a = cm::oconv(d.path(), &["sun.rad", "room.rad", "sun_out.rad"], "a.oct");
    let b = cm::oconv(d.path(), &["sun.rad", "room.rad", "sun_bare.rad"], "b.oct");
    let floor: Vec<([f64; 3], [f64; 3])> = (0..5).map(|k| ([1.2 + 0.4 * k as f64, 1.5, 0.001], [0.0, 0.0, 1.0])).collect();
    let (ea, eb) = (cm::irradiance(d.path(), &a, &floor, &["-ab", "0"]), cm::irradiance(d.path(), &b, &floor, &["-ab", "0"]));
    let beam = 1e5 * 2.0 * PI * (1.0 - (0.533f64 / 2.0).to_radians().cos()) * 0.5f64.sqrt();
    eprintln!("sun patch on the floor: with the layer {ea:.3?}, without {eb:.3?} (the beam alone would be {beam:.0})");
    for k in 0..floor.len() {
        assert!((ea[k] - eb[k]).abs() <= 1e-6 * eb[k].abs().max(1.0), "{} vs {}", ea[k], eb[k]);
        assert!(ea[k] < 0.5 * beam, "the sun came through: {}", ea[k]);
    }
}

#[test]
fn files_without_a_room_side_block_give_the_same_output_as_before() {
    let d = tempfile::tempdir().unwrap();
    // A directional transmission, so that the output has data files to compare.
    let k = basis::standard(KLEMS_FULL);
    let t = cb::test_matrix(k.clone(), k, 0.5, 0.1, 0.1, 7);
    window_file_with(d.path(), "plain", &t, None);
    window_file_with(d.path(), "front", &t, Some((Direction::ReflectionFront, RHO)));
    window_file_with(d.path(), "back", &t, Some((Direction::ReflectionBack, RHO)));
    for l in ["l+", "l-"] {
        let read = |dir: &Path| -> Vec<(String, Vec<u8>)> {
            let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|x| x == "dat" || x == "cal"))
                .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
                .collect();
            v.sort();
            v
        };
        let mut runs = Vec::new();
        for f in ["plain", "front", "back"] {
            let sub = d.path().join(format!("{f}{l}"));
            std::fs::create_dir(&sub).unwrap();
            std::fs::copy(d.path().join(format!("{f}.xml")), sub.join("w.xml")).unwrap();
            let text = mkillum(&sub, "w.xml", l);
            runs.push((text, read(&sub)));
        }
        assert_eq!(runs[0].0, runs[1].0, "a Reflection Front block changed the output ({l})");
        assert_eq!(runs[0].1, runs[1].1);
        assert!(!runs[0].0.contains("BRTDfunc") && !runs[0].1.is_empty(), "{:?}", runs[0].1.len());
        // The room-side block adds the layer after the emitter and changes nothing else.
        assert_eq!(without_layer(&runs[2].0), runs[0].0, "{l}");
        assert_eq!(runs[2].1, runs[0].1);
        assert!(runs[2].0.contains("illum_mat.refl polygon win.refl"), "{}", runs[2].0);
    }
}

#[test]
fn the_cell_mean_output_keeps_its_averaging_behind_the_layer() {
    // r=c decodes the renderer's source partition from the shadow ray; the ray now reaches
    // the emitter through the layer. Black room: the layer reflects nothing, so the sensor
    // values must be those without the room-side block.
    let d = tempfile::tempdir().unwrap();
    let k = basis::standard(KLEMS_FULL);
    let t = cb::test_matrix(k.clone(), k, 0.5, 0.1, 0.1, 9);
    window_file_with(d.path(), "plain", &t, None);
    window_file_with(d.path(), "back", &t, Some((Direction::ReflectionBack, 0.4)));
    let pts = vec![
        ([2.0, 1.0, 1.5], [0.0, -1.0, 0.0]),
        ([2.0, 2.0, 1.5], [0.0, -1.0, 0.0]),
        ([1.5, 0.5, 1.2], [0.0, -1.0, 0.0]),
        ([2.0, 1.5, 0.8], [0.0, 0.0, 1.0]),
        ([2.0, 0.3, 2.2], [0.0, 0.0, -1.0]),
    ];
    let mut got = Vec::new();
    for f in ["plain", "back"] {
        for r in ["r=p", "r=c"] {
            let sub = d.path().join(format!("{f}{r}"));
            std::fs::create_dir(&sub).unwrap();
            std::fs::copy(d.path().join(format!("{f}.xml")), sub.join("w.xml")).unwrap();
            let win = format!("#@mkillum i=void c=d d=w.xml s=128 l+ {r}\nvoid {WINDOW}");
            let out = cm::mkillum_in(&sub, &[SKY, ROOM], &win, &["-u-", "-ab", "0"]);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            std::fs::write(sub.join("out.rad"), &out.stdout).unwrap();
            let oct = cm::oconv(&sub, &["part1.rad", "out.rad"], "o.oct");
            got.push(cm::irradiance(&sub, &oct, &pts, &["-ab", "0"]));
        }
    }
    eprintln!("black room, r=p / r=c without the block {:.5?} / {:.5?}; with it {:.5?} / {:.5?}", got[0], got[1], got[2], got[3]);
    for k in 0..pts.len() {
        assert!((got[2][k] - got[0][k]).abs() <= 1e-6 * got[0][k], "r=p: {} vs {}", got[2][k], got[0][k]);
        assert!((got[3][k] - got[1][k]).abs() <= 1e-6 * got[1][k], "r=c: {} vs {}", got[3][k], got[1][k]);
    }
    // And r=c still differs from r=p where it matters (the sensor facing the window below it).
    assert!((got[3][2] / got[2][2] - 1.0).abs() > 0.01, "{} vs {}", got[3][2], got[2][2]);
}

/// A glowing wall (radiance 10, not a light source: only ambient rays find it) 2 m in front of
/// the window, facing it.
const LIT_WALL: &str = "void glow wallglow 0 0 4 10 10 10 0\nwallglow polygon lit 0 0 12  1 2 1  3 2 1  3 2 2  1 2 2\n";
const LIT_WALL_POLY: [[f64; 3]; 4] = [[1.0, 2.0, 1.0], [3.0, 2.0, 1.0], [3.0, 2.0, 2.0], [1.0, 2.0, 2.0]];

/// Our output with and without its layer, the BSDF material (reflection only) and a plastic
/// window, each with the lit wall and the black room: octrees in that order.
fn lit_wall_scenes(d: &Path) -> Vec<std::path::PathBuf> {
    window_file(d, "win", Some((Direction::ReflectionBack, RHO)));
    let text = mkillum(d, "win.xml", "l+");
    std::fs::write(d.join("out.rad"), &text).unwrap();
    std::fs::write(d.join("bare.rad"), without_layer(&text)).unwrap();
    std::fs::write(d.join("wall.rad"), LIT_WALL).unwrap();
    cb::wrap_bsdf(d, "rb", "kf", &[(Direction::ReflectionBack, &lambertian(RHO))]);
    std::fs::write(d.join("m.rad"), format!("void BSDF wm 6 0 rb.xml 0 0 1 . 0 0\nwm {WINDOW}")).unwrap();
    std::fs::write(d.join("p.rad"), format!("void plastic wm 0 0 5 {RHO} {RHO} {RHO} 0 0\nwm {WINDOW}")).unwrap();
    [("out.rad", "lit.oct"), ("bare.rad", "bare.oct"), ("m.rad", "mat.oct"), ("p.rad", "pl.oct")]
        .iter()
        .map(|(f, name)| cm::oconv(d, &["part1.rad", "wall.rad", f], name))
        .collect()
}

#[test]
fn the_layer_reflects_indirect_light_as_the_exact_answer() {
    // Seen by the eye, the layer's reflection of the wall is its own top-level ambient
    // calculation (all -ad samples): at five points of the window the layer adds ρ E / π,
    // E = 10 × the wall's projected solid angle there; the BSDF material as a second opinion.
    let d = tempfile::tempdir().unwrap();
    let oct = lit_wall_scenes(d.path());
    let opts = ["-ab", "1", "-ad", "8192", "-as", "0", "-aa", "0", "-lw", "1e-6"];
    for x in [[2.0, 1.5], [1.2, 1.1], [2.8, 1.9], [1.5, 1.8], [2.6, 1.2]] {
        let (org, dir) = ([x[0], 1.0, x[1]], [0.0, -1.0, 0.0]);
        let at = |k: usize| radiance_with(d.path(), &oct[k], org, dir, &opts);
        let (ours, material) = (at(0) - at(1), at(2));
        let p = [x[0], 1e-4, x[1]];
        let exact = RHO / PI * 10.0 * cfsrad::reference::projected_solid_angle(&LIT_WALL_POLY, p, [0.0, 1.0, 0.0]);
        eprintln!("lit wall, window point {x:?}: exact {exact:.5}, ours {ours:.5} ({:+.2} %), BSDF material {material:.5} ({:+.2} %)", 100.0 * (ours / exact - 1.0), 100.0 * (material / exact - 1.0));
        assert!((ours / exact - 1.0).abs() < 0.01, "ours {ours} vs exact {exact}");
        assert!((material / exact - 1.0).abs() < 0.03, "BSDF material {material} vs exact {exact}");
    }
}

/// Sensors facing the window, the wall lit only by ambient rays: `-ab 2`, where each ambient
/// sample on the window starts a hemisphere of about one sample. Prints the correlated (`-u-`)
/// figures and the mean of `RUNS` uncorrelated (`-u+`) runs against the exact answer, for ours,
/// the BSDF material and a plastic window (docs/mkillum.md, "Indirect light"). Also a plastic
/// window alone, with and without a tiny lamp elsewhere that adds 7e-5. A measurement:
///   cargo test --release --test mkillum_reflection -- --ignored --nocapture lit_wall
#[test]
#[ignore = "a measurement (uncorrelated runs are seeded from the clock)"]
fn lit_wall_sensors_correlated_and_uncorrelated() {
    const RUNS: usize = 8;
    let d = tempfile::tempdir().unwrap();
    let oct = lit_wall_scenes(d.path());
    let pts = sensors();
    let opts = |u: &'static str| ["-ab", "2", "-ad", "8192", "-as", "0", "-aa", "0", "-lw", "1e-6", u];
    let mean = |o: &Path| -> Vec<f64> {
        let mut s = vec![0.0; pts.len()];
        for _ in 0..RUNS {
            let e = cm::irradiance(d.path(), o, &pts, &opts("-u+"));
            s.iter_mut().zip(e).for_each(|(a, b)| *a += b / RUNS as f64);
        }
        s
    };
    let corr: Vec<Vec<f64>> = oct.iter().map(|o| cm::irradiance(d.path(), o, &pts, &opts("-u-"))).collect();
    let unc: Vec<Vec<f64>> = oct.iter().map(|o| mean(o)).collect();
    for k in 0..pts.len() {
        let exact = lit_wall_exact(pts[k].0, pts[k].1);
        let pc = |v: f64| 100.0 * (v / exact - 1.0);
        let (oc, ou) = (corr[0][k] - corr[1][k], unc[0][k] - unc[1][k]);
        eprintln!(
            "sensor {k}: exact {exact:.4}; -u-: ours {oc:.4} ({:+.1} %), BSDF {:.4} ({:+.1} %), plastic {:.4} ({:+.1} %); -u+ mean of {RUNS}: ours {ou:.4} ({:+.1} %), BSDF {:.4} ({:+.1} %), plastic {:.4} ({:+.1} %)",
            pc(oc), corr[2][k], pc(corr[2][k]), corr[3][k], pc(corr[3][k]), pc(ou), unc[2][k], pc(unc[2][k]), unc[3][k], pc(unc[3][k])
        );
    }
    // The same correlation without our output: a plastic window, and a tiny lamp elsewhere.
    std::fs::write(d.path().join("tiny.rad"), "void light tm 0 0 3 0.3 0.3 0.3\ntm sphere tiny 0 0 4 -2 3 1.5 0.05\n").unwrap();
    let with_lamp = cm::oconv(d.path(), &["part1.rad", "wall.rad", "p.rad", "tiny.rad"], "pl_lamp.oct");
    let lamp_only = cm::oconv(d.path(), &["part1.rad", "tiny.rad"], "lamp.oct");
    let (lc, lu, l0) = (cm::irradiance(d.path(), &with_lamp, &pts, &opts("-u-")), mean(&with_lamp), cm::irradiance(d.path(), &lamp_only, &pts, &opts("-u-")));
    for k in 0..pts.len() {
        let exact = lit_wall_exact(pts[k].0, pts[k].1);
        eprintln!("sensor {k}: plastic window, a tiny lamp elsewhere (alone {:.1e}): -u- {:.4} ({:+.1} %), -u+ mean {:.4} ({:+.1} %)", l0[k], lc[k], 100.0 * (lc[k] / exact - 1.0), lu[k], 100.0 * (lu[k] / exact - 1.0));
    }
}

/// The exact one-bounce light of the lit wall reflected by a Lambertian window (ρ) at a sensor
/// (midpoint grid, 200 × 100 cells).
fn lit_wall_exact(p: [f64; 3], n: [f64; 3]) -> f64 {
    one_bounce(p, n, (200, 100), |x| 10.0 * cfsrad::reference::projected_solid_angle(&LIT_WALL_POLY, x, [0.0, 1.0, 0.0]))
}
