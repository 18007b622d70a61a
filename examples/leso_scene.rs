//! A scripted simulation with cfsrad's scene API: the LESO office at the equinox, noon CET,
//! plain double glazing, or a CFS in the upper window when a BSDF XML file is given.
//!
//! `cargo run --example leso_scene -- [OUT_DIR] [CFS.xml]`
//!
//! `cargo test --examples` runs it as a test (plain glazing, tiny picture).

use std::path::{Path, PathBuf};

use cfsrad::engine::Engine;
use cfsrad::picture::{FalseColor, GridMap, Unit, write_grid_falsecolor};
use cfsrad::radiance::RenderOptions;
use cfsrad::radiance::gensky::{Gensky, Site, SkyType};
use cfsrad::radiance::rpict::View;
use cfsrad::scene::{Grid, MkillumSettings, Pane, Room, Scene, Window};

/// What the example found.
pub struct Outcome {
    pub sun_altitude: f64,
    pub workplane_mean: f64,
    pub workplane_max: f64,
    pub ceiling_mean: f64,
}

pub fn simulate(
    out: &Path,
    cfs: Option<&Path>,
    size: u32,
) -> Result<Outcome, Box<dyn std::error::Error>> {
    let engine = Engine::ensure()?;
    let room = Room::leso();
    let upper = match cfs {
        Some(xml) => Pane::Cfs {
            xml: xml.to_path_buf(),
            settings: MkillumSettings {
                samples: 1000,
                ..Default::default()
            },
        },
        None => Pane::Glass {
            transmittance: 0.78,
        },
    };
    let scene = Scene::new()
        .room(room.clone())
        .window(Window::new("lower", 0.1, 3.35, 0.8, 2.05, Pane::Glass { transmittance: 0.78 }))
        .window(Window::new("upper", 0.1, 3.35, 2.1, 2.7, upper))
        .sky(Gensky::new(3, 20, 12.0, Site::LAUSANNE, SkyType::ClearWithSun))
        // raw Radiance text goes in as it is: a desk in the middle of the room
        .add_text("desk", "void plastic desk_mat\n0\n0\n5 .5 .35 .2 0 0\n\n!genbox desk_mat desk 1.2 0.7 0.03 | xform -t 1.1 3.0 0.72\n");
    let built = scene.build(engine, &out.join("scene"), &Default::default())?;
    let opts = RenderOptions {
        ab: Some(1),
        ad: Some(256),
        as_: Some(64),
        aa: Some(0.2),
        ar: Some(32),
        ..Default::default()
    };
    let pic = built.render(
        engine,
        &View::perspective([1.725, 0.3, 1.35], [0.0, 1.0, 0.08], 95.0, 78.0),
        size,
        size,
        &opts,
        &out.join("view.hdr"),
    )?;
    pic.write_png(&out.join("view.png"), None)?;
    pic.write_falsecolor_png(
        &out.join("view_luminance.png"),
        &FalseColor {
            decades: 3,
            ..Default::default()
        },
    )?;
    let grid_opts = RenderOptions {
        ab: Some(2),
        ..opts
    };
    let wp = built.illuminance(engine, &Grid::work_plane(&room, 0.8, 0.5, 0.5), &grid_opts)?;
    let ceiling = built.illuminance(engine, &Grid::ceiling(&room, 0.5, 0.5), &grid_opts)?;
    wp.write_csv(&out.join("workplane.csv"))?;
    write_grid_falsecolor(
        &out.join("workplane.png"),
        &GridMap {
            values: &wp.values,
            nx: wp.nx,
            ny: wp.ny,
            cell: 30,
            caption: Some("façade at the top".into()),
            numbers: true,
        },
        &FalseColor {
            unit: Unit::Lux,
            decades: 3,
            ..Default::default()
        },
    )?;
    Ok(Outcome {
        sun_altitude: built
            .sky
            .as_ref()
            .and_then(|s| s.sun_altitude)
            .unwrap_or(f64::NAN),
        workplane_mean: wp.mean(),
        workplane_max: wp.max(),
        ceiling_mean: ceiling.mean(),
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "leso-scene".into()));
    let cfs = args.next().map(PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let o = simulate(&out, cfs.as_deref(), 320)?;
    println!(
        "sun altitude {:.1}°; work plane mean {:.0} lx, max {:.0} lx; ceiling mean {:.0} lx; pictures in {}",
        o.sun_altitude,
        o.workplane_mean,
        o.workplane_max,
        o.ceiling_mean,
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn example_runs_and_sees_daylight() {
        let d = tempfile::tempdir().unwrap();
        let o = super::simulate(d.path(), None, 64).unwrap();
        assert!((o.sun_altitude - 41.8).abs() < 0.5, "{}", o.sun_altitude);
        // The equinox sun reaches the work plane through the glazing: direct sun ~ tens of klx.
        assert!(o.workplane_max > 10_000.0, "{}", o.workplane_max);
        assert!(o.workplane_mean > 300.0 && o.ceiling_mean > 100.0);
        for f in [
            "view.png",
            "view_luminance.png",
            "workplane.png",
            "workplane.csv",
        ] {
            assert!(d.path().join(f).is_file(), "{f}");
        }
    }
}
