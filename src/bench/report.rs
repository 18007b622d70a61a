//! The bench's outputs: results.json (one row per method and setting), study.json
//! (everything), pareto.svg / pareto.png per scene, report.html.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Row, SceneResult, Study};

const COLOURS: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Writes every output; returns the file names (relative to `out`).
pub fn write_all(s: &Study, out: &Path) -> anyhow::Result<Vec<String>> {
    let mut files = Vec::new();
    let rows: Vec<&Row> = s.rows();
    // The pictures' rows (picture_rmse_rel, picture_mean_rel_err, reference "exact") after the sensors'.
    let mut all: Vec<serde_json::Value> = rows.iter().map(serde_json::to_value).collect::<Result<_, _>>()?;
    for p in &s.pictures {
        for r in &p.rows {
            all.push(serde_json::to_value(r)?);
        }
    }
    let rj = serde_json::to_vec_pretty(&all)?;
    crate::fsutil::write_bytes_atomic(&out.join("results.json"), &rj).context("writing results.json")?;
    files.push("results.json".to_string());
    for sc in &s.scenes {
        let stem = if sc.key == "office" { "pareto".to_string() } else { format!("pareto_{}", sc.key) };
        chart_svg(sc, &out.join(format!("{stem}.svg")))?;
        chart_png(sc, &out.join(format!("{stem}.png")))?;
        files.push(format!("{stem}.svg"));
        files.push(format!("{stem}.png"));
    }
    if !s.sweep.is_empty() {
        sweep_png(s, &out.join("sweep.png"))?;
        files.push("sweep.png".into());
    }
    files.push("study.json".into());
    files.push("report.html".into());
    let mut with_files = s.clone();
    with_files.files = files.clone();
    let sj = serde_json::to_vec_pretty(&with_files)?;
    crate::fsutil::write_bytes_atomic(&out.join("study.json"), &sj).context("writing study.json")?;
    crate::fsutil::write_bytes_atomic(&out.join("report.html"), html(&with_files).as_bytes()).context("writing report.html")?;
    Ok(files)
}

fn series(sc: &SceneResult) -> Vec<(String, Vec<&Row>)> {
    let mut out: Vec<(String, Vec<&Row>)> = Vec::new();
    for r in &sc.rows {
        match out.iter_mut().find(|x| x.0 == r.method) {
            Some(x) => x.1.push(r),
            None => out.push((r.method.clone(), vec![r])),
        }
    }
    for s in &mut out {
        s.1.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
    }
    out
}

const W: u32 = 900;
const H: u32 = 600;

/// The chart's axes (time, error in %): every finite row, the 2 % and 5 % targets and the
/// reference's noise, with a margin.
fn chart_range(sc: &SceneResult) -> anyhow::Result<(f64, f64, f64, f64)> {
    let ok: Vec<&Row> = sc.rows.iter().filter(|r| r.wall_s > 0.0 && r.rmse_rel > 0.0 && r.rmse_rel.is_finite()).collect();
    if ok.is_empty() {
        return Err(anyhow!("no finite results to chart for {}", sc.key));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for r in &ok {
        x0 = x0.min(r.wall_s);
        x1 = x1.max(r.wall_s);
        y0 = y0.min(100.0 * r.rmse_rel);
        y1 = y1.max(100.0 * r.rmse_rel);
    }
    y0 = y0.min(100.0 * sc.reference.noise_of_mean).min(1.5);
    y1 = y1.max(6.0);
    Ok((x0 / 1.6, x1 * 1.6, y0 / 1.4, y1 * 1.4))
}

fn draw_chart<DB: DrawingBackend<ErrorType: 'static>>(sc: &SceneResult, root: DrawingArea<DB, Shift>) -> anyhow::Result<()> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the chart: {x:?}");
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1, y0, y1) = chart_range(sc)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: error against time", sc.key), ("cfsrad-sans", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("wall time per run, scene preparation + work-plane grid (s, log)")
        .y_desc(if sc.reference.kind == "exact" { "RMS relative error at the sensors against the exact answer (%, log)" } else { "RMS relative error of work-plane illuminance (%, log)" })
        .label_style(("cfsrad-sans", 13))
        .axis_desc_style(("cfsrad-sans", 14))
        .draw()
        .map_err(e)?;
    // the targets and the reference's own noise
    for (v, c, name) in [(5.0, RGBColor(200, 60, 60), "5 %"), (2.0, RGBColor(60, 60, 200), "2 %")] {
        chart
            .draw_series(LineSeries::new(vec![(x0, v), (x1, v)], c.mix(0.5).stroke_width(1)))
            .map_err(e)?
            .label(format!("target {name}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.mix(0.5)));
    }
    let n = 100.0 * sc.reference.noise_of_mean;
    if n > 0.0 {
        chart
            .draw_series(LineSeries::new(vec![(x0, n), (x1, n)], RGBColor(150, 150, 150).stroke_width(2)))
            .map_err(e)?
            .label(format!("reference noise {n:.2} %"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(150, 150, 150).stroke_width(2)));
    }
    for (k, (m, rs)) in series(sc).iter().enumerate() {
        let pts: Vec<(f64, f64)> = rs.iter().filter(|r| r.wall_s > 0.0 && r.rmse_rel > 0.0).map(|r| (r.wall_s, 100.0 * r.rmse_rel)).collect();
        if m == "auto" {
            let red = RGBColor(220, 0, 0);
            chart
                .draw_series(pts.iter().map(|p| TriangleMarker::new(*p, 11, red.filled())))
                .map_err(e)?
                .label("auto")
                .legend(move |(x, y)| TriangleMarker::new((x + 9, y), 6, red.filled()));
            for (r, p) in rs.iter().zip(&pts) {
                let t = format!("auto {:.0} %", 100.0 * r.auto_target.unwrap_or(0.0));
                chart.draw_series(std::iter::once(Text::new(t, (p.0 * 1.08, p.1 * 1.04), ("cfsrad-sans", 13).into_font().color(&red)))).map_err(e)?;
            }
            continue;
        }
        let c = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
            .map_err(e)?
            .label(m.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled()))).map_err(e)?;
    }
    // the Pareto front: a black line through its points, each ringed
    let mut front: Vec<(f64, f64)> = sc.rows.iter().filter(|r| r.pareto).map(|r| (r.wall_s, 100.0 * r.rmse_rel)).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(1)))
        .map_err(e)?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
    chart.draw_series(front.iter().map(|p| Circle::new(*p, 8, BLACK.stroke_width(1)))).map_err(e)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("cfsrad-sans", 12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

fn chart_svg(sc: &SceneResult, path: &Path) -> anyhow::Result<()> {
    crate::picture::font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (W, H)).into_drawing_area();
        draw_chart(sc, root)?;
    }
    crate::fsutil::write_bytes_atomic(path, s.as_bytes()).with_context(|| format!("writing {}", path.display()))
}

fn chart_png(sc: &SceneResult, path: &Path) -> anyhow::Result<()> {
    crate::picture::font()?;
    let mut buf = vec![255u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        draw_chart(sc, root)?;
    }
    let img = image::RgbImage::from_raw(W, H, buf).ok_or_else(|| anyhow!("chart buffer size"))?;
    crate::picture::save_png(path, &img)?;
    Ok(())
}

fn sweep_png(s: &Study, path: &Path) -> anyhow::Result<()> {
    crate::picture::font()?;
    let (w, h) = (800u32, 420u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let e = |x: DrawingAreaErrorKind<_>| anyhow!("drawing the sweep: {x:?}");
        root.fill(&WHITE).map_err(e)?;
        let xs: Vec<f64> = s.sweep.iter().flat_map(|x| x.azimuths_deg.iter().copied()).collect();
        let ys: Vec<f64> = s.sweep.iter().flat_map(|x| x.mean_lux.iter().copied()).collect();
        let (x0, x1) = (xs.iter().copied().fold(f64::INFINITY, f64::min), xs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let (y0, y1) = (ys.iter().copied().fold(f64::INFINITY, f64::min), ys.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let pad = (y1 - y0).max(1.0) * 0.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("sun sweep at {}° altitude: mean work-plane illuminance from the CFS", s.sweep_altitude_deg), ("cfsrad-sans", 17))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(x0 - 0.25..x1 + 0.25, y0 - pad..y1 + pad)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("sun azimuth (° west of south), steps of 0.5°")
            .y_desc("mean work-plane lux from the CFS (-ab 0)")
            .label_style(("cfsrad-sans", 12))
            .draw()
            .map_err(e)?;
        for (k, sw) in s.sweep.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            let pts: Vec<(f64, f64)> = sw.azimuths_deg.iter().copied().zip(sw.mean_lux.iter().copied()).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(e)?
                .label(sw.method.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled()))).map_err(e)?;
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("cfsrad-sans", 12)).draw().map_err(e)?;
        root.present().map_err(e)?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| anyhow!("sweep buffer size"))?;
    crate::picture::save_png(path, &img)?;
    Ok(())
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn pct(v: f64) -> String {
    if v.is_finite() { format!("{:.2} %", 100.0 * v) } else { "–".into() }
}

fn repro(s: &Study, part: &str) -> String {
    let q = if s.config.name == "full" { "" } else { " --quick" };
    format!("<p class=\"cmd\">Reproduce: <code>cfsrad bench{q} --only {part} --out DIR</code></p>\n")
}

/// report.html.
pub fn html(s: &Study) -> String {
    let mut h = String::new();
    h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>cfsrad bench</title>\n<style>\n";
    h += "body{font-family:DejaVu Sans,Arial,sans-serif;margin:1.5em;max-width:1300px;color:#222}table{border-collapse:collapse;margin:0.5em 0}\n";
    h += "td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}tr.front td{background:#eef7ee}tr.auto td{background:#fde8e8}\n";
    h += ".warn{background:#fff3cd;padding:0.6em;border:1px solid #e0c060}.cmd{font-size:90%;color:#333}img{max-width:100%}\n</style></head><body>\n";
    h += "<h1>cfsrad bench: speed against accuracy</h1>\n";
    let _ = writeln!(
        h,
        "<p>Command: <code>{}</code>; settings <b>{}</b>; engine {}; <b>total runtime {:.1} s</b> (2-core machine, steps run one at a time).</p>",
        esc(&s.command),
        esc(&s.config.name),
        esc(&s.engine),
        s.total_seconds
    );
    h += "<p class=\"warn\"><b>Synthetic samples.</b> The CFS data are synthetic IEA 21 sets made by <code>cfsrad synth</code> (Lumitop-like, Lambertian, redirecting, clear), not measurements.</p>\n";
    h += "<p>Error: relative RMS over the work-plane sensors (0.8 m, 0.5 m from the walls) of (E − E<sub>ref</sub>)/E<sub>ref</sub>. Time: wall time of one run (scene build incl. mkillum + rtrace over the grid); CPU time (this process and every upstream program it ran, from <code>getrusage</code>) is in the table. ";
    let _ = writeln!(h, "The reference is the <code>BSDF</code> material at high settings, the mean of two runs with different random streams; half their difference is its noise (upstream rtrace has no seed option: the second run starts with a few extra rays). Ambient bounces: -ab {} for the mkillum scenes; where the CFS is the only opening the BSDF material gets one more (light through it needs a bounce to arrive at all); in the office most light comes through the lower glazing, which every method computes alike, so all get the same -ab.</p>", s.config.ab);
    for sc in &s.scenes {
        scene_html(&mut h, s, sc);
    }
    stability_html(&mut h, s);
    h += &super::pictures::html(s);
    h += "<h2>Not compared</h2>\n<p>The paper's earlier approach for sharp devices (a two-peak <code>prism2</code> approximation) is not in the chart: prism2 models two specular redirections with fixed fractions, and the Lumitop-like sample is 25–100 % diffuse with a 10° lobe; a prism2 fit would leave out most of its light, so any time it saved would be bought with an error the chart cannot show honestly.</p>\n";
    h += "<p><small>Data: <a href=\"results.json\">results.json</a> (one row per method and setting), <a href=\"study.json\">study.json</a> (everything).</small></p>\n</body></html>\n";
    h
}

/// A scene's section: its reference, chart, time ratios, auto's decisions, the table.
fn scene_html(h: &mut String, s: &Study, sc: &SceneResult) {
    let stem = if sc.key == "office" { "pareto".to_string() } else { format!("pareto_{}", sc.key) };
    let _ = writeln!(h, "<h2>Scene: {}</h2>\n<p>{}</p>", esc(&sc.key), esc(&sc.label));
    let r = &sc.reference;
    if r.kind == "exact" {
        let _ = writeln!(
            h,
            "<p>Reference: <b>exact</b>, no renderer: {} ({} sensors: work plane, facing the window 0.5–3 m, ceiling 0.05–1 m from the façade; {:.1} s): mean {:.0} lx; quadrature's last change {:.1e}. Every method computes from the file's <code>Transmission Front</code> block (the only one the samples have). mkillum and the workaround are rendered at rtrace's defaults (-ab 0, -ds 0.2, -dj 0); the BSDF material at -ab 2 (sensor → pane → sky).</p>",
            esc(&r.method), r.points, r.wall_s, r.mean_lux, r.noise_of_mean
        );
    } else {
    let _ = writeln!(
        h,
        "<p>Reference: {} -ab {} -ad {} ({} runs, {} sensors, {:.1} s): mean {:.0} lx; <b>noise of the reference {}</b> (one run {}).{}</p>",
        esc(&r.method), r.ab, r.ad, r.runs, r.points, r.wall_s, r.mean_lux, pct(r.noise_of_mean), pct(r.noise_per_run),
        match (r.mean_lum, r.lum_noise_of_mean) {
            (Some(m), Some(n)) => format!(" Reference picture: mean luminance {m:.1} cd/m²; two renders with different pixel jitter (-pj) differ by {} (the ambient cache's own error is not in that figure).", pct(n)),
            _ => String::new(),
        }
    );
    }
    let _ = writeln!(h, "<p><img src=\"{stem}.png\" alt=\"error against time, {}\"><br><a href=\"{stem}.svg\">{stem}.svg</a></p>", esc(&sc.key));
    for (title, ratios) in [
        ("Time to reach 5 % and 2 % error, as ratios against the BSDF material and the upstream workaround of the same run", &sc.ratios),
        ("The same against the radiosity reference (exact up to its mesh)", &sc.ratios_radiosity),
    ] {
        if ratios.is_empty() {
            continue;
        }
        ratio_table(h, title, ratios);
    }
    if let Some((b, e)) = sc.workaround_bias {
        let _ = writeln!(h, "<p><b>Upstream workaround</b> (BSDF-material pane 5 mm outside a void surface, upstream mkillum d=145): at its most converged setting the mean work-plane illuminance is off by <b>{}</b> (RMS {}).</p>", pct(b), pct(e));
    }
    for d in &sc.auto {
        let _ = writeln!(
            h,
            "<p><b>auto, target {:.0} %</b>: {} (s={}, -ad {}); predicted basis error {} (tried: {}), sampling noise {}, ambient noise {}; stated noise {}; CFS share of the light {:.2}; sun {}.<br><small>Rule: {}</small></p>",
            100.0 * d.target,
            match &d.basis { Some(b) => format!("basis <b>{b}</b>"), None => "CFS <b>left out</b>".into() },
            d.samples, d.ad,
            pct(d.predicted_basis_error),
            d.basis_errors.iter().map(|(b, e)| format!("{b} {}", pct(*e))).collect::<Vec<_>>().join(", "),
            pct(d.predicted_sampling_noise), pct(d.predicted_ambient_noise), pct(d.stated_noise), d.cfs_share,
            if d.sun { "present" } else { "absent" },
            esc(&d.rule)
        );
    }
    *h += "<table><tr><th class=\"l\">method</th><th class=\"l\">setting</th><th>-ab</th><th>prepare wall / cpu (s)</th><th>grid wall / cpu (s)</th><th>total wall / cpu (s)</th><th>RMS error</th><th>of it the basis's</th><th>mean error</th><th>picture: time (s)</th><th>mean luminance error</th></tr>\n";
    for r in &sc.rows {
        let class = if r.method == "auto" { " class=\"auto\"" } else if r.pareto { " class=\"front\"" } else { "" };
        let _ = writeln!(
            h,
            "<tr{class}><td class=\"l\">{}{}</td><td class=\"l\">{}</td><td>{}</td><td>{:.2} / {:.2}</td><td>{:.2} / {:.2}</td><td>{:.2} / {:.2}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&r.method), if r.pareto { " ◆" } else { "" }, esc(&r.setting), r.ab,
            r.prepare_wall_s, r.prepare_cpu_s, r.grid_wall_s, r.grid_cpu_s, r.wall_s, r.cpu_s,
            pct(r.rmse_rel), r.basis_error.map(pct).unwrap_or("–".into()), pct(r.mean_rel_err),
            r.render_wall_s.map(|x| format!("{x:.2}")).unwrap_or("–".into()),
            r.mean_lum_rel_err.map(pct).unwrap_or("–".into())
        );
    }
    *h += "</table>\n<p>◆ on the Pareto front (green); auto in red.</p>\n";
    *h += &repro(s, if sc.key.starts_with("direct-") { "direct" } else { &sc.key });
}

/// The stability studies' sections.
fn stability_html(h: &mut String, s: &Study) {
    *h += "<h2>Stability: where methods fail</h2>\n";
    if !s.smear.is_empty() {
        *h += "<h3>A sharp sun through each basis</h3>\n<p>The matrix column of the sun's incident patch (patch-constant, as mkillum and the BSDF material use it), its emitted flux against the analytic lobe of the sample for the sun's exact direction.</p>\n";
        *h += "<table><tr><th class=\"l\">sample</th><th class=\"l\">basis</th><th>sun θ, φ</th><th>centroid off by</th><th>RMS spread</th><th>analytic</th><th>flux within 5°</th><th>analytic</th></tr>\n";
        for r in &s.smear {
            let _ = writeln!(h, "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{:.0}°, {:.0}°</td><td>{:.2}°</td><td>{:.2}°</td><td>{:.2}°</td><td>{:.3}</td><td>{:.3}</td></tr>", esc(&r.sample), esc(&r.basis), r.sun_theta_deg, r.sun_phi_deg, r.centroid_offset_deg, r.rms_spread_deg, r.analytic_rms_deg, r.within_5deg, r.analytic_within_5deg);
        }
        *h += "</table>\n";
        *h += &repro(s, "smear");
    }
    if !s.sweep.is_empty() {
        let _ = writeln!(h, "<h3>The sun crossing patch boundaries</h3>\n<p>The office under <code>gensky -ang {} AZ +s</code> (with sky and ground glows), azimuth in 0.5° steps across a Klems patch boundary. The window's own light: work-plane illuminance with the direct calculation only (rtrace -ab 0, deterministic) minus the same scene with the CFS left out; mkillum s=64 with -u- (its sky sampling repeats from step to step). Jump: the largest change of any sensor between consecutive steps, relative to the grid's peak.</p>", s.sweep_altitude_deg);
        *h += "<table><tr><th class=\"l\">method</th><th>steps</th><th>largest jump (of peak)</th><th>at azimuth</th><th>largest change of the mean</th><th>ceiling: largest jump</th><th>at azimuth</th><th>time (s)</th><th>steps without explicit sun</th></tr>\n";
        for w in &s.sweep {
            let _ = writeln!(h, "<tr><td class=\"l\">{}</td><td>{}</td><td>{:.3}</td><td>{:.2}°</td><td>{}</td><td>{:.3}</td><td>{:.2}°</td><td>{:.1}</td><td>{}</td></tr>", esc(&w.method), w.azimuths_deg.len(), w.max_jump_rel, w.at_deg, pct(w.max_mean_jump_rel), w.ceiling_max_jump_rel, w.ceiling_at_deg, w.seconds, w.steps_without_explicit_sun);
        }
        *h += "</table>\n<p><img src=\"sweep.png\" alt=\"sun sweep\"></p>\n";
        *h += &repro(s, "sweep");
    }
    if !s.grazing.is_empty() {
        *h += "<h3>Grazing exit angles</h3>\n<p>Lambertian window (synthetic, τ = 0.5; the data miss the band within 2.5° of grazing) under a uniform sky of radiance 1 without ground, black room; illuminance at sensors facing up, 1.2 m high, ever closer to the façade, from the window's output alone (-ab 0), divided by the analytic value for a Lambertian window with the data's own hemispherical transmittance.</p>\n<table><tr><th class=\"l\">method</th>";
        if let Some(g) = s.grazing.first() {
            for (y, ex) in g.y_m.iter().zip(&g.exit_deg) {
                let _ = write!(h, "<th>y = {y} m (exit {ex:.0}°)</th>");
            }
        }
        *h += "</tr>\n";
        for g in &s.grazing {
            let _ = write!(h, "<tr><td class=\"l\">{}</td>", esc(&g.method));
            for r in &g.ratio {
                let _ = write!(h, "<td>{r:.3}</td>");
            }
            *h += "</tr>\n";
        }
        *h += "</table>\n";
        *h += &repro(s, "grazing");
    }
    if !s.noise.is_empty() {
        *h += "<h3>Noisy near-grazing data</h3>\n<p>Lumitop-like data with 30 % multiplicative and 0.3 τ/π additive Gaussian noise on every sample more than 70° off the normal (negatives kept by the converter, then clamped to 0 as upstream and mkillum do).</p>\n<table><tr><th class=\"l\">basis</th><th>negative values</th><th>τ bias, clamped</th><th>τ bias, not clamped</th><th>change of the window's direct work-plane light (office)</th></tr>\n";
        for n in &s.noise {
            let _ = writeln!(h, "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>", esc(&n.basis), n.negatives, pct(n.tau_bias_clamped), pct(n.tau_bias_unclamped), pct(n.workplane_change));
        }
        *h += "</table>\n";
        *h += &repro(s, "noise");
    }
    if !s.sky_sun.is_empty() {
        *h += "<h3>Sky only against sky with sun</h3>\n<p>auto's predictor: RMS difference of the window's direct illuminance (office, equinox noon) between a coarse basis and the EPFL 145 × 1297 matrix, relative to the mean, on the work plane and on the ceiling (sensors facing down), where redirected light lands.</p>\n<table><tr><th class=\"l\">sample</th><th class=\"l\">surface</th><th class=\"l\">basis</th><th>sky only</th><th>sky + sun</th></tr>\n";
        for r in &s.sky_sun {
            let _ = writeln!(h, "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td></tr>", esc(&r.sample), esc(&r.surface), esc(&r.basis), pct(r.sky_only), pct(r.with_sun));
        }
        *h += "</table>\n";
        *h += &repro(s, "sky");
    }
}

/// One table of times to 5 % / 2 % and their ratios to the BSDF material and the upstream
/// workaround.
pub(super) fn ratio_table(h: &mut String, title: &str, ratios: &[super::results::Ratio]) {
    let _ = write!(h, "<h3>{title}</h3>\n<table><tr><th class=\"l\">method</th><th>5 %: time</th><th>× BSDF material</th><th>× workaround</th><th>2 %: time</th><th>× BSDF material</th><th>× workaround</th></tr>\n");
    let mut names: Vec<&str> = Vec::new();
    for q in ratios {
        if !names.contains(&q.method.as_str()) {
            names.push(&q.method);
        }
    }
    for m in names {
        let _ = write!(h, "<tr><td class=\"l\">{}</td>", esc(m));
        for t in [0.05, 0.02] {
            match ratios.iter().find(|q| q.method == m && q.target == t) {
                Some(q) => {
                    let _ = write!(
                        h,
                        "<td>{}</td><td>{}</td><td>{}</td>",
                        q.seconds.map(|x| format!("{x:.2} s ({})", q.how.unwrap_or(""))).unwrap_or("not reached".into()),
                        q.ratio.map(|x| format!("{x:.2}")).unwrap_or("–".into()),
                        q.ratio_workaround.map(|x| format!("{x:.2}")).unwrap_or("–".into())
                    );
                }
                None => *h += "<td>–</td><td>–</td><td>–</td>",
            }
        }
        *h += "</tr>\n";
    }
    *h += "</table>\n<p>Times between measured settings are interpolated log–log; \"at most\": the cheapest setting already reaches the target. A target below the reference's noise cannot be judged.</p>\n";
}
