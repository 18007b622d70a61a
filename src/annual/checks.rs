//! The check hours: the ray-traced truth of a few hours (the whole model, and each CFS
//! window's light alone) against each method's values, grid by grid; and the sun swept
//! through a clear day (continuity of the CFS's sun part).

use std::ops::Range;

use serde_json::{Map, Value, json};

use super::pipeline::{self, MethodYear, Shared, WindowParts};
use super::stages::Ctx;
use super::weather::Weather;
use super::{METHODS, metrics, sweep, truth};

/// The hours checked and their JSON (annual.json's `check_hours`).
pub struct Checks {
    pub hours: Vec<usize>,
    pub json: Vec<Value>,
}

/// Truth against each method on sensors `rows` (`value(m, s)`: method m at sensor s).
fn compare(truth: &[f64], value: &dyn Fn(usize, usize) -> f64, rows: Range<usize>) -> Value {
    let n = rows.len().max(1) as f64;
    let t: Vec<f64> = truth[rows.clone()].to_vec();
    let (mut rms, mut mean, mut vals) = (Map::new(), Map::new(), Map::new());
    for (m, name) in METHODS.iter().enumerate() {
        let v: Vec<f64> = rows.clone().map(|s| value(m, s)).collect();
        rms.insert(name.to_string(), json!(metrics::rmse_rel(&v, &t)));
        mean.insert(name.to_string(), json!(v.iter().sum::<f64>() / n));
        vals.insert(name.to_string(), json!(v));
    }
    json!({ "truth_mean_lux": t.iter().sum::<f64>() / n, "rmse_rel": rms, "mean_lux": mean, "truth_lux": t, "values": vals })
}

/// The truth at the check hours and each method's error, for all sensors, per grid, and
/// per CFS window (its contribution against its light alone).
/// `given`: the hours' truth traced before (a plan's truth stages, in `hours` order), else
/// traced here.
pub fn run(ctx: &Ctx, w: &Weather, years: &[MethodYear], given: Option<Vec<truth::TruthHour>>) -> anyhow::Result<Checks> {
    let hours = hours(ctx, w);
    let tr = match given {
        Some(t) if t.len() == hours.len() => t,
        Some(t) => anyhow::bail!("{} check hours' truth given, {} check hours picked from the weather", t.len(), hours.len()),
        None => traced(ctx, w, &hours)?,
    };
    let (nh, ns) = (w.hours.len(), ctx.sensors.len());
    let wins = ctx.cfs_windows();
    let mut out = Vec::new();
    for (i, &h) in hours.iter().enumerate() {
        let hr = &w.hours[h];
        let total = |m: usize, s: usize| years[m].lux[s * nh + h] as f64;
        let mut c = compare(&tr[i].total, &total, 0..ns);
        let mut grids = Map::new();
        for (g, rows) in &ctx.grids {
            grids.insert(g.clone(), compare(&tr[i].total, &total, rows.clone()));
        }
        let mut windows = Map::new();
        for (k, win) in wins.iter().enumerate() {
            let part = |m: usize, s: usize| years[m].windows[k][s * nh + h] as f64;
            let mut o = compare(&tr[i].windows[k], &part, 0..ns);
            let mut per = Map::new();
            for (g, rows) in &ctx.grids {
                per.insert(g.clone(), compare(&tr[i].windows[k], &part, rows.clone()));
            }
            o["grids"] = Value::Object(per);
            windows.insert(win.name.clone(), o);
        }
        c["month"] = json!(hr.month);
        c["day"] = json!(hr.day);
        c["hour"] = json!(hr.hour);
        c["sunny"] = json!(hr.direct_normal > 0.0);
        c["grids"] = Value::Object(grids);
        c["windows"] = Value::Object(windows);
        out.push(c);
    }
    Ok(Checks { hours, json: out })
}

/// The check hours picked from the weather (hour indices).
pub fn hours(ctx: &Ctx, w: &Weather) -> Vec<usize> {
    truth::pick(w, ctx.st.sunny_checks, ctx.st.overcast_checks)
}

/// The ray-traced truth of `hours`, through the model's CFS files (the variant's, for its window).
pub fn traced(ctx: &Ctx, w: &Weather, hours: &[usize]) -> anyhow::Result<Vec<truth::TruthHour>> {
    let bsdf = pipeline::bsdf_of(ctx.model);
    truth::run(ctx.engine, ctx.model, &bsdf, w, hours, &ctx.sensors, &ctx.st, &ctx.work.join("truth"))
}

/// The sun through the first sunny check day every 10 minutes, through the first CFS window:
/// its sun part spread by `x=i`, held in its patch, and five-phase's Klems column.
pub fn sweep(ctx: &Ctx, w: &Weather, sh: &Shared, parts: &[WindowParts], hours: &[usize]) -> anyhow::Result<Value> {
    let (Some(&k), Some(p)) = (hours.iter().find(|&&k| w.hours[k].direct_normal > 0.0), parts.first()) else {
        return Ok(Value::Null);
    };
    let site = &ctx.model.site;
    let ss: Vec<_> = sweep::suns(ctx.engine, &w.site, &w.hours[k], 10)?.into_iter().map(|s| super::sky::Sun { dir: site.to_model(s.dir), ..s }).collect();
    let f = &sh.dc[0].frame;
    Ok(json!({
        "window": sh.dc[0].name,
        "month": w.hours[k].month, "day": w.hours[k].day, "minutes": 10, "suns": ss.len(),
        "cfsrad_max_step": sweep::max_step(&p.t.vt, f, &p.t.t.cols, &ss, true),
        "patch_constant_max_step": sweep::max_step(&p.t.vt, f, &p.t.t.cols, &ss, false),
        "five-phase_max_step": sweep::max_step(&p.klems.vt, f, &p.klems.cols, &ss, false),
    }))
}
