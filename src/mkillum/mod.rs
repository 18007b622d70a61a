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

mod commit;
mod load;
mod session;
mod surface;

pub use options::{Invocation, MkillumArgs, Settings, parse_command_line};

use crate::bsdf;
use crate::engine::Engine;
use session::Mkillum;
use std::io::Read;
use std::path::PathBuf;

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
    let Inputs { texts: inputs, stdin } = match read_inputs(args)? {
        Some(read) => read,
        // Upstream's own message for a missing input.
        None => return passthrough(upstream::run_whole(engine, &args.argv, None)?),
    };
    if !inputs.iter().any(|(_, t)| options::uses_bsdf(t)) {
        return passthrough(upstream::run_whole(engine, &args.argv, stdin.as_deref())?);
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

fn passthrough(exit_code: i32) -> Result<Summary, Error> {
    Ok(Summary {
        passthrough: true,
        exit_code,
        ..Default::default()
    })
}

/// The input, read before anything runs.
struct Inputs {
    /// (name for messages, text) per input.
    texts: Vec<(String, String)>,
    /// Standard input's bytes, when it was the input (upstream gets them as they were).
    stdin: Option<Vec<u8>>,
}

/// The input files after `<`, else standard input; None when a file cannot be read.
fn read_inputs(args: &MkillumArgs) -> Result<Option<Inputs>, Error> {
    if args.inputs.is_empty() {
        let mut b = Vec::new();
        std::io::stdin()
            .read_to_end(&mut b)
            .map_err(|source| Error::Io {
                path: "(standard input)".into(),
                source,
            })?;
        let text = String::from_utf8_lossy(&b).into_owned();
        return Ok(Some(Inputs { texts: vec![("(standard input)".into(), text)], stdin: Some(b) }));
    }
    let mut inputs = Vec::new();
    for f in &args.inputs {
        match std::fs::read(f) {
            Ok(b) => inputs.push((f.display().to_string(), String::from_utf8_lossy(&b).into_owned())),
            Err(_) => return Ok(None),
        }
    }
    Ok(Some(Inputs { texts: inputs, stdin: None }))
}
