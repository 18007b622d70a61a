//! The exact reference of the office and the simple scene (radiosity of the box room with
//! the windows' directional emission), its picture without the renderer, and each method's
//! pictures against it.

use super::*;
use crate::picture::Picture;
use crate::reference::radiosity::{self, BoxRoom, Solution};
use crate::reference::{self as exact, Daylight, Emitter, SunSpread};

/// The scene's windows as the exact reference sees them: the CFS from its `Transmission
/// Front` matrix `m` (the sun in its column), the lower glazing as Radiance `glass`.
pub fn emitters(engine: &Engine, spec: &SceneSpec, m: &Matrix) -> anyhow::Result<Vec<Emitter>> {
    let light = match &spec.sky {
        SkySpec::Gensky(g) => Daylight::parse(&g.run(engine)?.text, "gensky")?,
        SkySpec::Text(_) => return Err(anyhow!("the exact reference needs a gensky sky")),
    };
    let mut em = vec![Emitter::matrix_window(exact::Window::new(&spec.upper.vertices(), [0.0, 0.0, 1.0])?, m, &light, SunSpread::Column)];
    if let Some(l) = &spec.lower {
        let tn = match l.pane {
            Pane::Glass { transmittance } => crate::scene::glass_transmissivity(transmittance),
            _ => return Err(anyhow!("the exact reference knows plain glass only in the lower window")),
        };
        em.push(Emitter::glass_window(exact::Window::new(&l.vertices(), [0.0, 0.0, 1.0])?, tn, &light));
    }
    Ok(em)
}

/// The scene's box room solved with cells of about `h` m.
pub fn solve_room(spec: &SceneSpec, emitters: &[Emitter], h: f64) -> anyhow::Result<Solution> {
    solve_room_tol(spec, emitters, h, 1e-3)
}

/// [`solve_room`] with the cells' direct light to `tol` (relative).
pub fn solve_room_tol(spec: &SceneSpec, emitters: &[Emitter], h: f64, tol: f64) -> anyhow::Result<Solution> {
    let mut windows = vec![spec.upper.clone()];
    windows.extend(spec.lower.iter().cloned());
    let room = BoxRoom::from_scene(&spec.room, &windows);
    Ok(radiosity::solve(&room, emitters, h, tol)?)
}

/// The exact picture of the solved room (grey: the scalar radiance in every channel) and
/// which pixels see a window through their centre.
pub fn reference_picture(sol: &Solution, view: &crate::radiance::rpict::View, x: usize, y: usize, ss: usize) -> anyhow::Result<(Picture, Vec<bool>)> {
    let l = sol.picture(view, x, y, ss)?;
    let mask = sol.window_mask(view, x, y)?;
    let mut pic = Picture::new(x, y);
    pic.data = l.iter().map(|v| [*v as f32; 3]).collect();
    Ok((pic, mask))
}

/// A picture's errors against the exact one (luminance, cd/m²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PictureErrors {
    /// (mean L − mean Lref) / mean Lref over all pixels.
    pub mean_rel_err: f64,
    /// √(mean (L − Lref)²) / mean Lref over the pixels that see a room surface.
    pub rmse_rel: f64,
    /// The same over the pixels that see a window (None: no window in view).
    pub window_rmse_rel: Option<f64>,
}

/// `pic` against the exact `reference` (same size; `window[i]`: pixel i sees a window).
pub fn picture_errors(reference: &Picture, window: &[bool], pic: &Picture) -> anyhow::Result<PictureErrors> {
    if (pic.width, pic.height) != (reference.width, reference.height) {
        return Err(anyhow!("picture {}×{} against a reference of {}×{}: render at the reference's size", pic.width, pic.height, reference.width, reference.height));
    }
    let (r, l) = (reference.luminance(), pic.luminance());
    let mean = |v: &[f32]| v.iter().map(|x| *x as f64).sum::<f64>() / v.len().max(1) as f64;
    let rms = |want: bool| -> Option<f64> {
        let (mut se, mut sr, mut n) = (0.0, 0.0, 0usize);
        for i in 0..r.len() {
            if window[i] == want {
                se += (l[i] as f64 - r[i] as f64).powi(2);
                sr += r[i] as f64;
                n += 1;
            }
        }
        (n > 0 && sr > 0.0).then(|| (se / n as f64).sqrt() / (sr / n as f64))
    };
    Ok(PictureErrors {
        mean_rel_err: mean(&l) / mean(&r) - 1.0,
        rmse_rel: rms(false).unwrap_or(f64::NAN),
        window_rmse_rel: rms(true),
    })
}

/// A false-colour PNG of |L − Lref| / Lref (%, 0–50 %).
pub fn write_error_png(reference: &Picture, pic: &Picture, path: &Path, title: &str) -> anyhow::Result<()> {
    let (r, l) = (reference.luminance(), pic.luminance());
    let mut e = Picture::new(pic.width, pic.height);
    e.data = r.iter().zip(&l).map(|(a, b)| {
        let v = if *a > 0.0 { 100.0 * ((b - a) / a).abs() } else { 0.0 };
        [v / crate::picture::EFFICACY as f32; 3]
    }).collect();
    let fc = crate::picture::FalseColor { unit: crate::picture::Unit::Percent, max: Some(50.0), decades: 0, steps: 5, title: title.into() };
    e.write_falsecolor_png(path, &fc)?;
    Ok(())
}

/// One picture of a method at one setting, against the exact picture.
#[derive(Debug, Clone, Serialize)]
pub struct PictureRow {
    pub scene: String,
    pub method: String,
    pub setting: String,
    /// Picture width (pixels).
    pub width: usize,
    pub prepare_wall_s: f64,
    pub render_wall_s: f64,
    pub wall_s: f64,
    pub mean_lum: f64,
    pub picture_mean_rel_err: f64,
    pub picture_rmse_rel: f64,
    pub picture_window_rmse_rel: Option<f64>,
    pub reference: String,
    /// The exact picture's time, on the row that computed it.
    pub reference_wall_s: f64,
    pub png: String,
}

/// rpict settings a user would choose: the ambient cache on, `-u-`.
pub fn user_settings() -> Vec<(String, crate::radiance::options::RenderOptions)> {
    vec![setting(4, 256, 128, 0.2, 32), setting(7, 1024, 512, 0.1, 64)]
}

/// The bench's ladder: the two user settings with a rougher one below and one between, so
/// that the times to 5 % and 2 % are bracketed by measured pictures rather than
/// extrapolated from two.
pub fn bench_settings() -> Vec<(String, crate::radiance::options::RenderOptions)> {
    let u = user_settings();
    vec![setting(2, 128, 64, 0.3, 16), u[0].clone(), setting(5, 512, 256, 0.15, 48), u[1].clone()]
}

/// One setting, labelled as rpict's options.
fn setting(ab: u32, ad: u32, as_: u32, aa: f64, ar: u32) -> (String, crate::radiance::options::RenderOptions) {
    (
        format!("-ab {ab} -ad {ad} -as {as_} -aa {aa} -ar {ar}"),
        crate::radiance::options::RenderOptions {
            ab: Some(ab),
            ad: Some(ad),
            as_: Some(as_),
            aa: Some(aa),
            ar: Some(ar),
            lw: Some(1e-5),
            uncorrelated: Some(false),
            ..Default::default()
        },
    )
}

/// The exact picture and its mask of pixels that see the window.
pub type Exact = (Picture, Vec<bool>);

/// What one call of [`study`] renders: the settings, the width, and the prefix of its files
/// in the output directory (the scene's key, with the width when it is not the bench's).
pub struct Shot<'a> {
    pub settings: &'a [(String, crate::radiance::options::RenderOptions)],
    pub x: usize,
    pub name: &'a str,
}

/// Renders the scene with each method at each setting and compares with the exact picture
/// of `sol` (x × y pixels, the demo's view). Writes the PNGs in `out`.
pub fn study(ctx: &Ctx, spec: &SceneSpec, sol: &Solution, methods: &[(Method, Option<u32>)], shot: &Shot, out: &Path, known: Option<&Exact>) -> anyhow::Result<(Exact, Vec<PictureRow>)> {
    std::fs::create_dir_all(out)?;
    let view = crate::demo::view();
    let (key, x) = (shot.name, shot.x);
    let mut rows = Vec::new();
    let mut reference: Option<(Picture, Vec<bool>)> = known.cloned();
    let mut reference_wall_s = 0.0;
    for (method, samples) in methods {
        let dir = ctx.work.join(format!("pictures_{key}_{}", method.key()));
        let prep = methods::prepare(ctx, spec, method, *samples, &dir)?;
        for (k, (label, o)) in shot.settings.iter().enumerate() {
            let mut o = o.clone();
            if matches!(method, Method::BsdfMaterial) {
                o.ab = o.ab.map(|ab| spec.bsdf_ab(ab));
            }
            let hdr = dir.join(format!("{k}.hdr"));
            let (pic, c) = metrics::measure(|| -> anyhow::Result<Picture> { Ok(prep.built.render(ctx.engine, &view, x as u32, x as u32, &o, &hdr)?) })?;
            if reference.is_none() {
                let t = Instant::now();
                let r = reference_picture(sol, &view, pic.width, pic.height, 3)?;
                reference_wall_s = t.elapsed().as_secs_f64();
                r.0.write_hdr(&out.join(format!("{key}_exact.hdr")))?;
                r.0.write_falsecolor_png(&out.join(format!("{key}_exact.png")), &crate::picture::FalseColor { decades: 2, title: format!("{key}: exact picture"), ..Default::default() })?;
                reference = Some(r);
            }
            let (r, mask) = reference.as_ref().expect("set above");
            let e = picture_errors(r, mask, &pic)?;
            let png = format!("{key}_{}_{k}_error.png", method.key());
            write_error_png(r, &pic, &out.join(&png), &format!("{} {label}", method.label()))?;
            let l = pic.luminance();
            log::progress(&format!("{key} {} {label}: render {:.1} s, mean {:+.2} %, RMS {:.2} %", method.key(), c.wall_s, 100.0 * e.mean_rel_err, 100.0 * e.rmse_rel));
            rows.push(PictureRow {
                scene: spec.key.into(),
                method: method.key(),
                setting: match samples { Some(s) => format!("s={s} {label}"), None => label.clone() },
                width: pic.width,
                prepare_wall_s: prep.cost.wall_s,
                render_wall_s: c.wall_s,
                wall_s: prep.cost.wall_s + c.wall_s,
                mean_lum: l.iter().map(|v| *v as f64).sum::<f64>() / l.len() as f64,
                picture_mean_rel_err: e.mean_rel_err,
                picture_rmse_rel: e.rmse_rel,
                picture_window_rmse_rel: e.window_rmse_rel,
                reference: "exact".into(),
                reference_wall_s,
                png,
            });
            reference_wall_s = 0.0;
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok((reference.unwrap_or_else(|| (Picture::new(0, 0), Vec::new())), rows))
}

mod log {
    /// One line per picture on standard error when `CFSRAD_PICTURES_LOG` is set.
    pub fn progress(s: &str) {
        if std::env::var_os("CFSRAD_PICTURES_LOG").is_some() {
            eprintln!("{s}");
        }
    }
}

/// `examples/pictures.rs`: the exact picture of the office or the simple scene and each
/// method's pictures against it, in `out` (results.json there).
pub fn run_standalone(out: &Path, scene: &str, x: usize, h: f64) -> anyhow::Result<Vec<PictureRow>> {
    std::fs::create_dir_all(out)?;
    let out = out.canonicalize()?;
    let engine = Engine::ensure()?;
    let mkillum = crate::scene::find_mkillum().ok_or_else(|| anyhow!("cannot find cfsrad's mkillum program (set CFSRAD_MKILLUM)"))?;
    let work = out.join("work");
    std::fs::create_dir_all(&work)?;
    let (spec, kind, stem) = match scene {
        "office" => (office(), Kind::Lumitop, "lumitop_synthetic"),
        "simple" => (simple(), Kind::Lambert, "lambert_synthetic"),
        _ => return Err(anyhow!("scene `{scene}`: expected office or simple")),
    };
    let (xml, m) = samples(&out.join("samples"), stem, kind)?;
    let ctx = Ctx { engine, mkillum, xml, work: work.clone(), ab: 7 };
    let t = Instant::now();
    let em = emitters(engine, &spec, &crate::reference::direct::front_matrix(ctx.xml(OutputBasis::Epfl)?)?)?;
    let _ = m;
    let sol = solve_room(&spec, &em, h)?;
    eprintln!("{scene}: radiosity {:.1} s", t.elapsed().as_secs_f64());
    let methods = [
        (Method::BsdfMaterial, None),
        (Method::Mkillum { basis: OutputBasis::Epfl, interp: false, cell_mean: false }, Some(512)),
        (Method::Mkillum { basis: OutputBasis::KlemsFull, interp: false, cell_mean: false }, Some(512)),
        (Method::Mkillum { basis: OutputBasis::KlemsFull, interp: true, cell_mean: false }, Some(512)),
    ];
    let t = Instant::now();
    let shot = Shot { settings: &user_settings(), x, name: spec.key };
    let (_, rows) = study(&ctx, &spec, &sol, &methods, &shot, &out, None)?;
    eprintln!("{scene}: pictures {:.1} s", t.elapsed().as_secs_f64());
    crate::fsutil::write_bytes_atomic(&out.join("results.json"), serde_json::to_string_pretty(&rows)?.as_bytes())?;
    let _ = std::fs::remove_dir_all(&work);
    Ok(rows)
}

/// A scene's pictures against its exact picture.
#[derive(Debug, Clone, Serialize)]
pub struct ScenePictures {
    pub scene: String,
    pub width: usize,
    pub height: usize,
    /// Computing the exact picture (the radiosity solve not included).
    pub reference_wall_s: f64,
    pub reference_png: String,
    pub rows: Vec<PictureRow>,
    /// Time to 5 % / 10 % per-pixel RMS, and its ratio to the BSDF material's.
    pub ratios: Vec<Ratio>,
}

/// The methods of the pictures: the BSDF material, mkillum EPFL and Klems and the upstream
/// workaround at the middle of their ladders. Klems with `x=i`: patch-constant, its sun patch
/// on the office ceiling keeps it at 6.5 % RMS at the user setting, interpolated at 4.1 %
/// (docs/pictures.md, "Klems with `x=i`").
fn picture_methods(cfg: &Config) -> Vec<(Method, Option<u32>)> {
    let mid = |l: &[(u32, u32)]| l.get(l.len() / 2).map(|x| x.0);
    vec![
        (Method::BsdfMaterial, None),
        (Method::Mkillum { basis: OutputBasis::Epfl, interp: false, cell_mean: false }, mid(&cfg.mk_ladder)),
        (Method::Mkillum { basis: OutputBasis::KlemsFull, interp: true, cell_mean: false }, mid(&cfg.mk_ladder)),
        (Method::Workaround { directions: 145 }, mid(&cfg.workaround_ladder)),
    ]
}

/// Progress steps of one scene's pictures.
pub(super) fn steps(cfg: &Config, scene: &str) -> usize {
    picture_methods(cfg).len() * (1 + usize::from(wide(cfg, scene).is_some()))
}

/// The one wider picture row: the office at `picture_wide_x` pixels, the cheap setting only
/// (its exact picture alone takes minutes).
fn wide(cfg: &Config, scene: &str) -> Option<usize> {
    (cfg.picture_wide_x > 0 && scene == "office").then_some(cfg.picture_wide_x as usize)
}

/// The scene's pictures: the bench's ladder at `picture_x`, and for the office one setting at
/// `picture_wide_x`.
pub(super) fn for_scene(ctx: &Ctx, cfg: &Config, spec: &SceneSpec, sol: &Solution, out: &Path, pr: &Progress) -> anyhow::Result<Vec<ScenePictures>> {
    let ladder = bench_settings();
    let mut all = vec![one_shot(ctx, cfg, spec, sol, &Shot { settings: &ladder, x: cfg.picture_x as usize, name: spec.key }, out, pr)?];
    if let Some(x) = wide(cfg, spec.key) {
        let cheap = [user_settings().remove(0)];
        let name = format!("{}_{x}", spec.key);
        all.push(one_shot(ctx, cfg, spec, sol, &Shot { settings: &cheap, x, name: &name }, out, pr)?);
    }
    Ok(all)
}

fn one_shot(ctx: &Ctx, cfg: &Config, spec: &SceneSpec, sol: &Solution, shot: &Shot, out: &Path, pr: &Progress) -> anyhow::Result<ScenePictures> {
    let dir = out.join("pictures");
    let mut rows = Vec::new();
    let mut reference = None;
    let mut ref_s = 0.0;
    for m in picture_methods(cfg) {
        pr.step(format!("{}: pictures {} px, {} against the exact picture", spec.key, shot.x, m.0.key()));
        let (r, mut rs) = study(ctx, spec, sol, std::slice::from_ref(&m), shot, &dir, reference.as_ref())?;
        if reference.is_none() {
            ref_s = rs.iter().map(|x: &PictureRow| x.reference_wall_s).sum();
            reference = Some(r);
        }
        rows.append(&mut rs);
        pr.done();
    }
    let pic = reference.map(|r| r.0).unwrap_or_else(|| Picture::new(0, 0));
    let points: Vec<(&str, f64, Option<f64>)> = rows.iter().map(|r| (r.method.as_str(), r.wall_s, Some(r.picture_rmse_rel))).collect();
    let names: Vec<String> = picture_methods(cfg).iter().map(|(m, _)| m.key()).collect();
    let ratios = super::scene_run::time_ratios(&points, &names, &[0.05, 0.02]);
    Ok(ScenePictures {
        scene: spec.key.into(),
        width: pic.width,
        height: pic.height,
        reference_wall_s: ref_s,
        reference_png: format!("pictures/{}_exact.png", shot.name),
        rows,
        ratios,
    })
}

/// The report's section.
pub(super) fn html(s: &Study) -> String {
    use std::fmt::Write as _;
    if s.pictures.is_empty() {
        return String::new();
    }
    let mut h = String::from("<h2>Pictures against the exact picture</h2>\n<p>The exact picture (src/reference/picture.rs) is computed without the renderer: per pixel the first surface the ray meets in the box room, L = ρ/π × (the windows' direct light + the glass beam + the radiosity cells' light gathered at that point); through a window its radiance back along the ray; pixels at an edge averaged over 3 × 3 rays. Each method is rendered by rpict with the ambient cache at settings a user would choose (<code>-u-</code>, the same view and size). <b>mean</b>: (mean L − mean L<sub>ref</sub>) / mean L<sub>ref</sub> over all pixels; <b>RMS</b>: √(mean (L − L<sub>ref</sub>)²) / mean L<sub>ref</sub> over the pixels that see a room surface (window pixels apart). Time = building the scene (mkillum included) + rpict.</p>\n");
    for sp in &s.pictures {
        let _ = write!(h, "<h3>{} ({}×{}; exact picture {:.1} s)</h3>\n<p><img src=\"{}\" alt=\"exact picture\"></p>\n<table><tr><th>method</th><th>setting</th><th>time (s)</th><th>mean</th><th>RMS</th><th>error picture</th></tr>\n", sp.scene, sp.width, sp.height, sp.reference_wall_s, sp.reference_png);
        for r in &sp.rows {
            let _ = writeln!(h, "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{:+.1} %</td><td>{:.1} %</td><td><img src=\"pictures/{}\" width=\"200\"></td></tr>", r.method, r.setting, r.wall_s, 100.0 * r.picture_mean_rel_err, 100.0 * r.picture_rmse_rel, r.png);
        }
        h += "</table>\n";
        // One setting per method (the wide row): no times to a target to interpolate.
        if sp.rows.iter().filter(|r| r.method == sp.rows[0].method).count() > 1 {
            super::report::ratio_table(&mut h, &format!("{} {} px: time to a per-pixel RMS of 5 % and 2 %", sp.scene, sp.width), &sp.ratios);
        }
    }
    h
}
