//! The annual method cut into stages with explicit inputs and outputs, so that each can run
//! on its own (and later as a job of a plan): the shared skies and suns, the room's
//! octrees, the sensor runs (V of every CFS window and the plain glazing's C in one
//! rcontrib), each CFS window's D and sun shadowing, each variant's T (the only stage that
//! reads the CFS data), and the time step of one grid.

use std::ops::Range;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Context;

use super::cfs::Cfs;
use super::dc::{self, CfsWindow, Mat, Receiver};
use super::sky::{self, Sun};
use super::timestep::{hcat, product, vcat};
use super::weather::Weather;
use super::{Settings, add, scale, threephase, view, write};
use crate::basis::{Basis, KLEMS_FULL, standard};
use crate::engine::Engine;
use crate::model::{Model, Window, panes};

/// What every stage shares: the engine, the model, the work directory and the settings;
/// `runs` counts the ray-tracing runs of the matrices (rcontrib, rfluxmtx).
pub struct Ctx<'a> {
    pub engine: &'a Engine,
    pub model: &'a Model,
    pub work: PathBuf,
    pub st: Settings,
    /// Every grid's sensors, grid after grid.
    pub sensors: Vec<[f64; 6]>,
    pub grids: Vec<(String, Range<usize>)>,
    /// How far outside a CFS window rays toward the sky start (5 mm, in model units).
    pub offset: f64,
    pub runs: AtomicUsize,
}

impl Ctx<'_> {
    fn ran(&self, n: usize) {
        self.runs.fetch_add(n, Ordering::Relaxed);
    }
    /// The ray-tracing runs counted so far.
    pub fn runs(&self) -> usize {
        self.runs.load(Ordering::Relaxed)
    }
    pub fn cfs_windows(&self) -> Vec<&Window> {
        self.model.cfs_windows().collect()
    }
}

/// The shared skies: gendaymtx's sky without the sun (`s`), the sun alone over its patches
/// (`d`), patch × hour; and each hour's sun at its true position in the model's axes.
pub struct Skies {
    pub s: Mat,
    pub d: Mat,
    pub suns: Vec<Option<Sun>>,
}

impl Skies {
    /// The directions toward the suns that are up, in hour order.
    pub fn sun_dirs(&self) -> Vec<[f64; 3]> {
        self.suns.iter().flatten().map(|s| s.dir).collect()
    }
}

/// Stage 1: skies and suns (the sky turned by the site's rotation; written to `work`).
pub fn skies(ctx: &Ctx, w: &Weather) -> anyhow::Result<Skies> {
    let nh = w.hours.len();
    let wea = ctx.work.join("weather.wea");
    write(&wea, &super::weather::wea_text(w))?;
    let rot = ctx.model.site.rotation;
    let s = sky::gendaymtx_rotated(ctx.engine, &wea, ctx.st.mf, Some("-s"), nh, rot)?;
    let (d, suns) = sky::sun_matrix_and_suns(ctx.engine, &wea, ctx.st.mf, w, rot, &ctx.work)?;
    let (np, to_mat) = (s.patches, |v: Vec<f32>| Mat { rows: s.patches, cols: nh, v });
    let skies = Skies { s: to_mat(s.values), d: Mat { rows: np, cols: nh, v: d.values }, suns };
    threephase::write_matrix(&ctx.work.join("sky_s.mtx"), &skies.s)?;
    threephase::write_matrix(&ctx.work.join("sky_d.mtx"), &skies.d)?;
    Ok(skies)
}

/// The octrees of the sensor runs: `dc` has each CFS opening as its own glow
/// (`dc::glow_name(k)`) and the sky as `skyglow`; `closed` has the CFS openings black.
pub struct Octrees {
    pub dc: PathBuf,
    pub closed: PathBuf,
}

/// The CFS openings as black surfaces (the room with no light through them).
pub fn closed_text(windows: &[&Window]) -> String {
    let mut s = String::from("void plastic cfs_black\n0\n0\n5 0 0 0 0 0\n\n");
    for (k, w) in windows.iter().enumerate() {
        s += &panes::panes_text(w, "cfs_black", &format!("cfs_closed{k}"));
    }
    s
}

/// The CFS openings as glows of radiance 1, one modifier per window.
pub fn glows_text(windows: &[&Window]) -> String {
    let mut s = String::new();
    for (k, w) in windows.iter().enumerate() {
        let g = dc::glow_name(k);
        s += &format!("void glow {g}\n0\n0\n4 1 1 1 0\n\n{}", panes::panes_text(w, &g, &format!("cfs_window{k}")));
    }
    s
}

/// Stage 2: the octrees (run in the model's directory, so that its relative paths hold).
pub fn octrees(ctx: &Ctx) -> anyhow::Result<Octrees> {
    let wins = ctx.cfs_windows();
    let sky = super::SKY_GLOW;
    write(&ctx.work.join("dc.rad"), &format!("{}\n{sky}", glows_text(&wins)))?;
    write(&ctx.work.join("closed.rad"), &format!("{}\n{sky}", closed_text(&wins)))?;
    let mut out = Vec::new();
    for name in ["dc", "closed"] {
        let oct = ctx.work.join(format!("{name}.oct"));
        let mut o = crate::radiance::oconv::Oconv::new().cwd(&ctx.model.root);
        for f in ctx.model.scene_files() {
            o = o.input(f);
        }
        o.input(ctx.work.join(format!("{name}.rad"))).build(ctx.engine, &oct).with_context(|| format!("oconv of the model ({name}.oct)"))?;
        out.push(oct);
    }
    Ok(Octrees { closed: out.pop().unwrap_or_default(), dc: out.pop().unwrap_or_default() })
}

/// The sensor runs' results: the plain glazing's coefficients at `ab` (`c`), at `v_ab`
/// (`c_v`, the sun's through the glazing smeared), direct only (`c_dir`), its interreflected
/// sun coefficients (`c_ind`), the sun straight through it (`plain_sun`, sensor × hour); and
/// per CFS window V at `v_ab`, V direct-only in its own rows and in Klems Full.
pub struct SensorRuns {
    pub c: Mat,
    pub c_v: Mat,
    pub c_dir: Mat,
    pub c_ind: Mat,
    pub plain_sun: Mat,
    pub v: Vec<Mat>,
    pub v_dir: Vec<Mat>,
    pub v_dir_k: Vec<Mat>,
}

fn receivers<'a>(bases: &[&'a Basis], frames: &[dc::Frame]) -> Vec<Receiver<'a>> {
    (0..bases.len()).map(|k| Receiver { modifier: dc::glow_name(k), rows: bases[k], frame: frames[k] }).collect()
}

/// The sensors of each sensor run: blocks of `Settings::sensor_block` in grid order (a
/// plan's job array has one chunk per block). Each block is its own rcontrib/rtrace runs
/// with `-u-` streams that start at its first sensor, so the blocks are part of the method:
/// the one-process run uses the same ones and gives the same numbers.
pub fn sensor_blocks(n: usize, block: usize) -> Vec<Range<usize>> {
    let b = block.max(1);
    (0..n.div_ceil(b)).map(|i| i * b..((i + 1) * b).min(n)).collect()
}

/// Stage 3: every sensor run of the sensors `block`, all CFS windows at once (`rows[k]`:
/// window k's outgoing basis); every matrix has the block's sensors as rows.
pub fn sensor_runs(ctx: &Ctx, oct: &Octrees, rows: &[&Basis], skies: &Skies, block: Range<usize>) -> anyhow::Result<SensorRuns> {
    let mut r = sensor_views(ctx, oct, rows, block.clone())?;
    r.plain_sun = plain_sun(ctx, oct, skies, block)?;
    Ok(r)
}

/// The part of stage 3 that needs no sun (all of it but `plain_sun`, left empty), so that it
/// can run beside stage 1.
pub fn sensor_views(ctx: &Ctx, oct: &Octrees, rows: &[&Basis], block: Range<usize>) -> anyhow::Result<SensorRuns> {
    let (e, st, sen) = (ctx.engine, &ctx.st, &ctx.sensors[block]);
    let wins = ctx.cfs_windows();
    let frames: Vec<dc::Frame> = wins.iter().map(|w| w.frame().context("a CFS window without a BSDF frame")).collect::<anyhow::Result<_>>()?;
    let ours = receivers(rows, &frames);
    let kl = standard(KLEMS_FULL);
    let viewed: Vec<view::Viewed> = wins.iter().zip(rows).zip(&frames).map(|((w, r), f)| view::Viewed { window: w, frame: *f, bases: vec![*r, &kl] }).collect();
    let bins = dc::receiver_args(&ctx.work, &ours)?;
    let nos: Vec<usize> = rows.iter().map(|r| r.len()).collect();
    let (k, cwd, dcoct) = (st.ad as usize, &ctx.work, &oct.dc);
    // Independent runs, each deterministic (-u-, its own rays), side by side on the cores:
    // the plain glazing's sky coefficients at `-ab ab` (the truth's sky is a glow too); V's
    // direct view by area (own rows and Klems Full, for five-phase); the reflected part in
    // two halves of the explicit rays (which also give the plain glazing's sky split).
    // rcontrib: the -I+ run, and two per half of the explicit rays.
    ctx.ran(5);
    let (sm, direct, halves) = std::thread::scope(|sc| {
        let sm = sc.spawn(|| dc::sensor_matrices(e, dcoct, cwd, sen, &[], st.mf, st.ab, st.ad));
        let direct = sc.spawn(|| view::direct_view(e, dcoct, cwd, sen, &viewed, k));
        let half = |seed: u64| {
            let (bins, nos) = (&bins, &nos);
            move || view::reflected(e, dcoct, cwd, sen, bins, nos, st.mf, st.v_ab, k.div_ceil(2), seed)
        };
        let (h0, h1) = (sc.spawn(half(23)), sc.spawn(half(24)));
        (joined(sm), joined(direct), [joined(h0), joined(h1)])
    });
    let (sm, mut direct) = (sm?, direct?);
    let [h0, h1] = halves;
    let refl = view::Reflected::mean(h0?, h1?);
    let (mut v, mut v_dir, mut v_dir_k) = (Vec::new(), Vec::new(), Vec::new());
    for (d, r) in direct.iter_mut().zip(&refl.v) {
        let (own, klems) = (d.remove(0), d.remove(0));
        v.push(add(&own, r));
        v_dir.push(own);
        v_dir_k.push(klems);
    }
    // Three-phase's sky through the plain glazing with the sun smeared in it: the truth has
    // that sun as a light source, one reflection more than a glow (`v_ab`).
    let c_v = add(&refl.c_dir, &refl.c_ind);
    let plain_sun = Mat::zeros(sen.len(), 0);
    Ok(SensorRuns { c: sm.sky, c_v, c_dir: refl.c_dir, c_ind: refl.c_ind, plain_sun, v, v_dir, v_dir_k })
}

/// The sun straight through the plain glazing at its true position (exact), sensor × hour;
/// its interreflected part is `c_ind`, with no estimate of the direct view in it.
pub fn plain_sun(ctx: &Ctx, oct: &Octrees, skies: &Skies, block: Range<usize>) -> anyhow::Result<Mat> {
    let sen = &ctx.sensors[block];
    let through = dc::sun_through_glazing(ctx.engine, &oct.closed, &ctx.work, sen, &skies.sun_dirs())?;
    let mut m = Mat::zeros(sen.len(), skies.suns.len());
    for (k, (h, sn)) in skies.suns.iter().enumerate().filter_map(|(h, s)| s.map(|s| (h, s))).enumerate() {
        for s in 0..sen.len() {
            m.set(s, h, through.at(s, k) * sn.normal_irradiance() as f32);
        }
    }
    Ok(m)
}

/// A scoped thread's result (its panic, if any, goes on: it is a bug, not an input error).
fn joined<T>(h: std::thread::ScopedJoinHandle<'_, T>) -> T {
    h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
}

impl SensorRuns {
    /// The blocks' runs, rows stitched in block order.
    pub fn stitch(parts: Vec<SensorRuns>) -> SensorRuns {
        let rows = |f: &dyn Fn(&SensorRuns) -> &Mat| stack(&parts.iter().map(f).collect::<Vec<_>>());
        let per = |f: &dyn Fn(&SensorRuns) -> &Vec<Mat>| (0..f(&parts[0]).len()).map(|k| stack(&parts.iter().map(|p| &f(p)[k]).collect::<Vec<_>>())).collect();
        SensorRuns {
            c: rows(&|p| &p.c),
            c_v: rows(&|p| &p.c_v),
            c_dir: rows(&|p| &p.c_dir),
            c_ind: rows(&|p| &p.c_ind),
            plain_sun: rows(&|p| &p.plain_sun),
            v: per(&|p| &p.v),
            v_dir: per(&|p| &p.v_dir),
            v_dir_k: per(&|p| &p.v_dir_k),
        }
    }
}

/// Matrices of the same columns one under the other (also with no columns: no sun up).
fn stack(parts: &[&Mat]) -> Mat {
    let mut m = Mat { rows: 0, cols: parts[0].cols, v: Vec::new() };
    for p in parts {
        m.rows += p.rows;
        m.v.extend_from_slice(&p.v);
    }
    m
}

/// One CFS window's matrices that do not depend on its CFS data beyond the bases: D in the
/// CFS's incident basis and the unshadowed share of the window per sun (cfsrad and
/// five-phase); three-phase's V and D (rfluxmtx, Klems Full).
pub struct WindowDc {
    pub name: String,
    pub frame: dc::Frame,
    pub d: Mat,
    pub visible: Vec<f64>,
}

pub struct WindowKlems {
    pub v: Mat,
    pub d: Mat,
    pub dir: PathBuf,
}

/// Stage 4a: window `k`'s D (`cols`: its incident basis) and its shadowing by the suns.
pub fn window_dc(ctx: &Ctx, oct: &Octrees, k: usize, cols: &Basis, skies: &Skies) -> anyhow::Result<WindowDc> {
    let (e, st) = (ctx.engine, &ctx.st);
    let w = ctx.cfs_windows()[k];
    let frame = w.frame().with_context(|| format!("window '{}': no BSDF frame", w.name))?;
    let cw = CfsWindow { window: w, frame, offset: ctx.offset };
    ctx.ran(1);
    let d = dc::incident_matrix(e, &oct.dc, &ctx.work, &cw, cols, st.mf, st.d_rays, 7 + k as u64)?;
    let visible = dc::sun_visible(e, &oct.dc, &ctx.work, &cw, &skies.sun_dirs(), 16)?;
    threephase::write_matrix(&ctx.work.join(format!("D_{}.mtx", w.name)), &d)?;
    Ok(WindowDc { name: w.name.clone(), frame, d, visible })
}

/// Stage 4b: window `k`'s three-phase V and D by rfluxmtx.
pub fn window_klems(ctx: &Ctx, k: usize) -> anyhow::Result<WindowKlems> {
    let st = &ctx.st;
    let w = ctx.cfs_windows()[k];
    let dir = ctx.work.join(format!("three-phase-{}", w.name));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    ctx.ran(2);
    let (v, d) = threephase::matrices(ctx.engine, &dir, &ctx.model.root, &ctx.model.scene_files(), w, &ctx.sensors, st.mf, st.v_ab, st.ad, st.d_rays as u32 * 20)?;
    for (n, m) in [("V_klems", &v), ("D_klems", &d)] {
        threephase::write_matrix(&ctx.work.join(format!("{n}_{}.mtx", w.name)), m)?;
    }
    Ok(WindowKlems { v, d, dir })
}

/// One term of a contribution, sensor × hour: a product, or upstream dctimestep's
/// V·T·D·sky with T an XML file (three-phase as practised).
pub enum Term {
    Product(Mat, Mat),
    /// Sensor × hour as it is.
    Add(Mat),
    Dctimestep { dir: PathBuf, v: Mat, xml: PathBuf, d: Mat, sky: Mat },
}

/// A contribution per method (`super::METHODS` order), as terms summed by the time step;
/// `direct`: what the sensors see directly (for ASE), also per method.
pub struct Operands {
    pub total: [Vec<Term>; 3],
    pub direct: [Vec<Term>; 3],
}

/// The plain glazing's part per method: the sky by its coefficients; the sun smeared over
/// its patches (three-phase) or at its true position straight through the glazing plus its
/// interreflected part by coefficients (the others).
pub fn plain_operands(runs: &SensorRuns, skies: &Skies) -> Operands {
    let p = |a: &Mat, b: &Mat| Term::Product(a.clone(), b.clone());
    let exact = || vec![Term::Product(hcat(&[&runs.c, &runs.c_ind]), vcat(&[&skies.s, &skies.d])), Term::Add(runs.plain_sun.clone())];
    Operands {
        total: [exact(), vec![p(&runs.c, &skies.s), p(&runs.c_v, &skies.d)], exact()],
        direct: [vec![Term::Add(runs.plain_sun.clone())], vec![p(&runs.c_dir, &skies.d)], vec![Term::Add(runs.plain_sun.clone())]],
    }
}

/// The time step of one term on the sensors `rows`: sensor × hour.
fn term_rows(ctx: &Ctx, t: &Term, rows: &Range<usize>) -> anyhow::Result<Mat> {
    let slice = |m: &Mat| Mat { rows: rows.len(), cols: m.cols, v: m.v[rows.start * m.cols..rows.end * m.cols].to_vec() };
    match t {
        Term::Add(a) => Ok(slice(a)),
        Term::Product(a, b) => Ok(product(&slice(a), b)),
        Term::Dctimestep { dir, v, xml, d, sky } => threephase::dctimestep(ctx.engine, dir, &slice(v), xml, d, sky),
    }
}

/// Stage 6: the time step of one grid: the sum of the terms, sensor × hour, in lux.
pub fn timestep(ctx: &Ctx, terms: &[Term], rows: &Range<usize>, hours: usize) -> anyhow::Result<Mat> {
    let mut e = Mat::zeros(rows.len(), hours);
    for t in terms {
        e = add(&e, &term_rows(ctx, t, rows)?);
    }
    scale(&mut e, super::EFFICACY);
    Ok(e)
}

/// One variant's T in the bases V and D were made in (rebinned when the variant's differ),
/// and V·T (kept for the sun sweep).
pub struct VariantT {
    pub t: crate::bsdf::Matrix,
    pub vt: Mat,
}

/// Stage 5a: one variant of CFS window `k` for cfsrad: [V·T·D | V·T]·[s; e_sun], the sun
/// spread over the incident patches as mkillum's `x=i`; and its direct view (ASE).
pub fn variant_ours(k: usize, wdc: &WindowDc, runs: &SensorRuns, skies: &Skies, cfs: &Cfs, bases: (&Arc<Basis>, &Arc<Basis>)) -> (Vec<Term>, Vec<Term>, VariantT) {
    let (rows, cols) = bases;
    let m = cfs.matrix();
    let same = m.rows.name() == rows.name() && m.cols.name() == cols.name() && m.nout() == rows.len() && m.ninc() == cols.len();
    let t = if same { m.clone() } else { crate::bsdf::rebin(m, cols.clone(), rows.clone()) };
    let tm = super::t_mat(&t);
    let vt = product(&runs.v[k], &tm);
    let esun = super::sun_columns(&wdc.frame, &t.cols, &skies.suns, &wdc.visible);
    let total = vec![Term::Product(hcat(&[&product(&vt, &wdc.d), &vt]), vcat(&[&skies.s, &esun]))];
    let direct = vec![Term::Product(product(&runs.v_dir[k], &tm), esun)];
    (total, direct, VariantT { t, vt })
}

/// Klems terms of a variant: three-phase's and five-phase's, each with its direct view.
pub struct KlemsTerms {
    pub three: Vec<Term>,
    pub three_dir: Vec<Term>,
    pub five: Vec<Term>,
    pub five_dir: Vec<Term>,
    /// V·T in Klems (the sweep), and T's Klems basis.
    pub vt: Mat,
    pub cols: Arc<Basis>,
}

/// Stage 5b: the variant through three-phase (its Klems Full XML file, dctimestep with the
/// sun smeared over the sky's patches) and five-phase-style (three-phase's sky part without
/// the sun, the sun at its true position in its Klems column through V·T).
#[allow(clippy::too_many_arguments)]
pub fn variant_klems(k: usize, wdc: &WindowDc, wk: &WindowKlems, runs: &SensorRuns, skies: &Skies, cfs: &Cfs, t: &crate::bsdf::Matrix, tag: &str) -> anyhow::Result<KlemsTerms> {
    let xml = wk.dir.join(format!("cfs_klems_full{tag}.xml"));
    let tk = threephase::klems_file(t, &xml, &cfs.file)?;
    let tkm = super::t_mat(&tk);
    let dts = |sky: Mat| Term::Dctimestep { dir: wk.dir.clone(), v: wk.v.clone(), xml: xml.clone(), d: wk.d.clone(), sky };
    let vt_dir_k = product(&runs.v_dir_k[k], &tkm);
    let esun_k = super::sun_columns_patch(&wdc.frame, &tk.cols, &skies.suns, &wdc.visible);
    let vt = product(&wk.v, &tkm);
    Ok(KlemsTerms {
        three: vec![dts(add(&skies.s, &skies.d))],
        three_dir: vec![Term::Product(product(&vt_dir_k, &wk.d), skies.d.clone())],
        five: vec![dts(skies.s.clone()), Term::Product(vt.clone(), esun_k.clone())],
        five_dir: vec![Term::Product(vt_dir_k, esun_k)],
        vt,
        cols: tk.cols.clone(),
    })
}
