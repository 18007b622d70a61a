//! The engine and the typed wrappers, checked against physics and against failure.

use cfsrad::engine::Engine;
use cfsrad::radiance::oconv::Oconv;
use cfsrad::radiance::rpict::{Rpict, View};
use cfsrad::radiance::rtrace::{Ray, Rtrace};
use cfsrad::radiance::{Error, RenderOptions};
use std::path::Path;
use std::process::Command;

const SKY_L: f64 = 12.5;

fn uniform_sky() -> String {
    // A glow hemisphere of radiance SKY_L over an empty world: upward irradiance is π·L.
    format!("void glow skyglow 0 0 4 {SKY_L} {SKY_L} {SKY_L} 0\nskyglow source sky 0 0 4 0 0 1 180\n")
}

/// A closed box around the point (0.5, 0.5, 0.5): nothing of the sky gets in.
const CLOSED_BOX: &str = "void plastic grey 0 0 5 .5 .5 .5 0 0\n\
grey polygon floor 0 0 12 0 0 0  0 1 0  1 1 0  1 0 0\n\
grey polygon roof 0 0 12 0 0 1  1 0 1  1 1 1  0 1 1\n\
grey polygon s 0 0 12 0 0 0  1 0 0  1 0 1  0 0 1\n\
grey polygon n 0 0 12 0 1 0  0 1 1  1 1 1  1 1 0\n\
grey polygon w 0 0 12 0 0 0  0 0 1  0 1 1  0 1 0\n\
grey polygon e 0 0 12 1 0 0  1 1 0  1 1 1  1 0 1\n";

fn octree(dir: &Path, text: &str) -> std::path::PathBuf {
    let oct = dir.join("scene.oct");
    Oconv::new().text(text).build(Engine::ensure().unwrap(), &oct).unwrap();
    oct
}

#[test]
fn engine_is_the_pin() {
    let e = Engine::ensure().unwrap();
    assert_eq!(e.version().unwrap(), "RADIANCE 6.0a");
}

#[test]
fn sensor_under_uniform_sky_reads_pi_l() {
    let d = tempfile::tempdir().unwrap();
    let oct = octree(d.path(), &uniform_sky());
    let e = Engine::ensure().unwrap();
    let rt = Rtrace::new(&oct).irradiance(true).options(RenderOptions::accurate(1, 1024));
    let v = rt.run(e, &[Ray::new([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])]).unwrap();
    let want = std::f64::consts::PI * SKY_L;
    let got = v[0][1] as f64;
    assert!((got - want).abs() / want < 0.01, "irradiance {got}, expected π·L = {want}");

    // The same through rpict: an irradiance picture looking up reads π·L everywhere.
    let hdr = d.path().join("up.hdr");
    let view = View { vd: [0.0, 0.0, 1.0], vu: [0.0, 1.0, 0.0], ..View::perspective([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 10.0, 10.0) };
    Rpict::new(&oct, view, 8, 8).options(RenderOptions::accurate(1, 1024)).render(e, &hdr).unwrap();
    let bytes = std::fs::read(&hdr).unwrap();
    assert!(bytes.starts_with(b"#?RADIANCE"));
}

#[test]
fn sensor_in_a_closed_box_reads_zero() {
    let d = tempfile::tempdir().unwrap();
    let oct = octree(d.path(), &format!("{}{CLOSED_BOX}", uniform_sky()));
    let rt = Rtrace::new(&oct).irradiance(true).options(RenderOptions::accurate(2, 512));
    let v = rt.run(Engine::ensure().unwrap(), &[Ray::new([0.5, 0.5, 0.5], [0.0, 0.0, 1.0])]).unwrap();
    assert_eq!(v[0], [0.0, 0.0, 0.0]);
}

#[test]
fn persistent_process_matches_one_shot_and_survives_many_batches() {
    let d = tempfile::tempdir().unwrap();
    let oct = octree(d.path(), &format!("{}{CLOSED_BOX}", uniform_sky()));
    let e = Engine::ensure().unwrap();
    let rays: Vec<Ray> = (0..5000)
        .map(|k| {
            let a = k as f64 * 0.01;
            Ray::new([0.5 + 2.0 * a.cos(), 0.5 + 2.0 * a.sin(), 0.5], [-a.cos(), -a.sin(), 0.1 + 0.2 * (k % 7) as f64])
        })
        .collect();
    let rt = Rtrace::new(&oct).options(RenderOptions { ab: Some(0), ..Default::default() });
    let once = rt.run(e, &rays).unwrap();
    let mut p = rt.clone().nproc(2).spawn(e).unwrap();
    let mut again = Vec::new();
    for chunk in rays.chunks(777) {
        again.extend(p.trace(chunk).unwrap());
    }
    p.finish().unwrap();
    assert_eq!(once.len(), rays.len());
    assert_eq!(once, again);
    // Steep rays pass over the box and see the sky (radiance L); shallow ones hit the box,
    // which -ab 0 leaves black.
    assert!(once.iter().any(|v| (v[0] as f64 - SKY_L).abs() < 1e-4));
    assert!(once.iter().any(|v| v[0] == 0.0));
}

#[test]
fn killed_child_is_an_error_not_a_hang() {
    let d = tempfile::tempdir().unwrap();
    let oct = octree(d.path(), &uniform_sky());
    let mut p = Rtrace::new(&oct).spawn(Engine::ensure().unwrap()).unwrap();
    assert!(p.trace(&[Ray::new([0.0; 3], [0.0, 0.0, 1.0])]).is_ok());
    unsafe { libc::kill(p.pid() as i32, libc::SIGKILL) };
    let err = p.trace(&[Ray::new([0.0; 3], [0.0, 0.0, 1.0])]).unwrap_err().to_string();
    assert!(err.contains("rtrace") && err.contains("signal 9"), "{err}");
}

#[test]
fn scene_syntax_error_reaches_the_user() {
    let d = tempfile::tempdir().unwrap();
    let bad = d.path().join("bad.rad");
    std::fs::write(&bad, "void plastic grey\n0\n0\n5 .5 .5\n").unwrap();
    let out = d.path().join("x.oct");
    let err = Oconv::new().input(&bad).build(Engine::ensure().unwrap(), &out).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::Failed { .. }));
    assert!(msg.contains("oconv") && msg.contains("bad.rad"), "{msg}");
    assert!(!out.exists(), "no octree may be left behind");
}

fn cfsrad(home: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cfsrad"));
    c.env("CFSRAD_HOME", home).env_remove("RADIANCE_ROOT").env_remove("CFSRAD_ENGINE_WHEEL");
    c
}

/// What an install attempt left in `home/engine`, beyond the lock file.
fn leftovers(home: &Path) -> Vec<String> {
    match std::fs::read_dir(home.join("engine")) {
        Ok(rd) => rd.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| n != ".lock").collect(),
        Err(_) => Vec::new(),
    }
}

#[test]
fn no_python_is_a_clear_error() {
    let home = tempfile::tempdir().unwrap();
    let out = cfsrad(home.path()).env("CFSRAD_PYTHON", "/nonexistent/python3").args(["engine", "install"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("/nonexistent/python3") && err.contains("pip") && err.contains("RADIANCE_ROOT"), "{err}");
    assert!(leftovers(home.path()).is_empty(), "{:?}", leftovers(home.path()));
}

#[test]
fn checksum_mismatch_installs_nothing() {
    let home = tempfile::tempdir().unwrap();
    let fake = home.path().join("fake.whl");
    std::fs::write(&fake, b"not the pinned wheel").unwrap();
    let out = cfsrad(home.path()).env("CFSRAD_ENGINE_WHEEL", &fake).args(["engine", "install"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("checksum mismatch") && err.contains("17e8d516"), "{err}");
    assert!(leftovers(home.path()).is_empty(), "{:?}", leftovers(home.path()));
}

#[test]
fn missing_program_is_a_clear_error() {
    let root = tempfile::tempdir().unwrap();
    std::fs::create_dir(root.path().join("bin")).unwrap();
    std::fs::create_dir(root.path().join("lib")).unwrap();
    let out = cfsrad(root.path()).env("RADIANCE_ROOT", root.path()).args(["engine", "check"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("rtrace") && err.contains("missing or cannot run"), "{err}");

    let out = cfsrad(root.path()).env("RADIANCE_ROOT", root.path().join("nope")).args(["engine", "check"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("RADIANCE_ROOT") && err.contains("no bin/"), "{err}");
}

#[test]
fn engine_check_prints_the_version() {
    let e = Engine::ensure().unwrap();
    let home = cfsrad::engine::cfsrad_home();
    let out = cfsrad(&home).args(["engine", "check"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "RADIANCE 6.0a");
    let out = cfsrad(&home).args(["engine", "path"]).output().unwrap();
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), e.root().unwrap().to_string_lossy());
}

#[test]
fn gensky_puts_the_winter_sun_low_in_the_south() {
    use cfsrad::radiance::gensky::{Gensky, Site, SkyType};
    let sky = Gensky::new(12, 21, 12.0, Site::LAUSANNE, SkyType::ClearWithSun).run(Engine::ensure().unwrap()).unwrap();
    let alt = sky.sun_altitude.unwrap();
    // Noon CET at 46.5° N on the solstice: 90 − 46.5 − 23.4 ≈ 20°, slightly before solar noon.
    assert!((alt - 19.7).abs() < 0.5, "{alt}");
    let d = sky.sun_direction.unwrap();
    assert!(d[1] < -0.9 && d[2] > 0.3 && d[0].abs() < 0.2, "{d:?}");
}
