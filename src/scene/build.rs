//! A scene built into files and an octree: gensky, our mkillum for each CFS window, oconv.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::{Error, Pane, Scene, io_err};
use crate::engine::Engine;
use crate::radiance::gensky::Sky;
use crate::radiance::{self, RenderOptions};

/// Where our `mkillum` binary is, and what rtrace options it gets.
#[derive(Debug, Clone, Default)]
pub struct BuildOptions {
    /// The mkillum program; None = [`find_mkillum`].
    pub mkillum: Option<PathBuf>,
    /// rtrace options passed to mkillum.
    pub mkillum_options: RenderOptions,
    /// How the CFS windows' room side reflects their file's `Reflection Back`.
    pub reflection: Reflection,
}

/// The room-side reflection of the CFS windows (docs/mkillum.md, "The room side").
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Reflection {
    /// mkillum's reflecting layer in front of each output (`k=r`, its default): exact at every
    /// point, at 1.25–1.3× the render cost.
    #[default]
    Layer,
    /// The emitter carries it (`k=e`): a first mkillum pass without it (`k=n`), then `passes`
    /// − 1 more, each on the octree of the one before, whose room's light is measured with
    /// `options` (these passes' mkillum options): no extra surface, the render cost of no
    /// reflection. Each pass adds one more bounce between the room and the window. When no
    /// window's file reflects (mkillum's `k=n` output says none left a reflection out), the
    /// first pass is the last.
    Emitter { options: Box<RenderOptions>, passes: usize },
}

impl Reflection {
    /// The emitter carrying the reflection, two passes, the room's light measured with `options`.
    pub fn emitter(options: RenderOptions) -> Reflection {
        Reflection::Emitter { options: Box::new(options), passes: 2 }
    }

    /// mkillum passes, and each pass's `k=` (none: mkillum's default).
    fn passes(&self) -> Vec<&'static str> {
        match self {
            Reflection::Layer => vec![""],
            Reflection::Emitter { passes, .. } => std::iter::once(" k=n").chain(std::iter::repeat_n(" k=e", passes.max(&2) - 1)).collect(),
        }
    }
}

/// Looks for this crate's `mkillum` binary: `$CFSRAD_MKILLUM`, then next to the running
/// executable (or one directory up, for test binaries in `target/*/deps/`).
pub fn find_mkillum() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("CFSRAD_MKILLUM") {
        return Some(PathBuf::from(p));
    }
    let exe = std::env::current_exe().ok()?;
    let name = format!("mkillum{}", std::env::consts::EXE_SUFFIX);
    let dir = exe.parent()?;
    [dir.join(&name), dir.parent()?.join(&name)]
        .into_iter()
        .find(|p| p.is_file())
}

/// A scene turned into files and an octree.
#[derive(Debug, Clone)]
pub struct Built {
    pub dir: PathBuf,
    pub octree: PathBuf,
    pub sky: Option<Sky>,
    /// Directories rpict/rtrace must search (mkillum's data files).
    pub search: Vec<PathBuf>,
    /// How long each step took: ("oconv", ..), ("mkillum upper", ..).
    pub timings: Vec<(String, Duration)>,
    /// mkillum's standard error, per CFS window.
    pub mkillum_log: Vec<(String, String)>,
}

impl Scene {
    /// Writes the scene files into `dir`, runs gensky, mkillum (for CFS windows) and oconv.
    pub fn build(&self, engine: &Engine, dir: &Path, opts: &BuildOptions) -> Result<Built, Error> {
        self.check()?;
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let dir = dir.canonicalize().map_err(io_err(dir))?;
        let mut timings = Vec::new();
        let (sky, files) = self.write_files(engine, &dir, &mut timings)?;
        let cfs = self.cfs_surfaces()?;
        let cwd = self.root.clone().unwrap_or_else(|| dir.clone());
        let mut search: Vec<PathBuf> = self.root.iter().cloned().collect();
        let t = Instant::now();
        let base = dir.join(if cfs.is_empty() { "scene.oct" } else { "base.oct" });
        oconv(engine, &cwd, &files, &search, &base)?;
        timings.push(("oconv".to_string(), t.elapsed()));
        let mut mkillum_log = Vec::new();
        if cfs.is_empty() {
            return Ok(Built { dir, octree: base, sky, search, timings, mkillum_log });
        }
        let prog = opts.mkillum.clone().or_else(find_mkillum).ok_or_else(|| Error::Mkillum {
            window: cfs[0].0.clone(),
            what: "cannot find cfsrad's mkillum program (set CFSRAD_MKILLUM)".into(),
        })?;
        let bases = data_bases(&cfs);
        let passes = opts.reflection.passes();
        let (mut octree, scene_search) = (base, search.clone());
        for (pass, k) in passes.iter().enumerate() {
            let options = match (&opts.reflection, pass) {
                (Reflection::Emitter { options, .. }, 1..) => options.as_ref(),
                _ => &opts.mkillum_options,
            };
            let run = MkillumRun { engine, prog: &prog, options, octree: &octree, dir: &dir, pass };
            // A later pass's octree holds the previous pass's output: its data files' directories.
            let raypath = search.clone();
            let (mut pass_files, mut pass_search) = (files.clone(), scene_search.clone());
            // Whether a later pass has anything to carry: a file that reflects (mkillum's k=n says so).
            let mut reflects = false;
            for ((name, text), data_base) in cfs.iter().zip(&bases) {
                let t = Instant::now();
                let rp = if pass == 0 { &pass_search } else { &raypath };
                let w = run.window(name, &format!("#@mkillum f={data_base}{k}\n{text}"), rp, &pass_search)?;
                reflects |= w.reflects;
                pass_files.extend(w.illum);
                let label = if pass == 0 { name.clone() } else { format!("{name} (pass {})", pass + 1) };
                mkillum_log.push((label.clone(), w.log));
                pass_search.push(w.dir);
                timings.push((format!("mkillum {label}"), t.elapsed()));
            }
            let t = Instant::now();
            let last = pass + 1 == passes.len() || !reflects;
            octree = dir.join(if last { "scene.oct".to_string() } else { format!("pass{}.oct", pass + 1) });
            oconv(engine, &cwd, &pass_files, &pass_search, &octree)?;
            timings.push((if last { "oconv with mkillum output".to_string() } else { format!("oconv, pass {}", pass + 1) }, t.elapsed()));
            search = pass_search;
            if last {
                break;
            }
        }
        Ok(Built {
            dir,
            octree,
            sky,
            search,
            timings,
            mkillum_log,
        })
    }

    /// The sky (gensky's, run here), room, glazing and text files written into `dir`, then
    /// the scene's own files: what oconv reads before any mkillum output.
    fn write_files(&self, engine: &Engine, dir: &Path, timings: &mut Vec<(String, Duration)>) -> Result<(Option<Sky>, Vec<PathBuf>), Error> {
        let mut files: Vec<PathBuf> = Vec::new();
        let sky = match &self.sky {
            Some(g) => {
                let t = Instant::now();
                let sky = g.run(engine)?;
                files.push(write_file(dir, "sky.rad", &Scene::sky_text_with(&sky, !self.sun_only))?);
                timings.push(("gensky".to_string(), t.elapsed()));
                Some(sky)
            }
            None => None,
        };
        if self.room.is_some() {
            files.push(write_file(dir, "room.rad", &self.room_text())?);
        }
        let g = self.glazing_text();
        if !g.is_empty() {
            files.push(write_file(dir, "glazing.rad", &g)?);
        }
        for (stem, text) in &self.texts {
            files.push(write_file(dir, &format!("{stem}.rad"), text)?);
        }
        files.extend(self.files.iter().cloned());
        Ok((sky, files))
    }
}

fn write_file(dir: &Path, name: &str, text: &str) -> Result<PathBuf, Error> {
    let p = dir.join(name);
    crate::fsutil::write_bytes_atomic(&p, text.as_bytes()).map_err(io_err(&p))?;
    Ok(p)
}

/// Our mkillum over the base octree, window by window.
struct MkillumRun<'a> {
    engine: &'a Engine,
    prog: &'a Path,
    options: &'a RenderOptions,
    octree: &'a Path,
    /// The scene's directory.
    dir: &'a Path,
    /// 0 for the first pass.
    pass: usize,
}

/// What mkillum made of one window.
struct Window {
    /// The illum file, unless mkillum wrote nothing for it.
    illum: Option<PathBuf>,
    /// mkillum's standard error.
    log: String,
    /// Its data files' directory.
    dir: PathBuf,
    /// mkillum's output says the file reflects on the room side and this pass left it out
    /// (`k=n`) or carried it (`k=e`).
    reflects: bool,
}

impl MkillumRun<'_> {
    /// mkillum for one window, its data files' directory on `raypath` (with the octree's) and
    /// checked against those in `earlier`.
    fn window(&self, name: &str, text: &str, raypath: &[PathBuf], earlier: &[PathBuf]) -> Result<Window, Error> {
        let input = write_file(self.dir, &format!("{name}_cfs.rad"), text)?;
        // A fresh directory per window and pass: mkillum never overwrites its data files, and
        // a later pass renders the earlier one's.
        let wdir = match self.pass {
            0 => self.dir.join(format!("mkillum_{name}")),
            p => self.dir.join(format!("mkillum_{name}_pass{}", p + 1)),
        };
        if wdir.exists() {
            std::fs::remove_dir_all(&wdir).map_err(io_err(&wdir))?;
        }
        std::fs::create_dir_all(&wdir).map_err(io_err(&wdir))?;
        let (out, log) = run_mkillum(self.engine, self.prog, self.options, self.octree, &input, &wdir, raypath)
            .map_err(|what| Error::Mkillum { window: name.to_string(), what })?;
        check_names(&wdir, earlier).map_err(|what| Error::Mkillum { window: name.to_string(), what })?;
        let illum = write_file(self.dir, &format!("{name}_illum.rad"), &out)?;
        // oconv warns about a file with no objects, which the scene treats as an error.
        let illum = (!out.starts_with(NO_LIGHT)).then_some(illum);
        let reflects = out.lines().any(|l| l.starts_with(REFLECTION_NOTES[0]) || l.starts_with(REFLECTION_NOTES[1]));
        Ok(Window { illum, log, dir: wdir, reflects })
    }
}

impl Scene {
    /// Every CFS surface's mkillum input: the CFS windows', then those given as text.
    fn cfs_surfaces(&self) -> Result<Vec<(String, String)>, Error> {
        let mut v = Vec::new();
        for w in &self.windows {
            if let Pane::Cfs { xml, settings } = &w.pane {
                let xml_abs = xml.canonicalize().map_err(io_err(xml))?;
                v.push((w.name.clone(), Scene::cfs_text(w, &xml_abs, settings)));
            }
        }
        v.extend(self.cfs_inputs.iter().cloned());
        Ok(v)
    }
}

/// The data-file base (`f=`) of each window's mkillum: its name (letters, digits, `_`) plus
/// `_illum`, numbered if two names look alike. Every window's mkillum directory is on
/// RAYPATH, and Radiance takes the first file of a name that it finds there (and loads a
/// function file once per name): windows that all wrote `illum.cal`, `illum1.dat` ... were
/// rendered with the first window's files (its distributions, and its polygons' corners in
/// the `r=c` function files).
fn data_bases(cfs: &[(String, String)]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for (k, (name, _)) in cfs.iter().enumerate() {
        let slug: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
        let mut base = format!("{slug}_illum");
        if out.contains(&base) {
            base = format!("{slug}{k}_illum");
        }
        out.push(base);
    }
    out
}

/// A file mkillum wrote in `wdir` whose name is already in an earlier window's directory
/// with other contents (an `f=`/`m=` of the user's that gives two windows the same names)
/// would be shadowed. Equal files are fine (the basis's `.cal`, named by its hash).
fn check_names(wdir: &Path, search: &[PathBuf]) -> Result<(), String> {
    let entries = std::fs::read_dir(wdir).map_err(|e| format!("{}: {e}", wdir.display()))?;
    for e in entries.flatten() {
        let name = e.file_name();
        let differs = |d: &&PathBuf| {
            let other = d.join(&name);
            other.exists() && std::fs::read(&other).ok() != std::fs::read(e.path()).ok()
        };
        if let Some(d) = search.iter().find(differs) {
            return Err(format!(
                "it wrote {}, a name {} already has: Radiance would render this window with the other file; give the windows different m= or f=",
                name.to_string_lossy(),
                d.display()
            ));
        }
    }
    Ok(())
}

/// How mkillum's output begins the comment on a room-side reflection it left out or carried.
pub const REFLECTION_NOTES: [&str; 2] = ["# k=n: ", "# k=e: "];

/// What a window's illum file says when mkillum wrote nothing for it.
const NO_LIGHT: &str = "# mkillum wrote nothing: no light reached this window";

/// `oconv -f files... > out`, run in `dir`, with the engine on PATH and `search` on RAYPATH.
fn oconv(
    engine: &Engine,
    dir: &Path,
    files: &[PathBuf],
    search: &[PathBuf],
    out: &Path,
) -> Result<(), Error> {
    let extra: Vec<&Path> = search.iter().map(PathBuf::as_path).collect();
    let mut c = engine.command_with("oconv", &extra);
    c.current_dir(dir)
        .arg("-f")
        .args(files);
    let o = c.output().map_err(|source| radiance::Error::Spawn {
        program: "oconv".into(),
        source,
    })?;
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    if !o.status.success() {
        let args: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
        return Err(radiance::Error::Failed {
            program: "oconv".into(),
            args: format!("-f {}", args.join(" ")),
            status: o.status.to_string(),
            stderr,
        }
        .into());
    }
    // A `!command` that fails does not fail oconv; its complaint on stderr is the only trace.
    if !stderr.trim().is_empty() {
        return Err(Error::Invalid(format!("oconv: {}", stderr.trim())));
    }
    crate::fsutil::write_bytes_atomic(out, &o.stdout).map_err(io_err(out))
}

/// Runs our mkillum like upstream's: `mkillum [rtrace options] octree < input > output`.
fn run_mkillum(
    engine: &Engine,
    prog: &Path,
    ro: &RenderOptions,
    octree: &Path,
    input: &Path,
    cwd: &Path,
    search: &[PathBuf],
) -> Result<(String, String), String> {
    let mut c = std::process::Command::new(prog);
    let extra: Vec<&Path> = search.iter().map(PathBuf::as_path).collect();
    c.env("RAYPATH", engine.raypath(&extra));
    c.args(ro.to_args()).arg(octree).current_dir(cwd);
    let f = std::fs::File::open(input).map_err(|e| format!("{}: {e}", input.display()))?;
    c.stdin(f)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let child = c
        .spawn()
        .map_err(|e| format!("cannot run {}: {e}", prog.display()))?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    let out = child
        .wait_with_output()
        .map_err(|e| format!("cannot run {}: {e}", prog.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if !out.status.success() {
        return Err(format!(
            "{} exited with {}: {}",
            prog.display(),
            out.status,
            stderr.trim()
        ));
    }
    let text = String::from_utf8(out.stdout).map_err(|_| "its output is not text".to_string())?;
    // No light reached the window (a sun behind the façade, below the horizon): mkillum rightly
    // drops it and writes only comments; the scene is the room without that window's light.
    if text.lines().all(|l| l.trim().is_empty() || l.trim_start().starts_with('#')) {
        return Ok((format!("{NO_LIGHT}\n{text}"), stderr));
    }
    Ok((text, stderr))
}
