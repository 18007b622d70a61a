//! The upstream methods compared in the same run: three-phase (rfluxmtx for V and D in
//! Klems Full, the CFS rebinned to Klems Full, dctimestep with gendaymtx's sky including the
//! sun smeared over its patches) and five-phase-style (the same sky part without the sun,
//! the sun at its true position through the Klems matrix's own column).

use std::path::Path;

use anyhow::{Context, bail};

use super::dc::Mat;
use crate::basis::{KLEMS_FULL, standard};
use crate::bsdf::{BsdfFile, Component, Direction, Matrix, Wavelength};
use crate::engine::Engine;
use crate::radiance::Run;

/// The Klems Full version of the CFS, written as an XML file dctimestep reads.
pub fn klems_file(m: &Matrix, path: &Path, like: &BsdfFile) -> anyhow::Result<Matrix> {
    let k = standard(KLEMS_FULL);
    let mk = crate::bsdf::rebin(m, k.clone(), k);
    let file = BsdfFile {
        material: like.material.clone(),
        components: vec![Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: mk.clone() }],
    };
    crate::bsdf::write_file(path, &file, &Default::default())?;
    Ok(mk)
}

/// Matrix data as rcontrib/rfluxmtx/dctimestep write it with `-fd`/`-od` (a header, then
/// doubles, RGB), reduced to grey.
pub fn read_rgb_doubles(bytes: &[u8], rows: usize, cols: usize, what: &str) -> anyhow::Result<Mat> {
    let body = super::timestep::skip_header(bytes);
    if body.len() != rows * cols * 24 {
        bail!("{what}: {} bytes of data, expected {rows} × {cols} × 3 doubles", body.len());
    }
    let v = body
        .chunks_exact(24)
        .map(|c| {
            let f = |k: usize| f64::from_ne_bytes(c[k * 8..k * 8 + 8].try_into().unwrap());
            (0.265 * f(0) + 0.670 * f(1) + 0.065 * f(2)) as f32
        })
        .collect();
    Ok(Mat { rows, cols, v })
}

/// V (sensor ← Klems patch of the window, rays arriving from the room) and D (Klems patch ←
/// sky patch, rays leaving to the outside) by rfluxmtx, for one CFS window of the model (all
/// its panes one receiver, facing the room, up as the window's). `scene`: the room and its
/// plain glazing with the CFS openings left open, read from `root` (the model's directory).
#[allow(clippy::too_many_arguments)]
pub fn matrices(
    engine: &Engine,
    dir: &Path,
    root: &Path,
    scene: &[std::path::PathBuf],
    window: &crate::model::Window,
    sensors: &[[f64; 6]],
    mf: u32,
    ab: u32,
    ad: u32,
    d_samples: u32,
) -> anyhow::Result<(Mat, Mat)> {
    let w = |name: &str, text: String| -> anyhow::Result<std::path::PathBuf> {
        let p = dir.join(name);
        crate::fsutil::write_bytes_atomic(&p, text.as_bytes()).with_context(|| format!("writing {}", p.display()))?;
        Ok(p)
    };
    let up = crate::model::panes::up_text(window);
    let panes = |m: &str| crate::model::panes::panes_text(window, m, "cfs_pane");
    let receiver = w("receiver_window.rad", format!("#@rfluxmtx h=kf u={up}\nvoid glow window_in\n0\n0\n4 1 1 1 0\n\n{}", panes("window_in")))?;
    let sender = w("sender_window.rad", format!("#@rfluxmtx h=-kf u={up}\n{}", panes("void")))?;
    let sky = w(
        "sky_receiver.rad",
        format!(
            "#@rfluxmtx h=u u=Y\nvoid glow groundglow\n0\n0\n4 1 1 1 0\n\ngroundglow source ground\n0\n0\n4 0 0 -1 180\n\n\
             #@rfluxmtx h=r{mf} u=Y\nvoid glow skyglow\n0\n0\n4 1 1 1 0\n\nskyglow source skydome\n0\n0\n4 0 0 1 180\n"
        ),
    )?;
    let mut input = String::new();
    for s in sensors {
        input += &format!("{} {} {} {} {} {}\n", s[0], s[1], s[2], s[3], s[4], s[5]);
    }
    let lw = format!("{}", 0.5 / ad as f64);
    let v = Run::new(engine, "rfluxmtx")
        .args(["-fad", "-u-", "-I+", "-ab", &ab.to_string(), "-ad", &ad.to_string(), "-lw", &lw, "-"])
        .arg(&receiver)
        .args(scene)
        .cwd(root)
        .output(Some(input.as_bytes()))
        .with_context(|| format!("rfluxmtx for the three-phase view matrix of window '{}'", window.name))?;
    let v = read_rgb_doubles(&v.stdout, sensors.len(), 145, "rfluxmtx view matrix")?;
    let d = Run::new(engine, "rfluxmtx")
        .args(["-fad", "-u-", "-ab", "1", "-ad", "256", "-lw", "1e-4", "-c", &d_samples.to_string()])
        .arg(&sender)
        .arg(&sky)
        .args(scene)
        .cwd(root)
        .output(None)
        .with_context(|| format!("rfluxmtx for the three-phase daylight matrix of window '{}'", window.name))?;
    let np = super::sky::reinhart_patches(mf);
    let d = read_rgb_doubles(&d.stdout, 145, np, "rfluxmtx daylight matrix")?;
    Ok((v, d))
}

/// `dctimestep V.mtx T.xml D.mtx sky.mtx` → sensor × hour (grey, Radiance units).
pub fn dctimestep(engine: &Engine, dir: &Path, v: &Mat, xml: &Path, d: &Mat, sky: &Mat) -> anyhow::Result<Mat> {
    // Its inputs in a directory of this call's own: a plan's jobs share `dir`.
    let own = tempfile::Builder::new().prefix(".dctimestep-").tempdir_in(dir).with_context(|| format!("a temporary directory in {}", dir.display()))?;
    for (name, m) in [("V.mtx", v), ("D.mtx", d), ("sky.mtx", sky)] {
        write_matrix(&own.path().join(name), m)?;
    }
    let xml = std::path::absolute(xml).unwrap_or_else(|_| xml.to_path_buf());
    let out = Run::new(engine, "dctimestep")
        .args(["-od", "V.mtx"])
        .arg(&xml)
        .args(["D.mtx", "sky.mtx"])
        .cwd(own.path())
        .search(dir)
        .output(None)
        .context("dctimestep")?;
    read_rgb_doubles(&out.stdout, v.rows, sky.cols, "dctimestep")
}

/// A matrix in Radiance's float format, grey repeated in three channels.
pub fn write_matrix(path: &Path, m: &Mat) -> anyhow::Result<()> {
    crate::fsutil::write_atomic(path, |w| {
        write!(w, "#?RADIANCE\nNROWS={}\nNCOLS={}\nNCOMP=3\nFORMAT=float\n\n", m.rows, m.cols)?;
        let mut buf = Vec::with_capacity(m.v.len() * 12);
        for x in &m.v {
            for _ in 0..3 {
                buf.extend_from_slice(&x.to_ne_bytes());
            }
        }
        w.write_all(&buf)
    })
    .with_context(|| format!("writing {}", path.display()))
}
