//! The demo's outputs per date (pictures and grids, the same scales for both variants) and
//! its summary (summary.json, from which the page is made).

use std::path::Path;

use serde_json::{Map, Value, json};

use super::job::JobResult;
use super::page::assumptions;
use super::sample::Sample;
use super::{DATES, Options, VARIANTS, ceiling_share, sky, spacing};
use crate::engine::Engine;
use crate::picture::{self, FalseColor, GridMap, Unit};
use crate::run::Settings;
use crate::scene::GridValues;

fn stats(g: &Option<GridValues>) -> Value {
    match g {
        Some(g) => {
            json!({"mean_lux": round1(g.mean()), "min_lux": round1(g.min()), "max_lux": round1(g.max()), "uniformity": round3(g.uniformity()), "nx": g.nx, "ny": g.ny})
        }
        None => Value::Null,
    }
}

fn round1(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}
fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// A date's exposure and false-colour scales, shared by its variants so that they compare
/// at a glance.
struct Scales {
    exposure: Option<f64>,
    luminance: FalseColor,
    workplane: FalseColor,
}

impl Scales {
    fn of(rs: &[JobResult]) -> Scales {
        let exposure = rs
            .iter()
            .rev()
            .find_map(|r| r.picture.as_ref().map(|p| p.auto_exposure()));
        let lum: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.picture.as_ref())
            .flat_map(|p| p.luminance().into_iter().map(|v| v as f64))
            .collect();
        let lum_fc = FalseColor {
            unit: Unit::CdM2,
            decades: 3,
            title: "luminance".into(),
            ..Default::default()
        };
        let lum_max = lum_fc.scale_for(&lum).max;
        let wp: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.workplane.as_ref())
            .flat_map(|g| g.values.iter().copied())
            .collect();
        let wp_fc = FalseColor {
            unit: Unit::Lux,
            decades: 3,
            title: "illuminance".into(),
            ..Default::default()
        };
        let wp_max = wp_fc.scale_for(&wp).max;
        Scales {
            exposure,
            luminance: FalseColor { max: Some(lum_max), ..lum_fc },
            workplane: FalseColor { max: Some(wp_max), ..wp_fc },
        }
    }
}

/// Date `d`'s outputs written into `out`, its summary, and whether all its steps succeeded.
pub(super) fn date(out: &Path, d: usize, rs: &[JobResult], sample: &Sample, quick: bool) -> (Value, bool) {
    let (key, label, month, day) = DATES[d];
    let sc = Scales::of(rs);
    let mut complete = true;
    let mut vjson = Map::new();
    for (v, r) in rs.iter().enumerate() {
        let vk = VARIANTS[v].0;
        let mut files = Map::new();
        let mut err = r.error.clone();
        if let Err(e) = write_variant(out, &format!("{key}_{vk}"), r, &sc, quick, &mut files) {
            err = Some(format!("writing outputs: {e:#}"));
        }
        if err.is_some() {
            complete = false;
        }
        vjson.insert(vk.into(), variant(v, r, err, files));
    }
    let r0 = rs.iter().find(|r| r.sun_altitude.is_some());
    let date = json!({
        "key": key,
        "label": label,
        "month": month,
        "day": day,
        "time": "12:00 CET (UTC+1)",
        "gensky": sky(month, day).args().join(" "),
        "sun_altitude_deg": r0.and_then(|r| r.sun_altitude),
        "sun_azimuth_deg_west_of_south": r0.and_then(|r| r.sun_azimuth),
        "sun_direction": r0.and_then(|r| r.sun_direction),
        "tau_sample_for_sun": sample.tau_sun[d].map(round3),
        "sun_on_upper_window_lm": r0.and_then(|r| r.sun_incident_upper).map(round1),
        "exposure": sc.exposure,
        "luminance_scale_max_cd_m2": sc.luminance.max,
        "workplane_scale_max_lux": sc.workplane.max,
        "variants": Value::Object(vjson),
    });
    (date, complete)
}

/// One variant's summary: its error, grid statistics, sun flux, times and files.
fn variant(v: usize, r: &JobResult, err: Option<String>, files: Map<String, Value>) -> Value {
    let share = match (&r.ceiling, &r.workplane) {
        (Some(c), Some(w)) => Some(round3(ceiling_share(c.mean(), w.mean()))),
        _ => None,
    };
    json!({
        "label": VARIANTS[v].1,
        "error": err,
        "workplane": stats(&r.workplane),
        "ceiling": stats(&r.ceiling),
        "floor": stats(&r.floor),
        "ceiling_share": share,
        "sun_through_upper_window_lm": r.sun_flux_upper.map(round1),
        "workplane_centroid_m": r.workplane.as_ref().map(|g| g.centroid().map(round3)),
        "floor_centroid_m": r.floor.as_ref().map(|g| g.centroid().map(round3)),
        "times_s": r.times.iter().map(|(k, t)| json!({"step": k, "seconds": t})).collect::<Vec<_>>(),
        "files": files,
    })
}

/// A variant's picture (HDR, PNG, false-colour luminance), grids (CSV) and work-plane map,
/// each named in `files` once written.
fn write_variant(out: &Path, stem: &str, r: &JobResult, sc: &Scales, quick: bool, files: &mut Map<String, Value>) -> anyhow::Result<()> {
    if let Some(p) = &r.picture {
        let hdr = out.join(format!("{stem}.hdr"));
        p.write_hdr(&hdr)?;
        p.write_png(&out.join(format!("{stem}.png")), sc.exposure)?;
        p.write_falsecolor_png(&out.join(format!("{stem}_luminance.png")), &sc.luminance)?;
        files.insert("hdr".into(), json!(format!("{stem}.hdr")));
        files.insert("png".into(), json!(format!("{stem}.png")));
        files.insert("luminance_png".into(), json!(format!("{stem}_luminance.png")));
    }
    for (name, g) in [("workplane", &r.workplane), ("ceiling", &r.ceiling), ("floor", &r.floor)] {
        if let Some(g) = g {
            let csv = format!("{stem}_{name}.csv");
            g.write_csv(&out.join(&csv))?;
            files.insert(format!("{name}_csv"), json!(csv));
        }
    }
    if let Some(g) = &r.workplane {
        let png = format!("{stem}_workplane.png");
        write_plan(&out.join(&png), g, &sc.workplane, quick)?;
        files.insert("workplane_png".into(), json!(png));
    }
    Ok(())
}

/// The work plane as a false-colour plan: row 0 of the grid is the façade side, flipped so
/// that the window is at the bottom.
fn write_plan(path: &Path, g: &GridValues, fc: &FalseColor, quick: bool) -> anyhow::Result<()> {
    let mut vals = Vec::with_capacity(g.values.len());
    for j in (0..g.ny).rev() {
        vals.extend_from_slice(&g.values[j * g.nx..(j + 1) * g.nx]);
    }
    let map = GridMap {
        values: &vals,
        nx: g.nx,
        ny: g.ny,
        cell: if quick { 40 } else { 24 },
        caption: Some("plan, façade (south) at the bottom, west left".into()),
        numbers: quick,
    };
    picture::write_grid_falsecolor(path, &map, fc)?;
    Ok(())
}

/// The sample's part of the summary.
pub(super) fn sample(sample: &Sample, out: &Path, seconds: f64) -> Value {
    json!({
        "synthetic": true,
        "description": "Lumitop-like sample made by `cfsrad synth --kind lumitop --sym 3` (NOT measured data)",
        "files": sample.files,
        "xml": sample.xml.strip_prefix(out).unwrap_or(&sample.xml).display().to_string(),
        "matrix": "145 × 1297 (EPFL/Tregenza Full columns × EPFL/5deg Full rows, bases inline)",
        "tau_normal": if sample.tau_normal.is_finite() { json!(round3(sample.tau_normal)) } else { Value::Null },
        "error": sample.error,
        "seconds": seconds,
    })
}

/// summary.json: the run, its sample, its assumptions and definitions, its dates.
pub(super) fn summary(opts: &Options, st: &Settings, engine: &Engine, sample: Value, complete: bool, dates: Vec<Value>, total_seconds: f64) -> Value {
    json!({
        "title": "cfsrad demo: the LESO office of Kämpf & Scartezzini (CISBAT 2011)",
        "quick": opts.quick,
        "complete": complete,
        "engine": engine.version().unwrap_or_else(|e| e.to_string()),
        "sample": sample,
        "assumptions": assumptions(st, spacing(opts.quick)),
        "share_definition": "ceiling share = mean illuminance on the ceiling (sensors 5 mm under it, facing down) / (that + mean work-plane illuminance at 0.8 m), both from rtrace -I over the same grid",
        "sun_definition": "sun through upper window = light flux (lm) from the sun alone (sky and ground glows removed, lower window closed) landing directly (-ab 0) on floor, ceiling and walls, summed over 5 cm sensor cells",
        "dates": dates,
        "total_seconds": total_seconds,
    })
}
