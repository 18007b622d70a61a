//! The scene API against geometry and photometry that can be worked out by hand.

use cfsrad::engine::Engine;
use cfsrad::radiance::RenderOptions;
use cfsrad::radiance::gensky::{Gensky, Site, SkyType};
use cfsrad::scene::{Grid, Pane, Room, Scene, Window};

fn sky() -> Gensky {
    Gensky::new(12, 21, 12.0, Site::LAUSANNE, SkyType::ClearWithSun)
}

/// The sun's radiance from gensky's `solar` light (first of its three values).
fn sun_radiance(text: &str) -> f64 {
    let t: Vec<&str> = text.split_whitespace().collect();
    let i = (1..t.len())
        .find(|&i| t[i] == "solar" && t[i - 1] == "light")
        .unwrap();
    t[i + 4].parse().unwrap()
}

/// Does the ray from `p` toward the sun pass through the window opening (plane y = 0), and
/// how far (metres, in the window plane) from its edges?
fn through(p: [f64; 3], s: [f64; 3], w: &Window) -> Option<f64> {
    let t = -p[1] / s[1];
    let (x, z) = (p[0] + t * s[0], p[2] + t * s[2]);
    let d = (x - w.x0).min(w.x1 - x).min(z - w.z0).min(w.z1 - z);
    (d > 0.0).then_some(d)
}

#[test]
fn sun_patch_is_where_geometry_puts_it_and_glass_transmits_its_share() {
    let e = Engine::ensure().unwrap();
    let room = Room::leso();
    let win = |pane| Window::new("lower", 0.1, 3.35, 0.8, 2.05, pane);
    let grid = Grid::floor(&room, 0.25, 0.125);
    let ab0 = RenderOptions {
        ab: Some(0),
        dj: Some(0.0),
        ..Default::default()
    };
    let d = tempfile::tempdir().unwrap();
    let open = Scene::new()
        .room(room.clone())
        .window(win(Pane::Open))
        .sky(sky())
        .build(e, &d.path().join("open"), &Default::default())
        .unwrap();
    let glazed = Scene::new()
        .room(room.clone())
        .window(win(Pane::Glass {
            transmittance: 0.78,
        }))
        .sky(sky())
        .build(e, &d.path().join("glass"), &Default::default())
        .unwrap();
    let sk = open.sky.as_ref().unwrap();
    let s = sk.sun_direction.unwrap();
    // 0.5° sun disc: solid angle 2π(1 − cos 0.25°)
    let omega = 2.0 * std::f64::consts::PI * (1.0 - 0.25f64.to_radians().cos());
    let e_sun = 179.0 * sun_radiance(&sk.text) * omega * s[2]; // on a horizontal plane, lux
    assert!(
        e_sun > 15_000.0 && e_sun < 22_000.0,
        "winter noon direct horizontal {e_sun}"
    );
    let eo = open.illuminance(e, &grid, &ab0).unwrap();
    let eg = glazed.illuminance(e, &grid, &ab0).unwrap();
    let w = win(Pane::Open);
    let (mut lit, mut dark) = (0, 0);
    for (k, p) in eo.points.iter().enumerate() {
        match through(*p, s, &w) {
            Some(m) if m > 0.05 => {
                lit += 1;
                assert!(
                    (eo.values[k] / e_sun - 1.0).abs() < 0.01,
                    "at {p:?}: {} vs {e_sun}",
                    eo.values[k]
                );
                let ratio = eg.values[k] / eo.values[k];
                // at about 21° incidence the Fresnel loss hardly differs from normal incidence
                assert!((ratio - 0.78).abs() < 0.02, "glass/open {ratio} at {p:?}");
            }
            None => {
                // well outside the patch (no partial sun disc): nothing with -ab 0
                let t = -p[1] / s[1];
                let (x, z) = (p[0] + t * s[0], p[2] + t * s[2]);
                let out = (w.x0 - x).max(x - w.x1).max(w.z0 - z).max(z - w.z1);
                if out > 0.05 {
                    dark += 1;
                    assert!(
                        eo.values[k] < 1e-6,
                        "at {p:?}: {} lux outside the sun patch",
                        eo.values[k]
                    );
                }
            }
            _ => {}
        }
    }
    assert!(lit > 50 && dark > 50, "lit {lit} dark {dark}");
    // The sun stands east of south (azimuth {:?}): the patch lies west of the window's centre.
    let c = eo.centroid();
    assert!(
        c[0] < (w.x0 + w.x1) / 2.0,
        "patch centroid {c:?}, sun azimuth {:?}",
        sk.sun_azimuth
    );
}

#[test]
fn closed_room_is_light_tight_and_facade_is_cut_around_windows() {
    let e = Engine::ensure().unwrap();
    let room = Room::leso();
    let d = tempfile::tempdir().unwrap();
    let opts = RenderOptions {
        ab: Some(2),
        ad: Some(256),
        aa: Some(0.0),
        ..Default::default()
    };
    let closed = Scene::new()
        .room(room.clone())
        .sky(sky())
        .build(e, d.path(), &Default::default())
        .unwrap();
    let g = Grid::work_plane(&room, 0.8, 1.0, 0.5);
    let v = closed.illuminance(e, &g, &opts).unwrap();
    assert!(
        v.max() == 0.0,
        "light leaks into a closed room: {:?}",
        v.values
    );
    // The LESO façade with two windows: the façade pieces do not cover the openings.
    let sc = Scene::new()
        .room(room.clone())
        .window(cfsrad::demo::lower_window())
        .window(cfsrad::demo::upper_window(Pane::Glass { transmittance: cfsrad::demo::GLASS_T }));
    let text = sc.room_text();
    // 3 columns (x cuts 0, 0.1, 3.35, 3.45) x 5 rows (z cuts 0, 0.8, 2.05, 2.1, 2.7, 2.9), less 2 openings
    assert_eq!(text.matches("polygon facade.").count(), 3 * 5 - 2);
    let built = sc
        .sky(sky())
        .build(e, &d.path().join("open"), &Default::default())
        .unwrap();
    let v = built.illuminance(e, &g, &opts).unwrap();
    assert!(
        v.mean() > 100.0,
        "daylight through the windows: {}",
        v.mean()
    );
}

#[test]
fn bad_scenes_are_errors() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let room = Room::leso();
    let glass = Pane::Glass {
        transmittance: 0.78,
    };
    let cases = [
        (
            Scene::new().room(Room {
                floor: 1.3,
                ..room.clone()
            }),
            "floor reflectance",
        ),
        (
            Scene::new()
                .room(room.clone())
                .window(Window::new("a", 0.1, 3.0, 0.8, 2.0, glass.clone()))
                .window(Window::new("b", 1.0, 2.0, 1.5, 2.5, glass.clone())),
            "overlap",
        ),
        (
            Scene::new().room(room.clone()).window(Window::new(
                "a",
                0.1,
                4.0,
                0.8,
                2.0,
                glass.clone(),
            )),
            "outside the façade",
        ),
        (
            Scene::new().room(room.clone()).window(Window::new(
                "a b",
                0.1,
                3.0,
                0.8,
                2.0,
                glass.clone(),
            )),
            "window name",
        ),
        (
            Scene::new().room(room.clone()).window(Window::new(
                "a",
                0.1,
                3.0,
                0.8,
                2.0,
                Pane::Glass { transmittance: 1.2 },
            )),
            "transmittance",
        ),
    ];
    for (sc, want) in cases {
        let err = sc
            .build(e, d.path(), &Default::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains(want), "{err:?} lacks {want:?}");
    }
    // Raw text that Radiance rejects: the error carries oconv's message.
    let err = Scene::new()
        .add_text("bad", "void sphere s 0 0 2 1 1\n")
        .build(e, d.path(), &Default::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("oconv") && err.contains("bad"), "{err}");
}

/// Flux through a window from the sun alone = direct normal illuminance × cos(incidence) ×
/// window area (× the glass transmittance), counted on the room's surfaces.
#[test]
fn sun_flux_through_a_window_is_conserved() {
    let e = Engine::ensure().unwrap();
    let room = Room::leso();
    let d = tempfile::tempdir().unwrap();
    let up = |pane| Window::new("upper", 0.1, 3.35, 2.1, 2.7, pane);
    let grids = Grid::room_surfaces(&room, 0.02);
    let ab0 = RenderOptions {
        ab: Some(0),
        dj: Some(0.0),
        ..Default::default()
    };
    let mut flux = Vec::new();
    for (k, pane) in [
        Pane::Open,
        Pane::Glass {
            transmittance: 0.78,
        },
    ]
    .into_iter()
    .enumerate()
    {
        let b = Scene::new()
            .room(room.clone())
            .window(up(pane))
            .sky(sky())
            .sun_only(true)
            .build(e, &d.path().join(k.to_string()), &Default::default())
            .unwrap();
        let sk = b.sky.clone().unwrap();
        let s = sk.sun_direction.unwrap();
        let omega = 2.0 * std::f64::consts::PI * (1.0 - 0.25f64.to_radians().cos());
        let expect = 179.0 * sun_radiance(&sk.text) * omega * (-s[1]) * 3.25 * 0.6;
        flux.push((b.flux(e, &grids, &ab0).unwrap(), expect));
    }
    let (open, expect) = flux[0];
    assert!(
        (open / expect - 1.0).abs() < 0.02,
        "open window: {open} lm, expected {expect}"
    );
    let ratio = flux[1].0 / open;
    assert!((ratio - 0.78).abs() < 0.02, "glass / open = {ratio}");
}

/// Raw text with a generator command (`!genbox`) really puts the box in the scene: a ray
/// aimed down at it stops on its top.
#[test]
fn raw_text_generators_run() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let b = Scene::new()
        .add_text(
            "desk",
            "void plastic m\n0\n0\n5 .5 .5 .5 0 0\n!genbox m desk 1 1 0.5 | xform -t 2 2 0\n",
        )
        .build(e, d.path(), &Default::default())
        .unwrap();
    let hit = cfsrad::radiance::rtrace::Rtrace::new(&b.octree)
        .output("l")
        .run(
            e,
            &[
                cfsrad::radiance::rtrace::Ray::new([2.5, 2.5, 3.0], [0.0, 0.0, -1.0]),
                cfsrad::radiance::rtrace::Ray::new([0.5, 0.5, 3.0], [0.0, 0.0, -1.0]),
            ],
        )
        .unwrap();
    assert!(
        (hit[0][0] - 2.5).abs() < 1e-4,
        "distance to the box top {:?}",
        hit[0]
    );
    // rtrace reports a miss as a distance of 1e10
    assert!(hit[1][0] > 1e9, "a ray beside the box hit {:?}", hit[1]);
    // A generator that does not exist is an error, not a silently missing object.
    let err = Scene::new()
        .add_text("x", "!no_such_generator_cfsrad 1 2\n")
        .build(e, &d.path().join("x"), &Default::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no_such_generator_cfsrad"), "{err}");
}

/// A CFS window runs the mkillum program with the `#@mkillum` line of the paper's Table 2,
/// and its failure (or a missing BSDF file) is an error that says which window and why.
#[test]
fn cfs_windows_go_through_mkillum_and_report_its_failure() {
    use cfsrad::scene::{BuildOptions, MkillumSettings};
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let xml = d.path().join("sample.xml");
    std::fs::write(&xml, "<WindowElement/>").unwrap();
    // A stand-in mkillum that records its input and fails like an unfinished one.
    let fake = d.path().join("fake_mkillum.sh");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/sh\ncat > {}\necho 'mkillum: not implemented yet' >&2\nexit 1\n",
            d.path().join("seen.rad").display()
        ),
    )
    .unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let scene = |xml: &std::path::Path| {
        Scene::new()
            .room(Room::leso())
            .window(cfsrad::demo::upper_window(Pane::Cfs { xml: xml.to_path_buf(), settings: MkillumSettings::default() }))
            .sky(sky())
    };
    let opts = BuildOptions {
        mkillum: Some(fake.clone()),
        ..Default::default()
    };
    let err = scene(&xml)
        .build(e, &d.path().join("s"), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("window upper") && err.contains("not implemented yet"),
        "{err}"
    );
    let seen = std::fs::read_to_string(d.path().join("seen.rad")).unwrap();
    // The scene gives each window's data files its name first (f=: docs/mkillum-output.md,
    // several windows), then the window's own line.
    let mut lines = seen.lines();
    assert_eq!(lines.next().unwrap(), "#@mkillum f=upper_illum");
    assert_eq!(
        lines.next().unwrap(),
        format!(
            "#@mkillum i=void c=d d={} s=40000 l+ u=+Z",
            xml.canonicalize().unwrap().display()
        )
    );
    assert!(
        seen.contains("void polygon upper")
            && seen.contains("0.1 0 2.7\n  3.35 0 2.7\n  3.35 0 2.1\n  0.1 0 2.1"),
        "{seen}"
    );
    let err = scene(&d.path().join("missing.xml"))
        .build(e, &d.path().join("m"), &opts)
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.xml"), "{err}");
}
