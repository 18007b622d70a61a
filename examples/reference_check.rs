//! Mesh convergence of the radiosity reference in the bench's simple scene: the demo office
//! (ρ 0.8 / 0.6 / 0.3), only the upper window, a Lambertian CFS (τ = 0.5, Klems matrix),
//! CIE overcast sky of 20 March 12:00 in Lausanne. Prints the work-plane sensors' exact
//! irradiance for cells of 0.2, 0.1 (and 0.05 m with `fine`) and how much halving moves them.
//!
//!     cargo run --release --example reference_check [fine]
use cfsrad::basis::{self, KLEMS_FULL};
use cfsrad::bsdf::Matrix;
use cfsrad::engine::Engine;
use cfsrad::radiance::gensky::{Gensky, Site, SkyType};
use cfsrad::reference::radiosity::{self, BoxRoom};
use cfsrad::reference::{Daylight, Emitter, SunSpread, Window};
use cfsrad::scene::{Grid, Room};

fn main() -> anyhow::Result<()> {
    let engine = Engine::ensure()?;
    let sky = Gensky::new(3, 20, 12.0, Site::LAUSANNE, SkyType::Overcast).run(engine)?;
    let light = Daylight::parse(&sky.text, "gensky")?;
    let k = basis::standard(KLEMS_FULL);
    let mut m = Matrix::zeros(k.clone(), k);
    m.data.iter_mut().for_each(|v| *v = 0.5 / std::f64::consts::PI);
    let w = Window::new(&[[0.1, 0.0, 2.7], [3.35, 0.0, 2.7], [3.35, 0.0, 2.1], [0.1, 0.0, 2.1]], [0.0, 0.0, 1.0])?;
    let em = Emitter::matrix_window(w, &m, &light, SunSpread::Column);
    let r = Room::leso();
    let room = BoxRoom { size: [r.width, r.depth, r.height], ceiling: r.ceiling, walls: r.walls, floor: r.floor, openings: vec![[0.1, 3.35, 2.1, 2.7]], opening_reflectance: vec![] };
    let pts = Grid::work_plane(&r, 0.8, 0.5, 0.25).points();
    let mut hs = vec![0.2, 0.1];
    if std::env::args().any(|a| a == "fine") {
        hs.push(0.05);
    }
    let mut prev: Option<Vec<f64>> = None;
    for h in hs {
        let t = std::time::Instant::now();
        let sol = radiosity::solve(&room, std::slice::from_ref(&em), h, 1e-3)?;
        let e: Vec<f64> = pts.iter().map(|p| 179.0 * sol.irradiance(*p, [0.0, 0.0, 1.0])).collect();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let b = sol.balance();
        print!("cells {h} m {:?}: work plane mean {mean:.3} lx, balance error {:.1e}, {} iterations, {:.1?}", sol.n, b.error, sol.iterations, t.elapsed());
        if let Some(p) = &prev {
            let worst = e.iter().zip(p).map(|(a, b)| ((a - b) / a).abs()).fold(0.0, f64::max);
            let dm = (mean - p.iter().sum::<f64>() / p.len() as f64) / mean;
            print!("; halving moved the mean {:+.3} %, the worst sensor {:.3} %", 100.0 * dm, 100.0 * worst);
        }
        println!();
        prev = Some(e);
    }
    Ok(())
}
