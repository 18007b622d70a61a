//! The lines of one file: `#` headers (θ1, φ1, Isym, material), `φ2 θ2 BTDF` data lines
//! and `END`, each checked as it is read.

use super::ANGLE_EPS;
use crate::iea21::Error;
use std::borrow::Cow;

pub(super) struct Sample {
    pub(super) phi2: f64,
    pub(super) theta2: f64,
    pub(super) value: f64,
    pub(super) line: usize,
}

/// What the lines held, each header value with its line.
#[derive(Default)]
pub(super) struct Lines {
    pub(super) theta1: Option<(f64, usize)>,
    pub(super) phi1: Option<(f64, usize)>,
    pub(super) isym: Option<(u8, usize)>,
    pub(super) material: Option<(String, usize)>,
    pub(super) samples: Vec<Sample>,
}

/// An error at a line of the file `name`.
pub(super) fn at(name: &str, line: usize, what: String) -> Error {
    Error::At {
        file: name.to_string(),
        line,
        what,
    }
}

/// Reads every line; stops at the first bad one.
pub(super) fn read_lines(bytes: &[u8], name: &str) -> Result<Lines, Error> {
    let mut out = Lines::default();
    let mut end_line: Option<usize> = None;
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let lineno = i + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let text = decode_line(raw);
        let line = text.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(end) = end_line
            && !line.starts_with('#')
        {
            return Err(at(
                name,
                lineno,
                format!("data after END (line {end}): '{}'", clip(line)),
            ));
        }
        if let Some(h) = line.strip_prefix('#') {
            out.header(h.trim(), lineno, name)?;
        } else if line.eq_ignore_ascii_case("END") {
            end_line = Some(lineno);
        } else {
            out.samples.push(data_line(line, lineno, name)?);
        }
    }
    Ok(out)
}

/// A line as text: UTF-8 if it is, else Latin-1 (the instrument's degree sign is byte B0).
fn decode_line(bytes: &[u8]) -> Cow<'_, str> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(bytes.iter().map(|&b| b as char).collect()),
    }
}

impl Lines {
    /// A `#` line (without its `#`): the headers we know; other comments are skipped.
    fn header(&mut self, h: &str, lineno: usize, name: &str) -> Result<(), Error> {
        let lower = h.to_ascii_lowercase();
        let value_of = |key: &str| -> String {
            let rest = h[key.len()..].trim_start();
            let rest = rest
                .strip_prefix(':')
                .or_else(|| rest.strip_prefix('='))
                .unwrap_or(rest);
            rest.trim().to_string()
        };
        if lower.starts_with("theta_1") || lower.starts_with("phi_1") {
            let key = if lower.starts_with("theta_1") {
                "theta_1"
            } else {
                "phi_1"
            };
            let v = value_of(key);
            let num = parse_angle(&v).ok_or_else(|| {
                at(
                    name,
                    lineno,
                    format!("#{key}: expected an angle in degrees, found '{}'", clip(&v)),
                )
            })?;
            let slot = if key == "theta_1" {
                &mut self.theta1
            } else {
                &mut self.phi1
            };
            if let Some((old, l)) = *slot
                && (old - num).abs() > ANGLE_EPS
            {
                return Err(at(
                    name,
                    lineno,
                    format!("#{key} given twice: {old}° at line {l}, {num}° here"),
                ));
            }
            *slot = Some((num, lineno));
        } else if lower.starts_with("isym") {
            let v = value_of("isym");
            let n: u8 = v.parse().ok().filter(|n| *n <= 4).ok_or_else(|| {
                at(
                    name,
                    lineno,
                    format!("#Isym: expected 0, 1, 2, 3 or 4, found '{}'", clip(&v)),
                )
            })?;
            if let Some((old, l)) = self.isym
                && old != n
            {
                return Err(at(
                    name,
                    lineno,
                    format!("#Isym given twice: {old} at line {l}, {n} here"),
                ));
            }
            self.isym = Some((n, lineno));
        } else if lower.starts_with("material") {
            self.material = Some((value_of("material"), lineno));
        }
        Ok(())
    }
}

/// A data line `φ2 θ2 BTDF`: three finite numbers, θ2 a transmitted direction.
fn data_line(line: &str, lineno: usize, name: &str) -> Result<Sample, Error> {
    let err = |what: String| at(name, lineno, what);
    let (fields, nfields) = split_fields(line);
    if nfields != 3 {
        return Err(err(format!(
            "expected a data line 'φ2 θ2 BTDF' (three numbers), found '{}'",
            clip(line)
        )));
    }
    let num = |s: &str, what: &str| -> Result<f64, Error> {
        s.parse::<f64>()
            .map_err(|_| err(format!("{what}: '{s}' is not a number")))
    };
    let phi2 = num(fields[0], "φ2")?;
    let theta2 = num(fields[1], "θ2")?;
    let value = num(fields[2], "BTDF")?;
    if !phi2.is_finite() || !theta2.is_finite() {
        return Err(err(format!(
            "angles must be finite numbers, found φ2 = {phi2}, θ2 = {theta2}"
        )));
    }
    if value.is_nan() {
        return Err(err(format!("BTDF value is NaN at φ2 = {phi2}°, θ2 = {theta2}°")));
    }
    if !value.is_finite() {
        return Err(err(format!(
            "BTDF value is infinite at φ2 = {phi2}°, θ2 = {theta2}°"
        )));
    }
    if theta2 <= 90.0 {
        return Err(err(format!(
            "θ2 = {theta2}° is not a transmitted direction (expected 90° < θ2 ≤ 180°; is this reflection data?)"
        )));
    }
    if theta2 > 180.0 + ANGLE_EPS {
        return Err(err(format!(
            "θ2 = {theta2}° is beyond 180° (expected 90° < θ2 ≤ 180°)"
        )));
    }
    if !(0.0..360.0).contains(&phi2) {
        return Err(err(format!("φ2 = {phi2}° is outside [0°, 360°)")));
    }
    Ok(Sample {
        phi2,
        theta2: theta2.min(180.0),
        value,
        line: lineno,
    })
}

/// Up to four fields separated by blanks, tabs, commas or semicolons (ASCII: this is the
/// hot loop of the reader), and how many there were.
fn split_fields(line: &str) -> ([&str; 4], usize) {
    let b = line.as_bytes();
    let mut out = [""; 4];
    let (mut n, mut i) = (0, 0);
    while i < b.len() {
        while i < b.len() && matches!(b[i], b' ' | b'\t' | b',' | b';' | b'\x0b' | b'\x0c') {
            i += 1;
        }
        if i == b.len() {
            break;
        }
        let start = i;
        while i < b.len() && !matches!(b[i], b' ' | b'\t' | b',' | b';' | b'\x0b' | b'\x0c') {
            i += 1;
        }
        if n < 4 {
            out[n] = &line[start..i];
        }
        n += 1;
    }
    (out, n)
}

fn clip(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

/// A number of degrees, with or without a degree sign (or "deg").
fn parse_angle(v: &str) -> Option<f64> {
    let v = v.trim();
    let v = v
        .strip_suffix('°')
        .or_else(|| v.strip_suffix("deg"))
        .unwrap_or(v)
        .trim();
    v.parse::<f64>().ok().filter(|x| x.is_finite())
}
