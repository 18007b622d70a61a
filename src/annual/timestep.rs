//! The time step: sensor × hour illuminance as one matrix product (matrixmultiply's sgemm),
//! and the same product by upstream dctimestep for the speed ratio.

use std::path::Path;
use std::time::Instant;

use anyhow::bail;

use super::dc::Mat;
use super::threephase::write_matrix;
use crate::engine::Engine;
use crate::radiance::Run;

/// C = A · B.
pub fn product(a: &Mat, b: &Mat) -> Mat {
    assert_eq!(a.cols, b.rows, "matrix sizes");
    let mut c = Mat::zeros(a.rows, b.cols);
    if a.rows == 0 || b.cols == 0 || a.cols == 0 {
        return c;
    }
    // SAFETY: the slices hold rows × cols elements with the row-major strides given.
    unsafe {
        matrixmultiply::sgemm(
            a.rows,
            a.cols,
            b.cols,
            1.0,
            a.v.as_ptr(),
            a.cols as isize,
            1,
            b.v.as_ptr(),
            b.cols as isize,
            1,
            0.0,
            c.v.as_mut_ptr(),
            c.cols as isize,
            1,
        );
    }
    c
}

/// Side by side: [A | B] (same rows).
pub fn hcat(parts: &[&Mat]) -> Mat {
    let rows = parts[0].rows;
    let cols: usize = parts.iter().map(|m| m.cols).sum();
    let mut c = Mat::zeros(rows, cols);
    for r in 0..rows {
        let mut off = 0;
        for m in parts {
            assert_eq!(m.rows, rows);
            c.v[r * cols + off..r * cols + off + m.cols].copy_from_slice(&m.v[r * m.cols..(r + 1) * m.cols]);
            off += m.cols;
        }
    }
    c
}

/// One above the other (same columns).
pub fn vcat(parts: &[&Mat]) -> Mat {
    let cols = parts[0].cols;
    let mut v = Vec::new();
    for m in parts {
        assert_eq!(m.cols, cols);
        v.extend_from_slice(&m.v);
    }
    Mat { rows: v.len() / cols.max(1), cols, v }
}

/// What the speed measurement found (seconds).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Speed {
    pub sensors: usize,
    pub inner: usize,
    pub hours: usize,
    /// Our product, one channel (the skies are grey), best of three.
    pub ours_grey_s: f64,
    /// Our product for three channels (dctimestep's work): three products, timed together.
    pub ours_rgb_s: f64,
    /// dctimestep on the same matrices (files written in its float format), run time of
    /// the program including reading them.
    pub dctimestep_s: f64,
    /// The largest difference between the two results relative to the largest value.
    pub max_rel_diff: f64,
}

/// Times our product against `dctimestep M.mtx S.mtx` on the same matrices, in one run.
pub fn measure(engine: &Engine, dir: &Path, m: &Mat, s: &Mat) -> anyhow::Result<Speed> {
    // Best of three (the machine is shared); three channels = three products.
    let mut c = Mat::zeros(0, 0);
    let mut ours_grey_s = f64::INFINITY;
    let mut ours_rgb_s = 0.0;
    for _ in 0..3 {
        let t = Instant::now();
        c = std::hint::black_box(product(m, s));
        let dt = t.elapsed().as_secs_f64();
        ours_grey_s = ours_grey_s.min(dt);
        ours_rgb_s += dt;
    }
    let (mp, sp) = (dir.join("bench_dc.mtx"), dir.join("bench_sky.mtx"));
    write_matrix(&mp, m)?;
    write_matrix(&sp, s)?;
    let t = Instant::now();
    let out = Run::new(engine, "dctimestep").args(["-od"]).arg(&mp).arg(&sp).output(None)?;
    let dctimestep_s = t.elapsed().as_secs_f64();
    let body = skip_header(&out.stdout);
    let want = m.rows * s.cols * 3 * 8;
    if body.len() != want {
        bail!("dctimestep wrote {} bytes of data, expected {want}: {}", body.len(), out.stderr.trim());
    }
    let top = c.v.iter().fold(0f32, |a, &b| a.max(b.abs())).max(1e-30) as f64;
    let mut max_rel_diff = 0f64;
    for (k, ch) in body.chunks_exact(24).enumerate() {
        let g = f64::from_ne_bytes(ch[8..16].try_into().unwrap());
        max_rel_diff = max_rel_diff.max((g - c.v[k] as f64).abs() / top);
    }
    let _ = std::fs::remove_file(&mp);
    let _ = std::fs::remove_file(&sp);
    Ok(Speed { sensors: m.rows, inner: m.cols, hours: s.cols, ours_grey_s, ours_rgb_s, dctimestep_s, max_rel_diff })
}

/// The data after a Radiance header (ends with an empty line).
pub fn skip_header(b: &[u8]) -> &[u8] {
    if !b.starts_with(b"#?") {
        return b;
    }
    match b.windows(2).position(|w| w == b"\n\n") {
        Some(p) => &b[p + 2..],
        None => &b[b.len()..],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_matches_the_definition() {
        let a = Mat { rows: 2, cols: 3, v: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0] };
        let b = Mat { rows: 3, cols: 2, v: vec![1.0, 0.0, 0.0, 1.0, 2.0, 3.0] };
        let c = product(&a, &b);
        assert_eq!(c.v, vec![7.0, 11.0, 16.0, 23.0]);
        let h = hcat(&[&a, &a]);
        assert_eq!((h.rows, h.cols, h.at(1, 4)), (2, 6, 5.0));
        let v = vcat(&[&b, &b]);
        assert_eq!((v.rows, v.at(5, 1)), (6, 3.0));
    }
}
