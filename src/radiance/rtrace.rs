//! rtrace, one-shot or as a persistent process fed in batches with binary floats (`-ff`),
//! so that callers with many small batches (mkillum, sensor grids) pay its start-up once.

use super::{describe_status, show_args, Error, RenderOptions};
use crate::engine::Engine;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Stdio};
use std::thread::JoinHandle;

/// A ray: origin and direction (need not be normalised; a zero direction is not allowed
/// here since rtrace treats it as a flush request).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub org: [f64; 3],
    pub dir: [f64; 3],
}

impl Ray {
    pub fn new(org: [f64; 3], dir: [f64; 3]) -> Ray {
        Ray { org, dir }
    }
}

/// An rtrace run: octree, options, what to output.
#[derive(Debug, Clone)]
pub struct Rtrace {
    pub octree: PathBuf,
    pub options: RenderOptions,
    /// Output specification letters (`-o`), default `v`. Only numeric outputs.
    pub output: String,
    /// `-I`: irradiance at the ray origin facing the ray direction.
    pub irradiance: bool,
    /// `-n`: rtrace processes.
    pub nproc: usize,
    pub search: Vec<PathBuf>,
    pub cwd: Option<PathBuf>,
}

impl Rtrace {
    pub fn new(octree: impl Into<PathBuf>) -> Rtrace {
        Rtrace { octree: octree.into(), options: RenderOptions::default(), output: "v".into(), irradiance: false, nproc: 1, search: Vec::new(), cwd: None }
    }
    pub fn options(mut self, o: RenderOptions) -> Self {
        self.options = o;
        self
    }
    pub fn irradiance(mut self, on: bool) -> Self {
        self.irradiance = on;
        self
    }
    pub fn output(mut self, spec: &str) -> Self {
        self.output = spec.to_string();
        self
    }
    pub fn nproc(mut self, n: usize) -> Self {
        self.nproc = n.max(1);
        self
    }
    search_and_cwd!();

    /// Floats per ray in the output.
    pub fn values_per_ray(&self) -> Result<usize, Error> {
        let mut n = 0;
        for c in self.output.chars() {
            n += match c {
                'v' | 'V' | 'o' | 'd' | 'n' | 'N' | 'W' | 'p' => 3,
                'l' | 'L' | 'w' | 'r' | 'R' | 'x' | 'X' => 1,
                'u' | 'U' => 2,
                _ => {
                    return Err(Error::Protocol { program: "rtrace".into(), what: format!("output letter '{c}' is not numeric; the wrapper supports numeric outputs only") });
                }
            };
        }
        if n == 0 {
            return Err(Error::Protocol { program: "rtrace".into(), what: "empty output specification".into() });
        }
        Ok(n)
    }

    pub fn args(&self) -> Vec<String> {
        let mut a = vec!["-ff".to_string(), "-h-".to_string(), format!("-o{}", self.output)];
        if self.irradiance {
            a.push("-I+".into());
        }
        if self.nproc > 1 {
            a.extend(["-n".into(), self.nproc.to_string()]);
        }
        a.extend(self.options.to_args());
        a.push(self.octree.to_string_lossy().into_owned());
        a
    }

    /// Starts a persistent rtrace.
    pub fn spawn(&self, engine: &Engine) -> Result<RtraceProcess, Error> {
        let per_ray = self.values_per_ray()?;
        let extra: Vec<&Path> = self.search.iter().map(PathBuf::as_path).collect();
        let mut cmd = engine.command_with("rtrace", &extra);
        let args = self.args();
        cmd.args(&args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
        if let Some(d) = &self.cwd {
            cmd.current_dir(d);
        }
        let mut child = cmd.spawn().map_err(|source| Error::Spawn { program: "rtrace".into(), source })?;
        let guard = crate::interrupt::ChildGuard::new(child.id());
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("piped stdout");
        let mut err = child.stderr.take().expect("piped stderr");
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = err.read_to_string(&mut s);
            s
        });
        Ok(RtraceProcess { child, stdin, stdout, stderr: Some(stderr), args: show_args(&args), per_ray, rays_traced: 0, _guard: guard })
    }

    /// One-shot: starts rtrace, traces `rays`, waits for it to exit.
    pub fn run(&self, engine: &Engine, rays: &[Ray]) -> Result<Vec<[f32; 3]>, Error> {
        let mut p = self.spawn(engine)?;
        let v = p.trace(rays)?;
        p.finish()?;
        Ok(v)
    }
}

/// A running rtrace. Dropping it kills the process.
pub struct RtraceProcess {
    child: Child,
    stdin: Option<ChildStdin>,
    stdout: ChildStdout,
    stderr: Option<JoinHandle<String>>,
    args: String,
    per_ray: usize,
    rays_traced: u64,
    _guard: crate::interrupt::ChildGuard,
}

impl RtraceProcess {
    /// Floats rtrace returns per ray.
    pub fn values_per_ray(&self) -> usize {
        self.per_ray
    }
    pub fn rays_traced(&self) -> u64 {
        self.rays_traced
    }
    /// The child's process id (for fault-injection tests).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Traces a batch; returns the first three output values of each ray (`-ov`: RGB radiance,
    /// or irradiance with `-I`).
    pub fn trace(&mut self, rays: &[Ray]) -> Result<Vec<[f32; 3]>, Error> {
        let mut raw = Vec::new();
        self.trace_raw(rays, &mut raw)?;
        let n = self.per_ray;
        Ok(raw
            .chunks_exact(n)
            .map(|c| [c[0], *c.get(1).unwrap_or(&c[0]), *c.get(2).unwrap_or(&c[0])])
            .collect())
    }

    /// Traces a batch; `out` receives `values_per_ray()` floats per ray.
    pub fn trace_raw(&mut self, rays: &[Ray], out: &mut Vec<f32>) -> Result<(), Error> {
        out.clear();
        if rays.is_empty() {
            return Ok(());
        }
        if let Some(r) = rays.iter().find(|r| r.dir == [0.0; 3] || r.org.iter().chain(&r.dir).any(|v| !v.is_finite())) {
            return Err(Error::Protocol { program: "rtrace".into(), what: format!("invalid ray {r:?}: zero or non-finite") });
        }
        let mut input = Vec::with_capacity((rays.len() + 1) * 24);
        for r in rays {
            for v in r.org.iter().chain(&r.dir) {
                input.extend_from_slice(&(*v as f32).to_ne_bytes());
            }
        }
        // A zero direction makes rtrace flush its output (and answer with one zero record).
        input.extend_from_slice(&[0u8; 24]);
        let want = (rays.len() + 1) * self.per_ray * 4;
        let mut buf = vec![0u8; want];
        let stdin = self.stdin.as_mut().ok_or_else(|| Error::Protocol { program: "rtrace".into(), what: "process already finished".into() })?;
        let stdout = &mut self.stdout;
        let (wres, rres) = std::thread::scope(|s| {
            // Write and read at once: a batch larger than the pipe buffers would deadlock otherwise.
            let w = s.spawn(move || stdin.write_all(&input).and_then(|_| stdin.flush()));
            let r = stdout.read_exact(&mut buf);
            (w.join().unwrap_or_else(|_| Err(std::io::Error::other("writer panicked"))), r)
        });
        if wres.is_err() || rres.is_err() {
            return Err(self.died());
        }
        out.reserve(rays.len() * self.per_ray);
        out.extend(buf[..rays.len() * self.per_ray * 4].chunks_exact(4).map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]])));
        self.rays_traced += rays.len() as u64;
        Ok(())
    }

    /// The error for a process that stopped answering.
    fn died(&mut self) -> Error {
        self.stdin = None;
        let status = match self.child.wait() {
            Ok(s) => describe_status(s),
            Err(e) => e.to_string(),
        };
        let stderr = self.stderr.take().and_then(|h| h.join().ok()).unwrap_or_default();
        Error::Failed { program: "rtrace".into(), args: self.args.clone(), status: format!("stopped answering: {status}"), stderr }
    }

    /// Closes the input and waits; a non-zero exit is an error.
    pub fn finish(mut self) -> Result<(), Error> {
        self.stdin = None;
        let status = self.child.wait().map_err(|source| Error::Spawn { program: "rtrace".into(), source })?;
        let stderr = self.stderr.take().and_then(|h| h.join().ok()).unwrap_or_default();
        if !status.success() {
            return Err(Error::Failed { program: "rtrace".into(), args: self.args.clone(), status: describe_status(status), stderr });
        }
        Ok(())
    }
}

impl Drop for RtraceProcess {
    fn drop(&mut self) {
        if self.stderr.is_some() {
            self.stdin = None;
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
