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
