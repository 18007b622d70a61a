//! `cfsrad annual --model`: a room of the test's own with two CFS windows (a façade window
//! of two panes, a roof window) and a plain window, two grids, two days of weather. The
//! check hours against the ray-traced truth (each window's light alone, and the whole),
//! the contributions adding up to the total, and a second CFS variant reusing D and V.

use std::path::{Path, PathBuf};

use cfsrad::annual::weather::{self, Site};
use cfsrad::annual::{METHODS, Options, Settings};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A rectangle as a polygon, from a corner and two edges.
fn rect(m: &str, name: &str, o: [f64; 3], a: [f64; 3], b: [f64; 3]) -> String {
    let p = |s: f64, t: f64| format!("  {} {} {}\n", o[0] + s * a[0] + t * b[0], o[1] + s * a[1] + t * b[1], o[2] + s * a[2] + t * b[2]);
    format!("{m} polygon {name}\n0\n0\n12\n{}{}{}{}\n", p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0))
}

/// A wall `u in [0, lu]`, `v in [0, lv]` (`at(u, v)` in the world) with holes `holes` (u
/// ranges) in one band `v in [v0, v1]`, as rectangles around them.
#[allow(clippy::too_many_arguments)]
fn wall(m: &str, name: &str, at: &dyn Fn(f64, f64) -> [f64; 3], lu: f64, lv: f64, v0: f64, v1: f64, holes: &[(f64, f64)]) -> String {
    let r = |k: &str, u0: f64, u1: f64, a: f64, b: f64| {
        let o = at(u0, a);
        let du = at(u1, a);
        let dv = at(u0, b);
        rect(m, &format!("{name}_{k}"), o, [du[0] - o[0], du[1] - o[1], du[2] - o[2]], [dv[0] - o[0], dv[1] - o[1], dv[2] - o[2]])
    };
    let mut s = r("below", 0.0, lu, 0.0, v0) + &r("above", 0.0, lu, v1, lv);
    let mut u = 0.0;
    for (k, (h0, h1)) in holes.iter().enumerate() {
        s += &r(&format!("side{k}"), u, *h0, v0, v1);
        u = *h1;
    }
    s + &r("side_end", u, lu, v0, v1)
}

/// The room: 4 × 5 × 3 m; on the south façade (y = 0) a CFS window of two panes (x 1–1.95
/// and 2.05–3, z 1.2–2.4); in the roof a CFS window (x 1.5–2.5, y 3–4); on the west wall
/// (x = 0) plain glazing (y 1.5–3.5, z 1–2). Window polygons as the user draws them,
/// facing out. Grids: four sensors in a file, and a work plane on the floor.
fn model(dir: &Path, cfs: &Path) -> PathBuf {
    let mats = "void plastic wall_mat\n0\n0\n5 .6 .6 .6 0 0\n\nvoid plastic floor_mat\n0\n0\n5 .3 .3 .3 0 0\n\n\
                void plastic ceiling_mat\n0\n0\n5 .8 .8 .8 0 0\n\nvoid glass clear_glass\n0\n0\n3 .85 .85 .85\n";
    write(dir, "materials.rad", mats);
    let mut room = String::new();
    room += &wall("wall_mat", "south", &|u, v| [u, 0.0, v], 4.0, 3.0, 1.2, 2.4, &[(1.0, 1.95), (2.05, 3.0)]);
    room += &wall("wall_mat", "west", &|u, v| [0.0, u, v], 5.0, 3.0, 1.0, 2.0, &[(1.5, 3.5)]);
    room += &wall("ceiling_mat", "roof", &|u, v| [u, v, 3.0], 4.0, 5.0, 3.0, 4.0, &[(1.5, 2.5)]);
    room += &rect("wall_mat", "east", [4.0, 0.0, 0.0], [0.0, 5.0, 0.0], [0.0, 0.0, 3.0]);
    room += &rect("wall_mat", "north", [0.0, 5.0, 0.0], [4.0, 0.0, 0.0], [0.0, 0.0, 3.0]);
    room += &rect("floor_mat", "floor", [0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 5.0, 0.0]);
    write(dir, "room.rad", &room);
    let south = rect("void", "pane_a", [1.0, 0.0, 1.2], [0.95, 0.0, 0.0], [0.0, 0.0, 1.2]) + &rect("void", "pane_b", [2.05, 0.0, 1.2], [0.95, 0.0, 0.0], [0.0, 0.0, 1.2]);
    write(dir, "south.rad", &south);
    write(dir, "roof.rad", &rect("void", "roof_pane", [1.5, 3.0, 3.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]));
    write(dir, "west.rad", &rect("clear_glass", "west_glass", [0.0, 1.5, 1.0], [0.0, 0.0, 1.0], [0.0, 2.0, 0.0]));
    write(dir, "floor.rad", &rect("void", "wp", [0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 5.0, 0.0]));
    write(dir, "desks.pts", "1 1.5 0.8 0 0 1\n2 1.5 0.8 0 0 1\n3 2.5 0.8 0 0 1\n2 3.5 0.8 0 0 1\n");
    std::fs::copy(cfs, dir.join("cfs.xml")).unwrap();
    let toml = "[model]\nname = \"two-cfs\"\nunits = \"m\"\nmaterials = [\"materials.rad\"]\nscene = [\"room.rad\"]\n\n\
        [[window]]\nname = \"south\"\nfile = \"south.rad\"\nbsdf = \"cfs.xml\"\nup = \"+Z\"\n\n\
        [[window]]\nname = \"roof\"\nfile = \"roof.rad\"\nbsdf = \"cfs.xml\"\nup = \"+Y\"\n\n\
        [[window]]\nname = \"west\"\nfile = \"west.rad\"\n\n\
        [[grid]]\nname = \"desks\"\nfile = \"desks.pts\"\n\n\
        [[grid]]\nname = \"floor\"\nsurface = \"floor.rad\"\nheight = 0.8\nspacing = 1.25\n";
    write(dir, "cfsrad.toml", toml)
}

fn csv(p: &Path) -> Vec<Vec<f64>> {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    t.lines().skip(1).map(|l| l.split(',').skip(3).map(|x| x.parse().unwrap()).collect()).collect()
}

/// Relative RMS over the sensors allowed between cfsrad and the truth at a sunny check hour.
const TOL_SUNNY: f64 = 0.05;

#[test]
fn two_cfs_windows_and_a_plain_one_through_a_clear_and_an_overcast_day() {
    let d = tempfile::tempdir().unwrap();
    let sample = cfsrad::annual::cfs::demo_sample(d.path()).unwrap();
    let mdir = d.path().join("model");
    std::fs::create_dir_all(&mdir).unwrap();
    let toml = model(&mdir, &sample.xml);
    // The variant: the same CFS at half its transmission (every method is linear in T).
    let mut half = sample.file.clone();
    for c in &mut half.components {
        c.matrix.data.iter_mut().for_each(|x| *x *= 0.5);
    }
    let half_xml = d.path().join("half.xml");
    cfsrad::bsdf::write_file(&half_xml, &half, &Default::default()).unwrap();
    let site = Site { name: "Lausanne".into(), latitude: 46.52, longitude_east: 6.57, timezone_hours: 1.0, elevation_m: 400.0 };
    let epw = write(d.path(), "two.epw", &weather::synthetic_epw(&site, &[(3, 21), (3, 22)]));
    let out = d.path().join("out");
    let st = Settings { mf: 1, ab: 5, v_ab: 6, ad: 8192, d_rays: 200, sunny_checks: 1, overcast_checks: 1, truth_samples: 1000, truth_ab: 5, truth_ad: 2048, sensor_block: cfsrad::annual::SENSOR_BLOCK };
    let variants = vec![("roof".to_string(), vec![mdir.join("cfs.xml"), half_xml])];
    let opts = Options { weather: epw, model: Some(toml), xml: None, variants, quick: true, out: out.clone(), bench: false, settings: Some(st) };
    let j = cfsrad::annual::run(&opts).unwrap();
    let grids = [("desks", 4usize), ("floor", 12)];
    assert_eq!(j["sensors"], 16, "{}", j["grids"]);
    // The room side of every window found from the geometry (the files face out).
    let normal = |name: &str| j["windows"].as_array().unwrap().iter().find(|w| w["name"] == name).unwrap()["room_normal"].clone();
    assert!(normal("south")[1].as_f64().unwrap() > 0.99 && normal("roof")[2].as_f64().unwrap() < -0.99 && normal("west")[0].as_f64().unwrap() > 0.99);
    // Each check hour: the whole model and each CFS window's light alone against the truth.
    let checks = j["check_hours"].as_array().unwrap();
    assert_eq!(checks.len(), 2);
    let mut bad = Vec::new();
    for c in checks {
        let sunny = c["sunny"].as_bool().unwrap();
        let at = format!("{}/{} {}h", c["month"], c["day"], c["hour"]);
        let mut parts = vec![("total".to_string(), c.clone())];
        for (w, x) in c["windows"].as_object().unwrap() {
            parts.push((w.clone(), x.clone()));
        }
        for (what, x) in parts {
            let e = x["rmse_rel"]["cfsrad"].as_f64().unwrap();
            eprintln!("{at} {what}: truth {:.0} lx, cfsrad {:.0} lx, RMS {:.1} %", x["truth_mean_lux"].as_f64().unwrap(), x["mean_lux"]["cfsrad"].as_f64().unwrap(), 100.0 * e);
            assert!(x["truth_mean_lux"].as_f64().unwrap() > 20.0, "{at} {what}: no light in the truth");
            if sunny && e >= TOL_SUNNY {
                bad.push(format!("{at} {what}: cfsrad {:.1} % RMS from the truth", 100.0 * e));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:?}");
    // The contributions add up to the total, grid by grid, method by method (CSV's 0.1 lx).
    for m in METHODS {
        for (g, n) in grids {
            let total = csv(&out.join(m).join(format!("{g}.csv")));
            let parts: Vec<_> = ["plain", "south", "roof"].iter().map(|p| csv(&out.join(m).join(p).join(format!("{g}.csv")))).collect();
            assert_eq!(total.len(), 48);
            assert_eq!(total[0].len(), n, "{m} {g}");
            for h in 0..48 {
                for s in 0..n {
                    let sum: f64 = parts.iter().map(|p| p[h][s]).sum();
                    assert!((sum - total[h][s]).abs() <= 0.21, "{m} {g} hour {h} sensor {s}: parts {sum} against total {}", total[h][s]);
                }
            }
            assert_eq!(std::fs::read_to_string(out.join("sensors").join(format!("{g}.pts"))).unwrap().lines().count(), n);
        }
    }
    // The variant: no ray tracing, and its roof contribution half the first's.
    let v = &j["variants"][0];
    assert_eq!(v["window"], "roof");
    assert_eq!(v["rcontrib_runs"], 0, "{v}");
    assert!(j["rcontrib_runs"].as_u64().unwrap() >= 8, "{}", j["rcontrib_runs"]);
    let vdir = out.join(v["dir"].as_str().unwrap());
    for m in METHODS {
        let a = csv(&out.join(m).join("roof").join("floor.csv"));
        let b = csv(&vdir.join(m).join("roof").join("floor.csv"));
        let mut lit = 0;
        for h in 0..48 {
            for s in 0..a[h].len() {
                assert!((b[h][s] - 0.5 * a[h][s]).abs() <= 0.1 + 1e-4 * a[h][s], "{m} hour {h} sensor {s}: variant {} against half of {}", b[h][s], a[h][s]);
                lit += usize::from(a[h][s] > 100.0);
            }
        }
        assert!(lit > 50, "{m}: the roof window lit too few hours");
        // The south window is the same in both.
        assert_eq!(csv(&out.join(m).join("south").join("desks.csv")), csv(&vdir.join(m).join("south").join("desks.csv")));
    }
    eprintln!("variant: {:.2} s wall of the first's {:.1} s ({:.1} %)", v["wall_s"].as_f64().unwrap(), j["first"]["wall_s"].as_f64().unwrap(), 100.0 * v["share_of_first_wall"].as_f64().unwrap());
}
