//! gensky and gendaylit: skies for a place, date and time.

use super::{Error, Run};
use crate::engine::Engine;

/// A site. Longitudes and meridians are given **east-positive** here, as people write them;
/// the wrappers convert to Radiance's west-positive convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    pub latitude: f64,
    pub longitude_east: f64,
    /// Standard meridian of the time zone, east-positive (15° per hour east of UTC).
    pub meridian_east: f64,
}

impl Site {
    /// The LESO building, EPFL, Lausanne; central European (winter) time.
    pub const LAUSANNE: Site = Site { latitude: 46.52, longitude_east: 6.57, meridian_east: 15.0 };
}

/// gensky's sky types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkyType {
    /// CIE clear sky with sun (`+s`).
    ClearWithSun,
    /// CIE clear sky without sun (`-s`).
    ClearNoSun,
    /// Intermediate sky with sun (`+i`).
    IntermediateWithSun,
    /// CIE overcast (`-c`).
    Overcast,
    /// Uniform cloudy sky (`-u`).
    Uniform,
}

/// gensky with its options as values; [`Gensky::run`] parses the sun it writes.
///
/// ```
/// use cfsrad::engine::Engine;
/// use cfsrad::radiance::gensky::{Gensky, Site, SkyType};
///
/// let sky = Gensky::new(6, 21, 12.0, Site::LAUSANNE, SkyType::ClearWithSun).run(Engine::ensure()?)?;
/// // Lausanne, summer solstice, 12:00 CET: the sun about 66° high, a little east of south.
/// let alt = sky.sun_altitude.unwrap();
/// assert!((alt - 65.9).abs() < 0.2, "{alt}");
/// assert!(sky.sun_direction.unwrap()[0] > 0.0); // Radiance: +X east
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// `hour` is local standard time (decimal hours).
#[derive(Debug, Clone, PartialEq)]
pub struct Gensky {
    pub month: u32,
    pub day: u32,
    pub hour: f64,
    pub site: Site,
    pub sky: SkyType,
    /// `-g`: ground reflectance.
    pub ground_reflectance: Option<f64>,
    /// `-b`: zenith brightness (W/sr/m²), for a fixed sky level.
    pub zenith_brightness: Option<f64>,
    /// `-B`: horizontal diffuse irradiance (W/m²).
    pub diffuse_horizontal: Option<f64>,
    /// `-R`: horizontal direct irradiance (W/m²).
    pub direct_horizontal: Option<f64>,
}

/// The sky text and where gensky put the sun.
#[derive(Debug, Clone)]
pub struct Sky {
    pub text: String,
    /// Solar altitude and azimuth in degrees, from gensky's header (azimuth as Radiance
    /// gives it: degrees west of south).
    pub sun_altitude: Option<f64>,
    pub sun_azimuth: Option<f64>,
    /// Unit vector toward the sun (world: +X east, +Y north, +Z up).
    pub sun_direction: Option<[f64; 3]>,
}

impl Gensky {
    pub fn new(month: u32, day: u32, hour: f64, site: Site, sky: SkyType) -> Gensky {
        Gensky { month, day, hour, site, sky, ground_reflectance: None, zenith_brightness: None, diffuse_horizontal: None, direct_horizontal: None }
    }

    pub fn args(&self) -> Vec<String> {
        let mut a = vec![self.month.to_string(), self.day.to_string(), format!("{}", self.hour)];
        a.push(match self.sky {
            SkyType::ClearWithSun => "+s",
            SkyType::ClearNoSun => "-s",
            SkyType::IntermediateWithSun => "+i",
            SkyType::Overcast => "-c",
            SkyType::Uniform => "-u",
        }.to_string());
        a.extend(["-a".into(), self.site.latitude.to_string()]);
        a.extend(["-o".into(), (-self.site.longitude_east).to_string()]);
        a.extend(["-m".into(), (-self.site.meridian_east).to_string()]);
        let mut opt = |k: &str, v: Option<f64>| if let Some(v) = v { a.extend([k.to_string(), v.to_string()]) };
        opt("-g", self.ground_reflectance);
        opt("-b", self.zenith_brightness);
        opt("-B", self.diffuse_horizontal);
        opt("-R", self.direct_horizontal);
        a
    }

    pub fn run(&self, engine: &Engine) -> Result<Sky, Error> {
        let o = Run::new(engine, "gensky").args(self.args()).output(None)?;
        Ok(parse_sky(String::from_utf8_lossy(&o.stdout).into_owned()))
    }
}

/// Reads gensky's "# Solar altitude and azimuth: A Z" comment and its `source` sun.
pub fn parse_sky(text: String) -> Sky {
    let mut alt = None;
    let mut azi = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# Solar altitude and azimuth:") {
            let v: Vec<f64> = rest.split_whitespace().filter_map(|s| s.parse().ok()).collect();
            if v.len() >= 2 {
                alt = Some(v[0]);
                azi = Some(v[1]);
            }
        }
    }
    // The direction is the sun source's own vector; it is what the scene really uses.
    let toks: Vec<&str> = text.split_whitespace().collect();
    let dir = (0..toks.len().saturating_sub(8))
        .find(|&i| toks[i + 1] == "source" && toks[i + 3] == "0" && toks[i + 4] == "0" && toks[i + 5] == "4")
        .and_then(|i| {
            let c: Vec<f64> = toks[i + 6..i + 9].iter().filter_map(|s| s.parse().ok()).collect();
            (c.len() == 3).then(|| [c[0], c[1], c[2]])
        });
    Sky { text, sun_altitude: alt, sun_azimuth: azi, sun_direction: dir }
}

/// The `solar` light and its `sun` source in a gensky or gendaylit text, as written there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolarSource {
    /// The light's radiance (RGB, W/sr/m²).
    pub rgb: [f64; 3],
    /// The source's direction toward the sun (not normalised).
    pub dir: [f64; 3],
    /// Its angular diameter (degrees).
    pub angle: f64,
}

impl SolarSource {
    /// The sun disk's solid angle (sr).
    pub fn solid_angle(&self) -> f64 {
        2.0 * std::f64::consts::PI * (1.0 - (self.angle / 2.0).to_radians().cos())
    }
    /// The length of `dir`.
    pub fn norm(&self) -> f64 {
        let d = self.dir;
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    }
}

/// The sky text's `void light solar` and `solar source sun` (None when it has no sun).
pub fn solar_source(text: &str) -> Option<SolarSource> {
    let t: Vec<&str> = text.split_whitespace().collect();
    let num = |i: usize| t.get(i).and_then(|s| s.parse::<f64>().ok());
    let l = (1..t.len()).find(|&i| t[i] == "solar" && t[i - 1] == "light")?;
    let rgb = [num(l + 4)?, num(l + 5)?, num(l + 6)?];
    let s = (1..t.len()).find(|&i| t[i] == "source" && t[i - 1] == "solar")?;
    let dir = [num(s + 5)?, num(s + 6)?, num(s + 7)?];
    Some(SolarSource { rgb, dir, angle: num(s + 8)? })
}

/// gendaylit with measured irradiances (Perez all-weather sky).
#[derive(Debug, Clone, PartialEq)]
pub struct Gendaylit {
    pub month: u32,
    pub day: u32,
    pub hour: f64,
    pub site: Site,
    /// `-W direct_normal diffuse_horizontal` in W/m².
    pub direct_normal: f64,
    pub diffuse_horizontal: f64,
    pub ground_reflectance: Option<f64>,
}

impl Gendaylit {
    pub fn args(&self) -> Vec<String> {
        let mut a = vec![self.month.to_string(), self.day.to_string(), format!("{}", self.hour)];
        a.extend(["-a".into(), self.site.latitude.to_string(), "-o".into(), (-self.site.longitude_east).to_string()]);
        a.extend(["-m".into(), (-self.site.meridian_east).to_string()]);
        a.extend(["-W".into(), self.direct_normal.to_string(), self.diffuse_horizontal.to_string()]);
        if let Some(g) = self.ground_reflectance {
            a.extend(["-g".into(), g.to_string()]);
        }
        a
    }
    pub fn run(&self, engine: &Engine) -> Result<Sky, Error> {
        let o = Run::new(engine, "gendaylit").args(self.args()).output(None)?;
        Ok(parse_sky(String::from_utf8_lossy(&o.stdout).into_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_solar_source_as_written() {
        let text = "# gensky\nvoid light solar\n0\n0\n3 1 2 3\n\nsolar source sun\n0\n0\n4 0 0 2 0.533\n";
        let s = solar_source(text).unwrap();
        assert_eq!((s.rgb, s.dir, s.angle, s.norm()), ([1.0, 2.0, 3.0], [0.0, 0.0, 2.0], 0.533, 2.0));
        // A disk of 0.533°: π (0.2665°)² to within its curvature.
        let disk = std::f64::consts::PI * 0.2665f64.to_radians().powi(2);
        assert!((s.solid_angle() / disk - 1.0).abs() < 1e-5, "{}", s.solid_angle());
        assert!(solar_source("void light solar 0 0 3 1 2 3\n").is_none());
    }
}
