//! The moment's sky: a Radiance sky file the user gives (in the model's axes), or gendaylit
//! on one hour of a weather file, at the model's site where it says one, turned by the site's
//! `rotation` into the model's axes.

use std::path::Path;

use anyhow::{Context, bail};
use serde::Serialize;

use crate::annual::sky::{gendaylit_args, parse_sun};
use crate::annual::weather::{self, Hour};
use crate::engine::Engine;
use crate::model::Model;
use crate::radiance::Run;

/// A sky ready for the scene, and what made it.
#[derive(Debug, Clone, Serialize)]
pub struct MomentSky {
    /// Radiance scene text (sky function, sun, sky and ground glows).
    #[serde(skip)]
    pub text: String,
    /// What it is: `file SKY.rad`, or `gendaylit M D T -a ... (weather W, hour H)`.
    pub source: String,
    /// Unit vector toward the sun in the model's axes, when there is a sun.
    pub sun_direction: Option<[f64; 3]>,
    /// The sun's altitude (degrees) and the site's rotation applied (degrees).
    pub sun_altitude: Option<f64>,
    pub rotation: f64,
}

/// The glows every sky file needs after gensky's or gendaylit's output.
pub const GLOWS: &str = "skyfunc glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\n\
skyfunc glow ground_glow\n0\n0\n4 1 1 1 0\n\nground_glow source ground\n0\n0\n4 0 0 -1 180\n";

/// A sky file as the user wrote it (`!commands` in it run in the model's directory).
pub fn from_file(path: &Path) -> anyhow::Result<MomentSky> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read the sky file", path.display()))?;
    from_text(text, &format!("file {}", path.display()), &path.display().to_string())
}

/// A sky given as Radiance text (`source` says what made it; `name` names it in errors).
pub fn from_text(text: String, source: &str, name: &str) -> anyhow::Result<MomentSky> {
    if text.trim().is_empty() {
        bail!("{name}: the sky file is empty");
    }
    let sun = parse_sun(&text).map(|s| s.dir);
    Ok(MomentSky { text, source: source.to_string(), sun_direction: sun, sun_altitude: sun.map(altitude), rotation: 0.0 })
}

fn altitude(d: [f64; 3]) -> f64 {
    d[2].clamp(-1.0, 1.0).asin().to_degrees()
}

/// `M/D/H`: month, day and the weather file's hour label (1..=24, "hour ending at").
pub fn parse_at(s: &str) -> anyhow::Result<(u32, u32, u32)> {
    let p: Vec<&str> = s.split('/').collect();
    let bad = || anyhow::anyhow!("--at {s}: expected MONTH/DAY/HOUR, e.g. 6/21/12 (hour as the weather file labels it, 1..24)");
    if p.len() != 3 {
        return Err(bad());
    }
    let n: Vec<u32> = p.iter().map(|x| x.trim().parse::<u32>()).collect::<Result<_, _>>().map_err(|_| bad())?;
    if !(1..=12).contains(&n[0]) || !(1..=31).contains(&n[1]) || !(1..=24).contains(&n[2]) {
        return Err(bad());
    }
    Ok((n[0], n[1], n[2]))
}

/// The model's `[site]` over the weather file's, where given.
pub fn site_of(model: &Model, w: &weather::Site) -> weather::Site {
    let s = &model.site;
    weather::Site {
        name: w.name.clone(),
        latitude: s.latitude.unwrap_or(w.latitude),
        longitude_east: s.longitude.unwrap_or(w.longitude_east),
        timezone_hours: s.timezone.unwrap_or(w.timezone_hours),
        elevation_m: s.elevation.unwrap_or(w.elevation_m),
    }
}

/// gendaylit on the hour `at` of the weather file `file`, turned into the model's axes.
pub fn from_weather(engine: &Engine, model: &Model, file: &Path, at: &str) -> anyhow::Result<MomentSky> {
    let (month, day, hour) = parse_at(at)?;
    let w = weather::read(file)?;
    let h: &Hour = w
        .hours
        .iter()
        .find(|h| h.month == month && h.day == day && h.hour == hour)
        .with_context(|| format!("{}: no hour {month}/{day}/{hour} in the weather file", file.display()))?;
    if h.direct_normal <= 0.0 && h.diffuse_horizontal <= 0.0 {
        bail!("{}: hour {month}/{day}/{hour} is dark (no direct or diffuse irradiance): nothing to simulate", file.display());
    }
    let site = site_of(model, &w.site);
    let args = gendaylit_args(&site, h);
    let out = Run::new(engine, "gendaylit").args(&args).output(None)?;
    let raw = String::from_utf8_lossy(&out.stdout).into_owned();
    if !raw.contains("skyfunc") {
        bail!("gendaylit {} made no sky for {month}/{day}/{hour} (sun below the horizon?): {}", args.join(" "), out.stderr.trim());
    }
    let rotation = model.site.rotation;
    let text = if rotation != 0.0 {
        let o = Run::new(engine, "xform").args(["-rz".to_string(), rotation.to_string()]).output(Some(raw.as_bytes()))?;
        String::from_utf8_lossy(&o.stdout).into_owned()
    } else {
        raw.clone()
    };
    let sun = parse_sun(&raw).map(|s| model.site.to_model(s.dir));
    let source = format!("gendaylit {} (weather {}, hour {month}/{day}/{hour}){}", args.join(" "), file.display(), if rotation != 0.0 { format!(" | xform -rz {rotation}") } else { String::new() });
    Ok(MomentSky { text: format!("{}\n{GLOWS}", text.trim_end()), source, sun_direction: sun, sun_altitude: sun.map(altitude), rotation })
}
