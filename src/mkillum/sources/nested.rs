//! Sources inside instances (their octrees, with the transform) and meshes (their
//! materials): upstream's direct calculation does not sample them, so each carries the
//! chain of holders it is inside.

use super::super::Error;
use super::objects::locate;
use super::xform::Xform;
use super::{Finder, MAX_DEPTH, Obj, SURFACES, Source, glow_radius, material};
use crate::radiance::octree;
use std::path::Path;

impl Finder<'_> {
    /// The sources of instance or mesh `o` of the scene `objs`, transformed by `xf` on top
    /// of its own transform.
    pub(super) fn nested(
        &mut self,
        objs: &[Obj],
        o: &Obj,
        xf: &Xform,
        inside: Option<&str>,
        out: &mut Vec<Source>,
    ) -> Result<(), Error> {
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
                what: format!("{what}: {w}; it holds the light source {}", s.describe()),
            });
        }
        out.extend(found);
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
                glow_radius: glow_radius(mat, xf),
            });
        };
        if let Some(k) = material(scene, holder.modifier) {
            emit(&scene[k], &scene[holder.modifier.unwrap_or(k)].name);
        }
        let local: Vec<Obj> = m
            .objects
            .into_iter()
            .map(|o| {
                let target = (o.otype == "alias" && o.sargs.is_empty())
                    .then_some(o.modifier)
                    .flatten();
                Obj::from_octree(o, target, path.display().to_string())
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
