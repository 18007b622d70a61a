//! `--quick` annual run with the sensor coefficients' `-ad` changed (the V/C rcontrib runs),
//! to see how much of a check hour's error is their sampling noise.
//! `cargo run --release --example annual_ad -- 8192 [WEATHER]` (default weather `tmy3`);
//! output in /tmp/annual-ad<AD>; prints each check hour's relative RMS.

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let ad: u32 = args.next().ok_or_else(|| anyhow::anyhow!("usage: annual_ad AD [WEATHER]"))?.parse()?;
    let spec = args.next().unwrap_or_else(|| "tmy3".into());
    let weather = cfsrad::annual::weather::fetch::resolve(std::path::Path::new(&spec))?;
    let mut st = cfsrad::annual::Settings::new(true);
    st.ad = ad;
    let out = std::env::temp_dir().join(format!("annual-ad{ad}"));
    let v = cfsrad::annual::run(&cfsrad::annual::Options { weather, model: None, xml: None, variants: vec![], quick: true, out, bench: false, settings: Some(st) })?;
    for c in v["check_hours"].as_array().into_iter().flatten() {
        let r = |m: &str| c["rmse_rel"][m].as_f64().unwrap_or(f64::NAN) * 100.0;
        println!("{}/{} {}h truth {:.0} lx: cfsrad {:.1} %, five-phase {:.1} %, three-phase {:.1} %", c["month"], c["day"], c["hour"], c["truth_mean_lux"].as_f64().unwrap_or(0.0), r("cfsrad"), r("five-phase"), r("three-phase"));
    }
    println!("total {:.0} s wall, {:.0} s CPU", v["total"]["wall_s"].as_f64().unwrap_or(0.0), v["total"]["cpu_s"].as_f64().unwrap_or(0.0));
    Ok(())
}
