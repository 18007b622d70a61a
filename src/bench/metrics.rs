//! Timing (wall and CPU, children included), error metrics, the Pareto front and the time a
//! method needs to reach an error.

use std::time::Instant;

pub use crate::cputime::cpu_seconds;

/// Wall and CPU time of a step.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Cost {
    pub wall_s: f64,
    pub cpu_s: f64,
}

impl std::ops::Add for Cost {
    type Output = Cost;
    fn add(self, o: Cost) -> Cost {
        Cost { wall_s: self.wall_s + o.wall_s, cpu_s: self.cpu_s + o.cpu_s }
    }
}

/// Runs `f`, returning its value and what it cost. Steps must run one at a time for the CPU
/// figure to belong to the step (the bench runs them sequentially).
pub fn measure<T, E>(f: impl FnOnce() -> Result<T, E>) -> Result<(T, Cost), E> {
    let (t, c) = (Instant::now(), cpu_seconds());
    let v = f()?;
    Ok((v, Cost { wall_s: t.elapsed().as_secs_f64(), cpu_s: (cpu_seconds() - c).max(0.0) }))
}

/// Root mean square of the per-point relative error (a − r)/r over points with r > 0.
pub fn rmse_rel(a: &[f64], r: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(r).filter(|(_, r)| **r > 0.0).map(|(a, r)| (a - r) / r).collect();
    if d.is_empty() {
        return f64::NAN;
    }
    (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
}

/// RMS of (a − r) over the points, relative to the mean of r: a relative error that stays
/// finite where some r are near zero.
pub fn rms_rel_to_mean(a: &[f64], r: &[f64]) -> f64 {
    let mr = mean(r);
    if mr.is_nan() || mr <= 0.0 || a.is_empty() {
        return f64::NAN;
    }
    (a.iter().zip(r).map(|(a, r)| (a - r) * (a - r)).sum::<f64>() / a.len() as f64).sqrt() / mr
}

/// Signed relative error of the mean: (mean a − mean r) / mean r.
pub fn mean_rel_err(a: &[f64], r: &[f64]) -> f64 {
    let (ma, mr) = (mean(a), mean(r));
    if mr > 0.0 { (ma - mr) / mr } else { f64::NAN }
}

pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Noise of a reference that is the mean of two runs `a`, `b` with independent noise:
/// (per-run relative RMS noise, relative RMS noise of their mean). The difference of two runs
/// has √2 times the per-run noise; the mean has 1/√2 times it.
pub fn two_run_noise(a: &[f64], b: &[f64]) -> (f64, f64) {
    let m: Vec<f64> = a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect();
    let d: Vec<f64> = a.iter().zip(b).zip(&m).filter(|(_, m)| **m > 0.0).map(|((x, y), m)| (x - y) / m).collect();
    if d.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    (rms / 2f64.sqrt(), rms / 2.0)
}

/// Indices of the points on the Pareto front of (time, error), both minimised: no other
/// point is at least as fast and at least as accurate, and strictly better in one.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut front = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if !ok(p) {
            continue;
        }
        let dominated = points.iter().enumerate().any(|(j, q)| {
            j != i && ok(q) && q.0 <= p.0 && q.1 <= p.1 && (q.0 < p.0 || q.1 < p.1)
        });
        if !dominated {
            front.push(i);
        }
    }
    front.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
    front
}

/// When a series of (time, error) settings reaches `target`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TimeToError {
    pub seconds: f64,
    /// How it was found: "interpolated" (log–log between the settings that bracket the
    /// target), "at most" (the cheapest setting already reaches it), "measured" (a setting hit
    /// it exactly).
    pub how: &'static str,
}

/// The time a method needs to reach `target`: settings sorted by time; log–log
/// interpolation between the last setting above the target and the next one at or below
/// it. None if no setting reaches it.
pub fn time_to_error(series: &[(f64, f64)], target: f64) -> Option<TimeToError> {
    let mut s: Vec<(f64, f64)> = series.iter().copied().filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite()).collect();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let k = s.iter().position(|p| p.1 <= target)?;
    if k == 0 {
        return Some(TimeToError { seconds: s[0].0, how: "at most" });
    }
    let (a, b) = (s[k - 1], s[k]);
    if b.1 == target {
        return Some(TimeToError { seconds: b.0, how: "measured" });
    }
    // log e = log ea + (log t − log ta) · slope
    let u = (target.ln() - a.1.ln()) / (b.1.ln() - a.1.ln());
    let t = (a.0.ln() + u * (b.0.ln() - a.0.ln())).exp();
    Some(TimeToError { seconds: t.clamp(a.0, b.0), how: "interpolated" })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_and_time_to_error() {
        let p = [(1.0, 0.1), (2.0, 0.05), (3.0, 0.06), (4.0, 0.01), (0.5, 0.2)];
        assert_eq!(pareto_front(&p), vec![4, 0, 1, 3]);
        let t = time_to_error(&[(1.0, 0.1), (4.0, 0.025)], 0.05).unwrap();
        // error ∝ 1/t here: 0.05 at t = 2
        assert!((t.seconds - 2.0).abs() < 1e-9, "{t:?}");
        assert_eq!(time_to_error(&[(1.0, 0.1)], 0.05), None);
        assert_eq!(time_to_error(&[(1.0, 0.01)], 0.05).unwrap().how, "at most");
    }

    #[test]
    fn errors_and_noise() {
        assert!((rmse_rel(&[1.1, 0.9], &[1.0, 1.0]) - 0.1).abs() < 1e-12);
        assert!((mean_rel_err(&[1.1, 1.1], &[1.0, 1.0]) - 0.1).abs() < 1e-12);
        let (per_run, of_mean) = two_run_noise(&[1.1, 0.9], &[0.9, 1.1]);
        assert!((of_mean - 0.1).abs() < 1e-12 && (per_run - 0.2 / 2f64.sqrt()).abs() < 1e-12);
        let t0 = cpu_seconds();
        let mut x = 0u64;
        for i in 0..2_000_000u64 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(i);
        }
        assert!(x != 1 && cpu_seconds() >= t0);
    }
}
