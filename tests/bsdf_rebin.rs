//! Rebinning between bases: flux conservation, exact nesting cases, clear panes.

#[path = "common/bsdf.rs"]
mod common;

use cfsrad::basis::{self, Basis, EPFL_5DEG, EPFL_TREGENZA, KLEMS_FULL, KLEMS_HALF};
use cfsrad::bsdf::{self, Matrix, analysis::hemispherical};
use common::*;
use std::sync::Arc;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn clear(b: Arc<Basis>, tau: f64) -> Matrix {
    let mut m = Matrix::zeros(b.clone(), b.clone());
    for i in 0..b.len() {
        m.set(i, i, tau / b.proj_solid_angle(i));
    }
    m
}

#[test]
fn row_rebinning_conserves_every_incidence() {
    let (tr, d5, kf, kh) =
        (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG), basis::standard(KLEMS_FULL), basis::standard(KLEMS_HALF));
    let m = test_matrix(tr.clone(), d5.clone(), 0.6, 0.05, 0.1, 1);
    let before = hemispherical(&m);
    for rows in [kf.clone(), kh.clone(), tr.clone(), d5.clone()] {
        let r = bsdf::rebin(&m, tr.clone(), rows.clone());
        assert_eq!((r.ninc(), r.nout()), (tr.len(), rows.len()));
        for (i, (a, b)) in hemispherical(&r).iter().zip(&before).enumerate() {
            assert!(rel(*a, *b) < 1e-9, "{} column {i}: {a} vs {b}", rows.name());
        }
        // ... and back: still the same τ per incidence.
        let back = bsdf::rebin(&r, tr.clone(), d5.clone());
        for (a, b) in hemispherical(&back).iter().zip(&before) {
            assert!(rel(*a, *b) < 1e-9);
        }
    }
}

#[test]
fn column_rebinning_averages_incidences() {
    let (tr, d5, kf) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG), basis::standard(KLEMS_FULL));
    let m = test_matrix(tr.clone(), d5.clone(), 0.6, 0.05, 0.1, 2);
    let r = bsdf::rebin(&m, kf.clone(), kf.clone());
    // Σ_I Ω(I) τ(I) = Σ_i Ω(i) τ(i): the weighted mean over incidences is kept.
    let wsum = |b: &Basis, t: &[f64]| b.proj_solid_angles().iter().zip(t).map(|(w, t)| w * t).sum::<f64>();
    let (a, b) = (wsum(&kf, &hemispherical(&r)), wsum(&tr, &hemispherical(&m)));
    assert!(rel(a, b) < 1e-9, "{a} vs {b}");
    // Each new τ lies between the extreme old ones.
    let old = hemispherical(&m);
    let (lo, hi) = old.iter().fold((f64::INFINITY, 0.0f64), |(l, h), t| (l.min(*t), h.max(*t)));
    assert!(hemispherical(&r).iter().all(|t| *t >= lo - 1e-12 && *t <= hi + 1e-12));
    // The same bases give back the very same matrix.
    assert_eq!(bsdf::rebin(&m, tr.clone(), d5.clone()), m);
}

#[test]
fn nested_bases_give_exact_flux_weighted_averages() {
    // Every coarse patch is the union of 3 fine patches in each of two fine bands.
    let fine = Arc::new(Basis::new("T/fine", &[(0.0, 1), (10.0, 12), (50.0, 12), (90.0, 0)]).unwrap());
    let coarse = Arc::new(Basis::new("T/coarse", &[(0.0, 1), (10.0, 4), (90.0, 0)]).unwrap());
    let m = test_matrix(fine.clone(), fine.clone(), 0.3, 0.1, 0.2, 5);
    let r = bsdf::rebin(&m, coarse.clone(), coarse.clone());
    let members = |k: usize| -> Vec<usize> {
        if k == 0 {
            return vec![0];
        }
        let q = k - 1; // coarse patch q is centred on 90°·q: fine patches 3q-1, 3q, 3q+1 (mod 12)
        let mut v = Vec::new();
        for band_first in [1, 13] {
            for d in [-1i64, 0, 1] {
                v.push(band_first + ((3 * q as i64 + d).rem_euclid(12)) as usize);
            }
        }
        v
    };
    let w = fine.proj_solid_angles();
    for o in 0..coarse.len() {
        for i in 0..coarse.len() {
            // Rows: flux-weighted; columns: projected-solid-angle-weighted average.
            let (mo, mi) = (members(o), members(i));
            let wi: f64 = mi.iter().map(|&k| w[k]).sum();
            let wo: f64 = mo.iter().map(|&k| w[k]).sum();
            let mut want = 0.0;
            for &ii in &mi {
                for &oo in &mo {
                    want += m.get(oo, ii) * w[oo] / wo * w[ii] / wi;
                }
            }
            assert!(rel(r.get(o, i), want) < 1e-12, "({o}, {i}): {} vs {want}", r.get(o, i));
        }
    }
}

#[test]
fn clear_panes_stay_clear() {
    let (tr, d5, kf) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG), basis::standard(KLEMS_FULL));
    for (from, to) in [(d5.clone(), kf.clone()), (tr.clone(), kf.clone()), (kf.clone(), tr.clone()), (kf.clone(), d5.clone())] {
        let tau = 0.8;
        let r = bsdf::rebin(&clear(from.clone(), tau), to.clone(), to.clone());
        let t = hemispherical(&r);
        assert!(t.iter().all(|x| rel(*x, tau) < 1e-9), "{} -> {}: {t:?}", from.name(), to.name());
        // Block-diagonal: light from I leaves only through patches O that share a source
        // patch with I.
        let map = bsdf::rebin::overlaps(&from, &to);
        let mut shares = vec![vec![false; to.len()]; to.len()];
        for list in &map {
            for &(a, _) in list {
                for &(b, _) in list {
                    shares[a][b] = true;
                }
            }
        }
        let fine_to_coarse = from.len() > to.len();
        let (mut diag_share, mut near, w) = (0.0, 0.0, to.proj_solid_angles());
        for i in 0..to.len() {
            let nb = to.neighbours(i);
            for o in 0..to.len() {
                let v = r.get(o, i);
                if v != 0.0 {
                    assert!(shares[o][i], "{} -> {}: ({o}, {i}) = {v}", from.name(), to.name());
                    if o != i && nb.contains(&o) {
                        near += v * w[o];
                    }
                }
            }
            diag_share += r.get(i, i) * w[i] / tau;
        }
        diag_share /= to.len() as f64;
        near /= tau * to.len() as f64;
        eprintln!("{} -> {}: mean share diagonal {diag_share:.3}, neighbours {near:.3}", from.name(), to.name());
        if fine_to_coarse {
            // Into a coarser basis nearly all light stays in the patch or its neighbours.
            assert!(diag_share > 0.5 && diag_share + near > 0.99, "{diag_share} + {near}");
        }
    }
    // Into the same basis: the diagonal, exactly.
    let m = clear(tr.clone(), 0.5);
    assert_eq!(bsdf::rebin(&m, tr.clone(), tr.clone()), m);
}
