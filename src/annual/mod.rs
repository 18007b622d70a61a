//! `cfsrad annual`: a year of daylight through measured CFS data, hour by hour from a
//! weather file, by daylight coefficients through the CFS's own bases with the sun at its
//! true position (`cfsrad`), against upstream three-phase and a five-phase-style method, and
//! against a ray-traced truth (our mkillum + rtrace) for a few check hours.
//!
//! Hourly illuminance (method `cfsrad`), in Radiance units (×179 for lux):
//!
//!   E_h = V·T·(D·s_h + e_sun,h) + C·(s_h + d_h)
//!
//! V: sensor ← window outgoing patch (the matrix's rows); T: the matrix; D: incident patch
//! ← Reinhart sky patch; s_h: gendaymtx's sky without the sun; e_sun,h: the sun's
//! irradiance on the window at its true position, spread over the incident patches as
//! mkillum's `x=i` spreads it, times the unshadowed share of the window; C: the plain
//! glazing's sky coefficients, d_h: gendaymtx's sun over its patches (the plain glazing's sun).
//! See docs/annual.md.

pub mod dc;
pub mod metrics;
pub mod office;
pub mod report;
pub mod sky;
pub mod sweep;
pub mod threephase;
pub mod timestep;
pub mod truth;
pub mod weather;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde_json::{Value, json};

use dc::Mat;
use metrics::Hourly;
use office::Office;
use weather::Weather;

use crate::engine::Engine;

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub weather: PathBuf,
    pub xml: Option<PathBuf>,
    pub quick: bool,
    pub out: PathBuf,
    /// Also time the time step against dctimestep.
    pub bench: bool,
    /// Overrides of the settings (tests).
    pub settings: Option<Settings>,
}

/// The knobs, by `--quick` or not.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Settings {
    /// Reinhart subdivision of the sky.
    pub mf: u32,
    /// Work-plane sensor spacing (m).
    pub spacing: f64,
    /// rcontrib from the sensors: the sky seen through the plain glazing (a glow in the
    /// truth too) at `-ab ab`.
    pub ab: u32,
    /// The same for light the truth has as a `light` source (the CFS's mkillum output, the
    /// sun): V and the plain glazing's sun coefficients. A glow receiver must be hit by an
    /// ambient ray, so `-ab v_ab` holds v_ab − 1 room reflections: v_ab = truth_ab + 1
    /// matches the truth's reflection count (docs/annual.md, "bounce count").
    pub v_ab: u32,
    pub ad: u32,
    /// Rays per incident patch for D.
    pub d_rays: usize,
    /// Check hours: sunny (one per month at most) and overcast.
    pub sunny_checks: usize,
    pub overcast_checks: usize,
    /// Truth: mkillum's s= and rtrace's -ab/-ad.
    pub truth_samples: u32,
    pub truth_ab: u32,
    pub truth_ad: u32,
}

impl Settings {
    /// Bounces: the truth at -ab 6 is within 0.7–1.6 % of -ab 5 on the CFS alone (the
    /// series of room reflections, ρ up to 0.8, has converged); V one deeper (see `v_ab`).
    /// Cost is nearly flat in -ab here (rcontrib's and rtrace's -lw ends the weak paths).
    /// V at -ad 8192 even for --quick: at 2048 its noise alone gave 6–7 % RMS on the sunny
    /// check hours (1.7–2.7 % at 8192, docs/annual.md), for 17 s more CPU.
    pub fn new(quick: bool) -> Settings {
        if quick {
            Settings { mf: 1, spacing: 0.5, ab: 6, v_ab: 7, ad: 8192, d_rays: 200, sunny_checks: 3, overcast_checks: 1, truth_samples: 1000, truth_ab: 6, truth_ad: 1024 }
        } else {
            Settings { mf: 2, spacing: 0.35, ab: 6, v_ab: 7, ad: 8192, d_rays: 1000, sunny_checks: 12, overcast_checks: 2, truth_samples: 4000, truth_ab: 6, truth_ad: 4096 }
        }
    }
}

pub const METHODS: [&str; 3] = ["cfsrad", "three-phase", "five-phase"];

/// Lux from Radiance's visible units.
pub const EFFICACY: f32 = 179.0;

/// One method's year: sensor × hour lux, the direct-sun part for ASE, and timing.
pub struct Year {
    pub lux: Vec<f32>,
    pub direct: Vec<f32>,
    pub wall_s: f64,
    pub cpu_s: f64,
}

fn cpu_seconds() -> f64 {
    // Ours and our finished children's (the upstream programs).
    let mut total = 0.0;
    for who in [libc::RUSAGE_SELF, libc::RUSAGE_CHILDREN] {
        let mut u: libc::rusage = unsafe { std::mem::zeroed() };
        // SAFETY: getrusage fills the struct it is given.
        if unsafe { libc::getrusage(who, &mut u) } == 0 {
            total += u.ru_utime.tv_sec as f64 + u.ru_utime.tv_usec as f64 * 1e-6 + u.ru_stime.tv_sec as f64 + u.ru_stime.tv_usec as f64 * 1e-6;
        }
    }
    total
}

struct Clock {
    wall: Instant,
    cpu: f64,
}

impl Clock {
    fn start() -> Clock {
        Clock { wall: Instant::now(), cpu: cpu_seconds() }
    }
    fn read(&self) -> (f64, f64) {
        (self.wall.elapsed().as_secs_f64(), cpu_seconds() - self.cpu)
    }
}

fn to_mat(rows: usize, cols: usize, v: &[f32]) -> Mat {
    Mat { rows, cols, v: v.to_vec() }
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    crate::fsutil::write_bytes_atomic(path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))
}

/// The sun's irradiance on the incident patches (columns of `cols`), hour by hour:
/// E_n·cos(incidence)·(unshadowed share), spread by mkillum's `x=i` weights.
pub fn sun_columns(cols: &crate::basis::Basis, suns: &[Option<sky::Sun>], visible: &[f64]) -> Mat {
    let f = dc::Frame::FACADE;
    let mut m = Mat::zeros(cols.len(), suns.len());
    let mut k = 0;
    for (h, s) in suns.iter().enumerate() {
        let Some(s) = s else { continue };
        let vis = visible[k];
        k += 1;
        let p = f.to_bsdf([-s.dir[0], -s.dir[1], -s.dir[2]]);
        if p[2] <= 0.0 {
            continue;
        }
        let e = s.normal_irradiance() * p[2] * vis;
        for (i, w) in crate::mkillum::interp::weights(cols, p) {
            m.v[i * suns.len() + h] += (e * w) as f32;
        }
    }
    m
}

/// The sun's irradiance in the single column that holds its direction (patch-constant).
pub fn sun_columns_patch(cols: &crate::basis::Basis, suns: &[Option<sky::Sun>], visible: &[f64]) -> Mat {
    let f = dc::Frame::FACADE;
    let mut m = Mat::zeros(cols.len(), suns.len());
    let mut k = 0;
    for (h, s) in suns.iter().enumerate() {
        let Some(s) = s else { continue };
        let vis = visible[k];
        k += 1;
        let p = f.to_bsdf([-s.dir[0], -s.dir[1], -s.dir[2]]);
        if let (true, Some(i)) = (p[2] > 0.0, cols.patch_of(p)) {
            m.v[i * suns.len() + h] += (s.normal_irradiance() * p[2] * vis) as f32;
        }
    }
    m
}

/// T as an f32 matrix, rows × columns.
fn t_mat(m: &crate::bsdf::Matrix) -> Mat {
    Mat { rows: m.nout(), cols: m.ninc(), v: m.data.iter().map(|&x| x.max(0.0) as f32).collect() }
}

fn scale(m: &mut Mat, k: f32) {
    m.v.iter_mut().for_each(|x| *x *= k);
}

fn add(a: &Mat, b: &Mat) -> Mat {
    Mat { rows: a.rows, cols: a.cols, v: a.v.iter().zip(&b.v).map(|(x, y)| x + y).collect() }
}

/// Runs everything; writes the output contract into `opts.out`; returns annual.json's value.
pub fn run(opts: &Options) -> anyhow::Result<Value> {
    let engine = Engine::ensure()?;
    let st = opts.settings.clone().unwrap_or_else(|| Settings::new(opts.quick));
    let w = weather::read(&opts.weather)?;
    let out = &opts.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let out = out.canonicalize()?;
    let work = out.join("work");
    std::fs::create_dir_all(&work)?;
    let total = Clock::start();

    // The CFS and the office.
    let cfs = match &opts.xml {
        Some(x) => office::load(x)?,
        None => office::demo_sample(&work)?,
    };
    let office = Office::leso(st.spacing);
    let sensors = office.sensors();
    let ns = sensors.len();
    let nh = w.hours.len();
    let t = cfs.matrix();

    // Shared: skies and suns.
    let shared = Clock::start();
    let wea = work.join("weather.wea");
    write(&wea, &weather::wea_text(&w))?;
    let sky_s = sky::gendaymtx(engine, &wea, st.mf, Some("-s"), nh)?;
    let sky_d = sky::gendaymtx(engine, &wea, st.mf, Some("-d"), nh)?;
    let suns = sky::suns(engine, &w)?;
    let np = sky_s.patches;
    let room_rad = work.join("room.rad");
    write(&room_rad, &office.room_text())?;
    write(&work.join("dc.rad"), &office.dc_text())?;
    let oct = work.join("dc.oct");
    crate::radiance::oconv::Oconv::new().input(&room_rad).input(work.join("dc.rad")).cwd(&work).build(engine, &oct)?;
    let sun_dirs: Vec<[f64; 3]> = suns.iter().flatten().map(|s| s.dir).collect();
    let visible = dc::sun_visible(engine, &oct, &work, office.cfs_rect(), &sun_dirs, 16)?;
    // The plain glazing's coefficients (and V for cfsrad) in one rcontrib run, and the
    // direct-only versions (-ab 1: what the sensor sees) for ASE.
    let sm = dc::sensor_matrices(engine, &oct, &work, &sensors, &t.rows, st.mf, st.ab, st.ad)?;
    // V and the sun's plain-glazing coefficients one bounce deeper (the truth has both as
    // `light` sources: one more room reflection at the same -ab).
    let smv = if st.v_ab == st.ab { None } else { Some(dc::sensor_matrices(engine, &oct, &work, &sensors, &t.rows, st.mf, st.v_ab, st.ad)?) };
    let smv = smv.as_ref().unwrap_or(&sm);
    let smd = dc::sensor_matrices(engine, &oct, &work, &sensors, &t.rows, st.mf, 1, st.ad)?;
    let sky_s_m = to_mat(np, nh, &sky_s.values);
    let sky_d_m = to_mat(np, nh, &sky_d.values);
    // The sun straight through the plain glazing at its true position (exact), and the
    // plain glazing's light by daylight coefficients: the sky, and the sun's interreflected
    // part (all of the sun's patches minus what the sensors see of them directly).
    write(&work.join("closed.rad"), &office.closed_text())?;
    let oct_closed = work.join("closed.oct");
    crate::radiance::oconv::Oconv::new().input(&room_rad).input(work.join("closed.rad")).cwd(&work).build(engine, &oct_closed)?;
    let through = dc::sun_through_glazing(engine, &oct_closed, &work, &sensors, &sun_dirs)?;
    let mut plain_sun = Mat::zeros(ns, nh);
    {
        let mut k = 0;
        for (h, sn) in suns.iter().enumerate() {
            let Some(sn) = sn else { continue };
            for s in 0..ns {
                plain_sun.set(s, h, through.at(s, k) * sn.normal_irradiance() as f32);
            }
            k += 1;
        }
    }
    // The sun's interreflected coefficients with no estimate of the direct view in them
    // (`dc::sky_indirect`); C − C_dir of two independent runs differed by the noise of two
    // estimates of the sun patch's direct view, times d_h: the front row's error (issue 15).
    let c_indirect = dc::sky_indirect(engine, &oct, &oct_closed, &work, &sensors, st.mf, st.v_ab, st.ad as usize)?;
    // Plain glazing per method: smeared sun (three-phase), exact direct sun (the others).
    let plain_smeared = add(&timestep::product(&sm.sky, &sky_s_m), &timestep::product(&smv.sky, &sky_d_m));
    let plain_exact = add(&add(&timestep::product(&sm.sky, &sky_s_m), &timestep::product(&c_indirect, &sky_d_m)), &plain_sun);
    let plain_direct_smeared = timestep::product(&smd.sky, &sky_d_m);
    let kl = crate::basis::standard(crate::basis::KLEMS_FULL);
    let smd_k = dc::sensor_matrices(engine, &oct, &work, &sensors, &kl, st.mf, 1, st.ad)?;
    let (shared_wall, shared_cpu) = shared.read();

    let mut years: Vec<Year> = Vec::new();
    let mut speed = None;
    let vt_ours;
    let (d_ours, esun_all, tk_keep, d_klems, esun_k_all);
    let vt_klems;

    // cfsrad.
    {
        let c = Clock::start();
        let d = dc::incident_matrix(engine, &oct, &work, office.cfs_rect(), &t.cols, st.mf, st.d_rays, 7)?;
        let tm = t_mat(t);
        let vt = timestep::product(&smv.v, &tm);
        vt_ours = Some(vt.clone());
        let vtd = timestep::product(&vt, &d);
        d_ours = d.clone();
        let esun = sun_columns(&t.cols, &suns, &visible);
        esun_all = esun.clone();
        // One product for the year: [V·T·D + C | V·T | C_ind] · [s; e_sun; d], plus the
        // sun straight through the plain glazing.
        let a = timestep::hcat(&[&add(&vtd, &sm.sky), &vt, &c_indirect]);
        let b = timestep::vcat(&[&sky_s_m, &esun, &sky_d_m]);
        let mut e = add(&timestep::product(&a, &b), &plain_sun);
        scale(&mut e, EFFICACY);
        let vt_dir = timestep::product(&smd.v, &tm);
        let mut direct = add(&timestep::product(&vt_dir, &esun), &plain_sun);
        scale(&mut direct, EFFICACY);
        if opts.bench {
            speed = Some(timestep::measure(engine, &work, &a, &b)?);
        }
        let (wall, cpu) = c.read();
        years.push(Year { lux: e.v, direct: direct.v, wall_s: wall + shared_wall, cpu_s: cpu + shared_cpu });
    }

    // Three-phase and five-phase-style.
    let tp_dir = work.join("three-phase");
    std::fs::create_dir_all(&tp_dir)?;
    {
        let c = Clock::start();
        let klems_xml = tp_dir.join("cfs_klems_full.xml");
        let tk = threephase::klems_file(t, &klems_xml, &cfs.file)?;
        let (v, d) = threephase::matrices(engine, &tp_dir, &room_rad, &office.upper.vertices(), &sensors, st.mf, st.v_ab, st.ad, st.d_rays as u32 * 20)?;
        let full = add(&sky_s_m, &sky_d_m);
        let cfs_part = threephase::dctimestep(engine, &tp_dir, &v, &klems_xml, &d, &full)?;
        let mut e = add(&cfs_part, &plain_smeared);
        scale(&mut e, EFFICACY);
        let (wall, cpu) = c.read();
        // ASE's direct sun, the same way for both: what the sensors see of the window
        // (V at -ab 1, Klems rows) through the Klems matrix, and of the plain glazing.
        let tkm = t_mat(&tk);
        let vt_dir = timestep::product(&smd_k.v, &tkm);
        let mut direct = add(&timestep::product(&timestep::product(&vt_dir, &d), &sky_d_m), &plain_direct_smeared);
        scale(&mut direct, EFFICACY);
        years.push(Year { lux: e.v, direct: direct.v, wall_s: wall + shared_wall, cpu_s: cpu + shared_cpu });

        // Five-phase-style: the sky part of three-phase without the sun; the sun at its true
        // position in its Klems column (a sun matrix of one sun per hour) through V·T; the
        // plain glazing's direct sun exact, as cfsrad's.
        let c5 = Clock::start();
        let sky_part = threephase::dctimestep(engine, &tp_dir, &v, &klems_xml, &d, &sky_s_m)?;
        let esun_k = sun_columns_patch(&tk.cols, &suns, &visible);
        esun_k_all = esun_k.clone();
        d_klems = d.clone();
        tk_keep = tk.clone();
        let vt = timestep::product(&v, &tkm);
        vt_klems = Some((vt.clone(), tk.cols.clone()));
        let sun_part = timestep::product(&vt, &esun_k);
        let mut e5 = add(&add(&sky_part, &sun_part), &plain_exact);
        scale(&mut e5, EFFICACY);
        let mut direct5 = add(&timestep::product(&vt_dir, &esun_k), &plain_sun);
        scale(&mut direct5, EFFICACY);
        let (w5, c5v) = c5.read();
        years.push(Year { lux: e5.v, direct: direct5.v, wall_s: wall + w5 + shared_wall, cpu_s: cpu + c5v + shared_cpu });
    }

    // Check hours: the truth, and each method's error.
    let checks = truth::pick(&w, st.sunny_checks, st.overcast_checks);
    let tr = truth::run(engine, &office, &cfs.xml, &w, &checks, &st, &work.join("truth"))?;
    // The CFS alone (a wall for the plain glazing): its own truth, and each method's CFS
    // part computed in that room, at the check hours.
    let alone = if checks.is_empty() {
        None
    } else {
        let off2 = office.cfs_only();
        let room2 = work.join("room_cfs_only.rad");
        write(&room2, &off2.room_text())?;
        let oct2 = work.join("cfs_only.oct");
        crate::radiance::oconv::Oconv::new().input(&room2).input(work.join("dc.rad")).cwd(&work).build(engine, &oct2)?;
        let v2 = dc::sensor_matrices(engine, &oct2, &work, &sensors, &t.rows, st.mf, st.v_ab, st.ad)?.v;
        let v2k = dc::sensor_matrices(engine, &oct2, &work, &sensors, &kl, st.mf, st.v_ab, st.ad)?.v;
        let pick = |m: &Mat| {
            let mut o = Mat::zeros(m.rows, checks.len());
            for (c, &h) in checks.iter().enumerate() {
                for r in 0..m.rows {
                    o.set(r, c, m.at(r, h));
                }
            }
            o
        };
        let (s_c, d_c, e_c, ek_c) = (pick(&sky_s_m), pick(&sky_d_m), pick(&esun_all), pick(&esun_k_all));
        let vt2 = timestep::product(&v2, &t_mat(t));
        let vt2k = timestep::product(&v2k, &t_mat(&tk_keep));
        let ours = timestep::product(&vt2, &add(&timestep::product(&d_ours, &s_c), &e_c));
        // rfluxmtx's D holds mean radiance per incident patch (dctimestep weighs the BSDF by
        // Ω_proj itself): × Ω_proj for irradiance, as ours.
        let mut dk = d_klems.clone();
        for i in 0..dk.rows {
            let w = tk_keep.cols.proj_solid_angle(i) as f32;
            dk.v[i * dk.cols..(i + 1) * dk.cols].iter_mut().for_each(|x| *x *= w);
        }
        let three = timestep::product(&vt2k, &timestep::product(&dk, &add(&s_c, &d_c)));
        let five = timestep::product(&vt2k, &add(&timestep::product(&dk, &s_c), &ek_c));
        let tr2 = truth::run(engine, &off2, &cfs.xml, &w, &checks, &st, &work.join("truth_cfs_only"))?;
        Some((tr2, [ours, three, five]))
    };
    let mut check_json = Vec::new();
    for (k, &h) in checks.iter().enumerate() {
        let hr = &w.hours[h];
        let truth_v = &tr[k];
        let mut per = serde_json::Map::new();
        let mut values = serde_json::Map::new();
        let mut sensor_values = serde_json::Map::new();
        for (m, y) in METHODS.iter().zip(&years) {
            let v: Vec<f64> = (0..ns).map(|s| y.lux[s * nh + h] as f64).collect();
            per.insert(m.to_string(), json!(metrics::rmse_rel(&v, truth_v)));
            values.insert(m.to_string(), json!(v.iter().sum::<f64>() / ns as f64));
            sensor_values.insert(m.to_string(), json!(v));
        }
        let cfs_only = alone.as_ref().map(|(tr2, parts)| {
            let mut e = serde_json::Map::new();
            let mut mean = serde_json::Map::new();
            for (m, p) in METHODS.iter().zip(parts) {
                let v: Vec<f64> = (0..ns).map(|s| (p.at(s, k) * EFFICACY) as f64).collect();
                e.insert(m.to_string(), json!(metrics::rmse_rel(&v, &tr2[k])));
                mean.insert(m.to_string(), json!(v.iter().sum::<f64>() / ns as f64));
            }
            json!({ "truth_mean_lux": tr2[k].iter().sum::<f64>() / ns as f64, "rmse_rel": e, "mean_lux": mean })
        });
        check_json.push(json!({
            "cfs_only": cfs_only,
            "month": hr.month, "day": hr.day, "hour": hr.hour,
            "sunny": hr.direct_normal > 0.0,
            "truth_mean_lux": truth_v.iter().sum::<f64>() / ns as f64,
            "rmse_rel": per,
            "mean_lux": values,
            "truth_lux": truth_v,
            "values": sensor_values,
        }));
    }

    // The sun through one clear day every 10 minutes: continuity of the CFS's sun part.
    let sweep = match (checks.iter().find(|&&k| w.hours[k].direct_normal > 0.0), &vt_ours, &vt_klems) {
        (Some(&k), Some(vo), Some((vk, kc))) => {
            let ss = sweep::suns(engine, &w.site, &w.hours[k], 10)?;
            json!({
                "month": w.hours[k].month, "day": w.hours[k].day, "minutes": 10, "suns": ss.len(),
                "cfsrad_max_step": sweep::max_step(vo, &t.cols, &ss, true),
                "patch_constant_max_step": sweep::max_step(vo, &t.cols, &ss, false),
                "five-phase_max_step": sweep::max_step(vk, kc, &ss, false),
            })
        }
        _ => Value::Null,
    };

    // Outputs.
    let mut methods = serde_json::Map::new();
    for (m, y) in METHODS.iter().zip(&years) {
        let hourly = Hourly { sensors: ns, hours: &w.hours, lux: &y.lux };
        let direct = Hourly { sensors: ns, hours: &w.hours, lux: &y.direct };
        let mt = metrics::metrics(&hourly, &direct);
        let mut o = serde_json::to_value(mt)?;
        o["wall_s"] = json!(y.wall_s);
        o["cpu_s"] = json!(y.cpu_s);
        methods.insert(m.to_string(), o);
        write_hourly(&out.join(m).join("hourly.csv"), &w, ns, &y.lux)?;
    }
    let (wall, cpu) = total.read();
    let v = json!({
        "site": {
            "name": w.site.name, "latitude": w.site.latitude, "longitude_east": w.site.longitude_east,
            "timezone_hours": w.site.timezone_hours, "elevation_m": w.site.elevation_m,
        },
        "weather": w.source.display().to_string(),
        "hours": nh,
        "sensors": ns,
        "grid": { "nx": office.grid.nx, "ny": office.grid.ny, "spacing_m": st.spacing, "height_m": 0.8 },
        "cfs": { "xml": "scene/cfs.xml", "synthetic": cfs.synthetic, "description": cfs.description,
                 "basis": [t.cols.name(), t.rows.name()], "size": [t.ninc(), t.nout()] },
        "settings": st,
        "quick": opts.quick,
        "methods": methods,
        "check_hours": check_json,
        "shared": { "wall_s": shared_wall, "cpu_s": shared_cpu, "what": "gendaymtx, gendaylit per hour, the sun's shadow test, the plain glazing's coefficients (counted in every method)" },
        "speed": speed,
        "sun_sweep": sweep,
        "total": { "wall_s": wall, "cpu_s": cpu },
    });
    // The contract's files, all at the end: a failed run leaves only `work/`.
    let scene_dir = out.join("scene");
    std::fs::create_dir_all(&scene_dir)?;
    let xml_name = "cfs.xml";
    std::fs::copy(&cfs.xml, scene_dir.join(xml_name)).with_context(|| format!("copying {}", cfs.xml.display()))?;
    write(&scene_dir.join("room.rad"), &office.room_text())?;
    write(&scene_dir.join("cfs.rad"), &office.cfs_text(&format!("./{xml_name}"), st.truth_samples))?;
    let mut pts = String::new();
    for s in &sensors {
        pts += &format!("{} {} {} {} {} {}\n", s[0], s[1], s[2], s[3], s[4], s[5]);
    }
    write(&out.join("sensors.pts"), &pts)?;

    report::write(&out, &v, &w, &office, &years)?;
    write(&out.join("annual.json"), &serde_json::to_string_pretty(&v)?)?;
    Ok(v)
}

fn write_hourly(path: &Path, w: &Weather, ns: usize, lux: &[f32]) -> anyhow::Result<()> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)?;
    }
    let nh = w.hours.len();
    crate::fsutil::write_atomic(path, |f| {
        write!(f, "month,day,hour")?;
        for s in 0..ns {
            write!(f, ",s{s}")?;
        }
        writeln!(f)?;
        for (h, hr) in w.hours.iter().enumerate() {
            write!(f, "{},{},{}", hr.month, hr.day, hr.hour)?;
            for s in 0..ns {
                let v = lux[s * nh + h].max(0.0);
                write!(f, ",{v:.1}")?;
            }
            writeln!(f)?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", path.display()))
}
