//! The scene's objects as an octree holds them: its own frozen copy, or the scene files and
//! `!command`s an octree made without `-f` names, read as upstream reads them; each
//! modifier and alias target resolved to the object it names.

use super::super::Error;
use super::super::scene::{self, Item};
use super::{Obj, is_modifier};
use crate::engine::Engine;
use crate::radiance::octree;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The objects of a frozen octree (its modifiers already indices; an alias names its
/// target, or without a name has it as its modifier).
pub(super) fn frozen(objects: Vec<octree::Object>, path: &Path) -> Vec<Obj> {
    let origin = path.display().to_string();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut objs = Vec::with_capacity(objects.len());
    for (k, o) in objects.into_iter().enumerate() {
        let target = match (o.otype.as_str(), o.sargs.first()) {
            ("alias", Some(t)) => names.get(t).copied(),
            ("alias", None) => o.modifier,
            _ => None,
        };
        if is_modifier(&o.otype) {
            names.insert(o.name.clone(), k);
        }
        objs.push(Obj::from_octree(o, target, origin.clone()));
    }
    objs
}

/// The scene files of an octree made without `-f`, read as upstream reads them.
pub(super) fn scene_files(engine: &Engine, files: &[String], octree: &Path) -> Result<Vec<Obj>, Error> {
    let run = |cmd: &str| run_command(engine, cmd);
    let mut items = Vec::new();
    for f in files {
        if let Some(cmd) = f.strip_prefix('!') {
            let text = run(cmd).map_err(|what| Error::Input {
                origin: format!("octree {}", octree.display()),
                what,
            })?;
            scene::read(&text, &format!("command '{cmd}'"), &run, &mut items)?;
            continue;
        }
        let p = locate(engine, f).ok_or_else(|| Error::Input {
            origin: format!("octree {}", octree.display()),
            what: format!(
                "its scene file '{f}' is not there (an octree made without -f refers to its files; run mkillum where oconv ran, or make the octree with oconv -f)"
            ),
        })?;
        let text = std::fs::read(&p).map_err(|source| Error::Io {
            path: p.clone(),
            source,
        })?;
        scene::read(&String::from_utf8_lossy(&text), f, &run, &mut items)?;
    }
    resolve(items)
}

/// The primitives read, each modifier and alias target resolved to an earlier object by
/// name (as oconv did when it made the octree).
fn resolve(items: Vec<Item>) -> Result<Vec<Obj>, Error> {
    let mut objs: Vec<Obj> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    for it in items {
        let Item::Prim(p) = it else { continue };
        let look = |n: &str, names: &HashMap<String, usize>| -> Result<Option<usize>, Error> {
            if n == "void" {
                return Ok(None);
            }
            names.get(n).copied().map(Some).ok_or_else(|| Error::Input {
                origin: p.origin.clone(),
                what: format!(
                    "{} '{}': its modifier '{n}' is not defined before it (is the octree stale?)",
                    p.ptype, p.name
                ),
            })
        };
        let target = match (p.ptype.as_str(), p.sargs.first()) {
            ("alias", Some(t)) => look(t, &names)?,
            _ => None,
        };
        // `inherit alias new old`: new keeps old's modifier (its patterns).
        let modifier = if p.ptype == "alias" && p.modifier == "inherit" {
            target
        } else {
            look(&p.modifier, &names)?
        };
        if is_modifier(&p.ptype) {
            names.insert(p.name.clone(), objs.len());
        }
        objs.push(Obj {
            otype: p.ptype,
            modifier,
            target,
            name: p.name,
            sargs: p.sargs,
            rargs: p.rargs,
            origin: p.origin,
        });
    }
    Ok(objs)
}

/// A scene file or instance octree as upstream finds it: as named, else along RAYPATH.
pub(super) fn locate(engine: &Engine, name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_file() {
        return Some(p.to_path_buf());
    }
    if p.is_absolute() {
        return None;
    }
    super::super::upstream::search_dirs(engine)
        .into_iter()
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// Runs a scene `!command` with the engine's programs first on the PATH.
pub(in crate::mkillum) fn run_command(engine: &Engine, cmd: &str) -> Result<String, String> {
    run_command_in(engine, cmd, None)
}

/// [`run_command`] in a given directory (a model's files name others relative to it).
pub(crate) fn run_command_in(engine: &Engine, cmd: &str, cwd: Option<&std::path::Path>) -> Result<String, String> {
    let mut c = std::process::Command::new("sh");
    if let Some(d) = cwd {
        c.current_dir(d);
    }
    let child = c
        .env("PATH", engine.search_path())
        .env("RAYPATH", super::super::upstream::raypath(engine))
        .arg("-c")
        .arg(cmd)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run command '{cmd}': {e}"))?;
    let _guard = crate::interrupt::ChildGuard::new(child.id());
    let o = child
        .wait_with_output()
        .map_err(|e| format!("cannot run command '{cmd}': {e}"))?;
    if !o.status.success() {
        return Err(format!(
            "command '{cmd}' failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

