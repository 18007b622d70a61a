//! Weather → skies, by upstream programs: gendaymtx for the Reinhart sky vectors (sky
//! alone, and the sun alone spread over patches for the methods that need it), gendaylit for
//! the sun's true position and radiance in each hour.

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
    let mut r = Run::new(engine, "gendaymtx").args(["-h", "-of", "-O0", "-m"]).arg(mf.to_string());
    if rotation != 0.0 {
        r = r.arg("-r").arg(rotation.to_string());
    }
    if let Some(p) = part {
        r = r.arg(p);
    }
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

/// One thread's suns: (hour, its sun).
type HourSuns = anyhow::Result<Vec<(usize, Option<Sun>)>>;

/// The sun of every hour (None at night or with no direct light), gendaylit run on two
/// threads.
pub fn suns(engine: &Engine, w: &Weather) -> anyhow::Result<Vec<Option<Sun>>> {
    let idx: Vec<usize> = (0..w.hours.len()).filter(|&k| w.hours[k].direct_normal > 0.0).collect();
    let mut out = vec![None; w.hours.len()];
    let chunks: Vec<&[usize]> = idx.chunks(idx.len().div_ceil(2).max(1)).collect();
    let results: Vec<HourSuns> = std::thread::scope(|sc| {
        let hs: Vec<_> = chunks
            .iter()
            .map(|ch| {
                sc.spawn(move || -> anyhow::Result<Vec<(usize, Option<Sun>)>> {
                    let mut v = Vec::with_capacity(ch.len());
                    for &k in ch.iter() {
                        crate::interrupt::check()?;
                        let h = &w.hours[k];
                        let t = gendaylit(engine, &w.site, h)
                            .with_context(|| format!("gendaylit for {}/{} hour {}", h.month, h.day, h.hour))?;
                        v.push((k, t.as_deref().and_then(parse_sun)));
                    }
                    Ok(v)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("gendaylit thread")).collect()
    });
    for r in results {
        for (k, s) in r? {
            out[k] = s;
        }
    }
    Ok(out)
}
