//! Weather → skies, by upstream programs: gendaymtx for the Reinhart sky vectors (sky
//! alone, and the sun alone spread over patches for the methods that need it) and, in the
//! same run, the sun's true position and radiance in each hour; gendaylit for the one-hour
//! skies of the check hours and sweeps.

use std::path::Path;

use anyhow::{Context, bail};

use super::weather::{Hour, Site, Weather};
use crate::engine::Engine;
use crate::radiance::Run;

/// A patch × hour matrix of sky radiance (Radiance's visible W/sr/m², one channel: the
/// skies are grey), `values[patch * hours + hour]`.
#[derive(Debug, Clone)]
pub struct SkyMatrix {
    pub patches: usize,
    pub hours: usize,
    pub values: Vec<f32>,
}

/// Number of Reinhart patches (ground included) for a subdivision.
pub fn reinhart_patches(mf: u32) -> usize {
    let bands = [30usize, 30, 24, 24, 18, 12, 6];
    let m = mf as usize;
    1 + bands.iter().map(|n| n * m * m).sum::<usize>() + 1
}

/// gendaymtx on `wea` (a WEA file written by the caller): `-s` sky only, `-d` sun only,
/// neither: both. Visible radiation (`-O0`), grey.
pub fn gendaymtx(engine: &Engine, wea: &Path, mf: u32, part: Option<&str>, hours: usize) -> anyhow::Result<SkyMatrix> {
    gendaymtx_rotated(engine, wea, mf, part, hours, 0.0)
}

/// The same with the sky turned `rotation` degrees about the zenith (gendaymtx's `-r`: the
/// model's +Y is `rotation` degrees clockwise from north, seen from above).
pub fn gendaymtx_rotated(engine: &Engine, wea: &Path, mf: u32, part: Option<&str>, hours: usize, rotation: f64) -> anyhow::Result<SkyMatrix> {
    let extra: Vec<String> = part.into_iter().map(String::from).collect();
    run_gendaymtx(engine, wea, mf, &extra, hours, rotation)
}

fn run_gendaymtx(engine: &Engine, wea: &Path, mf: u32, extra: &[String], hours: usize, rotation: f64) -> anyhow::Result<SkyMatrix> {
    let mut r = Run::new(engine, "gendaymtx").args(["-h", "-of", "-O0", "-m"]).arg(mf.to_string());
    if rotation != 0.0 {
        r = r.arg("-r").arg(rotation.to_string());
    }
    r = r.args(extra);
    let out = r.arg(wea).output(None)?;
    let patches = reinhart_patches(mf);
    let n = patches * hours * 3;
    if out.stdout.len() != n * 4 {
        bail!(
            "gendaymtx wrote {} bytes, expected {patches} patches × {hours} hours × 3 floats ({}): {}",
            out.stdout.len(),
            n * 4,
            out.stderr.trim()
        );
    }
    let f: Vec<f32> = out.stdout.chunks_exact(4).map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]])).collect();
    let values = f.chunks_exact(3).map(|c| 0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2]).collect();
    Ok(SkyMatrix { patches, hours, values })
}

/// The sun of one hour as gendaylit puts it: direction toward the sun (world), radiance
/// (visible W/sr/m²) and solid angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sun {
    pub dir: [f64; 3],
    pub radiance: f64,
    pub solid_angle: f64,
}

impl Sun {
    /// Direct normal irradiance in Radiance units (×179 for lux).
    pub fn normal_irradiance(&self) -> f64 {
        self.radiance * self.solid_angle
    }
}

/// gendaylit's arguments for an hour.
pub fn gendaylit_args(site: &Site, h: &Hour) -> Vec<String> {
    vec![
        h.month.to_string(),
        h.day.to_string(),
        format!("{:.4}", h.time),
        "-a".into(),
        site.latitude.to_string(),
        "-o".into(),
        (-site.longitude_east).to_string(),
        "-m".into(),
        (-site.timezone_hours * 15.0).to_string(),
        "-W".into(),
        h.direct_normal.to_string(),
        h.diffuse_horizontal.to_string(),
        "-O".into(),
        "0".into(),
    ]
}

/// gendaylit's sky text for an hour (None when the sun is down or the sky dark).
pub fn gendaylit(engine: &Engine, site: &Site, h: &Hour) -> anyhow::Result<Option<String>> {
    if h.direct_normal <= 0.0 && h.diffuse_horizontal <= 0.0 {
        return Ok(None);
    }
    let out = Run::new(engine, "gendaylit").args(gendaylit_args(site, h)).output(None)?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !text.contains("skyfunc") {
        return Ok(None);
    }
    Ok(Some(text))
}

/// The `solar` light and `sun` source of gendaylit's text.
pub fn parse_sun(text: &str) -> Option<Sun> {
    let sun = crate::radiance::gensky::solar_source(text)?;
    let (rgb, d) = (sun.rgb, sun.dir);
    let n = sun.norm();
    let radiance = 0.265 * rgb[0] + 0.670 * rgb[1] + 0.065 * rgb[2];
    if !(n.is_finite() && n > 0.0) || radiance <= 0.0 || d[2] <= 0.0 {
        return None;
    }
    Some(Sun {
        dir: [d[0] / n, d[1] / n, d[2] / n],
        radiance,
        solid_angle: sun.solid_angle(),
    })
}

/// The sun matrix (`-d`: the sun alone spread over its patches) and, from the same
/// gendaymtx run's `-D` file, each hour's sun at its true position (None at night or with no
/// direct light) — one process for the year where gendaylit needs one per hour. Both are
/// turned by `rotation` (gendaymtx turns its suns as [`Site::to_model`] does). gendaymtx and
/// gendaylit share Radiance's Perez model: their suns agree in direction, and in radiance to
/// 0.1 % in most hours, a few % near the horizon, 0.006 % summed over a TMY3 year
/// (docs/annual.md).
pub fn sun_matrix_and_suns(engine: &Engine, wea: &Path, mf: u32, w: &Weather, rotation: f64, dir: &Path) -> anyhow::Result<(SkyMatrix, Vec<Option<Sun>>)> {
    let file = dir.join("suns.rad");
    // A file left by an earlier run must not stand in for this one's.
    let _ = std::fs::remove_file(&file);
    let extra = ["-d".to_string(), "-D".into(), file.display().to_string()];
    let m = run_gendaymtx(engine, wea, mf, &extra, w.hours.len(), rotation)?;
    let text = std::fs::read_to_string(&file).with_context(|| format!("gendaymtx's sun file {}", file.display()))?;
    let suns = suns_of_file(&text, &file.display().to_string(), &w.hours)?;
    Ok((m, suns))
}

/// gendaymtx's minute of the (non-leap) year for an hour, as it numbers its `solarN` suns.
fn minute_of_year(h: &Hour) -> i64 {
    const BEFORE: [i64; 12] = [0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334];
    let m = (h.month.clamp(1, 12) - 1) as usize;
    (BEFORE[m] + h.day as i64 - 1) * 1440 + (h.time * 60.0).round() as i64
}

/// The suns of a gendaymtx `-D` file by hour: `void light solarN` (its radiance) and
/// `solarN source sunN` (its direction), N the hour's minute of the year. gendaymtx writes
/// them in the weather's order, so they are matched in order (a leap day shares its minutes
/// with 1 March; a minute off by one is a rounded time).
pub fn suns_of_file(text: &str, source: &str, hours: &[Hour]) -> anyhow::Result<Vec<Option<Sun>>> {
    let prims = crate::reference::sky::primitives(text, source)?;
    let minutes: Vec<i64> = hours.iter().map(minute_of_year).collect();
    let mut out = vec![None; hours.len()];
    let mut radiance = std::collections::HashMap::new();
    let mut next = 0;
    for p in &prims {
        match (p.ptype.as_str(), p.reals.as_slice()) {
            ("light", [r, g, b]) => {
                radiance.insert(p.name.as_str(), 0.265 * r + 0.670 * g + 0.065 * b);
            }
            ("source", [x, y, z, angle]) => {
                let n = p.modifier.strip_prefix("solar").and_then(|n| n.parse::<i64>().ok());
                let k = n.and_then(|n| (next..hours.len()).find(|&k| (minutes[k] - n).abs() <= 1));
                let (Some(k), Some(&rad)) = (k, radiance.get(p.modifier.as_str())) else {
                    bail!("{source} line {}: sun '{}' is no hour of the weather after hour {next} (gendaymtx names its suns solar<minute of the year>, in the weather's order)", p.line, p.modifier);
                };
                next = k + 1;
                let len = (x * x + y * y + z * z).sqrt();
                if rad > 0.0 && len > 0.0 && *z > 0.0 {
                    let solid_angle = crate::radiance::gensky::SolarSource { rgb: [rad; 3], dir: [*x, *y, *z], angle: *angle }.solid_angle();
                    out[k] = Some(Sun { dir: [x / len, y / len, z / len], radiance: rad, solid_angle });
                }
            }
            _ => {}
        }
    }
    Ok(out)
}
