//! The BSDF mode against exact answers: a Lambertian window under a uniform sky, and a
//! clear window with a sun (Klems Full and EPFL bases).
#![allow(dead_code)]

#[path = "common/mkillum.rs"]
mod common;

use cfsrad::basis::{self, Basis, EPFL_5DEG, EPFL_TREGENZA, KLEMS_FULL, standard};
use common::*;
use std::sync::Arc;

/// Illuminance at `p` (surface normal `n`) from a uniform rectangle of radiance `l`, by a fine
/// quadrature of the view-factor integral ∫ L cosθp cosθw / r² dA.
fn rect_illuminance(
    l: f64,
    corner: [f64; 3],
    ea: [f64; 3],
    eb: [f64; 3],
    wn: [f64; 3],
    p: [f64; 3],
    n: [f64; 3],
) -> f64 {
    let k = 600;
    let (la, lb) = (norm(ea), norm(eb));
    let da = la * lb / (k * k) as f64;
    let mut e = 0.0;
    for i in 0..k {
        for j in 0..k {
            let (u, v) = ((i as f64 + 0.5) / k as f64, (j as f64 + 0.5) / k as f64);
            let q = [
                corner[0] + u * ea[0] + v * eb[0],
                corner[1] + u * ea[1] + v * eb[1],
                corner[2] + u * ea[2] + v * eb[2],
            ];
            let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let r2 = dot(d, d);
            let r = r2.sqrt();
            let cp = dot(d, n) / r;
            let cw = -dot(d, wn) / r;
            if cp > 0.0 && cw > 0.0 {
                e += l * cp * cw / r2 * da;
            }
        }
    }
    e
}

#[test]
fn lambertian_window_under_uniform_sky_matches_view_factors() {
    let d = tempfile::tempdir().unwrap();
    let tau = 0.6;
    let b = standard(KLEMS_FULL);
    write_bsdf(
        &d.path().join("lambert.xml"),
        b.clone(),
        b.clone(),
        |_, _| tau / std::f64::consts::PI,
    );
    let sky = "void glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n";
    // Window x 1..3, z 1..2 in the plane y = 0, normal +Y (into the room).
    let win = "#@mkillum i=void c=d d=lambert.xml s=64\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
    let out = mkillum_in(d.path(), &[sky, win], win, &["-u-", "-ab", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    // A vertical window under a uniform sky of radiance 1 receives π/2; it emits τ/2.
    let l_out = tau / 2.0;
    let colour = illum_colour(&text);
    eprintln!("Lambertian window: emitted radiance {colour:.5}, exact {l_out:.5}");
    assert!(
        (colour - l_out).abs() < 0.01 * l_out,
        "emitted radiance {colour}, expected {l_out}\n{text}"
    );
    std::fs::write(d.path().join("out.rad"), &text).unwrap();
    let oct = oconv(d.path(), &["out.rad"], "o.oct");
    let pts: Vec<([f64; 3], [f64; 3])> = vec![
        ([2.0, 1.0, 1.5], [0.0, -1.0, 0.0]),
        ([0.5, 2.5, 0.8], [0.0, 0.0, 1.0]),
        ([2.0, 1.5, 0.0], [0.0, 0.0, 1.0]),
        ([3.5, 3.0, 1.2], [0.0, -1.0, 0.0]),
        ([2.0, 4.0, 2.9], [0.0, 0.0, -1.0]),
    ];
    let got = irradiance(
        d.path(),
        &oct,
        &pts,
        &["-ab", "0", "-ds", "0.02", "-dj", "0"],
    );
    for ((p, n), g) in pts.iter().zip(&got) {
        let exact = rect_illuminance(
            l_out,
            [1.0, 0.0, 1.0],
            [2.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            *p,
            *n,
        );
        assert!(
            exact > 0.005,
            "test point {p:?} sees too little of the window"
        );
        eprintln!(
            "Lambertian window: at {p:?} rtrace {g:.5}, view-factor integral {exact:.5}, ratio {:.4}",
            g / exact
        );
        assert!(
            (g - exact).abs() < 0.02 * exact,
            "at {p:?}: rtrace {g}, view-factor integral {exact}"
        );
    }
}

/// The clear window and a sun; returns (floor flux, expected flux, floor-spot centroid, sun's
/// propagation direction in the BSDF frame, column patch).
struct SunCase {
    floor_flux: f64,
    expected: f64,
    centroid: [f64; 3],
}

const WIN_CENTRE: [f64; 3] = [2.0, 0.0, 1.5];

/// A sun at (altitude, azimuth east of south) in degrees, diameter `diam`; the window faces
/// north into the room (+Y), the sun is on the -Y side.
fn sun_dir(alt: f64, az: f64) -> [f64; 3] {
    let (a, z) = (alt.to_radians(), az.to_radians());
    [a.cos() * z.sin(), -a.cos() * z.cos(), a.sin()]
}

/// A sun: altitude and azimuth east of south, and its diameter, in degrees.
#[derive(Clone, Copy)]
struct Sun {
    alt: f64,
    az: f64,
    diam: f64,
}

fn sun_case(xml: &str, cols: Arc<Basis>, rows: Arc<Basis>, tau: f64, sun: Sun, s: usize, extra: &str) -> SunCase {
    let d = tempfile::tempdir().unwrap();
    write_clear(&d.path().join(xml), cols, rows, tau);
    sun_case_in(d, xml, tau, sun, s, extra)
}

/// `sun_case` for a BSDF file already written to `d/xml`.
fn sun_case_in(d: tempfile::TempDir, xml: &str, tau: f64, sun: Sun, s: usize, extra: &str) -> SunCase {
    let Sun { alt, az, diam } = sun;
    let sd = sun_dir(alt, az);
    let lsun = 1.0e6;
    let sun = format!(
        "void light solar 0 0 3 {lsun} {lsun} {lsun}\nsolar source sun 0 0 4 {} {} {} {diam}\n{extra}",
        sd[0], sd[1], sd[2]
    );
    let win = format!(
        "#@mkillum i=void c=d d={xml} s={s} l-\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n"
    );
    let out = mkillum_in(d.path(), &[&sun, &win], &win, &["-u-", "-ab", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(d.path().join("out.rad"), &out.stdout).unwrap();
    let oct = oconv(d.path(), &["out.rad"], "o.oct");
    // Floor grid (z = 0) in front of the window, 5 cm cells.
    let (h, x0, x1, y1) = (0.05, -6.0, 7.0, 7.0);
    let mut pts = Vec::new();
    let (nx, ny) = (((x1 - x0) / h) as usize, (y1 / h) as usize);
    for i in 0..nx {
        for j in 0..ny {
            pts.push((
                [x0 + (i as f64 + 0.5) * h, (j as f64 + 0.5) * h, 0.0],
                [0.0, 0.0, 1.0],
            ));
        }
    }
    let e = irradiance(
        d.path(),
        &oct,
        &pts,
        &["-ab", "0", "-ds", "0.05", "-dj", "0"],
    );
    let mut flux = 0.0;
    let mut c = [0.0; 3];
    for ((p, _), v) in pts.iter().zip(&e) {
        flux += v * h * h;
        for k in 0..3 {
            c[k] += v * h * h * p[k];
        }
    }
    let omega = 2.0 * std::f64::consts::PI * (1.0 - (0.5 * diam).to_radians().cos());
    let cos_in = -sd[1];
    let area = 2.0;
    SunCase {
        floor_flux: flux,
        expected: tau * lsun * omega * cos_in * area,
        centroid: c.map(|v| v / flux),
    }
}

/// The floor-spot centroid must lie in the sun's incident patch or next to it.
fn check_spot(case: &SunCase, cols: &Basis, rows: &Basis, alt: f64, az: f64) {
    let sd = sun_dir(alt, az);
    let frame = cfsrad::mkillum::geometry::Frame::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let prop = frame.to_local([-sd[0], -sd[1], -sd[2]]);
    let col = cols.patch_of(prop).unwrap();
    let to_spot = frame.to_local([
        case.centroid[0] - WIN_CENTRE[0],
        case.centroid[1] - WIN_CENTRE[1],
        case.centroid[2] - WIN_CENTRE[2],
    ]);
    // The sun's patch, as rows: the spot's direction must fall among them or their neighbours.
    let cb = cols.bounds(col);
    let (t, p) = basis::vec_to_angles(to_spot).unwrap();
    let near = |a: f64, lo: f64, hi: f64, slack: f64| a >= lo - slack && a <= hi + slack;
    let dphi = ((p - 0.5 * (cb.phi0 + cb.phi1) + 540.0).rem_euclid(360.0) - 180.0).abs();
    let slack_t = (cb.theta1 - cb.theta0).max(5.0);
    assert!(
        near(t, cb.theta0, cb.theta1, slack_t)
            && (cb.theta0 == 0.0 || dphi <= (cb.phi1 - cb.phi0) * 1.5),
        "spot direction (θ {t:.1}, φ {p:.1}) is not at the sun's patch {col} {cb:?} (rows {})",
        rows.name()
    );
    // A sun from the east (az > 0) lights the west part of the floor, left of the window.
    if az > 5.0 {
        assert!(
            case.centroid[0] < WIN_CENTRE[0] - 0.3,
            "sun from the east, spot at x = {}",
            case.centroid[0]
        );
    }
    assert!(case.centroid[1] > 0.0);
}

#[test]
fn clear_klems_window_puts_the_sun_on_the_floor() {
    let k = standard(KLEMS_FULL);
    for (alt, az) in [(35.0, 40.0), (50.0, -20.0)] {
        let c = sun_case(
            "clear.xml",
            k.clone(),
            k.clone(),
            0.8,
            Sun { alt, az, diam: 0.533 },
            16,
            "",
        );
        let r = c.floor_flux / c.expected;
        eprintln!(
            "Klems clear, sun ({alt}, {az}): floor flux / (τ × flux through opening) = {r:.4}, spot centroid {:?}",
            c.centroid
        );
        assert!(
            (r - 1.0).abs() < 0.05,
            "Klems, sun ({alt}, {az}): floor flux {} vs τ × flux through the opening {}",
            c.floor_flux,
            c.expected
        );
        check_spot(&c, &k, &k, alt, az);
    }
}

/// Our EPFL clear pane rebinned to Klems Full (the route for Klems-only tools) behaves like a
/// Klems file written directly.
#[test]
fn clear_epfl_rebinned_to_klems_puts_the_sun_on_the_floor() {
    let (t, f, k) = (standard(EPFL_TREGENZA), standard(EPFL_5DEG), standard(KLEMS_FULL));
    let d = tempfile::tempdir().unwrap();
    let epfl = d.path().join("epfl.xml");
    write_clear(&epfl, t, f, 0.8);
    let mut file = cfsrad::bsdf::read_file(&epfl).unwrap();
    for c in &mut file.components {
        c.matrix = cfsrad::bsdf::rebin::rebin(&c.matrix, k.clone(), k.clone());
    }
    cfsrad::bsdf::write_file(&d.path().join("rebinned.xml"), &file, &Default::default()).unwrap();
    for (alt, az) in [(35.0, 40.0), (50.0, -20.0)] {
        let dd = tempfile::tempdir().unwrap();
        std::fs::copy(d.path().join("rebinned.xml"), dd.path().join("rebinned.xml")).unwrap();
        let c = sun_case_in(dd, "rebinned.xml", 0.8, Sun { alt, az, diam: 0.533 }, 16, "");
        let r = c.floor_flux / c.expected;
        eprintln!("EPFL clear rebinned to Klems, sun ({alt}, {az}): floor flux ratio {r:.4}, spot centroid {:?}", c.centroid);
        assert!((r - 1.0).abs() < 0.05, "rebinned Klems, sun ({alt}, {az}): floor flux {} vs {}", c.floor_flux, c.expected);
        check_spot(&c, &k, &k, alt, az);
    }
}

#[test]
fn clear_epfl_window_puts_the_sun_on_the_floor() {
    let (t, f) = (standard(EPFL_TREGENZA), standard(EPFL_5DEG));
    let (alt, az) = (35.0, 40.0);
    let c = sun_case(
        "clear_epfl.xml",
        t.clone(),
        f.clone(),
        0.7,
        Sun { alt, az, diam: 0.533 },
        8,
        "",
    );
    let r = c.floor_flux / c.expected;
    eprintln!(
        "EPFL clear, sun ({alt}, {az}): floor flux ratio {r:.4}, spot centroid {:?}",
        c.centroid
    );
    assert!(
        (r - 1.0).abs() < 0.05,
        "EPFL: floor flux {} vs {}",
        c.floor_flux,
        c.expected
    );
    check_spot(&c, &t, &f, alt, az);
}

#[test]
fn a_large_sun_is_not_counted_twice() {
    // A 4° sun covers a good part of its Klems patch: 256 random rays per patch hit it often.
    // Were they to count it as well as the explicit sampling, the flux would nearly double.
    let k = standard(KLEMS_FULL);
    let c = sun_case(
        "clear.xml",
        k.clone(),
        k.clone(),
        0.8,
        Sun { alt: 35.0, az: 40.0, diam: 4.0 },
        256,
        "",
    );
    let r = c.floor_flux / c.expected;
    eprintln!("4° sun, 256 rays per patch: floor flux ratio {r:.4}");
    assert!(
        (r - 1.0).abs() < 0.05,
        "floor flux {} vs {}",
        c.floor_flux,
        c.expected
    );
}


/// Floor flux and centroid on a grid of `h` over x -4..5, y 0..6.
fn floor_flux(
    dir: &std::path::Path,
    oct: &std::path::Path,
    opts: &[&str],
    h: f64,
) -> (f64, [f64; 2]) {
    let mut pts = Vec::new();
    for i in 0..(9.0 / h) as usize {
        for j in 0..(6.0 / h) as usize {
            pts.push((
                [-4.0 + (i as f64 + 0.5) * h, (j as f64 + 0.5) * h, 0.0],
                [0.0, 0.0, 1.0],
            ));
        }
    }
    let e = irradiance(dir, oct, &pts, opts);
    let (mut f, mut c) = (0.0, [0.0; 2]);
    for ((p, _), v) in pts.iter().zip(&e) {
        f += v * h * h;
        c[0] += v * h * h * p[0];
        c[1] += v * h * h * p[1];
    }
    (f, [c[0] / f, c[1] / f])
}

#[test]
fn the_bsdf_material_agrees() {
    // Second opinion: the same clear Klems window as Radiance's BSDF material, lit through the
    // indirect calculation (rtrace -ab 1, many divisions, no cache), in a closed black room.
    let d = tempfile::tempdir().unwrap();
    let k = standard(KLEMS_FULL);
    write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
    let sd = sun_dir(35.0, 40.0);
    let sun = format!(
        "void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 {} {} {} 0.533\n",
        sd[0], sd[1], sd[2]
    );
    // l+ (as the paper): a light is opaque to the sun's shadow rays, whereas an illum with a
    // void alternate would also let the sun straight through the opening.
    let win = "#@mkillum i=void c=d d=clear.xml s=16 l+\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n";
    let out = mkillum_in(d.path(), &[&sun, BOX, win], win, &["-u-", "-ab", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(d.path().join("illum.rad"), &out.stdout).unwrap();
    std::fs::write(d.path().join("sun.rad"), &sun).unwrap();
    std::fs::write(d.path().join("box.rad"), BOX).unwrap();
    std::fs::write(d.path().join("bsdfwin.rad"), "void BSDF win_bsdf 6 0 clear.xml 0 0 1 . 0 0\nwin_bsdf polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n").unwrap();
    let lit = oconv(d.path(), &["sun.rad", "box.rad", "illum.rad"], "lit.oct");
    let mat = oconv(d.path(), &["sun.rad", "box.rad", "bsdfwin.rad"], "mat.oct");
    let (fm, cm) = floor_flux(
        d.path(),
        &lit,
        &["-ab", "0", "-ds", "0.05", "-dj", "0"],
        0.2,
    );
    let (fb, cb) = floor_flux(
        d.path(),
        &mat,
        &[
            "-ab", "1", "-ad", "1024", "-as", "0", "-aa", "0", "-lw", "1e-6", "-u-",
        ],
        0.2,
    );
    let omega = 2.0 * std::f64::consts::PI * (1.0 - (0.2665f64).to_radians().cos());
    let expected = 0.8 * 1e6 * omega * (-sd[1]) * 2.0;
    eprintln!(
        "floor flux: mkillum {fm:.3}, BSDF material {fb:.3}, τ × flux through the opening {expected:.3}; centroids {cm:?} {cb:?}"
    );
    assert!((fm / expected - 1.0).abs() < 0.05 && (fb / expected - 1.0).abs() < 0.05);
    assert!((fm / fb - 1.0).abs() < 0.05);
    assert!(
        (cm[0] - cb[0]).abs() < 0.25 && (cm[1] - cb[1]).abs() < 0.25,
        "spots at {cm:?} and {cb:?}"
    );
}
