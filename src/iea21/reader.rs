//! One IEA 21 file (one incidence) as bytes: header values, data samples, grid inference
//! and every check that lets us trust the data (see `shared/docs/iea21-format.md`).

use super::{Error, Warning};
use crate::basis::{self, Basis};
use std::borrow::Cow;
use std::path::Path;

/// Angles closer than this (degrees) are the same angle: grid values are printed numbers.
const ANGLE_EPS: f64 = 1e-6;
/// How far (degrees) a file's incidence may be from a Tregenza patch centre.
pub const INCIDENCE_TOLERANCE: f64 = 0.5;

/// One measured cell in the measurement frame: θ2 in [t0, t1], φ2 in [p0, p1] (degrees;
/// p0 may be negative, the cap spans the full circle), BTDF `value` in sr⁻¹.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub t0: f64,
    pub t1: f64,
    pub p0: f64,
    pub p1: f64,
    pub value: f64,
}

impl Cell {
    pub fn is_full_circle(&self) -> bool {
        self.p1 - self.p0 >= 360.0 - ANGLE_EPS
    }
    /// Projected solid angle of the cell (its θ range mapped to the BSDF frame).
    pub fn proj_solid_angle(&self) -> f64 {
        let (a, b) = (180.0 - self.t1, 180.0 - self.t0);
        super::convert::band_proj(a, b) * (self.p1 - self.p0).min(360.0).to_radians()
    }
}

/// The regular grid found in a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub dtheta: f64,
    pub dphi: f64,
    /// θ2 of the bands (the cap excluded), ascending.
    pub thetas: Vec<f64>,
    /// φ2 of every band, ascending.
    pub phis: Vec<f64>,
    /// Is the θ2 = 180° line present?
    pub cap: bool,
}

/// Where a file's incidence sits in EPFL/Tregenza Full.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incidence {
    /// Band index (0 = normal incidence) and azimuth index within the band, in the
    /// measurement frame: φ1 = 360°·k/n.
    pub band: usize,
    pub k: usize,
    /// The exact centre (θ1, φ1) the file was snapped to.
    pub theta1: f64,
    pub phi1: f64,
}

impl Incidence {
    /// Index of the measurement-frame direction (θ1, φ1) in Tregenza order.
    pub fn tregenza_index(&self) -> usize {
        basis::standard(basis::EPFL_TREGENZA).bands()[self.band].first + self.k
    }
    /// The matrix column: the patch of the propagation direction, (θ1, −φ1) in the BSDF
    /// frame (conventions.md §4).
    pub fn column(&self) -> usize {
        let b = basis::standard(basis::EPFL_TREGENZA);
        let band = &b.bands()[self.band];
        band.first + (band.nphis - self.k) % band.nphis
    }
    pub fn all() -> Vec<Incidence> {
        let b = basis::standard(basis::EPFL_TREGENZA);
        let mut out = Vec::with_capacity(b.len());
        for (bi, band) in b.bands().iter().enumerate() {
            for k in 0..band.nphis {
                let (theta1, phi1) = b.centre_angles(band.first + k);
                out.push(Incidence {
                    band: bi,
                    k,
                    theta1,
                    phi1,
                });
            }
        }
        out
    }
}

/// Everything read from one file.
#[derive(Debug, Clone)]
pub struct MeasuredFile {
    /// The file name as given (used in every message).
    pub name: String,
    pub incidence: Incidence,
    /// The raw header values and their lines.
    pub theta1_raw: f64,
    pub phi1_raw: f64,
    /// Line of the `#theta_1` header.
    pub theta1_line: usize,
    pub isym: Option<(u8, usize)>,
    pub material: Option<(String, usize)>,
    pub grid: Grid,
    pub cells: Vec<Cell>,
    pub negatives: usize,
    pub warnings: Vec<Warning>,
}

impl MeasuredFile {
    /// Hemispherical transmittance of the samples: Σ f·Ω_proj(cell).
    pub fn tau(&self) -> f64 {
        self.cells
            .iter()
            .map(|c| c.value * c.proj_solid_angle())
            .sum()
    }
    /// Share of the projected hemisphere that no cell covers.
    pub fn unmeasured_share(&self) -> f64 {
        let covered: f64 = self.cells.iter().map(|c| c.proj_solid_angle()).sum();
        (1.0 - covered / std::f64::consts::PI).max(0.0)
    }
}

#[derive(Debug, Clone, Copy, Default)]
pub struct ReadOptions {
    /// Replace negative BTDF values by 0 (they are kept, with a warning, otherwise).
    pub clamp_negative: bool,
}

/// Reads and checks one file.
pub fn read_path(path: &Path, opts: &ReadOptions) -> Result<MeasuredFile, Error> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        file: name.clone(),
        source,
    })?;
    parse(&bytes, &name, opts)
}

/// A line as text: UTF-8 if it is, else Latin-1 (the instrument's degree sign is byte B0).
fn decode_line(bytes: &[u8]) -> Cow<'_, str> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(bytes.iter().map(|&b| b as char).collect()),
    }
}

struct Sample {
    phi2: f64,
    theta2: f64,
    value: f64,
    line: usize,
}

/// Parses and checks one file's bytes; `name` is used in messages.
pub fn parse(bytes: &[u8], name: &str, opts: &ReadOptions) -> Result<MeasuredFile, Error> {
    let at = |line: usize, what: String| Error::At {
        file: name.to_string(),
        line,
        what,
    };
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(Error::File {
            file: name.to_string(),
            what: "empty file (expected '#theta_1', '#phi_1' header lines and 'φ2 θ2 BTDF' data lines)".into(),
        });
    }
    let mut theta1: Option<(f64, usize)> = None;
    let mut phi1: Option<(f64, usize)> = None;
    let mut isym: Option<(u8, usize)> = None;
    let mut material: Option<(String, usize)> = None;
    let mut samples: Vec<Sample> = Vec::new();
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
                lineno,
                format!("data after END (line {end}): '{}'", clip(line)),
            ));
        }
        if let Some(h) = line.strip_prefix('#') {
            let h = h.trim();
            let lower = h.to_ascii_lowercase();
            let value_of = |key: &str| -> Option<String> {
                let rest = h[key.len()..].trim_start();
                let rest = rest
                    .strip_prefix(':')
                    .or_else(|| rest.strip_prefix('='))
                    .unwrap_or(rest);
                Some(rest.trim().to_string())
            };
            if lower.starts_with("theta_1") || lower.starts_with("phi_1") {
                let key = if lower.starts_with("theta_1") {
                    "theta_1"
                } else {
                    "phi_1"
                };
                let v = value_of(key).unwrap_or_default();
                let num = parse_angle(&v).ok_or_else(|| {
                    at(
                        lineno,
                        format!("#{key}: expected an angle in degrees, found '{}'", clip(&v)),
                    )
                })?;
                let slot = if key == "theta_1" {
                    &mut theta1
                } else {
                    &mut phi1
                };
                if let Some((old, l)) = *slot
                    && (old - num).abs() > ANGLE_EPS
                {
                    return Err(at(
                        lineno,
                        format!("#{key} given twice: {old}° at line {l}, {num}° here"),
                    ));
                }
                *slot = Some((num, lineno));
            } else if lower.starts_with("isym") {
                let v = value_of("isym").unwrap_or_default();
                let n: u8 = v.parse().ok().filter(|n| *n <= 4).ok_or_else(|| {
                    at(
                        lineno,
                        format!("#Isym: expected 0, 1, 2, 3 or 4, found '{}'", clip(&v)),
                    )
                })?;
                if let Some((old, l)) = isym
                    && old != n
                {
                    return Err(at(
                        lineno,
                        format!("#Isym given twice: {old} at line {l}, {n} here"),
                    ));
                }
                isym = Some((n, lineno));
            } else if lower.starts_with("material") {
                let v = value_of("material").unwrap_or_default();
                material = Some((v, lineno));
            }
            continue;
        }
        if line.eq_ignore_ascii_case("END") {
            end_line = Some(lineno);
            continue;
        }
        let (fields, nfields) = split_fields(line);
        if nfields != 3 {
            return Err(at(
                lineno,
                format!(
                    "expected a data line 'φ2 θ2 BTDF' (three numbers), found '{}'",
                    clip(line)
                ),
            ));
        }
        let num = |s: &str, what: &str| -> Result<f64, Error> {
            s.parse::<f64>()
                .map_err(|_| at(lineno, format!("{what}: '{s}' is not a number")))
        };
        let phi2 = num(fields[0], "φ2")?;
        let theta2 = num(fields[1], "θ2")?;
        let value = num(fields[2], "BTDF")?;
        if !phi2.is_finite() || !theta2.is_finite() {
            return Err(at(
                lineno,
                format!("angles must be finite numbers, found φ2 = {phi2}, θ2 = {theta2}"),
            ));
        }
        if value.is_nan() {
            return Err(at(
                lineno,
                format!("BTDF value is NaN at φ2 = {phi2}°, θ2 = {theta2}°"),
            ));
        }
        if !value.is_finite() {
            return Err(at(
                lineno,
                format!("BTDF value is infinite at φ2 = {phi2}°, θ2 = {theta2}°"),
            ));
        }
        if theta2 <= 90.0 {
            return Err(at(
                lineno,
                format!(
                    "θ2 = {theta2}° is not a transmitted direction (expected 90° < θ2 ≤ 180°; is this reflection data?)"
                ),
            ));
        }
        if theta2 > 180.0 + ANGLE_EPS {
            return Err(at(
                lineno,
                format!("θ2 = {theta2}° is beyond 180° (expected 90° < θ2 ≤ 180°)"),
            ));
        }
        if !(0.0..360.0).contains(&phi2) {
            return Err(at(lineno, format!("φ2 = {phi2}° is outside [0°, 360°)")));
        }
        samples.push(Sample {
            phi2,
            theta2: theta2.min(180.0),
            value,
            line: lineno,
        });
    }

    let (theta1_raw, t_line) = theta1.ok_or_else(|| Error::File {
        file: name.into(),
        what: "no '#theta_1: <degrees>' header line".into(),
    })?;
    let (phi1_raw, p_line) = phi1.ok_or_else(|| Error::File {
        file: name.into(),
        what: "no '#phi_1: <degrees>' header line".into(),
    })?;
    let incidence = snap_incidence(theta1_raw, phi1_raw)
        .map_err(|(which, what)| at(if which == 0 { t_line } else { p_line }, what))?;
    if samples.is_empty() {
        return Err(Error::File {
            file: name.into(),
            what: "no data lines 'φ2 θ2 BTDF'".into(),
        });
    }

    let (grid, cells_idx) = infer_grid(&samples, name)?;

    let mut warnings = Vec::new();
    let mut negatives = 0;
    let mut first_negative = None;
    let mut cells = Vec::with_capacity(samples.len());
    for (s, (t0, t1, p0, p1)) in samples.iter().zip(cells_idx) {
        let mut value = s.value;
        if value < 0.0 {
            negatives += 1;
            first_negative.get_or_insert((s.line, s.value));
            if opts.clamp_negative {
                value = 0.0;
            }
        }
        cells.push(Cell {
            t0,
            t1,
            p0,
            p1,
            value,
        });
    }
    if let Some((line, v)) = first_negative {
        let action = if opts.clamp_negative {
            "clamped to 0 (--clamp-negative)"
        } else {
            "kept as they are (use --clamp-negative to clamp)"
        };
        warnings.push(Warning {
            file: name.into(),
            line: Some(line),
            what: format!("{negatives} negative BTDF value(s), the first {v} here; {action}"),
        });
    }
    Ok(MeasuredFile {
        name: name.into(),
        incidence,
        theta1_raw,
        phi1_raw,
        theta1_line: t_line,
        isym,
        material,
        grid,
        cells,
        negatives,
        warnings,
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

/// Snaps (θ1, φ1) to a Tregenza centre, or says which header (0 θ, 1 φ) is wrong and why.
fn snap_incidence(theta1: f64, phi1: f64) -> Result<Incidence, (u8, String)> {
    let b: std::sync::Arc<Basis> = basis::standard(basis::EPFL_TREGENZA);
    let centres: Vec<f64> = b
        .bands()
        .iter()
        .enumerate()
        .map(|(i, _)| b.centre_angles(b.bands()[i].first).0)
        .collect();
    let (bi, dt) = centres
        .iter()
        .enumerate()
        .map(|(i, c)| (i, (theta1 - c).abs()))
        .fold((0, f64::INFINITY), |a, x| if x.1 < a.1 { x } else { a });
    if dt > INCIDENCE_TOLERANCE {
        let list: Vec<String> = centres.iter().map(|c| format!("{c}")).collect();
        return Err((
            0,
            format!(
                "incidence θ1 = {theta1}° is not a Tregenza patch centre (θ1 must be within {INCIDENCE_TOLERANCE}° of one of {}°; nearest {}°)",
                list.join(", "),
                centres[bi]
            ),
        ));
    }
    let n = b.bands()[bi].nphis;
    if n == 1 {
        return Ok(Incidence {
            band: 0,
            k: 0,
            theta1: 0.0,
            phi1: 0.0,
        });
    }
    let step = 360.0 / n as f64;
    let k = (phi1.rem_euclid(360.0) / step).round() as usize % n;
    let centre = step * k as f64;
    let d = (phi1 - centre).rem_euclid(360.0);
    let d = d.min(360.0 - d);
    if d > INCIDENCE_TOLERANCE {
        return Err((
            1,
            format!(
                "incidence (θ1 = {theta1}°, φ1 = {phi1}°) is not a Tregenza patch centre: at θ1 = {}° the azimuths are multiples of {step}° (nearest {centre}°, {d:.3}° away; tolerance {INCIDENCE_TOLERANCE}°)",
                centres[bi]
            ),
        ));
    }
    Ok(Incidence {
        band: bi,
        k,
        theta1: centres[bi],
        phi1: centre,
    })
}

fn key(x: f64) -> i64 {
    (x * 1e6).round() as i64
}

/// Infers the regular grid and gives every sample its cell (t0, t1, p0, p1).
#[allow(clippy::type_complexity)]
fn infer_grid(samples: &[Sample], name: &str) -> Result<(Grid, Vec<(f64, f64, f64, f64)>), Error> {
    let at = |line: usize, what: String| Error::At {
        file: name.to_string(),
        line,
        what,
    };
    let is_cap = |t: f64| (t - 180.0).abs() < ANGLE_EPS;

    // Duplicates first: they would confuse everything below.
    // Sorted (θ2, φ2, line) keys: duplicates are neighbours, bands are runs.
    let mut seen: Vec<(i64, i64, usize)> = Vec::with_capacity(samples.len());
    let mut cap_line: Option<usize> = None;
    for s in samples {
        if is_cap(s.theta2) {
            if let Some(l) = cap_line {
                return Err(at(
                    s.line,
                    format!(
                        "a second sample for θ2 = 180° (straight through, any φ2), the first is at line {l}"
                    ),
                ));
            }
            cap_line = Some(s.line);
            continue;
        }
        seen.push((key(s.theta2), key(s.phi2), s.line));
    }
    seen.sort_unstable();
    if let Some(w) = seen
        .windows(2)
        .filter(|w| w[0].0 == w[1].0 && w[0].1 == w[1].1)
        .min_by_key(|w| w[0].2.max(w[1].2))
    {
        let (first, second) = (w[0].2.min(w[1].2), w[0].2.max(w[1].2));
        let s = samples
            .iter()
            .find(|s| s.line == second)
            .expect("a sample of that line");
        return Err(at(
            second,
            format!(
                "duplicate sample φ2 = {}°, θ2 = {}° (also at line {first})",
                s.phi2, s.theta2
            ),
        ));
    }

    // θ2 of the bands, each with the line where it first appears.
    let mut thetas: Vec<(f64, usize)> = Vec::new();
    for s in samples.iter().filter(|s| !is_cap(s.theta2)) {
        if !thetas.iter().any(|(t, _)| (t - s.theta2).abs() < ANGLE_EPS) {
            thetas.push((s.theta2, s.line));
        }
    }
    thetas.sort_by(|a, b| a.0.total_cmp(&b.0));
    let file_err = |what: String| Error::File {
        file: name.to_string(),
        what,
    };
    if thetas.is_empty() {
        return Err(file_err(
            "only the θ2 = 180° sample: cannot infer a grid".into(),
        ));
    }
    let dtheta = if thetas.len() >= 2 {
        // The most common gap: one stray band must not redefine the step.
        let mut gaps: Vec<(i64, usize, f64)> = Vec::new();
        for w in thetas.windows(2) {
            let g = w[1].0 - w[0].0;
            match gaps.iter_mut().find(|e| e.0 == key(g)) {
                Some(e) => e.1 += 1,
                None => gaps.push((key(g), 1, g)),
            }
        }
        gaps.iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.2.total_cmp(&a.2)))
            .map(|e| e.2)
            .unwrap_or(0.0)
    } else if cap_line.is_some() {
        180.0 - thetas[0].0
    } else {
        return Err(at(
            thetas[0].1,
            "a single θ2 band and no θ2 = 180° sample: cannot infer the θ step".into(),
        ));
    };
    for w in thetas.windows(2) {
        let d = w[1].0 - w[0].0;
        if (d - dtheta).abs() > ANGLE_EPS {
            let steps = d / dtheta;
            let what = if (steps - steps.round()).abs() < 1e-6 {
                format!(
                    "non-regular grid: no samples between θ2 = {}° and θ2 = {}° (θ step {dtheta}°)",
                    w[0].0, w[1].0
                )
            } else {
                format!(
                    "non-regular grid: θ2 = {}° is off the {dtheta}° θ step (previous band θ2 = {}°)",
                    w[1].0, w[0].0
                )
            };
            return Err(at(w[1].1, what));
        }
    }
    let (lo, lo_line) = thetas[0];
    if lo - 0.5 * dtheta < 90.0 - ANGLE_EPS {
        return Err(at(
            lo_line,
            format!(
                "the cell of θ2 = {lo}° (± {}°) reaches below θ2 = 90°",
                0.5 * dtheta
            ),
        ));
    }
    let (hi, _) = thetas[thetas.len() - 1];
    if let Some(l) = cap_line {
        if (180.0 - hi - dtheta).abs() > ANGLE_EPS {
            return Err(at(
                l,
                format!(
                    "non-regular grid: the θ2 = 180° sample does not follow the last band θ2 = {hi}° by the θ step {dtheta}°"
                ),
            ));
        }
    } else if hi + 0.5 * dtheta > 180.0 + ANGLE_EPS {
        return Err(at(
            thetas[thetas.len() - 1].1,
            format!(
                "the cell of θ2 = {hi}° (± {}°) reaches beyond 180°",
                0.5 * dtheta
            ),
        ));
    }

    // φ: the fullest band sets the step (one stray value must not shrink it), the most
    // common offset the lattice; then every sample must sit on it.
    let nphi = seen
        .chunk_by(|a, b| a.0 == b.0)
        .map(|run| run.len())
        .max()
        .unwrap_or(0);
    if nphi < 2 {
        return Err(at(
            thetas[0].1,
            "a single φ2 value per band: cannot infer the φ step".into(),
        ));
    }
    let dphi = 360.0 / nphi as f64;
    let mut offsets: Vec<(usize, f64)> = Vec::new();
    for s in samples.iter().filter(|s| !is_cap(s.theta2)) {
        let r = s.phi2.rem_euclid(dphi);
        let r = if dphi - r < ANGLE_EPS { 0.0 } else { r };
        match offsets.iter_mut().find(|e| (e.1 - r).abs() < ANGLE_EPS) {
            Some(e) => e.0 += 1,
            None => offsets.push((1, r)),
        }
    }
    let phi0 = offsets
        .iter()
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)))
        .map(|e| e.1)
        .unwrap_or(0.0);
    let phis: Vec<f64> = (0..nphi).map(|k| phi0 + dphi * k as f64).collect();
    if let Some(s) = samples.iter().find(|s| {
        !is_cap(s.theta2) && {
            let q = (s.phi2 - phi0) / dphi;
            (q - q.round()).abs() * dphi > ANGLE_EPS
        }
    }) {
        return Err(at(
            s.line,
            format!(
                "non-regular grid: φ2 = {}° is off the {dphi}° φ step",
                s.phi2
            ),
        ));
    }
    // Every band must hold every φ2.
    let band_count = thetas.len();
    if samples.len() - cap_line.is_some() as usize != band_count * nphi {
        for (t, line) in &thetas {
            for p in &phis {
                let (kt, kp) = (key(*t), key(*p));
                let i = seen.partition_point(|e| (e.0, e.1) < (kt, kp - 1));
                if !seen
                    .get(i)
                    .is_some_and(|e| e.0 == kt && (e.1 - kp).abs() <= 1)
                {
                    return Err(at(
                        *line,
                        format!(
                            "non-regular grid: the band θ2 = {t}° (starting here) has no sample at φ2 = {p}° ({dphi}° × {dtheta}° grid)"
                        ),
                    ));
                }
            }
        }
    }

    let cells = samples
        .iter()
        .map(|s| {
            if is_cap(s.theta2) {
                (180.0 - 0.5 * dtheta, 180.0, 0.0, 360.0)
            } else {
                (
                    s.theta2 - 0.5 * dtheta,
                    s.theta2 + 0.5 * dtheta,
                    s.phi2 - 0.5 * dphi,
                    s.phi2 + 0.5 * dphi,
                )
            }
        })
        .collect();
    Ok((
        Grid {
            dtheta,
            dphi,
            thetas: thetas.iter().map(|t| t.0).collect(),
            phis,
            cap: cap_line.is_some(),
        },
        cells,
    ))
}
