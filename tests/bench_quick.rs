//! `cfsrad bench` through the library with settings smaller than --quick (debug builds):
//! the rows are complete and finite, the reference's own noise is below the tolerance it is
//! used for, the charts exist and are not blank, auto meets its target within its stated
//! noise, and the stability studies find what the physics says (patch-constant jumps that
//! x=i removes, the unmeasured band at grazing).

use cfsrad::bench::{self, Config, Options, Part};
use serde_json::Value;

fn not_blank(p: &std::path::Path) {
    let img = image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgb8();
    let n = (img.width() * img.height()) as usize;
    let white = img.pixels().filter(|q| q.0.iter().all(|&c| c > 245)).count();
    let coloured = img.pixels().filter(|q| q.0[0].abs_diff(q.0[1]) > 40 || q.0[1].abs_diff(q.0[2]) > 40).count();
    assert!(white < n * 97 / 100, "{}: {white} of {n} pixels white", p.display());
    assert!(coloured > 200, "{}: only {coloured} coloured pixels (no series drawn?)", p.display());
}

#[test]
fn tiny_study_is_complete_and_auto_meets_its_target() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("bench");
    let opts = Options {
        config: Config::tiny(),
        out: out.clone(),
        parts: vec![Part::Office, Part::Sweep, Part::Grazing, Part::Smear],
        progress: false,
        command: "test".into(),
    };
    let s = bench::run(&opts).unwrap_or_else(|e| panic!("bench failed: {e:#}"));

    let rows: Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let rows = rows.as_array().expect("an array");
    rows_are_complete(rows);
    let office = &s.scenes[0];
    let cfg = Config::tiny();
    // Every asserted figure, for the reproducibility loop (the same numbers every run: -u-).
    eprintln!("figure reference.noise_of_mean {}", office.reference.noise_of_mean);
    for r in rows {
        eprintln!("figure row {} {} rmse_rel {}", r["method"], r["setting"], r["rmse_rel"]);
    }
    // The reference's noise is below the tolerance auto is held to.
    let target = cfg.targets[0];
    assert!(office.reference.noise_of_mean < target, "reference noise {}", office.reference.noise_of_mean);
    // auto: within its target plus its stated noise
    let auto_row = office.rows.iter().find(|r| r.method == "auto").expect("an auto row");
    let dec = &office.auto[0];
    assert!(
        auto_row.rmse_rel <= target + dec.stated_noise,
        "auto missed: {} > {} + {}",
        auto_row.rmse_rel,
        target,
        dec.stated_noise
    );
    // the BSDF material converges: more divisions, less error
    let b: Vec<f64> = office.rows.iter().filter(|r| r.method == "bsdf-material").map(|r| r.rmse_rel).collect();
    assert!(b[b.len() - 1] < b[0], "{b:?}");

    // Each time to a target is also divided by the workaround's for the same target.
    for q in office.ratios.iter().filter(|q| q.target == office.ratios[0].target) {
        let w = office.ratios.iter().find(|x| x.method == "upstream-workaround" && x.target == q.target).and_then(|x| x.seconds);
        match (q.seconds, w) {
            (Some(t), Some(w)) => assert!((q.ratio_workaround.unwrap() - t / w).abs() < 1e-12, "{q:?}"),
            _ => assert!(q.ratio_workaround.is_none(), "{q:?}"),
        }
    }

    charts_and_report_exist(&out, rows.len());
    stability_finds_the_physics(&s);
}

/// Stability studies.
fn stability_finds_the_physics(s: &bench::Study) {
    // Stability: crossing a Klems patch boundary makes the ceiling light jump (the whole
    // redirected lobe changes column); x=i makes it move smoothly.
    let pc = s.sweep.iter().find(|w| w.method == "mkillum-klems").unwrap();
    let xi = s.sweep.iter().find(|w| w.method == "mkillum-klems-xi").unwrap();
    assert_eq!(pc.steps_without_explicit_sun + xi.steps_without_explicit_sun, 0);
    eprintln!("figure sweep.jump klems {} klems_xi {}", pc.ceiling_max_jump_rel, xi.ceiling_max_jump_rel);
    assert!(xi.ceiling_max_jump_rel < 0.5 * pc.ceiling_max_jump_rel, "{} vs {}", xi.ceiling_max_jump_rel, pc.ceiling_max_jump_rel);
    // Grazing: the data miss 87.5°–90°, which only the 5° basis resolves (almost no light
    // toward the sensor at 87.6°); away from grazing every basis agrees with the analytic
    // Lambertian window.
    let g = |m: &str| s.grazing.iter().find(|r| r.method == m).unwrap();
    for m in ["mkillum-klems", "mkillum-tregenza", "mkillum-epfl"] {
        eprintln!("figure grazing {m} {:?}", g(m).ratio);
    }
    assert!(g("mkillum-epfl").ratio[0] < 0.5, "{:?}", g("mkillum-epfl").ratio);
    for m in ["mkillum-klems", "mkillum-tregenza", "mkillum-epfl"] {
        for r in &g(m).ratio[2..] {
            assert!((r - 1.0).abs() < 0.03, "{m}: {:?}", g(m).ratio);
        }
    }
    // Smear: a 0.5° clear pane keeps under half its flux within 5° of where it belongs in
    // every basis (the 145 incidences are 10°–12° apart).
    assert!(s.smear.iter().filter(|r| r.sigma_deg == 0.5).all(|r| r.within_5deg < 0.6 && r.analytic_within_5deg > 0.99));
}

/// results.json: one row per method and setting of the tiny config, every number finite.
fn rows_are_complete(rows: &[Value]) {
    let cfg = Config::tiny();
    let expected = cfg.bsdf_ads.len() + (cfg.mk_methods.len() + cfg.mk_rc.len()) * cfg.mk_ladder.len() + cfg.workaround_ladder.len() + cfg.targets.len();
    assert_eq!(rows.len(), expected, "{rows:?}");
    for r in rows {
        for k in ["wall_s", "cpu_s", "rmse_rel", "mean_rel_err", "mean_lux"] {
            let v = r[k].as_f64().unwrap_or_else(|| panic!("{k} not a number in {r}"));
            assert!(v.is_finite(), "{k} = {v} in {r}");
        }
        assert!(r["wall_s"].as_f64().unwrap() > 0.0 && r["cpu_s"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["method"].is_string() && r["setting"].is_string());
    }
    assert!(rows.iter().any(|r| r["pareto"] == Value::Bool(true)));
}

fn charts_and_report_exist(out: &std::path::Path, nrows: usize) {
    for f in ["pareto.svg", "pareto.png", "report.html", "study.json", "sweep.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    not_blank(&out.join("pareto.png"));
    let svg = std::fs::read_to_string(out.join("pareto.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.matches("<circle").count() >= nrows, "svg without points");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("ratios against the BSDF material and the upstream workaround") && html.contains("× workaround") && html.contains("cfsrad bench --quick --only sweep"));
}

#[test]
fn tiny_direct_part_is_judged_against_the_exact_answer() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("bench");
    let cfg = Config::tiny();
    let opts = Options { config: cfg.clone(), out: out.clone(), parts: vec![Part::Direct], progress: false, command: "test".into() };
    let s = bench::run(&opts).unwrap_or_else(|e| panic!("bench failed: {e:#}"));
    assert_eq!(s.scenes.len(), cfg.direct_skies.len());
    let rows: Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let rows = rows.as_array().expect("an array");
    // mkillum in both output forms (r=p, r=c)
    let per_sky = cfg.direct_ads.len() + 2 * cfg.direct_bases.len() * cfg.direct_s.len() + cfg.direct_workaround.len();
    assert_eq!(rows.len(), per_sky * cfg.direct_skies.len(), "{rows:?}");
    for r in rows {
        assert_eq!(r["reference"], "exact", "{r}");
        assert_eq!(r["block"], "transmission-front", "{r}");
        assert!(r["basis_error"].as_f64().is_some_and(f64::is_finite), "{r}");
        for k in ["wall_s", "cpu_s", "rmse_rel", "mean_rel_err", "mean_lux", "reference_noise"] {
            let v = r[k].as_f64().unwrap_or_else(|| panic!("{k} not a number in {r}"));
            assert!(v.is_finite(), "{k} = {v} in {r}");
        }
    }
    for sc in &s.scenes {
        assert_eq!(sc.reference.kind, "exact");
        assert!(sc.reference.values.iter().all(|v| v.is_finite() && *v > 0.0), "{}: {:?}", sc.key, sc.reference.values);
        eprintln!("figure {} reference quadrature change {:.2e} mean {:.1} lx", sc.key, sc.reference.noise_of_mean, sc.reference.mean_lux);
        for r in &sc.rows {
            eprintln!("figure {} {} {} rmse_rel {:.4} mean_rel_err {:+.4}", sc.key, r.method, r.setting, r.rmse_rel, r.mean_rel_err);
        }
        // mkillum against the exact answer, at rtrace's default source sampling (-ds 0.2
        // -dj 0, -u-: the same numbers every run). Measured (tiny, s=64): uniform sky RMS
        // 3.4 % (Klems) / 4.0 % (EPFL), mean -1.0 %; clear sky with sun RMS 31 % / 13 % (the
        // renderer samples the output source at most 64 times: a sun's peak through the
        // window is not resolved per sensor, issue 13), mean -2.7 % / -2.3 %. The mean over
        // the sensors is what the output's radiance sets: within 3 %; the per-sensor RMS is
        // held to 5 % only under the uniform sky, where the distribution is smooth.
        for r in sc.rows.iter().filter(|r| r.method.starts_with("mkillum")) {
            assert!(r.mean_rel_err.abs() < 0.03, "{} {}: mean error {:+.4} against the exact answer", sc.key, r.method, r.mean_rel_err);
            if sc.key == "direct-uniform" {
                assert!(r.rmse_rel < 0.05, "{} {}: RMS {:.4} against the exact answer", sc.key, r.method, r.rmse_rel);
            }
        }
        // The cell-mean output (r=c) integrates each partition the renderer samples, where the
        // plain polygon gives it the radiance toward the partition's centre: in the EPFL basis
        // (no basis error) it removes most of the error. Measured (tiny, s=64): uniform RMS
        // 0.83 % (r=p 3.98 %), sun 0.77 % (r=p 13.0 %); -u-, deterministic. Held to the issue's
        // 2 % and to half of r=p's.
        let rms = |m: &str| sc.rows.iter().find(|r| r.method == m).map(|r| r.rmse_rel).unwrap_or_else(|| panic!("{}: no {m} row", sc.key));
        assert!(sc.rows.iter().filter(|r| r.method.ends_with("-rc")).all(|r| r.output.as_deref() == Some("c")));
        let (p, c) = (rms("mkillum-epfl"), rms("mkillum-epfl-rc"));
        assert!(c < 0.02 && c < 0.5 * p, "{}: r=c RMS {c:.4} against r=p {p:.4}", sc.key);
    }
}
