//! The room-side reflection (issue 25) against the exact answer: the bench's simple scene
//! (the LESO box room, the CFS the only opening, CIE overcast) with a Lambertian CFS that
//! transmits τ = 0.5 and reflects ρ back into the room, solved by the radiosity reference
//! (src/reference/radiosity.rs: the window's cells reflect ρ, Lambertian; every bounce),
//! against our mkillum output (the emitter and its reflecting layer) rendered by rtrace.
//!
//!   cargo test --release --test mkillum_reflection_exact -- --nocapture
//!
//! The study (`--ignored`, knobs AD, AB, RHO, H, BSDF=1 for the BSDF material too, EMITTER=N
//! for the emitter carrying the reflection in N mkillum passes, its room light at EMITTER_AB /
//! EMITTER_AD) prints every sensor and the render times.

#![allow(dead_code)]

#[path = "common/bsdf.rs"]
mod cb;
#[path = "common/mkillum.rs"]
mod cm;
#[path = "common/layer.rs"]
mod layer;

use cfsrad::bench::pictures::{emitters, solve_room};
use cfsrad::bsdf::{self, BsdfFile, Component, Direction, Material, Wavelength};
use cfsrad::reference::radiosity::{self, BoxRoom};
use cfsrad::scene::{BuildOptions, MkillumSettings, Pane, Reflection, Scene};
use std::path::{Path, PathBuf};

fn write_cfs(path: &Path, rho: Option<f64>) {
    let mut components = vec![Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: layer::lambertian(0.5) }];
    if let Some(r) = rho {
        components.push(Component { direction: Direction::ReflectionBack, wavelength: Wavelength::Visible, matrix: layer::lambertian(r) });
    }
    let f = BsdfFile { material: Material { name: "lambertian cfs".into(), device_type: "Other".into(), ..Default::default() }, components };
    bsdf::write_file(path, &f, &bsdf::WriteOptions::default()).unwrap();
}

/// Work-plane sensors (0.8 m) in six rows from the façade, five across.
fn sensors() -> Vec<([f64; 3], [f64; 3])> {
    (0..6).flat_map(|r| [0.4, 1.06, 1.725, 2.39, 3.05].map(move |x| ([x, 0.5 + r as f64, 0.8], [0.0, 0.0, 1.0]))).collect()
}

/// The bench's simple scene with `pane` over its opening (and `extra` scene text).
fn simple_scene(pane: Pane, extra: Option<&str>) -> Scene {
    let spec = cfsrad::bench::simple();
    let mut upper = spec.upper.clone();
    upper.pane = pane;
    let cfsrad::bench::methods::SkySpec::Gensky(sky) = spec.sky else {
        unreachable!("the simple scene has a gensky sky")
    };
    let scene = Scene::new().room(spec.room.clone()).window(upper).sky(sky);
    match extra {
        Some(t) => scene.add_text("cfs_bsdf", t),
        None => scene,
    }
}

/// The simple scene with our mkillum's output for `xml`; the octree and its directory.
fn ours(dir: &Path, xml: &Path) -> (PathBuf, PathBuf) {
    ours_with(dir, xml, Reflection::Layer)
}

/// [`ours`] with the room side's reflection carried as `reflection` says.
fn ours_with(dir: &Path, xml: &Path, reflection: Reflection) -> (PathBuf, PathBuf) {
    let settings = MkillumSettings { samples: 256, lights: true, up: "+Z".into(), extra: vec![] };
    let opts = BuildOptions {
        mkillum: Some(cm::ours()),
        mkillum_options: cfsrad::radiance::RenderOptions { ab: Some(0), ..Default::default() },
        reflection,
    };
    let built = simple_scene(Pane::Cfs { xml: xml.to_path_buf(), settings }, None).build(cb::engine(), dir, &opts).unwrap();
    (built.octree, built.dir)
}

/// The emitter carrying the reflection (mkillum `k=e`), `passes` mkillum passes, the room's
/// light measured at `-ab ab -ad ad` (no ambient cache).
fn emitter(ab: u32, ad: u32, passes: usize) -> Reflection {
    let options = cfsrad::radiance::RenderOptions { ab: Some(ab), ad: Some(ad), as_: Some(0), aa: Some(0.0), lw: Some(1e-5), ..Default::default() };
    Reflection::Emitter { options: Box::new(options), passes }
}

/// What the emitter carrying the reflection adds, exactly, after one pass: the room without
/// the reflection lights the window's room side with Ē0 (its mean over the window); the
/// window then adds ρĒ0/π to its uniform radiance L, and the room's light grows by that
/// share, ρĒ0/(πL), everywhere (the room is linear). Returns (share in %, Ē0, L).
fn exact_one_pass_share(xml: &Path, rho: f64, h: f64) -> (f64, f64, f64) {
    let spec = cfsrad::bench::simple();
    let m = cfsrad::reference::direct::front_matrix(xml).unwrap();
    let em = emitters(cb::engine(), &spec, &m).unwrap();
    let sol = solve_room(&spec, &em, h).unwrap();
    let w = &spec.upper;
    let (nx, nz) = (16, 8);
    let e0 = (0..nx * nz)
        .map(|k| {
            let (i, j) = ((k % nx) as f64 + 0.5, (k / nx) as f64 + 0.5);
            sol.irradiance([w.x0 + (w.x1 - w.x0) * i / nx as f64, 0.001, w.z0 + (w.z1 - w.z0) * j / nz as f64], [0.0, 1.0, 0.0])
        })
        .sum::<f64>()
        / (nx * nz) as f64;
    let l = em[0].radiance([0.0, 1.0, 0.0]);
    (100.0 * rho * e0 / (std::f64::consts::PI * l), e0, l)
}

/// The simple scene with Radiance's BSDF material over the opening (as the bench builds it).
fn bsdf_material(dir: &Path, xml: &Path) -> (PathBuf, PathBuf) {
    let text = cfsrad::bench::methods::bsdf_pane_text(&cfsrad::bench::simple().upper, xml, 0.0);
    let built = simple_scene(Pane::Open, Some(&text)).build(cb::engine(), dir, &BuildOptions::default()).unwrap();
    (built.octree, built.dir)
}

/// The exact irradiance at the sensors, the window reflecting `rho` (Lambertian).
fn exact(xml: &Path, rho: f64, h: f64) -> Vec<f64> {
    let spec = cfsrad::bench::simple();
    let m = cfsrad::reference::direct::front_matrix(xml).unwrap();
    let em = emitters(cb::engine(), &spec, &m).unwrap();
    let sol = if rho > 0.0 {
        let mut room = BoxRoom::from_scene(&spec.room, std::slice::from_ref(&spec.upper));
        room.opening_reflectance = vec![rho];
        radiosity::solve(&room, &em, h, 1e-3).unwrap()
    } else {
        solve_room(&spec, &em, h).unwrap()
    };
    sensors().iter().map(|(p, n)| sol.irradiance(*p, *n)).collect()
}

/// rtrace -I at the sensors (`RUNS=N`: the mean of N uncorrelated runs) and its CPU seconds.
fn render(dir: &Path, oct: &Path, ab: &str, ad: &str) -> (Vec<f64>, f64) {
    cm::irradiance_runs(dir, oct, &sensors(), &["-ab", ab, "-ad", ad, "-as", "0", "-aa", "0", "-lw", "1e-5"])
}

/// rpict's CPU seconds for the demo's view at the bench's user setting `k` (0 cheap, 1 user),
/// 96 px.
fn picture_cpu(dir: &Path, oct: &Path, k: usize) -> f64 {
    let (_, o) = cfsrad::bench::pictures::user_settings().remove(k);
    let r = cfsrad::radiance::rpict::Rpict::new(oct, cfsrad::demo::view(), 96, 96).options(o);
    let t = cfsrad::cputime::cpu_seconds();
    let mut c = std::process::Command::new(cb::engine().program("rpict"));
    c.args(r.args()).current_dir(dir).env("RAYPATH", cm::raypath()).stdout(std::process::Stdio::null());
    assert!(c.status().unwrap().success());
    cfsrad::cputime::cpu_seconds() - t
}

/// The CFS with a `Reflection Back` block of `rho` and the same CFS without it, in `d`.
fn cfs_pair(d: &Path, rho: f64) -> (PathBuf, PathBuf) {
    let (with, without) = (d.join("with.xml"), d.join("without.xml"));
    write_cfs(&with, Some(rho));
    write_cfs(&without, None);
    (with, without)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn rows(v: &[f64]) -> Vec<f64> {
    v.chunks(5).map(mean).collect()
}

#[test]
#[ignore]
fn study() {
    let env = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.into());
    let (ab, ad) = (env("AB", "8"), env("AD", "2048"));
    let rho: f64 = env("RHO", "0.45").parse().unwrap();
    let h: f64 = env("H", "0.25").parse().unwrap();
    let d = tempfile::tempdir().unwrap();
    let (with, without) = cfs_pair(d.path(), rho);
    for (label, xml, r) in [("with the block", &with, rho), ("without", &without, 0.0)] {
        let e = exact(&without, r, h);
        let (oct, dir) = ours(&d.path().join(format!("s{r}")), xml);
        let (o, t) = render(&dir, &oct, &ab, &ad);
        eprintln!("{label}: exact mean {:.4} rows {:.4?}", mean(&e), rows(&e));
        eprintln!("{label}: ours  mean {:.4} rows {:.4?} ({t:.1} s CPU, -ab {ab} -ad {ad})", mean(&o), rows(&o));
        let rel: Vec<f64> = rows(&o).iter().zip(rows(&e)).map(|(a, b)| 100.0 * (a / b - 1.0)).collect();
        eprintln!("{label}: ours/exact − 1: mean {:+.2} %, rows {:+.2?} %", 100.0 * (mean(&o) / mean(&e) - 1.0), rel);
        if let (true, Ok(p)) = (r > 0.0, std::env::var("EMITTER")) {
            let (ea, ed) = (env("EMITTER_AB", &ab).parse().unwrap(), env("EMITTER_AD", &ad).parse().unwrap());
            let (oct, dir) = ours_with(&d.path().join("emitter"), xml, emitter(ea, ed, p.parse().unwrap()));
            let (o, t) = render(&dir, &oct, &ab, &ad);
            let (share, e0, l) = exact_one_pass_share(&without, rho, h);
            let note = std::fs::read_to_string(dir.join("upper_illum.rad")).unwrap();
            eprintln!("{}", note.lines().find(|l| l.starts_with("# k=e")).unwrap_or("no k=e note"));
            if let Ok(k) = std::env::var("PICT") {
                eprintln!("emitter: rpict {:.1} s CPU (setting {k}, 96 px)", picture_cpu(&dir, &oct, k.parse().unwrap()));
            }
            eprintln!("emitter, {p} passes (room light at -ab {ea} -ad {ed}): mean {:.4} rows {:.4?} ({t:.1} s CPU); exact after one pass: share {share:.2} % (Ē0 {e0:.4}, L {l:.4})", mean(&o), rows(&o));
        }
        if let Ok(k) = std::env::var("PICT") {
            let k: usize = k.parse().unwrap();
            eprintln!("{label}: rpict {:.1} s CPU (setting {k}, 96 px)", picture_cpu(&dir, &oct, k));
            if r > 0.0 {
                // The layer with its reflectance set to 0: what crossing it costs.
                let text = std::fs::read_to_string(dir.join("upper_illum.rad")).unwrap();
                let a = text.find("\n9 ").expect("the layer's reals");
                let b = a + 1 + text[a + 1..].find('\n').unwrap();
                std::fs::write(dir.join("zero_illum.rad"), format!("{}\n9 0 0 0 0 0 0 0 0 0{}", &text[..a], &text[b..])).unwrap();
                let mut files: Vec<&str> = ["sky.rad", "room.rad", "glazing.rad"].into_iter().filter(|f| dir.join(f).exists()).collect();
                files.push("zero_illum.rad");
                let zoct = cm::oconv(&dir, &files, "zero.oct");
                eprintln!("{label}, layer of ρ 0: rpict {:.1} s CPU", picture_cpu(&dir, &zoct, k));
            }
        }
        if std::env::var("BSDF").is_ok_and(|v| v == "1") {
            let (oct, dir) = bsdf_material(&d.path().join(format!("b{r}")), xml);
            let ab1 = (ab.parse::<u32>().unwrap() + 1).to_string();
            let (b, t) = render(&dir, &oct, &ab1, &env("AD_BSDF", &ad));
            eprintln!("{label}: BSDF material mean {:.4} rows {:.4?} ({t:.1} s CPU, -ab {ab1})", mean(&b), rows(&b));
        }
    }
}

/// The reflection's share of the work-plane light, ours against the exact answer: (with the
/// `Reflection Back` block) / (without) − 1, in the mean and per row. The ratio takes out what
/// the two already differ by without any reflection (+2 % here, the far rows +3–4 %: the
/// renderer judges a source partition's cosine at its centre, docs/pictures.md), so what is
/// left is the layer's. Measured (`-ab 8 -aa 0`): the exact answer adds 3.42 % (every row
/// 3.40–3.44 %); ours at `-ad 8192` 3.27 % (rows within 0.35 points), 3.37 % with three
/// sensors a row instead of five; at `-ad 2048`, eight `-u+` runs averaged, 3.14 %; at `-ad
/// 4096` one row strays 1.4 points. A layer reflecting 20 % too little would add 2.7 %.
#[test]
fn the_layer_adds_the_exact_answers_reflection_in_a_lit_room() {
    let d = tempfile::tempdir().unwrap();
    let (with, without) = cfs_pair(d.path(), 0.45);
    let e_with = exact(&without, 0.45, 0.25);
    let e_without = exact(&without, 0.0, 0.25);
    let (oct, dir) = ours(&d.path().join("with"), &with);
    let (o_with, _) = render(&dir, &oct, "8", "8192");
    let (oct, dir) = ours(&d.path().join("without"), &without);
    let (o_without, _) = render(&dir, &oct, "8", "8192");
    let gain = |a: &[f64], b: &[f64]| 100.0 * (mean(a) / mean(b) - 1.0);
    let (exact_gain, our_gain) = (gain(&e_with, &e_without), gain(&o_with, &o_without));
    let row_gain = |a: &[f64], b: &[f64]| rows(a).iter().zip(rows(b)).map(|(x, y)| 100.0 * (x / y - 1.0)).collect::<Vec<_>>();
    let (er, or) = (row_gain(&e_with, &e_without), row_gain(&o_with, &o_without));
    eprintln!("reflection adds: exact {exact_gain:.2} % (rows {er:.2?}), ours {our_gain:.2} % (rows {or:.2?})");
    assert!(exact_gain > 3.0, "the exact answer's reflection is worth {exact_gain:.2} % here, not a negligible check");
    assert!((our_gain - exact_gain).abs() < 0.3, "mean: ours adds {our_gain:.2} %, the exact answer {exact_gain:.2} %");
    for (k, (o, e)) in or.iter().zip(&er).enumerate() {
        assert!((o - e).abs() < 0.6, "row {k}: ours adds {o:.2} %, the exact answer {e:.2} %");
    }
}

/// The emitter carrying the reflection (`Reflection::Emitter`, mkillum `k=e` in a second
/// pass) adds what the exact answer says one pass adds: the room without the reflection
/// lights the window's room side with Ē0, the window adds ρĒ0/π to its radiance L, and the
/// room's light grows by ρĒ0/(πL) everywhere. Measured (`-ab 8 -ad 8192` renders, the room's
/// light at `-ab 8 -ad 256`): exact 3.32 % (Ē0 1.285, L 5.551), ours 3.20 % (E 1.242), the
/// same in every row (the room is linear); with all the bounces the exact answer adds 3.42 %,
/// a third pass (`EMITTER=3 ... study`) 3.30 %. A pass that measured no light would add 0 %.
#[test]
fn the_emitter_carries_the_exact_answers_first_pass_reflection() {
    let d = tempfile::tempdir().unwrap();
    let (with, without) = cfs_pair(d.path(), 0.45);
    let (share, e0, l) = exact_one_pass_share(&without, 0.45, 0.25);
    let (oct, dir) = ours_with(&d.path().join("emitter"), &with, emitter(8, 256, 2));
    let (o_with, _) = render(&dir, &oct, "8", "8192");
    let note = std::fs::read_to_string(dir.join("upper_illum.rad")).unwrap();
    assert!(!note.contains(".refl"), "k=e writes no layer");
    assert!(note.contains("\n# k=e: "), "the second pass carried the reflection:\n{note}");
    let (oct, dir) = ours(&d.path().join("without"), &without);
    let (o_without, _) = render(&dir, &oct, "8", "8192");
    let ours_share = 100.0 * (mean(&o_with) / mean(&o_without) - 1.0);
    let rows_share: Vec<f64> = rows(&o_with).iter().zip(rows(&o_without)).map(|(a, b)| 100.0 * (a / b - 1.0)).collect();
    eprintln!("one pass adds: exact {share:.2} % (Ē0 {e0:.4}, L {l:.4}), ours {ours_share:.2} % (rows {rows_share:.2?})");
    eprintln!("{}", note.lines().find(|l| l.starts_with("# k=e")).unwrap_or("no k=e note"));
    assert!((ours_share - share).abs() < 0.3, "ours adds {ours_share:.2} %, the exact answer after one pass {share:.2} %");
    for (k, r) in rows_share.iter().enumerate() {
        assert!((r - share).abs() < 0.5, "row {k}: ours adds {r:.2} %, the exact answer after one pass {share:.2} % everywhere");
    }
}
