//! Reading and writing Radiance RGBE pictures: the header, the eight scanline orientations,
//! flat and run-length encoded scanlines.

use std::path::Path;

use super::{Error, Picture};

impl Picture {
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
        let mut lines = HeaderLines { bytes, pos: 0, line_no: 0, source_name };
        let header = lines.header()?;
        let orient = lines.resolution()?;
        let (nscan, scanlen) = (orient.nscan, orient.scanlen);
        let mut rgbe = vec![[0u8; 4]; nscan * scanlen];
        let mut r = Reader { bytes, pos: lines.pos };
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
        let exposure = header.exposure;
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
        let view = if header.views.is_empty() {
            None
        } else {
            Some(header.views.join(" "))
        };
        Ok(Picture {
            width,
            height,
            data,
            view,
        })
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
}

fn truncate(s: &str) -> String {
    s.chars().take(60).collect()
}

/// What the header says that changes the pixels or travels with them.
struct Header {
    /// EXPOSURE times COLORCORR, per channel: stored values are the radiance times this.
    exposure: [f64; 3],
    views: Vec<String>,
}

/// The text lines before the pixels: the header and the resolution line.
struct HeaderLines<'a> {
    bytes: &'a [u8],
    pos: usize,
    line_no: usize,
    source_name: &'a str,
}

impl HeaderLines<'_> {
    fn err(&self, line: usize, what: String) -> Error {
        Error::Header {
            source_name: self.source_name.to_string(),
            line,
            what,
        }
    }

    /// The next line (without its newline), or `None` at the end of the bytes.
    fn next_line(&mut self) -> Option<String> {
        if self.pos >= self.bytes.len() {
            return None;
        }
        let end = self.bytes[self.pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|i| self.pos + i)?;
        let s = String::from_utf8_lossy(&self.bytes[self.pos..end]).into_owned();
        self.pos = end + 1;
        self.line_no += 1;
        Some(s)
    }

    /// `#?RADIANCE`, then variables up to the empty line.
    fn header(&mut self) -> Result<Header, Error> {
        let first = self
            .next_line()
            .ok_or_else(|| self.err(1, "not a Radiance picture (empty or no header)".into()))?;
        if !first.starts_with("#?") {
            return Err(self.err(
                1,
                format!(
                    "not a Radiance picture: expected `#?RADIANCE`, found {:?}",
                    truncate(&first)
                ),
            ));
        }
        let mut header = Header { exposure: [1.0f64; 3], views: Vec::new() };
        loop {
            let line = self.next_line().ok_or_else(|| {
                self.err(
                    self.line_no + 1,
                    "header does not end (no empty line before the resolution)".into(),
                )
            })?;
            let t = line.trim_end_matches('\r');
            if t.is_empty() {
                return Ok(header);
            }
            self.variable(t, &mut header)?;
        }
    }

    /// One header line: FORMAT is checked, EXPOSURE and COLORCORR multiply, VIEW is kept.
    fn variable(&self, t: &str, header: &mut Header) -> Result<(), Error> {
        let line_no = self.line_no;
        if let Some(v) = t.strip_prefix("FORMAT=") {
            let v = v.trim();
            if v == "32-bit_rle_xyze" {
                return Err(self.err(
                    line_no,
                    "XYZE pictures are not supported (expected FORMAT=32-bit_rle_rgbe)".into(),
                ));
            }
            if v != "32-bit_rle_rgbe" {
                return Err(self.err(
                    line_no,
                    format!("unknown FORMAT {v:?} (expected 32-bit_rle_rgbe)"),
                ));
            }
        } else if let Some(v) = t.strip_prefix("EXPOSURE=") {
            let e: f64 = v.trim().parse().map_err(|_| {
                self.err(line_no, format!("EXPOSURE is not a number: {:?}", v.trim()))
            })?;
            if !(e.is_finite() && e > 0.0) {
                return Err(self.err(
                    line_no,
                    format!("EXPOSURE must be positive, found {e}"),
                ));
            }
            header.exposure.iter_mut().for_each(|x| *x *= e);
        } else if let Some(v) = t.strip_prefix("COLORCORR=") {
            let c: Vec<f64> = v
                .split_whitespace()
                .filter_map(|s| s.parse().ok())
                .collect();
            // `x > 0.0` is false for NaN too, which must be refused as well.
            if c.len() != 3 || c.iter().any(|x| x.is_nan() || *x <= 0.0) {
                return Err(self.err(
                    line_no,
                    format!(
                        "COLORCORR needs three positive numbers, found {:?}",
                        v.trim()
                    ),
                ));
            }
            for (x, k) in header.exposure.iter_mut().zip(&c) {
                *x *= k;
            }
        } else if let Some(v) = t.strip_prefix("VIEW=") {
            header.views.push(v.trim().to_string());
        }
        Ok(())
    }

    /// The resolution line, e.g. `-Y 480 +X 640`, of a reasonable size.
    fn resolution(&mut self) -> Result<Orientation, Error> {
        let res = self.next_line().ok_or_else(|| {
            self.err(
                self.line_no + 1,
                "missing resolution line (e.g. `-Y 480 +X 640`)".into(),
            )
        })?;
        let line_no = self.line_no;
        let orient = Orientation::parse(res.trim()).ok_or_else(|| {
            self.err(
                line_no,
                format!(
                    "bad resolution line {:?} (expected e.g. `-Y 480 +X 640`)",
                    truncate(&res)
                ),
            )
        })?;
        let (nscan, scanlen) = (orient.nscan, orient.scanlen);
        if nscan == 0 || scanlen == 0 || nscan.checked_mul(scanlen).is_none_or(|n| n > 1 << 26) {
            return Err(self.err(
                line_no,
                format!("unreasonable resolution {nscan} x {scanlen}"),
            ));
        }
        Ok(orient)
    }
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
    // NaN and infinities are written as black.
    if !m.is_finite() || m <= 1e-32 {
        return [0; 4];
    }
    // m = frac × 2^e with frac in [0.5, 1)
    let e = m.log2().floor() as i32 + 1;
    let scale = 256.0 / 2f64.powi(e);
    let ch = |v: f32| ((v.max(0.0) as f64 * scale) as i64).clamp(0, 255) as u8;
    let e8 = (e + 128).clamp(0, 255) as u8;
    [ch(c[0]), ch(c[1]), ch(c[2]), e8]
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
}
