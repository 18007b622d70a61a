//! honeybee-radiance model folders read as models: one the test writes in the documented
//! layout (docs/model.md, "Honeybee folders"), and one written by honeybee-radiance itself
//! (`translate model-to-rad-folder`, from a Model JSON the test makes) when
//! `CFSRAD_HONEYBEE` names its `honeybee-radiance` program (`.ci/run` installs it; under
//! CI=true the test fails without it).

use std::path::{Path, PathBuf};
use std::process::Command;

use cfsrad::engine::Engine;
use cfsrad::model::{self, Model};

fn write(p: &Path, text: &str) {
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(p, text).unwrap();
}

/// A lambertian CFS, τ = 0.5 for every incidence, all four Klems blocks, by upstream
/// bsdf2klems (its files carry the AngleBasis block that honeybee looks for).
fn lambertian_xml(engine: &Engine, out: &Path) {
    let o = cfsrad::radiance::Run::new(engine, "bsdf2klems").args(["-n", "4", "+forward", "-e", "lamb(ix,iy,iz,ox,oy,oz)=if(-iz*oz,0.5/PI,0);", "lamb"]).output(None).unwrap();
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    std::fs::write(out, &o.stdout).unwrap();
}

fn polygon(modifier: &str, name: &str, v: &[[f64; 3]]) -> String {
    let mut s = format!("{modifier} polygon {name}\n0\n0\n{}", v.len() * 3);
    for p in v {
        s += &format!(" {} {} {}", p[0], p[1], p[2]);
    }
    s + "\n"
}

fn holed(o: [[f64; 3]; 4], h: [[f64; 3]; 4]) -> Vec<[f64; 3]> {
    vec![o[0], o[1], o[2], o[3], h[0], h[3], h[2], h[1], h[0], o[3]]
}

/// A 4 × 5 × 3 room in honeybee's layout: walls facing out (as honeybee writes them), a plain
/// window in the south wall, a CFS aperture group in the east wall and another in the roof
/// (with honeybee's default up 0.01 0.01 1.0), a floor grid, a view.
fn handmade(engine: &Engine, top: &Path) -> PathBuf {
    let d = top.join("model");
    write(&d.join("folder.cfg"), "[GLOBAL]\nstatic_apertures = __static_apertures__  # a comment\n\n[APERTURE]\npath = aperture\n\n[APERTURE-GROUP]\npath = aperture_group\nstates = states.json\n\n[BSDF]\npath = bsdf\n\n[GRID]\npath = grid\n\n[SCENE]\npath = scene\n\n[VIEW]\npath = view\n");
    write(&d.join("scene/envelope.mat"), "void plastic wall\n0\n0\n5 .5 .5 .5 0 0\n");
    write(&d.join("scene/envelope.blk"), "void plastic wall\n0\n0\n5 0 0 0 0 0\n");
    let walls = [
        ("floor", vec![[0.0, 0.0, 0.0], [0.0, 5.0, 0.0], [4.0, 5.0, 0.0], [4.0, 0.0, 0.0]]),
        // Walls and roof with their openings, as honeybee writes them: the outer loop, the
        // hole the other way round, a seam.
        ("roof", holed([[0.0, 0.0, 3.0], [4.0, 0.0, 3.0], [4.0, 5.0, 3.0], [0.0, 5.0, 3.0]], [[1.0, 2.0, 3.0], [3.0, 2.0, 3.0], [3.0, 3.0, 3.0], [1.0, 3.0, 3.0]])),
        ("south", holed([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.0, 0.0, 3.0], [0.0, 0.0, 3.0]], [[1.0, 0.0, 1.0], [3.0, 0.0, 1.0], [3.0, 0.0, 2.0], [1.0, 0.0, 2.0]])),
        ("north", vec![[4.0, 5.0, 0.0], [0.0, 5.0, 0.0], [0.0, 5.0, 3.0], [4.0, 5.0, 3.0]]),
        ("east", holed([[4.0, 0.0, 0.0], [4.0, 5.0, 0.0], [4.0, 5.0, 3.0], [4.0, 0.0, 3.0]], [[4.0, 1.0, 1.0], [4.0, 3.0, 1.0], [4.0, 3.0, 2.0], [4.0, 1.0, 2.0]])),
        ("west", vec![[0.0, 5.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [0.0, 5.0, 3.0]]),
    ];
    write(&d.join("scene/envelope.rad"), &walls.iter().map(|(n, v)| polygon("wall", n, v)).collect::<String>());
    write(&d.join("aperture/aperture.mat"), "void glass glazing\n0\n0\n3 .7 .7 .7\n");
    let south = polygon("glazing", "south_win", &[[1.0, 0.0, 1.0], [3.0, 0.0, 1.0], [3.0, 0.0, 2.0], [1.0, 0.0, 2.0]]);
    write(&d.join("aperture/aperture.rad"), &south);
    lambertian_xml(engine, &d.join("bsdf/lamb.xml"));
    let state = |name: &str, v: &[[f64; 3]]| format!("# STATE 0 for \"{name}\"\n\nvoid BSDF lamb\n6 0.0 \"./model/bsdf/lamb.xml\" 0.01 0.01 1.0 .\n0\n0\n\n{}", polygon("lamb", name, v));
    write(&d.join("aperture_group/east..default..0.rad"), &state("east", &[[4.0, 1.0, 1.0], [4.0, 3.0, 1.0], [4.0, 3.0, 2.0], [4.0, 1.0, 2.0]]));
    write(&d.join("aperture_group/sky..default..0.rad"), &state("sky", &[[1.0, 2.0, 3.0], [3.0, 2.0, 3.0], [3.0, 3.0, 3.0], [1.0, 3.0, 3.0]]));
    write(&d.join("aperture_group/states.json"), "{\n  \"east\": [\n    {\"identifier\": \"0_east\", \"default\": \"./east..default..0.rad\", \"tmtx\": \"lamb.xml\"}\n  ],\n  \"sky\": [\n    {\"identifier\": \"0_sky\", \"default\": \"./sky..default..0.rad\", \"tmtx\": \"lamb.xml\"}\n  ]\n}\n");
    write(&d.join("grid/floor.pts"), &(0..20).map(|k| format!("{} {} 0.8 0 0 1\n", 0.5 + (k % 4) as f64, 0.5 + (k / 4) as f64)).collect::<String>());
    write(&d.join("view/inside.vf"), "rvu -vtv -vp 2 4.5 1.5 -vd 0 -1 0 -vu 0 0 1 -vh 60 -vv 60");
    d
}

#[test]
fn a_folder_in_the_documented_layout_is_a_model() {
    let engine = Engine::ensure().unwrap();
    let t = tempfile::tempdir().unwrap();
    let d = handmade(engine, t.path());
    let mut m = Model::load(&d).unwrap();
    assert!(m.units_given && m.units == model::Units::Metres);
    let names = |v: &[PathBuf]| v.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect::<Vec<_>>();
    assert_eq!(names(&m.materials), ["envelope.mat", "aperture.mat"]);
    assert_eq!(names(&m.scene), ["envelope.rad"]);
    assert_eq!(m.windows.iter().map(|w| (w.name.as_str(), w.is_cfs())).collect::<Vec<_>>(), [("south_win", false), ("east", true), ("sky", true)]);
    let east = m.window("east").unwrap();
    assert_eq!(east.bsdf.as_deref(), Some(d.join("bsdf/lamb.xml").canonicalize().unwrap().as_path()));
    assert_eq!(east.up_vector, [0.01, 0.01, 1.0]);
    assert_eq!(m.grids[0].name, "floor");
    assert_eq!(m.grids[0].sensors.len(), 20);
    assert_eq!(m.views[0].args, ["-vtv", "-vp", "2", "4.5", "1.5", "-vd", "0", "-1", "0", "-vu", "0", "0", "1", "-vh", "60", "-vv", "60"]);
    // The skylight's up is 0.8° from its normal: said.
    assert!(m.warnings.iter().any(|w| w.contains("window 'sky'") && w.contains("within 0.8°")), "{:?}", m.warnings);
    assert!(!m.warnings.iter().any(|w| w.contains("window 'east'")), "{:?}", m.warnings);
    // The room side of each, whatever honeybee's vertex order (outward).
    let rep = model::check::run(&mut m, engine, t.path()).unwrap();
    assert_eq!(m.window("south_win").unwrap().room_normal, [0.0, 1.0, 0.0]);
    assert_eq!(m.window("east").unwrap().room_normal, [-1.0, 0.0, 0.0]);
    assert_eq!(m.window("sky").unwrap().room_normal, [0.0, 0.0, -1.0]);
    assert!(rep.grids[0].outside == 0 && rep.grids[0].in_solid == 0);
}

#[test]
fn a_folder_with_a_bad_state_says_where() {
    let engine = Engine::ensure().unwrap();
    let t = tempfile::tempdir().unwrap();
    let d = handmade(engine, t.path());
    let s = d.join("aperture_group/states.json");
    let text = std::fs::read_to_string(&s).unwrap().replace("./sky..default..0.rad", "./nowhere.rad");
    std::fs::write(&s, &text).unwrap();
    let e = Model::load(&d).unwrap_err().to_string();
    let line = text.lines().position(|l| l.contains("\"sky\"")).unwrap() + 1;
    assert!(e.contains(&format!("states.json:{line}: group 'sky': state 0's geometry './nowhere.rad' not found")), "{e}");
    // The XML the material names, missing.
    std::fs::write(&s, text.replace("./nowhere.rad", "./sky..default..0.rad").replace("\"tmtx\": \"lamb.xml\"", "\"tmtx\": \"gone.xml\"")).unwrap();
    let f = d.join("aperture_group/east..default..0.rad");
    std::fs::write(&f, std::fs::read_to_string(&f).unwrap().replace("lamb.xml", "gone.xml")).unwrap();
    let e = Model::load(&d).unwrap_err().to_string();
    assert!(e.contains("east..default..0.rad:3: BSDF 'lamb': its XML './model/bsdf/gone.xml' not found"), "{e}");
}

/// honeybee-radiance, when CFSRAD_HONEYBEE names it; None (the test skipped) outside CI.
fn honeybee() -> Option<PathBuf> {
    match std::env::var_os("CFSRAD_HONEYBEE") {
        Some(p) => Some(PathBuf::from(p)),
        None if std::env::var("CI").is_ok_and(|v| v == "true") => panic!("CI=true and CFSRAD_HONEYBEE is not set: .ci/run installs honeybee-radiance and sets it"),
        None => {
            eprintln!("skipped: set CFSRAD_HONEYBEE=path/to/honeybee-radiance (pip install honeybee-radiance) to run this test");
            None
        }
    }
}

fn face3d(v: &[[f64; 3]]) -> serde_json::Value {
    serde_json::json!({"type": "Face3D", "boundary": v})
}

/// honeybee-schema's Model: one 4 × 5 × 3 m room, a plain aperture in the south wall, an
/// aperture group with a BSDF state in the east wall, a floor grid and a view.
fn model_json(xml: &str) -> serde_json::Value {
    use serde_json::json;
    let aperture = |id: &str, v: &[[f64; 3]], group: bool| {
        let mut r = json!({"type": "ApertureRadiancePropertiesAbridged"});
        if group {
            r["dynamic_group_identifier"] = json!("cfsgroup");
            r["states"] = json!([{"type": "RadianceSubFaceStateAbridged", "modifier": "lamb"}]);
        }
        json!({"type": "Aperture", "identifier": id, "geometry": face3d(v), "boundary_condition": {"type": "Outdoors"}, "properties": {"type": "AperturePropertiesAbridged", "radiance": r}})
    };
    let face = |id: &str, v: &[[f64; 3]], kind: &str, aps: Vec<serde_json::Value>| {
        let bc = if kind == "Floor" { json!({"type": "Ground"}) } else { json!({"type": "Outdoors"}) };
        json!({"type": "Face", "identifier": id, "geometry": face3d(v), "face_type": kind, "boundary_condition": bc, "apertures": aps,
               "properties": {"type": "FacePropertiesAbridged", "radiance": {"type": "FaceRadiancePropertiesAbridged"}}})
    };
    let faces = vec![
        face("floor", &[[0.0, 0.0, 0.0], [0.0, 5.0, 0.0], [4.0, 5.0, 0.0], [4.0, 0.0, 0.0]], "Floor", vec![]),
        face("roof", &[[0.0, 0.0, 3.0], [4.0, 0.0, 3.0], [4.0, 5.0, 3.0], [0.0, 5.0, 3.0]], "RoofCeiling", vec![]),
        face("south", &[[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.0, 0.0, 3.0], [0.0, 0.0, 3.0]], "Wall", vec![aperture("plainwin", &[[1.0, 0.0, 1.0], [3.0, 0.0, 1.0], [3.0, 0.0, 2.0], [1.0, 0.0, 2.0]], false)]),
        face("north", &[[4.0, 5.0, 0.0], [0.0, 5.0, 0.0], [0.0, 5.0, 3.0], [4.0, 5.0, 3.0]], "Wall", vec![]),
        face("east", &[[4.0, 0.0, 0.0], [4.0, 5.0, 0.0], [4.0, 5.0, 3.0], [4.0, 0.0, 3.0]], "Wall", vec![aperture("cfswin", &[[4.0, 1.0, 1.0], [4.0, 3.0, 1.0], [4.0, 3.0, 2.0], [4.0, 1.0, 2.0]], true)]),
        face("west", &[[0.0, 5.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [0.0, 5.0, 3.0]], "Wall", vec![]),
    ];
    let sensors: Vec<_> = (0..20).map(|k| json!({"pos": [0.5 + (k % 4) as f64, 0.5 + (k / 4) as f64, 0.8], "dir": [0, 0, 1]})).collect();
    json!({
        "type": "Model", "identifier": "box", "units": "Meters", "version": "1.0.0",
        "rooms": [{"type": "Room", "identifier": "office", "faces": faces, "properties": {"type": "RoomPropertiesAbridged", "radiance": {"type": "RoomRadiancePropertiesAbridged"}}}],
        "properties": {"type": "ModelProperties", "radiance": {
            "type": "ModelRadianceProperties",
            "modifiers": [{"type": "BSDF", "identifier": "lamb", "up_orientation": [0.01, 0.01, 1.0], "thickness": 0.0, "function_file": ".", "bsdf_data": xml}],
            "sensor_grids": [{"type": "SensorGrid", "identifier": "floorgrid", "sensors": sensors}],
            "views": [{"type": "View", "identifier": "inside", "position": [2, 4.5, 1.5], "direction": [0, -1, 0], "up_vector": [0, 0, 1], "h_size": 60, "v_size": 60, "view_type": "v", "shift": null, "lift": null, "fore_clip": null, "aft_clip": null}]
        }}
    })
}

#[test]
fn a_folder_written_by_honeybee_radiance_is_a_model() {
    let Some(hb) = honeybee() else { return };
    let engine = Engine::ensure().unwrap();
    let t = tempfile::tempdir().unwrap();
    let xml = t.path().join("lamb.xml");
    lambertian_xml(engine, &xml);
    let hbjson = t.path().join("box.hbjson");
    std::fs::write(&hbjson, model_json(&std::fs::read_to_string(&xml).unwrap()).to_string()).unwrap();
    let out = t.path().join("folder");
    let o = Command::new(&hb).args(["translate", "model-to-rad-folder"]).arg(&hbjson).arg("--folder").arg(&out)
        // it also writes output_model.hbjson in its working directory: keep that in the temp dir
        .current_dir(t.path()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = out.join("model");
    assert!(d.join("folder.cfg").is_file(), "honeybee wrote no folder.cfg under {}", out.display());
    let mut m = Model::load(&d).unwrap();
    assert_eq!(m.windows.iter().map(|w| (w.name.as_str(), w.is_cfs())).collect::<Vec<_>>(), [("plainwin", false), ("cfsgroup", true)]);
    let cfs = m.window("cfsgroup").unwrap();
    assert_eq!(cfs.bsdf.as_ref().unwrap().file_name().unwrap(), "lamb.xml");
    assert_eq!(cfs.up_vector, [0.01, 0.01, 1.0]);
    assert!((cfs.area() - 2.0).abs() < 1e-9 && (m.window("plainwin").unwrap().area() - 2.0).abs() < 1e-9);
    assert_eq!((m.grids[0].name.as_str(), m.grids[0].sensors.len()), ("floorgrid", 20));
    assert_eq!(m.views[0].name, "inside");
    let rep = model::check::run(&mut m, engine, t.path()).unwrap();
    assert_eq!(m.window("plainwin").unwrap().room_normal, [0.0, 1.0, 0.0]);
    assert_eq!(m.window("cfsgroup").unwrap().room_normal, [-1.0, 0.0, 0.0]);
    // Honeybee's surfaces face out of the room: the inside-a-solid check says it cannot be made.
    assert_eq!(rep.warnings.len(), 1, "{:?}", rep.warnings);
    assert!(rep.warnings[0].contains("surfaces face out of it"), "{:?}", rep.warnings);
    assert_eq!(rep.grids[0].in_solid, 0);
    // `cfsrad model check` on it: the CFS figures are the lambertian's τ = 0.5 (bsdf2klems
    // integrates the function by sampling: 1e-3).
    let o = Command::new(env!("CARGO_BIN_EXE_cfsrad")).args(["model", "check", "--json"]).arg(&d).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["windows"][1]["cfs"];
    for k in ["min_transmittance", "max_transmittance"] {
        assert!((c[k].as_f64().unwrap() - 0.5).abs() < 1e-3, "{k}: {c}");
    }
    assert_eq!(c["blocks"].as_array().unwrap().len(), 4, "{c}");
}
