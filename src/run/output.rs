//! A moment's outputs: a CSV per grid, HDR and PNGs per view, results.json — written into a
//! temporary directory beside the output directory and renamed at the end, so that a run that
//! fails leaves no partial output.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde_json::{Value, json};

use super::{Moment, MomentSky, Options, compute};
use crate::engine::Engine;
use crate::model::Model;
use crate::picture::{FalseColor, Unit};

fn round(v: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    (v * f).round() / f
}

/// One grid's CSV: `x,y,z,dx,dy,dz,lux`.
pub fn grid_csv(sensors: &[[f64; 6]], lux: &[f64]) -> String {
    let mut s = String::from("x,y,z,dx,dy,dz,lux\n");
    for (p, e) in sensors.iter().zip(lux) {
        s += &format!("{},{},{},{},{},{},{:.3}\n", p[0], p[1], p[2], p[3], p[4], p[5], e);
    }
    s
}

/// Writes every output of `m` into `dir` (which exists) and returns results.json's content.
pub fn write_into(dir: &Path, model: &Model, m: &Moment, opts: &Options) -> anyhow::Result<Value> {
    let put = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let p = dir.join(name);
        crate::fsutil::write_bytes_atomic(&p, bytes).with_context(|| format!("writing {}", p.display()))
    };
    let mut grids = Vec::new();
    for g in &m.grids {
        let csv = format!("{}.csv", g.name);
        put(&csv, grid_csv(&g.sensors, &g.lux).as_bytes())?;
        grids.push(json!({"name": g.name, "sensors": g.sensors.len(), "mean_lux": round(g.mean(), 2), "min_lux": round(g.min(), 2), "max_lux": round(g.max(), 2), "csv": csv}));
    }
    let mut views = Vec::new();
    for v in &m.views {
        let (hdr, png, lum) = (format!("{}.hdr", v.name), format!("{}.png", v.name), format!("{}_luminance.png", v.name));
        let p = &v.picture;
        p.write_hdr(&dir.join(&hdr)).with_context(|| format!("writing {hdr}"))?;
        p.write_png(&dir.join(&png), Some(p.auto_exposure())).with_context(|| format!("writing {png}"))?;
        let fc = FalseColor { unit: Unit::CdM2, decades: 3, title: format!("{}: luminance", v.name), ..Default::default() };
        let scale = p.write_falsecolor_png(&dir.join(&lum), &fc).with_context(|| format!("writing {lum}"))?;
        views.push(json!({"name": v.name, "hdr": hdr, "png": png, "luminance_png": lum, "luminance_scale_max_cd_m2": scale.max, "width": p.width, "height": p.height}));
    }
    let pr = &m.prepared;
    let st = &opts.settings;
    let results = json!({
        "model": model.path.display().to_string(),
        "name": model.name,
        "units": model.units.as_str(),
        "method": pr.method,
        "method_asked": opts.method,
        "sky": pr.sky,
        "settings": {
            "grid": pr_args(pr, &st.grid),
            "render": pr_args(pr, &st.render),
            "picture": [st.x, st.y],
            "mkillum_rtrace": st.mkillum_options.to_args().join(" "),
            "reflection": match &st.reflection {
                crate::scene::Reflection::Layer => json!("layer"),
                crate::scene::Reflection::Emitter { options, passes } => json!({"emitter": {"passes": passes, "rtrace": options.to_args().join(" ")}}),
            },
        },
        "windows": pr.windows,
        "plain_windows": model.plain_windows().map(|w| w.name.clone()).collect::<Vec<_>>(),
        "grids": grids,
        "views": views,
        "warnings": pr.warnings,
        "times_s": m.times.iter().map(|(k, t)| json!({"step": k, "seconds": round(*t, 3)})).collect::<Vec<_>>(),
    });
    put("results.json", serde_json::to_string_pretty(&results)?.as_bytes())?;
    Ok(results)
}

fn pr_args(pr: &super::Prepared, o: &crate::radiance::RenderOptions) -> String {
    let mut o = o.clone();
    if pr.extra_ab > 0 {
        o.ab = Some(o.ab.unwrap_or(0) + pr.extra_ab);
    }
    o.to_args().join(" ")
}

/// Runs the moment and writes it to `out`: all of it, or (on any error) nothing. The work
/// files (scene, octree, mkillum's output) are kept in `out/work`.
pub fn run_to(engine: &Engine, model: &mut Model, sky: &MomentSky, opts: &Options, out: &Path, progress: &dyn Fn(&str)) -> anyhow::Result<Value> {
    Ok(moment_to(engine, model, sky, opts, out, progress)?.1)
}

/// [`run_to`], also returning the moment (its lux and pictures in memory, for the Python
/// package's `Model.run`).
pub fn moment_to(engine: &Engine, model: &mut Model, sky: &MomentSky, opts: &Options, out: &Path, progress: &dyn Fn(&str)) -> anyhow::Result<(Moment, Value)> {
    let out = std::path::absolute(out).with_context(|| format!("output directory {}", out.display()))?;
    let parent = out.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    std::fs::create_dir_all(&parent).with_context(|| format!("cannot create {}", parent.display()))?;
    let stem = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let tmp = tempfile::Builder::new().prefix(&format!(".{stem}.tmp-")).tempdir_in(&parent).with_context(|| format!("cannot create a directory in {}", parent.display()))?;
    let m = compute(engine, model, sky, opts, &tmp.path().join("work"), progress)?;
    progress("writing outputs");
    let results = write_into(tmp.path(), model, &m, opts)?;
    crate::interrupt::check()?;
    replace_dir(tmp.keep(), &out)?;
    Ok((m, results))
}

/// Puts `new` where `out` is, moving an existing `out` aside first and removing it after
/// (also the Python package's `Model.annual`, which writes its year the same way).
pub fn replace_dir(new: PathBuf, out: &Path) -> anyhow::Result<()> {
    let fail = |e: std::io::Error, what: &str| {
        let _ = std::fs::remove_dir_all(&new);
        anyhow::anyhow!("{what} {}: {e}", out.display())
    };
    if out.exists() {
        if !out.is_dir() {
            return Err(fail(std::io::Error::other("it is a file, not a directory"), "cannot write the output directory"));
        }
        let old = out.with_file_name(format!(".{}.old-{}", out.file_name().unwrap_or_default().to_string_lossy(), std::process::id()));
        std::fs::rename(out, &old).map_err(|e| fail(e, "cannot move aside the old"))?;
        std::fs::rename(&new, out).map_err(|e| fail(e, "cannot rename the results to"))?;
        let _ = std::fs::remove_dir_all(&old);
        return Ok(());
    }
    std::fs::rename(&new, out).map_err(|e| fail(e, "cannot rename the results to"))
}
