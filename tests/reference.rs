//! The exact reference against closed forms and against upstream's own skies and glass.

use cfsrad::basis::{self, KLEMS_FULL};
use cfsrad::bsdf::Matrix;
use cfsrad::engine::Engine;
use cfsrad::radiance::RenderOptions;
use cfsrad::radiance::oconv::Oconv;
use cfsrad::radiance::rtrace::{Ray, Rtrace};
use cfsrad::reference::direct::glass_transmittance;
use cfsrad::reference::{Daylight, Distribution, Emitter, Quadrature, SunSpread, V3, Window};
use std::f64::consts::PI;

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn unit(a: V3) -> V3 {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Lambert's closed form: irradiance at `p` (normal `n`) from a polygon of radiance `l`
/// lying wholly in front of the sensor: (l/2) Σ_k β_k n·unit(R_k × R_k+1).
fn lambert_polygon(poly: &[V3], l: f64, p: V3, n: V3) -> f64 {
    let mut s = 0.0;
    for k in 0..poly.len() {
        let (a, b) = (sub(poly[k], p), sub(poly[(k + 1) % poly.len()], p));
        let beta = dot(unit(a), unit(b)).clamp(-1.0, 1.0).acos();
        s += beta * dot(n, unit(cross(a, b)));
    }
    0.5 * l * s.abs()
}

/// The paper's upper window (Table 2): normal +Y into the room.
fn paper_window() -> Vec<V3> {
    vec![[0.1, 0.0, 2.7], [3.35, 0.0, 2.7], [3.35, 0.0, 2.1], [0.1, 0.0, 2.1]]
}

/// Sensors in front of the window: facing it at 0.5–3 m, on the work plane, on the ceiling
/// near the window, tilted; (point, normal).
fn sensors() -> Vec<(V3, V3)> {
    vec![
        ([1.7, 0.5, 2.4], [0.0, -1.0, 0.0]),
        ([1.7, 2.0, 2.4], [0.0, -1.0, 0.0]),
        ([0.6, 3.0, 1.5], [0.0, -1.0, 0.0]),
        ([1.0, 2.0, 0.8], [0.0, 0.0, 1.0]),
        ([2.9, 4.5, 0.8], [0.0, 0.0, 1.0]),
        ([1.2, 0.1, 2.9], [0.0, 0.0, -1.0]),
        ([2.0, 1.0, 1.0], unit([0.3, -1.0, 0.6])),
    ]
}

fn uniform_patches() -> Distribution {
    let basis = basis::standard(KLEMS_FULL);
    Distribution::Patches { radiance: vec![1.0; basis.len()], basis }
}

#[test]
fn lambertian_window_matches_the_closed_form_view_factor() {
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    // The grid quadrature, on a constant patch-wise output (Lambertian outputs use the
    // closed form itself).
    let em = Emitter::new(w.clone(), uniform_patches());
    for (p, n) in sensors() {
        let c = em.irradiance_converged(p, n, Quadrature::default());
        // A sensor whose plane cuts the window sees only the part in front: the closed form
        // needs the whole window in front, so those are left to the other tests.
        if w.polygon.iter().any(|v| dot(sub(*v, p), n) <= 0.0) {
            continue;
        }
        let exact = lambert_polygon(&w.polygon, 1.0, p, n);
        let rel = (c.value - exact).abs() / exact;
        assert!(rel < 1e-4, "sensor {p:?} {n:?}: {} against {exact} ({rel:.2e}, grid {})", c.value, c.n);
    }
}

/// A matrix whose every entry is `f`, or a diagonal clear pane τ/Ω_proj(i), in Klems Full.
#[allow(clippy::needless_range_loop)] // o and i are a row and a column of the matrix
fn klems(diagonal: bool, tau: f64) -> Matrix {
    let k = basis::standard(KLEMS_FULL);
    let w = k.proj_solid_angles();
    let mut m = Matrix::zeros(k.clone(), k.clone());
    for o in 0..m.nout() {
        for i in 0..m.ninc() {
            if !diagonal {
                m.set(o, i, tau / PI);
            } else if o == i {
                m.set(o, i, tau / w[i]);
            }
        }
    }
    m
}

#[test]
fn a_clear_pane_and_a_diffuser_under_a_uniform_sky_give_tau_times_the_opening() {
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    let light = Daylight::uniform(2.0);
    for diagonal in [true, false] {
        let em = Emitter::matrix_window(w.clone(), &klems(diagonal, 0.6), &light, SunSpread::Column);
        for (p, n) in sensors().into_iter().take(5) {
            let exact = 0.6 * lambert_polygon(&w.polygon, 2.0, p, n);
            let got = em.irradiance(p, n);
            assert!((got - exact).abs() < 1e-4 * exact, "{diagonal} {p:?}: {got} against {exact}");
        }
    }
}

#[test]
fn a_sun_through_a_clear_pane_fills_its_own_patch_with_tau_times_its_irradiance() {
    // Window flux into the room = A Σ_o L(o) Ω_proj(o) = A τ E_sun,window.
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    let sun = cfsrad::reference::Sun { direction: unit([0.3, -0.8, 0.6]), radiance: 1e6, diameter: 0.5 };
    let light = Daylight { sky: None, sun: Some(sun) };
    for spread in [SunSpread::Column, SunSpread::Interpolated] {
        let em = Emitter::matrix_window(w.clone(), &klems(true, 0.7), &light, spread);
        let Distribution::Patches { basis, radiance } = &em.dist else { panic!() };
        let flux: f64 = radiance.iter().zip(basis.proj_solid_angles()).map(|(l, o)| l * o).sum::<f64>() * w.area;
        let exact = 0.7 * sun.normal_irradiance() * dot(unit([0.3, -0.8, 0.6]), [0.0, -1.0, 0.0]) * w.area;
        assert!((flux - exact).abs() < 1e-9 * exact, "{spread:?}: {flux} against {exact}");
    }
}

fn engine() -> &'static Engine {
    Engine::ensure().expect("the engine installs itself")
}

fn gensky(args: &[&str]) -> String {
    let e = engine();
    let o = cfsrad::radiance::Run::new(e, args[0]).args(&args[1..]).output(None).unwrap();
    String::from_utf8(o.stdout).unwrap()
}

const GLOWS: &str = "skyfunc glow sky_glow\n0\n0\n4 1 1 1 0\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\
                     skyfunc glow ground_glow\n0\n0\n4 1 1 1 0\nground_glow source ground\n0\n0\n4 0 0 -1 180\n";

/// Directions over the whole sphere, dense near the horizon and around the sun.
fn directions(sun: V3) -> Vec<V3> {
    let mut d = Vec::new();
    for el in [-60.0, -10.0, -2.0, -0.3, 0.0, 0.3, 0.6, 1.0, 3.0, 8.0, 20.0, 45.0, 70.0, 89.0f64] {
        for az in (0..12).map(|k| 30.0 * k as f64 + 7.0) {
            let (e, a) = (el.to_radians(), az.to_radians());
            d.push([e.cos() * a.sin(), e.cos() * a.cos(), e.sin()]);
        }
    }
    for t in [0.5, 2.0, 5.0, 15.0f64] {
        let side = unit(cross(sun, [0.0, 0.0, 1.0]));
        let t = t.to_radians();
        d.push(unit([sun[0] * t.cos() + side[0] * t.sin(), sun[1] * t.cos() + side[1] * t.sin(), sun[2] * t.cos() + side[2] * t.sin()]));
    }
    d
}

/// The sky text without its sun (everything from the brightfunc on).
fn sky_only(text: &str) -> &str {
    &text[text.find("void brightfunc").unwrap()..]
}

#[test]
fn gensky_and_gendaylit_skies_match_upstream_rays_into_the_sky() {
    let e = engine();
    let dir = tempfile::tempdir().unwrap();
    let site = ["-a", "46.52", "-o", "-6.57", "-m", "-15"];
    let mut cases: Vec<Vec<&str>> = Vec::new();
    for (m, d, h) in [("3", "21", "12"), ("12", "21", "9.5")] {
        for t in ["+s", "+i", "-c", "-u"] {
            cases.push([vec!["gensky", m, d, h, t], site.to_vec()].concat());
        }
        cases.push([vec!["gendaylit", m, d, h], site.to_vec(), vec!["-W", "600", "120"]].concat());
    }
    for (k, args) in cases.iter().enumerate() {
        let text = gensky(args);
        let light = Daylight::parse(&text, args[0]).unwrap();
        let sky = light.sky.clone().unwrap();
        let oct = dir.path().join(format!("sky{k}.oct"));
        // The sky alone (no sun: the sun would be seen by rays toward it).
        Oconv::new().text(format!("{}\n{GLOWS}", sky_only(&text))).build(e, &oct).unwrap();
        let sun_dir = light.sun.map(|s| s.direction).unwrap_or([0.0, -0.7, 0.7]);
        let dirs = directions(sun_dir);
        let rays: Vec<Ray> = dirs.iter().map(|d| Ray::new([0.0; 3], *d)).collect();
        let opts = RenderOptions { ab: Some(0), uncorrelated: Some(false), ..Default::default() };
        let got = Rtrace::new(&oct).options(opts).run(e, &rays).unwrap();
        for (d, g) in dirs.iter().zip(&got) {
            let want = sky.radiance(*d);
            let g = g[0] as f64;
            // rtrace prints 6 significant digits (and computes in floats).
            // Measured: within 3e-5 everywhere but the sun's neighbourhood, 2.1e-4 at 0.5° from
            // it (the steep 10 e^(-3γ) term evaluated in single precision upstream).
            let tol = if dot(*d, sun_dir) > 3f64.to_radians().cos() { 3e-4 } else { 5e-5 };
            assert!((g - want).abs() <= tol * want.abs() + 1e-9, "{args:?} toward {d:?}: upstream {g}, here {want}");
        }
        // The sun: its irradiance on a surface facing it (the sky is found only by ambient rays).
        if let Some(sun) = light.sun {
            let oct = dir.path().join(format!("sun{k}.oct"));
            Oconv::new().text(text.clone()).build(e, &oct).unwrap();
            let opts = RenderOptions { ab: Some(0), dj: Some(0.0), uncorrelated: Some(false), ..Default::default() };
            let got = Rtrace::new(&oct).options(opts).irradiance(true).run(e, &[Ray::new([0.0; 3], sun.direction)]).unwrap();
            let want = sun.normal_irradiance();
            assert!((got[0][0] as f64 - want).abs() < 1e-4 * want, "{args:?}: sun {} against {want}", got[0][0]);
        }
    }
}

#[test]
fn glass_transmittance_matches_upstream_glass() {
    let e = engine();
    let dir = tempfile::tempdir().unwrap();
    let tn = cfsrad::scene::glass_transmissivity(0.78);
    let oct = dir.path().join("glass.oct");
    // A glowing wall behind the pane: rays reflected by the pane see black.
    let scene = format!(
        "void glow white\n0\n0\n4 1 1 1 0\nwhite polygon behind\n0\n0\n12 -500 2 -500  500 2 -500  500 2 500  -500 2 500\n\
         void glass pane\n0\n0\n3 {tn} {tn} {tn}\npane polygon p\n0\n0\n12 -50 1 -50  50 1 -50  50 1 50  -50 1 50\n"
    );
    Oconv::new().text(scene).build(e, &oct).unwrap();
    let angles = [0.0, 20.0, 40.0, 55.0, 70.0, 80.0, 87.0f64];
    let rays: Vec<Ray> = angles.iter().map(|a| Ray::new([0.0; 3], [a.to_radians().sin(), a.to_radians().cos(), 0.0])).collect();
    let opts = RenderOptions { ab: Some(0), uncorrelated: Some(false), ..Default::default() };
    let got = Rtrace::new(&oct).options(opts).run(e, &rays).unwrap();
    for (a, g) in angles.iter().zip(&got) {
        let want = glass_transmittance(tn, a.to_radians().cos());
        assert!((g[0] as f64 - want).abs() < 2e-5, "{a}°: upstream {} here {want}", g[0]);
    }
    assert!((glass_transmittance(tn, 1.0) - 0.78).abs() < 1e-4);
}

#[test]
fn triangles_and_pentagons_too() {
    // Vertices counter-clockwise seen from the room (+y): normals into the room.
    let tri = vec![[1.0, 0.0, 2.5], [2.0, 0.0, 1.0], [0.0, 0.0, 1.0]];
    let pent = vec![[-0.3, 0.0, 2.0], [1.0, 0.0, 2.8], [2.5, 0.0, 2.0], [2.0, 0.0, 1.0], [0.0, 0.0, 1.0]];
    for poly in [tri, pent] {
        let em = Emitter::new(Window::new(&poly, [0.0, 0.0, 1.0]).unwrap(), uniform_patches());
        for (p, n) in [([1.0, 1.5, 1.5], [0.0, -1.0, 0.0]), ([0.5, 0.7, 0.2], unit([0.2, -1.0, 1.0]))] {
            let exact = lambert_polygon(&poly, 1.0, p, n);
            let got = em.irradiance(p, n);
            assert!((got - exact).abs() < 1e-4 * exact, "{} vertices, {p:?}: {got} against {exact}", poly.len());
        }
    }
}

/// A matrix with a strongly directional, patch-by-patch output (a peak 30° off normal).
fn peaked() -> Matrix {
    let k = basis::standard(KLEMS_FULL);
    let mut m = Matrix::zeros(k.clone(), k.clone());
    let peak = unit([0.3, 0.4, 0.85]);
    for o in 0..m.nout() {
        let c = dot(k.centre(o), peak).max(0.0);
        for i in 0..m.ninc() {
            m.set(o, i, 0.05 + 3.0 * c.powi(20));
        }
    }
    m
}

#[test]
fn the_grid_converges_on_a_patchwise_output_to_the_stated_tolerance() {
    // Patch boundaries make the integrand jump: the default grid (doubled to 1e-4) is
    // checked against a grid 4 to 16 times finer.
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    let em = Emitter::matrix_window(w, &peaked(), &Daylight::uniform(1.0), SunSpread::Column);
    let fine = Quadrature { tol: 0.0, n0: 2048, n_max: 4096 };
    for (p, n) in sensors() {
        let got = em.irradiance_converged(p, n, Quadrature::default());
        let best = em.irradiance_converged(p, n, fine);
        let rel = (got.value - best.value).abs() / best.value;
        assert!(rel < 2e-4, "{p:?}: default {} (grid {}) against fine {} ({rel:.2e})", got.value, got.n, best.value);
    }
}

#[test]
fn a_picture_of_a_window_puts_it_where_rpict_does() {
    let e = engine();
    let dir = tempfile::tempdir().unwrap();
    let poly = paper_window();
    let mut scene = String::from("void glow one\n0\n0\n4 1 1 1 0\none polygon w\n0\n0\n12");
    for v in &poly {
        scene += &format!(" {} {} {}", v[0], v[1], v[2]);
    }
    let oct = dir.path().join("w.oct");
    Oconv::new().text(scene + "\n").build(e, &oct).unwrap();
    let view = cfsrad::radiance::rpict::View { vu: [0.0, 0.0, 1.0], ..cfsrad::radiance::rpict::View::perspective([0.8, 3.0, 1.2], [0.2, -1.0, 0.3], 60.0, 60.0) };
    let hdr = dir.path().join("w.hdr");
    let opts = RenderOptions { ab: Some(0), uncorrelated: Some(false), extra: ["-pj", "0", "-ps", "1"].map(String::from).to_vec(), ..Default::default() };
    cfsrad::radiance::rpict::Rpict::new(&oct, view.clone(), 64, 64).options(opts).render(e, &hdr).unwrap();
    let pic = cfsrad::picture::Picture::read(&hdr).unwrap();
    let em = Emitter::new(Window::new(&poly, [0.0, 0.0, 1.0]).unwrap(), Distribution::Lambertian(1.0));
    let mine = em.picture(&view, pic.width, pic.height, 1).unwrap();
    let (mut inside, mut differ) = (0, 0);
    for y in 0..pic.height {
        for x in 0..pic.width {
            let (a, b) = (pic.get(x, y)[0] as f64, mine[y * pic.width + x]);
            inside += (b > 0.5) as usize;
            // The picture file stores 8-bit mantissas (RGBE): 1 reads back as 1.0039.
            differ += ((a - b).abs() > 5e-3) as usize;
        }
    }
    if differ > 4 {
        for y in (0..pic.height).step_by(8) {
            let a: String = (0..pic.width).step_by(2).map(|x| if pic.get(x, y)[0] > 0.5 { '#' } else { '.' }).collect();
            let b: String = (0..pic.width).step_by(2).map(|x| if mine[y * pic.width + x] > 0.5 { '#' } else { '.' }).collect();
            eprintln!("{a}   {b}  {:?}", pic.get(pic.width / 2, y));
        }
    }
    // The window covers hundreds of pixels; only pixels its outline crosses may differ.
    assert!(inside > 300, "{inside} pixels on the window");
    assert!(differ <= 4, "{differ} of {inside} pixels differ from rpict's");
}

use cfsrad::reference::radiosity::{self, BoxRoom};

/// The demo's office with only the upper window (the bench's simple scene).
fn office(ceiling: f64, walls: f64, floor: f64) -> BoxRoom {
    BoxRoom { size: [3.45, 6.0, 2.9], ceiling, walls, floor, openings: vec![[0.1, 3.35, 2.1, 2.7]], opening_reflectance: vec![] }
}

#[test]
fn the_room_accounts_for_every_watt() {
    // Lambertian window of radiance 1: π·A W enter; what lands on the surfaces (summed at
    // the cells' centres), is absorbed there or leaves through the opening.
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    let em = Emitter::new(w.clone(), Distribution::Lambertian(1.0));
    let sol = radiosity::solve(&office(0.8, 0.6, 0.3), &[em], 0.2, 1e-4).unwrap();
    let b = sol.balance();
    let input = PI * w.area;
    eprintln!("{b:?} input {input} iterations {}", sol.iterations);
    assert!((b.direct - input).abs() < 1e-3 * input, "direct on the surfaces {} against π·A = {input}", b.direct);
    assert!(b.error.abs() < 1e-3, "{b:?}");
}

#[test]
fn a_reflecting_opening_sends_its_share_back() {
    // The window reflects ρ = 0.45 of the room's light back (a CFS's Reflection Back): the
    // light is still all accounted for, less leaves, and the room is brighter.
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    let em = Emitter::new(w.clone(), Distribution::Lambertian(1.0));
    let open = radiosity::solve(&office(0.8, 0.6, 0.3), std::slice::from_ref(&em), 0.2, 1e-4).unwrap();
    let mut room = office(0.8, 0.6, 0.3);
    room.opening_reflectance = vec![0.45];
    let refl = radiosity::solve(&room, &[em], 0.2, 1e-4).unwrap();
    let (a, b) = (open.balance(), refl.balance());
    eprintln!("open {a:?}\nreflecting {b:?}");
    assert!(b.error.abs() < 1e-3, "{b:?}");
    assert!(b.escaped < 0.75 * a.escaped, "escaped {} against {} with a black opening", b.escaped, a.escaped);
    let p = ([1.725, 3.0, 0.8], [0.0, 0.0, 1.0]);
    assert!(refl.irradiance(p.0, p.1) > open.irradiance(p.0, p.1) * 1.01);
    let mut bad = office(0.8, 0.6, 0.3);
    bad.opening_reflectance = vec![1.0];
    assert!(radiosity::solve(&bad, &[], 0.5, 1e-3).is_err(), "a reflectance of 1 is refused");
}

#[test]
fn black_room_white_ceiling_one_bounce_is_mesh_converged() {
    // Findings §6's kind of scene (its exact window and sensors are not recorded): black
    // room, white ceiling (ρ = 0.8), Lambertian window of radiance 1/π. The ceiling cannot
    // see itself, so its light is exactly one bounce. Measured: the work-plane mean moves
    // 0.09 % from cells of 0.2 m to 0.1 m.
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    let em = Emitter::new(w.clone(), Distribution::Lambertian(1.0 / PI));
    let room = office(0.8, 0.0, 0.0);
    let g = cfsrad::scene::Grid::work_plane(&cfsrad::scene::Room::leso(), 0.8, 0.6, 0.3);
    let pts = g.points();
    let mut means = Vec::new();
    for h in [0.2, 0.1] {
        let sol = radiosity::solve(&room, std::slice::from_ref(&em), h, 1e-4).unwrap();
        // One bounce: the ceiling's radiosity is ρ times its direct light, cell by cell.
        for (b, e) in sol.radiosity[1].iter().zip(&sol.direct[1]) {
            assert!((b - 0.8 * e).abs() <= 1e-9 * e.abs().max(1e-12));
        }
        let i: f64 = pts.iter().map(|p| sol.interreflected(*p, [0.0, 0.0, 1.0])).sum::<f64>() / pts.len() as f64;
        eprintln!("h {h}: one bounce {i:.6} over {} sensors", pts.len());
        means.push(i);
    }
    let change = (means[1] - means[0]).abs() / means[1];
    assert!(change < 2e-3, "halving the cells moved the one-bounce light by {change:.2e}");
}

#[test]
fn what_a_clear_pane_lets_in_lands_on_the_room_surfaces() {
    // Σ over the room's cells of the direct light = the window's flux: τ × the flux through
    // the opening for a clear diagonal pane (sun and CIE clear sky), the glass's own for
    // Radiance glass (sky and sun beam).
    let text = gensky(&["gensky", "3", "21", "12", "+s", "-a", "46.52", "-o", "-6.57", "-m", "-15"]);
    let light = Daylight::parse(&text, "gensky").unwrap();
    let w = Window::new(&paper_window(), [0.0, 0.0, 1.0]).unwrap();
    let k = basis::standard(KLEMS_FULL);
    let opening: f64 = cfsrad::reference::incident_irradiance(&w, &k, &light, SunSpread::Column, 0.25).iter().sum::<f64>() * w.area;
    let pane = Emitter::matrix_window(w.clone(), &klems(true, 0.7), &light, SunSpread::Column);
    // Glass with the sun alone: its sky part converges to the same 1e-4 (measured, h = 0.25:
    // 107.806 W on the surfaces, 107.797 W let in) but its grid quadrature takes minutes.
    let glass = Emitter::glass_window(w.clone(), cfsrad::scene::glass_transmissivity(0.78), &light.sun_only());
    for (name, em, want) in [("clear pane", pane, 0.7 * opening), ("glass", glass.clone(), glass.exitance(0.25) * w.area)] {
        let sol = radiosity::solve(&office(0.8, 0.6, 0.3), &[em], 0.25, 1e-3).unwrap();
        let got = sol.balance().direct;
        eprintln!("{name}: on the surfaces {got:.2} W, let in {want:.2} W ({:.2e})", got / want - 1.0);
        assert!((got - want).abs() < 1e-3 * want, "{name}: on the surfaces {got} W, let in {want} W");
    }
}
