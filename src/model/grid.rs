//! Sensor grids: a `.pts` file (`x y z dx dy dz` a line, as rtrace reads them) or points on
//! the polygons of a surface file, lifted by `height` along each polygon's normal.

use std::path::Path;

use super::{Error, Origin, radfile};
use crate::mkillum::geometry::{add, scale};

/// Reads a points file; every line `x y z dx dy dz` (blank lines and `#` comments skipped).
pub fn read_pts(file: &Path) -> Result<Vec<[f64; 6]>, Error> {
    let text = std::fs::read_to_string(file).map_err(|e| Error::at(&Origin::new(file, 0), format!("cannot read the sensor file: {e}")))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let o = Origin::new(file, k + 1);
        let v: Vec<f64> = l
            .split_whitespace()
            .map(|w| w.parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| Error::at(&o, format!("expected six numbers `x y z dx dy dz`, found '{l}'")))?;
        if v.len() != 6 {
            return Err(Error::at(&o, format!("expected six numbers `x y z dx dy dz`, found {}", v.len())));
        }
        if v[3] == 0.0 && v[4] == 0.0 && v[5] == 0.0 {
            return Err(Error::at(&o, "the sensor's direction (dx dy dz) is zero"));
        }
        out.push([v[0], v[1], v[2], v[3], v[4], v[5]]);
    }
    Ok(out)
}

/// Sensors on a grid of `spacing` over the polygons of `surface`, `height` above them along
/// each polygon's normal (a floor whose normal points up gives a work plane), facing along
/// that normal.
pub fn from_surface(surface: &Path, root: &Path, height: f64, spacing: f64, origin: &Origin) -> Result<Vec<[f64; 6]>, Error> {
    if spacing.is_nan() || spacing <= 0.0 {
        return Err(Error::at(origin, format!("grid spacing must be positive, got {spacing}")));
    }
    let prims = radfile::read(surface, root)?;
    let polys = radfile::polygons(&prims, surface)?;
    if polys.is_empty() {
        return Err(Error::at(&Origin::new(surface, 0), "no polygon to put a grid on"));
    }
    let mut out = Vec::new();
    for p in &polys {
        p.validate()?;
        let n = p.normal();
        for q in p.grid_points(spacing) {
            let s = add(q, scale(n, height));
            out.push([s[0], s[1], s[2], n[0], n[1], n[2]]);
        }
    }
    Ok(out)
}

/// `x y z dx dy dz` lines, as rtrace reads them.
pub fn pts_text(sensors: &[[f64; 6]]) -> String {
    let mut s = String::with_capacity(sensors.len() * 48);
    for p in sensors {
        s += &format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], p[3], p[4], p[5]);
    }
    s
}
