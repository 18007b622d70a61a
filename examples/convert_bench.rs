//! Conversion speed against the I/O floor: `cargo run --release --example convert_bench`.
//!
//! For the 145-file and the 42-file synthetic sets (clear lobe, EPFL output 145 × 1297):
//! - the I/O floor: reading every input file and writing the output's bytes;
//! - the whole conversion in this process (read, check, expand, integrate, write XML);
//! - the whole `btdf2radiance` process, when the release binary sits next to this example.
//!
//! Each is the best of several runs (warm page cache); the ratios are printed.

use cfsrad::bsdf::{self, WriteOptions};
use cfsrad::iea21::{self, synth};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn best<F: FnMut()>(n: usize, mut f: F) -> Duration {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .unwrap()
}

fn main() -> anyhow::Result<()> {
    let tmp = tempfile::tempdir()?;
    let exe = std::env::current_exe()?;
    let bin = exe
        .parent()
        .and_then(Path::parent)
        .map(|d| d.join("btdf2radiance"))
        .filter(|p| p.exists());
    for sym in [0u8, 4] {
        let dir = tmp.path().join(format!("sym{sym}"));
        let params = synth::SynthParams {
            sym,
            ..Default::default()
        };
        let files: Vec<PathBuf> = synth::write_set(synth::Kind::Clear, &params, &dir)?;
        let out = tmp.path().join(format!("out{sym}.xml"));
        let opts = iea21::ConvertOptions::default();
        let convert = || {
            let (f, _) = iea21::convert_files(&files, &opts).unwrap();
            bsdf::write_file(&out, &f, &WriteOptions::default()).unwrap();
        };
        convert();
        let out_bytes = std::fs::read(&out)?;
        let in_bytes: usize = files
            .iter()
            .map(|f| std::fs::metadata(f).map(|m| m.len() as usize).unwrap_or(0))
            .sum();
        let floor_path = tmp.path().join("floor.bin");
        let floor = best(7, || {
            let mut n = 0;
            for f in &files {
                n += std::fs::read(f).unwrap().len();
            }
            std::hint::black_box(n);
            cfsrad::fsutil::write_bytes_atomic(&floor_path, &out_bytes).unwrap();
        });
        let inproc = best(7, convert);
        let ro = iea21::ReadOptions::default();
        let read = best(7, || {
            std::hint::black_box(
                files
                    .iter()
                    .map(|p| iea21::reader::read_path(p, &ro).unwrap())
                    .collect::<Vec<_>>(),
            );
        });
        let measured: Vec<_> = files
            .iter()
            .map(|p| iea21::reader::read_path(p, &ro).unwrap())
            .collect();
        let conv = best(7, || {
            std::hint::black_box(iea21::convert_measured(&measured, &opts).unwrap());
        });
        let (f, _) = iea21::convert_measured(&measured, &opts)?;
        let write = best(7, || {
            bsdf::write_file(&out, &f, &WriteOptions::default()).unwrap()
        });
        println!(
            "    phases: read+check {:.1} ms, expand+integrate {:.1} ms, write XML {:.1} ms",
            read.as_secs_f64() * 1e3,
            conv.as_secs_f64() * 1e3,
            write.as_secs_f64() * 1e3
        );
        println!(
            "{} files ({:.1} MB in, {:.1} MB out): I/O floor {:.1} ms; conversion in process {:.1} ms = {:.1}× the floor",
            files.len(),
            in_bytes as f64 / 1e6,
            out_bytes.len() as f64 / 1e6,
            floor.as_secs_f64() * 1e3,
            inproc.as_secs_f64() * 1e3,
            inproc.as_secs_f64() / floor.as_secs_f64()
        );
        if let Some(bin) = &bin {
            let proc = best(5, || {
                let st = std::process::Command::new(bin)
                    .arg("-q")
                    .arg("-o")
                    .arg(&out)
                    .args(&files)
                    .stderr(std::process::Stdio::null())
                    .status()
                    .unwrap();
                assert!(st.success());
            });
            println!(
                "    whole btdf2radiance process {:.1} ms = {:.1}× the floor",
                proc.as_secs_f64() * 1e3,
                proc.as_secs_f64() / floor.as_secs_f64()
            );
        }
    }
    if bin.is_none() {
        println!(
            "(build the release binary too, `cargo build --release --bin btdf2radiance`, for the whole-process figure)"
        );
    }
    Ok(())
}
