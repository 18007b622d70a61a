//! A model turned into things to run: its windows checked, its views read, and one moment's
//! scene (the user's files, the sky, our mkillum for every CFS window) as a [`Scene`].

use std::path::{Path, PathBuf};

use super::{Error, Model, Origin, View, Window};
use crate::mkillum::geometry::{dot, Frame};
use crate::scene::{MkillumSettings, Scene};

/// A window from its files: polygons read and checked (planar, with area; a CFS's panes
/// parallel, so that one BSDF frame holds for all of them).
pub fn window_from_files(name: &str, files: Vec<PathBuf>, bsdf: Option<PathBuf>, up: String, up_vector: [f64; 3], origin: Origin, root: &Path) -> Result<Window, Error> {
    let polygons = super::toml_file::polygons_of(&files, root)?;
    if polygons.is_empty() {
        return Err(Error::at(&Origin::new(&files[0], 0), format!("window '{name}': no polygon in its file(s)")));
    }
    for p in &polygons {
        p.validate()?;
    }
    let n0 = polygons[0].normal();
    if bsdf.is_some() {
        for p in &polygons[1..] {
            if dot(p.normal(), n0).abs() < 0.9998 {
                return Err(Error::at(&p.origin, format!("window '{name}': polygon '{}' is not parallel to '{}' (one BSDF frame per window): make it a window of its own", p.name, polygons[0].name)));
            }
        }
        if Frame::new(n0, up_vector).is_none() {
            return Err(Error::at(&origin, format!("window '{name}': up = {up} lies along the window's normal, so the BSDF's azimuth is undefined: give another up (e.g. up = \"+Y\" for a roof window)")));
        }
        if let Some(b) = &bsdf {
            crate::bsdf::read_any(b).map_err(|e| Error::at(&origin, format!("window '{name}': BSDF file {}: {e}", b.display())))?;
        }
    }
    Ok(Window { name: name.to_string(), files, polygons, bsdf, up, up_vector, room_normal: n0, orientation_note: "not checked".into(), origin })
}

/// A `.vf` file: `rview`/`rpict` and view options on one or more lines.
pub fn read_view(name: &str, file: &Path, origin: Origin) -> Result<View, Error> {
    let text = std::fs::read_to_string(file).map_err(|e| Error::at(&Origin::new(file, 0), format!("cannot read the view file: {e}")))?;
    let mut args = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let o = Origin::new(file, k + 1);
        let mut w = line.split_whitespace().peekable();
        if w.peek().is_some_and(|t| !t.starts_with('-')) {
            w.next(); // the program name (rview, rpict, rvu)
        }
        while let Some(t) = w.next() {
            let n = match t {
                "-vp" | "-vd" | "-vu" => 3,
                "-vh" | "-vv" | "-vo" | "-va" | "-vs" | "-vl" => 1,
                t if t.starts_with("-vt") && t.len() == 4 => 0,
                t if t.starts_with('#') => break,
                other => return Err(Error::at(&o, format!("'{other}': expected a view option (-vt? -vp -vd -vu -vh -vv -vo -va -vs -vl)"))),
            };
            args.push(t.to_string());
            for _ in 0..n {
                let v = w.next().filter(|v| v.parse::<f64>().is_ok()).ok_or_else(|| Error::at(&o, format!("{t}: expected {n} number(s)")))?;
                args.push(v.to_string());
            }
        }
    }
    if args.is_empty() {
        return Err(Error::at(&Origin::new(file, 0), "no view options in the view file"));
    }
    Ok(View { name: name.to_string(), file: file.to_path_buf(), args, origin })
}

/// The mkillum input of a CFS window: the `#@mkillum` line with `d=` its BSDF file, and its
/// polygons as `void` surfaces facing the room.
pub fn cfs_input(w: &Window, bsdf: &Path, st: &MkillumSettings) -> String {
    let mut s = format!("#@mkillum i=void c=d d={} s={} {} u={}", bsdf.display(), st.samples, if st.lights { "l+" } else { "l-" }, w.up.replace(' ', ","));
    for e in &st.extra {
        s.push(' ');
        s.push_str(e);
    }
    s.push('\n');
    for (k, p) in w.room_polygons().iter().enumerate() {
        let name = if w.polygons.len() == 1 { w.name.clone() } else { format!("{}.{k}", w.name) };
        s += &format!("void polygon {name}\n0\n0\n{}\n", p.len() * 3);
        for v in p {
            s += &format!("  {} {} {}\n", v[0], v[1], v[2]);
        }
        s.push('\n');
    }
    s
}

/// One moment's scene: the model's files (plain windows as they are), `sky` (scene text), and
/// each CFS window through our mkillum with `st` (its BSDF from `bsdf_of`, which gives the
/// variant in use). Built with [`Scene::build`], like every scene of cfsrad.
pub fn moment(model: &Model, sky: &str, st: &MkillumSettings, bsdf_of: &dyn Fn(&Window) -> Option<PathBuf>) -> Scene {
    let mut s = Scene::new().root(&model.root).add_text("sky", sky);
    for f in model.scene_files() {
        s = s.file(f);
    }
    for w in model.cfs_windows() {
        if let Some(b) = bsdf_of(w) {
            s = s.cfs_input(&w.name, &cfs_input(w, &b, st));
        }
    }
    s
}
