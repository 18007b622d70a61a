//! The bench office's radiosity reference (synthetic Lumitop-like CFS in EPFL 145×1297,
//! CIE clear sky with sun of 20 March 12:00, lower double glazing): its time per part and the
//! mesh-halving check at the work-plane sensors of `bench --quick` (0.75 m).
//!
//!     cargo run --release --example office_radiosity [h ...]     (default: 0.25 0.125)
//!
//! `TOL=3e-4` tightens the cells' direct light (default 1e-3, as the bench).
use cfsrad::bench::{self, methods};
use cfsrad::engine::Engine;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let engine = Engine::ensure()?;
    let spec = bench::office();
    let hs: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let hs = if hs.is_empty() { vec![0.25, 0.125] } else { hs };
    let m = bench::stability::synth_matrix(cfsrad::iea21::synth::Kind::Lumitop, &Default::default(), None)?;
    let grid = methods::grid(&spec, 0.75);
    let t = Instant::now();
    let emitters = bench::pictures::emitters(engine, &spec, &m)?;
    println!("emitters: {:.2?}", t.elapsed());
    if std::env::var_os("PROFILE").is_some() {
        profile(&emitters);
        return Ok(());
    }
    let mut prev: Option<Vec<f64>> = None;
    for h in hs {
        let t = Instant::now();
        let tol: f64 = std::env::var("TOL").ok().and_then(|s| s.parse().ok()).unwrap_or(1e-3);
        let sol = bench::pictures::solve_room_tol(&spec, &emitters, h, tol)?;
        let ts = t.elapsed();
        let t = Instant::now();
        let e: Vec<f64> = grid.points().iter().map(|p| cfsrad::picture::EFFICACY * sol.irradiance(*p, grid.normal)).collect();
        let tp = t.elapsed();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let (lo, hi) = e.iter().fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        print!("h {h} m {:?}: solve {ts:.2?}, {} sensors {tp:.2?}; mean {mean:.3} lx (min {lo:.2}, max {hi:.2}), balance {:.1e}", sol.n, e.len(), sol.balance().error);
        if let Some(p) = &prev {
            let worst = e.iter().zip(p).map(|(a, b)| ((a - b) / a).abs()).fold(0.0, f64::max);
            let dm = (mean - p.iter().sum::<f64>() / p.len() as f64) / mean;
            print!("; halving moved the mean {:+.3} %, the worst sensor {:.3} %", 100.0 * dm, 100.0 * worst);
        }
        let mut on_cells = 0.0;
        for f in 0..6 {
            let area = if f < 2 { sol.cell[0] * sol.cell[1] } else if f < 4 { sol.cell[0] * sol.cell[2] } else { sol.cell[1] * sol.cell[2] };
            on_cells += sol.direct[f].iter().sum::<f64>() * area;
        }
        let let_in: f64 = emitters.iter().map(|e| e.exitance(0.25) * e.window.area).sum();
        println!("; direct on the cells {on_cells:.3} W against the windows' flux {let_in:.3} W ({:+.2e})", on_cells / let_in - 1.0);
        if std::env::var_os("PRINT_SENSORS").is_some() {
            println!("{e:?}");
        }
        prev = Some(e);
    }
    Ok(())
}

/// `PROFILE=1`: the cost of one direct-light evaluation per window at a few cell centres.
#[allow(dead_code)]
fn profile(emitters: &[cfsrad::reference::Emitter]) {
    let q = cfsrad::reference::Quadrature { tol: 1e-3, n0: 32, n_max: 1024 };
    let pts: [([f64; 3], [f64; 3]); 6] = [
        ([1.7, 0.125, 0.0], [0.0, 0.0, 1.0]),
        ([1.7, 0.625, 0.0], [0.0, 0.0, 1.0]),
        ([1.7, 3.0, 0.0], [0.0, 0.0, 1.0]),
        ([1.7, 0.125, 2.9], [0.0, 0.0, -1.0]),
        ([0.0, 0.125, 1.0], [1.0, 0.0, 0.0]),
        ([1.7, 6.0, 1.5], [0.0, -1.0, 0.0]),
    ];
    for (k, em) in emitters.iter().enumerate() {
        for (p, n) in pts {
            let t = Instant::now();
            let c = em.diffuse_irradiance(p, n, q);
            println!("window {k} at {p:?}: {:.4} W/m² (grid n {}), {:.2?}", c.value, c.n, t.elapsed());
        }
    }
}
