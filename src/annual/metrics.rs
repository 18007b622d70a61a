//! Annual metrics from hourly sensor illuminance (lux), IES LM-83-like definitions:
//! occupied hours are those whose sky time lies in [8, 18) standard time.

use super::weather::Hour;

/// Sensor × hour illuminance, `lux[s * hours + h]`.
pub struct Hourly<'a> {
    pub sensors: usize,
    pub hours: &'a [Hour],
    pub lux: &'a [f32],
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// % of occupied hours with ≥ 300 lx, mean over sensors.
    #[serde(rename = "DA_mean")]
    pub da_mean: f64,
    /// % of sensors with DA ≥ 50 %.
    #[serde(rename = "sDA")]
    pub sda: f64,
    /// % of occupied hours in [100, 3000] lx, mean over sensors.
    #[serde(rename = "UDI_mean")]
    pub udi_mean: f64,
    /// % of sensors with direct sun ≥ 1000 lx for more than 250 h.
    #[serde(rename = "ASE")]
    pub ase: f64,
}

pub fn occupied(h: &Hour) -> bool {
    (8.0..18.0).contains(&h.time)
}

/// DA per sensor (%).
pub fn da(x: &Hourly) -> Vec<f64> {
    share(x, |v| v >= 300.0)
}

fn share(x: &Hourly, ok: impl Fn(f32) -> bool) -> Vec<f64> {
    let nh = x.hours.len();
    let occ: Vec<usize> = (0..nh).filter(|&h| occupied(&x.hours[h])).collect();
    (0..x.sensors)
        .map(|s| {
            if occ.is_empty() {
                return 0.0;
            }
            let n = occ.iter().filter(|&&h| ok(x.lux[s * nh + h])).count();
            100.0 * n as f64 / occ.len() as f64
        })
        .collect()
}

/// All four; `direct` is the direct-sun-only illuminance for ASE (same layout).
pub fn metrics(x: &Hourly, direct: &Hourly) -> Metrics {
    let d = da(x);
    let udi = share(x, |v| (100.0..=3000.0).contains(&v));
    let n = x.sensors.max(1) as f64;
    let nh = direct.hours.len();
    let ase = (0..direct.sensors)
        .filter(|&s| (0..nh).filter(|&h| direct.lux[s * nh + h] >= 1000.0).count() > 250)
        .count();
    Metrics {
        da_mean: d.iter().sum::<f64>() / n,
        sda: 100.0 * d.iter().filter(|&&v| v >= 50.0).count() as f64 / n,
        udi_mean: udi.iter().sum::<f64>() / n,
        ase: 100.0 * ase as f64 / n,
    }
}

/// Relative RMS difference of `v` from `truth` (RMS of the differences over RMS of the truth).
pub fn rmse_rel(v: &[f64], truth: &[f64]) -> f64 {
    let n = truth.len().max(1) as f64;
    let d = v.iter().zip(truth).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() / n;
    let t = truth.iter().map(|b| b * b).sum::<f64>() / n;
    if t > 0.0 { (d / t).sqrt() } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_by_definition() {
        let hours: Vec<Hour> = (1..=24)
            .map(|h| Hour { month: 1, day: 1, hour: h, time: h as f64 - 0.5, direct_normal: 0.0, diffuse_horizontal: 0.0 })
            .collect();
        // Sensor 0: 500 lx all day; sensor 1: 50 lx.
        let mut lux = vec![500f32; 24];
        lux.extend(vec![50f32; 24]);
        let x = Hourly { sensors: 2, hours: &hours, lux: &lux };
        let m = metrics(&x, &x);
        assert_eq!(m.da_mean, 50.0);
        assert_eq!(m.sda, 50.0);
        assert_eq!(m.udi_mean, 50.0);
        assert_eq!(m.ase, 0.0);
        assert!((rmse_rel(&[1.1, 0.9], &[1.0, 1.0]) - 0.1).abs() < 1e-12);
    }
}
