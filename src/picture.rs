//! Radiance HDR pictures: reading (RGBE, flat or run-length encoded, any of the eight
//! orientations), luminance, tone-mapped PNG and false-colour PNG with a legend, and
//! false-colour maps of sensor grids.
//!
//! Pixels are addressed as Radiance addresses them (x to the right, rows from the top of the
//! X/Y picture plane; `pvalue` prints the same positions): the resolution string says how the
//! scanlines are stored, so a file reordered by `protate` or `pflip` reads back with every
//! pixel where its X and Y put it.
//!
//! ```
//! use cfsrad::picture::{Picture, luminance};
//! // A 2 x 1 flat RGBE picture written by hand.
//! let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=2\n\n-Y 1 +X 2\n".to_vec();
//! bytes.extend_from_slice(&[128, 128, 128, 129, 0, 0, 0, 0]);
//! let pic = Picture::from_bytes(&bytes, "hand.hdr").unwrap();
//! // (128 + 0.5) / 256 * 2 = 1.00390625, then the exposure of 2 is divided out.
//! assert!((pic.get(0, 0)[0] - 0.501953125).abs() < 1e-7);
//! assert_eq!(pic.get(1, 0), [0.0; 3]);
//! assert!((luminance(pic.get(0, 0)) as f64 - 179.0 * 0.501953125).abs() < 1e-3);
//! ```

use std::io;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

/// Radiance's luminous efficacy for its RGB (lm/W).
pub const EFFICACY: f64 = 179.0;

/// Luminance (cd/m²) of a radiance triple, or illuminance (lux) of an irradiance triple:
/// 179 × (0.265 R + 0.670 G + 0.065 B), Radiance's convention.
pub fn luminance(rgb: [f32; 3]) -> f32 {
    (EFFICACY * (0.265 * rgb[0] as f64 + 0.670 * rgb[1] as f64 + 0.065 * rgb[2] as f64)) as f32
}

/// As [`luminance`], for f64 triples (rtrace output).
pub fn luminance64(rgb: [f64; 3]) -> f64 {
    EFFICACY * (0.265 * rgb[0] + 0.670 * rgb[1] + 0.065 * rgb[2])
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{source_name}: header line {line}: {what}")]
    Header {
        source_name: String,
        line: usize,
        what: String,
    },
    #[error("{source_name}: scanline {scanline} (of {height}): {what}")]
    Data {
        source_name: String,
        scanline: usize,
        height: usize,
        what: String,
    },
    #[error("{0}")]
    Invalid(String),
    #[error("no usable font for legends (tried {tried}); set CFSRAD_FONT to a .ttf file")]
    Font { tried: String },
}

/// A picture as displayed: `data[y * width + x]`, row 0 at the top, values in Radiance's
/// radiance units (W/sr/m² per channel) with any `EXPOSURE` divided out.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    pub width: usize,
    pub height: usize,
    pub data: Vec<[f32; 3]>,
    /// The view options from the header's `VIEW=` lines (joined; later ones override).
    pub view: Option<String>,
}

impl Picture {
    /// A black picture.
    pub fn new(width: usize, height: usize) -> Picture {
        Picture {
            width,
            height,
            data: vec![[0.0; 3]; width * height],
            view: None,
        }
    }

    /// Reads a Radiance picture file.
    pub fn read(path: &Path) -> Result<Picture, Error> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Picture::from_bytes(&bytes, &path.display().to_string())
    }

    /// Parses a Radiance picture held in memory; `source_name` names it in errors.
    pub fn from_bytes(bytes: &[u8], source_name: &str) -> Result<Picture, Error> {
        let herr = |line: usize, what: String| Error::Header {
            source_name: source_name.to_string(),
            line,
            what,
        };
        let mut pos = 0usize;
        let mut line_no = 0usize;
        let next_line = |pos: &mut usize| -> Option<String> {
            if *pos >= bytes.len() {
                return None;
            }
            let end = bytes[*pos..]
                .iter()
                .position(|&b| b == b'\n')
                .map(|i| *pos + i);
            let end = end?;
            let s = String::from_utf8_lossy(&bytes[*pos..end]).into_owned();
            *pos = end + 1;
            Some(s)
        };
        let first = next_line(&mut pos)
            .ok_or_else(|| herr(1, "not a Radiance picture (empty or no header)".into()))?;
        line_no += 1;
        if !first.starts_with("#?") {
            return Err(herr(
                1,
                format!(
                    "not a Radiance picture: expected `#?RADIANCE`, found {:?}",
                    truncate(&first)
                ),
            ));
        }
        let mut exposure = [1.0f64; 3];
        let mut views: Vec<String> = Vec::new();
        loop {
            let line = next_line(&mut pos).ok_or_else(|| {
                herr(
                    line_no + 1,
                    "header does not end (no empty line before the resolution)".into(),
                )
            })?;
            line_no += 1;
            let t = line.trim_end_matches('\r');
            if t.is_empty() {
                break;
            }
            if let Some(v) = t.strip_prefix("FORMAT=") {
                let v = v.trim();
                if v == "32-bit_rle_xyze" {
                    return Err(herr(
                        line_no,
                        "XYZE pictures are not supported (expected FORMAT=32-bit_rle_rgbe)".into(),
                    ));
                }
                if v != "32-bit_rle_rgbe" {
                    return Err(herr(
                        line_no,
                        format!("unknown FORMAT {v:?} (expected 32-bit_rle_rgbe)"),
                    ));
                }
            } else if let Some(v) = t.strip_prefix("EXPOSURE=") {
                let e: f64 = v.trim().parse().map_err(|_| {
                    herr(line_no, format!("EXPOSURE is not a number: {:?}", v.trim()))
                })?;
                if !(e > 0.0 && e.is_finite()) {
                    return Err(herr(
                        line_no,
                        format!("EXPOSURE must be positive, found {e}"),
                    ));
                }
                exposure.iter_mut().for_each(|x| *x *= e);
            } else if let Some(v) = t.strip_prefix("COLORCORR=") {
                let c: Vec<f64> = v
                    .split_whitespace()
                    .filter_map(|s| s.parse().ok())
                    .collect();
                if c.len() != 3 || c.iter().any(|x| !(*x > 0.0)) {
                    return Err(herr(
                        line_no,
                        format!(
                            "COLORCORR needs three positive numbers, found {:?}",
                            v.trim()
                        ),
                    ));
                }
                for k in 0..3 {
                    exposure[k] *= c[k];
                }
            } else if let Some(v) = t.strip_prefix("VIEW=") {
                views.push(v.trim().to_string());
            }
        }
        let res = next_line(&mut pos).ok_or_else(|| {
            herr(
                line_no + 1,
                "missing resolution line (e.g. `-Y 480 +X 640`)".into(),
            )
        })?;
        line_no += 1;
        let orient = Orientation::parse(res.trim()).ok_or_else(|| {
            herr(
                line_no,
                format!(
                    "bad resolution line {:?} (expected e.g. `-Y 480 +X 640`)",
                    truncate(&res)
                ),
            )
        })?;
        let (nscan, scanlen) = (orient.nscan, orient.scanlen);
        if nscan == 0 || scanlen == 0 || nscan.checked_mul(scanlen).is_none_or(|n| n > 1 << 26) {
            return Err(herr(
                line_no,
                format!("unreasonable resolution {nscan} x {scanlen}"),
            ));
        }
        let mut rgbe = vec![[0u8; 4]; nscan * scanlen];
        let mut r = Reader { bytes, pos };
        for s in 0..nscan {
            let line = &mut rgbe[s * scanlen..(s + 1) * scanlen];
            read_scanline(&mut r, line).map_err(|what| Error::Data {
                source_name: source_name.to_string(),
                scanline: s,
                height: nscan,
                what,
            })?;
        }
        let (width, height) = orient.display_size();
        let mut data = vec![[0.0f32; 3]; width * height];
        for s in 0..nscan {
            for i in 0..scanlen {
                let (x, y) = orient.display_xy(s, i);
                let c = rgbe_to_rgb(rgbe[s * scanlen + i]);
                data[y * width + x] = [
                    (c[0] as f64 / exposure[0]) as f32,
                    (c[1] as f64 / exposure[1]) as f32,
                    (c[2] as f64 / exposure[2]) as f32,
                ];
            }
        }
        let view = if views.is_empty() {
            None
        } else {
            Some(views.join(" "))
        };
        Ok(Picture {
            width,
            height,
            data,
            view,
        })
    }

    /// The pixel at column `x`, row `y` (row 0 at the top).
    pub fn get(&self, x: usize, y: usize) -> [f32; 3] {
        self.data[y * self.width + x]
    }

    /// Luminance (cd/m²) of every pixel, or illuminance (lux) for a picture rendered with `-i`.
    pub fn luminance(&self) -> Vec<f32> {
        self.data.iter().map(|&c| luminance(c)).collect()
    }

    /// Writes the picture as a flat (not run-length encoded) Radiance RGBE file, top row first.
    pub fn write_hdr(&self, path: &Path) -> Result<(), Error> {
        let view = self.view.clone();
        crate::fsutil::write_atomic(path, |w| {
            w.write_all(b"#?RADIANCE\nSOFTWARE= cfsrad\n")?;
            if let Some(v) = &view {
                writeln!(w, "VIEW= {v}")?;
            }
            write!(
                w,
                "FORMAT=32-bit_rle_rgbe\n\n-Y {} +X {}\n",
                self.height, self.width
            )?;
            for c in &self.data {
                w.write_all(&rgb_to_rgbe(*c))?;
            }
            Ok(())
        })
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// The exposure multiplier that puts the log-average luminance at middle grey (0.18 on
    /// a 0..1 display scale), ignoring black pixels.
    pub fn auto_exposure(&self) -> f64 {
        let mut sum = 0.0;
        let mut n = 0usize;
        for &c in &self.data {
            let y = (0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2]) as f64;
            if y > 0.0 && y.is_finite() {
                sum += (y + 1e-9).ln();
                n += 1;
            }
        }
        if n == 0 {
            return 1.0;
        }
        0.18 / (sum / n as f64).exp()
    }

    /// Tone-mapped 8-bit sRGB image: value × `exposure`, clipped to [0, 1], sRGB-encoded.
    pub fn to_srgb(&self, exposure: f64) -> image::RgbImage {
        let mut img = image::RgbImage::new(self.width as u32, self.height as u32);
        for (i, p) in img.pixels_mut().enumerate() {
            let c = self.data[i];
            *p = image::Rgb([
                srgb8(c[0] as f64 * exposure),
                srgb8(c[1] as f64 * exposure),
                srgb8(c[2] as f64 * exposure),
            ]);
        }
        img
    }

    /// Writes a tone-mapped PNG (see [`Picture::to_srgb`]); `exposure` None = [`Picture::auto_exposure`].
    /// Returns the exposure used.
    pub fn write_png(&self, path: &Path, exposure: Option<f64>) -> Result<f64, Error> {
        let e = exposure.unwrap_or_else(|| self.auto_exposure());
        save_png(path, &self.to_srgb(e))?;
        Ok(e)
    }

    /// Writes a false-colour PNG of the luminance (or illuminance, for `-i` pictures) with a
    /// legend to the right. Returns the scale used.
    pub fn write_falsecolor_png(&self, path: &Path, fc: &FalseColor) -> Result<Scale, Error> {
        let lum: Vec<f64> = self.luminance().iter().map(|&v| v as f64).collect();
        let scale = fc.scale_for(&lum);
        let mut img = image::RgbImage::new(self.width as u32, self.height as u32);
        for (i, p) in img.pixels_mut().enumerate() {
            *p = image::Rgb(scale.colour(lum[i]));
        }
        let out = with_legend(&img, &scale, fc, None)?;
        save_png(path, &out)?;
        Ok(scale)
    }
}

fn truncate(s: &str) -> String {
    s.chars().take(60).collect()
}

/// The layout of the scanlines: `-Y N +X M` is the standard (rows top first, left to right).
#[derive(Debug, Clone, Copy)]
struct Orientation {
    /// The scanline axis is Y (scanlines are rows) rather than X (scanlines are columns).
    y_major: bool,
    /// Decreasing along the slow (scanline-to-scanline) axis.
    slow_neg: bool,
    fast_neg: bool,
    nscan: usize,
    scanlen: usize,
}

impl Orientation {
    fn parse(s: &str) -> Option<Orientation> {
        let t: Vec<&str> = s.split_whitespace().collect();
        if t.len() != 4 {
            return None;
        }
        let axis = |a: &str| -> Option<(bool, char)> {
            let mut c = a.chars();
            let sign = c.next()?;
            let ax = c.next()?;
            if c.next().is_some() {
                return None;
            }
            let neg = match sign {
                '-' => true,
                '+' => false,
                _ => return None,
            };
            Some((neg, ax.to_ascii_uppercase()))
        };
        let (slow_neg, a1) = axis(t[0])?;
        let (fast_neg, a2) = axis(t[2])?;
        let nscan: usize = t[1].parse().ok()?;
        let scanlen: usize = t[3].parse().ok()?;
        let y_major = match (a1, a2) {
            ('Y', 'X') => true,
            ('X', 'Y') => false,
            _ => return None,
        };
        Some(Orientation {
            y_major,
            slow_neg,
            fast_neg,
            nscan,
            scanlen,
        })
    }

    fn display_size(&self) -> (usize, usize) {
        if self.y_major {
            (self.scanlen, self.nscan)
        } else {
            (self.nscan, self.scanlen)
        }
    }

    /// Display (x, y from the top) of pixel `i` of scanline `s`.
    fn display_xy(&self, s: usize, i: usize) -> (usize, usize) {
        // Radiance's Y axis points up, so "-Y" (decreasing Y) starts at the top.
        let (w, h) = self.display_size();
        if self.y_major {
            let y = if self.slow_neg { s } else { h - 1 - s };
            let x = if self.fast_neg { w - 1 - i } else { i };
            (x, y)
        } else {
            let x = if self.slow_neg { w - 1 - s } else { s };
            let y = if self.fast_neg { i } else { h - 1 - i };
            (x, y)
        }
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn byte(&mut self) -> Result<u8, String> {
        let b = *self
            .bytes
            .get(self.pos)
            .ok_or_else(|| "file ends early (truncated picture)".to_string())?;
        self.pos += 1;
        Ok(b)
    }
    fn quad(&mut self) -> Result<[u8; 4], String> {
        Ok([self.byte()?, self.byte()?, self.byte()?, self.byte()?])
    }
}

fn read_scanline(r: &mut Reader, out: &mut [[u8; 4]]) -> Result<(), String> {
    let len = out.len();
    if !(8..=0x7fff).contains(&len) {
        return read_old(r, out, None);
    }
    let first = r.quad()?;
    if first[0] != 2 || first[1] != 2 || first[2] & 0x80 != 0 {
        return read_old(r, out, Some(first));
    }
    let n = ((first[2] as usize) << 8) | first[3] as usize;
    if n != len {
        return Err(format!("run-length scanline of {n} pixels, expected {len}"));
    }
    for ch in 0..4 {
        let mut i = 0;
        while i < len {
            let c = r.byte()? as usize;
            if c > 128 {
                let run = c - 128;
                let v = r.byte()?;
                if i + run > len {
                    return Err("run overruns the scanline".into());
                }
                for p in &mut out[i..i + run] {
                    p[ch] = v;
                }
                i += run;
            } else {
                if c == 0 || i + c > len {
                    return Err("bad literal count in run-length data".into());
                }
                for p in &mut out[i..i + c] {
                    p[ch] = r.byte()?;
                }
                i += c;
            }
        }
    }
    Ok(())
}

/// Flat pixels, with the old-style run-length repeats ((1,1,1,n) repeats the last pixel).
fn read_old(r: &mut Reader, out: &mut [[u8; 4]], first: Option<[u8; 4]>) -> Result<(), String> {
    let len = out.len();
    let mut i = 0;
    let mut shift = 0u32;
    let mut pending = first;
    while i < len {
        let q = match pending.take() {
            Some(q) => q,
            None => r.quad()?,
        };
        if q[0] == 1 && q[1] == 1 && q[2] == 1 {
            if i == 0 {
                return Err("repeat code at the start of a scanline".into());
            }
            let count = (q[3] as usize) << shift;
            if i + count > len {
                return Err("repeat overruns the scanline".into());
            }
            let prev = out[i - 1];
            for p in &mut out[i..i + count] {
                *p = prev;
            }
            i += count;
            shift += 8;
        } else {
            out[i] = q;
            i += 1;
            shift = 0;
        }
    }
    Ok(())
}

/// RGBE to floats: mantissa + ½, times 2^(e − 136) (Radiance's convention).
fn rgbe_to_rgb(q: [u8; 4]) -> [f32; 3] {
    if q[3] == 0 {
        return [0.0; 3];
    }
    let f = 2f64.powi(q[3] as i32 - 136);
    [
        ((q[0] as f64 + 0.5) * f) as f32,
        ((q[1] as f64 + 0.5) * f) as f32,
        ((q[2] as f64 + 0.5) * f) as f32,
    ]
}

fn rgb_to_rgbe(c: [f32; 3]) -> [u8; 4] {
    let m = c[0].max(c[1]).max(c[2]) as f64;
    if !(m > 1e-32) || !m.is_finite() {
        return [0; 4];
    }
    // m = frac × 2^e with frac in [0.5, 1)
    let e = m.log2().floor() as i32 + 1;
    let scale = 256.0 / 2f64.powi(e);
    let ch = |v: f32| ((v.max(0.0) as f64 * scale) as i64).clamp(0, 255) as u8;
    let e8 = (e + 128).clamp(0, 255) as u8;
    [ch(c[0]), ch(c[1]), ch(c[2]), e8]
}

fn srgb8(v: f64) -> u8 {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

pub(crate) fn save_png(path: &Path, img: &image::RgbImage) -> Result<(), Error> {
    let mut buf = Vec::new();
    img.write_to(&mut io::Cursor::new(&mut buf), image::ImageFormat::Png)
        .map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: io::Error::other(e.to_string()),
        })?;
    crate::fsutil::write_bytes_atomic(path, &buf).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// What a false-colour picture shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Luminance, cd/m².
    CdM2,
    /// Illuminance, lux.
    Lux,
}

impl Unit {
    pub fn label(&self) -> &'static str {
        match self {
            Unit::CdM2 => "cd/m²",
            Unit::Lux => "lux",
        }
    }
}

/// Settings of a false-colour image.
#[derive(Debug, Clone)]
pub struct FalseColor {
    pub unit: Unit,
    /// Top of the scale; None = the 99th percentile of the values, rounded up to a nice number.
    pub max: Option<f64>,
    /// Logarithmic scale over `decades` decades below `max` (0 = linear from 0).
    pub decades: u32,
    /// Number of labelled steps in the legend.
    pub steps: usize,
    /// Title drawn above the legend.
    pub title: String,
}

impl Default for FalseColor {
    fn default() -> Self {
        FalseColor {
            unit: Unit::CdM2,
            max: None,
            decades: 0,
            steps: 8,
            title: String::new(),
        }
    }
}

/// A value-to-colour scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    pub max: f64,
    pub decades: u32,
}

/// Anchors of the colour ramp (dark blue -> blue -> cyan -> green -> yellow -> red -> magenta).
const RAMP: [[f64; 3]; 7] = [
    [0.05, 0.0, 0.25],
    [0.0, 0.2, 0.9],
    [0.0, 0.75, 0.9],
    [0.1, 0.8, 0.2],
    [0.95, 0.9, 0.0],
    [0.9, 0.15, 0.0],
    [0.95, 0.3, 0.95],
];

impl Scale {
    /// Position of `v` on the scale, in [0, 1].
    pub fn position(&self, v: f64) -> f64 {
        if !v.is_finite() || v <= 0.0 {
            return 0.0;
        }
        let t = if self.decades == 0 {
            v / self.max
        } else {
            let lo = self.max / 10f64.powi(self.decades as i32);
            (v / lo).log10() / self.decades as f64
        };
        t.clamp(0.0, 1.0)
    }

    /// The value at position `t` in [0, 1].
    pub fn value_at(&self, t: f64) -> f64 {
        if self.decades == 0 {
            t * self.max
        } else {
            self.max / 10f64.powi(self.decades as i32) * 10f64.powf(t * self.decades as f64)
        }
    }

    pub fn colour(&self, v: f64) -> [u8; 3] {
        ramp(self.position(v))
    }
}

/// Colour at position `t` in [0, 1] of the ramp.
pub fn ramp(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0) * (RAMP.len() - 1) as f64;
    let k = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - k as f64;
    let c = |j: usize| ((RAMP[k][j] * (1.0 - f) + RAMP[k + 1][j] * f) * 255.0 + 0.5) as u8;
    [c(0), c(1), c(2)]
}

/// A round number ≥ v (1, 2, 2.5, 5 × 10^n).
pub fn nice_ceil(v: f64) -> f64 {
    if !(v > 0.0) || !v.is_finite() {
        return 1.0;
    }
    let p = 10f64.powf(v.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * p >= v * (1.0 - 1e-9) {
            return m * p;
        }
    }
    10.0 * p
}

impl FalseColor {
    /// The scale for these values: `max` if given, else the 99th percentile made round.
    pub fn scale_for(&self, values: &[f64]) -> Scale {
        let max = self.max.unwrap_or_else(|| {
            let mut v: Vec<f64> = values
                .iter()
                .copied()
                .filter(|x| x.is_finite() && *x > 0.0)
                .collect();
            if v.is_empty() {
                return 1.0;
            }
            v.sort_by(|a, b| a.total_cmp(b));
            nice_ceil(v[((v.len() - 1) as f64 * 0.99) as usize])
        });
        Scale {
            max,
            decades: self.decades,
        }
    }
}

pub(crate) fn font() -> Result<(), Error> {
    use std::sync::OnceLock;
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    let r = FONT.get_or_init(|| {
        let mut cands: Vec<PathBuf> = Vec::new();
        if let Some(p) = std::env::var_os("CFSRAD_FONT") {
            cands.push(PathBuf::from(p));
        }
        for p in [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/Library/Fonts/Arial.ttf",
            "C:\\Windows\\Fonts\\arial.ttf",
        ] {
            cands.push(PathBuf::from(p));
        }
        for p in &cands {
            if let Ok(bytes) = std::fs::read(p) {
                let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("cfsrad-sans", FontStyle::Normal, leaked).is_ok()
                {
                    return Ok(());
                }
            }
        }
        Err(cands
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "))
    });
    r.clone().map_err(|tried| Error::Font { tried })
}

fn label(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}").trim_end_matches(".0").to_string()
    } else if v >= 0.1 {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.1e}")
    }
}

/// Legend ticks (position, value): `steps` equal steps on a linear scale; 1, 2, 5 × 10^k
/// (and the top) on a log scale.
fn ticks(scale: &Scale, steps: usize) -> Vec<(f64, f64)> {
    if scale.decades == 0 {
        let steps = steps.max(1);
        return (0..=steps)
            .map(|k| k as f64 / steps as f64)
            .map(|t| (t, scale.value_at(t)))
            .collect();
    }
    let lo = scale.value_at(0.0);
    let mut out = Vec::new();
    let mut p = 10f64.powf(lo.log10().floor());
    while p <= scale.max * 1.0001 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * p;
            if v >= lo * 0.9999 && v <= scale.max * 1.0001 {
                out.push((scale.position(v), v));
            }
        }
        p *= 10.0;
    }
    // the top end is labelled even when it is not a round value
    if out.last().is_none_or(|&(t, _)| t < 0.97) {
        out.push((1.0, scale.max));
    } else if let Some(last) = out.last_mut() {
        *last = (1.0, scale.max);
    }
    out
}

/// `img` with a legend column on the right (colour bar, labels, unit, title); `caption`
/// (if any) goes under the image.
fn with_legend(
    img: &image::RgbImage,
    scale: &Scale,
    fc: &FalseColor,
    caption: Option<&str>,
) -> Result<image::RgbImage, Error> {
    font()?;
    let (w, h) = (img.width(), img.height());
    let legend_w = 110u32;
    let cap_h = if caption.is_some() { 24 } else { 0 };
    let total_w = w + legend_w;
    let total_h = h.max(220) + cap_h;
    let mut buf = vec![255u8; (total_w * total_h * 3) as usize];
    for y in 0..h {
        for x in 0..w {
            let p = img.get_pixel(x, y).0;
            let o = ((y * total_w + x) * 3) as usize;
            buf[o..o + 3].copy_from_slice(&p);
        }
    }
    let draw_err = |e: String| Error::Invalid(format!("drawing the legend: {e}"));
    {
        let root = BitMapBackend::with_buffer(&mut buf, (total_w, total_h)).into_drawing_area();
        let font_s = ("cfsrad-sans", 12).into_font().color(&BLACK);
        let title_s = ("cfsrad-sans", 13).into_font().color(&BLACK);
        let x0 = (w + 10) as i32;
        let bar_top = 40i32;
        let bar_bot = (h.max(220) as i32) - 14;
        let bar_w = 22i32;
        if !fc.title.is_empty() {
            root.draw(&Text::new(fc.title.clone(), (x0, 6), title_s.clone()))
                .map_err(|e| draw_err(e.to_string()))?;
        }
        let unit = if fc.decades > 0 {
            format!("{} (log)", fc.unit.label())
        } else {
            fc.unit.label().to_string()
        };
        root.draw(&Text::new(unit, (x0, 22), font_s.clone()))
            .map_err(|e| draw_err(e.to_string()))?;
        let span = (bar_bot - bar_top).max(1);
        for yy in bar_top..=bar_bot {
            let t = (bar_bot - yy) as f64 / span as f64;
            let c = ramp(t);
            root.draw(&Rectangle::new(
                [(x0, yy), (x0 + bar_w, yy + 1)],
                RGBColor(c[0], c[1], c[2]).filled(),
            ))
            .map_err(|e| draw_err(e.to_string()))?;
        }
        root.draw(&Rectangle::new(
            [(x0, bar_top), (x0 + bar_w, bar_bot + 1)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| draw_err(e.to_string()))?;
        for (t, v) in ticks(scale, fc.steps) {
            let yy = bar_bot - (t * span as f64).round() as i32;
            let txt = if t >= 1.0 - 1e-9 {
                format!("≥{}", label(v))
            } else {
                label(v)
            };
            root.draw(&PathElement::new(
                vec![(x0 + bar_w, yy), (x0 + bar_w + 4, yy)],
                BLACK,
            ))
            .map_err(|e| draw_err(e.to_string()))?;
            root.draw(&Text::new(txt, (x0 + bar_w + 7, yy - 6), font_s.clone()))
                .map_err(|e| draw_err(e.to_string()))?;
        }
        if let Some(c) = caption {
            root.draw(&Text::new(
                c.to_string(),
                (6, (h.max(220) + 5) as i32),
                font_s.clone(),
            ))
            .map_err(|e| draw_err(e.to_string()))?;
        }
        root.present().map_err(|e| draw_err(e.to_string()))?;
    }
    image::RgbImage::from_raw(total_w, total_h, buf)
        .ok_or_else(|| Error::Invalid("legend buffer size".into()))
}

/// A grid of values to draw: `values[row * nx + col]`, row 0 drawn at the top.
#[derive(Debug, Clone)]
pub struct GridMap<'a> {
    pub values: &'a [f64],
    pub nx: usize,
    pub ny: usize,
    /// Pixels per cell.
    pub cell: u32,
    /// Text under the map (e.g. which side is the window).
    pub caption: Option<String>,
    /// Print each cell's value in it.
    pub numbers: bool,
}

/// Writes a false-colour map of a grid of values (e.g. work-plane illuminance in lux) with a
/// legend. Returns the scale used.
pub fn write_grid_falsecolor(path: &Path, grid: &GridMap, fc: &FalseColor) -> Result<Scale, Error> {
    if grid.nx == 0 || grid.ny == 0 || grid.values.len() != grid.nx * grid.ny {
        return Err(Error::Invalid(format!(
            "grid of {} values is not {} x {}",
            grid.values.len(),
            grid.nx,
            grid.ny
        )));
    }
    let scale = fc.scale_for(grid.values);
    let cell = grid.cell.max(4);
    let (w, h) = (grid.nx as u32 * cell, grid.ny as u32 * cell);
    let mut img = image::RgbImage::new(w, h);
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (c, r) = ((x / cell) as usize, (y / cell) as usize);
        *p = image::Rgb(scale.colour(grid.values[r * grid.nx + c]));
    }
    if grid.numbers && cell >= 28 {
        font()?;
        let (w, h) = (img.width(), img.height());
        let mut buf = img.into_raw();
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let fs = ("cfsrad-sans", (cell as f64 * 0.3).min(13.0))
                .into_font()
                .color(&BLACK);
            for r in 0..grid.ny {
                for c in 0..grid.nx {
                    let v = grid.values[r * grid.nx + c];
                    let s = format!("{v:.0}");
                    let x = (c as u32 * cell + 2) as i32;
                    let y = (r as u32 * cell + cell / 2 - 6) as i32;
                    root.draw(&Text::new(s, (x, y), fs.clone()))
                        .map_err(|e| Error::Invalid(e.to_string()))?;
                }
            }
            root.present().map_err(|e| Error::Invalid(e.to_string()))?;
        }
        img = image::RgbImage::from_raw(w, h, buf)
            .ok_or_else(|| Error::Invalid("grid buffer size".into()))?;
    }
    let out = with_legend(&img, &scale, fc, grid.caption.as_deref())?;
    save_png(path, &out)?;
    Ok(scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgbe_roundtrip_is_within_one_mantissa_step() {
        for v in [1e-6f32, 0.01, 0.5, 1.0, 3.7, 1234.5] {
            let q = rgb_to_rgbe([v, v * 0.5, v * 0.25]);
            let back = rgbe_to_rgb(q);
            assert!((back[0] - v).abs() <= v / 128.0, "{v} -> {:?}", back);
        }
        assert_eq!(rgbe_to_rgb([0, 0, 0, 0]), [0.0; 3]);
    }

    #[test]
    fn orientation_maps_to_display() {
        let o = Orientation::parse("+Y 2 +X 3").unwrap();
        assert_eq!(o.display_size(), (3, 2));
        assert_eq!(o.display_xy(0, 0), (0, 1)); // first scanline is the bottom row
        let o = Orientation::parse("-Y 2 +X 3").unwrap();
        assert_eq!(o.display_xy(0, 2), (2, 0));
        let o = Orientation::parse("+X 3 -Y 2").unwrap();
        assert_eq!(o.display_size(), (3, 2));
        assert_eq!(o.display_xy(2, 1), (2, 1));
        assert!(Orientation::parse("-Z 2 +X 3").is_none());
    }

    #[test]
    fn scale_and_ramp() {
        let s = Scale {
            max: 1000.0,
            decades: 0,
        };
        assert_eq!(s.position(500.0), 0.5);
        assert_eq!(s.position(5000.0), 1.0);
        let l = Scale {
            max: 1000.0,
            decades: 2,
        };
        assert!((l.position(100.0) - 0.5).abs() < 1e-12);
        assert!((l.value_at(0.5) - 100.0).abs() < 1e-9);
        assert_eq!(nice_ceil(730.0), 1000.0);
        assert_eq!(nice_ceil(210.0), 250.0);
        assert_ne!(ramp(0.0), ramp(1.0));
    }
}
