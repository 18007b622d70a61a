//! The exact picture of the bench's office (or simple scene) without the renderer, and the
//! BSDF material's and mkillum's rpict pictures at two settings a user would choose against it.
//!
//!     cargo run --release --example pictures -- OUT [office|simple] [x=256] [h=0.25]
//!
//! `costs OUT [office|simple] [x=128] [h=0.25] [cheap|user|both] [rpict options...]`: where a
//! picture's time and error go (src/bench/picture_costs.rs, docs/pictures.md); the options
//! are added to every render.
fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.first().map(String::as_str) == Some("costs") {
        let out = std::path::PathBuf::from(a.get(1).map_or("/tmp/cfsrad_picture_costs", |s| s.as_str()));
        let scene = a.get(2).map_or("office", |s| s.as_str());
        let x = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(128);
        let h = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(0.25);
        let setting = match a.get(5).map(String::as_str) {
            Some("cheap") => Some(0),
            Some("user") => Some(1),
            Some("both") | None => None,
            Some(o) => anyhow::bail!("costs: setting `{o}`: expected cheap, user or both"),
        };
        let rpict = a.iter().skip(6).cloned().collect();
        let opts = cfsrad::bench::picture_costs::CostOptions { setting, rpict };
        for r in cfsrad::bench::picture_costs::run_costs(&out, scene, x, h, &opts)? {
            println!("{}", cfsrad::bench::picture_costs::line(&r));
        }
        return Ok(());
    }
    let out = std::path::PathBuf::from(a.first().map_or("/tmp/cfsrad_pictures", |s| s.as_str()));
    let scene = a.get(1).map_or("office", |s| s.as_str());
    let x = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(256);
    let h = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.25);
    for r in cfsrad::bench::pictures::run_standalone(&out, scene, x, h)? {
        println!(
            "{} {} {}: {:.1} s (render {:.1} s), mean {:+.2} %, RMS {:.2} %",
            r.scene, r.method, r.setting, r.wall_s, r.render_wall_s, 100.0 * r.picture_mean_rel_err, 100.0 * r.picture_rmse_rel
        );
    }
    Ok(())
}
