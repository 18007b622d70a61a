//! NREL TMY3 CSV: line 1 `site id,"name",state,time zone,latitude,longitude,elevation`
//! (time zone in hours and longitude both **east positive**, as EPW), line 2 the column
//! names, then one row per hour: `MM/DD/YYYY`, `HH:MM` (the hour *ending* at HH, local
//! standard time, 01:00..24:00), and the irradiances, found by column name. Irradiances are
//! hourly sums in Wh/m², i.e. mean W/m² as EPW's; −9900 marks missing data.

use super::{Error, Hour, Site, Weather, check_date, check_irradiance, num};
use std::path::Path;

const DATE: &str = "Date (MM/DD/YYYY)";
const TIME: &str = "Time (HH:MM)";
const DNI: &str = "DNI (W/m^2)";
const DHI: &str = "DHI (W/m^2)";

/// Whether `text` looks like TMY3: its second line names the date column.
pub fn looks_like(text: &str) -> bool {
    text.lines().nth(1).is_some_and(|l| l.trim_start_matches('\u{feff}').starts_with(DATE))
}

/// Splits one CSV line; `"..."` fields may hold commas (site names do).
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            _ => out.last_mut().unwrap().push(c),
        }
    }
    out
}

pub fn parse(text: &str, path: &Path) -> Result<Weather, Error> {
    let bad = |line: usize, what: String| Error::Format { path: path.to_path_buf(), line, what };
    let mut lines = text.lines();
    let first = lines.next().ok_or_else(|| Error::File { path: path.to_path_buf(), what: "empty file, expected a TMY3 header line".into() })?;
    let h = fields(first.trim_start_matches('\u{feff}'));
    if h.len() < 7 {
        return Err(bad(1, format!("expected the TMY3 site line `id,\"name\",state,time zone,latitude,longitude,elevation` (7 fields), found {} fields", h.len())));
    }
    let timezone_hours = num(path, 1, &h[3], "time zone (hours, east positive)")?;
    let latitude = num(path, 1, &h[4], "latitude")?;
    let longitude_east = num(path, 1, &h[5], "longitude (east positive)")?;
    let elevation_m = num(path, 1, &h[6], "elevation (m)")?;
    if !(-90.0..=90.0).contains(&latitude) || !(-180.0..=180.0).contains(&longitude_east) || !(-12.0..=14.0).contains(&timezone_hours) {
        return Err(bad(1, format!("latitude {latitude}, longitude {longitude_east} or time zone {timezone_hours} out of range")));
    }
    let name = [h[1].trim(), h[2].trim()].iter().filter(|s| !s.is_empty()).copied().collect::<Vec<_>>().join(", ");
    let site = Site { name, latitude, longitude_east, timezone_hours, elevation_m };

    let cols = lines.next().map(fields).unwrap_or_default();
    let col = |name: &str| {
        cols.iter().position(|c| c.trim() == name).ok_or_else(|| bad(2, format!("expected a column named `{name}` in the TMY3 column-name line")))
    };
    let (ci_date, ci_time, ci_dni, ci_dhi) = (col(DATE)?, col(TIME)?, col(DNI)?, col(DHI)?);
    let need = ci_date.max(ci_time).max(ci_dni).max(ci_dhi) + 1;

    let mut hours = Vec::new();
    for (i, line) in lines.enumerate() {
        let ln = i + 3;
        if line.trim().is_empty() {
            continue;
        }
        let f = fields(line);
        if f.len() < need {
            return Err(bad(ln, format!("expected at least {need} comma-separated fields (up to `{}`), found {}", cols[need - 1].trim(), f.len())));
        }
        let date: Vec<&str> = f[ci_date].trim().split('/').collect();
        if date.len() != 3 {
            return Err(bad(ln, format!("expected a date MM/DD/YYYY, found {:?}", f[ci_date].trim())));
        }
        let (month, day) = check_date(path, ln, num(path, ln, date[0], "month")?, num(path, ln, date[1], "day")?)?;
        let hour = match f[ci_time].trim().split_once(':') {
            Some((hh, "00")) => num(path, ln, hh, "hour")?,
            _ => return Err(bad(ln, format!("expected a time HH:00 (the hour ending at HH), found {:?}", f[ci_time].trim()))),
        };
        if hour.fract() != 0.0 || !(1.0..=24.0).contains(&hour) {
            return Err(bad(ln, format!("hour must be 01:00..24:00 (hour ending), found {hour}")));
        }
        let dn = num(path, ln, &f[ci_dni], "direct normal irradiance")?;
        let dh = num(path, ln, &f[ci_dhi], "diffuse horizontal irradiance")?;
        if dn == -9900.0 || dh == -9900.0 {
            return Err(bad(ln, "irradiance -9900 marks missing data in TMY3: fill the gap first".into()));
        }
        let (dn, dh) = check_irradiance(path, ln, dn, dh)?;
        hours.push(Hour { month, day, hour: hour as u32, time: hour - 0.5, direct_normal: dn, diffuse_horizontal: dh });
    }
    if hours.is_empty() {
        return Err(Error::File { path: path.to_path_buf(), what: "no hourly data after the 2 TMY3 header lines".into() });
    }
    Ok(Weather { site, hours, source: path.to_path_buf() })
}
