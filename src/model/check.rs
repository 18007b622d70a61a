//! What a model holds and what is wrong with it: names, modifiers (oconv), each window's room
//! side, sensors outside the model or inside a wall, windows no sensor can see.

use std::path::Path;

use serde::Serialize;

use super::{Error, Model, Origin, radfile};
use crate::engine::Engine;
use crate::mkillum::geometry::{dot, sub};

/// Two windows, grids or views of one name would write over each other's outputs.
pub fn unique_names(m: &Model) -> Result<(), Error> {
    let mut seen: Vec<(&str, &Origin)> = Vec::new();
    let all = m.windows.iter().map(|w| (w.name.as_str(), &w.origin)).chain(m.grids.iter().map(|g| (g.name.as_str(), &g.origin))).chain(m.views.iter().map(|v| (v.name.as_str(), &v.origin)));
    for (n, o) in all {
        if let Some((_, first)) = seen.iter().find(|(s, _)| *s == n) {
            return Err(Error::at(o, format!("the name '{n}' is used twice (first at {first}); windows, grids and views need names of their own")));
        }
        seen.push((n, o));
    }
    Ok(())
}

/// The checks that need the engine, with what they found.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub windows: Vec<WindowReport>,
    pub grids: Vec<GridReport>,
    pub bounds: ([f64; 3], [f64; 3]),
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct WindowReport {
    pub name: String,
    pub polygons: usize,
    pub area: f64,
    pub room_normal: [f64; 3],
    pub orientation: String,
    pub bsdf: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct GridReport {
    pub name: String,
    pub sensors: usize,
    pub outside: usize,
    pub in_solid: usize,
}

/// Builds the model's octree (CFS openings open) in `dir`, turning oconv's complaints into
/// `file:line` messages, and runs every check. Sets each window's room side.
pub fn run(m: &mut Model, engine: &Engine, dir: &Path) -> Result<Report, Error> {
    let oct = dir.join("model_check.oct");
    let files = m.scene_files();
    let mut oc = crate::radiance::oconv::Oconv::new().cwd(&m.root).search(&m.root);
    for f in &files {
        oc = oc.input(f);
    }
    if let Err(e) = oc.build(engine, &oct) {
        return Err(locate_oconv_error(&e.to_string(), m).unwrap_or_else(|| e.into()));
    }
    let sides = super::orient::orient(m, engine, &oct)?;
    let bounds = bbox(engine, m)?;
    let mut warnings = Vec::new();
    for (w, side) in m.windows.iter().zip(&sides) {
        // Closed on both sides: the wall behind the window has no opening (a common slip:
        // the pane drawn in front of a solid wall); no daylight would reach it.
        if side.escape_front == 0 && side.escape_back == 0 {
            warnings.push(format!("{}: window '{}': no ray from either side of it reaches the sky: the wall behind it has no opening? (no daylight would pass)", w.origin, w.name));
        }
    }
    let mut grids = Vec::new();
    let faces_out = faces_out(engine, &oct, m)?;
    if faces_out && !m.grids.is_empty() {
        warnings.push(format!("{}: the room's surfaces face out of it (as honeybee writes them): a sensor inside a solid cannot be told from one in the room by the surfaces it sees, so that check is not made", m.path.display()));
    }
    for g in &m.grids {
        let outside: Vec<usize> = (0..g.sensors.len()).filter(|&i| (0..3).any(|k| g.sensors[i][k] < bounds.0[k] || g.sensors[i][k] > bounds.1[k])).collect();
        let in_solid = if faces_out { Vec::new() } else { in_solid(engine, &oct, m, &g.sensors)? };
        if !outside.is_empty() {
            let hint = if m.units == super::Units::Feet { " (a grid in metres beside geometry in feet?)" } else { "" };
            warnings.push(format!("{}: grid '{}': {} of {} sensors lie outside the model's bounds {}..{}{hint}: {}", g.origin, g.name, outside.len(), g.sensors.len(), p3(bounds.0), p3(bounds.1), where_(&g.sensors, &outside)));
        }
        if !in_solid.is_empty() {
            warnings.push(format!("{}: grid '{}': {} of {} sensors look out of the back of surfaces in most directions (inside a wall or a piece of furniture?): {}", g.origin, g.name, in_solid.len(), g.sensors.len(), where_(&g.sensors, &in_solid)));
        }
        grids.push(GridReport { name: g.name.clone(), sensors: g.sensors.len(), outside: outside.len(), in_solid: in_solid.len() });
    }
    let (sensors, _) = m.all_sensors();
    for w in &m.windows {
        let c = w.polygons[0].centroid();
        let seen = sensors.iter().any(|s| dot(sub([s[0], s[1], s[2]], c), w.room_normal) > 0.0);
        if !sensors.is_empty() && !seen {
            return Err(Error::at(&w.origin, format!("window '{}' faces away from every sensor: its room side ({:?}) holds none of them", w.name, w.room_normal)));
        }
    }
    let windows = m.windows.iter().map(|w| WindowReport { name: w.name.clone(), polygons: w.polygons.len(), area: w.area(), room_normal: w.room_normal, orientation: w.orientation_note.clone(), bsdf: w.bsdf.as_ref().map(|b| b.display().to_string()) }).collect();
    m.warnings.extend(warnings.iter().cloned());
    Ok(Report { windows, grids, bounds, warnings })
}

fn p3(p: [f64; 3]) -> String {
    format!("({}, {}, {})", p[0], p[1], p[2])
}

/// Where some sensors of a grid are: their extent and the first few (1-based, the line of
/// a `.pts` file without comments).
fn where_(sensors: &[[f64; 6]], which: &[usize]) -> String {
    let pos = |i: usize| [sensors[i][0], sensors[i][1], sensors[i][2]];
    let (lo, hi) = super::geometry::bounds(which.iter().map(|&i| pos(i))).unwrap_or(([0.0; 3], [0.0; 3]));
    let first: Vec<String> = which.iter().take(3).map(|&i| format!("sensor {} at {}", i + 1, p3(pos(i)))).collect();
    format!("they span {}..{}; {}{}", p3(lo), p3(hi), first.join(", "), if which.len() > 3 { ", ..." } else { "" })
}

/// oconv names the file but not the line: find the primitive that uses the modifier.
fn locate_oconv_error(msg: &str, m: &Model) -> Option<Error> {
    let (_, rest) = msg.split_once("undefined modifier \"")?;
    let modifier = rest.split('"').next()?;
    for f in m.scene_files() {
        let prims = radfile::read(&f, &m.root).ok()?;
        if let Some(p) = prims.iter().find(|p| p.modifier == modifier) {
            return Some(Error::at(&radfile::origin(p, &f), format!("{} '{}': undefined modifier '{modifier}' (define it in a materials file listed before this one)", p.ptype, p.name)));
        }
    }
    None
}

/// The scene's bounds by getbbox.
fn bbox(engine: &Engine, m: &Model) -> Result<([f64; 3], [f64; 3]), Error> {
    let files = m.scene_files();
    let o = crate::radiance::Run::new(engine, "getbbox").arg("-h").args(files.iter().map(|f| f.as_os_str().to_os_string())).cwd(&m.root).output(None)?;
    let v: Vec<f64> = String::from_utf8_lossy(&o.stdout).split_whitespace().filter_map(|w| w.parse().ok()).collect();
    if v.len() != 6 {
        return Err(Error::at(&Origin::new(&m.path, 0), format!("getbbox printed no bounds for the model's files: {}", o.stderr.trim())));
    }
    Ok(([v[0], v[2], v[4]], [v[1], v[3], v[5]]))
}

/// Whether the room's surfaces face out of it: seen from just inside each window (a point
/// known to be in the room), more of the surfaces hit along the axes show their backs.
fn faces_out(engine: &Engine, oct: &Path, m: &Model) -> Result<bool, Error> {
    let probes: Vec<[f64; 6]> = m
        .windows
        .iter()
        .map(|w| {
            let c = w.polygons[0].centroid();
            let e = 1e-3 * w.area().sqrt().max(1e-3);
            [c[0] + e * w.room_normal[0], c[1] + e * w.room_normal[1], c[2] + e * w.room_normal[2], 0.0, 0.0, 1.0]
        })
        .collect();
    if probes.is_empty() {
        return Ok(false);
    }
    // Hits closer than 10 offsets are the window itself (a plain window is in the scene).
    let near = 1e-2 * m.windows.iter().map(|w| w.area().sqrt()).fold(f64::INFINITY, f64::min).max(1e-3);
    let (back, front) = axis_hits(engine, oct, m, &probes, near)?.iter().fold((0, 0), |(b, f), h| (b + h.0, f + h.1));
    Ok(back > front)
}

/// Per point, how many of the six axis rays hit the back of a surface, and how many its
/// front (hits nearer than `near` not counted).
fn axis_hits(engine: &Engine, oct: &Path, m: &Model, points: &[[f64; 6]], near: f64) -> Result<Vec<(usize, usize)>, Error> {
    use crate::radiance::rtrace::{Ray, Rtrace};
    let rays: Vec<Ray> = points.iter().flat_map(|s| AXES.iter().map(move |d| Ray::new([s[0], s[1], s[2]], *d))).collect();
    let rt = Rtrace::new(oct).options(crate::radiance::RenderOptions { ab: Some(0), ..Default::default() }).output("LN").cwd(&m.root);
    let mut p = rt.spawn(engine)?;
    let mut v = Vec::new();
    p.trace_raw(&rays, &mut v)?;
    p.finish()?;
    Ok((0..points.len())
        .map(|k| {
            let (mut back, mut front) = (0, 0);
            for (a, d) in AXES.iter().enumerate() {
                let r = &v[(k * 6 + a) * 4..(k * 6 + a + 1) * 4];
                if r[0] < 1e9 && r[0] as f64 > near {
                    if d[0] * r[1] as f64 + d[1] * r[2] as f64 + d[2] * r[3] as f64 > 0.0 {
                        back += 1;
                    } else {
                        front += 1;
                    }
                }
            }
            (back, front)
        })
        .collect())
}

const AXES: [[f64; 3]; 6] = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];

/// Sensors that see the back of a surface along most of the six axis directions.
fn in_solid(engine: &Engine, oct: &Path, m: &Model, sensors: &[[f64; 6]]) -> Result<Vec<usize>, Error> {
    Ok(axis_hits(engine, oct, m, sensors, 0.0)?.iter().enumerate().filter(|(_, h)| h.0 >= 4).map(|(k, _)| k).collect())
}
