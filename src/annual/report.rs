//! `report.html` and its PNGs: the year as a day × hour map per method, the DA map on the
//! floor plan, the check hours method by method, timing.

use std::path::Path;

use anyhow::Context;
use serde_json::Value;

use super::metrics::{self, Hourly};
use super::pipeline::MethodYear;
use super::stages::Ctx;
use super::weather::Weather;
use super::METHODS;
use crate::picture::{FalseColor, GridMap, Unit, write_grid_falsecolor};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn num(v: &Value, d: usize) -> String {
    v.as_f64().map(|x| format!("{x:.d$}")).unwrap_or_else(|| "–".into())
}

/// Writes the PNGs and report.html into `out`.
pub fn write(out: &Path, v: &Value, w: &Weather, ctx: &Ctx, years: &[MethodYear]) -> anyhow::Result<()> {
    let fig = out.join("figures");
    std::fs::create_dir_all(&fig)?;
    let ns = ctx.sensors.len();
    let nh = w.hours.len();
    // Day columns in the order of the file.
    let mut h = String::from("<!doctype html><meta charset=\"utf-8\"><title>cfsrad annual</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 6px;text-align:right}.warn{background:#fee;padding:6px}</style>\n");
    h += "<h1>A year of daylight through the CFS</h1>\n";
    let site = &v["site"];
    h += &format!(
        "<p>Model <code>{}</code>. Weather: <code>{}</code> — site {} (latitude {}°, longitude {}° east, UTC{:+}), {} hours, {} sensors.</p>\n",
        esc(v["model"]["path"].as_str().unwrap_or("")),
        esc(v["weather"].as_str().unwrap_or("")),
        esc(site["name"].as_str().unwrap_or("")),
        num(&site["latitude"], 2),
        num(&site["longitude_east"], 2),
        site["timezone_hours"].as_f64().unwrap_or(0.0),
        nh,
        ns
    );
    if v["cfs"]["synthetic"].as_bool() == Some(true) {
        h += &format!("<p class=\"warn\"><b>Synthetic sample.</b> {}</p>\n", esc(v["cfs"]["description"].as_str().unwrap_or("")));
    } else {
        h += &format!("<p>CFS: {}</p>\n", esc(v["cfs"]["description"].as_str().unwrap_or("")));
    }
    h += &model_tables(v);
    let checks = v["check_hours"].as_array().cloned().unwrap_or_default();
    h += &metrics_section(v, &checks);
    h += &year_maps(&fig, w, ns, years)?;
    h += &da_maps(&fig, w, ctx, years)?;
    h += &check_section(&fig, &checks)?;
    h += "<p>Method, assumptions and measured figures: docs/annual.md.</p>\n";
    crate::fsutil::write_bytes_atomic(&out.join("report.html"), h.as_bytes()).with_context(|| format!("writing {}", out.join("report.html").display()))?;
    Ok(())
}


/// The metrics and timing table, the time step's speed and the sun sweep.
fn metrics_section(v: &Value, checks: &[Value]) -> String {
    let mut h = String::new();
    h += "<h2>Metrics and timing</h2>\n<table><tr><th>method</th><th>DA mean %</th><th>sDA %</th><th>UDI mean %</th><th>ASE %</th><th>check-hour RMS (sunny)</th><th>(overcast)</th><th>wall s</th><th>CPU s</th></tr>\n";
    let rms = |m: &str, sunny: bool| -> String {
        let e: Vec<f64> = checks.iter().filter(|c| c["sunny"].as_bool() == Some(sunny)).filter_map(|c| c["rmse_rel"][m].as_f64()).collect();
        if e.is_empty() { "–".into() } else { format!("{:.1} %", 100.0 * (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()) }
    };
    for m in METHODS {
        let r = &v["methods"][m];
        h += &format!(
            "<tr><td>{m}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            num(&r["DA_mean"], 1),
            num(&r["sDA"], 1),
            num(&r["UDI_mean"], 1),
            num(&r["ASE"], 1),
            rms(m, true),
            rms(m, false),
            num(&r["wall_s"], 1),
            num(&r["cpu_s"], 1)
        );
    }
    h += "</table>\n<p>Wall and CPU time of each method include the shared steps (skies, suns, the plain glazing's coefficients); CPU time counts the upstream programs run.</p>\n";
    if let Some(s) = v["speed"].as_object() {
        h += &format!(
            "<p>Time step ({} sensors × {} inner × {} hours): ours {:.3} s (grey), {:.3} s (three channels); dctimestep on the same matrices {:.3} s.</p>\n",
            s["sensors"], s["inner"], s["hours"],
            s["ours_grey_s"].as_f64().unwrap_or(0.0),
            s["ours_rgb_s"].as_f64().unwrap_or(0.0),
            s["dctimestep_s"].as_f64().unwrap_or(0.0)
        );
    }
    if let Some(sw) = v["sun_sweep"].as_object() {
        h += &format!(
            "<p>The sun swept through {}/{} every {} minutes ({} positions): the largest step of any sensor's CFS sun contribution, as a share of its daily peak: cfsrad (<code>x=i</code>) {:.1} %, the same matrix patch-constant {:.1} %, five-phase (Klems, patch-constant) {:.1} %.</p>\n",
            sw["month"], sw["day"], sw["minutes"], sw["suns"],
            100.0 * sw["cfsrad_max_step"].as_f64().unwrap_or(f64::NAN),
            100.0 * sw["patch_constant_max_step"].as_f64().unwrap_or(f64::NAN),
            100.0 * sw["five-phase_max_step"].as_f64().unwrap_or(f64::NAN)
        );
    }
    h
}

/// The year as a day × hour map of the mean lux, per method.
fn year_maps(fig: &Path, w: &Weather, ns: usize, years: &[MethodYear]) -> anyhow::Result<String> {
    let nh = w.hours.len();
    // Day columns in the order of the file.
    let mut days: Vec<(u32, u32)> = Vec::new();
    for h in &w.hours {
        if days.last() != Some(&(h.month, h.day)) {
            days.push((h.month, h.day));
        }
    }
    let mut h = String::new();
    h += "<h2>The year, mean work-plane illuminance (day × hour)</h2>\n";
    for (m, y) in METHODS.iter().zip(years) {
        let mut vals = vec![0.0; days.len() * 24];
        for (k, hr) in w.hours.iter().enumerate() {
            let d = days.iter().position(|x| *x == (hr.month, hr.day)).unwrap_or(0);
            let row = (hr.hour.clamp(1, 24) - 1) as usize;
            let mean = (0..ns).map(|s| y.lux[s * nh + k] as f64).sum::<f64>() / ns as f64;
            vals[row * days.len() + d] = mean;
        }
        let name = format!("year_{m}.png");
        let fc = FalseColor { unit: Unit::Lux, max: Some(3000.0), decades: 0, steps: 6, title: format!("{m}: lux") };
        let gm = GridMap { values: &vals, nx: days.len(), ny: 24, cell: if days.len() > 100 { 4 } else { 12 }, caption: Some("days left to right, hours 1–24 top to bottom".into()), numbers: false };
        write_grid_falsecolor(&fig.join(&name), &gm, &fc).with_context(|| format!("drawing {name}"))?;
        h += &format!("<h3>{m}</h3><img src=\"figures/{name}\">\n");
    }
    Ok(h)
}

/// The DA map of each grid (sensors on a square lattice), per method.
fn da_maps(fig: &Path, w: &Weather, ctx: &Ctx, years: &[MethodYear]) -> anyhow::Result<String> {
    let nh = w.hours.len();
    let mut h = String::new();
    h += "<h2>Daylight autonomy (300 lx, 8–18 h), grid by grid</h2>\n";
    for (g, rows) in &ctx.grids {
        let Some((nx, ny, at)) = lattice(&ctx.sensors[rows.clone()]) else {
            h += &format!("<p>Grid {}: its sensors do not lie on a square lattice; DA per sensor is in annual.json's methods.</p>\n", esc(g));
            continue;
        };
        h += &format!("<h3>{}</h3>\n", esc(g));
        for (m, y) in METHODS.iter().zip(years) {
            let da = metrics::da(&Hourly { sensors: rows.len(), hours: &w.hours, lux: &y.lux[rows.start * nh..rows.end * nh] });
            let mut vals = vec![0.0; nx * ny];
            for (s, &c) in at.iter().enumerate() {
                vals[c] = da[s];
            }
            let name = format!("da_{g}_{m}.png");
            let fc = FalseColor { unit: Unit::Lux, max: Some(100.0), decades: 0, steps: 5, title: format!("{m}: DA %") };
            let gm = GridMap { values: &vals, nx, ny, cell: 40, caption: Some("plan view, +y at the top".into()), numbers: true };
            write_grid_falsecolor(&fig.join(&name), &gm, &fc).with_context(|| format!("drawing {name}"))?;
            h += &format!("<img src=\"figures/{name}\" alt=\"{m}\"> ");
        }
    }
    Ok(h)
}

/// The check hours' table and chart, and each CFS window's own checks.
fn check_section(fig: &Path, checks: &[Value]) -> anyhow::Result<String> {
    let mut h = String::new();
    h += "\n<h2>Check hours</h2>\n<p>Truth: our mkillum on that hour's gendaylit sky, then rtrace (settings in annual.json). Mean work-plane lux and relative RMS error per method.</p>\n<table><tr><th>date</th><th>hour</th><th>sun</th><th>truth lux</th>";
    for m in METHODS {
        h += &format!("<th>{m} lux</th><th>{m} RMS</th>");
    }
    h += "</tr>\n";
    for c in checks {
        h += &format!("<tr><td>{}/{}</td><td>{}</td><td>{}</td><td>{}</td>", c["month"], c["day"], c["hour"], if c["sunny"].as_bool() == Some(true) { "yes" } else { "no" }, num(&c["truth_mean_lux"], 0));
        for m in METHODS {
            h += &format!("<td>{}</td><td>{:.1} %</td>", num(&c["mean_lux"][m], 0), 100.0 * c["rmse_rel"][m].as_f64().unwrap_or(f64::NAN));
        }
        h += "</tr>\n";
    }
    h += "</table>\n";
    if !checks.is_empty() {
        check_chart(&fig.join("check_hours.png"), checks)?;
        h += "<img src=\"figures/check_hours.png\">\n";
    }
    h += &window_checks(checks);
    Ok(h)
}

/// Each method's sensor values divided by the truth's, the check hours one after another.
fn check_chart(path: &Path, checks: &[Value]) -> anyhow::Result<()> {
    use plotters::prelude::*;
    crate::picture::font()?;
    let (w, hgt) = (1000u32, 420u32);
    let mut buf = vec![255u8; (w * hgt * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, hgt)).into_drawing_area();
        let er = |x: String| anyhow::anyhow!("drawing the check-hour chart: {x}");
        root.fill(&WHITE).map_err(|x| er(x.to_string()))?;
        let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); METHODS.len()];
        let mut x = 0.0;
        let mut ticks = Vec::new();
        let (mut lo, mut hi) = (0.8f64, 1.2f64);
        for c in checks {
            let truth: Vec<f64> = c["truth_lux"].as_array().map(|a| a.iter().filter_map(|v| v.as_f64()).collect()).unwrap_or_default();
            ticks.push((x, format!("{}/{} {}h", c["month"], c["day"], c["hour"])));
            for (k, t) in truth.iter().enumerate() {
                for (mi, m) in METHODS.iter().enumerate() {
                    if let Some(v) = c["values"][m].as_array().and_then(|a| a.get(k)).and_then(|v| v.as_f64())
                        && *t > 0.0
                    {
                        let r = v / t;
                        lo = lo.min(r);
                        hi = hi.max(r);
                        series[mi].push((x, r));
                    }
                }
                x += 1.0;
            }
            x += 3.0;
        }
        let mut chart = ChartBuilder::on(&root)
            .caption("check hours: method ÷ truth, sensor by sensor", ("cfsrad-sans", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(-1.0..x.max(1.0), (lo * 0.95)..(hi * 1.05))
            .map_err(|x| er(x.to_string()))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_desc("ratio")
            .label_style(("cfsrad-sans", 12))
            .draw()
            .map_err(|x| er(x.to_string()))?;
        for (t, label) in &ticks {
            chart.draw_series(std::iter::once(Text::new(label.clone(), (*t, lo * 0.96), ("cfsrad-sans", 12)))).map_err(|x| er(x.to_string()))?;
        }
        chart.draw_series(LineSeries::new(vec![(-1.0, 1.0), (x, 1.0)], BLACK.stroke_width(1))).map_err(|x| er(x.to_string()))?;
        let colours = [RGBColor(200, 30, 30), RGBColor(30, 90, 200), RGBColor(30, 160, 60)];
        for (mi, m) in METHODS.iter().enumerate() {
            let c = colours[mi];
            chart
                .draw_series(series[mi].iter().map(|p| Circle::new(*p, 3, c.filled())))
                .map_err(|x| er(x.to_string()))?
                .label(*m)
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("cfsrad-sans", 13))
            .draw()
            .map_err(|x| er(x.to_string()))?;
        root.present().map_err(|x| er(x.to_string()))?;
    }
    let img = image::RgbImage::from_raw(w, hgt, buf).ok_or_else(|| anyhow::anyhow!("chart buffer size"))?;
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    crate::fsutil::write_bytes_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))
}

/// The windows and grids of the model.
fn model_tables(v: &Value) -> String {
    let mut h = String::from("<h2>Model</h2>\n<table><tr><th>window</th><th>kind</th><th>panes</th><th>area</th><th>room normal</th><th>CFS</th></tr>\n");
    for win in v["windows"].as_array().into_iter().flatten() {
        let n = win["room_normal"].as_array().map(|a| a.iter().map(|x| format!("{:.2}", x.as_f64().unwrap_or(0.0))).collect::<Vec<_>>().join(", ")).unwrap_or_default();
        let cfs = if win["cfs"] == Value::Bool(true) { format!("{} ({})", esc(win["source"].as_str().unwrap_or("")), esc(&win["basis"].to_string())) } else { "plain glazing".into() };
        h += &format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{n}</td><td style=\"text-align:left\">{cfs}</td></tr>\n",
            esc(win["name"].as_str().unwrap_or("")),
            if win["cfs"] == Value::Bool(true) { "CFS" } else { "plain" },
            win["panes"],
            num(&win["area"], 2)
        );
    }
    h += "</table>\n<table><tr><th>grid</th><th>sensors</th><th>file</th></tr>\n";
    for g in v["grids"].as_array().into_iter().flatten() {
        h += &format!("<tr><td>{}</td><td>{}</td><td>{}</td></tr>\n", esc(g["name"].as_str().unwrap_or("")), g["sensors"], esc(g["pts"].as_str().unwrap_or("")));
    }
    h + "</table>\n"
}

/// Each CFS window's contribution against its light alone, and each grid's total, at the check hours.
fn window_checks(checks: &[Value]) -> String {
    let mut h = String::from("<h2>Check hours by grid and by window</h2>\n<p>A window's truth: its mkillum output alone (no sky, the other CFS openings black), against the method's contribution of that window.</p>\n<table><tr><th>date</th><th>part</th><th>truth lux</th>");
    for m in METHODS {
        h += &format!("<th>{m} RMS</th>");
    }
    h += "</tr>\n";
    for c in checks {
        let rows = [("grids", "grid"), ("windows", "window")];
        for (key, what) in rows {
            for (name, x) in c[key].as_object().into_iter().flatten() {
                h += &format!("<tr><td>{}/{} {}h</td><td>{what} {}</td><td>{}</td>", c["month"], c["day"], c["hour"], esc(name), num(&x["truth_mean_lux"], 0));
                for m in METHODS {
                    h += &format!("<td>{:.1} %</td>", 100.0 * x["rmse_rel"][m].as_f64().unwrap_or(f64::NAN));
                }
                h += "</tr>\n";
            }
        }
    }
    h + "</table>\n"
}

/// Sensors on a square lattice of the plan (x, y): its size and each sensor's cell (rows
/// from +y at the top).
fn lattice(s: &[[f64; 6]]) -> Option<(usize, usize, Vec<usize>)> {
    let uniq = |k: usize| {
        let mut v: Vec<f64> = s.iter().map(|p| p[k]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        v
    };
    let (xs, ys) = (uniq(0), uniq(1));
    let (nx, ny) = (xs.len(), ys.len());
    if s.is_empty() || nx * ny > 4 * s.len() || nx * ny > 40_000 {
        return None;
    }
    let find = |v: &[f64], x: f64| v.iter().position(|a| (a - x).abs() < 1e-6);
    let mut at = Vec::with_capacity(s.len());
    for p in s {
        let (i, j) = (find(&xs, p[0])?, find(&ys, p[1])?);
        at.push((ny - 1 - j) * nx + i);
    }
    Some((nx, ny, at))
}
