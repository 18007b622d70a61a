//! The matrices between a plan's stages, as Radiance binary matrix files: a header
//! (`#?RADIANCE`, `NROWS=`, `NCOLS=`, `NCOMP=1`, `FORMAT=float` or `FORMAT=double`,
//! `BYTEORDER=LittleEndian`), a blank line, then the values row after row, raw IEEE
//! little-endian. The f32 matrices of the annual method are stored as float and its f64
//! values (the suns, the shadowing) as double: a stage reads back exactly the numbers the
//! previous one computed, so a staged run gives the one-process run's bytes. Radiance's own
//! tools read the files (`rmtxop`, `getinfo`).

use std::path::Path;

use anyhow::{Context, bail};

use crate::annual::dc::Mat;

fn header(rows: usize, cols: usize, format: &str) -> String {
    format!("#?RADIANCE\nNROWS={rows}\nNCOLS={cols}\nNCOMP=1\nFORMAT={format}\nBYTEORDER=LittleEndian\n\n")
}

fn write_raw(path: &Path, head: String, body: Vec<u8>) -> anyhow::Result<()> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let mut b = head.into_bytes();
    b.extend_from_slice(&body);
    crate::fsutil::write_bytes_atomic(path, &b).with_context(|| format!("writing {}", path.display()))
}

/// An f32 matrix as `FORMAT=float`.
pub fn write_f32(path: &Path, m: &Mat) -> anyhow::Result<()> {
    write_raw(path, header(m.rows, m.cols, "float"), m.v.iter().flat_map(|x| x.to_le_bytes()).collect())
}

/// f64 values, `rows` × `cols`, as `FORMAT=double`.
pub fn write_f64(path: &Path, rows: usize, cols: usize, v: &[f64]) -> anyhow::Result<()> {
    assert_eq!(rows * cols, v.len());
    write_raw(path, header(rows, cols, "double"), v.iter().flat_map(|x| x.to_le_bytes()).collect())
}

/// The header's (rows, cols) and the body, checked against `format`.
fn read_raw(path: &Path, format: &str, size: usize) -> anyhow::Result<(usize, usize, Vec<u8>)> {
    let b = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let Some(end) = b.windows(2).position(|w| w == b"\n\n") else { bail!("{}:1: no end of header (a blank line) in a Radiance matrix file", path.display()) };
    let head = String::from_utf8_lossy(&b[..end]);
    let (mut rows, mut cols) = (None, None);
    for (i, l) in head.lines().enumerate() {
        let at = |what: &str| anyhow::anyhow!("{}:{}: {what}", path.display(), i + 1);
        match l.split_once('=') {
            _ if i == 0 && l != "#?RADIANCE" => return Err(at("`#?RADIANCE` was expected")),
            Some(("NROWS", n)) => rows = Some(n.trim().parse::<usize>().map_err(|_| at("NROWS is not a count"))?),
            Some(("NCOLS", n)) => cols = Some(n.trim().parse::<usize>().map_err(|_| at("NCOLS is not a count"))?),
            Some(("NCOMP", n)) if n.trim() != "1" => return Err(at("NCOMP=1 was expected")),
            Some(("FORMAT", f)) if f.trim() != format => return Err(at(&format!("FORMAT={format} was expected, not {f}"))),
            Some(("BYTEORDER", o)) if o.trim() != "LittleEndian" => return Err(at("BYTEORDER=LittleEndian was expected")),
            _ => {}
        }
    }
    let (Some(rows), Some(cols)) = (rows, cols) else { bail!("{}: NROWS= and NCOLS= are needed in the header", path.display()) };
    let body = b[end + 2..].to_vec();
    if body.len() != rows * cols * size {
        bail!("{}: {} bytes of values, expected {rows} × {cols} × {size} (a stage was cut short?)", path.display(), body.len());
    }
    Ok((rows, cols, body))
}

pub fn read_f32(path: &Path) -> anyhow::Result<Mat> {
    let (rows, cols, b) = read_raw(path, "float", 4)?;
    Ok(Mat { rows, cols, v: b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect() })
}

/// (rows, cols, values).
pub fn read_f64(path: &Path) -> anyhow::Result<(usize, usize, Vec<f64>)> {
    let (rows, cols, b) = read_raw(path, "double", 8)?;
    Ok((rows, cols, b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default())).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_are_exact_and_bad_files_say_where() {
        let d = tempfile::tempdir().unwrap();
        let m = Mat { rows: 2, cols: 3, v: vec![0.1, -1e-30, f32::MAX, 1.0 / 3.0, 0.0, 7.25] };
        write_f32(&d.path().join("a.mtx"), &m).unwrap();
        let r = read_f32(&d.path().join("a.mtx")).unwrap();
        assert_eq!((r.rows, r.cols), (2, 3));
        assert!(r.v.iter().zip(&m.v).all(|(a, b)| a.to_bits() == b.to_bits()));
        let v = [std::f64::consts::PI, -0.0, 1e-300];
        write_f64(&d.path().join("b.mtx"), 1, 3, &v).unwrap();
        assert!(read_f64(&d.path().join("b.mtx")).unwrap().2.iter().zip(&v).all(|(a, b)| a.to_bits() == b.to_bits()));
        let e = read_f32(&d.path().join("b.mtx")).unwrap_err().to_string();
        assert!(e.contains("b.mtx:5: FORMAT=float was expected"), "{e}");
        let mut cut = std::fs::read(d.path().join("a.mtx")).unwrap();
        cut.truncate(cut.len() - 1);
        std::fs::write(d.path().join("c.mtx"), cut).unwrap();
        assert!(read_f32(&d.path().join("c.mtx")).unwrap_err().to_string().contains("expected 2 × 3 × 4"));
    }
}
