//! `x=i`: the sun spread between neighbouring incident patches moves smoothly; patch-constant
//! (`x=p`, the default) jumps at patch edges. Both send the same light through.
#![allow(dead_code)]

#[path = "common/mkillum.rs"]
mod common;

use cfsrad::basis::{KLEMS_FULL, angles_to_vec, standard};
use cfsrad::mkillum::geometry::Frame;
use common::*;

/// Emitted radiance per outgoing patch for the sun propagating along (θ, φ) in the BSDF frame.
fn emitted(theta: f64, phi: f64, mode: &str) -> Vec<f64> {
    let d = tempfile::tempdir().unwrap();
    let k = standard(KLEMS_FULL);
    write_clear(&d.path().join("clear.xml"), k.clone(), k.clone(), 0.8);
    let f = Frame::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let p = f.to_world(angles_to_vec(theta, phi));
    let sun = format!(
        "void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 {} {} {} 0.533\n",
        -p[0], -p[1], -p[2]
    );
    let input = format!(
        "#@mkillum i=void c=n d=clear.xml s=4 x={mode}\nvoid polygon win 0 0 12  1 0 1  1 0 2  3 0 2  3 0 1\n"
    );
    let out = mkillum_in(d.path(), &[&sun], &input, &["-u-", "-ab", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let grey = illum_colour(&String::from_utf8_lossy(&out.stdout));
    let t = std::fs::read_to_string(d.path().join("illum.dat")).unwrap();
    t.split_whitespace()
        .skip(4)
        .map(|w| grey * w.parse::<f64>().unwrap())
        .collect()
}

#[test]
fn the_sun_moves_smoothly_with_interpolation() {
    let k = standard(KLEMS_FULL);
    let w = k.proj_solid_angles();
    // θ = 30° lies in the band 25–35° (20 patches, 18° wide, edges at 9° + 18° k): sweep φ
    // from one patch centre (0°) to the next (18°) across the edge at 9°.
    let row = k.patch_of_angles(30.0, 0.0).unwrap();
    let mut steps = Vec::new();
    for mode in ["p", "i"] {
        let mut prev: Option<f64> = None;
        let mut max_step: f64 = 0.0;
        let mut flux = Vec::new();
        for s in 0..=12 {
            let phi = 18.0 * s as f64 / 12.0;
            let l = emitted(30.0, phi, mode);
            flux.push(l.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>());
            let v = l[row];
            if let Some(p) = prev {
                max_step = max_step.max((v - p).abs());
            }
            prev = Some(v);
        }
        let peak = 0.8
            * 1e6
            * 2.0
            * std::f64::consts::PI
            * (1.0 - 0.2665f64.to_radians().cos())
            * 30f64.to_radians().cos()
            / w[row];
        eprintln!(
            "x={mode}: largest step of the radiance toward the φ = 0 patch over 1.5° sun steps: {:.3} of its peak; exitance {:.3} .. {:.3}",
            max_step / peak,
            flux.iter().cloned().fold(f64::MAX, f64::min),
            flux.iter().cloned().fold(0.0, f64::max)
        );
        // Same light through in every position (τ E, the matrix is clear in every patch).
        let e = flux[0];
        assert!(
            flux.iter().all(|f| (f / e - 1.0).abs() < 0.01),
            "{mode}: {flux:?}"
        );
        steps.push(max_step / peak);
    }
    // Patch-constant: the whole sun changes patch within a step or two (half in each while
    // its disk straddles the edge). Interpolated: steps of about 1.5/18 of the peak.
    assert!(
        steps[0] > 0.4,
        "patch-constant should jump at the edge: {}",
        steps[0]
    );
    assert!(
        steps[1] < 0.12,
        "interpolated should move in steps of about 1.5/18: {}",
        steps[1]
    );
}
