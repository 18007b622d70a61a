//! One run over the input: the settings that `#@mkillum` lines change as it goes, the scene
//! text per destination, and the surfaces handed to upstream one by one.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use super::commit::Staged;
use super::load::Loaded;
use super::options::{self, MkillumArgs, Select, Settings};
use super::scene::{self, Item, Prim};
use super::{Error, output, sampling, sources, upstream};
use crate::engine::Engine;

/// The state of one run.
pub(super) struct Mkillum<'a> {
    pub(super) engine: &'a Engine,
    pub(super) args: &'a MkillumArgs,
    pub(super) st: Settings,
    pub(super) namer: output::Namer,
    /// Scene text per destination (None = standard output), in order of first use.
    pub(super) outputs: Vec<(Option<String>, String)>,
    pub(super) current: usize,
    pub(super) headed: HashSet<usize>,
    pub(super) staged: Vec<(PathBuf, Staged)>,
    pub(super) bsdfs: HashMap<(PathBuf, options::Block), Loaded>,
    pub(super) candidates: std::cell::OnceCell<Vec<sources::Source>>,
    pub(super) scratch: tempfile::TempDir,
    pub(super) delegated: usize,
    pub(super) warned: HashSet<String>,
    pub(super) bsdf_done: Vec<(String, sampling::Sources)>,
    pub(super) surface_count: u64,
}

impl<'a> Mkillum<'a> {
    pub(super) fn new(engine: &'a Engine, args: &'a MkillumArgs) -> Result<Mkillum<'a>, Error> {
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

    pub(super) fn warn(&mut self, msg: &str) {
        if self.warned.insert(msg.to_string()) {
            eprintln!("mkillum: warning - {msg}");
        }
    }

    pub(super) fn out(&mut self) -> &mut String {
        &mut self.outputs[self.current].1
    }

    pub(super) fn header(&mut self) {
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

    pub(super) fn process(&mut self, inputs: &[(String, String)]) -> Result<(), Error> {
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
}
