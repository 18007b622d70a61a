//! The user's Radiance files, read with the same scene reader as mkillum's (comments,
//! `!command` lines run in the model's directory with the engine's programs).

use std::path::Path;

use super::{Error, Origin, Polygon};
use crate::mkillum::scene::{Item, Prim};

/// Every primitive of `file` (commands run in `root`).
pub fn read(file: &Path, root: &Path) -> Result<Vec<Prim>, Error> {
    let whole = Origin::new(file, 0);
    let text = std::fs::read_to_string(file).map_err(|e| Error::at(&whole, format!("cannot read: {e}")))?;
    let name = file.display().to_string();
    let run = |cmd: &str| -> Result<String, String> {
        let engine = crate::engine::Engine::ensure().map_err(|e| format!("'!{cmd}' needs the Radiance engine: {e}"))?;
        crate::mkillum::sources::run_command_in(engine, cmd, Some(root))
    };
    let mut items = Vec::new();
    crate::mkillum::scene::read(&text, &name, &run, &mut items).map_err(|e| reorigin(e, file))?;
    Ok(items.into_iter().filter_map(|i| if let Item::Prim(p) = i { Some(p) } else { None }).collect())
}

/// mkillum's messages say "name, line N"; ours say "name:N".
fn reorigin(e: crate::mkillum::Error, file: &Path) -> Error {
    match e {
        crate::mkillum::Error::Input { origin, what } => Error::at(&parse_origin(&origin, file), what),
        other => Error::at(&Origin::new(file, 0), other.to_string()),
    }
}

/// The file and line of a primitive read by [`read`].
pub fn origin(p: &Prim, file: &Path) -> Origin {
    parse_origin(&p.origin, file)
}

fn parse_origin(s: &str, file: &Path) -> Origin {
    match s.rsplit_once(", line ") {
        Some((name, l)) => {
            let line = l.trim().parse().unwrap_or(0);
            // Lines of a command's output are its own; name the file that ran it.
            if name.starts_with("command '") { Origin::new(file, 0) } else { Origin::new(Path::new(name), line) }
        }
        None => Origin::new(file, 0),
    }
}

/// The polygons among `prims`.
pub fn polygons(prims: &[Prim], file: &Path) -> Result<Vec<Polygon>, Error> {
    let mut out = Vec::new();
    for p in prims.iter().filter(|p| p.ptype == "polygon") {
        let o = origin(p, file);
        if p.rargs.len() < 9 || p.rargs.len() % 3 != 0 {
            return Err(Error::at(&o, format!("polygon '{}': expected 3 reals per vertex and 3 vertices or more, found {} reals", p.name, p.rargs.len())));
        }
        let vertices = p.rargs.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        out.push(Polygon { modifier: p.modifier.clone(), name: p.name.clone(), vertices, origin: o });
    }
    Ok(out)
}

/// Materials and other modifiers defined in `prims` (their names).
pub fn modifiers_defined(prims: &[Prim]) -> Vec<String> {
    const SURFACES: [&str; 10] = ["polygon", "sphere", "bubble", "ring", "cone", "cup", "cylinder", "tube", "source", "mesh"];
    prims.iter().filter(|p| !SURFACES.contains(&p.ptype.as_str()) && p.ptype != "instance").map(|p| p.name.clone()).collect()
}
