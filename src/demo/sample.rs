//! The demo's CFS: a synthetic Lumitop-like sample made by `cfsrad synth` and converted by
//! `btdf2radiance` (the programs themselves, as a user runs them).

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};

fn find_sibling(name: &str) -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot locate the running program")?;
    let file = format!("{name}{}", std::env::consts::EXE_SUFFIX);
    let dir = exe
        .parent()
        .ok_or_else(|| anyhow!("{} has no directory", exe.display()))?;
    for d in [Some(dir), dir.parent()].into_iter().flatten() {
        if d.join(&file).is_file() {
            return Ok(d.join(&file));
        }
    }
    bail!("cannot find the {name} program next to {}", exe.display())
}

fn run_tool(prog: &Path, args: &[&std::ffi::OsStr], what: &str) -> anyhow::Result<String> {
    let child = std::process::Command::new(prog)
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot run {}", prog.display()))?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    let out = child
        .wait_with_output()
        .with_context(|| format!("cannot run {}", prog.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if !out.status.success() {
        bail!("{what} failed ({}): {}", out.status, stderr.trim());
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned() + &stderr)
}

/// The synthetic sample: IEA 21 files and the converted XML.
pub struct Sample {
    pub xml: PathBuf,
    pub files: usize,
    pub tau_normal: f64,
    /// Transmittance of the column that holds each date's noon sun.
    pub tau_sun: Vec<Option<f64>>,
    pub log: String,
    pub error: Option<String>,
}

/// Transmittance of the column of the sun's propagation direction, in the upper window's
/// BSDF frame (x = −X, y = +Z, z = +Y; conventions.md §1).
fn tau_for_sun(file: &crate::bsdf::BsdfFile, s: [f64; 3]) -> Option<f64> {
    let c = file.component(
        crate::bsdf::Direction::TransmissionFront,
        crate::bsdf::Wavelength::Visible,
    )?;
    let v = [s[0], -s[2], -s[1]];
    let i = c.matrix.cols.patch_of(v)?;
    Some(c.matrix.hemispherical(i))
}

pub fn make_sample(out: &Path, suns: &[Option<[f64; 3]>]) -> Sample {
    let dir = out.join("sample");
    let data = dir.join("iea21");
    let xml = dir.join("lumitop_synthetic_145x1297.xml");
    let mut s = Sample {
        xml: xml.clone(),
        files: 0,
        tau_normal: f64::NAN,
        tau_sun: vec![None; suns.len()],
        log: String::new(),
        error: None,
    };
    let r = (|| -> anyhow::Result<()> {
        if data.exists() {
            std::fs::remove_dir_all(&data)
                .with_context(|| format!("cannot clear {}", data.display()))?;
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let cfsrad = find_sibling("cfsrad")?;
        s.log += &run_tool(
            &cfsrad,
            &[
                "synth".as_ref(),
                "--kind".as_ref(),
                "lumitop".as_ref(),
                "--sym".as_ref(),
                "3".as_ref(),
                "--out".as_ref(),
                data.as_os_str(),
            ],
            "cfsrad synth",
        )?;
        let mut files: Vec<PathBuf> = std::fs::read_dir(&data)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        files.sort();
        s.files = files.len();
        let b2r = find_sibling("btdf2radiance")?;
        let report = dir.join("conversion-report.json");
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "--report".as_ref(),
            report.as_os_str(),
            "-o".as_ref(),
            xml.as_os_str(),
        ];
        args.extend(files.iter().map(|p| p.as_os_str()));
        s.log += &run_tool(&b2r, &args, "btdf2radiance")?;
        let f = crate::bsdf::read_file(&xml)
            .with_context(|| format!("reading back {}", xml.display()))?;
        let c = f
            .component(
                crate::bsdf::Direction::TransmissionFront,
                crate::bsdf::Wavelength::Visible,
            )
            .ok_or_else(|| anyhow!("{}: no visible front transmission", xml.display()))?;
        if (c.matrix.ninc(), c.matrix.nout()) != (145, 1297) {
            bail!(
                "{}: matrix is {} × {}, expected 145 × 1297",
                xml.display(),
                c.matrix.ninc(),
                c.matrix.nout()
            );
        }
        s.tau_normal = c.matrix.hemispherical(0);
        for (k, sun) in suns.iter().enumerate() {
            s.tau_sun[k] = sun.and_then(|v| tau_for_sun(&f, v));
        }
        Ok(())
    })();
    if let Err(e) = r {
        s.error = Some(format!("{e:#}"));
    }
    s
}

