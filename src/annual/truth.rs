//! The check hours' truth: that hour's gendaylit sky, our mkillum on the CFS at high `s`
//! (sun sampled on its own and spread by `x=i`), then rtrace at the sensors.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::weather::Weather;
use super::{Settings, sky};
use crate::engine::Engine;
use crate::model::{Model, Window};
use crate::radiance::rtrace::{Ray, Rtrace};
use crate::radiance::{RenderOptions, Run};
use crate::scene::{BuildOptions, MkillumSettings};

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

/// One check hour's truth at every sensor (lux): the whole model, and each CFS window's
/// light alone (that window's mkillum output with no sky, the other CFS openings black: the
/// light V·T carries, with the plain glazing as it is).
pub struct TruthHour {
    pub total: Vec<f64>,
    pub windows: Vec<Vec<f64>>,
}

/// The hour's sky in the model's axes: gendaylit's text (+ its glows), turned by the site's
/// rotation with xform.
pub fn sky_text(engine: &Engine, model: &Model, w: &Weather, k: usize) -> anyhow::Result<String> {
    let text = sky::gendaylit(engine, &w.site, &w.hours[k])?.unwrap_or_default();
    let text = format!("{}\n{}", text.trim_end(), super::GLOWS);
    let rot = model.site.rotation;
    if rot == 0.0 {
        return Ok(text);
    }
    let out = Run::new(engine, "xform").args(["-rz", &rot.to_string()]).output(Some(text.as_bytes())).context("xform of the sky by the site's rotation")?;
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The truth's rtrace. Source sampling finer than rtrace's default (`-ds 0.2`, no jitter),
/// which judges each fifth of a window at its centre: a CFS's sun lobe seen from a wall
/// nearby varies across the window, and there the default was +2.8 % on the direct light
/// (against `reference::direct`'s exact answer) and +12 % on the first bounce at a sensor
/// 0.6 m from the lobe's spot (tests/annual_model.rs, roof window; docs/annual.md).
fn render(st: &Settings) -> RenderOptions {
    RenderOptions { ab: Some(st.truth_ab), ad: Some(st.truth_ad), as_: Some(st.truth_ad / 4), aa: Some(0.0), lw: Some(0.2 / st.truth_ad as f64), ds: Some(0.05), dj: Some(0.9), uncorrelated: Some(false), ..Default::default() }
}

fn lux(engine: &Engine, oct: &Path, cwd: &Path, search: &[PathBuf], sensors: &[[f64; 6]], st: &Settings) -> anyhow::Result<Vec<f64>> {
    let rays: Vec<Ray> = sensors.iter().map(|s| Ray::new([s[0], s[1], s[2]], [s[3], s[4], s[5]])).collect();
    let mut rt = Rtrace::new(oct).options(render(st)).irradiance(true).cwd(cwd);
    for s in search {
        rt = rt.search(s.clone());
    }
    let v = rt.run(engine, &rays).context("rtrace at the sensors")?;
    Ok(v.iter().map(|c| crate::picture::luminance64([c[0] as f64, c[1] as f64, c[2] as f64])).collect())
}

/// The truth of each check hour through the one-moment path (`model::build::moment` +
/// `Scene::build`, as `cfsrad run`), with `bsdf_of` giving each CFS window's file.
#[allow(clippy::too_many_arguments)]
pub fn run(engine: &Engine, model: &Model, bsdf_of: &dyn Fn(&Window) -> Option<PathBuf>, w: &Weather, hours: &[usize], sensors: &[[f64; 6]], st: &Settings, dir: &Path) -> anyhow::Result<Vec<TruthHour>> {
    let ms = MkillumSettings { samples: st.truth_samples, extra: vec!["x=i".into()], ..Default::default() };
    let wins: Vec<&Window> = model.cfs_windows().collect();
    let mut out = Vec::new();
    for &k in hours {
        crate::interrupt::check()?;
        let h = &w.hours[k];
        let at = || format!("check hour {}/{} {}h", h.month, h.day, h.hour);
        let scene = crate::model::build::moment(model, &sky_text(engine, model, w, k)?, &ms, bsdf_of);
        let d = dir.join(format!("{:02}-{:02}_{:02}", h.month, h.day, h.hour));
        let built = scene
            .build(engine, &d, &BuildOptions { mkillum: None, mkillum_options: RenderOptions { ab: Some(0), uncorrelated: Some(false), ..Default::default() }, ..Default::default() })
            .with_context(at)?;
        let total = lux(engine, &built.octree, &model.root, &built.search, sensors, st).with_context(at)?;
        let mut windows = Vec::new();
        for (i, win) in wins.iter().enumerate() {
            let others: Vec<&Window> = wins.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, w)| *w).collect();
            let closed = d.join(format!("alone_{}.rad", win.name));
            super::write(&closed, &super::stages::closed_text(&others))?;
            let illum = built.dir.join(format!("{}_illum.rad", win.name));
            let lit = std::fs::read_to_string(&illum).map(|t| !t.starts_with("# mkillum wrote nothing")).unwrap_or(false);
            if !lit {
                windows.push(vec![0.0; sensors.len()]);
                continue;
            }
            let mut o = crate::radiance::oconv::Oconv::new().cwd(&model.root);
            for f in model.scene_files() {
                o = o.input(f);
            }
            for s in &built.search {
                o = o.search(s.clone());
            }
            let oct = d.join(format!("alone_{}.oct", win.name));
            o.input(&closed).input(&illum).build(engine, &oct).with_context(at)?;
            windows.push(lux(engine, &oct, &model.root, &built.search, sensors, st).with_context(at)?);
        }
        out.push(TruthHour { total, windows });
    }
    Ok(out)
}
