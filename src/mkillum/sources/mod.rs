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

mod nested;
mod objects;
mod xform;

use super::Error;
use super::geometry::V3;
use crate::engine::Engine;
use crate::radiance::octree;
use std::path::Path;
use xform::Xform;

pub(super) use objects::run_command;
pub(crate) use objects::run_command_in;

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
    /// The sources of an octree's scene: its own copy if frozen, else the files it names.
    fn octree(
        &mut self,
        path: &Path,
        xf: &Xform,
        inside: Option<&str>,
        out: &mut Vec<Source>,
    ) -> Result<(), Error> {
        let oct = octree::read(path).map_err(|e| Error::Upstream(e.to_string()))?;
        let objs = if oct.frozen() {
            objects::frozen(oct.objects, path)
        } else {
            objects::scene_files(self.engine, &oct.files, path)?
        };
        self.objects(&objs, xf, inside, out)
    }

    /// The sources among a scene's objects, in order: its light-emitting surfaces and what
    /// its instances and meshes hold.
    fn objects(
        &mut self,
        objs: &[Obj],
        xf: &Xform,
        inside: Option<&str>,
        out: &mut Vec<Source>,
    ) -> Result<(), Error> {
        for o in objs {
            match o.otype.as_str() {
                t if SURFACES.contains(&t) => out.extend(surface(objs, o, xf, inside)),
                "instance" | "mesh" => self.nested(objs, o, xf, inside, out)?,
                _ => {}
            }
        }
        Ok(())
    }
}

impl Obj {
    /// An object as an octree (frozen, or a mesh) holds it, with its alias target resolved.
    fn from_octree(o: octree::Object, target: Option<usize>, origin: String) -> Obj {
        Obj {
            otype: o.otype,
            modifier: o.modifier,
            target,
            name: o.name,
            sargs: o.sargs,
            rargs: o.rargs,
            origin,
        }
    }
}

/// A type whose objects later ones may name as their modifier (not a surface, an instance
/// or a mesh).
fn is_modifier(otype: &str) -> bool {
    !SURFACES.contains(&otype) && otype != "instance" && otype != "mesh"
}

/// The surface `o` of `objs` as a source, if its modifier resolves to a light material.
fn surface(objs: &[Obj], o: &Obj, xf: &Xform, inside: Option<&str>) -> Option<Source> {
    let m = &objs[material(objs, o.modifier)?];
    Some(Source {
        modifier: o.modifier.map(|i| objs[i].name.clone()).unwrap_or_default(),
        material: m.name.clone(),
        mtype: m.otype.clone(),
        shape: o.otype.clone(),
        name: o.name.clone(),
        origin: o.origin.clone(),
        inside: inside.map(String::from),
        bound: bound(&o.otype, &o.rargs).map(|(c, r)| (xf.apply(c), r * xf.scale)),
        glow_radius: glow_radius(m, xf),
    })
}

/// A `glow` material's radius of influence in world units (None for other materials).
fn glow_radius(m: &Obj, xf: &Xform) -> Option<f64> {
    (m.otype == "glow").then(|| m.rargs.get(3).copied().unwrap_or(0.0) * xf.scale)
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

