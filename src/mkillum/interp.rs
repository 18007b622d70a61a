//! Weights that spread a direction over the patches around it, continuously in the
//! direction: bilinear between patch centres (band centres in θ, patch centres in φ).

use crate::basis::{Basis, vec_to_angles};

/// (patch, weight) pairs summing to 1 for the direction `p` (BSDF frame, z > 0). At a patch
/// centre the patch gets everything; between centres the weight moves linearly.
pub fn weights(b: &Basis, p: [f64; 3]) -> Vec<(usize, f64)> {
    let Some((theta, phi)) = vec_to_angles(p) else {
        return Vec::new();
    };
    let bands = b.bands();
    let centre = |k: usize| {
        if bands[k].nphis == 1 && k == 0 {
            0.0
        } else {
            0.5 * (bands[k].tmin + bands[k].tmax)
        }
    };
    let last = bands.len() - 1;
    let mut k = 0;
    while k < last && centre(k + 1) <= theta {
        k += 1;
    }
    let (k1, t) = if k == last {
        (k, 0.0)
    } else {
        (k + 1, (theta - centre(k)) / (centre(k + 1) - centre(k)))
    };
    let in_band = |k: usize, w: f64, out: &mut Vec<(usize, f64)>| {
        let band = &bands[k];
        if band.nphis == 1 {
            out.push((band.first, w));
            return;
        }
        let n = band.nphis;
        let x = phi.rem_euclid(360.0) * n as f64 / 360.0;
        let k0 = x.floor() as usize % n;
        let u = x - x.floor();
        out.push((band.first + k0, w * (1.0 - u)));
        out.push((band.first + (k0 + 1) % n, w * u));
    };
    let mut out = Vec::with_capacity(4);
    in_band(k, 1.0 - t, &mut out);
    if t > 0.0 {
        in_band(k1, t, &mut out);
    }
    out.retain(|(_, w)| *w > 1e-12);
    let s: f64 = out.iter().map(|x| x.1).sum();
    out.iter_mut().for_each(|x| x.1 /= s);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{EPFL_TREGENZA, KLEMS_FULL, angles_to_vec, standard};

    #[test]
    fn sums_to_one_centres_are_exact_and_it_is_continuous() {
        for name in [KLEMS_FULL, EPFL_TREGENZA] {
            let b = standard(name);
            for i in 1..b.len() {
                let w = weights(&b, b.centre(i));
                assert_eq!(w.len(), 1, "{name} {i}: {w:?}");
                assert!(w[0].0 == i && (w[0].1 - 1.0).abs() < 1e-9);
            }
            let mut prev: Option<Vec<f64>> = None;
            for step in 0..2000 {
                // A path across many bands and patch boundaries.
                let (t, p) = (
                    1.0 + 85.0 * step as f64 / 2000.0,
                    10.0 + 170.0 * step as f64 / 2000.0,
                );
                let w = weights(&b, angles_to_vec(t, p));
                let s: f64 = w.iter().map(|x| x.1).sum();
                assert!((s - 1.0).abs() < 1e-12);
                let mut dense = vec![0.0; b.len()];
                for (i, x) in w {
                    dense[i] += x;
                }
                if let Some(pr) = &prev {
                    let jump: f64 = dense.iter().zip(pr).map(|(a, b)| (a - b).abs()).sum();
                    assert!(jump < 0.2, "{name} at ({t}, {p}): weights jump by {jump}");
                }
                prev = Some(dense);
            }
        }
    }
}
