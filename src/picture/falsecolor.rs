//! False colour: the scale, its colour ramp, false-colour pictures and sensor-grid maps.

use std::path::Path;

use plotters::prelude::*;

use super::legend::{font, with_legend};
use super::png::save_png;
use super::{Error, Picture};

impl Picture {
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

/// What a false-colour picture shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Luminance, cd/m².
    CdM2,
    /// Illuminance, lux.
    Lux,
    /// A relative error, per cent (the picture holds it as if it were cd/m²).
    Percent,
}

impl Unit {
    pub fn label(&self) -> &'static str {
        match self {
            Unit::CdM2 => "cd/m²",
            Unit::Lux => "lux",
            Unit::Percent => "%",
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
    if !v.is_finite() || v <= 0.0 {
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
