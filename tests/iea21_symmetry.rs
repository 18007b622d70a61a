//! Conversion of synthetic sets: Lambertian → τ/π, reduced sets (Isym 1, 3, 4) give the
//! matrix of the full set, lobes land in the patches the frames predict.

use cfsrad::basis::{self, angles_to_vec};
use cfsrad::bsdf::Matrix;
use cfsrad::iea21::synth::{Kind, SynthParams, write_set};
use cfsrad::iea21::{ConvertOptions, OutputBasis, Report, convert_files};
use std::f64::consts::PI;
use std::path::Path;

fn convert(kind: Kind, params: SynthParams, basis: OutputBasis, dir: &Path) -> (Matrix, Report) {
    let files = write_set(kind, &params, dir).unwrap();
    let (f, r) = convert_files(
        &files,
        &ConvertOptions {
            basis,
            ..Default::default()
        },
    )
    .unwrap();
    (f.components[0].matrix.clone(), r)
}

fn sym(s: u8) -> SynthParams {
    SynthParams {
        sym: s,
        ..Default::default()
    }
}

/// Largest |a − b| relative to the largest |a|.
fn max_rel(a: &Matrix, b: &Matrix) -> f64 {
    let scale = a.data.iter().fold(0f64, |m, v| m.max(v.abs()));
    a.data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn lambert_is_tau_over_pi() {
    let d = tempfile::tempdir().unwrap();
    let tau = 0.37;
    let p = SynthParams {
        tau: Some(tau),
        ..Default::default()
    };
    let (m, r) = convert(Kind::Lambert, p, OutputBasis::Epfl, &d.path().join("full"));
    assert_eq!((m.ninc(), m.nout()), (145, 1297));
    let unmeasured_rows = 1297 - 72; // the band θ'' in [87.5°, 90°)
    for o in 0..1297 {
        for i in 0..145 {
            let v = m.get(o, i);
            if o < unmeasured_rows {
                assert!((v / (tau / PI) - 1.0).abs() < 1e-12, "row {o} col {i}: {v}");
            } else {
                assert_eq!(v, 0.0, "row {o} is not measured");
            }
        }
    }
    let share = 87.5f64.to_radians().cos().powi(2);
    assert!((r.unmeasured_share - share).abs() < 1e-12);
    for inc in &r.incidences {
        assert!((inc.tau_input - tau * (1.0 - share)).abs() < 1e-12);
        assert!(inc.rel_diff < 1e-12, "{inc:?}");
    }
    assert!(r.max_rel_diff < 1e-6);

    // Klems Full: τ/π in every patch the measurement covers, less in the grazing band.
    let (k, _) = convert(
        Kind::Lambert,
        p,
        OutputBasis::KlemsFull,
        &d.path().join("k"),
    );
    assert_eq!(
        (k.cols.name(), k.rows.name()),
        (basis::KLEMS_FULL, basis::KLEMS_FULL)
    );
    let s2 = |deg: f64| deg.to_radians().sin().powi(2);
    let last_band_fraction = (s2(87.5) - s2(75.0)) / (1.0 - s2(75.0));
    for o in 0..145 {
        let want = if o >= 133 {
            tau / PI * last_band_fraction
        } else {
            tau / PI
        };
        for i in 0..145 {
            assert!(
                (k.get(o, i) / want - 1.0).abs() < 1e-9,
                "klems row {o} col {i}: {} vs {want}",
                k.get(o, i)
            );
        }
    }
}

#[test]
fn isym2_3_4_sets_give_the_full_matrix() {
    let d = tempfile::tempdir().unwrap();
    for (kind, s, nfiles) in [
        (Kind::Clear, 4u8, 42usize),
        (Kind::Clear, 2, 80),
        (Kind::Clear, 3, 76),
        (Kind::Lambert, 4, 42),
        (Kind::Redirect, 3, 76),
        (Kind::Lumitop, 3, 76),
    ] {
        let full = convert(
            kind,
            sym(0),
            OutputBasis::Epfl,
            &d.path().join(format!("{kind:?}0")),
        );
        let files = write_set(kind, &sym(s), &d.path().join(format!("{kind:?}{s}"))).unwrap();
        assert_eq!(files.len(), nfiles, "{kind:?} Isym {s}");
        let (f, r) = convert_files(&files, &ConvertOptions::default()).unwrap();
        let red = &f.components[0].matrix;
        let e = max_rel(&full.0, red);
        assert!(e < 1e-12, "{kind:?} Isym {s}: {e}");
        assert_eq!((r.measured, r.derived_count), (nfiles, 145 - nfiles));
        assert_eq!(r.derived.len(), 145 - nfiles);
        // Every derived incidence says where it came from.
        let d0 = r
            .incidences
            .iter()
            .filter(|i| i.source == "derived")
            .count();
        assert_eq!(d0, 145 - nfiles);
    }
    // A model without the symmetry is refused rather than misdescribed.
    let e = write_set(Kind::Redirect, &sym(4), &d.path().join("bad"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("Isym 4"), "{e}");
}

/// Outgoing flux centroid direction (BSDF frame) of a column.
fn centroid(m: &Matrix, i: usize) -> [f64; 3] {
    let w = m.rows.proj_solid_angles();
    let mut c = [0.0; 3];
    for (o, &wo) in w.iter().enumerate() {
        let v = m.rows.centre(o);
        for k in 0..3 {
            c[k] += m.get(o, i) * wo * v[k];
        }
    }
    let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    [c[0] / n, c[1] / n, c[2] / n]
}

fn angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn isym1_rotational_sets() {
    let d = tempfile::tempdir().unwrap();
    // Lambertian: exact.
    let full = convert(
        Kind::Lambert,
        sym(0),
        OutputBasis::Epfl,
        &d.path().join("l0"),
    );
    let (rot, r) = convert(
        Kind::Lambert,
        sym(1),
        OutputBasis::Epfl,
        &d.path().join("l1"),
    );
    assert_eq!(r.measured, 8);
    assert!(max_rel(&full.0, &rot) < 1e-12);

    // Clear lobe: where the band's azimuth step is a multiple of the 5° grid (θ1 ≤ 60°) the
    // rotated data are the full set's exactly; at θ1 = 72°, 84° (12° steps) the rotated
    // cells straddle the output patches, so only τ and the lobe direction can agree.
    let full = convert(Kind::Clear, sym(0), OutputBasis::Epfl, &d.path().join("c0"));
    let (rot, r) = convert(Kind::Clear, sym(1), OutputBasis::Epfl, &d.path().join("c1"));
    assert!(r.derived.iter().all(|x| x.map.starts_with("rotation")));
    let treg = basis::standard(basis::EPFL_TREGENZA);
    let scale = full.0.data.iter().fold(0f64, |m, v| m.max(*v));
    for i in 0..145 {
        let (theta, _) = treg.centre_angles(i);
        let t_full = full.0.hemispherical(i);
        assert!(
            (rot.hemispherical(i) / t_full - 1.0).abs() < 1e-12,
            "τ of column {i}"
        );
        if theta <= 60.0 {
            for o in 0..1297 {
                assert!(
                    (full.0.get(o, i) - rot.get(o, i)).abs() < 1e-12 * scale,
                    "column {i} row {o}"
                );
            }
        } else {
            let a = angle(centroid(&full.0, i), centroid(&rot, i));
            assert!(a < 1.0, "column {i}: lobe centroids {a}° apart");
        }
    }
}

#[test]
fn lobes_land_where_the_frames_say() {
    let d = tempfile::tempdir().unwrap();
    let (clear, _) = convert(Kind::Clear, sym(4), OutputBasis::Epfl, &d.path().join("c"));
    let p = SynthParams {
        sigma: Some(2.0),
        sym: 3,
        ..Default::default()
    };
    let (redir, _) = convert(Kind::Redirect, p, OutputBasis::Epfl, &d.path().join("r"));
    let treg = basis::standard(basis::EPFL_TREGENZA);
    let five = basis::standard(basis::EPFL_5DEG);
    for i in 0..145 {
        // Column i holds incidence (θ1, φ1) with propagation direction (θ1, −φ1) = patch i.
        let (theta, phi_prop) = treg.centre_angles(i);
        if theta > 72.0 {
            continue; // the lobe is cut by the unmeasured band
        }
        let peak = |m: &Matrix| {
            (0..m.nout())
                .max_by(|&a, &b| m.get(a, i).total_cmp(&m.get(b, i)))
                .unwrap()
        };
        let straight = angles_to_vec(theta, phi_prop);
        let a = angle(five.centre(peak(&clear)), straight);
        assert!(
            a <= 3.6,
            "clear column {i}: peak {a}° from straight through"
        );
        // Upward: BSDF-frame y'' is up; the straight-through y'' component is −sinθ sinφ1.
        let up = [straight[0], straight[1].abs(), straight[2]];
        let a = angle(five.centre(peak(&redir)), up);
        assert!(
            a <= 3.6,
            "redirect column {i}: peak {a}° from the upward mirror"
        );
        let c = centroid(&redir, i);
        assert!(c[1] >= -1e-9, "redirect column {i} sends light down: {c:?}");
    }
}

#[test]
fn lumitop_redirects_low_and_middle_sun_blocks_high_sun() {
    let d = tempfile::tempdir().unwrap();
    let (m, _) = convert(Kind::Lumitop, sym(3), OutputBasis::Epfl, d.path());
    let treg = basis::standard(basis::EPFL_TREGENZA);
    let w = m.rows.proj_solid_angles();
    // Noon on a south façade: the sun is straight above the normal, φ1 = 90°; its
    // propagation direction (θ1, −90°) in the BSDF frame is the column.
    for (theta1, tau_want, up_min) in [(24.0, 0.6, 0.7), (48.0, 0.6, 0.7), (72.0, 0.6 * 0.15, 0.0)]
    {
        let i = treg.patch_of_angles(theta1, 270.0).unwrap();
        let tau = m.hemispherical(i);
        assert!((tau - tau_want).abs() < 1e-9, "θ1 {theta1}: τ {tau}");
        // Share of the transmitted flux going up (y'' > 0): toward the ceiling.
        let up: f64 = (0..m.nout())
            .filter(|&o| m.rows.centre(o)[1] > 0.0)
            .map(|o| m.get(o, i) * w[o])
            .sum();
        assert!(
            up / tau >= up_min,
            "θ1 {theta1}: only {:.3} goes up",
            up / tau
        );
        if up_min > 0.0 {
            // ... and at about the mirrored elevation: the upward lobe's centroid.
            let mut c = [0.0; 3];
            for o in (0..m.nout()).filter(|&o| m.rows.centre(o)[1] > 0.0) {
                let v = m.rows.centre(o);
                (0..3).for_each(|k| c[k] += m.get(o, i) * w[o] * v[k]);
            }
            let elev = c[1].atan2(c[2]).to_degrees();
            assert!(
                (elev - theta1).abs() < 5.0,
                "θ1 {theta1}: upward light at {elev}°"
            );
        }
    }
}
