//! A `d=` BSDF file as mkillum uses it: found as upstream finds it, read once per block
//! choice, its visible transmission (or the reverse of its back block), R, G, B matrices from
//! its CIE-X and CIE-Z blocks, and its room-side reflection.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::options::Block;
use super::session::Mkillum;
use super::{Error, reflection, upstream};
use crate::bsdf::{self, Direction, Wavelength};
use crate::engine::Engine;

/// A file's transmission matrix for mkillum, its R, G, B matrices, its room-side reflection.
pub(super) type Loaded = (bsdf::Matrix, Option<Arc<[bsdf::Matrix; 3]>>, Option<reflection::Reflectance>);

/// Where upstream looks for a `d=` file: a name starting with '.' or '/' as it is, '~' in
/// the home directory, any other in the engine's library path.
fn resolve(engine: &Engine, name: &str) -> Option<PathBuf> {
    let path = if name.starts_with('.') || name.starts_with('/') {
        Some(PathBuf::from(name))
    } else if let Some(rest) = name.strip_prefix('~') {
        let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_default();
        Some(home.join(rest.trim_start_matches('/')))
    } else {
        upstream::search_dirs(engine).into_iter().map(|d| d.join(name)).find(|p| p.is_file())
    };
    path.filter(|p| p.is_file())
}

/// Which transmission block mkillum uses: the back one (reversed) for w=b, or for w=a when
/// the file has no front one.
fn uses_back(block: Block, has_front: bool) -> bool {
    match block {
        Block::Front => false,
        Block::Back => true,
        Block::Auto => !has_front,
    }
}

/// Colour: the same block (or its reverse) of CIE-X and CIE-Z, in the bases of `m` (Y).
fn colour(f: &bsdf::BsdfFile, m: &bsdf::Matrix, use_back: bool) -> Option<Arc<[bsdf::Matrix; 3]>> {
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
    match (pick(Wavelength::CieX), pick(Wavelength::CieZ)) {
        (Some(x), Some(z)) => Some(Arc::new(bsdf::colour::rgb_matrices(&x, m, &z))),
        _ => None,
    }
}

impl Mkillum<'_> {
    /// The file's transmission for mkillum (Visible), R, G, B matrices when it has CIE-X
    /// and CIE-Z blocks for the same direction, and its room-side reflection.
    pub(super) fn load_bsdf(&mut self, name: &str, origin: &str) -> Result<Loaded, Error> {
        let path = self.find_bsdf(name, origin)?;
        let block = self.st.block;
        if let Some(l) = self.bsdfs.get(&(path.clone(), block)) {
            return Ok(l.clone());
        }
        let (f, both_given) = self.read_bsdf(&path, name, origin)?;
        let (mut m, use_back) = self.transmission(&f, both_given, name, origin)?;
        for v in &mut m.data {
            // As upstream: negative BSDF values count as zero.
            if v.is_nan() || *v <= 0.0 {
                *v = 0.0;
            }
        }
        let rgb = colour(&f, &m, use_back);
        let loaded = (m, rgb, reflection::room_side(&f));
        self.bsdfs.insert((path, block), loaded.clone());
        Ok(loaded)
    }

    fn find_bsdf(&self, name: &str, origin: &str) -> Result<PathBuf, Error> {
        resolve(self.engine, name).ok_or_else(|| {
            let searched = if name.starts_with(['.', '/', '~']) {
                "not searched: the name starts with '.', '/' or '~'".to_string()
            } else {
                let dirs: Vec<String> = upstream::search_dirs(self.engine).iter().map(|d| d.display().to_string()).collect();
                dirs.join(":")
            };
            Error::BsdfNotFound { origin: origin.into(), file: name.into(), set_at: self.st.bsdf_origin.clone(), searched }
        })
    }

    /// The file as a matrix (a tensor tree integrated over Klems Full patches), and whether
    /// both transmission blocks are the file's own.
    fn read_bsdf(&mut self, path: &Path, name: &str, origin: &str) -> Result<(bsdf::BsdfFile, bool), Error> {
        let (any, notes) = bsdf::read_any(path).map_err(|source| Error::Bsdf {
            origin: origin.into(),
            file: name.into(),
            set_at: self.st.bsdf_origin.clone(),
            source,
        })?;
        for n in notes {
            self.warn(&format!("{origin}: BSDF file {name}: {n}"));
        }
        let t = match any {
            bsdf::AnyBsdf::Matrix(f) => return Ok((f, true)),
            bsdf::AnyBsdf::Tree(t) => t,
        };
        // A one-sided tree gets its other transmission block from reciprocity: not the user's
        // data, so no warning that the two disagree.
        let both_given = t.block(Direction::TransmissionFront).is_some() && t.block(Direction::TransmissionBack).is_some();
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
        Ok((f, both_given))
    }

    /// The visible transmission block that `w=` chooses, as light entering the room, and
    /// whether it is the back one reversed.
    fn transmission(&mut self, f: &bsdf::BsdfFile, both_given: bool, name: &str, origin: &str) -> Result<(bsdf::Matrix, bool), Error> {
        let block = self.st.block;
        let front = f.component(Direction::TransmissionFront, Wavelength::Visible);
        let back = f.component(Direction::TransmissionBack, Wavelength::Visible);
        let missing = |what: &str| Error::Input {
            origin: origin.into(),
            what: format!("BSDF file {name} has no visible {what}, which mkillum needs (w= chooses the block)"),
        };
        let any_block = "transmission data ('Transmission Front' or 'Transmission Back')";
        let use_back = uses_back(block, front.is_some());
        if use_back {
            let c = back.ok_or_else(|| missing(if block == Block::Auto { any_block } else { "'Transmission Back' data" }))?;
            if block == Block::Auto {
                self.warn(&format!(
                    "{origin}: BSDF file {name} has only 'Transmission Back'; its reverse (reciprocity, as Radiance's BSDF material) gives the light entering the room"
                ));
            }
            return Ok((bsdf::analysis::reverse(&c.matrix), true));
        }
        let m = front
            .ok_or_else(|| {
                missing(if back.is_some() {
                    "'Transmission Front' data (it has 'Transmission Back': w=b or w=a uses it)"
                } else {
                    any_block
                })
            })?
            .matrix
            .clone();
        if both_given && let Some(d) = bsdf::analysis::block_disagreement(f).filter(|d| d.significant()) {
            self.warn(&format!(
                "{origin}: BSDF file {name}: {}; mkillum uses the front block (w=b for the back one), so the BSDF material will give a different answer",
                d.describe(&m.cols)
            ));
        }
        Ok((m, false))
    }
}
