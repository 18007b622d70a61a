//! Weather files: EnergyPlus EPW, Radiance/DAYSIM WEA (gendaymtx's input) and NREL TMY3 CSV
//! (`tmy3`; real years fetched from a registry by `fetch`).
//!
//! EPW gives longitude and time zone **east positive**; WEA (like every Radiance program)
//! **west positive**. Internally the site is kept east positive, as EPW has it. EPW's hour h
//! is the hour ending at h (standard time), so its sky is taken at h − 0.5; a WEA file
//! already gives that time.

pub mod fetch;
pub mod tmy3;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}:{line}: {what}", path.display())]
    Format { path: PathBuf, line: usize, what: String },
    #[error("{}: {what}", path.display())]
    File { path: PathBuf, what: String },
}

/// Where the weather was recorded.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Site {
    pub name: String,
    /// Degrees north.
    pub latitude: f64,
    /// Degrees east (EPW's sign; Radiance's `-o` is the negative).
    pub longitude_east: f64,
    /// Standard time zone, hours east of Greenwich (EPW's sign).
    pub timezone_hours: f64,
    pub elevation_m: f64,
}

/// One hour of weather.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hour {
    pub month: u32,
    pub day: u32,
    /// The hour label of the output (1..=24, EPW's "hour ending at").
    pub hour: u32,
    /// Standard time of the sky, in hours (EPW hour − 0.5).
    pub time: f64,
    /// Direct normal irradiance, W/m².
    pub direct_normal: f64,
    /// Diffuse horizontal irradiance, W/m².
    pub diffuse_horizontal: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Weather {
    pub site: Site,
    pub hours: Vec<Hour>,
    /// The file it came from.
    pub source: PathBuf,
}

const DAYS: [u32; 12] = [31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];

/// Reads an `.epw`, `.wea` or TMY3 `.csv` file (by its extension; anything else is tried as
/// TMY3 if its second line names the `Date (MM/DD/YYYY)` column, as EPW if its first line
/// starts with `LOCATION`, else as WEA).
pub fn read(path: &Path) -> Result<Weather, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let text = String::from_utf8_lossy(&bytes);
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "csv" || (ext != "epw" && ext != "wea" && tmy3::looks_like(&text)) {
        return tmy3::parse(&text, path);
    }
    if ext == "epw" || (ext != "wea" && text.trim_start().starts_with("LOCATION")) {
        parse_epw(&text, path)
    } else {
        parse_wea(&text, path)
    }
}

fn num(path: &Path, line: usize, field: &str, what: &str) -> Result<f64, Error> {
    field.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| Error::Format {
        path: path.to_path_buf(),
        line,
        what: format!("expected {what} (a number), found {:?}", field.trim()),
    })
}

fn check_date(path: &Path, line: usize, month: f64, day: f64) -> Result<(u32, u32), Error> {
    let bad = |what: String| Error::Format { path: path.to_path_buf(), line, what };
    if month.fract() != 0.0 || !(1.0..=12.0).contains(&month) {
        return Err(bad(format!("month must be 1..12, found {month}")));
    }
    let m = month as u32;
    // 29 February is accepted (leap-year files) and treated as 28 February's sky would be.
    let last = if m == 2 { 29 } else { DAYS[m as usize - 1] };
    if day.fract() != 0.0 || day < 1.0 || day > last as f64 {
        return Err(bad(format!("day must be 1..{last} in month {m}, found {day}")));
    }
    Ok((m, day as u32))
}

fn check_irradiance(path: &Path, line: usize, dn: f64, dh: f64) -> Result<(f64, f64), Error> {
    // EPW's "missing" code is 9999; a negative or absurd value is an error, not a sky.
    for (v, what) in [(dn, "direct normal irradiance"), (dh, "diffuse horizontal irradiance")] {
        if !(0.0..=1500.0).contains(&v) {
            return Err(Error::Format {
                path: path.to_path_buf(),
                line,
                what: format!("{what} must be 0..1500 W/m², found {v} (9999 marks missing data in EPW: fill the gap first)"),
            });
        }
    }
    Ok((dn, dh))
}

/// EPW: line 1 `LOCATION,city,state,country,source,WMO,lat,lon,tz,elev`, 7 more header
/// lines, then one line per hour: year, month, day, hour, minute, ..., field 15 (1-based)
/// direct normal and field 16 diffuse horizontal irradiance (Wh/m²).
pub fn parse_epw(text: &str, path: &Path) -> Result<Weather, Error> {
    let mut lines = text.lines().enumerate();
    let (_, first) = lines.next().ok_or_else(|| Error::File { path: path.to_path_buf(), what: "empty file, expected an EPW LOCATION line".into() })?;
    let f: Vec<&str> = first.split(',').collect();
    if f.first().map(|s| s.trim()) != Some("LOCATION") || f.len() < 10 {
        return Err(Error::Format {
            path: path.to_path_buf(),
            line: 1,
            what: "expected `LOCATION,city,state,country,source,WMO,latitude,longitude,timezone,elevation`".into(),
        });
    }
    let latitude = num(path, 1, f[6], "latitude")?;
    let longitude_east = num(path, 1, f[7], "longitude")?;
    let timezone_hours = num(path, 1, f[8], "time zone")?;
    let elevation_m = num(path, 1, f[9], "elevation")?;
    if !(-90.0..=90.0).contains(&latitude) || !(-180.0..=180.0).contains(&longitude_east) || !(-12.0..=14.0).contains(&timezone_hours) {
        return Err(Error::Format {
            path: path.to_path_buf(),
            line: 1,
            what: format!("latitude {latitude}, longitude {longitude_east} or time zone {timezone_hours} out of range"),
        });
    }
    let name = [f[1], f[2], f[3]].iter().map(|s| s.trim()).filter(|s| !s.is_empty() && *s != "-").collect::<Vec<_>>().join(", ");
    let site = Site { name, latitude, longitude_east, timezone_hours, elevation_m };
    let mut hours = Vec::new();
    for (i, line) in lines {
        let ln = i + 1;
        if ln <= 8 || line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 16 {
            return Err(Error::Format {
                path: path.to_path_buf(),
                line: ln,
                what: format!("expected at least 16 comma-separated fields (year, month, day, hour, ..., direct normal, diffuse horizontal), found {}", f.len()),
            });
        }
        let (month, day) = check_date(path, ln, num(path, ln, f[1], "month")?, num(path, ln, f[2], "day")?)?;
        let h = num(path, ln, f[3], "hour")?;
        if h.fract() != 0.0 || !(1.0..=24.0).contains(&h) {
            return Err(Error::Format { path: path.to_path_buf(), line: ln, what: format!("hour must be 1..24 (hour ending), found {h}") });
        }
        let (dn, dh) = check_irradiance(path, ln, num(path, ln, f[14], "direct normal irradiance")?, num(path, ln, f[15], "diffuse horizontal irradiance")?)?;
        hours.push(Hour { month, day, hour: h as u32, time: h - 0.5, direct_normal: dn, diffuse_horizontal: dh });
    }
    if hours.is_empty() {
        return Err(Error::File { path: path.to_path_buf(), what: "no hourly data after the 8 header lines".into() });
    }
    Ok(Weather { site, hours, source: path.to_path_buf() })
}

/// WEA: `place`, `latitude`, `longitude` (west positive), `time_zone` (west positive, as a
/// meridian in degrees), `site_elevation`, `weather_data_file_units`, then
/// `month day time direct_normal diffuse_horizontal` lines.
pub fn parse_wea(text: &str, path: &Path) -> Result<Weather, Error> {
    let mut name = String::new();
    let (mut lat, mut lon_w, mut mer_w, mut elev) = (None, None, None, 0.0);
    let mut hours = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        let mut w = t.split_whitespace();
        let key = w.next().unwrap_or("");
        let rest: Vec<&str> = w.collect();
        let value = |what: &str| -> Result<f64, Error> {
            match rest.first() {
                Some(v) => num(path, ln, v, what),
                None => Err(Error::Format { path: path.to_path_buf(), line: ln, what: format!("expected a value after `{key}`") }),
            }
        };
        match key {
            "place" => name = rest.join(" "),
            "latitude" => lat = Some(value("latitude (degrees north)")?),
            "longitude" => lon_w = Some(value("longitude (degrees west)")?),
            "time_zone" => mer_w = Some(value("time zone meridian (degrees west)")?),
            "site_elevation" => elev = value("elevation (m)")?,
            "weather_data_file_units" => {}
            _ => {
                if lat.is_none() || lon_w.is_none() || mer_w.is_none() {
                    return Err(Error::Format {
                        path: path.to_path_buf(),
                        line: ln,
                        what: "data before the header: a WEA file starts with place, latitude, longitude, time_zone, site_elevation, weather_data_file_units".into(),
                    });
                }
                if rest.len() != 4 {
                    return Err(Error::Format {
                        path: path.to_path_buf(),
                        line: ln,
                        what: format!("expected `month day hour direct_normal diffuse_horizontal`, found {} fields", rest.len() + 1),
                    });
                }
                let (month, day) = check_date(path, ln, num(path, ln, key, "month")?, num(path, ln, rest[0], "day")?)?;
                let time = num(path, ln, rest[1], "hour (standard time)")?;
                if !(0.0..24.0).contains(&time) {
                    return Err(Error::Format { path: path.to_path_buf(), line: ln, what: format!("hour must be in [0, 24), found {time}") });
                }
                let (dn, dh) = check_irradiance(path, ln, num(path, ln, rest[2], "direct normal irradiance")?, num(path, ln, rest[3], "diffuse horizontal irradiance")?)?;
                let hour = (time.floor() as u32 + 1).min(24);
                hours.push(Hour { month, day, hour, time, direct_normal: dn, diffuse_horizontal: dh });
            }
        }
    }
    let (Some(latitude), Some(lw), Some(mw)) = (lat, lon_w, mer_w) else {
        return Err(Error::File { path: path.to_path_buf(), what: "missing latitude, longitude or time_zone header line".into() });
    };
    if hours.is_empty() {
        return Err(Error::File { path: path.to_path_buf(), what: "no hourly data".into() });
    }
    let site = Site { name, latitude, longitude_east: -lw, timezone_hours: -mw / 15.0, elevation_m: elev };
    Ok(Weather { site, hours, source: path.to_path_buf() })
}

/// The weather as a WEA file for gendaymtx (irradiance units: `weather_data_file_units 1`).
pub fn wea_text(w: &Weather) -> String {
    let s = &w.site;
    let mut t = format!(
        "place {}\nlatitude {}\nlongitude {}\ntime_zone {}\nsite_elevation {}\nweather_data_file_units 1\n",
        if s.name.is_empty() { "site".into() } else { s.name.replace(char::is_whitespace, "_") },
        s.latitude,
        -s.longitude_east,
        -s.timezone_hours * 15.0,
        s.elevation_m
    );
    for h in &w.hours {
        let _ = writeln!(t, "{} {} {:.3} {} {}", h.month, h.day, h.time, h.direct_normal, h.diffuse_horizontal);
    }
    t
}

/// Every (month, day) of a non-leap year.
pub fn year_days() -> Vec<(u32, u32)> {
    (1..=12u32).flat_map(|m| (1..=DAYS[m as usize - 1]).map(move |d| (m, d))).collect()
}

/// A synthetic weather file for tests and examples, as EPW text: the given days at the
/// site, the n-th day clear (direct 750, diffuse 90 W/m² at noon) when n is even and
/// overcast (diffuse 220 W/m² at noon) when odd, both shaped 1 − x² over 6:30–17:30.
/// Not a climate: the same day shape all year.
pub fn synthetic_epw(site: &Site, days: &[(u32, u32)]) -> String {
    let mut t = format!(
        "LOCATION,{},-,-,synthetic,000000,{},{},{},{}\n",
        site.name, site.latitude, site.longitude_east, site.timezone_hours, site.elevation_m
    );
    for k in 0..7 {
        let _ = writeln!(t, "HEADER{},synthetic", k + 2);
    }
    for (n, &(m, d)) in days.iter().enumerate() {
        for h in 1..=24u32 {
            // A smooth day shape around noon; the sun-up test is left to gendaymtx/gendaylit.
            let x = ((h as f64 - 0.5 - 12.0) / 6.0).abs();
            let shape = if x < 1.0 { (1.0 - x * x).max(0.0) } else { 0.0 };
            let (dn, dh) = if n % 2 == 0 { (750.0 * shape, 90.0 * shape) } else { (0.0, 220.0 * shape) };
            let _ = writeln!(
                t,
                "2001,{m},{d},{h},60,?,10,5,60,100000,0,0,300,{:.0},{:.0},{:.0},0,0,0,0,0,0,0,0,0,0",
                dn + dh,
                dn,
                dh
            );
        }
    }
    t
}
