//! The legend column of false-colour pictures (colour bar, labels, unit, title) and the font
//! it is drawn with.

use std::path::PathBuf;

use plotters::prelude::*;

use super::Error;
use super::falsecolor::{FalseColor, Scale, ramp};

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
pub(super) fn with_legend(
    img: &image::RgbImage,
    scale: &Scale,
    fc: &FalseColor,
    caption: Option<&str>,
) -> Result<image::RgbImage, Error> {
    font()?;
    let (w, h) = (img.width(), img.height());
    let legend_w = 110u32;
    // A title wider than the legend column would be cut: it goes under the picture instead.
    let long_title = fc.title.chars().count() > 14;
    let caption = match caption {
        None if long_title => Some(fc.title.as_str()),
        c => c,
    };
    let total_w = w + legend_w;
    let lines = caption.map(|c| wrap(c, caption_chars(total_w))).unwrap_or_default();
    let cap_h = if lines.is_empty() { 0 } else { 8 + CAPTION_LINE * lines.len() as u32 };
    let total_h = h.max(220) + cap_h;
    let mut buf = vec![255u8; (total_w * total_h * 3) as usize];
    for y in 0..h {
        for x in 0..w {
            let p = img.get_pixel(x, y).0;
            let o = ((y * total_w + x) * 3) as usize;
            buf[o..o + 3].copy_from_slice(&p);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (total_w, total_h)).into_drawing_area();
        let show_title = !fc.title.is_empty() && (!long_title || caption != Some(fc.title.as_str()));
        draw_column(&root, scale, fc, &lines, show_title, (w, h))?;
    }
    image::RgbImage::from_raw(total_w, total_h, buf)
        .ok_or_else(|| Error::Invalid("legend buffer size".into()))
}

/// Height of one caption line (pixels; the caption's font is 12 px).
const CAPTION_LINE: u32 = 16;

/// How many caption characters fit in `width` pixels (7 px a character: the 12 px sans's
/// widest common glyphs, so a line is never cut).
fn caption_chars(width: u32) -> usize {
    (width.saturating_sub(12) / 7).max(8) as usize
}

/// `text` in lines of at most `max` characters, broken at spaces (a longer word is cut).
pub(super) fn wrap(text: &str, max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let n = line.chars().count();
        if n > 0 && n + 1 + word.chars().count() > max {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
        while line.chars().count() > max {
            let head: String = line.chars().take(max).collect();
            line = line.chars().skip(max).collect();
            lines.push(head);
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// The legend column right of a `w` × `h` picture: title, unit, colour bar, ticks; the
/// caption's lines under the picture.
fn draw_column(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    scale: &Scale,
    fc: &FalseColor,
    caption: &[String],
    show_title: bool,
    (w, h): (u32, u32),
) -> Result<(), Error> {
    let draw_err = |e: String| Error::Invalid(format!("drawing the legend: {e}"));
    let font_s = ("cfsrad-sans", 12).into_font().color(&BLACK);
    let title_s = ("cfsrad-sans", 13).into_font().color(&BLACK);
    let x0 = (w + 10) as i32;
    let bar_top = 40i32;
    let bar_bot = (h.max(220) as i32) - 14;
    let bar_w = 22i32;
    if show_title {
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
    for (i, c) in caption.iter().enumerate() {
        let y = h.max(220) + 5 + CAPTION_LINE * i as u32;
        root.draw(&Text::new(c.clone(), (6, y as i32), font_s.clone()))
            .map_err(|e| draw_err(e.to_string()))?;
    }
    root.present().map_err(|e| draw_err(e.to_string()))?;
    Ok(())
}
