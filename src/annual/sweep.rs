//! The sun swept through one clear day in small steps: how the CFS's sun contribution at
//! each sensor moves with it. Spread by `x=i` it changes as little as the sun moves; held
//! in one patch (patch-constant, as a Klems sun matrix does) it jumps where the sun
//! crosses a patch edge.

use anyhow::Result;

use super::dc::Mat;
use super::sky::{self, Sun};
use super::weather::{Hour, Site};
use crate::basis::Basis;
use crate::engine::Engine;

/// Suns of one day every `minutes` between 8 and 16 h standard time, clear (the hour's
/// own irradiance given).
pub fn suns(engine: &Engine, site: &Site, day: &Hour, minutes: u32) -> Result<Vec<Sun>> {
    let mut out = Vec::new();
    let mut t = 8.0;
    while t <= 16.0 + 1e-9 {
        let h = Hour { time: t, ..*day };
        if let Some(text) = sky::gendaylit(engine, site, &h)?
            && let Some(s) = sky::parse_sun(&text)
        {
            out.push(s);
        }
        t += minutes as f64 / 60.0;
    }
    Ok(out)
}

/// The largest change from one step to the next of any sensor's sun contribution, as a
/// share of that sensor's largest value over the day (sensors whose largest value is
/// below 1 % of the brightest sensor's are left out).
pub fn max_step(vt: &Mat, frame: &super::dc::Frame, cols: &Basis, suns: &[Sun], interpolate: bool) -> f64 {
    let opt: Vec<Option<Sun>> = suns.iter().copied().map(Some).collect();
    let vis = vec![1.0; suns.len()];
    let e = if interpolate { super::sun_columns(frame, cols, &opt, &vis) } else { super::sun_columns_patch(frame, cols, &opt, &vis) };
    let v = super::timestep::product(vt, &e);
    let n = suns.len();
    let peak: Vec<f32> = (0..v.rows).map(|s| (0..n).map(|k| v.at(s, k)).fold(0.0, f32::max)).collect();
    let top = peak.iter().copied().fold(0.0, f32::max);
    let mut worst = 0f64;
    for (s, &p) in peak.iter().enumerate() {
        if p <= 0.01 * top || p <= 0.0 {
            continue;
        }
        for k in 1..n {
            worst = worst.max(((v.at(s, k) - v.at(s, k - 1)).abs() / p) as f64);
        }
    }
    worst
}
