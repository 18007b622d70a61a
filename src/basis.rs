//! Angle bases: hemisphere subdivisions into latitude bands cut in equal azimuth patches.
//!
//! Conventions (see `shared/docs/conventions.md` §3): band k spans θ in
//! `[tmin_k, tmin_{k+1})`; patch k of a band with n patches is *centred* on φ = 360°·k/n;
//! indices are 0-based, cap first, bands outward. Directions are unit vectors in the BSDF
//! frame with z ≥ 0 (z = surface normal).
//!
//! ```
//! use cfsrad::basis::{self, EPFL_5DEG, EPFL_TREGENZA, KLEMS_FULL};
//!
//! let t = basis::standard(EPFL_TREGENZA);
//! assert_eq!(t.len(), 145);
//! assert_eq!(basis::standard(EPFL_5DEG).len(), 1297);
//! // Normal incidence is the cap, patch 0; projected solid angles add up to π exactly.
//! assert_eq!(t.patch_of([0.0, 0.0, 1.0]), Some(0));
//! let sum: f64 = basis::standard(KLEMS_FULL).proj_solid_angles().iter().sum();
//! assert!((sum - std::f64::consts::PI).abs() < 1e-12);
//! ```

use std::f64::consts::PI;
use std::fmt;
use std::sync::{Arc, OnceLock};

pub const KLEMS_FULL: &str = "LBNL/Klems Full";
pub const KLEMS_HALF: &str = "LBNL/Klems Half";
pub const KLEMS_QUARTER: &str = "LBNL/Klems Quarter";
pub const EPFL_TREGENZA: &str = "EPFL/Tregenza Full";
pub const EPFL_5DEG: &str = "EPFL/5deg Full";

/// The patch set: the paper's two EPFL bases, carried as data (`patches/`).
const PATCH_SET: &[(&str, &str)] = &[
    ("patches/epfl-tregenza-full.basis", include_str!("../patches/epfl-tregenza-full.basis")),
    ("patches/epfl-5deg-full.basis", include_str!("../patches/epfl-5deg-full.basis")),
];

const KLEMS: &[(&str, &[(f64, usize)])] = &[
    (
        KLEMS_FULL,
        &[(0.0, 1), (5.0, 8), (15.0, 16), (25.0, 20), (35.0, 24), (45.0, 24), (55.0, 24), (65.0, 16), (75.0, 12), (90.0, 0)],
    ),
    (KLEMS_HALF, &[(0.0, 1), (6.5, 8), (19.5, 12), (32.5, 16), (45.5, 20), (58.5, 12), (71.5, 8), (90.0, 0)]),
    (KLEMS_QUARTER, &[(0.0, 1), (9.0, 8), (27.0, 12), (45.0, 12), (63.0, 8), (90.0, 0)]),
];

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BasisError {
    #[error("angle basis '{name}': {what}")]
    Invalid { name: String, what: String },
    #[error(
        "angle basis '{name}' is defined twice, differently:\n  known:    {known}\n  this one: {new}\n\
         (upstream Radiance would silently keep the first; rename one of them)"
    )]
    Conflict { name: String, known: String, new: String },
    #[error("{file}:{line}: {what}")]
    Parse { file: String, line: usize, what: String },
}

/// One latitude band of a basis.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Lower and upper θ in degrees.
    pub tmin: f64,
    pub tmax: f64,
    pub nphis: usize,
    /// Index of the band's first patch.
    pub first: usize,
}

/// The angular extent of one patch, in degrees. `phi0 < phi1`; `phi0` may be negative
/// (patch 0 of a band straddles φ = 0); the cap spans φ in [-180, 180).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchBounds {
    pub theta0: f64,
    pub theta1: f64,
    pub phi0: f64,
    pub phi1: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    name: String,
    bands: Vec<Band>,
    len: usize,
}

impl Basis {
    /// Builds a basis from Radiance's notation: `(tmin, nphis)` pairs ending with `(90, 0)`.
    pub fn new(name: &str, defs: &[(f64, usize)]) -> Result<Basis, BasisError> {
        let bad = |what: String| BasisError::Invalid { name: name.to_string(), what };
        if defs.len() < 2 {
            return Err(bad("needs at least a cap and the (90, 0) terminator".into()));
        }
        let (t0, n0) = defs[0];
        if t0 != 0.0 || n0 != 1 {
            return Err(bad(format!("the first band must be the cap (0, 1), not ({t0}, {n0})")));
        }
        let (tl, nl) = defs[defs.len() - 1];
        if tl != 90.0 || nl != 0 {
            return Err(bad(format!("the list must end with (90, 0), not ({tl}, {nl})")));
        }
        let mut bands = Vec::with_capacity(defs.len() - 1);
        let mut first = 0;
        for (i, w) in defs.windows(2).enumerate() {
            let ((a, n), (b, _)) = (w[0], w[1]);
            if !a.is_finite() || !b.is_finite() || b <= a {
                return Err(bad(format!("band {i}: θ must increase strictly ({a} then {b})")));
            }
            if n == 0 {
                return Err(bad(format!("band {i} (θ from {a}°) has no patches")));
            }
            if i > 0 && n == 1 {
                return Err(bad(format!("band {i} (θ from {a}°): only the cap may have one patch")));
            }
            bands.push(Band { tmin: a, tmax: b, nphis: n, first });
            first += n;
        }
        Ok(Basis { name: name.to_string(), bands, len: first })
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn bands(&self) -> &[Band] {
        &self.bands
    }
    pub fn is_klems(&self) -> bool {
        self.name.starts_with("LBNL/Klems")
    }

    /// The definition in Radiance's notation, terminator included.
    pub fn definition(&self) -> Vec<(f64, usize)> {
        let mut d: Vec<(f64, usize)> = self.bands.iter().map(|b| (b.tmin, b.nphis)).collect();
        d.push((90.0, 0));
        d
    }

    /// Same bands (names aside).
    pub fn same_definition(&self, other: &Basis) -> bool {
        self.bands == other.bands
    }

    /// The band of θ (degrees), or None for θ outside [0, 90).
    pub fn band_of_theta(&self, theta: f64) -> Option<usize> {
        if !(0.0..90.0).contains(&theta) {
            return None;
        }
        // Bases have at most a few dozen bands: a linear scan beats a binary search here.
        let mut b = 0;
        while b + 1 < self.bands.len() && self.bands[b + 1].tmin <= theta {
            b += 1;
        }
        Some(b)
    }

    /// Patch index of the direction (θ, φ) in degrees; None for θ outside [0, 90).
    pub fn patch_of_angles(&self, theta: f64, phi: f64) -> Option<usize> {
        let b = self.band_of_theta(theta)?;
        let band = &self.bands[b];
        let n = band.nphis as f64;
        let k = ((phi.rem_euclid(360.0) * n / 360.0 + 0.5).floor() as usize) % band.nphis;
        Some(band.first + k)
    }

    /// Patch index of a direction vector in the BSDF frame (need not be normalised);
    /// None when it points below the surface (z ≤ 0 after normalisation gives θ ≥ 90°).
    pub fn patch_of(&self, v: [f64; 3]) -> Option<usize> {
        let (theta, phi) = vec_to_angles(v)?;
        self.patch_of_angles(theta, phi)
    }

    /// (band index, patch within band) of a patch index. Panics if out of range.
    pub fn locate(&self, index: usize) -> (usize, usize) {
        assert!(index < self.len, "patch {index} out of range for '{}' ({} patches)", self.name, self.len);
        let b = self.bands.iter().rposition(|band| band.first <= index).unwrap_or(0);
        (b, index - self.bands[b].first)
    }

    pub fn bounds(&self, index: usize) -> PatchBounds {
        let (b, k) = self.locate(index);
        let band = &self.bands[b];
        let w = 360.0 / band.nphis as f64;
        let c = w * k as f64;
        PatchBounds { theta0: band.tmin, theta1: band.tmax, phi0: c - 0.5 * w, phi1: c + 0.5 * w }
    }

    /// Centre (θ, φ) in degrees: the cap's centre is θ = 0; a band patch's centre is the
    /// middle of its θ range and its nominal azimuth 360°·k/n.
    pub fn centre_angles(&self, index: usize) -> (f64, f64) {
        let (b, k) = self.locate(index);
        let band = &self.bands[b];
        if b == 0 {
            return (0.0, 0.0);
        }
        (0.5 * (band.tmin + band.tmax), 360.0 * k as f64 / band.nphis as f64)
    }

    pub fn centre(&self, index: usize) -> [f64; 3] {
        let (t, p) = self.centre_angles(index);
        angles_to_vec(t, p)
    }

    /// Exact projected solid angle π(cos²a − cos²b)/n.
    pub fn proj_solid_angle(&self, index: usize) -> f64 {
        let (b, _) = self.locate(index);
        band_proj_solid_angle(&self.bands[b])
    }

    /// All projected solid angles, in index order.
    pub fn proj_solid_angles(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.len);
        for band in &self.bands {
            let w = band_proj_solid_angle(band);
            out.extend(std::iter::repeat_n(w, band.nphis));
        }
        out
    }

    /// A direction in the patch, uniformly distributed in projected solid angle for
    /// (u1, u2) uniform in [0, 1)².
    pub fn sample(&self, index: usize, u1: f64, u2: f64) -> [f64; 3] {
        let pb = self.bounds(index);
        let (s0, s1) = (sin2(pb.theta0), sin2(pb.theta1));
        let s = s0 + u1 * (s1 - s0);
        let sin_t = s.sqrt();
        let cos_t = (1.0 - s).max(0.0).sqrt();
        let phi = (pb.phi0 + u2 * (pb.phi1 - pb.phi0)).to_radians();
        [sin_t * phi.cos(), sin_t * phi.sin(), cos_t]
    }

    /// Patches sharing an edge or a corner with this one.
    pub fn neighbours(&self, index: usize) -> Vec<usize> {
        let (b, k) = self.locate(index);
        let band = &self.bands[b];
        let mut out = Vec::new();
        if band.nphis > 1 {
            let n = band.nphis;
            for kk in [(k + n - 1) % n, (k + 1) % n] {
                if kk != k && !out.contains(&(band.first + kk)) {
                    out.push(band.first + kk);
                }
            }
        }
        let pb = self.bounds(index);
        for nb in [b.wrapping_sub(1), b + 1] {
            if nb >= self.bands.len() {
                continue;
            }
            let other = &self.bands[nb];
            if other.nphis == 1 {
                out.push(other.first);
                continue;
            }
            if band.nphis == 1 {
                out.extend(other.first..other.first + other.nphis);
                continue;
            }
            let w = 360.0 / other.nphis as f64;
            for kk in 0..other.nphis {
                let c = w * kk as f64;
                if arcs_touch(pb.phi0, pb.phi1, c - 0.5 * w, c + 0.5 * w) {
                    out.push(other.first + kk);
                }
            }
        }
        out
    }
}

fn band_proj_solid_angle(band: &Band) -> f64 {
    let (ca, cb) = (band.tmin.to_radians().cos(), band.tmax.to_radians().cos());
    PI * (ca * ca - cb * cb) / band.nphis as f64
}

fn sin2(deg: f64) -> f64 {
    let s = deg.to_radians().sin();
    s * s
}

/// Do the closed arcs [a0, a1] and [b0, b1] (degrees, any winding) share a point?
fn arcs_touch(a0: f64, a1: f64, b0: f64, b1: f64) -> bool {
    const EPS: f64 = 1e-9;
    (-1..=1).any(|turn| {
        let s = 360.0 * turn as f64;
        b0 + s <= a1 + EPS && a0 <= b1 + s + EPS
    })
}

/// (θ, φ) in degrees of a vector, φ in [0, 360); None for z ≤ 0 or a zero vector.
pub fn vec_to_angles(v: [f64; 3]) -> Option<(f64, f64)> {
    let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if !r.is_finite() || r <= 0.0 {
        return None;
    }
    let z = v[2] / r;
    if z <= 0.0 {
        return None;
    }
    let theta = z.min(1.0).acos().to_degrees();
    let phi = v[1].atan2(v[0]).to_degrees().rem_euclid(360.0);
    Some((theta, phi))
}

pub fn angles_to_vec(theta_deg: f64, phi_deg: f64) -> [f64; 3] {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
}

impl fmt::Display for Basis {
    /// Radiance's notation: `name: 0 1, 5 8, ..., 90 0`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.definition().iter().map(|(t, n)| format!("{t} {n}")).collect();
        write!(f, "{}: {}", self.name, parts.join(", "))
    }
}

/// Parses a `patches/*.basis` file.
pub fn parse_basis_file(file: &str, text: &str) -> Result<Basis, BasisError> {
    let mut name = None;
    let mut defs = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let err = |what: String| BasisError::Parse { file: file.to_string(), line: i + 1, what };
        if let Some(rest) = line.strip_prefix("name") {
            let rest = rest.trim_start();
            let v = rest.strip_prefix('=').ok_or_else(|| err("expected 'name = <AngleBasisName>'".into()))?;
            name = Some(v.trim().to_string());
            continue;
        }
        let mut it = line.split_whitespace();
        let (t, n) = (it.next(), it.next());
        let (Some(t), Some(n), None) = (t, n, it.next()) else {
            return Err(err(format!("expected 'tmin nphis', found '{line}'")));
        };
        let t: f64 = t.parse().map_err(|_| err(format!("'{t}' is not a number of degrees")))?;
        let n: usize = n.parse().map_err(|_| err(format!("'{n}' is not a count of patches")))?;
        defs.push((t, n));
    }
    let name = name.ok_or_else(|| BasisError::Parse { file: file.into(), line: 0, what: "no 'name = ...' line".into() })?;
    Basis::new(&name, &defs)
}

/// A set of named bases, as one Radiance process would hold them.
#[derive(Debug, Clone)]
pub struct Registry {
    bases: Vec<Arc<Basis>>,
}

impl Registry {
    /// What stock Radiance has built in: the three Klems bases.
    pub fn klems_only() -> Registry {
        let bases = KLEMS.iter().map(|(n, d)| Arc::new(Basis::new(n, d).expect("built-in basis"))).collect();
        Registry { bases }
    }

    /// Klems plus the patch set (the default everywhere in cfsrad).
    pub fn standard() -> Registry {
        let mut r = Registry::klems_only();
        for (file, text) in PATCH_SET {
            let b = parse_basis_file(file, text).expect("patches/ holds valid bases");
            r.register(b).expect("patch set does not clash with Klems");
        }
        r
    }

    /// A shared, immutable copy of [`Registry::standard`].
    pub fn global() -> &'static Registry {
        static R: OnceLock<Registry> = OnceLock::new();
        R.get_or_init(Registry::standard)
    }

    pub fn get(&self, name: &str) -> Option<Arc<Basis>> {
        self.bases.iter().find(|b| b.name == name).cloned()
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.bases.iter().map(|b| b.name.as_str())
    }

    /// Adds a basis; the same name with the same bands returns the known one, a different
    /// definition under a known name is an error showing both.
    pub fn register(&mut self, basis: Basis) -> Result<Arc<Basis>, BasisError> {
        if let Some(known) = self.get(&basis.name) {
            if known.same_definition(&basis) {
                return Ok(known);
            }
            return Err(BasisError::Conflict { name: basis.name.clone(), known: known.to_string(), new: basis.to_string() });
        }
        let b = Arc::new(basis);
        self.bases.push(b.clone());
        Ok(b)
    }
}

/// Shorthand for a basis of the standard registry. Panics on an unknown name (for
/// compile-time-known names only).
pub fn standard(name: &str) -> Arc<Basis> {
    Registry::global().get(name).unwrap_or_else(|| panic!("no standard basis named '{name}'"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        let r = Registry::standard();
        for (name, n) in [(KLEMS_FULL, 145), (KLEMS_HALF, 77), (KLEMS_QUARTER, 41), (EPFL_TREGENZA, 145), (EPFL_5DEG, 1297)] {
            let b = r.get(name).unwrap();
            assert_eq!(b.len(), n, "{name}");
            let total: f64 = b.proj_solid_angles().iter().sum();
            assert!((total - PI).abs() < 1e-12, "{name}: {total}");
        }
    }

    #[test]
    fn tregenza_incidences_are_centres() {
        let b = standard(EPFL_TREGENZA);
        let (thetas, ns) = ([0.0, 12.0, 24.0, 36.0, 48.0, 60.0, 72.0, 84.0], [1, 6, 12, 18, 24, 24, 30, 30]);
        let mut idx = 0;
        for (t, n) in thetas.iter().zip(ns) {
            for k in 0..n {
                let phi = 360.0 * k as f64 / n as f64;
                assert_eq!(b.patch_of_angles(*t, phi), Some(idx));
                let (ct, cp) = b.centre_angles(idx);
                assert!((ct - t).abs() < 1e-12 && (cp - phi).abs() < 1e-12);
                idx += 1;
            }
        }
        // conventions.md §4: propagation direction (12°, −60°) is index 6.
        assert_eq!(b.patch_of_angles(12.0, -60.0), Some(6));
    }

    #[test]
    fn patch_edges_and_outside() {
        let b = standard(KLEMS_FULL);
        assert_eq!(b.patch_of_angles(5.0, 0.0), Some(1));
        assert_eq!(b.patch_of_angles(4.999, 123.0), Some(0));
        assert_eq!(b.patch_of_angles(10.0, 22.4), Some(1));
        assert_eq!(b.patch_of_angles(10.0, 22.6), Some(2));
        assert_eq!(b.patch_of_angles(10.0, 359.0), Some(1));
        assert_eq!(b.patch_of_angles(90.0, 0.0), None);
        assert_eq!(b.patch_of([0.0, 0.0, -1.0]), None);
        assert_eq!(b.patch_of([0.0, 0.0, 0.0]), None);
        assert_eq!(b.patch_of([f64::NAN, 0.0, 1.0]), None);
    }

    #[test]
    fn conflict_shows_both() {
        let mut r = Registry::standard();
        let e = r.register(Basis::new(KLEMS_FULL, &[(0.0, 1), (10.0, 4), (90.0, 0)]).unwrap()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("5 8") && msg.contains("10 4"), "{msg}");
        assert!(r.register(Basis::new(KLEMS_QUARTER, KLEMS[2].1).unwrap()).is_ok());
    }

    #[test]
    fn invalid_definitions() {
        assert!(Basis::new("x", &[(0.0, 1), (30.0, 0), (90.0, 0)]).is_err());
        assert!(Basis::new("x", &[(0.0, 1), (30.0, 1), (90.0, 0)]).is_err());
        assert!(Basis::new("x", &[(0.0, 1), (30.0, 4), (20.0, 4), (90.0, 0)]).is_err());
        assert!(Basis::new("x", &[(0.0, 1), (30.0, 4)]).is_err());
        assert!(Basis::new("x", &[(1.0, 1), (30.0, 4), (90.0, 0)]).is_err());
    }

    #[test]
    fn neighbours_are_symmetric() {
        for name in [KLEMS_FULL, EPFL_TREGENZA, EPFL_5DEG] {
            let b = standard(name);
            for i in 0..b.len() {
                for j in b.neighbours(i) {
                    assert!(b.neighbours(j).contains(&i), "{name}: {i} ~ {j}");
                }
            }
        }
        let b = standard(KLEMS_FULL);
        assert_eq!(b.neighbours(0), (1..9).collect::<Vec<_>>());
    }
}
