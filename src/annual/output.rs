//! The output contract: `<method>/<grid>.csv` (the total), `<method>/<window>/<grid>.csv`
//! (each CFS window's contribution; `plain/` the plain glazing's), `sensors/<grid>.pts`,
//! `scene/` (each CFS file and its mkillum input), `variants/`, report.html and annual.json,
//! all written at the end so that a failed run leaves only `work/`.

use std::path::Path;

use anyhow::Context;
use serde_json::{Map, Value, json};

use super::checks::Checks;
use super::metrics::{self, Hourly};
use super::pipeline::{Cost, Loaded, MethodYear};
use super::stages::Ctx;
use super::weather::Weather;
use super::{METHODS, write, write_hourly};

/// Metrics of each method over all sensors and per grid.
pub fn metrics_json(ctx: &Ctx, w: &Weather, years: &[MethodYear]) -> anyhow::Result<Value> {
    let nh = w.hours.len();
    let mut out = Map::new();
    for (m, y) in METHODS.iter().zip(years) {
        let of = |a: usize, b: usize| -> anyhow::Result<Value> {
            let hourly = Hourly { sensors: b - a, hours: &w.hours, lux: &y.lux[a * nh..b * nh] };
            let direct = Hourly { sensors: b - a, hours: &w.hours, lux: &y.direct[a * nh..b * nh] };
            Ok(serde_json::to_value(metrics::metrics(&hourly, &direct))?)
        };
        let mut o = of(0, ctx.sensors.len())?;
        let mut grids = Map::new();
        for (g, r) in &ctx.grids {
            grids.insert(g.clone(), of(r.start, r.end)?);
        }
        o["grids"] = Value::Object(grids);
        out.insert(m.to_string(), o);
    }
    Ok(Value::Object(out))
}

/// annual.json's value; `extra`'s keys are added as they are.
#[allow(clippy::too_many_arguments)]
pub fn json(ctx: &Ctx, l: &Loaded, w: &Weather, years: &[MethodYear], costs: &[Cost], checks: &Checks, extra: Value) -> anyhow::Result<Value> {
    let mut methods = metrics_json(ctx, w, years)?;
    for (m, c) in METHODS.iter().zip(costs) {
        methods[*m]["wall_s"] = json!(c.wall_s);
        methods[*m]["cpu_s"] = json!(c.cpu_s);
    }
    let mut cfs = l.model.cfs_windows().zip(&l.cfs);
    let windows: Vec<Value> = l
        .model
        .windows
        .iter()
        .map(|win| {
            let mut o = json!({ "name": win.name, "cfs": win.is_cfs(), "area": win.area(), "room_normal": win.room_normal, "panes": win.polygons.len() });
            if win.is_cfs()
                && let Some((_, c)) = cfs.next()
            {
                let t = c.matrix();
                o["xml"] = json!(format!("scene/{}.xml", win.name));
                o["source"] = json!(c.xml.display().to_string());
                o["synthetic"] = json!(c.synthetic);
                o["description"] = json!(c.description);
                o["basis"] = json!([t.cols.name(), t.rows.name()]);
                o["size"] = json!([t.ninc(), t.nout()]);
            }
            o
        })
        .collect();
    let first = windows.iter().find(|x| x["cfs"] == json!(true)).cloned().unwrap_or(Value::Null);
    let grids: Vec<Value> = ctx.grids.iter().map(|(g, r)| json!({ "name": g, "sensors": r.len(), "pts": format!("sensors/{g}.pts") })).collect();
    let mut v = json!({
        "site": {
            "name": w.site.name, "latitude": w.site.latitude, "longitude_east": w.site.longitude_east,
            "timezone_hours": w.site.timezone_hours, "elevation_m": w.site.elevation_m, "rotation_deg": ctx.model.site.rotation,
        },
        "model": { "path": l.model.path.display().to_string(), "name": l.model.name, "units": l.model.units.as_str(), "warnings": l.check.warnings },
        "weather": w.source.display().to_string(),
        "hours": w.hours.len(),
        "sensors": ctx.sensors.len(),
        "grids": grids,
        "windows": windows,
        "cfs": first,
        "methods": methods,
        "check_hours": checks.json,
    });
    if let Value::Object(e) = extra {
        for (k, x) in e {
            v[k] = x;
        }
    }
    Ok(v)
}

/// Each method's year as CSV files under `dir`.
pub fn write_years(ctx: &Ctx, w: &Weather, years: &[MethodYear], dir: &Path) -> anyhow::Result<()> {
    let nh = w.hours.len();
    let wins = ctx.cfs_windows();
    for (m, y) in METHODS.iter().zip(years) {
        for (g, r) in &ctx.grids {
            let sl = |v: &[f32]| v[r.start * nh..r.end * nh].to_vec();
            write_hourly(&dir.join(m).join(format!("{g}.csv")), w, r.len(), &sl(&y.lux))?;
            write_hourly(&dir.join(m).join("plain").join(format!("{g}.csv")), w, r.len(), &sl(&y.plain))?;
            for (k, win) in wins.iter().enumerate() {
                write_hourly(&dir.join(m).join(&win.name).join(format!("{g}.csv")), w, r.len(), &sl(&y.windows[k]))?;
            }
        }
    }
    Ok(())
}

/// Every file of the contract (annual.json last).
pub fn write_all(ctx: &Ctx, l: &Loaded, w: &Weather, years: &[MethodYear], v: &Value, out: &Path) -> anyhow::Result<()> {
    write_years(ctx, w, years, out)?;
    std::fs::create_dir_all(out.join("sensors"))?;
    for (g, r) in &ctx.grids {
        let mut pts = String::new();
        for s in &ctx.sensors[r.clone()] {
            pts += &format!("{} {} {} {} {} {}\n", s[0], s[1], s[2], s[3], s[4], s[5]);
        }
        write(&out.join("sensors").join(format!("{g}.pts")), &pts)?;
    }
    let scene = out.join("scene");
    std::fs::create_dir_all(&scene)?;
    let ms = crate::scene::MkillumSettings { samples: ctx.st.truth_samples, extra: vec!["x=i".into()], ..Default::default() };
    for (win, c) in l.model.cfs_windows().zip(&l.cfs) {
        let name = format!("{}.xml", win.name);
        std::fs::copy(&c.xml, scene.join(&name)).with_context(|| format!("copying {}", c.xml.display()))?;
        write(&scene.join(format!("{}_cfs.rad", win.name)), &crate::model::build::cfs_input(win, Path::new(&format!("./{name}")), &ms))?;
    }
    let var = out.join("work").join("variants");
    if var.is_dir() {
        let to = out.join("variants");
        if to.exists() {
            std::fs::remove_dir_all(&to)?;
        }
        std::fs::rename(&var, &to)?;
    }
    super::report::write(out, v, w, ctx, years)?;
    write(&out.join("annual.json"), &serde_json::to_string_pretty(v)?)
}

/// Each method's metrics over all sensors and what it cost, one line each (stderr; a
/// plan's unit stage writes them into its log).
pub fn print_metrics(v: &Value) {
    for m in METHODS {
        let r = &v["methods"][m];
        let f = |k: &str| r[k].as_f64().unwrap_or(0.0);
        eprintln!("{m:>12}: DA {:.1} %  sDA {:.1} %  UDI {:.1} %  ASE {:.1} %  ({:.0} s)", f("DA_mean"), f("sDA"), f("UDI_mean"), f("ASE"), f("wall_s"));
    }
}
