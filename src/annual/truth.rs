//! The check hours' truth: that hour's gendaylit sky, our mkillum on the CFS at high `s`
//! (sun sampled on its own and spread by `x=i`), then rtrace at the sensors.

use std::path::Path;

use anyhow::Context;

use super::office::Office;
use super::weather::Weather;
use super::{Settings, sky};
use crate::engine::Engine;
use crate::radiance::RenderOptions;
use crate::scene::BuildOptions;

/// The check hours: per month the sunniest hour within 2 h of noon (at most `sunny`,
/// spread evenly over the months that have one), then the `overcast` brightest hours
/// near noon without direct sun.
pub fn pick(w: &Weather, sunny: usize, overcast: usize) -> Vec<usize> {
    let near_noon = |k: usize| (w.hours[k].time - 12.0).abs() <= 2.0;
    let mut per_month: Vec<usize> = Vec::new();
    for m in 1..=12 {
        let best = (0..w.hours.len())
            .filter(|&k| w.hours[k].month == m && near_noon(k) && w.hours[k].direct_normal > 50.0)
            .max_by(|&a, &b| w.hours[a].direct_normal.total_cmp(&w.hours[b].direct_normal));
        if let Some(b) = best {
            per_month.push(b);
        }
    }
    let mut out: Vec<usize> = if per_month.len() <= sunny {
        per_month
    } else {
        (0..sunny).map(|i| per_month[i * per_month.len() / sunny]).collect()
    };
    let mut cloudy: Vec<usize> = (0..w.hours.len()).filter(|&k| near_noon(k) && w.hours[k].direct_normal == 0.0 && w.hours[k].diffuse_horizontal > 20.0).collect();
    cloudy.sort_by(|&a, &b| w.hours[b].diffuse_horizontal.total_cmp(&w.hours[a].diffuse_horizontal));
    // Different days, when there are.
    let mut days = Vec::new();
    for k in cloudy {
        let d = (w.hours[k].month, w.hours[k].day);
        if out.len() >= sunny.min(12) + overcast || days.len() >= overcast {
            break;
        }
        if !days.contains(&d) {
            days.push(d);
            out.push(k);
        }
    }
    out
}

/// Lux at the office's sensors for each check hour.
pub fn run(engine: &Engine, office: &Office, xml: &Path, w: &Weather, hours: &[usize], st: &Settings, dir: &Path) -> anyhow::Result<Vec<Vec<f64>>> {
    let mut out = Vec::new();
    for &k in hours {
        crate::interrupt::check()?;
        let h = &w.hours[k];
        let text = sky::gendaylit(engine, &w.site, h)?.unwrap_or_default();
        let scene = office.truth_scene(&text, xml, st.truth_samples);
        let d = dir.join(format!("{:02}-{:02}_{:02}", h.month, h.day, h.hour));
        let built = scene
            .build(engine, &d, &BuildOptions { mkillum: None, mkillum_options: RenderOptions { ab: Some(0), uncorrelated: Some(false), ..Default::default() } })
            .with_context(|| format!("check hour {}/{} {}h", h.month, h.day, h.hour))?;
        let ro = RenderOptions { ab: Some(st.truth_ab), ad: Some(st.truth_ad), as_: Some(st.truth_ad / 4), aa: Some(0.0), lw: Some(0.2 / st.truth_ad as f64), uncorrelated: Some(false), ..Default::default() };
        let v = built.illuminance(engine, &office.grid, &ro)?;
        out.push(v.values);
    }
    Ok(out)
}
