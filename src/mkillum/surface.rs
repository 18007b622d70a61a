//! A BSDF polygon or ring turned into a light source: the light arriving from outside per
//! incident patch ([`super::sampling`]), through the file's matrix, written as an illum
//! ([`super::output`]) with its room-side reflection layer ([`super::reflection`]).

use std::path::{Path, PathBuf};

use super::commit::Staged;
use super::geometry::{Frame, Surface};
use super::options::{self, Settings};
use super::scene::{self, Prim};
use super::session::Mkillum;
use super::{Error, output, reflection, sampling};
use crate::bsdf;

/// Leaving radiance per outgoing patch (RGB): each row of the matrix times the incoming
/// irradiance; with `rgb` (c=d / c=a with CIE-X and CIE-Z blocks) each channel through its
/// own matrix.
fn through(matrix: &bsdf::Matrix, rgb: Option<&[bsdf::Matrix; 3]>, e: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let (ninc, nout) = (matrix.ninc(), matrix.nout());
    let mut rad = vec![[0.0; 3]; nout];
    for (o, ro) in rad.iter_mut().enumerate() {
        let row = &matrix.data[o * ninc..(o + 1) * ninc];
        for (i, (f, e)) in row.iter().zip(e).enumerate() {
            if *f != 0.0 || rgb.is_some() {
                for c in 0..3 {
                    let fc = rgb.map_or(*f, |m| m[c].data[o * ninc + i]);
                    ro[c] += fc * e[c];
                }
            }
        }
    }
    rad
}

impl Mkillum<'_> {
    pub(super) fn bsdf_surface(&mut self, p: &Prim) -> Result<(), Error> {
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
        let inc = self.incoming(p, &surf, &frame, &matrix.cols, &st)?;
        let rgb = rgb.filter(|_| st.colour != options::Colour::None);
        let mut rad = through(&matrix, rgb.as_deref(), &inc.e);
        let note = match &refl {
            Some(r) if st.reflect == options::Reflect::Emitter => Some(self.carry_reflection(p, &surf, &frame, r, &st, &mut rad)?),
            // Said, so that a scene builder knows a k=e pass has something to carry.
            Some(r) if st.reflect == options::Reflect::None => Some(format!(
                "\n# k=n: {}'s file reflects rho = {:.4} on its room side (Reflection Back), left out\n",
                p.name, r.grey
            )),
            _ => None,
        };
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
                if let Some(note) = note {
                    self.out().push_str(&note);
                }
                self.out().push_str(&e.text);
                if let Some(r) = refl.filter(|_| st.reflect == options::Reflect::Layer) {
                    let rgb = if st.colour == options::Colour::None { [r.grey; 3] } else { r.rgb };
                    let t = reflection::layer_text(p, &surf, &st.material, rgb);
                    self.out().push_str(&t);
                }
                for (f, t) in e.files {
                    self.staged.push((PathBuf::from(f), Staged::Text(t)));
                }
            }
            None => self.no_light(p, &st),
        }
        Ok(())
    }

    /// `k=e`: adds ρE/π to every outgoing direction's radiance, E the room's light on the
    /// surface ([`reflection::room_light`]); returns the comment that says so in the output.
    fn carry_reflection(&mut self, p: &Prim, surf: &Surface, frame: &Frame, r: &reflection::Reflectance, st: &Settings, rad: &mut [[f64; 3]]) -> Result<String, Error> {
        let e = reflection::room_light(self.engine, self.args, surf, frame, 0x726f_6f6d ^ self.surface_count)?;
        let rho = if st.colour == options::Colour::None { [r.grey; 3] } else { r.rgb };
        let c: [f64; 3] = [0, 1, 2].map(|k| rho[k] * e[k] / std::f64::consts::PI);
        for v in rad.iter_mut() {
            for k in 0..3 {
                v[k] += c[k];
            }
        }
        if output::bright(e) <= 0.0 {
            self.warn(&format!(
                "{}: {} '{}': k=e: no light from the room reaches its room side in this octree, so it reflects nothing; give mkillum the octree with the windows' first output in it",
                p.origin, p.ptype, p.name
            ));
        }
        Ok(format!(
            "\n# k=e: the room's light on {}'s room side E = {:.6} {:.6} {:.6} W/m2 (rtrace, {} rays), reflected rho = {:.4}: {:.6} {:.6} {:.6} W/sr/m2 added in every direction\n",
            p.name, e[0], e[1], e[2], reflection::ROOM_POINTS * reflection::ROOM_DIRECTIONS, output::bright(rho), c[0], c[1], c[2]
        ))
    }

    /// The light arriving at the surface (the seed differs from surface to surface).
    fn incoming(&mut self, p: &Prim, surf: &Surface, frame: &Frame, cols: &crate::basis::Basis, st: &Settings) -> Result<sampling::Incoming, Error> {
        let ctx = sampling::Context {
            engine: self.engine,
            args: self.args,
            sources: &self.candidates,
            scratch: self.scratch.path(),
        };
        let s = sampling::Sampling {
            samples: st.samples.max(0) as usize,
            thickness: st.thickness,
            interpolate: st.interpolate,
            seed: 0x6d6b_696c_6c75_6d00 ^ self.surface_count,
        };
        let inc = sampling::incoming(&ctx, surf, frame, cols, &s)?;
        for w in &inc.warnings {
            self.warn(&format!("{}: {} '{}': {w}", p.origin, p.ptype, p.name));
        }
        Ok(inc)
    }

    /// No light leaves the surface: a void one is left out, another kept as it was.
    fn no_light(&mut self, p: &Prim, st: &Settings) {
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
