//! `cfsrad.toml`: the model file (schema in docs/model.md). Paths are relative to the file.

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use super::{Error, Grid, Model, Origin, Site, Units, View, Window, check_name, grid, parse_up, radfile};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileT {
    model: ModelT,
    #[serde(default)]
    window: Vec<Spanned<WindowT>>,
    #[serde(default)]
    grid: Vec<Spanned<GridT>>,
    #[serde(default)]
    view: Vec<Spanned<ViewT>>,
    site: Option<SiteT>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelT {
    name: Option<String>,
    units: Option<Spanned<String>>,
    #[serde(default)]
    materials: Vec<Spanned<String>>,
    #[serde(default)]
    scene: Vec<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WindowT {
    name: Spanned<String>,
    /// A file name or a list of them.
    file: Spanned<toml::Value>,
    bsdf: Option<Spanned<String>>,
    up: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridT {
    name: Spanned<String>,
    file: Option<Spanned<String>>,
    surface: Option<Spanned<String>>,
    height: Option<f64>,
    spacing: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ViewT {
    name: Spanned<String>,
    file: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SiteT {
    latitude: Option<f64>,
    longitude: Option<f64>,
    timezone: Option<f64>,
    elevation: Option<f64>,
    #[serde(default)]
    rotation: f64,
}

/// The file's text and where it is, to turn byte spans into `file:line`.
struct Src<'a> {
    path: &'a Path,
    root: PathBuf,
    text: &'a str,
}

impl Src<'_> {
    fn at(&self, span: Range<usize>) -> Origin {
        let line = 1 + self.text.as_bytes()[..span.start.min(self.text.len())].iter().filter(|&&b| b == b'\n').count();
        Origin::new(self.path, line)
    }
    /// A path the file names: relative to the file's directory; it must exist.
    fn file(&self, s: &Spanned<String>, what: &str) -> Result<PathBuf, Error> {
        let p = self.root.join(s.get_ref());
        if p.is_file() {
            Ok(p)
        } else {
            Err(Error::at(&self.at(s.span()), format!("{what} '{}' not found (looked for {})", s.get_ref(), p.display())))
        }
    }
}

/// Reads and checks a model file. Window files are read for their polygons; grids are made.
pub fn load(path: &Path) -> Result<Model, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::at(&Origin::new(path, 0), format!("cannot read the model file: {e}")))?;
    let root = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
    let root = root.canonicalize().map_err(|e| Error::at(&Origin::new(path, 0), format!("cannot resolve its directory: {e}")))?;
    let src = Src { path, root: root.clone(), text: &text };
    let f: FileT = toml::from_str(&text).map_err(|e| {
        let o = e.span().map(|s| src.at(s)).unwrap_or_else(|| Origin::new(path, 0));
        Error::at(&o, format!("{} (schema: docs/model.md)", e.message().trim()))
    })?;
    let units = match &f.model.units {
        None => None,
        Some(u) => Some(match u.get_ref().as_str() {
            "m" | "meters" | "metres" => Units::Metres,
            "ft" | "feet" => Units::Feet,
            other => return Err(Error::at(&src.at(u.span()), format!("units = {other:?}: expected \"m\" or \"ft\""))),
        }),
    };
    let files = |v: &[Spanned<String>], what: &str| v.iter().map(|s| src.file(s, what)).collect::<Result<Vec<_>, _>>();
    let materials = files(&f.model.materials, "material file")?;
    let scene = files(&f.model.scene, "scene file")?;
    let windows = f.window.iter().map(|w| window(&src, w)).collect::<Result<Vec<_>, _>>()?;
    let views = f.view.iter().map(|v| view(&src, v)).collect::<Result<Vec<_>, _>>()?;
    let site = f.site.map(|s| Site { latitude: s.latitude, longitude: s.longitude, timezone: s.timezone, elevation: s.elevation, rotation: s.rotation }).unwrap_or_default();
    let name = f.model.name.unwrap_or_else(|| root.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "model".into()));
    let mut m = Model {
        path: path.to_path_buf(),
        root,
        name,
        units: units.unwrap_or(Units::Metres),
        units_given: units.is_some(),
        materials,
        scene,
        windows,
        grids: Vec::new(),
        views,
        site,
        warnings: Vec::new(),
    };
    // Grids last: a grid that takes cfsrad's default distances needs the model's units.
    m.grids = f.grid.iter().map(|g| grid_of(&src, g, &m)).collect::<Result<Vec<_>, _>>()?;
    super::check::unique_names(&m)?;
    Ok(m)
}

/// cfsrad's work plane when a grid on a surface does not give its own: 0.8 m above the
/// surface, 0.5 m cells (the peers' defaults are 0.76–0.8 m and 0.5–0.6 m).
pub const DEFAULT_HEIGHT_M: f64 = 0.8;
pub const DEFAULT_SPACING_M: f64 = 0.5;

fn window(src: &Src, w: &Spanned<WindowT>) -> Result<Window, Error> {
    let origin = src.at(w.span());
    let t = w.get_ref();
    check_name(t.name.get_ref(), &src.at(t.name.span()), "window")?;
    let list_err = || Error::at(&src.at(t.file.span()), "`file` must be a file name or a list of file names");
    let names: Vec<Spanned<String>> = match t.file.get_ref() {
        toml::Value::String(s) => vec![Spanned::new(t.file.span(), s.clone())],
        toml::Value::Array(v) => v.iter().map(|x| x.as_str().map(|s| Spanned::new(t.file.span(), s.to_string())).ok_or_else(list_err)).collect::<Result<_, _>>()?,
        _ => return Err(list_err()),
    };
    if names.is_empty() {
        return Err(Error::at(&origin, format!("window '{}': `file` names no file", t.name.get_ref())));
    }
    let files = names.iter().map(|s| src.file(s, "window file")).collect::<Result<Vec<_>, _>>()?;
    let bsdf = t.bsdf.as_ref().map(|b| src.file(b, "BSDF file")).transpose()?;
    let (up, up_vector) = match &t.up {
        None => ("+Z".to_string(), [0.0, 0.0, 1.0]),
        Some(u) => {
            let v = parse_up(u.get_ref()).ok_or_else(|| Error::at(&src.at(u.span()), format!("up = {:?}: expected +X, -Y, +Z ... or \"ux,uy,uz\"", u.get_ref())))?;
            (u.get_ref().clone(), v)
        }
    };
    super::build::window_from_files(t.name.get_ref(), files, bsdf, up, up_vector, origin, &src.root)
}

fn grid_of(src: &Src, g: &Spanned<GridT>, m: &Model) -> Result<Grid, Error> {
    let origin = src.at(g.span());
    let t = g.get_ref();
    check_name(t.name.get_ref(), &src.at(t.name.span()), "grid")?;
    let sensors = match (&t.file, &t.surface) {
        (Some(f), None) => grid::read_pts(&src.file(f, "sensor file")?)?,
        (None, Some(s)) => {
            let file = src.file(s, "grid surface")?;
            let default = |what: &str, metres: f64| -> Result<f64, Error> {
                m.need_units(&format!("grid '{}' ({origin}): it gives no `{what}`, so cfsrad's {metres} m is used", t.name.get_ref()))?;
                Ok(m.from_metres(metres))
            };
            let height = match t.height {
                Some(h) => h,
                None => default("height", DEFAULT_HEIGHT_M)?,
            };
            let spacing = match t.spacing {
                Some(s) => s,
                None => default("spacing", DEFAULT_SPACING_M)?,
            };
            grid::from_surface(&file, &src.root, height, spacing, &origin)?
        }
        _ => return Err(Error::at(&origin, format!("grid '{}': give `file = \"x.pts\"` or `surface = \"floor.rad\"` (with height and spacing), one of the two", t.name.get_ref()))),
    };
    if sensors.is_empty() {
        return Err(Error::at(&origin, format!("grid '{}' has no sensors", t.name.get_ref())));
    }
    Ok(Grid { name: t.name.get_ref().clone(), sensors, origin })
}

fn view(src: &Src, v: &Spanned<ViewT>) -> Result<View, Error> {
    let t = v.get_ref();
    check_name(t.name.get_ref(), &src.at(t.name.span()), "view")?;
    let file = src.file(&t.file, "view file")?;
    super::build::read_view(t.name.get_ref(), &file, src.at(v.span()))
}

/// Reads a window's polygons from its files (used by the honeybee reader too).
pub(super) fn polygons_of(files: &[PathBuf], root: &Path) -> Result<Vec<super::Polygon>, Error> {
    let mut polys = Vec::new();
    for f in files {
        let prims = radfile::read(f, root)?;
        polys.extend(radfile::polygons(&prims, f)?);
    }
    Ok(polys)
}
