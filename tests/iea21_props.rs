//! Properties of the exact cell → patch integration: flux is conserved for any cell (any
//! θ band, any φ interval, wrapping or not, rotated anywhere) into any basis, and no patch
//! receives more than the cell could give it.

use cfsrad::basis::{self, standard};
use cfsrad::iea21::Cell;
use cfsrad::iea21::convert::{band_proj, integrate_cells};
use proptest::prelude::*;

fn cell_flux(c: &Cell) -> f64 {
    c.value * c.proj_solid_angle()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn flux_is_conserved(t0 in 90.0f64..180.0, dt in 0.01f64..40.0, p0 in -720.0f64..720.0, dp in 0.01f64..360.0, v in 0.0f64..1e4) {
        let t1 = (t0 + dt).min(180.0);
        let c = Cell { t0, t1, p0, p1: p0 + dp, value: v };
        for name in [basis::EPFL_5DEG, basis::EPFL_TREGENZA, basis::KLEMS_FULL, basis::KLEMS_QUARTER] {
            let b = standard(name);
            let mut flux = vec![0.0; b.len()];
            integrate_cells(&[c], &b, &mut flux);
            let total: f64 = flux.iter().sum();
            let want = cell_flux(&c);
            prop_assert!((total - want).abs() <= 1e-9 * want.max(1e-300) + 1e-12, "{name}: {total} vs {want}");
            for (o, f) in flux.iter().enumerate() {
                prop_assert!(*f >= 0.0);
                prop_assert!(*f <= v * b.proj_solid_angle(o) * (1.0 + 1e-9) + 1e-15, "{name} patch {o}");
            }
        }
    }

    #[test]
    fn a_cell_equal_to_a_patch_fills_only_that_patch(idx in 0usize..1297, v in 0.001f64..100.0) {
        // EPFL/5deg Full patch idx, written as a measurement-frame cell.
        let b = standard(basis::EPFL_5DEG);
        let pb = b.bounds(idx);
        let full = b.bands()[b.locate(idx).0].nphis == 1;
        let (p0, p1) = if full { (0.0, 360.0) } else { (180.0 - pb.phi1, 180.0 - pb.phi0) };
        let c = Cell { t0: 180.0 - pb.theta1, t1: 180.0 - pb.theta0, p0, p1, value: v };
        let mut flux = vec![0.0; b.len()];
        integrate_cells(&[c], &b, &mut flux);
        for (o, f) in flux.iter().enumerate() {
            let want = if o == idx { v * b.proj_solid_angle(o) } else { 0.0 };
            prop_assert!((f - want).abs() <= 1e-12 * v, "patch {o}: {f} vs {want}");
        }
    }
}

#[test]
fn band_proj_sums_to_the_hemisphere() {
    let total = 2.0 * std::f64::consts::PI * band_proj(0.0, 90.0);
    assert!((total - std::f64::consts::PI).abs() < 1e-15);
}
