//! Finding the scene's light sources from the octree's own contents: a frozen octree's
//! scene, or the scene files (and `!command`s) an octree made without `-f` names; through
//! aliases and patterns to the material; into instances (their octrees, with the transform)
//! and meshes (their materials). No guessing over bytes.
//!
//! What upstream does with them (measured with rtrace and rcontrib 6.0a, see docs/mkillum.md):
//! a light-emitting surface of the top-level scene is a light source of the direct
//! calculation, and rcontrib attributes its light to the surface's own modifier (`-m`), an
//! alias or a material under a pattern included. Inside an instance or a mesh it is not: the
//! direct calculation never samples it, primary rays see it with `-dv+` and black with `-dv-`,
//! and a distant `source` there is not seen by any ray.

use super::Error;
use super::geometry::V3;
use super::scene::{self, Item};
use crate::engine::Engine;
use crate::radiance::octree;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One light-emitting surface of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The surface's own modifier: the name rcontrib attributes its light to.
    pub modifier: String,
    /// The light material it resolves to, and that material's type.
    pub material: String,
    pub mtype: String,
    pub shape: String,
    pub name: String,
    /// Where it was defined (file and line, or octree).
    pub origin: String,
    /// None at the top level; else the instances or mesh it is inside, outermost first.
    pub inside: Option<String>,
    /// A sphere around it in world coordinates (None for a distant `source`).
    pub bound: Option<(V3, f64)>,
    /// A `glow`'s radius of influence (world units).
    pub glow_radius: Option<f64>,
}

impl Source {
    /// How the direct calculation of upstream treats it.
    pub fn is_direct(&self) -> bool {
        self.inside.is_none() && !(self.mtype == "glow" && self.glow_radius == Some(0.0))
    }
    /// Inside an instance or mesh, seen black by rays with `-dv-`: mkillum must aim at it.
    pub fn needs_aiming(&self) -> bool {
        self.inside.is_some()
            && self.mtype != "illum"
            && !(self.mtype == "glow" && self.glow_radius == Some(0.0))
    }
    pub fn describe(&self) -> String {
        let mut s = format!(
            "{} '{}' (modifier '{}', {} '{}')",
            self.shape, self.name, self.modifier, self.mtype, self.material
        );
        if let Some(i) = &self.inside {
            s.push_str(&format!(", inside {i}"));
        }
        s
    }
}

/// Every light-emitting surface of the scene in `octree`, in scene order.
pub fn find(engine: &Engine, octree: &Path) -> Result<Vec<Source>, Error> {
    let mut out = Vec::new();
    let mut f = Finder { engine, depth: 0 };
    f.octree(octree, &Xform::identity(), None, &mut out)?;
    Ok(out)
}

/// An object of either origin, its modifier resolved to an index.
struct Obj {
    otype: String,
    modifier: Option<usize>,
    /// An alias's target.
    target: Option<usize>,
    name: String,
    sargs: Vec<String>,
    rargs: Vec<f64>,
    origin: String,
}

const LIGHTS: [&str; 4] = ["light", "illum", "glow", "spotlight"];
/// Modifiers between a surface and its material that change nothing about its being a source.
const PATTERNS: [&str; 14] = [
    "texfunc",
    "texdata",
    "colorfunc",
    "brightfunc",
    "colordata",
    "brightdata",
    "colorpict",
    "colortext",
    "brighttext",
    "spectrum",
    "specfile",
    "specfunc",
    "specdata",
    "specpict",
];
const SURFACES: [&str; 9] = [
    "polygon", "sphere", "bubble", "source", "ring", "cylinder", "tube", "cone", "cup",
];
/// Instances and meshes inside instances, no deeper than this.
const MAX_DEPTH: usize = 16;

struct Finder<'a> {
    engine: &'a Engine,
    depth: usize,
}

impl Finder<'_> {
    fn octree(
        &mut self,
        path: &Path,
        xf: &Xform,
        inside: Option<&str>,
        out: &mut Vec<Source>,
    ) -> Result<(), Error> {
        let oct = octree::read(path).map_err(|e| Error::Upstream(e.to_string()))?;
        let objs = if oct.frozen() {
            let origin = path.display().to_string();
            let mut names: HashMap<String, usize> = HashMap::new();
            let mut objs = Vec::with_capacity(oct.objects.len());
            for (k, o) in oct.objects.into_iter().enumerate() {
                // An alias names its target, or (no name) has it as its modifier.
                let target = match (o.otype.as_str(), o.sargs.first()) {
                    ("alias", Some(t)) => names.get(t).copied(),
                    ("alias", None) => o.modifier,
                    _ => None,
                };
                if !SURFACES.contains(&o.otype.as_str())
                    && o.otype != "instance"
                    && o.otype != "mesh"
                {
                    names.insert(o.name.clone(), k);
                }
                objs.push(Obj {
                    otype: o.otype,
                    modifier: o.modifier,
                    target,
                    name: o.name,
                    sargs: o.sargs,
                    rargs: o.rargs,
                    origin: origin.clone(),
                });
            }
            objs
        } else {
            self.scene_files(&oct.files, path)?
        };
        self.objects(&objs, xf, inside, out)
    }

    /// The scene files of an octree made without `-f`, read as upstream reads them.
    fn scene_files(&self, files: &[String], octree: &Path) -> Result<Vec<Obj>, Error> {
        let run = |cmd: &str| run_command(self.engine, cmd);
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
            let p = locate(self.engine, f).ok_or_else(|| Error::Input {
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
            if !SURFACES.contains(&p.ptype.as_str()) && p.ptype != "instance" && p.ptype != "mesh" {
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

    fn objects(
        &mut self,
        objs: &[Obj],
        xf: &Xform,
        inside: Option<&str>,
        out: &mut Vec<Source>,
    ) -> Result<(), Error> {
        for o in objs {
            match o.otype.as_str() {
                t if SURFACES.contains(&t) => {
                    let Some(mat) = material(objs, o.modifier) else {
                        continue;
                    };
                    let m = &objs[mat];
                    let glow_radius = (m.otype == "glow")
                        .then(|| m.rargs.get(3).copied().unwrap_or(0.0) * xf.scale);
                    out.push(Source {
                        modifier: o.modifier.map(|i| objs[i].name.clone()).unwrap_or_default(),
                        material: m.name.clone(),
                        mtype: m.otype.clone(),
                        shape: o.otype.clone(),
                        name: o.name.clone(),
                        origin: o.origin.clone(),
                        inside: inside.map(String::from),
                        bound: bound(&o.otype, &o.rargs).map(|(c, r)| (xf.apply(c), r * xf.scale)),
                        glow_radius,
                    });
                }
                "instance" | "mesh" => {
                    let what = match o.sargs.first() {
                        Some(f) => format!("{} '{}' of {f} ({})", o.otype, o.name, o.origin),
                        None => format!("{} '{}' ({})", o.otype, o.name, o.origin),
                    };
                    let Some(file) = o.sargs.first() else {
                        return Err(Error::Input {
                            origin: o.origin.clone(),
                            what: format!("{what}: no file named"),
                        });
                    };
                    let p = locate(self.engine, file).ok_or_else(|| Error::Input {
                        origin: o.origin.clone(),
                        what: format!("{what}: cannot find its file '{file}'"),
                    })?;
                    if self.depth >= MAX_DEPTH {
                        return Err(Error::Input {
                            origin: o.origin.clone(),
                            what: format!("{what}: instances nested more than {MAX_DEPTH} deep"),
                        });
                    }
                    let chain = match inside {
                        Some(i) => format!("{i}, {what}"),
                        None => what.clone(),
                    };
                    // A transform we do not follow matters only for sources to aim at.
                    let (inner, bad) = match Xform::parse(&o.sargs[1..]) {
                        Ok(x) => (x.then(xf), None),
                        Err(w) => (Xform::identity(), Some(w)),
                    };
                    let mut found = Vec::new();
                    self.depth += 1;
                    let r = if o.otype == "instance" {
                        self.octree(&p, &inner, Some(&chain), &mut found)
                    } else {
                        self.mesh(&p, objs, o, &inner, &chain, &mut found)
                    };
                    self.depth -= 1;
                    r?;
                    if let Some(w) = bad
                        && let Some(s) = found.iter().find(|s| s.needs_aiming())
                    {
                        return Err(Error::Input {
                            origin: o.origin.clone(),
                            what: format!(
                                "{what}: {w}; it holds the light source {}",
                                s.describe()
                            ),
                        });
                    }
                    out.extend(found);
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// A mesh's faces take its materials; a name it only refers to is looked up in the
    /// scene that holds it, and faces without one take the mesh's own modifier.
    fn mesh(
        &mut self,
        path: &Path,
        scene: &[Obj],
        holder: &Obj,
        xf: &Xform,
        chain: &str,
        out: &mut Vec<Source>,
    ) -> Result<(), Error> {
        let m = octree::read_mesh(path).map_err(|e| Error::Upstream(e.to_string()))?;
        let half = 0.5 * m.cube_size;
        let centre = [
            m.cube_origin[0] + half,
            m.cube_origin[1] + half,
            m.cube_origin[2] + half,
        ];
        let bound = Some((xf.apply(centre), half * 3f64.sqrt() * xf.scale));
        let mut emit = |mat: &Obj, modifier: &str| {
            out.push(Source {
                modifier: modifier.to_string(),
                material: mat.name.clone(),
                mtype: mat.otype.clone(),
                shape: "mesh".into(),
                name: holder.name.clone(),
                origin: holder.origin.clone(),
                inside: Some(chain.to_string()),
                bound,
                glow_radius: (mat.otype == "glow")
                    .then(|| mat.rargs.get(3).copied().unwrap_or(0.0) * xf.scale),
            });
        };
        if let Some(k) = material(scene, holder.modifier) {
            emit(&scene[k], &scene[holder.modifier.unwrap_or(k)].name);
        }
        let local: Vec<Obj> = m
            .objects
            .iter()
            .map(|o| Obj {
                otype: o.otype.clone(),
                modifier: o.modifier,
                target: if o.otype == "alias" && o.sargs.is_empty() {
                    o.modifier
                } else {
                    None
                },
                name: o.name.clone(),
                sargs: o.sargs.clone(),
                rargs: o.rargs.clone(),
                origin: path.display().to_string(),
            })
            .collect();
        for (k, o) in local.iter().enumerate() {
            // A reference by name only: the scene's modifier of that name.
            if o.otype == "alias" && o.target.is_none() && o.sargs.is_empty() {
                if let Some(i) = scene
                    .iter()
                    .rposition(|s| s.name == o.name && !SURFACES.contains(&s.otype.as_str()))
                    && let Some(mm) = material(scene, Some(i))
                {
                    emit(&scene[mm], &o.name);
                }
                continue;
            }
            if let Some(mm) = material(&local, Some(k))
                && mm == k
            {
                emit(&local[mm], &o.name);
            }
        }
        Ok(())
    }
}

/// The light material a modifier resolves to: through aliases and patterns, as upstream's
/// source marking does; None when it is another material.
fn material(objs: &[Obj], mut m: Option<usize>) -> Option<usize> {
    for _ in 0..256 {
        let i = m?;
        let o = &objs[i];
        let t = o.otype.as_str();
        if LIGHTS.contains(&t) {
            return Some(i);
        } else if t == "alias" {
            m = o.target;
        } else if PATTERNS.contains(&t) {
            m = o.modifier;
        } else {
            return None;
        }
    }
    None
}

/// A sphere that holds the shape (its own coordinates).
fn bound(shape: &str, r: &[f64]) -> Option<(V3, f64)> {
    let p = |k: usize| -> Option<V3> { Some([*r.get(k)?, *r.get(k + 1)?, *r.get(k + 2)?]) };
    let dist = |a: V3, b: V3| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    match shape {
        "sphere" | "bubble" => Some((p(0)?, r.get(3)?.abs())),
        "polygon" => {
            let n = r.len() / 3;
            if n == 0 {
                return None;
            }
            let mut c = [0.0; 3];
            for k in 0..n {
                for a in 0..3 {
                    c[a] += r[3 * k + a] / n as f64;
                }
            }
            let rad = (0..n)
                .map(|k| dist(c, p(3 * k).unwrap_or(c)))
                .fold(0.0, f64::max);
            Some((c, rad))
        }
        "ring" => Some((p(0)?, r.get(6)?.abs().max(r.get(7)?.abs()))),
        "cylinder" | "tube" => {
            let (a, b) = (p(0)?, p(3)?);
            let c = [
                (a[0] + b[0]) / 2.0,
                (a[1] + b[1]) / 2.0,
                (a[2] + b[2]) / 2.0,
            ];
            Some((c, (dist(a, b).powi(2) / 4.0 + r.get(6)?.powi(2)).sqrt()))
        }
        "cone" | "cup" => {
            let (a, b) = (p(0)?, p(3)?);
            let c = [
                (a[0] + b[0]) / 2.0,
                (a[1] + b[1]) / 2.0,
                (a[2] + b[2]) / 2.0,
            ];
            let rr = r.get(6)?.abs().max(r.get(7)?.abs());
            Some((c, (dist(a, b).powi(2) / 4.0 + rr * rr).sqrt()))
        }
        _ => None,
    }
}

/// An instance's transform (xform's -t, -rx/-ry/-rz, -s, -mx/-my/-mz), applied in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Xform {
    /// Row-major 3 × 3 and a translation: p' = m p + t.
    m: [[f64; 3]; 3],
    t: V3,
    scale: f64,
}

impl Xform {
    fn identity() -> Xform {
        Xform {
            m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            t: [0.0; 3],
            scale: 1.0,
        }
    }
    #[allow(clippy::needless_range_loop)] // i, j: row and column of the 3 x 3 matrix
    fn apply(&self, p: V3) -> V3 {
        let mut o = self.t;
        for i in 0..3 {
            for j in 0..3 {
                o[i] += self.m[i][j] * p[j];
            }
        }
        o
    }
    /// `self` followed by `outer`.
    #[allow(clippy::needless_range_loop)] // i, j, k: rows and columns of 3 x 3 matrices
    fn then(&self, outer: &Xform) -> Xform {
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    m[i][j] += outer.m[i][k] * self.m[k][j];
                }
            }
        }
        Xform {
            m,
            t: outer.apply(self.t),
            scale: self.scale * outer.scale,
        }
    }
    fn parse(args: &[String]) -> Result<Xform, String> {
        let mut x = Xform::identity();
        let mut k = 0;
        let num = |k: usize| -> Result<f64, String> {
            let w = args
                .get(k)
                .ok_or_else(|| format!("transform option '{}' lacks its value", args[k - 1]))?;
            w.parse::<f64>()
                .map_err(|_| format!("transform value '{w}' is not a number"))
        };
        while k < args.len() {
            let step = match args[k].as_str() {
                "-t" => {
                    let t = [num(k + 1)?, num(k + 2)?, num(k + 3)?];
                    k += 4;
                    Xform {
                        t,
                        ..Xform::identity()
                    }
                }
                a @ ("-rx" | "-ry" | "-rz") => {
                    let (s, c) = num(k + 1)?.to_radians().sin_cos();
                    k += 2;
                    let m = match a {
                        "-rx" => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
                        "-ry" => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
                        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
                    };
                    Xform {
                        m,
                        ..Xform::identity()
                    }
                }
                "-s" => {
                    let f = num(k + 1)?;
                    k += 2;
                    Xform {
                        m: [[f, 0.0, 0.0], [0.0, f, 0.0], [0.0, 0.0, f]],
                        scale: f.abs(),
                        ..Xform::identity()
                    }
                }
                a @ ("-mx" | "-my" | "-mz") => {
                    k += 1;
                    let mut m = Xform::identity().m;
                    let i = match a {
                        "-mx" => 0,
                        "-my" => 1,
                        _ => 2,
                    };
                    m[i][i] = -1.0;
                    Xform {
                        m,
                        ..Xform::identity()
                    }
                }
                other => {
                    return Err(format!(
                        "transform option '{other}' is not one mkillum follows to find light sources (use -t, -rx, -ry, -rz, -s, -mx, -my, -mz)"
                    ));
                }
            };
            x = x.then(&step);
        }
        Ok(x)
    }
}

/// A scene file or instance octree as upstream finds it: as named, else along RAYPATH.
fn locate(engine: &Engine, name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_file() {
        return Some(p.to_path_buf());
    }
    if p.is_absolute() {
        return None;
    }
    super::upstream::search_dirs(engine)
        .into_iter()
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// Runs a scene `!command` with the engine's programs first on the PATH.
pub(super) fn run_command(engine: &Engine, cmd: &str) -> Result<String, String> {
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
        .env("RAYPATH", super::upstream::raypath(engine))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_compose_in_order() {
        let a: Vec<String> = "-rz 90 -t 1 0 0 -s 2"
            .split(' ')
            .map(String::from)
            .collect();
        let x = Xform::parse(&a).unwrap();
        let p = x.apply([1.0, 0.0, 0.0]);
        // (1,0,0) → rz 90 → (0,1,0) → +x → (1,1,0) → ×2 → (2,2,0)
        assert!(
            (p[0] - 2.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12 && p[2].abs() < 1e-12,
            "{p:?}"
        );
        assert_eq!(x.scale, 2.0);
        assert!(Xform::parse(&["-a".to_string(), "3".to_string()]).is_err());
    }
}
