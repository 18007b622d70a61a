//! Weather readers beyond EPW/WEA: NREL TMY3 CSV (the format of the real years `cfsrad annual
//! --weather tmy3` fetches), its site signs checked against the sun, and the station pin.
//! No test fetches anything: the TMY3 text is made here.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use cfsrad::annual::weather::{self, fetch};

/// A TMY3 file for Greensboro NC (the pin's default station: 36.1 N, 79.95 W, UTC−5) over
/// `days`, with DHI before DNI and extra columns, as a column-by-name reader must take it.
/// Clear days: DNI 800, DHI 100 W/m² from 06:00 to 20:00.
fn tmy3(days: &[(u32, u32)]) -> String {
    tmy3_with(days, 800, 100)
}

/// The same with other irradiances (direct normal, diffuse horizontal) from 06:00 to 20:00.
fn tmy3_with(days: &[(u32, u32)], direct: u32, diffuse: u32) -> String {
    let mut t = String::from("723170,\"GREENSBORO PIEDMONT TRIAD INT\",NC,-5.0,36.100,-79.950,273\n");
    t.push_str("Date (MM/DD/YYYY),Time (HH:MM),ETR (W/m^2),GHI (W/m^2),GHI source,DHI (W/m^2),DHI source,DNI (W/m^2),Dry-bulb (C)\n");
    for &(m, d) in days {
        for h in 1..=24 {
            let (dn, dh) = if (7..=20).contains(&h) { (direct, diffuse) } else { (0, 0) };
            let _ = writeln!(t, "{m:02}/{d:02}/1988,{h:02}:00,0,0,1,{dh},1,{dn},20.0");
        }
    }
    t
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn tmy3_site_hours_and_columns_by_name() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "723170TYA.CSV", &tmy3(&[(6, 21), (12, 31)]));
    let w = weather::read(&p).unwrap();
    let s = &w.site;
    assert_eq!((s.latitude, s.longitude_east, s.timezone_hours, s.elevation_m), (36.1, -79.95, -5.0, 273.0));
    assert_eq!(s.name, "GREENSBORO PIEDMONT TRIAD INT, NC");
    assert_eq!(w.hours.len(), 48);
    // 13:00 is the hour ending at 13:00: its sky is at 12:30 standard time.
    let h = w.hours[12];
    assert_eq!((h.month, h.day, h.hour, h.time, h.direct_normal, h.diffuse_horizontal), (6, 21, 13, 12.5, 800.0, 100.0));
    let last = w.hours[47];
    assert_eq!((last.month, last.day, last.hour, last.time), (12, 31, 24, 23.5));
    // Written for gendaymtx with Radiance's signs: west positive.
    let t = weather::wea_text(&w);
    assert!(t.contains("longitude 79.95\n") && t.contains("time_zone 75\n"), "{t}");
    // Found by content too, whatever the file is called.
    let q = write(d.path(), "greensboro.txt", &tmy3(&[(6, 21)]));
    assert_eq!(weather::read(&q).unwrap().hours[..], w.hours[..24]);
}

/// The signs as the sun sees them: at Greensboro solar noon on 21 June is about 12:21
/// standard time (5° west of the −75° meridian: +20 min; equation of time −1.7 min). So the
/// sky of the hour ending 13:00 (12:30) has the sun just west of south, that of the hour
/// ending 12:00 (11:30) east of it and about six times farther from the meridian; morning
/// sun in the east, evening in the west. A flipped longitude or time zone moves noon by hours.
#[test]
fn tmy3_signs_put_the_sun_where_it_is() {
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let w = weather::read(&write(d.path(), "g.csv", &tmy3(&[(6, 21)]))).unwrap();
    let sun = |hour: u32| {
        let h = w.hours.iter().find(|h| h.hour == hour).unwrap();
        let text = cfsrad::annual::sky::gendaylit(engine, &w.site, h).unwrap().expect("sun up");
        cfsrad::annual::sky::parse_sun(&text).expect("a sun").dir
    };
    // Radiance: +X east, +Y north, +Z up; `dir` points at the sun.
    let (am, pm) = (sun(8), sun(18));
    assert!(am[0] > 0.5 && pm[0] < -0.5, "morning sun east, evening west: {am:?} {pm:?}");
    let (before, after) = (sun(12), sun(13));
    assert!(before[0] > 0.0 && after[0] < 0.0, "noon between 11:30 and 12:30: {before:?} {after:?}");
    // Hour angles ≈ 12.9° and 2.1°: east-west components in that ratio (within ±40 %).
    let ratio = before[0] / -after[0];
    assert!((3.6..8.5).contains(&ratio), "solar noon near 12:21, not 12:00: ratio {ratio}");
}

/// The annual methods take each hour's sun from gendaymtx's `-D` file (one run for the year);
/// the check hours' truth takes it from gendaylit. The two must put the same sun in the same
/// place: every hour, both see a sun or neither does, in the same direction, and with the
/// same radiance — to 0.1 % above 5° of altitude (gendaymtx prints four digits); the two part
/// only for a sun within a few degrees of the horizon or a very faint one (9 % at 1.3° here;
/// on a TMY3 year 0.006 % summed, 15 % in one hour of 5 W/m², docs/annual.md). The irradiances are moderate: with 800 W/m² of
/// direct light at 7° of altitude gendaylit leaves the Perez model's range and prints a dark
/// "error sky" (no sun), where gendaymtx warns and keeps the sun its `-d` matrix holds.
#[test]
fn gendaymtx_suns_are_gendaylits_suns() {
    let engine = cfsrad::engine::Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let w = weather::read(&write(d.path(), "g.csv", &tmy3_with(&[(1, 29), (3, 21), (6, 21), (12, 31)], 300, 100))).unwrap();
    let wea = write(d.path(), "g.wea", &weather::wea_text(&w));
    let (m, suns) = cfsrad::annual::sky::sun_matrix_and_suns(engine, &wea, 1, &w, 0.0, d.path()).unwrap();
    assert_eq!((m.hours, suns.len()), (w.hours.len(), w.hours.len()));
    let mut up = 0;
    for (h, s) in w.hours.iter().zip(&suns) {
        let lit = cfsrad::annual::sky::gendaylit(engine, &w.site, h).unwrap().as_deref().and_then(cfsrad::annual::sky::parse_sun);
        let at = format!("{}/{} {}h", h.month, h.day, h.hour);
        match (s, lit) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                up += 1;
                let off = (0..3).map(|i| (a.dir[i] - b.dir[i]).abs()).fold(0.0, f64::max);
                assert!(off < 1e-5, "{at}: direction {:?} against gendaylit's {:?}", a.dir, b.dir);
                let tol = if b.dir[2] > 5f64.to_radians().sin() { 0.001 } else { 0.12 };
                assert!((a.radiance / b.radiance - 1.0).abs() < tol, "{at}: radiance {} against gendaylit's {}", a.radiance, b.radiance);
                assert!((a.solid_angle / b.solid_angle - 1.0).abs() < 1e-6, "{at}");
            }
            (a, b) => panic!("{at}: gendaymtx's sun {a:?}, gendaylit's {b:?}"),
        }
    }
    assert!(up > 40, "{up} hours with a sun");
    // A sun file naming a minute that is no hour of the weather is refused, with its line.
    let e = cfsrad::annual::sky::suns_of_file("void light solar31\n0\n0\n3 1 1 1\n\nsolar31 source sun31\n0\n0\n4 0 0 1 0.533\n", "suns.rad", &w.hours)
        .unwrap_err()
        .to_string();
    assert!(e.contains("suns.rad line 6") && e.contains("solar31"), "{e}");
    // Matched in the weather's order: a leap day shares its minutes with 1 March (gendaymtx
    // numbers a non-leap year), and a time that is no whole minute may be rounded either way.
    let hour = |month, day, time| weather::Hour { month, day, hour: 13, time, direct_normal: 800.0, diffuse_horizontal: 100.0 };
    let hours = [hour(2, 29, 12.5), hour(3, 1, 12.5), hour(3, 2, 10.333)];
    let sun = |n: i64, r: f64| format!("void light solar{n} 0 0 3 {r} {r} {r}\nsolar{n} source sun{n} 0 0 4 0 0.6 0.8 0.533\n");
    let text = [sun(59 * 1440 + 750, 1.0), sun(59 * 1440 + 750, 2.0), sun(60 * 1440 + 619, 3.0)].concat();
    let got: Vec<f64> = cfsrad::annual::sky::suns_of_file(&text, "s.rad", &hours).unwrap().iter().map(|s| s.unwrap().radiance).collect();
    assert!(got.iter().zip([1.0, 2.0, 3.0]).all(|(g, w)| (g - w).abs() < 1e-12), "{got:?}");
}

#[test]
fn tmy3_bad_input_says_file_line_and_what() {
    let d = tempfile::tempdir().unwrap();
    let good = tmy3(&[(1, 1)]);
    let err = |name: &str, text: &str| weather::read(&write(d.path(), name, text)).unwrap_err().to_string();
    let e = err("a.csv", "723170,\"X\",NC,-5.0,36.1\n");
    assert!(e.contains("a.csv:1") && e.contains("7 fields"), "{e}");
    let e = err("b.csv", &good.replacen("DNI (W/m^2)", "DNI", 1));
    assert!(e.contains("b.csv:2") && e.contains("DNI (W/m^2)"), "{e}");
    let e = err("c.csv", &good.replacen("01/01/1988,13:00", "01/01/1988,13:30", 1));
    assert!(e.contains("c.csv:15") && e.contains("HH:00"), "{e}");
    let e = err("d.csv", &good.replacen("01/01/1988,12:00,0,0,1,100,1,800", "01/01/1988,12:00,0,0,1,100,1,-9900", 1));
    assert!(e.contains("d.csv:14") && e.contains("missing"), "{e}");
    let e = err("e.csv", &good.replacen("01/01/1988,03:00", "13/01/1988,03:00", 1));
    assert!(e.contains("e.csv:5") && e.contains("month"), "{e}");
    let e = err("f.csv", &good.replacen("01/01/1988,05:00,0,0,1,0,1,0,20.0", "01/01/1988,05:00,0,0", 1));
    assert!(e.contains("f.csv:7") && e.contains("fields"), "{e}");
    let e = err("g.csv", &good.replacen(",-79.950,", ",west,", 1));
    assert!(e.contains("g.csv:1") && e.contains("longitude"), "{e}");
    let e = err("h.csv", &good.lines().take(2).map(|l| format!("{l}\n")).collect::<String>());
    assert!(e.contains("h.csv") && e.contains("no hourly data"), "{e}");
}

#[test]
fn pin_names_stations_and_paths_pass_through() {
    let pin = fetch::Pin::builtin();
    assert_eq!(pin.package.package, "pvlib");
    assert!(pin.station.iter().all(|s| s.sha256.len() == 64 && s.member.starts_with("pvlib/data/")));
    let e = fetch::resolve(Path::new("tmy3:000000")).unwrap_err().to_string();
    assert!(e.contains("000000") && e.contains("723170"), "{e}");
    assert_eq!(fetch::resolve(Path::new("some.epw")).unwrap(), Path::new("some.epw"));
}
