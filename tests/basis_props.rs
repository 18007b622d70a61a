//! Property tests: patch index ↔ direction round trips for every basis, standard or random.

use cfsrad::basis::{self, Basis, Registry};
use proptest::prelude::*;
use std::f64::consts::PI;
use std::sync::Arc;

fn standard_bases() -> Vec<Arc<Basis>> {
    let r = Registry::standard();
    let names: Vec<String> = r.names().map(String::from).collect();
    names.iter().map(|n| r.get(n).unwrap()).collect()
}

/// A random valid basis: a cap and 1..12 bands with increasing bounds and 2..80 patches.
fn any_basis() -> impl Strategy<Value = Basis> {
    (prop::collection::vec((0.5f64..20.0, 2usize..80), 1..12), 0.5f64..20.0).prop_map(|(bands, cap)| {
        let total: f64 = cap + bands.iter().map(|b| b.0).sum::<f64>();
        let scale = 90.0 / total;
        let mut defs = vec![(0.0, 1)];
        let mut t = cap * scale;
        for (w, n) in &bands {
            defs.push((t, *n));
            t += w * scale;
        }
        defs.push((90.0, 0));
        Basis::new("prop/random", &defs).expect("valid by construction")
    })
}

fn check_round_trip(b: &Basis, index: usize, u1: f64, u2: f64) -> Result<(), TestCaseError> {
    // The centre and any interior sample map back to the patch.
    prop_assert_eq!(b.patch_of(b.centre(index)), Some(index), "centre of {} in {}", index, b.name());
    let v = b.sample(index, u1, u2);
    prop_assert!((v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - 1.0).abs() < 1e-12);
    prop_assert_eq!(b.patch_of(v), Some(index), "sample ({}, {}) of {} in {}", u1, u2, index, b.name());
    // The direction lies within the patch's bounds.
    let (theta, phi) = basis::vec_to_angles(v).unwrap();
    let pb = b.bounds(index);
    prop_assert!(theta >= pb.theta0 - 1e-9 && theta <= pb.theta1 + 1e-9);
    if pb.theta0 > 0.0 {
        let d = (phi - pb.phi0).rem_euclid(360.0);
        prop_assert!(d <= pb.phi1 - pb.phi0 + 1e-9, "phi {} not in [{}, {}]", phi, pb.phi0, pb.phi1);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn index_direction_round_trip_standard(which in 0usize..5, frac in 0.0f64..1.0, u1 in 0.001f64..0.999, u2 in 0.001f64..0.999) {
        let bases = standard_bases();
        let b = &bases[which % bases.len()];
        let index = ((frac * b.len() as f64) as usize).min(b.len() - 1);
        check_round_trip(b, index, u1, u2)?;
    }

    #[test]
    fn direction_index_direction(which in 0usize..5, theta in 0.0f64..89.999, phi in -720.0f64..720.0) {
        let bases = standard_bases();
        let b = &bases[which % bases.len()];
        let i = b.patch_of_angles(theta, phi).unwrap();
        prop_assert_eq!(b.patch_of(basis::angles_to_vec(theta, phi)).map(|j| j.abs_diff(i) <= 1 || b.locate(j).0 == b.locate(i).0), Some(true));
        let pb = b.bounds(i);
        prop_assert!(theta >= pb.theta0 && theta < pb.theta1);
        if pb.theta0 > 0.0 {
            let d = (phi - pb.phi0).rem_euclid(360.0);
            prop_assert!(d <= pb.phi1 - pb.phi0 + 1e-9);
        }
        // The neighbours of the patch are at most one band away.
        let (band, _) = b.locate(i);
        for j in b.neighbours(i) {
            prop_assert!(b.locate(j).0.abs_diff(band) <= 1);
        }
    }

    #[test]
    fn random_bases_round_trip(b in any_basis(), frac in 0.0f64..1.0, u1 in 0.001f64..0.999, u2 in 0.001f64..0.999) {
        let index = ((frac * b.len() as f64) as usize).min(b.len() - 1);
        check_round_trip(&b, index, u1, u2)?;
        let total: f64 = b.proj_solid_angles().iter().sum();
        prop_assert!((total - PI).abs() < 1e-12);
        for i in 0..b.len() {
            for j in b.neighbours(i) {
                prop_assert!(b.neighbours(j).contains(&i));
            }
        }
    }
}

#[test]
fn sampling_is_uniform_in_projected_solid_angle() {
    // For a uniform distribution in projected solid angle over a band [a, b),
    // E[sin²θ] = (sin²a + sin²b)/2 exactly; check on the 5° basis with a fixed grid of u.
    let b = basis::standard(basis::EPFL_5DEG);
    for index in [0, 1, 500, 1296] {
        let pb = b.bounds(index);
        let n = 200;
        let mut m = 0.0;
        for k in 0..n {
            let v = b.sample(index, (k as f64 + 0.5) / n as f64, 0.5);
            m += 1.0 - v[2] * v[2];
        }
        m /= n as f64;
        let s = |d: f64| d.to_radians().sin().powi(2);
        let want = 0.5 * (s(pb.theta0) + s(pb.theta1));
        assert!((m - want).abs() < 1e-9 * want.max(1e-6) + 1e-15, "{index}: {m} vs {want}");
    }
}
