//! How fast the XML reader loads a 145 × 1297 EPFL matrix, against upstream `checkBSDF`
//! loading the same file.
//!
//! `cargo run --release --example bsdf_load_bench [-- FILE.xml]`
//!
//! Without FILE a 145 × 1297 file (EPFL/Tregenza Full × EPFL/5deg Full, seeded random
//! values) is written to a temporary directory. Prints the in-process load time, then
//! whole-process times (this program re-run to load the file only, and `checkBSDF`), the
//! best of several runs each, and their ratio.

use cfsrad::basis::{self, EPFL_5DEG, EPFL_TREGENZA};
use cfsrad::bsdf::{self, BsdfFile, Component, Direction, Material, Matrix, Wavelength, WriteOptions};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const RUNS: usize = 15;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 3 && args[1] == "--load-only" {
        let f = bsdf::read_file(Path::new(&args[2]))?;
        // Touch the data so the load cannot be optimised away.
        let s: f64 = f.components.iter().map(|c| c.matrix.data.iter().sum::<f64>()).sum();
        std::process::exit(if s.is_finite() { 0 } else { 3 });
    }
    let tmp = tempfile::tempdir()?;
    let path: PathBuf = match args.get(1) {
        Some(p) => PathBuf::from(p),
        None => {
            let p = tmp.path().join("epfl145x1297.xml");
            write_test_file(&p)?;
            p
        }
    };
    let size = std::fs::metadata(&path)?.len();
    let f = bsdf::read_file(&path)?;
    let shape: Vec<String> = f.components.iter().map(|c| format!("{} x {}", c.matrix.nout(), c.matrix.ninc())).collect();
    println!("file: {} ({:.2} MB, {})", path.display(), size as f64 / 1e6, shape.join(", "));

    let inproc = best_of(RUNS, || {
        let t = Instant::now();
        let f = bsdf::read_file(&path).expect("loads");
        std::hint::black_box(&f);
        Ok(t.elapsed())
    })?;
    println!("cfsrad read_file, in process:        {:8.2} ms", ms(inproc));

    let me = std::env::current_exe()?;
    let ours = best_of(RUNS, || run_timed(Command::new(&me).arg("--load-only").arg(&path)))?;
    let engine = cfsrad::engine::Engine::ensure()?;
    let mut check = engine.command("checkBSDF");
    check.arg(&path);
    let theirs = best_of(RUNS, || run_timed(&mut check))?;
    println!("cfsrad load, whole process:          {:8.2} ms", ms(ours));
    println!("upstream checkBSDF, whole process:   {:8.2} ms", ms(theirs));
    println!("ratio checkBSDF / cfsrad:            {:8.2}", theirs.as_secs_f64() / ours.as_secs_f64());
    Ok(())
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn best_of(n: usize, mut f: impl FnMut() -> anyhow::Result<Duration>) -> anyhow::Result<Duration> {
    let mut best = Duration::MAX;
    for _ in 0..n {
        best = best.min(f()?);
    }
    Ok(best)
}

fn run_timed(cmd: &mut Command) -> anyhow::Result<Duration> {
    let t = Instant::now();
    let st = cmd.stdout(Stdio::null()).stderr(Stdio::null()).status()?;
    let d = t.elapsed();
    anyhow::ensure!(st.success(), "{cmd:?} failed");
    Ok(d)
}

fn write_test_file(path: &Path) -> anyhow::Result<()> {
    let (tr, d5) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG));
    let mut m = Matrix::zeros(tr.clone(), d5.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for v in m.data.iter_mut() {
        *v = 0.05 * rng.r#gen::<f64>();
    }
    for i in 0..tr.len() {
        if let Some(o) = d5.patch_of(tr.centre(i)) {
            m.set(o, i, 0.5 / d5.proj_solid_angle(o));
        }
    }
    let file = BsdfFile {
        material: Material { name: "bench".into(), ..Default::default() },
        components: vec![Component { direction: Direction::TransmissionFront, wavelength: Wavelength::Visible, matrix: m }],
    };
    bsdf::write_file(path, &file, &WriteOptions::default())?;
    Ok(())
}
