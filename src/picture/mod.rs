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
use std::path::PathBuf;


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


mod falsecolor;
mod hdr;
mod legend;
mod png;

pub use falsecolor::{FalseColor, GridMap, Scale, Unit, nice_ceil, ramp, write_grid_falsecolor};
pub(crate) use legend::font;
pub(crate) use png::save_png;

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

    /// The pixel at column `x`, row `y` (row 0 at the top).
    pub fn get(&self, x: usize, y: usize) -> [f32; 3] {
        self.data[y * self.width + x]
    }

    /// Luminance (cd/m²) of every pixel, or illuminance (lux) for a picture rendered with `-i`.
    pub fn luminance(&self) -> Vec<f32> {
        self.data.iter().map(|&c| luminance(c)).collect()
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
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn a_long_title_goes_under_the_picture_not_out_of_the_legend() {
        let img = image::RgbImage::new(64, 64);
        let scale = Scale { max: 10.0, decades: 0 };
        let short = FalseColor { title: "exact".into(), ..Default::default() };
        let long = FalseColor { title: "BSDF material (rtrace -ab 7 -ad 1024)".into(), ..Default::default() };
        let a = legend::with_legend(&img, &scale, &short, None).unwrap();
        let b = legend::with_legend(&img, &scale, &long, None).unwrap();
        // The caption rows are added only for the long title: two lines in a 174 px picture.
        assert_eq!(a.height(), 220);
        assert_eq!(b.height(), 220 + 8 + 2 * 16);
        // Something is drawn in each caption row.
        for rows in [220..236, 236..252] {
            assert!((0..b.width()).any(|x| rows.clone().any(|y| b.get_pixel(x, y).0 != [255, 255, 255])));
        }
    }

    #[test]
    fn captions_wrap_at_spaces_and_keep_every_word() {
        let t = "mkillum Klems Full 145×145 (rebinned), sun interpolated (x=i) -ab 7 -ad 1024";
        let lines = legend::wrap(t, 30);
        assert!(lines.iter().all(|l| l.chars().count() <= 30), "{lines:?}");
        assert_eq!(lines.join(" "), t);
        assert_eq!(legend::wrap("abcdefghij", 4), ["abcd", "efgh", "ij"]);
        assert!(legend::wrap("", 10).is_empty());
    }
}
