//! Where the time and the error of a picture go (docs/pictures.md): per method and setting,
//! rpict's CPU time and ray count, the same with the CFS left out, and the per-pixel error
//! against the exact picture split by what the pixel sees.
//!
//! ```sh
//! cargo run --release --example pictures -- costs OUT [office|simple] [x=128] [h=0.25]
//! ```

use super::pictures::{emitters, reference_picture, solve_room, user_settings};
use super::*;
use crate::picture::Picture;
use crate::radiance::rpict::Rpict;

/// A region of the picture: what its pixels' centre rays meet (the demo view sees the
/// ceiling from 1.9 m into the room on).
pub const REGIONS: [&str; 5] = ["ceiling, y < 3 m", "ceiling, y ≥ 3 m", "floor", "side walls", "back wall"];

/// The region of a pixel (face and point from [`crate::reference::radiosity::Solution::hit_faces`]);
/// None for the façade and windows.
fn region(hit: Option<(usize, [f64; 3])>) -> Option<usize> {
    match hit? {
        (1, p) => Some(if p[1] < 3.0 { 0 } else { 1 }),
        (0, _) => Some(2),
        (4 | 5, _) => Some(3),
        (3, _) => Some(4),
        _ => None,
    }
}

/// What each pixel's centre ray meets (face and point; None through a window).
type Hits = Vec<Option<(usize, [f64; 3])>>;

/// One region's error: pixels, mean bias Σ(L − Lref)/ΣLref, RMS of (L − Lref) over the
/// region relative to its own mean Lref, and its share of the picture's squared error.
#[derive(Debug, Clone, Serialize)]
pub struct RegionError {
    pub region: &'static str,
    pub pixels: usize,
    pub bias: f64,
    pub rms_rel: f64,
    pub share: f64,
}

fn region_errors(hits: &[Option<(usize, [f64; 3])>], reference: &Picture, pic: &Picture) -> Vec<RegionError> {
    let (r, l) = (reference.luminance(), pic.luminance());
    let mut acc = vec![(0usize, 0.0f64, 0.0f64, 0.0f64); REGIONS.len()];
    let mut total = 0.0;
    for (k, h) in hits.iter().enumerate() {
        let Some(g) = region(*h) else { continue };
        let d = l[k] as f64 - r[k] as f64;
        let a = &mut acc[g];
        a.0 += 1;
        a.1 += d;
        a.2 += r[k] as f64;
        a.3 += d * d;
        total += d * d;
    }
    REGIONS
        .iter()
        .zip(acc)
        .map(|(name, (n, sd, sr, se))| RegionError {
            region: name,
            pixels: n,
            bias: if sr > 0.0 { sd / sr } else { f64::NAN },
            rms_rel: if sr > 0.0 { (se / n as f64).sqrt() / (sr / n as f64) } else { f64::NAN },
            share: if total > 0.0 { se / total } else { f64::NAN },
        })
        .collect()
}

/// One picture's cost and error.
#[derive(Debug, Clone, Serialize)]
pub struct CostRow {
    pub scene: String,
    pub method: String,
    pub setting: String,
    pub render_cpu_s: f64,
    pub rays: Option<u64>,
    pub rmse_rel: f64,
    pub mean_rel_err: f64,
    pub regions: Vec<RegionError>,
}

/// rpict with `-t` (its report, on standard error, gives the rays traced); the picture and
/// the ray count of the last report.
fn rpict_counted(engine: &Engine, built: &crate::scene::Built, x: u32, o: &crate::radiance::RenderOptions, more: &[String], out: &Path) -> anyhow::Result<(Picture, Option<u64>)> {
    let r = Rpict::new(&built.octree, crate::demo::view(), x, x).options(o.clone());
    let extra: Vec<&Path> = built.search.iter().map(PathBuf::as_path).collect();
    let mut args = vec!["-t".to_string(), "3600".to_string()];
    args.extend(r.args());
    // rpict takes the last of a repeated option: the study's extra options win.
    let at = args.len() - 1;
    args.splice(at..at, more.iter().cloned());
    let o = engine.command_with("rpict", &extra).args(&args).current_dir(&built.dir).output()?;
    anyhow::ensure!(o.status.success(), "rpict: {}", String::from_utf8_lossy(&o.stderr));
    crate::fsutil::write_bytes_atomic(out, &o.stdout)?;
    let err = String::from_utf8_lossy(&o.stderr);
    // "rpict: 1234567 rays, 100.00% after ..." (the last report is the finished picture's).
    let rays = err.lines().rev().find_map(|l| l.split_once(" rays,").and_then(|(a, _)| a.rsplit(' ').next()?.parse().ok()));
    Ok((Picture::read(out)?, rays))
}

/// Which of the user settings a costs study renders, and rpict options added to each render
/// (e.g. `-ds 0.5 -dt 0.2`: how the direct calculation's settings move time and error).
#[derive(Debug, Clone, Default)]
pub struct CostOptions {
    /// Index into [`user_settings`] (0 cheap, 1 user); None: both.
    pub setting: Option<usize>,
    pub rpict: Vec<String>,
}

/// The costs study of one scene: the methods at the user settings, and the scene with the
/// CFS left out.
pub fn run_costs(out: &Path, scene: &str, x: usize, h: f64, opts: &CostOptions) -> anyhow::Result<Vec<CostRow>> {
    std::fs::create_dir_all(out)?;
    let out = out.canonicalize()?;
    let engine = Engine::ensure()?;
    let mkillum = crate::scene::find_mkillum().ok_or_else(|| anyhow!("cannot find cfsrad's mkillum program (set CFSRAD_MKILLUM)"))?;
    let work = out.join("work");
    let (spec, kind, stem) = match scene {
        "office" => (office(), Kind::Lumitop, "lumitop_synthetic"),
        "simple" => (simple(), Kind::Lambert, "lambert_synthetic"),
        _ => return Err(anyhow!("scene `{scene}`: expected office or simple")),
    };
    let (xml, _) = samples(&out.join("samples"), stem, kind)?;
    let ctx = Ctx { engine, mkillum, xml, work: work.clone(), ab: 7 };
    let em = emitters(engine, &spec, &crate::reference::direct::front_matrix(ctx.xml(OutputBasis::Epfl)?)?)?;
    let sol = solve_room(&spec, &em, h)?;
    let view = crate::demo::view();
    let methods = [
        (Method::Closed, None),
        (Method::BsdfMaterial, None),
        (Method::Mkillum { basis: OutputBasis::Epfl, interp: false, cell_mean: false }, Some(512)),
        (Method::Mkillum { basis: OutputBasis::Epfl, interp: false, cell_mean: true }, Some(512)),
        (Method::Workaround { directions: 145 }, Some(64)),
    ];
    let mut rows = Vec::new();
    let mut exact: Option<(Picture, Hits)> = None;
    for (method, s) in &methods {
        let dir = work.join(method.key());
        let prep = methods::prepare(&ctx, &spec, method, *s, &dir)?;
        let settings = user_settings().into_iter().enumerate().filter(|(k, _)| opts.setting.is_none_or(|s| s == *k));
        for (_, (label, mut o)) in settings {
            let label = if opts.rpict.is_empty() { label } else { format!("{label} {}", opts.rpict.join(" ")) };
            if matches!(method, Method::BsdfMaterial) {
                o.ab = o.ab.map(|ab| spec.bsdf_ab(ab));
            }
            let hdr = dir.join("view.hdr");
            let c0 = metrics::cpu_seconds();
            let (pic, rays) = rpict_counted(engine, &prep.built, x as u32, &o, &opts.rpict, &hdr)?;
            let cpu = metrics::cpu_seconds() - c0;
            if exact.is_none() {
                let (p, _) = reference_picture(&sol, &view, pic.width, pic.height, 3)?;
                p.write_hdr(&out.join(format!("{scene}_exact.hdr")))?;
                exact = Some((p, sol.hit_faces(&view, pic.width, pic.height)?));
            }
            let (r, hits) = exact.as_ref().expect("set above");
            let mask: Vec<bool> = hits.iter().map(Option::is_none).collect();
            let e = super::pictures::picture_errors(r, &mask, &pic)?;
            pic.write_hdr(&out.join(format!("{scene}_{}_{}.hdr", method.key(), rows.len() % 2)))?;
            let row = CostRow {
                scene: scene.into(),
                method: method.key(),
                setting: label,
                render_cpu_s: cpu,
                rays,
                rmse_rel: e.rmse_rel,
                mean_rel_err: e.mean_rel_err,
                regions: region_errors(hits, r, &pic),
            };
            eprintln!("{}", line(&row));
            rows.push(row);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    crate::fsutil::write_bytes_atomic(&out.join(format!("costs_{scene}.json")), serde_json::to_string_pretty(&rows)?.as_bytes())?;
    let _ = std::fs::remove_dir_all(&work);
    Ok(rows)
}

/// A row as one line: time, rays, RMS, and per region bias / RMS / share.
pub fn line(r: &CostRow) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "{} {} [{}]: rpict {:.1} s CPU, {} rays, RMS {:.2} %, mean {:+.2} %;",
        r.scene,
        r.method,
        r.setting,
        r.render_cpu_s,
        r.rays.map_or("?".into(), |n| n.to_string()),
        100.0 * r.rmse_rel,
        100.0 * r.mean_rel_err
    );
    for g in &r.regions {
        let _ = write!(s, " {} ({} px): {:+.1} % / {:.1} % / {:.0} %;", g.region, g.pixels, 100.0 * g.bias, 100.0 * g.rms_rel, 100.0 * g.share);
    }
    s
}
