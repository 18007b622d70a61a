//! Drop-in mkillum: upstream's, plus the BSDF input it lost in 2012 (`d=file.xml`, `u=`,
//! `t=`). See docs/mkillum.md.
//!
//! Input without a BSDF is handed to the engine's mkillum unchanged (byte-identical output).
//! With a BSDF, we read the input ourselves: BSDF polygons and rings are computed here
//! ([`sampling`], [`output`]); other selected surfaces go one by one to upstream.

pub mod direct;
pub mod emit_blackroom;
pub mod emit_cellmean;
pub mod geometry;
pub mod interp;
pub mod options;
pub mod output;
pub mod reflection;
pub mod sampling;
pub mod scene;
pub mod sources;
pub mod upstream;

pub use options::{Invocation, MkillumArgs, Settings, parse_command_line};

use crate::bsdf::{self, Direction, Wavelength};
use crate::engine::Engine;
use geometry::{Frame, Surface};
use options::Select;
use scene::{Item, Prim};
use std::collections::{HashMap, HashSet};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{origin}: {what}")]
    Input { origin: String, what: String },
    #[error("{origin}: cannot find BSDF file '{file}' (d= on {set_at}; searched: {searched})")]
    BsdfNotFound {
        origin: String,
        file: String,
        set_at: String,
        searched: String,
    },
    #[error("{origin}: BSDF file {file} (d= on {set_at}): {source}")]
    Bsdf {
        origin: String,
        file: String,
        set_at: String,
        source: bsdf::Error,
    },
    #[error("{origin}: {ptype} '{name}': {what}")]
    Surface {
        origin: String,
        ptype: String,
        name: String,
        what: String,
    },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Engine(#[from] crate::engine::EngineError),
    #[error(transparent)]
    Radiance(#[from] crate::radiance::Error),
    #[error("{0}")]
    Upstream(String),
}

/// What a run did (for callers of the API).
#[derive(Debug, Default)]
pub struct Summary {
    /// The run went to the engine's mkillum unchanged.
    pub passthrough: bool,
    /// Per BSDF surface: name and how its light sources were handled.
    pub bsdf_surfaces: Vec<(String, sampling::Sources)>,
    pub exit_code: i32,
}

/// Entry point of the `mkillum` binary; returns the exit code.
pub fn cli_main() -> i32 {
    cli_main_with(std::env::args().skip(1).collect())
}

/// [`cli_main`] on the arguments `argv` (the program's name left off): for hosts whose own
/// command line is not mkillum's (the Python package's `cfsrad-mkillum` script).
pub fn cli_main_with(argv: Vec<String>) -> i32 {
    crate::interrupt::install();
    let code = cli_run(argv);
    if crate::interrupt::interrupted() {
        eprintln!("mkillum: interrupted");
        return 130;
    }
    code
}

fn cli_run(argv: Vec<String>) -> i32 {
    let engine = match Engine::ensure() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("mkillum: fatal - {e}");
            return 1;
        }
    };
    let args = match parse_command_line(&argv) {
        Invocation::Upstream(a) => {
            return upstream::run_whole(engine, &a, None).unwrap_or_else(|e| {
                eprintln!("mkillum: fatal - {e}");
                1
            });
        }
        Invocation::Run(a) => a,
    };
    match run(&args) {
        Ok(s) => s.exit_code,
        // The error is the killed child's: say "interrupted" only (cli_main).
        Err(_) if crate::interrupt::interrupted() => 1,
        Err(e) => {
            eprintln!("mkillum: fatal - {e}");
            1
        }
    }
}

/// Runs mkillum: reads the input (files after `<`, else standard input), writes the scene to
/// standard output (or `o=` files) and the data files to the working directory.
pub fn run(args: &MkillumArgs) -> Result<Summary, Error> {
    let engine = Engine::ensure()?;
    let mut inputs: Vec<(String, String)> = Vec::new();
    let mut stdin_bytes = None;
    if args.inputs.is_empty() {
        let mut b = Vec::new();
        std::io::stdin()
            .read_to_end(&mut b)
            .map_err(|source| Error::Io {
                path: "(standard input)".into(),
                source,
            })?;
        inputs.push((
            "(standard input)".into(),
            String::from_utf8_lossy(&b).into_owned(),
        ));
        stdin_bytes = Some(b);
    } else {
        for f in &args.inputs {
            match std::fs::read(f) {
                Ok(b) => inputs.push((
                    f.display().to_string(),
                    String::from_utf8_lossy(&b).into_owned(),
                )),
                // Upstream's own message for a missing input.
                Err(_) => {
                    return Ok(Summary {
                        passthrough: true,
                        exit_code: upstream::run_whole(engine, &args.argv, None)?,
                        ..Default::default()
                    });
                }
            }
        }
    }
    if !inputs.iter().any(|(_, t)| options::uses_bsdf(t)) {
        let code = upstream::run_whole(engine, &args.argv, stdin_bytes.as_deref())?;
        return Ok(Summary {
            passthrough: true,
            exit_code: code,
            ..Default::default()
        });
    }
    let mut m = Mkillum::new(engine, args)?;
    let result = m.process(&inputs);
    if result.is_err() {
        m.discard();
    }
    result?;
    m.commit()?;
    Ok(Summary {
        passthrough: false,
        bsdf_surfaces: m.bsdf_done,
        exit_code: 0,
    })
}

/// A file's transmission matrix for mkillum, its R, G, B matrices, its room-side reflection.
type Loaded = (bsdf::Matrix, Option<std::sync::Arc<[bsdf::Matrix; 3]>>, Option<reflection::Reflectance>);

/// A file to write when the run has succeeded.
enum Staged {
    Text(String),
    Move(PathBuf),
}

struct Mkillum<'a> {
    engine: &'a Engine,
    args: &'a MkillumArgs,
    st: Settings,
    namer: output::Namer,
    /// Scene text per destination (None = standard output), in order of first use.
    outputs: Vec<(Option<String>, String)>,
    current: usize,
    headed: HashSet<usize>,
    staged: Vec<(PathBuf, Staged)>,
    bsdfs: HashMap<(PathBuf, options::Block), Loaded>,
    candidates: std::cell::OnceCell<Vec<sources::Source>>,
    scratch: tempfile::TempDir,
    delegated: usize,
    warned: HashSet<String>,
    bsdf_done: Vec<(String, sampling::Sources)>,
    surface_count: u64,
}

impl<'a> Mkillum<'a> {
    fn new(engine: &'a Engine, args: &'a MkillumArgs) -> Result<Mkillum<'a>, Error> {
        let scratch = tempfile::Builder::new()
            .prefix("cfsrad-mkillum")
            .tempdir()
            .map_err(|source| Error::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        Ok(Mkillum {
            engine,
            args,
            st: Settings::default(),
            namer: output::Namer::default(),
            outputs: vec![(None, String::new())],
            current: 0,
            headed: HashSet::new(),
            staged: Vec::new(),
            bsdfs: HashMap::new(),
            candidates: Default::default(),
            scratch,
            delegated: 0,
            warned: HashSet::new(),
            bsdf_done: Vec::new(),
            surface_count: 0,
        })
    }

    fn warn(&mut self, msg: &str) {
        if self.warned.insert(msg.to_string()) {
            eprintln!("mkillum: warning - {msg}");
        }
    }

    fn out(&mut self) -> &mut String {
        &mut self.outputs[self.current].1
    }

    fn header(&mut self) {
        if self.headed.insert(self.current) {
            let shown: Vec<&str> = self
                .args
                .argv
                .iter()
                .take_while(|a| *a != "<")
                .map(String::as_str)
                .collect();
            let h = format!("# mkillum {}\n#@mkillum !\n", shown.join(" "));
            self.out().push_str(&h);
        }
    }

    fn process(&mut self, inputs: &[(String, String)]) -> Result<(), Error> {
        let run_cmd = |cmd: &str| sources::run_command(self.engine, cmd);
        let mut items = Vec::new();
        for (name, text) in inputs {
            scene::read(text, name, &run_cmd, &mut items)?;
        }
        for item in items {
            match item {
                Item::Comment(c) => {
                    let o = self.out();
                    o.push_str(&c);
                    o.push('\n');
                }
                Item::Options { rest, origin } => self.options_line(&rest, &origin),
                Item::Prim(p) => {
                    self.header();
                    self.prim(p)?;
                }
            }
        }
        Ok(())
    }

    fn options_line(&mut self, rest: &str, origin: &str) {
        self.header();
        let before = self.st.output.clone();
        let bsdf_before = self.st.bsdf.clone();
        let o = options::apply_line(rest, &mut self.st);
        if self.st.bsdf.is_some() && self.st.bsdf != bsdf_before {
            self.st.bsdf_origin = origin.to_string();
        }
        if o.errors > 0 {
            eprintln!(
                "mkillum: warning - {origin}: {} error(s) in option line:",
                o.errors
            );
            eprintln!("mkillum: #@mkillum{rest}");
            for m in &o.messages {
                eprintln!("mkillum:   {m}");
            }
            let t = format!(
                "# mkillum: the following option line has {} error(s):\n",
                o.errors
            );
            self.out().push_str(&t);
        }
        let echo = format!("# mkillum{rest}\n");
        self.out().push_str(&echo);
        if o.renamed {
            self.namer.restart();
        }
        if self.st.output != before {
            let dest = self.st.output.clone();
            self.current = match self.outputs.iter().position(|(d, _)| *d == dest) {
                Some(k) => k,
                None => {
                    self.outputs.push((dest, String::new()));
                    self.outputs.len() - 1
                }
            };
        }
    }

    fn prim(&mut self, p: Prim) -> Result<(), Error> {
        let surface = matches!(p.ptype.as_str(), "polygon" | "sphere" | "ring");
        if self.st.select == Select::None && p.modifier == "void" && surface {
            return Ok(());
        }
        if !surface || !self.st.select.selects(&p.modifier) {
            scene::write_prim(&p, self.out());
            return Ok(());
        }
        self.surface_count += 1;
        match (&self.st.bsdf, p.ptype.as_str()) {
            (Some(_), "polygon" | "ring") => self.bsdf_surface(&p),
            (Some(_), _) => {
                self.warn(&format!(
                    "{}: {} '{}': BSDF ignored (only polygons and rings take one)",
                    p.origin, p.ptype, p.name
                ));
                self.delegate(&p)
            }
            (None, _) => self.delegate(&p),
        }
    }

    fn delegate(&mut self, p: &Prim) -> Result<(), Error> {
        let tmp = upstream::tmp_base(self.delegated);
        self.delegated += 1;
        let d = upstream::delegate(self.engine, self.args, &self.st, p, &tmp)?;
        for l in d.stderr.lines() {
            match l.strip_prefix("mkillum: warning - ") {
                Some(w) => self.warn(w),
                None => eprintln!("{l}"),
            }
        }
        let mut text = d.text;
        if !d.files.is_empty() {
            let colour = d.files.len() == 3;
            let names = self.namer.next(&self.st, Path::new("."), colour);
            // Upstream lists R, G, B in that order, as our names are.
            for (t, n) in d.files.iter().zip(&names) {
                text = text.replace(t.as_str(), n);
                self.staged
                    .push((PathBuf::from(n), Staged::Move(PathBuf::from(t))));
            }
        }
        self.out().push_str(&text);
        if !text.ends_with('\n') {
            self.out().push('\n');
        }
        Ok(())
    }

    /// The file's transmission for mkillum (Visible), R, G, B matrices when it has CIE-X
    /// and CIE-Z blocks for the same direction, and its room-side reflection.
    fn load_bsdf(&mut self, name: &str, origin: &str) -> Result<Loaded, Error> {
        let path = if name.starts_with('.') || name.starts_with('/') {
            Some(PathBuf::from(name))
        } else if let Some(rest) = name.strip_prefix('~') {
            let home = std::env::var_os("HOME")
                .map(PathBuf::from)
                .unwrap_or_default();
            Some(home.join(rest.trim_start_matches('/')))
        } else {
            upstream::search_dirs(self.engine)
                .into_iter()
                .map(|d| d.join(name))
                .find(|p| p.is_file())
        };
        let Some(path) = path.filter(|p| p.is_file()) else {
            let searched = if name.starts_with(['.', '/', '~']) {
                "not searched: the name starts with '.', '/' or '~'".to_string()
            } else {
                upstream::search_dirs(self.engine)
                    .iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(":")
            };
            return Err(Error::BsdfNotFound {
                origin: origin.into(),
                file: name.into(),
                set_at: self.st.bsdf_origin.clone(),
                searched,
            });
        };
        let block = self.st.block;
        if let Some(l) = self.bsdfs.get(&(path.clone(), block)) {
            return Ok(l.clone());
        }
        let (any, notes) = bsdf::read_any(&path).map_err(|source| Error::Bsdf {
            origin: origin.into(),
            file: name.into(),
            set_at: self.st.bsdf_origin.clone(),
            source,
        })?;
        for n in notes {
            self.warn(&format!("{origin}: BSDF file {name}: {n}"));
        }
        // A one-sided tree gets its other transmission block from reciprocity: not the user's
        // data, so no warning that the two disagree.
        let mut both_given = true;
        let f = match any {
            bsdf::AnyBsdf::Matrix(f) => f,
            bsdf::AnyBsdf::Tree(t) => {
                both_given = t.block(Direction::TransmissionFront).is_some() && t.block(Direction::TransmissionBack).is_some();
                // Rebinned on the fly; docs/bsdf-files.md has what this costs in resolution.
                let k = crate::basis::standard(crate::basis::KLEMS_FULL);
                self.warn(&format!(
                    "{origin}: BSDF file {name} is a tensor tree (TensorTree{}): its transmission is integrated over LBNL/Klems Full patches (145 x 145) for mkillum",
                    t.ndim
                ));
                let (f, more) = t.to_bsdf_file(&k, &k);
                for n in more {
                    self.warn(&format!("{origin}: BSDF file {name}: {n}"));
                }
                f
            }
        };
        let front = f.component(Direction::TransmissionFront, Wavelength::Visible);
        let back = f.component(Direction::TransmissionBack, Wavelength::Visible);
        let missing = |what: &str| Error::Input {
            origin: origin.into(),
            what: format!("BSDF file {name} has no visible {what}, which mkillum needs (w= chooses the block)"),
        };
        use options::Block;
        let use_back = match block {
            Block::Front => false,
            Block::Back => true,
            Block::Auto => front.is_none(),
        };
        let mut m = if use_back {
            let c = back.ok_or_else(|| {
                missing(if block == Block::Auto {
                    "transmission data ('Transmission Front' or 'Transmission Back')"
                } else {
                    "'Transmission Back' data"
                })
            })?;
            if block == Block::Auto {
                self.warn(&format!(
                    "{origin}: BSDF file {name} has only 'Transmission Back'; its reverse (reciprocity, as Radiance's BSDF material) gives the light entering the room"
                ));
            }
            bsdf::analysis::reverse(&c.matrix)
        } else {
            front
                .ok_or_else(|| {
                    missing(if back.is_some() {
                        "'Transmission Front' data (it has 'Transmission Back': w=b or w=a uses it)"
                    } else {
                        "transmission data ('Transmission Front' or 'Transmission Back')"
                    })
                })?
                .matrix
                .clone()
        };
        if !use_back
            && both_given
            && let Some(d) = bsdf::analysis::block_disagreement(&f).filter(|d| d.significant())
        {
            self.warn(&format!(
                "{origin}: BSDF file {name}: {}; mkillum uses the front block (w=b for the back one), so the BSDF material will give a different answer",
                d.describe(&m.cols)
            ));
        }
        for v in &mut m.data {
            // As upstream: negative BSDF values count as zero.
            if !(*v > 0.0) {
                *v = 0.0;
            }
        }
        // Colour: the same block (or its reverse) of CIE-X and CIE-Z, in the bases of Y.
        let dir = if use_back { Direction::TransmissionBack } else { Direction::TransmissionFront };
        let pick = |w: Wavelength| {
            f.component(dir, w).map(|c| {
                let x = if use_back { bsdf::analysis::reverse(&c.matrix) } else { c.matrix.clone() };
                if x.cols.same_definition(&m.cols) && x.rows.same_definition(&m.rows) {
                    x
                } else {
                    bsdf::rebin(&x, m.cols.clone(), m.rows.clone())
                }
            })
        };
        let rgb = match (pick(Wavelength::CieX), pick(Wavelength::CieZ)) {
            (Some(x), Some(z)) => Some(std::sync::Arc::new(bsdf::colour::rgb_matrices(&x, &m, &z))),
            _ => None,
        };
        let loaded = (m, rgb, reflection::room_side(&f));
        self.bsdfs.insert((path, block), loaded.clone());
        Ok(loaded)
    }

    fn bsdf_surface(&mut self, p: &Prim) -> Result<(), Error> {
        let st = self.st.clone();
        let name = st.bsdf.clone().expect("bsdf set");
        let (matrix, rgb, refl) = self.load_bsdf(&name, &p.origin)?;
        let bad = |what: String| Error::Surface {
            origin: p.origin.clone(),
            ptype: p.ptype.clone(),
            name: p.name.clone(),
            what,
        };
        let surf = Surface::of(p).map_err(bad)?;
        let frame = Frame::new(surf.normal, st.up.vector()).ok_or_else(|| {
            bad(format!("the up direction u={} is along the surface normal, so the BSDF's azimuth is undefined; choose another u=", st.up.show()))
        })?;
        let ctx = sampling::Context {
            engine: self.engine,
            args: self.args,
            sources: &self.candidates,
            scratch: self.scratch.path(),
        };
        let seed = 0x6d6b_696c_6c75_6d00 ^ self.surface_count;
        let samples = st.samples.max(0) as usize;
        let inc = sampling::incoming(
            &ctx,
            &surf,
            &frame,
            &matrix.cols,
            samples,
            st.thickness,
            st.interpolate,
            seed,
        )?;
        for w in &inc.warnings {
            self.warn(&format!("{}: {} '{}': {w}", p.origin, p.ptype, p.name));
        }
        let (ninc, nout) = (matrix.ninc(), matrix.nout());
        let mut rad = vec![[0.0; 3]; nout];
        // c=d / c=a with CIE-X and CIE-Z blocks: each channel through its own matrix.
        let rgb = rgb.filter(|_| st.colour != options::Colour::None);
        for o in 0..nout {
            let row = &matrix.data[o * ninc..(o + 1) * ninc];
            for (i, (f, e)) in row.iter().zip(&inc.e).enumerate() {
                if *f != 0.0 || rgb.is_some() {
                    for c in 0..3 {
                        let fc = rgb.as_ref().map_or(*f, |m| m[c].data[o * ninc + i]);
                        rad[o][c] += fc * e[c];
                    }
                }
            }
        }
        self.bsdf_done.push((p.name.clone(), inc.sources.clone()));
        let em = output::Emitter {
            prim: p,
            frame,
            settings: &st,
            radiance: &rad,
            rows: &matrix.rows,
        };
        match output::emit(&em, &mut self.namer, Path::new(".")) {
            Some(e) => {
                self.out().push_str(&e.text);
                if let Some(r) = refl.filter(|_| st.reflect) {
                    let rgb = if st.colour == options::Colour::None { [r.grey; 3] } else { r.rgb };
                    let t = reflection::layer_text(p, &surf, &st.material, rgb);
                    self.out().push_str(&t);
                }
                for (f, t) in e.files {
                    self.staged.push((PathBuf::from(f), Staged::Text(t)));
                }
            }
            None => {
                self.warn(&format!(
                    "{}: {} '{}': no light leaves it through the BSDF (average brightness not above b={}); {}",
                    p.origin,
                    p.ptype,
                    p.name,
                    st.min_bright,
                    if p.modifier == "void" { "left out" } else { "kept as it was" }
                ));
                if p.modifier != "void" {
                    scene::write_prim(p, self.out());
                }
            }
        }
        Ok(())
    }

    /// Removes what a failed run left (upstream's data files under temporary names).
    fn discard(&mut self) {
        for (_, s) in &self.staged {
            if let Staged::Move(t) = s {
                let _ = std::fs::remove_file(t);
            }
        }
        self.staged.clear();
    }

    /// Writes the staged files and the scene text; on a failure (a full disk, Ctrl-C) the
    /// files this run already wrote are removed again, so that no partial set remains.
    fn commit(&mut self) -> Result<(), Error> {
        let mut written: Vec<PathBuf> = Vec::new();
        let r = self.commit_into(&mut written);
        if r.is_err() {
            for p in &written {
                let _ = std::fs::remove_file(p);
            }
            self.discard();
        }
        r
    }

    fn commit_into(&mut self, written: &mut Vec<PathBuf>) -> Result<(), Error> {
        crate::interrupt::check().map_err(|e| Error::Upstream(e.to_string()))?;
        while !self.staged.is_empty() {
            let (dest, s) = self.staged.remove(0);
            match s {
                Staged::Text(t) => {
                    crate::fsutil::write_bytes_atomic(&dest, t.as_bytes()).map_err(|source| {
                        Error::Io {
                            path: dest.clone(),
                            source,
                        }
                    })?
                }
                Staged::Move(t) => std::fs::rename(&t, &dest).map_err(|source| {
                    let _ = std::fs::remove_file(&t);
                    Error::Io {
                        path: dest.clone(),
                        source,
                    }
                })?,
            }
            written.push(dest);
        }
        let mut stdout_text = None;
        for (dest, text) in std::mem::take(&mut self.outputs) {
            match dest {
                None => stdout_text = Some(text),
                Some(f) => {
                    let p = PathBuf::from(&f);
                    crate::fsutil::write_bytes_atomic(&p, text.as_bytes()).map_err(|source| {
                        Error::Io {
                            path: p.clone(),
                            source,
                        }
                    })?;
                    written.push(p);
                }
            }
        }
        if let Some(t) = stdout_text {
            let mut so = std::io::stdout().lock();
            so.write_all(t.as_bytes())
                .and_then(|_| so.flush())
                .map_err(|source| Error::Io {
                    path: "(standard output)".into(),
                    source,
                })?;
        }
        Ok(())
    }
}

