//! `cfsrad demo --quick` end to end: the paper's claims as relations between the CFS and the
//! plain-glazing variants, the suns where gensky puts them, and outputs that are really there.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Not blank, not saturated, over the top-left `w` x `h` (the picture without its legend).
fn check_png(p: &Path, w: u32, h: u32) {
    let img = image::open(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .to_rgb8();
    assert!(
        img.width() >= w && img.height() >= h,
        "{}: {} x {}",
        p.display(),
        img.width(),
        img.height()
    );
    let px: Vec<[u8; 3]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect();
    let n = px.len();
    let black = px.iter().filter(|q| q.iter().all(|&c| c < 8)).count();
    let white = px.iter().filter(|q| q.iter().all(|&c| c > 250)).count();
    assert!(
        black < n / 2,
        "{}: {black} of {n} pixels black",
        p.display()
    );
    assert!(
        white < n / 3,
        "{}: {white} of {n} pixels saturated",
        p.display()
    );
}

#[test]
fn quick_demo_shows_what_the_cfs_changes() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("demo");
    let o = Command::new(env!("CARGO_BIN_EXE_cfsrad"))
        .args(["demo", "--quick", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "demo failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["complete"], Value::Bool(true));
    assert_eq!(s["sample"]["synthetic"], Value::Bool(true));
    let tau0 = f(&s["sample"]["tau_normal"]);
    assert!(tau0 > 0.3 && tau0 < 0.9, "sample τ(normal) {tau0}");
    assert!(out.join(s["sample"]["xml"].as_str().unwrap()).is_file());

    let dates = s["dates"].as_array().unwrap();
    let by = |k: &str| dates.iter().find(|d| d["key"] == k).unwrap();
    // Noon CET in Lausanne: about 20°, 43° and 67° (gensky, 12:00 at meridian 15° E), and the
    // sun a little east of south (negative azimuth: Radiance counts west of south).
    for (k, alt) in [("winter", 20.0), ("equinox", 43.0), ("summer", 67.0)] {
        let a = f(&by(k)["sun_altitude_deg"]);
        assert!((a - alt).abs() < 2.0, "{k}: sun altitude {a}");
        let z = f(&by(k)["sun_azimuth_deg_west_of_south"]);
        assert!(z < 0.0 && z > -25.0, "{k}: azimuth {z}");
    }
    let v = |k: &str, var: &str| by(k)["variants"][var].clone();
    // The paper's claim: in winter and at the equinox the CFS sends a larger share of the light
    // to the ceiling than plain glazing does...
    for k in ["winter", "equinox"] {
        let (c, g) = (
            f(&v(k, "cfs")["ceiling_share"]),
            f(&v(k, "glass")["ceiling_share"]),
        );
        eprintln!("figure {k}.ceiling_share cfs {c} glass {g}");
        assert!(c > g * 1.3, "{k}: ceiling share CFS {c} vs glass {g}");
        let (cc, gc) = (
            f(&v(k, "cfs")["ceiling"]["mean_lux"]),
            f(&v(k, "glass")["ceiling"]["mean_lux"]),
        );
        eprintln!("figure {k}.ceiling_lux cfs {cc} glass {gc}");
        assert!(cc > gc, "{k}: ceiling illuminance CFS {cc} vs glass {gc}");
    }
    // ... and in summer it lets through much less direct sun.
    let (cs, gs) = (
        f(&v("summer", "cfs")["sun_through_upper_window_lm"]),
        f(&v("summer", "glass")["sun_through_upper_window_lm"]),
    );
    eprintln!("figure summer.sun_through_lm cfs {cs} glass {gs}");
    assert!(
        cs < 0.5 * gs,
        "summer sun through the upper window: CFS {cs} lm vs glass {gs} lm"
    );
    // Of the sun falling on the upper window (analytic, from gensky's sun), the CFS passes the
    // share its matrix column for that sun says, the glass about its 0.78 (winter sun at ~21°
    // incidence; 5 cm sensor cells cut the glass's sharp patch, a few per cent).
    for k in ["winter", "equinox", "summer"] {
        let on = f(&by(k)["sun_on_upper_window_lm"]);
        let tau = f(&by(k)["tau_sample_for_sun"]);
        let got = f(&v(k, "cfs")["sun_through_upper_window_lm"]) / on;
        eprintln!("figure {k}.cfs_passes {got} matrix {tau}");
        assert!(
            (got - tau).abs() < 0.05 * tau + 0.005,
            "{k}: CFS passes {got} of the sun on it, its matrix says {tau}"
        );
    }
    let g = f(&v("winter", "glass")["sun_through_upper_window_lm"])
        / f(&by("winter")["sun_on_upper_window_lm"]);
    eprintln!("figure winter.glass_passes {g}");
    assert!(
        (g - 0.78).abs() < 0.04,
        "winter: glass passes {g} of the sun on it"
    );
    // Seasons move the sun patch: deep in the room in winter, near the façade in summer.
    let yc = |k: &str| f(&v(k, "glass")["floor_centroid_m"][1]);
    assert!(
        yc("winter") > yc("equinox") && yc("equinox") > yc("summer"),
        "floor light centroid y: {} {} {}",
        yc("winter"),
        yc("equinox"),
        yc("summer")
    );
    // The sun stands east of south, so its patch lies west of the room's middle (x = 1.725).
    let xw = f(&v("winter", "glass")["floor_centroid_m"][0]);
    assert!(xw < 1.725, "winter floor light centroid x {xw}");

    // Every picture and grid the summary names exists and looks like something.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.to_lowercase().contains("synthetic"));
    let mut pngs = 0;
    for d in dates {
        for var in ["cfs", "glass"] {
            let files = d["variants"][var]["files"].as_object().unwrap();
            let pic =
                cfsrad::picture::Picture::read(&out.join(files["hdr"].as_str().unwrap())).unwrap();
            for key in [
                "hdr",
                "png",
                "luminance_png",
                "workplane_png",
                "workplane_csv",
                "ceiling_csv",
            ] {
                let name = files
                    .get(key)
                    .and_then(Value::as_str)
                    .unwrap_or_else(|| panic!("{} {var}: no {key}", d["key"]));
                let p = out.join(name);
                assert!(p.is_file(), "{}", p.display());
                if name.ends_with(".png") {
                    let g = &d["variants"][var]["workplane"];
                    let (w, h) = match key {
                        "workplane_png" => (
                            g["nx"].as_u64().unwrap() as u32 * 40,
                            g["ny"].as_u64().unwrap() as u32 * 40,
                        ),
                        _ => (pic.width as u32, pic.height as u32),
                    };
                    check_png(&p, w, h);
                    assert!(
                        html.contains(&format!("src=\"{name}\"")),
                        "index.html does not show {name}"
                    );
                    pngs += 1;
                }
            }
            assert!(
                pic.view
                    .as_deref()
                    .unwrap_or("")
                    .contains("-vp 1.725 0.3 1.35")
            );
            let csv = std::fs::read_to_string(out.join(files["workplane_csv"].as_str().unwrap()))
                .unwrap();
            let n = d["variants"][var]["workplane"]["nx"].as_u64().unwrap()
                * d["variants"][var]["workplane"]["ny"].as_u64().unwrap();
            assert_eq!(csv.lines().count() as u64, n + 1);
        }
    }
    assert_eq!(pngs, 18);
}

#[test]
fn demo_into_an_unusable_directory_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let blocker = d.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_cfsrad"))
        .args(["demo", "--quick", "--out"])
        .arg(blocker.join("sub"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("cannot create") && e.contains("sub"), "{e}");
}
