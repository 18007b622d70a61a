//! A honeybee-radiance model folder (`folder.cfg`, as `honeybee-radiance translate
//! model-to-rad-folder` writes it): scene, apertures, aperture groups with their BSDFs,
//! grids and views, read as a [`Model`] (mapping in docs/model.md, "Honeybee folders").
//!
//! - `scene/`: `*.mat` are materials, `*.rad` geometry (`*.blk`, the black versions, unused);
//! - `aperture/`: plain glazing; every polygon of its `*.rad` files is a window of its own
//!   (one file holds the apertures of every façade, and each needs its own room side);
//! - `aperture_group/states.json`: one window per group, from state 0 (the default): its
//!   geometry file, and, when that file's material is a `BSDF`, the XML (`tmtx`, in `bsdf/`)
//!   and the up vector written in the material; a state without a BSDF is plain glazing;
//! - `grid/*.pts`, `view/*.vf`: one grid or view per file, named after it.
//!
//! Honeybee's paths inside the files are relative to the folder's parent (its `BSDF`
//! material says `"./model/bsdf/x.xml"`), so the model's root is that parent. The folder does
//! not record units: metres are assumed (Ladybug's default; a model in feet gives a folder
//! in feet).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{Error, Grid, Model, Origin, Site, Units, View, Window, grid, radfile};

/// `folder.cfg`: section → key → value (comments after `#` dropped).
type Cfg = BTreeMap<String, BTreeMap<String, String>>;

fn read_cfg(file: &Path) -> Result<Cfg, Error> {
    let text = std::fs::read_to_string(file).map_err(|e| Error::at(&Origin::new(file, 0), format!("cannot read: {e}")))?;
    let mut cfg = Cfg::new();
    let mut section = String::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        if let Some(s) = l.strip_prefix('[') {
            let name = s.strip_suffix(']').ok_or_else(|| Error::at(&Origin::new(file, k + 1), format!("'{l}': expected a section header `[NAME]`")))?;
            section = name.trim().to_string();
            cfg.entry(section.clone()).or_default();
            continue;
        }
        let (key, value) = l.split_once('=').ok_or_else(|| Error::at(&Origin::new(file, k + 1), format!("'{l}': expected `key = value`")))?;
        cfg.entry(section.clone()).or_default().insert(key.trim().to_string(), value.trim().to_string());
    }
    Ok(cfg)
}

/// A section's directory (its `path`, else honeybee's default name).
fn dir_of(cfg: &Cfg, dir: &Path, section: &str, default: &str) -> PathBuf {
    dir.join(cfg.get(section).and_then(|s| s.get("path")).map(String::as_str).unwrap_or(default))
}

/// The files of `dir` ending in `ext`, sorted by name (missing directory: none).
fn files_with(dir: &Path, ext: &str) -> Result<Vec<PathBuf>, Error> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Ok(Vec::new()) };
    let mut v = Vec::new();
    for e in rd {
        let p = e.map_err(|e| Error::at(&Origin::new(dir, 0), format!("cannot list: {e}")))?.path();
        if p.is_file() && p.extension().is_some_and(|x| x == ext) {
            v.push(p);
        }
    }
    v.sort();
    Ok(v)
}

/// A honeybee identifier made into one of ours (letters, digits, `_`, `-`, `.`).
fn name_of(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.' { c } else { '_' }).collect()
}

fn stem(p: &Path) -> String {
    name_of(&p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default())
}

/// Reads the folder at `dir`.
pub fn load(dir: &Path) -> Result<Model, Error> {
    let dir = dir.canonicalize().map_err(|e| Error::at(&Origin::new(dir, 0), format!("cannot resolve the model folder: {e}")))?;
    let cfg_file = dir.join("folder.cfg");
    let cfg = read_cfg(&cfg_file)?;
    let root = dir.parent().unwrap_or(&dir).to_path_buf();
    let (scene_dir, ap_dir) = (dir_of(&cfg, &dir, "SCENE", "scene"), dir_of(&cfg, &dir, "APERTURE", "aperture"));
    let mut materials = files_with(&scene_dir, "mat")?;
    materials.extend(files_with(&ap_dir, "mat")?);
    let scene = files_with(&scene_dir, "rad")?;
    let mut warnings = Vec::new();
    let mut windows = Vec::new();
    for f in files_with(&ap_dir, "rad")? {
        windows.extend(plain_apertures(&f, &root)?);
    }
    let group_dir = dir_of(&cfg, &dir, "APERTURE-GROUP", "aperture_group");
    let states = group_dir.join(cfg.get("APERTURE-GROUP").and_then(|s| s.get("states")).map(String::as_str).unwrap_or("states.json"));
    if states.is_file() {
        let bsdf_dir = dir_of(&cfg, &dir, "BSDF", "bsdf");
        windows.extend(aperture_groups(&states, &bsdf_dir, &root, &mut warnings)?);
    }
    for (section, what) in [("DYNAMIC-SCENE", "dynamic scene geometry"), ("INTERIOR-APERTURE-GROUP", "interior aperture groups")] {
        let d = dir_of(&cfg, &dir, section, "");
        if d != dir && d.join("states.json").is_file() {
            warnings.push(format!("{}: {what} ({}) are not read: cfsrad uses the static scene", cfg_file.display(), d.display()));
        }
    }
    let grids = files_with(&dir_of(&cfg, &dir, "GRID", "grid"), "pts")?.into_iter().map(|f| grid_file(&f)).collect::<Result<Vec<_>, _>>()?;
    let views = files_with(&dir_of(&cfg, &dir, "VIEW", "view"), "vf")?.into_iter().map(|f| super::build::read_view(&stem(&f), &f, Origin::new(&f, 0))).collect::<Result<Vec<View>, _>>()?;
    let name = root.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "model".into());
    let m = Model { path: cfg_file, root, name, units: Units::Metres, units_given: true, materials, scene, windows, grids, views, site: Site::default(), warnings };
    super::check::unique_names(&m)?;
    Ok(m)
}

/// Every polygon of a plain-aperture file, a window of its own (its file goes into the scene
/// as it is, once).
fn plain_apertures(file: &Path, root: &Path) -> Result<Vec<Window>, Error> {
    let prims = radfile::read(file, root)?;
    let mut out = Vec::new();
    for p in radfile::polygons(&prims, file)? {
        p.validate()?;
        let (name, origin, n) = (name_of(&p.name), p.origin.clone(), p.normal());
        out.push(Window { name, files: vec![file.to_path_buf()], polygons: vec![p], bsdf: None, up: "+Z".into(), up_vector: [0.0, 0.0, 1.0], room_normal: n, orientation_note: "not checked".into(), origin });
    }
    Ok(out)
}

fn grid_file(f: &Path) -> Result<Grid, Error> {
    let sensors = grid::read_pts(f)?;
    let origin = Origin::new(f, 0);
    if sensors.is_empty() {
        return Err(Error::at(&origin, "the grid file holds no sensor"));
    }
    Ok(Grid { name: stem(f), sensors, origin })
}

/// One window per group of `states.json`, from its state 0.
fn aperture_groups(states: &Path, bsdf_dir: &Path, root: &Path, warnings: &mut Vec<String>) -> Result<Vec<Window>, Error> {
    let whole = Origin::new(states, 0);
    let text = std::fs::read_to_string(states).map_err(|e| Error::at(&whole, format!("cannot read: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::at(&Origin::new(states, e.line()), format!("not valid JSON: {e}")))?;
    let groups = json.as_object().ok_or_else(|| Error::at(&whole, "expected an object: group name → list of states"))?;
    let group_dir = states.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for (group, list) in groups {
        let origin = Origin::new(states, line_of(&text, &format!("\"{group}\"")));
        let list = list.as_array().filter(|l| !l.is_empty()).ok_or_else(|| Error::at(&origin, format!("group '{group}': expected a list of states (state 0 the default)")))?;
        if list.len() > 1 {
            warnings.push(format!("{origin}: group '{group}' has {} states: cfsrad uses state 0 (the default)", list.len()));
        }
        let s0 = &list[0];
        let default = s0.get("default").and_then(|v| v.as_str()).ok_or_else(|| Error::at(&origin, format!("group '{group}': state 0 names no `default` geometry file")))?;
        let geo = group_dir.join(default);
        if !geo.is_file() {
            return Err(Error::at(&origin, format!("group '{group}': state 0's geometry '{default}' not found (looked for {})", geo.display())));
        }
        let tmtx = s0.get("tmtx").and_then(|v| v.as_str());
        out.push(group_window(&name_of(group), &geo, tmtx.map(|t| bsdf_dir.join(t)), &origin, root, warnings)?);
    }
    Ok(out)
}

/// The 1-based line where `needle` first appears (0: nowhere).
fn line_of(text: &str, needle: &str) -> usize {
    text.find(needle).map_or(0, |i| 1 + text[..i].matches('\n').count())
}

/// A group's window from its state-0 file: a CFS when its material is a `BSDF`.
fn group_window(name: &str, geo: &Path, tmtx: Option<PathBuf>, origin: &Origin, root: &Path, warnings: &mut Vec<String>) -> Result<Window, Error> {
    let prims = radfile::read(geo, root)?;
    let Some(b) = prims.iter().find(|p| p.ptype == "BSDF") else {
        return super::build::window_from_files(name, vec![geo.to_path_buf()], None, "+Z".into(), [0.0, 0.0, 1.0], origin.clone(), root);
    };
    let at = radfile::origin(b, geo);
    // void BSDF name  6 thickness "xml" ux uy uz funcfile  0  0 (or 3+ reals: extra reflectances)
    if b.sargs.len() < 6 {
        return Err(Error::at(&at, format!("BSDF '{}': expected 6 strings (thickness, XML file, up vector, function file), found {}", b.name, b.sargs.len())));
    }
    let xml_named = b.sargs[1].trim_matches('"');
    let from_material = root.join(xml_named);
    let xml = match tmtx {
        Some(t) if t.is_file() => t,
        _ if from_material.is_file() => from_material,
        _ => return Err(Error::at(&at, format!("BSDF '{}': its XML '{xml_named}' not found (looked for {}, relative to the folder's parent)", b.name, from_material.display()))),
    };
    let up = format!("{},{},{}", b.sargs[2], b.sargs[3], b.sargs[4]);
    let up_vector = super::parse_up(&up).ok_or_else(|| Error::at(&at, format!("BSDF '{}': up vector '{up}': expected three numbers, not all zero", b.name)))?;
    let w = super::build::window_from_files(name, vec![geo.to_path_buf()], Some(xml), up, up_vector, origin.clone(), root)?;
    let n = w.polygons[0].normal();
    let cos = crate::mkillum::geometry::dot(n, up_vector).abs() / crate::mkillum::geometry::norm(up_vector);
    if cos > 5f64.to_radians().cos() {
        warnings.push(format!("{at}: window '{name}': its up vector ({}) is within {:.1}° of the window's normal, so the BSDF's azimuths turn with small changes of either (honeybee's default up 0.01 0.01 1.0 does this on a skylight)", w.up, cos.min(1.0).acos().to_degrees()));
    }
    Ok(w)
}
