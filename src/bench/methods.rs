//! The methods compared: Radiance's `BSDF` material, cfsrad's mkillum in several bases, and
//! today's upstream workaround; each builds a scene and computes work-plane illuminance (and
//! optionally a picture), timed step by step.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use super::metrics::{Cost, measure};
use crate::engine::Engine;
use crate::iea21::OutputBasis;
use crate::picture::{self, Picture};
use crate::radiance::RenderOptions;
use crate::radiance::gensky::Gensky;
use crate::radiance::rtrace::{Ray, Rtrace};
use crate::scene::{BuildOptions, Built, Grid, MkillumSettings, Pane, Room, Scene, Window};

/// A method of bringing the CFS's light into the room.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Radiance's `BSDF` material on the window (rtrace sweeps -ad; one bounce more than
    /// the mkillum scenes: light through it needs a bounce to arrive).
    BsdfMaterial,
    /// cfsrad's mkillum with the sample in this basis; `interp` = `x=i`; `cell_mean` = the
    /// cell-mean output `r=c` (docs/mkillum-output.md), else the plain polygon `r=p`.
    Mkillum { basis: OutputBasis, interp: bool, cell_mean: bool },
    /// Upstream's workaround: a `BSDF`-material pane 5 mm outside a void surface given to
    /// upstream mkillum with an integer `d=` (its own direction grid).
    Workaround { directions: u32 },
    /// The CFS left out (façade closed there): what `auto` does with a window that passes a
    /// negligible share of the light.
    Closed,
}

impl Method {
    pub fn key(&self) -> String {
        match self {
            Method::BsdfMaterial => "bsdf-material".into(),
            Method::Mkillum { basis, interp, cell_mean } => format!(
                "mkillum-{}{}{}",
                basis_key(*basis),
                if *interp { "-xi" } else { "" },
                if *cell_mean { "-rc" } else { "" }
            ),
            Method::Workaround { .. } => "upstream-workaround".into(),
            Method::Closed => "cfs-left-out".into(),
        }
    }
    /// mkillum's output form: `p` (one plain polygon) or `c` (cell-mean, `r=c`); None for
    /// the methods whose window is no mkillum output of ours.
    pub fn output(&self) -> Option<&'static str> {
        match self {
            Method::Mkillum { cell_mean, .. } => Some(if *cell_mean { "c" } else { "p" }),
            _ => None,
        }
    }
    /// The transmission block of the bench's sample files this method computes from. The
    /// samples carry only `Transmission Front`, so every method reads that one; given both
    /// blocks the BSDF material (and the workaround's pane) would compute from
    /// `Transmission Back` (findings.md), mkillum from Front (`w=a`).
    pub fn block(&self) -> Option<&'static str> {
        match self {
            Method::Closed => None,
            _ => Some("transmission-front"),
        }
    }
    pub fn label(&self) -> String {
        match self {
            Method::BsdfMaterial => "BSDF material (rtrace)".into(),
            Method::Mkillum { basis, interp, cell_mean } => format!(
                "mkillum {}{}{}",
                basis_label(*basis),
                if *interp { ", sun interpolated (x=i)" } else { "" },
                if *cell_mean { ", cell-mean output (r=c)" } else { "" }
            ),
            Method::Workaround { directions } => {
                format!("upstream mkillum d={directions} behind a BSDF-material pane")
            }
            Method::Closed => "CFS left out".into(),
        }
    }
}

pub fn basis_key(b: OutputBasis) -> &'static str {
    match b {
        OutputBasis::Epfl => "epfl",
        OutputBasis::Tregenza => "tregenza",
        OutputBasis::KlemsFull => "klems",
    }
}

pub fn basis_label(b: OutputBasis) -> &'static str {
    match b {
        OutputBasis::Epfl => "EPFL 145×1297",
        OutputBasis::Tregenza => "EPFL/Tregenza 145×145",
        OutputBasis::KlemsFull => "Klems Full 145×145 (rebinned)",
    }
}

/// One scene of the study.
#[derive(Debug, Clone)]
pub struct SceneSpec {
    pub key: &'static str,
    pub label: String,
    pub room: Room,
    /// The lower window (clear double glazing), if any.
    pub lower: Option<Window>,
    /// Where the CFS goes (its pane is replaced per method).
    pub upper: Window,
    pub sky: SkySpec,
    /// The CFS is the only opening: the BSDF material then gets one ambient bounce more
    /// than the mkillum scenes (light through it needs a bounce to arrive at all). With other
    /// openings (the office's lower glazing, most of the light) every method gets the same
    /// -ab, so that the light through the glass is computed alike.
    pub cfs_only: bool,
}

impl SceneSpec {
    /// Ambient bounces of the BSDF-material scene for `ab` of the mkillum scenes.
    pub fn bsdf_ab(&self, ab: u32) -> u32 {
        if self.cfs_only { ab + 1 } else { ab }
    }
}

/// The sky of a scene: gensky's (with sky and ground glows), or scene text of its own.
#[derive(Debug, Clone)]
pub enum SkySpec {
    Gensky(Gensky),
    Text(String),
}

/// Settings of one run of a method.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// mkillum `s=` (None for the BSDF material).
    pub samples: Option<u32>,
    /// rtrace -ad for the work-plane grid.
    pub ad: u32,
}

impl Setting {
    pub fn label(&self) -> String {
        match self.samples {
            Some(s) => format!("s={s} -ad {}", self.ad),
            None => format!("-ad {}", self.ad),
        }
    }
}

/// What a method needs from the study.
pub struct Ctx<'a> {
    pub engine: &'a Engine,
    pub mkillum: PathBuf,
    /// The sample in each basis (XML files).
    pub xml: Vec<(OutputBasis, PathBuf)>,
    pub work: PathBuf,
    /// mkillum-scene ambient bounces (the BSDF-material scene gets one more).
    pub ab: u32,
}

impl Ctx<'_> {
    pub fn xml(&self, b: OutputBasis) -> anyhow::Result<&Path> {
        self.xml
            .iter()
            .find(|x| x.0 == b)
            .map(|x| x.1.as_path())
            .with_context(|| format!("no XML for basis {}", basis_key(b)))
    }
}

/// Grid options: no ambient cache (sensor points), correlated sampling (`-u-`: a rerun gives
/// the same numbers; independent streams come from `illuminance`'s `seed`).
pub fn grid_options(ab: u32, ad: u32) -> RenderOptions {
    RenderOptions {
        ab: Some(ab),
        ad: Some(ad),
        as_: Some(0),
        aa: Some(0.0),
        lw: Some(1e-6),
        uncorrelated: Some(false),
        ..Default::default()
    }
}

/// Picture options: ambient cache on, `-u-` (independent pictures differ by `-pj`).
pub fn render_options(ab: u32, ad: u32) -> RenderOptions {
    RenderOptions {
        ab: Some(ab),
        ad: Some(ad),
        as_: Some(ad / 4),
        aa: Some(0.1),
        ar: Some(64),
        lw: Some(1e-5),
        uncorrelated: Some(false),
        ..Default::default()
    }
}

/// The work-plane grid of a scene.
pub fn grid(spec: &SceneSpec, spacing: f64) -> Grid {
    Grid::work_plane(&spec.room, 0.8, spacing, 0.5)
}

fn scene_with(spec: &SceneSpec, upper: Option<Pane>) -> Scene {
    let mut s = Scene::new().room(spec.room.clone());
    if let Some(l) = &spec.lower {
        s = s.window(l.clone());
    }
    if let Some(p) = upper {
        let mut u = spec.upper.clone();
        u.pane = p;
        s = s.window(u);
    }
    match &spec.sky {
        SkySpec::Gensky(g) => s.sky(g.clone()),
        SkySpec::Text(t) => s.add_text("sky", t),
    }
}

/// A `BSDF`-material polygon over the window, `offset` metres along −y (outside).
pub fn bsdf_pane_text(w: &Window, xml: &Path, offset: f64) -> String {
    let mut s = format!(
        "# the CFS as Radiance's BSDF material\nvoid BSDF cfs_bsdf\n6 0 {} 0 0 1 .\n0\n0\n\ncfs_bsdf polygon {}_bsdf\n0\n0\n12\n",
        xml.display(),
        w.name
    );
    for v in w.vertices() {
        let _ = writeln!(s, "  {} {} {}", v[0], v[1] - offset, v[2]);
    }
    s
}

/// A built scene ready for rtrace/rpict, and what building it cost.
pub struct Prepared {
    pub built: Built,
    pub cost: Cost,
    /// Ambient bounces the grid and picture calculations use with this scene.
    pub ab: u32,
}

/// Builds the scene of `method` (mkillum included) in `dir`.
pub fn prepare(
    ctx: &Ctx,
    spec: &SceneSpec,
    method: &Method,
    samples: Option<u32>,
    dir: &Path,
) -> anyhow::Result<Prepared> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("cannot clear {}", dir.display()))?;
    }
    let engine = ctx.engine;
    match method {
        Method::BsdfMaterial => {
            let xml = ctx.xml(OutputBasis::Epfl)?.to_path_buf();
            let scene = scene_with(spec, Some(Pane::Open))
                .add_text("cfs_bsdf", &bsdf_pane_text(&spec.upper, &xml, 0.0));
            let (built, cost) = measure(|| scene.build(engine, dir, &BuildOptions::default()))?;
            Ok(Prepared { built, cost, ab: spec.bsdf_ab(ctx.ab) })
        }
        Method::Mkillum { basis, interp, cell_mean } => {
            let mut extra = Vec::new();
            if *interp {
                extra.push("x=i".into());
            }
            if *cell_mean {
                extra.push("r=c".into());
            }
            let settings = MkillumSettings { samples: samples.unwrap_or(1000), lights: true, up: "+Z".into(), extra };
            let scene = scene_with(
                spec,
                Some(Pane::Cfs { xml: ctx.xml(*basis)?.to_path_buf(), settings }),
            );
            let bo = BuildOptions {
                mkillum: Some(ctx.mkillum.clone()),
                // Outside the window there are only the sky and ground glows: rays see them
                // without ambient bounces.
                mkillum_options: RenderOptions { ab: Some(0), ..Default::default() },
                ..Default::default()
            };
            let (built, cost) = measure(|| scene.build(engine, dir, &bo))?;
            Ok(Prepared { built, cost, ab: ctx.ab })
        }
        Method::Workaround { directions } => {
            let xml = ctx.xml(OutputBasis::Epfl)?.to_path_buf();
            let s = samples.unwrap_or(32);
            let (built, cost) = measure(|| -> anyhow::Result<Built> {
                let scene = scene_with(spec, Some(Pane::Open))
                    .add_text("cfs_bsdf", &bsdf_pane_text(&spec.upper, &xml, 0.005));
                let base = scene.build(engine, dir, &BuildOptions::default())?;
                workaround_mkillum(engine, &base, &spec.upper, *directions, s)
            })?;
            Ok(Prepared { built, cost, ab: ctx.ab })
        }
        Method::Closed => {
            let scene = scene_with(spec, None);
            let (built, cost) = measure(|| scene.build(engine, dir, &BuildOptions::default()))?;
            Ok(Prepared { built, cost, ab: ctx.ab })
        }
    }
}

/// Upstream mkillum on a void polygon with the BSDF pane behind it; the rays it sends out
/// pass the pane, whose diffuse part needs one ambient bounce (`-ab 1`).
fn workaround_mkillum(
    engine: &Engine,
    base: &Built,
    w: &Window,
    directions: u32,
    samples: u32,
) -> anyhow::Result<Built> {
    let dir = &base.dir;
    let wdir = dir.join("mkillum_upstream");
    std::fs::create_dir_all(&wdir)?;
    let mut input = format!("#@mkillum i=void c=d d={directions} s={samples} l+\nvoid polygon {}\n0\n0\n12\n", w.name);
    for v in w.vertices() {
        let _ = writeln!(input, "  {} {} {}", v[0], v[1], v[2]);
    }
    let mut c = engine.command("mkillum");
    // -u-: upstream's default -u+ seeds from the clock; a rerun must give the same output.
    c.args(["-ab", "1", "-ad", "128", "-as", "0", "-aa", "0", "-lw", "1e-4", "-u-"])
        .arg(&base.octree)
        .current_dir(&wdir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let mut child = c.spawn().context("cannot run upstream mkillum")?;
    {
        use std::io::Write;
        let mut si = child.stdin.take().expect("piped");
        si.write_all(input.as_bytes())?;
    }
    let out = child.wait_with_output()?;
    if !out.status.success() {
        bail!(
            "upstream mkillum failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8(out.stdout).context("upstream mkillum wrote no text")?;
    let illum = dir.join(format!("{}_illum.rad", w.name));
    crate::fsutil::write_bytes_atomic(&illum, text.as_bytes())?;
    let mut oc = crate::radiance::oconv::Oconv::new().cwd(dir).search(&wdir);
    for f in ["sky.rad", "room.rad", "glazing.rad", "cfs_bsdf.rad"] {
        if dir.join(f).is_file() {
            oc = oc.input(dir.join(f));
        }
    }
    let oct = dir.join("lit.oct");
    oc.input(&illum).build(engine, &oct)?;
    Ok(Built {
        dir: dir.clone(),
        octree: oct,
        sky: base.sky.clone(),
        search: vec![wdir],
        timings: base.timings.clone(),
        mkillum_log: vec![(w.name.clone(), String::from_utf8_lossy(&out.stderr).into_owned())],
    })
}

/// Illuminance (lux) at the grid's sensors. `seed` > 0 sends that many dummy rays first, so
/// that the random stream of an otherwise identical run differs (upstream rtrace has no seed
/// option; under `-u-` a run repeats exactly and the dummy rays shift its sample index).
pub fn illuminance(
    engine: &Engine,
    built: &Built,
    grid: &Grid,
    opts: &RenderOptions,
    seed: usize,
) -> anyhow::Result<Vec<f64>> {
    let pts = grid.points();
    let mut rays: Vec<Ray> = (0..seed * 7)
        .map(|_| Ray::new(pts[0], grid.normal))
        .collect();
    rays.extend(pts.iter().map(|&p| Ray::new(p, grid.normal)));
    let mut rt = Rtrace::new(&built.octree)
        .options(opts.clone())
        .irradiance(true)
        .cwd(&built.dir);
    for s in &built.search {
        rt = rt.search(s.clone());
    }
    let v = rt.run(engine, &rays)?;
    let vals: Vec<f64> = v[seed * 7..]
        .iter()
        .map(|c| picture::luminance64([c[0] as f64, c[1] as f64, c[2] as f64]))
        .collect();
    if vals.iter().any(|x| !x.is_finite()) {
        bail!("rtrace returned a non-finite illuminance");
    }
    Ok(vals)
}

/// Mean luminance (cd/m²) of a rendering of the demo's view.
pub fn render_mean(
    engine: &Engine,
    built: &Built,
    x: u32,
    opts: &RenderOptions,
    out: &Path,
) -> anyhow::Result<(f64, Picture)> {
    let view = crate::demo::view();
    let pic = built.render(engine, &view, x, x * 3 / 4, opts, out)?;
    let l = pic.luminance();
    let m = l.iter().map(|v| *v as f64).sum::<f64>() / l.len().max(1) as f64;
    Ok((m, pic))
}
