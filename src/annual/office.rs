//! The simulated office and its files: the demo's LESO room (lower double glazing, upper
//! CFS window as in the paper's Table 2), the work-plane sensors, the CFS data (the demo's
//! synthetic sample unless a file is given), and the scene texts each method needs.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};

use crate::bsdf::{BsdfFile, Direction, Matrix, Wavelength};
use crate::scene::{Grid, MkillumSettings, Pane, Room, Scene, Window};

/// The room, its windows and sensors.
#[derive(Debug, Clone)]
pub struct Office {
    pub room: Room,
    pub lower: Window,
    pub upper: Window,
    pub grid: Grid,
    /// The lower (plain) glazing is there; false: a wall in its place (CFS alone).
    pub plain: bool,
}

impl Office {
    /// The demo's office with work-plane sensors (0.8 m) every `spacing` metres.
    pub fn leso(spacing: f64) -> Office {
        let room = crate::demo::room();
        let grid = Grid::work_plane(&room, 0.8, spacing, 0.25);
        Office { room, lower: crate::demo::lower_window(), upper: crate::demo::upper_window(Pane::Open), grid, plain: true }
    }

    /// `x y z dx dy dz` per sensor.
    pub fn sensors(&self) -> Vec<[f64; 6]> {
        self.grid.points().iter().map(|p| [p[0], p[1], p[2], self.grid.normal[0], self.grid.normal[1], self.grid.normal[2]]).collect()
    }

    /// The CFS window's rectangle (x0, x1, z0, z1) on the façade.
    pub fn cfs_rect(&self) -> (f64, f64, f64, f64) {
        (self.upper.x0, self.upper.x1, self.upper.z0, self.upper.z1)
    }

    /// The same office with a wall where the plain glazing was: the CFS alone.
    pub fn cfs_only(&self) -> Office {
        Office { plain: false, ..self.clone() }
    }

    fn scene(&self) -> Scene {
        let s = Scene::new().room(self.room.clone());
        let s = if self.plain { s.window(self.lower.clone()) } else { s };
        s.window(self.upper.clone())
    }

    /// The room with its materials and the plain glazing (the CFS opening left open).
    pub fn room_text(&self) -> String {
        let s = self.scene();
        format!("# cfsrad annual: the office, its materials and the plain glazing\n{}\n{}", s.room_text(), s.glazing_text())
    }

    /// The CFS opening as a glow of radiance 1 (`cfs_glow`), the sky as `skyglow` (for the
    /// daylight-coefficient runs).
    pub fn dc_text(&self) -> String {
        let mut s = String::from("void glow cfs_glow\n0\n0\n4 1 1 1 0\n\ncfs_glow polygon cfs_window\n0\n0\n12\n");
        for v in self.upper.vertices() {
            s += &format!("  {} {} {}\n", v[0], v[1], v[2]);
        }
        s + "\n" + SKY_GLOW
    }

    /// The CFS opening closed by a black surface and the sky as `skyglow` (for the sun
    /// through the plain glazing alone).
    pub fn closed_text(&self) -> String {
        let mut s = String::from("void plastic cfs_black\n0\n0\n5 0 0 0 0 0\n\ncfs_black polygon cfs_closed\n0\n0\n12\n");
        for v in self.upper.vertices() {
            s += &format!("  {} {} {}\n", v[0], v[1], v[2]);
        }
        s + "\n" + SKY_GLOW
    }

    /// `cfs.rad`: the CFS surface with its `#@mkillum` line, `d=` naming `xml_name` beside it.
    pub fn cfs_text(&self, xml_name: &str, samples: u32) -> String {
        let st = MkillumSettings { samples, extra: vec!["x=i".into()], ..Default::default() };
        Scene::cfs_text(&self.upper, Path::new(xml_name), &st)
    }

    /// The scene of a check hour: sky text, the room, the CFS by our mkillum from `xml`.
    pub fn truth_scene(&self, sky_text: &str, xml: &Path, samples: u32) -> Scene {
        let st = MkillumSettings { samples, extra: vec!["x=i".into()], ..Default::default() };
        let upper = Window { pane: Pane::Cfs { xml: xml.to_path_buf(), settings: st }, ..self.upper.clone() };
        let s = Scene::new().room(self.room.clone());
        let s = if self.plain { s.window(self.lower.clone()) } else { s };
        s.window(upper)
            .add_text("sky", &format!("{}\n{}", sky_text.trim_end(), GLOWS))
    }
}

/// The whole sphere as one glow of radiance 1, binned by the caller.
pub const SKY_GLOW: &str = "void glow skyglow\n0\n0\n4 1 1 1 0\n\nskyglow source skydome\n0\n0\n4 0 0 1 360\n";

/// gendaylit's sky and ground distributions made visible.
pub const GLOWS: &str = "skyfunc glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\n\
skyfunc glow ground_glow\n0\n0\n4 1 1 1 0\n\nground_glow source ground\n0\n0\n4 0 0 -1 180\n";

/// The CFS data in use.
pub struct Cfs {
    pub xml: PathBuf,
    pub file: BsdfFile,
    pub synthetic: bool,
    pub description: String,
}

impl Cfs {
    pub fn matrix(&self) -> &Matrix {
        &self.file.component(Direction::TransmissionFront, Wavelength::Visible).expect("checked on load").matrix
    }
}

/// Reads a user's XML file (visible Transmission Front needed).
pub fn load(xml: &Path) -> anyhow::Result<Cfs> {
    let file = crate::bsdf::read_file(xml).with_context(|| format!("reading the CFS file {}", xml.display()))?;
    if file.component(Direction::TransmissionFront, Wavelength::Visible).is_none() {
        bail!("{}: no visible `Transmission Front` matrix (light entering the room); give a file that has one", xml.display());
    }
    Ok(Cfs { xml: xml.to_path_buf(), file, synthetic: false, description: format!("{} (given by the user)", xml.display()) })
}

/// The demo's sample: `cfsrad synth --kind lumitop --sym 3`, converted to 145 × 1297, in
/// `dir`. Synthetic, not measured.
pub fn demo_sample(dir: &Path) -> anyhow::Result<Cfs> {
    use crate::iea21::synth::{Kind, SynthParams, write_set};
    let data = dir.join("iea21");
    if data.exists() {
        std::fs::remove_dir_all(&data).with_context(|| format!("cannot clear {}", data.display()))?;
    }
    std::fs::create_dir_all(&data).with_context(|| format!("cannot create {}", data.display()))?;
    let files = write_set(Kind::Lumitop, &SynthParams { tau: None, sigma: None, sym: 3 }, &data)?;
    let (file, _) = crate::iea21::convert_files(&files, &Default::default()).map_err(|e| anyhow!("converting the synthetic sample: {e}"))?;
    let xml = dir.join("lumitop_synthetic_145x1297.xml");
    crate::bsdf::write_file(&xml, &file, &Default::default())?;
    Ok(Cfs {
        xml,
        file,
        synthetic: true,
        description: "synthetic Lumitop-like sample (`cfsrad synth --kind lumitop --sym 3`, 145 × 1297): NOT measured data".into(),
    })
}
