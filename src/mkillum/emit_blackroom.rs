//! A black room to judge how an mkillum output renders: a 1 m² window emitting the matrix's
//! exact radiance L(o) = Σ_i f(o, i) E(i) in a chosen output form, sensors where the
//! renderer's source sampling is weakest, and rtrace at them. The exact answer for the same
//! L(o) is `cfsrad::reference`'s view-factor integral.
//! Used by tests/mkillum_unbiased.rs and examples/unbiased_study.rs.

use super::geometry::{Frame, V3, add, norm, scale, sub};
use super::options::{Colour, OutputForm, Settings};
use super::output::{Emitter, Namer, emit};
use super::scene::Prim;
use crate::basis::Basis;
use crate::bsdf::Matrix;
use crate::engine::Engine;
use std::path::Path;
use std::process::{Command, Stdio};

/// A sensor: where, facing where, and which group of the set it belongs to.
#[derive(Debug, Clone)]
pub struct Sensor {
    pub group: &'static str,
    pub p: V3,
    pub n: V3,
}

/// The window: x in [0, 1], z in [1, 2] on the façade y = 0, emitting into +y (the room),
/// vertices in the order of the demo's windows (so the normal is +y).
pub fn window_vertices() -> [V3; 4] {
    [[0.0, 0.0, 2.0], [1.0, 0.0, 2.0], [1.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
}

/// The set: the work plane (0.8 m, facing up) from 0.25 to 3 m, sensors facing the window at
/// its centre height from 0.5 to 3 m (one off axis), the ceiling 0.2 m above the window's
/// head (facing down) from 0.05 to 1 m.
pub fn sensors() -> Vec<Sensor> {
    let mut s = Vec::new();
    for y in [0.25, 0.5, 1.0, 1.5, 2.0, 3.0] {
        s.push(Sensor { group: "workplane", p: [0.5, y, 0.8], n: [0.0, 0.0, 1.0] });
    }
    for y in [0.5, 1.0, 2.0, 3.0] {
        s.push(Sensor { group: "facing", p: [0.5, y, 1.5], n: [0.0, -1.0, 0.0] });
    }
    s.push(Sensor { group: "facing", p: [0.1, 1.0, 1.2], n: [0.0, -1.0, 0.0] });
    for y in [0.05, 0.1, 0.3, 1.0] {
        s.push(Sensor { group: "ceiling", p: [0.5, y, 2.2], n: [0.0, 0.0, -1.0] });
    }
    s
}

/// The light arriving at the window's exterior side.
#[derive(Debug, Clone, Copy)]
pub enum Incoming {
    /// Radiance 1 from every exterior direction: E(i) = Ω_proj(i).
    UniformSky,
    /// A sun of normal irradiance 1 from `toward` (world, pointing to the sun).
    Sun { toward: V3 },
}

/// The window's BSDF frame (up = +Z).
pub fn frame() -> Frame {
    Frame::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).expect("frame")
}

/// L(o) = Σ_i f(o, i) E(i).
pub fn radiance(m: &Matrix, inc: Incoming) -> Vec<f64> {
    let e: Vec<f64> = match inc {
        Incoming::UniformSky => m.cols.proj_solid_angles(),
        Incoming::Sun { toward } => {
            let f = frame();
            let t = scale(toward, 1.0 / norm(toward));
            // Propagation direction −toward, in the frame: z > 0 into the room.
            let prop = f.to_local(scale(t, -1.0));
            let mut e = vec![0.0; m.ninc()];
            if prop[2] > 0.0
                && let Some(i) = m.cols.patch_of(prop)
            {
                e[i] = prop[2];
            }
            e
        }
    };
    (0..m.nout())
        .map(|o| (0..m.ninc()).map(|i| m.get(o, i).max(0.0) * e[i]).sum())
        .collect()
}

/// Writes the window's mkillum output (form `form`) into `dir` as `win.rad` plus its files.
pub fn write_output(dir: &Path, rows: &Basis, l: &[f64], form: OutputForm) -> std::io::Result<()> {
    write_tiled(dir, rows, l, form, 1, 1)
}

/// As `write_output`, the window cut into `nu` × `nv` polygons (along its first and second
/// edge), each its own source.
pub fn write_tiled(dir: &Path, rows: &Basis, l: &[f64], form: OutputForm, nu: usize, nv: usize) -> std::io::Result<()> {
    write_with(dir, rows, l, form, nu, nv, Colour::None)
}

/// As `write_tiled`, with the colour mode `c=` (grey radiance in every channel).
pub fn write_with(dir: &Path, rows: &Basis, l: &[f64], form: OutputForm, nu: usize, nv: usize, colour: Colour) -> std::io::Result<()> {
    let v = window_vertices();
    let (u, w) = (sub(v[1], v[0]), sub(v[3], v[0]));
    let mut panes = Vec::new();
    for a in 0..nu {
        for b in 0..nv {
            let p = |da: f64, db: f64| add(v[0], add(scale(u, (a as f64 + da) / nu as f64), scale(w, (b as f64 + db) / nv as f64)));
            panes.push([p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)]);
        }
    }
    write_panes(dir, rows, l, form, &panes, colour)
}

/// The output of several polygons (vertices in order, normal into the room: +y), each its
/// own source emitting the same L(o) in the window's frame, into `dir/win.rad`.
pub fn write_panes(dir: &Path, rows: &Basis, l: &[f64], form: OutputForm, panes: &[[V3; 4]], colour: Colour) -> std::io::Result<()> {
    let st = Settings { light: true, colour, output_form: form, ..Settings::default() };
    let rad: Vec<[f64; 3]> = l.iter().map(|x| [*x; 3]).collect();
    let mut namer = Namer::default();
    let mut text = String::new();
    for (k, corners) in panes.iter().enumerate() {
        let prim = Prim {
            modifier: "void".into(),
            ptype: "polygon".into(),
            name: format!("win.{k}"),
            sargs: vec![],
            iargs: vec![],
            rargs: corners.iter().flatten().copied().collect(),
            origin: "black room".into(),
        };
        let st = Settings { material: format!("win_mat{k}"), ..st.clone() };
        let em = Emitter { prim: &prim, frame: frame(), settings: &st, radiance: &rad, rows };
        let out = emit(&em, &mut namer, dir).ok_or_else(|| std::io::Error::other("no light leaves the window"))?;
        text.push_str(&out.text);
        for (name, t) in out.files {
            std::fs::write(dir.join(name), t)?;
        }
    }
    std::fs::write(dir.join("win.rad"), text)
}

/// Irradiance from rtrace (`-h -I+ -ab 0 -u-` plus `opts`) at the sensors, in `dir` whose
/// `win.rad` is the scene.
pub fn render(engine: &Engine, dir: &Path, sensors: &[Sensor], opts: &[&str]) -> anyhow::Result<Vec<f64>> {
    let rays: Vec<(V3, V3)> = sensors.iter().map(|s| (s.p, s.n)).collect();
    trace(engine, dir, &rays, true, opts)
}

/// Radiance (brightness) along one ray from `origin` in direction `dir` (rtrace without -I).
pub fn radiance_along(engine: &Engine, dir: &Path, origin: V3, d: V3) -> anyhow::Result<f64> {
    Ok(trace(engine, dir, &[(origin, d)], false, &[])?[0])
}

fn trace(engine: &Engine, dir: &Path, rays: &[(V3, V3)], irradiance: bool, opts: &[&str]) -> anyhow::Result<Vec<f64>> {
    use anyhow::Context;
    let mut raypath = vec![dir.to_path_buf()];
    raypath.extend(engine.lib_dirs().iter().cloned());
    let raypath = std::env::join_paths(raypath)?;
    let o = Command::new(engine.program("oconv"))
        .args(["-f", "win.rad"])
        .current_dir(dir)
        .env("RAYPATH", &raypath)
        .output()
        .context("oconv")?;
    anyhow::ensure!(o.status.success(), "oconv: {}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(dir.join("win.oct"), &o.stdout)?;
    let input: String = rays
        .iter()
        .map(|(p, n)| format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], n[0], n[1], n[2]))
        .collect();
    let mut child = Command::new(engine.program("rtrace"))
        .args(["-h", if irradiance { "-I+" } else { "-I-" }, "-ab", "0", "-u-", "-ov"])
        .args(opts)
        .arg("win.oct")
        .current_dir(dir)
        .env("RAYPATH", &raypath)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .context("rtrace")?;
    {
        use std::io::Write;
        child.stdin.take().context("stdin")?.write_all(input.as_bytes())?;
    }
    let out = child.wait_with_output()?;
    anyhow::ensure!(out.status.success(), "rtrace: {}", String::from_utf8_lossy(&out.stderr));
    let v: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|w| w.parse::<f64>())
        .collect::<Result<_, _>>()?;
    anyhow::ensure!(v.len() == 3 * rays.len(), "rtrace printed {} values for {} rays", v.len(), rays.len());
    Ok(v.chunks(3).map(|c| 0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2]).collect())
}
