//! Reading Radiance octree files (what `oconv` writes), for what they say about the scene:
//! an information header; a two-byte magic number that gives the size of a stored object
//! index; the cube (origin and size as text); the names of the scene files it was made from
//! (none for a frozen octree, `oconv -f`); the object count; the tree (skipped here); and, for
//! a frozen octree, the scene itself: a table of type names, then each object as its type's
//! index, its modifier's index (-1 for void), its name, and its string and real arguments.
//!
//! Integers are big-endian two's complement; a real is a 4-byte mantissa over 2³¹−1 and a
//! 1-byte power of two. Strings end with a NUL.

use std::path::{Path, PathBuf};

/// The magic number is this plus the size of an object index.
const MAGIC_BASE: i64 = 4 * 8 + 251;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a Radiance octree at byte {offset}: {what}", path.display())]
    Format {
        path: PathBuf,
        offset: usize,
        what: String,
    },
}

/// One object of a frozen octree's scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub otype: String,
    /// Index of the modifier among the file's objects; None for `void`.
    pub modifier: Option<usize>,
    pub name: String,
    pub sargs: Vec<String>,
    pub rargs: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Octree {
    /// Lines of the information header (the first line, `#?RADIANCE`, left out).
    pub header: Vec<String>,
    /// Bytes of a stored object index.
    pub object_size: usize,
    pub cube_origin: [f64; 3],
    pub cube_size: f64,
    /// The scene files (or `!command`s) an octree made without `-f` refers to.
    pub files: Vec<String>,
    pub object_count: u64,
    /// The scene of a frozen octree (empty when `files` are named).
    pub objects: Vec<Object>,
}

impl Octree {
    pub fn frozen(&self) -> bool {
        self.files.is_empty()
    }
}

pub fn read(path: &Path) -> Result<Octree, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&bytes, path)
}

struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl Cursor<'_> {
    fn err(&self, what: impl Into<String>) -> Error {
        Error::Format {
            path: self.path.to_path_buf(),
            offset: self.pos,
            what: what.into(),
        }
    }
    fn byte(&mut self) -> Result<u8, Error> {
        let c = *self
            .b
            .get(self.pos)
            .ok_or_else(|| self.err("the file ends early (truncated octree)"))?;
        self.pos += 1;
        Ok(c)
    }
    fn int(&mut self, size: usize) -> Result<i64, Error> {
        let first = self.byte()?;
        let mut r = first as i8 as i64;
        for _ in 1..size {
            r = (r << 8) | self.byte()? as i64;
        }
        Ok(r)
    }
    fn count(&mut self, size: usize, what: &str) -> Result<usize, Error> {
        let at = self.pos;
        let n = self.int(size)?;
        usize::try_from(n).map_err(|_| Error::Format {
            path: self.path.to_path_buf(),
            offset: at,
            what: format!("negative {what} ({n})"),
        })
    }
    fn real(&mut self) -> Result<f64, Error> {
        let m = self.int(4)? as f64 / 2147483647.0;
        let e = self.int(1)?;
        Ok(m * 2f64.powi(e as i32))
    }
    fn string(&mut self) -> Result<String, Error> {
        let start = self.pos;
        let len = self.b[start..]
            .iter()
            .position(|c| *c == 0)
            .ok_or_else(|| self.err("a string without its end (truncated octree)"))?;
        self.pos = start + len + 1;
        Ok(String::from_utf8_lossy(&self.b[start..start + len]).into_owned())
    }
    fn number(&mut self, what: &str) -> Result<f64, Error> {
        let at = self.pos;
        let s = self.string()?;
        s.trim().parse::<f64>().map_err(|_| Error::Format {
            path: self.path.to_path_buf(),
            offset: at,
            what: format!("{what} '{s}' is not a number"),
        })
    }
}

/// The information header: text lines up to an empty one; a FORMAT= line must say `format`.
fn read_header(c: &mut Cursor, format: &str) -> Result<Vec<String>, Error> {
    let b = c.b;
    let mut header = Vec::new();
    loop {
        let start = c.pos;
        let end = b[start..]
            .iter()
            .position(|x| *x == b'\n')
            .map(|p| start + p)
            .ok_or_else(|| c.err("no end of the information header"))?;
        let line = String::from_utf8_lossy(&b[start..end]).into_owned();
        c.pos = end + 1;
        if line.is_empty() {
            return Ok(header);
        }
        if start == 0 && line.starts_with("#?") {
            continue;
        }
        if let Some(f) = line.strip_prefix("FORMAT=")
            && f.trim() != format
        {
            return Err(c.err(format!("its header says FORMAT={f}, not {format}")));
        }
        header.push(line);
    }
}

/// A compiled mesh (`obj2mesh` output, `.rtm`): what it says about its materials.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub header: Vec<String>,
    pub cube_origin: [f64; 3],
    pub cube_size: f64,
    /// Its materials and modifiers: definitions (`obj2mesh -a`), or, for a name the mesh only
    /// refers to, an `alias` with no target (resolved in the scene that holds the mesh).
    pub objects: Vec<Object>,
}

/// The magic number of a mesh is this plus the size of an object index.
/// What an octree and a mesh file begin with alike.
struct Start {
    header: Vec<String>,
    /// Bytes per object index (from the magic number).
    object_size: usize,
    cube_origin: [f64; 3],
    cube_size: f64,
}

/// The header of `format`, the magic number (`magic_base` + the object size), the cube.
fn read_start(c: &mut Cursor, format: &str, magic_base: i64, kind: &str) -> Result<Start, Error> {
    let header = read_header(c, format)?;
    let magic = c.int(2)?;
    let object_size = magic - magic_base;
    if !(1..=8).contains(&object_size) {
        return Err(c.err(format!(
            "magic number {magic} is no {kind} format this reader knows"
        )));
    }
    let mut cube_origin = [0.0; 3];
    for v in &mut cube_origin {
        *v = c.number("cube origin")?;
    }
    let cube_size = c.number("cube size")?;
    Ok(Start { header, object_size: object_size as usize, cube_origin, cube_size })
}

const MESH_MAGIC_BASE: i64 = 4 * 8 + 287;

pub fn read_mesh(path: &Path) -> Result<Mesh, Error> {
    let b = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut c = Cursor {
        b: &b,
        pos: 0,
        path,
    };
    let Start { header, object_size, cube_origin, cube_size } =
        read_start(&mut c, "Radiance_tmesh", MESH_MAGIC_BASE, "mesh")?;
    for _ in 0..4 {
        c.real()?; // (u, v) limits
    }
    skip_tree(&mut c, object_size)?;
    let objects = read_scene(&mut c, object_size)?;
    Ok(Mesh {
        header,
        cube_origin,
        cube_size,
        objects,
    })
}

pub fn parse(b: &[u8], path: &Path) -> Result<Octree, Error> {
    let mut c = Cursor { b, pos: 0, path };
    let Start { header, object_size, cube_origin, cube_size } =
        read_start(&mut c, "Radiance_octree", MAGIC_BASE, "octree")?;
    let mut files = Vec::new();
    loop {
        let f = c.string()?;
        if f.is_empty() {
            break;
        }
        files.push(f);
    }
    let object_count = c.count(object_size, "object count")? as u64;
    skip_tree(&mut c, object_size)?;
    let mut objects = Vec::new();
    if files.is_empty() {
        objects = read_scene(&mut c, object_size)?;
        if objects.len() as u64 != object_count {
            return Err(c.err(format!(
                "it announces {object_count} objects and holds {}",
                objects.len()
            )));
        }
    }
    Ok(Octree {
        header,
        object_size,
        cube_origin,
        cube_size,
        files,
        object_count,
        objects,
    })
}

/// A binary scene: the table of type names, then objects up to a type number of -1.
fn read_scene(c: &mut Cursor, object_size: usize) -> Result<Vec<Object>, Error> {
    let path = c.path;
    let mut objects: Vec<Object> = Vec::new();
    let mut types = Vec::new();
    loop {
        let t = c.string()?;
        if t.is_empty() {
            break;
        }
        types.push(t);
    }
    loop {
        let at = c.pos;
        let t = c.int(1)?;
        if t == -1 {
            break;
        }
        let otype = usize::try_from(t)
            .ok()
            .and_then(|t| types.get(t))
            .ok_or_else(|| Error::Format {
                path: path.to_path_buf(),
                offset: at,
                what: format!(
                    "object of type number {t}, beyond the {} types listed",
                    types.len()
                ),
            })?
            .clone();
        let at = c.pos;
        let m = c.int(object_size)?;
        let modifier = match m {
            -1 => None,
            m if m >= 0 && (m as usize) < objects.len() => Some(m as usize),
            m => {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    offset: at,
                    what: format!(
                        "object {} has modifier number {m}, not an earlier object",
                        objects.len()
                    ),
                });
            }
        };
        let name = c.string()?;
        let ns = c.count(2, "number of string arguments")?;
        let mut sargs = Vec::with_capacity(ns);
        for _ in 0..ns {
            sargs.push(c.string()?);
        }
        let nr = c.count(2, "number of real arguments")?;
        let mut rargs = Vec::with_capacity(nr);
        for _ in 0..nr {
            rargs.push(c.real()?);
        }
        objects.push(Object {
            otype,
            modifier,
            name,
            sargs,
            rargs,
        });
    }
    Ok(objects)
}

/// Skips the pre-ordered tree: 0 empty, 1 a set (count, then indices), 2 eight children.
fn skip_tree(c: &mut Cursor, object_size: usize) -> Result<(), Error> {
    let mut pending: u64 = 1;
    while pending > 0 {
        match c.byte()? {
            0 => pending -= 1,
            1 => {
                let n = c.count(object_size, "set size")?;
                let skip = n
                    .checked_mul(object_size)
                    .filter(|s| c.pos + s <= c.b.len())
                    .ok_or_else(|| c.err("a set beyond the end of the file (truncated octree)"))?;
                c.pos += skip;
                pending -= 1;
            }
            2 => pending += 7,
            t => {
                c.pos -= 1;
                return Err(c.err(format!("tree node of kind {t} (damaged octree)")));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bytes of a small frozen octree, written by hand in the layout above.
    fn frozen_bytes() -> Vec<u8> {
        let mut b = b"#?RADIANCE\noconv -f a.rad\nFORMAT=Radiance_octree\n\n".to_vec();
        b.extend([0x01, 0x1f]); // magic for 4-byte indices
        for s in ["-1", "-1", "-1", "2"] {
            b.extend(s.as_bytes());
            b.push(0);
        }
        b.push(0); // no files: frozen
        b.extend(2u32.to_be_bytes());
        b.extend([2, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]); // tree, one set
        for t in ["polygon", "light"] {
            b.extend(t.as_bytes());
            b.push(0);
        }
        b.push(0);
        // light "L" (void), 3 reals 10 10 10: 10 = 0.625 × 2⁴.
        b.push(1);
        b.extend((-1i32).to_be_bytes());
        b.extend(b"L\0");
        b.extend(0u16.to_be_bytes());
        b.extend(3u16.to_be_bytes());
        for _ in 0..3 {
            b.extend(0x4fff_ffffu32.to_be_bytes());
            b.push(4);
        }
        // polygon "p" modified by object 0, one string argument, -3 = -0.75 × 2².
        b.push(0);
        b.extend(0i32.to_be_bytes());
        b.extend(b"p\0");
        b.extend(1u16.to_be_bytes());
        b.extend(b"s1\0");
        b.extend(1u16.to_be_bytes());
        b.extend(0xa000_0001u32.to_be_bytes());
        b.push(2);
        b.push(0xff);
        b
    }

    #[test]
    fn reads_a_frozen_scene() {
        let o = parse(&frozen_bytes(), Path::new("t.oct")).unwrap();
        assert!(o.frozen());
        assert_eq!(o.object_size, 4);
        assert_eq!(o.cube_size, 2.0);
        assert_eq!(o.header, vec!["oconv -f a.rad", "FORMAT=Radiance_octree"]);
        assert_eq!(o.objects.len(), 2);
        assert_eq!(o.objects[0].otype, "light");
        assert_eq!(o.objects[0].modifier, None);
        assert!((o.objects[0].rargs[0] - 10.0).abs() < 1e-6);
        assert_eq!(o.objects[1].modifier, Some(0));
        assert_eq!(o.objects[1].sargs, vec!["s1"]);
        assert!((o.objects[1].rargs[0] + 3.0).abs() < 1e-6);
    }

    #[test]
    fn truncation_and_damage_are_errors() {
        let b = frozen_bytes();
        for cut in [10, 60, 80, b.len() - 1] {
            let e = parse(&b[..cut], Path::new("t.oct"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("t.oct") && e.contains("byte"), "{e}");
        }
        let mut bad = b.clone();
        let magic = bad.windows(2).position(|w| w == b"\n\n").unwrap() + 2;
        bad[magic] = 0x7f;
        let e = parse(&bad, Path::new("t.oct")).unwrap_err().to_string();
        assert!(e.contains("magic"), "{e}");
    }
}
