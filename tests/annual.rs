//! `cfsrad annual`: weather files, and a few-day run on the office checking the output
//! contract and the physics.

use std::path::Path;

use cfsrad::annual::weather::{self, Site};

fn site() -> Site {
    Site { name: "Lausanne".into(), latitude: 46.52, longitude_east: 6.57, timezone_hours: 1.0, elevation_m: 400.0 }
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn epw_site_signs_and_hours() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "x.epw", &weather::synthetic_epw(&site(), &[(6, 21), (6, 22)]));
    let w = weather::read(&p).unwrap();
    assert_eq!(w.site.latitude, 46.52);
    assert_eq!(w.site.longitude_east, 6.57);
    assert_eq!(w.site.timezone_hours, 1.0);
    assert_eq!(w.hours.len(), 48);
    // EPW hour 13 is the hour ending at 13:00: its sky is at 12:30 standard time.
    let h = w.hours[12];
    assert_eq!((h.month, h.day, h.hour, h.time), (6, 21, 13, 12.5));
    assert!(h.direct_normal > 0.0);
    assert_eq!(w.hours[24 + 12].direct_normal, 0.0, "odd days are overcast");
    // WEA written from it: Radiance signs (west positive) and read back alike.
    let t = weather::wea_text(&w);
    assert!(t.contains("longitude -6.57\n") && t.contains("time_zone -15\n"), "{t}");
    let p2 = write(d.path(), "x.wea", &t);
    let w2 = weather::read(&p2).unwrap();
    assert_eq!(w2.site.longitude_east, 6.57);
    assert_eq!(w2.site.timezone_hours, 1.0);
    assert_eq!(w2.hours, w.hours);
}

#[test]
fn bad_weather_says_file_line_and_what() {
    let d = tempfile::tempdir().unwrap();
    let good = weather::synthetic_epw(&site(), &[(1, 1)]);
    let lines: Vec<&str> = good.lines().collect();
    let mut bad = lines.clone();
    let broken = lines[8 + 5].replacen(",1,1,6,", ",1,1,x,", 1);
    bad[8 + 5] = &broken;
    let p = write(d.path(), "bad.epw", &(bad.join("\n") + "\n"));
    let e = weather::read(&p).unwrap_err().to_string();
    assert!(e.contains("bad.epw:14:") && e.contains("hour"), "{e}");
    let mut bad = lines.clone();
    let missing = lines[9].replace(",0,0,300,", ",0,0,300,9999,9999,");
    bad[9] = &missing;
    let p = write(d.path(), "gap.epw", &(bad.join("\n") + "\n"));
    let e = weather::read(&p).unwrap_err().to_string();
    assert!(e.contains("gap.epw:10:") && e.contains("9999"), "{e}");
    let p = write(d.path(), "head.epw", "LOCATION,x,y\n");
    let e = weather::read(&p).unwrap_err().to_string();
    assert!(e.contains("head.epw:1:") && e.contains("LOCATION"), "{e}");
    let p = write(d.path(), "x.wea", "place a\nlatitude 46\nlongitude -6\ntime_zone -15\nsite_elevation 0\nweather_data_file_units 1\n13 1 12.5 100 100\n");
    let e = weather::read(&p).unwrap_err().to_string();
    assert!(e.contains("x.wea:7:") && e.contains("month"), "{e}");
    let p = write(d.path(), "y.wea", "6 21 12.5 100 100\n");
    let e = weather::read(&p).unwrap_err().to_string();
    assert!(e.contains("y.wea:1:") && e.contains("header"), "{e}");
    let p = write(d.path(), "z.wea", "place a\nlatitude 46\nlongitude -6\ntime_zone -15\n6 21 12.5 100\n");
    let e = weather::read(&p).unwrap_err().to_string();
    assert!(e.contains("z.wea:5:") && e.contains("direct_normal"), "{e}");
}

/// Two days at Lausanne (a clear 21 March, an overcast 22 March) through the whole
/// pipeline at small settings: the output contract, night = 0, and the check hours
/// against the ray-traced truth of that hour's own sky.
#[test]
fn few_days_contract_and_physics() {
    use cfsrad::annual::{METHODS, Options, Settings};
    let d = tempfile::tempdir().unwrap();
    let epw = write(d.path(), "two.epw", &weather::synthetic_epw(&site(), &[(3, 21), (3, 22)]));
    let out = d.path().join("out");
    let st = Settings {
        mf: 1,
        ab: 3,
        v_ab: 4,
        ad: 1024,
        d_rays: 64,
        sunny_checks: 1,
        overcast_checks: 1,
        truth_samples: 400,
        truth_ab: 3,
        truth_ad: 512,
        sensor_block: cfsrad::annual::SENSOR_BLOCK,
    };
    let v = cfsrad::annual::run(&Options { weather: epw, model: None, xml: None, variants: vec![], quick: true, out: out.clone(), bench: false, settings: Some(st) }).unwrap();
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("annual.json")).unwrap()).unwrap();
    assert_eq!(j["methods"].as_object().unwrap().len(), v["methods"].as_object().unwrap().len());
    assert_eq!(j["site"]["longitude_east"], 6.57);
    assert_eq!(j["site"]["timezone_hours"], 1.0);
    assert_eq!(j["site"]["latitude"], 46.52);
    assert!(j["site"]["name"].is_string());
    assert_eq!(j["hours"], 48);
    let ns = j["sensors"].as_u64().unwrap() as usize;
    assert!(ns >= 4);
    for m in METHODS {
        for k in ["DA_mean", "sDA", "UDI_mean", "ASE", "wall_s", "cpu_s"] {
            let x = j["methods"][m][k].as_f64().unwrap_or_else(|| panic!("{m}.{k}"));
            assert!(x >= 0.0 && x.is_finite());
        }
        let csv = std::fs::read_to_string(out.join(m).join("workplane.csv")).unwrap();
        let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        assert_eq!(&head[..4], &["month", "day", "hour", "s0"]);
        assert_eq!(head.len(), 3 + ns);
        assert_eq!(rows.len(), 48);
        for r in &rows {
            let (h, vals) = (r[2], &r[3..]);
            // Night: synthetic days have light only between 6:30 and 17:30.
            if !(7.0..=18.0).contains(&h) {
                assert!(vals.iter().all(|&x| x == 0.0), "{m}: light at night, hour {h}: {vals:?}");
            }
            if h == 13.0 {
                assert!(vals.iter().all(|&x| x > 50.0), "{m}: noon too dark: {vals:?}");
            }
        }
    }
    let pts = std::fs::read_to_string(out.join("sensors/workplane.pts")).unwrap();
    assert_eq!(pts.lines().count(), ns);
    assert!(pts.lines().all(|l| l.split_whitespace().count() == 6));
    let cfs = std::fs::read_to_string(out.join("scene/upper_cfs.rad")).unwrap();
    assert!(cfs.starts_with("#@mkillum") && cfs.contains("d=./upper.xml"), "{cfs}");
    assert!(out.join("scene/upper.xml").is_file());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for m in METHODS {
        assert!(html.contains(&format!("figures/year_{m}.png")) && out.join(format!("figures/year_{m}.png")).is_file());
        assert!(out.join(format!("figures/da_workplane_{m}.png")).is_file());
    }
    // The sun swept through the clear day in 10-minute steps: spread by x=i the CFS's sun
    // part moves with the sun; held in its patch it jumps at patch edges. Same V and T on
    // both sides, so the difference is the spreading alone (measured here 11 % against 27 %).
    let sw = &j["sun_sweep"];
    let (a, b) = (sw["cfsrad_max_step"].as_f64().unwrap(), sw["patch_constant_max_step"].as_f64().unwrap());
    eprintln!("sun sweep: x=i {a:.3}, patch-constant {b:.3}");
    assert!(a > 0.0 && a < 0.6 * b, "x=i step {a}, patch-constant step {b}");
    // Check hours against the truth (our mkillum + rtrace on that hour's gendaylit sky).
    let checks = j["check_hours"].as_array().unwrap();
    assert_eq!(checks.len(), 2, "{checks:?}");
    for c in checks {
        for k in ["month", "day", "hour", "truth_mean_lux"] {
            assert!(c[k].is_number(), "{k}");
        }
        for m in METHODS {
            assert!(c["rmse_rel"][m].is_number());
        }
        let e = c["rmse_rel"]["cfsrad"].as_f64().unwrap();
        let tol = if c["sunny"].as_bool().unwrap() { TOL_SUNNY } else { TOL_OVERCAST };
        assert!(e < tol, "cfsrad at {}/{} {}h: {:.1} % RMS from the truth (allowed {:.0} %)", c["month"], c["day"], c["hour"], e * 100.0, tol * 100.0);
    }
}

/// Relative RMS over the sensors between cfsrad and the ray-traced truth. Both sides are
/// Monte Carlo at these small settings (-ad 1024 / 512, s=400); the spread measured over
/// seeds is given in docs/annual.md.
const TOL_OVERCAST: f64 = 0.10;
const TOL_SUNNY: f64 = 0.10;

#[test]
fn bad_cfs_file_is_an_error_and_leaves_no_contract_files() {
    use cfsrad::annual::Options;
    let d = tempfile::tempdir().unwrap();
    let epw = write(d.path(), "one.epw", &weather::synthetic_epw(&site(), &[(3, 21)]));
    let xml = write(d.path(), "broken.xml", "<WindowElement><Optical>");
    let out = d.path().join("out");
    let e = cfsrad::annual::run(&Options { weather: epw, model: None, xml: Some(xml), variants: vec![], quick: true, out: out.clone(), bench: false, settings: None }).unwrap_err();
    assert!(format!("{e:#}").contains("broken.xml"), "{e:#}");
    for f in ["annual.json", "sensors", "report.html", "scene", "cfsrad/workplane.csv"] {
        assert!(!out.join(f).exists(), "{f} written by a failed run");
    }
}

/// D under a sky of radiance 1 everywhere (ground included): each incident patch receives
/// exactly its projected solid angle, whatever the rays (every ray ends on the glow).
/// And V at -ab 1 (what a sensor sees of the window glow) against the exact view-factor
/// integral of a radiance-1 rectangle.
#[test]
fn incident_and_view_matrices_against_exact_answers() {
    use cfsrad::annual::dc;
    use cfsrad::basis::{EPFL_TREGENZA, KLEMS_FULL, standard};
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let (model, oct, _) = leso_octrees(d.path(), None);
    let upper = model.window("upper").unwrap();
    let win = dc::CfsWindow { window: upper, frame: upper.frame().unwrap(), offset: 0.005 };
    let cols = standard(EPFL_TREGENZA);
    let m = dc::incident_matrix(engine, &oct, d.path(), &win, &cols, 1, 16, 3).unwrap();
    for i in 0..cols.len() {
        let s: f64 = (0..m.cols).map(|p| m.at(i, p) as f64).sum();
        let w = cols.proj_solid_angle(i);
        assert!((s - w).abs() < 1e-5 * w.max(1e-3) + 1e-6, "patch {i}: {s} against {w}");
    }
    // Sensors 1 m and 2 m from the façade, facing up; the window x 0.1..3.35, z 2.1..2.7.
    let sensors = [[1.725, 1.0, 0.8, 0.0, 0.0, 1.0], [1.725, 2.0, 0.8, 0.0, 0.0, 1.0]];
    let kl = standard(KLEMS_FULL);
    let recv = [dc::Receiver { modifier: dc::glow_name(0), rows: &kl, frame: win.frame }];
    let sm = dc::sensor_matrices(engine, &oct, d.path(), &sensors, &recv, 1, 1, 65536).unwrap();
    let (x0, x1, z0, z1) = (0.1, 3.35, 2.1, 2.7);
    for (s, p) in sensors.iter().enumerate() {
        // E = ∫ cosθ_s cosθ_w / r² dA over the window (radiance 1), on a 400 × 100 grid.
        let (n, k) = (400, 100);
        let mut exact = 0.0;
        for a in 0..n {
            for b in 0..k {
                let q = [x0 + (a as f64 + 0.5) * (x1 - x0) / n as f64, 0.0, z0 + (b as f64 + 0.5) * (z1 - z0) / k as f64];
                let v = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let r2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                let r = r2.sqrt();
                exact += (v[2] / r) * (-v[1] / r) / r2 * (x1 - x0) * (z1 - z0) / (n * k) as f64;
            }
        }
        let got: f64 = (0..kl.len()).map(|o| sm.v[0].at(s, o) as f64).sum();
        eprintln!("sensor {s}: V {got:.5}, exact {exact:.5}, share of the hemisphere {:.3}", exact / std::f64::consts::PI);
        // 65536 samples, 4-6 % of them on the window: at most 2 % (1σ) noise even without
        // the stratification rcontrib applies; 3σ allowed.
        assert!((got / exact - 1.0).abs() < 0.06, "sensor {s}: V sums to {got}, exact {exact}");
    }
}

/// The sun on the incident patches: all of E_n·cos θ·(unshadowed share), spread over the
/// patches around its propagation direction (x=i) or in one patch; none from behind.
#[test]
fn sun_columns_keep_the_suns_irradiance() {
    use cfsrad::annual::sky::Sun;
    use cfsrad::annual::{sun_columns, sun_columns_patch};
    use cfsrad::basis::{EPFL_TREGENZA, standard};
    let b = standard(EPFL_TREGENZA);
    let n = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    // Toward the sun: south-east and high, south and low, and north (behind the façade).
    let suns: Vec<Option<Sun>> = [[0.4, -0.6, 0.7], [0.0, -0.9, 0.3], [0.0, 0.8, 0.6]]
        .iter()
        .map(|&d| Some(Sun { dir: n(d), radiance: 1e6, solid_angle: 6.8e-5 }))
        .chain([None])
        .collect();
    let vis = [1.0, 0.5, 1.0];
    let f = cfsrad::annual::dc::facade();
    for m in [sun_columns(&f, &b, &suns, &vis), sun_columns_patch(&f, &b, &suns, &vis)] {
        for (h, s) in suns.iter().enumerate() {
            let total: f64 = (0..b.len()).map(|i| m.at(i, h) as f64).sum();
            let want = s.map(|s| (s.normal_irradiance() * (-s.dir[1]).max(0.0) * vis[h]) as f32 as f64).unwrap_or(0.0);
            assert!((total - want).abs() <= 1e-5 * want.max(1.0), "hour {h}: {total} against {want}");
        }
    }
}

/// The bounce count behind `v_ab = ab + 1`: a `light` emitter (the truth's CFS) gets a direct
/// calculation at every ambient hit, a glow receiver (V's window) must be hit by an ambient
/// ray. In a closed grey box (ρ = 0.6) the glow at `-ab N + 1` gives what the light gives at
/// `-ab N`, and the glow at `-ab N` misses one order of reflection.
#[test]
fn glow_receiver_needs_one_more_bounce_than_a_light_source() {
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let room = "void plastic grey\n0\n0\n5 0.6 0.6 0.6 0 0\n\n\
        !genbox grey box 3 3 3 -i\n";
    let emitter = |mat: &str| {
        format!("{mat}\n\nemit polygon win\n0\n0\n12\n 0.001 1 1\n 0.001 2 1\n 0.001 2 2\n 0.001 1 2\n")
    };
    let oct = |name: &str, text: &str| {
        let rad = d.path().join(format!("{name}.rad"));
        std::fs::write(&rad, format!("{room}\n{text}")).unwrap();
        let o = engine.command("oconv").arg(&rad).current_dir(d.path()).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let p = d.path().join(format!("{name}.oct"));
        std::fs::write(&p, o.stdout).unwrap();
        p
    };
    let light = oct("light", &emitter("void light emit\n0\n0\n3 1 1 1"));
    let glow = oct("glow", &emitter("void glow emit\n0\n0\n4 1 1 1 0"));
    let sensors: String = (0..5).map(|k| format!("{} 1.5 0.8 0 0 1\n", 0.5 + 0.5 * k as f64)).collect();
    let run = |prog: &str, args: &[&str], oct: &Path| -> f64 {
        use std::io::Write;
        let mut c = engine.command(prog);
        c.args(args).arg(oct).current_dir(d.path());
        c.stdin(std::process::Stdio::piped()).stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped());
        let mut ch = c.spawn().unwrap();
        ch.stdin.take().unwrap().write_all(sensors.as_bytes()).unwrap();
        let o = ch.wait_with_output().unwrap();
        assert!(o.status.success(), "{prog}: {}", String::from_utf8_lossy(&o.stderr));
        let v: Vec<f64> = String::from_utf8_lossy(&o.stdout).split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 15, "{prog}");
        v.chunks(3).map(|c| c[1]).sum::<f64>() / 5.0
    };
    let truth = |ab: &str| run("rtrace", &["-h", "-I+", "-u-", "-aa", "0", "-ab", ab, "-ad", "4096", "-lw", "1e-5", "-ds", "0.05", "-faa"], &light);
    let v = |ab: &str| run("rcontrib", &["-h", "-I+", "-u-", "-ab", ab, "-ad", "4096", "-lw", "1e-5", "-faa", "-m", "emit"], &glow);
    let (t1, g1, g2) = (truth("1"), v("1"), v("2"));
    eprintln!("light -ab 1: {t1:.5}; glow -ab 1: {g1:.5}, -ab 2: {g2:.5}");
    assert!((g2 / t1 - 1.0).abs() < TOL_BOUNCE, "glow at -ab 2 {g2} against light at -ab 1 {t1}");
    assert!(g1 / t1 < 1.0 - 3.0 * TOL_BOUNCE, "glow at -ab 1 {g1} should miss a reflection of light at -ab 1 {t1}");
}

/// Glow at -ab 2 ÷ light at -ab 1 for six rows of 5 sensors (y = 1.1 … 2.1): 0.984, 0.993,
/// 1.010, 1.021, 1.008, 1.007: mean +0.4 %, σ 1.2 %; allowed 3σ. (The glow at -ab 1 is at
/// 0.84, an order of reflection below.)
const TOL_BOUNCE: f64 = 0.04;

/// The plain glazing's interreflected sky coefficients carry none of the sensors' direct
/// view: in the office with black walls, floor and ceiling every path of ≥ 1 reflection is
/// dark (the glass reflects only black), so every coefficient is exactly 0, while the same
/// sensors' direct view of the sky through the glazing (-ab 1) is not.
#[test]
fn interreflected_sky_has_no_direct_view() {
    use cfsrad::annual::dc;
    use cfsrad::basis::{KLEMS_FULL, standard};
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let black = |t: &str| t.replace("5 0.8 0.8 0.8 0 0", "5 0 0 0 0 0").replace("5 0.6 0.6 0.6 0 0", "5 0 0 0 0 0").replace("5 0.3 0.3 0.3 0 0", "5 0 0 0 0 0");
    let (model, oct, _) = leso_octrees(d.path(), Some(&black));
    let mats = std::fs::read_to_string(model.root.join("materials.rad")).unwrap();
    assert!(!mats.contains("0.6 0.6 0.6") && mats.contains("glass"), "the office's materials changed: update this test");
    let upper = model.window("upper").unwrap();
    // Front row (0.5 m from the façade, seeing much sky) and one deeper in the room.
    let sensors = [[1.725, 0.5, 0.8, 0.0, 0.0, 1.0], [1.725, 2.0, 0.8, 0.0, 0.0, 1.0]];
    let kl = standard(KLEMS_FULL);
    let recv = [dc::Receiver { modifier: dc::glow_name(0), rows: &kl, frame: upper.frame().unwrap() }];
    let bins = dc::receiver_args(d.path(), &recv).unwrap();
    let r = cfsrad::annual::view::reflected(engine, &oct, d.path(), &sensors, &bins, &[kl.len()], 1, 3, 1024, 23).unwrap();
    for s in 0..sensors.len() {
        let seen: f64 = (0..r.c_dir.cols).map(|p| r.c_dir.at(s, p) as f64).sum();
        assert!(seen > 0.01, "sensor {s} should see the sky through the glazing: {seen}");
        for p in 0..r.c_ind.cols {
            assert_eq!(r.c_ind.at(s, p), 0.0, "sensor {s}, patch {p}: interreflected coefficient in a black room");
        }
        // The CFS window's reflected part too: V's direct view is `view::direct_view`'s.
        for o in 0..r.v[0].cols {
            assert_eq!(r.v[0].at(s, o), 0.0, "sensor {s}, outgoing patch {o}: reflected V in a black room");
        }
    }
}

/// V's direct view by area (`annual::view::direct_view`): summed over the outgoing patches it
/// is the window's projected solid angle at the sensor (exact, `reference`), in the CFS's own
/// basis and in Klems Full alike; the light falls in the patch of the direction toward the
/// window.
#[test]
fn the_direct_view_is_the_windows_projected_solid_angle() {
    use cfsrad::annual::view;
    use cfsrad::basis::{KLEMS_FULL, standard};
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let (model, oct, _) = leso_octrees(d.path(), None);
    let upper = model.window("upper").unwrap();
    let frame = upper.frame().unwrap();
    let (kl, ep) = (standard(KLEMS_FULL), standard(cfsrad::basis::EPFL_5DEG));
    let sensors = [[1.725, 0.5, 0.8, 0.0, 0.0, 1.0], [1.725, 2.0, 0.8, 0.0, 0.0, 1.0], [0.6, 4.0, 1.5, 0.0, -1.0, 0.0], [3.0, 1.0, 2.5, 0.0, 0.0, -1.0]];
    let wins = [view::Viewed { window: upper, frame, bases: vec![&kl, &ep] }];
    let got = view::direct_view(engine, &oct, d.path(), &sensors, &wins, 4096).unwrap();
    for (s, sen) in sensors.iter().enumerate() {
        let exact: f64 = upper.room_polygons().iter().map(|p| cfsrad::reference::projected_solid_angle(p, [sen[0], sen[1], sen[2]], [sen[3], sen[4], sen[5]])).sum();
        for (b, m) in got[0].iter().enumerate() {
            let sum: f64 = (0..m.cols).map(|o| m.at(s, o) as f64).sum();
            eprintln!("sensor {s}, basis {b}: direct view {sum:.5}, exact {exact:.5}");
            assert!((sum - exact).abs() <= 0.005 * exact + 1e-6, "sensor {s}, basis {b}: {sum} vs exact {exact}");
        }
        if exact > 0.01 {
            let c = upper.room_polygons()[0].iter().fold([0.0; 3], |a, v| [a[0] + v[0] / 4.0, a[1] + v[1] / 4.0, a[2] + v[2] / 4.0]);
            let to = [sen[0] - c[0], sen[1] - c[1], sen[2] - c[2]];
            let o = kl.patch_of(frame.to_local(to.map(|x| x / cfsrad::mkillum::geometry::norm(to)))).unwrap();
            assert!(got[0][0].at(s, o) > 0.0, "sensor {s}: nothing in the patch toward the window's centre ({o})");
        }
    }
}

/// The LESO office as the annual method sees it (through its model file, materials changed by
/// `materials`): the model with its room side found, the octree with the CFS opening a glow
/// (`dc::glow_name(0)`) and the sky `skyglow`, and the one with the opening black.
fn leso_octrees(dir: &Path, materials: Option<&dyn Fn(&str) -> String>) -> (cfsrad::model::Model, std::path::PathBuf, std::path::PathBuf) {
    use cfsrad::annual::stages;
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    // The CFS data do not enter these matrices; any valid file will do.
    let k = cfsrad::basis::standard(cfsrad::basis::KLEMS_FULL);
    let mut m = cfsrad::bsdf::Matrix::zeros(k.clone(), k.clone());
    for i in 0..k.len() {
        m.set(i, i, 0.8 / k.proj_solid_angle(i));
    }
    let c = cfsrad::bsdf::Component { direction: cfsrad::bsdf::Direction::TransmissionFront, wavelength: cfsrad::bsdf::Wavelength::Visible, matrix: m };
    let xml = dir.join("clear.xml");
    cfsrad::bsdf::write_file(&xml, &cfsrad::bsdf::BsdfFile { components: vec![c], ..Default::default() }, &Default::default()).unwrap();
    let mdir = dir.join("leso");
    cfsrad::model::leso::write(&mdir, &xml).unwrap();
    if let Some(f) = materials {
        let p = mdir.join("materials.rad");
        std::fs::write(&p, f(&std::fs::read_to_string(&p).unwrap())).unwrap();
    }
    let mut model = cfsrad::model::Model::load(&mdir.join("cfsrad.toml")).unwrap();
    cfsrad::model::check::run(&mut model, engine, dir).unwrap();
    let wins: Vec<&cfsrad::model::Window> = model.cfs_windows().collect();
    let texts = [("dc", stages::glows_text(&wins)), ("closed", stages::closed_text(&wins))];
    let mut octs = Vec::new();
    for (name, text) in texts {
        std::fs::write(dir.join(format!("{name}.rad")), format!("{text}\n{}", cfsrad::annual::SKY_GLOW)).unwrap();
        let oct = dir.join(format!("{name}.oct"));
        let mut o = cfsrad::radiance::oconv::Oconv::new().cwd(&model.root);
        for f in model.scene_files() {
            o = o.input(f);
        }
        o.input(dir.join(format!("{name}.rad"))).build(engine, &oct).unwrap();
        octs.push(oct);
    }
    let closed = octs.pop().unwrap();
    let oct = octs.pop().unwrap();
    (model, oct, closed)
}
