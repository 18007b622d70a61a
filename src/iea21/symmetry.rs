//! `#Isym`: deriving unmeasured incidences from measured ones (conventions.md §6).
//!
//! Every map acts on φ in the measurement frame, on the incidence and the data alike; θ is
//! unchanged. Measured data always win over derived data.

use super::Error;
use super::reader::{Cell, Incidence, MeasuredFile};
use crate::basis;

/// A symmetry map of φ (degrees).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Map {
    /// φ ↦ φ + δ (Isym 1).
    Rotate(f64),
    /// φ ↦ −φ: mirror y' → −y' (Isym 2, 4).
    MirrorY,
    /// φ ↦ 180° − φ: mirror x' → −x' (Isym 3, 4).
    MirrorX,
    /// φ ↦ 180° + φ: both mirrors (Isym 4).
    Both,
}

impl Map {
    pub fn apply(self, phi: f64) -> f64 {
        match self {
            Map::Rotate(d) => phi + d,
            Map::MirrorY => -phi,
            Map::MirrorX => 180.0 - phi,
            Map::Both => 180.0 + phi,
        }
    }
    /// The image of a φ interval (mirrors swap its ends).
    pub fn apply_interval(self, p0: f64, p1: f64) -> (f64, f64) {
        let (a, b) = (self.apply(p0), self.apply(p1));
        if a <= b { (a, b) } else { (b, a) }
    }
    pub fn apply_cell(self, c: &Cell) -> Cell {
        if c.is_full_circle() {
            return *c;
        }
        let (p0, p1) = self.apply_interval(c.p0, c.p1);
        Cell { p0, p1, ..*c }
    }
    pub fn describe(self) -> String {
        match self {
            Map::Rotate(d) => format!("rotation φ ↦ φ + {d}°"),
            Map::MirrorY => "mirror φ ↦ −φ".into(),
            Map::MirrorX => "mirror φ ↦ 180° − φ".into(),
            Map::Both => "φ ↦ 180° + φ".into(),
        }
    }
}

/// Where the data of one incidence come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Source {
    Measured(usize),
    Derived { from: usize, map: Map },
}

/// For each of the 145 incidences (measurement-frame Tregenza order), its source among
/// `files`; `Err` lists the incidences that neither a file nor the symmetry provides.
pub fn expand(files: &[MeasuredFile], isym: u8) -> Result<Vec<Source>, Error> {
    let tb = basis::standard(basis::EPFL_TREGENZA);
    let all = Incidence::all();
    let mut out: Vec<Option<Source>> = vec![None; all.len()];
    for (fi, f) in files.iter().enumerate() {
        out[f.incidence.tregenza_index()] = Some(Source::Measured(fi));
    }
    let measured: Vec<Option<usize>> = out
        .iter()
        .map(|s| {
            if let Some(Source::Measured(f)) = s {
                Some(*f)
            } else {
                None
            }
        })
        .collect();
    for (ti, target) in all.iter().enumerate() {
        if out[ti].is_some() {
            continue;
        }
        let band = &tb.bands()[target.band];
        let n = band.nphis;
        let src_of = |k: usize| measured[band.first + (k % n)];
        let found = match isym {
            0 => None,
            1 => rotated(target, n, &src_of),
            _ => mirrored(target, n, isym, &src_of),
        };
        out[ti] = found;
    }
    let missing: Vec<String> = all
        .iter()
        .zip(&out)
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("({}°, {}°)", i.theta1, i.phi1))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Missing {
            count: missing.len(),
            isym,
            list: missing.join(" "),
        });
    }
    Ok(out.into_iter().map(|s| s.expect("checked above")).collect())
}

/// Isym 1: the nearest measured azimuth of the band (the smallest rotation).
fn rotated(target: &Incidence, n: usize, src_of: &dyn Fn(usize) -> Option<usize>) -> Option<Source> {
    (1..=n / 2)
        .flat_map(|d| {
            [(target.k + n - d) % n, (target.k + d) % n]
                .into_iter()
                .map(move |k| (k, d))
        })
        .find_map(|(k, _)| src_of(k).map(|f| (f, k)))
        .map(|(f, k)| {
            let mut delta = 360.0 * (target.k as f64 - k as f64) / n as f64;
            if delta > 180.0 {
                delta -= 360.0;
            } else if delta <= -180.0 {
                delta += 360.0;
            }
            Source::Derived {
                from: f,
                map: Map::Rotate(delta),
            }
        })
}

/// Isym 2, 3, 4: the first of the symmetry's mirrors whose source is measured.
fn mirrored(target: &Incidence, n: usize, isym: u8, src_of: &dyn Fn(usize) -> Option<usize>) -> Option<Source> {
    let maps: &[Map] = match isym {
        2 => &[Map::MirrorY],
        3 => &[Map::MirrorX],
        _ => &[Map::MirrorY, Map::MirrorX, Map::Both],
    };
    // Each map is an involution: the source of target k under M is M(k).
    maps.iter().find_map(|&m| {
        let k = match m {
            Map::MirrorY => (n - target.k) % n,
            Map::MirrorX => (n / 2 + n - target.k) % n,
            Map::Both => (target.k + n / 2) % n,
            Map::Rotate(_) => unreachable!(),
        };
        src_of(k).map(|f| Source::Derived { from: f, map: m })
    })
}
