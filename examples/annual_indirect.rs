//! Study (issue 15): the plain glazing's interreflected sky coefficients, the old way
//! (C at -ab 7 − C at -ab 1, two independent runs) against `view::reflected` (explicit rays,
//! the same rays at -ab 6 and -ab 0), in a finished
//! `cfsrad annual` run's work directory: `cargo run --release --example annual_indirect -- DIR/work`.
use cfsrad::annual::dc;

fn main() -> anyhow::Result<()> {
    let Some(work) = std::env::args().nth(1).map(std::path::PathBuf::from) else {
        anyhow::bail!("usage: annual_indirect DIR/work [SENSOR,SENSOR,…] (the work directory of a finished `cfsrad annual --quick` run)");
    };
    let engine = cfsrad::engine::Engine::ensure()?;
    let model = cfsrad::model::Model::load(&cfsrad::model::leso::source_dir().join("cfsrad.toml"))?;
    let sensors = model.all_sensors().0;
    let rows = cfsrad::basis::standard(cfsrad::basis::KLEMS_FULL);
    let frame = dc::facade();
    let recv = [dc::Receiver { modifier: dc::glow_name(0), rows: &rows, frame }];
    let pick: Vec<usize> = std::env::args().nth(2).map(|s| s.split(',').map(|x| x.trim().parse::<usize>()).collect::<Result<_, _>>()).transpose()?.unwrap_or(vec![2, 4, 12, 30]);
    let sel: Vec<[f64; 6]> = pick.iter().map(|&i| sensors[i]).collect();
    let ab7 = dc::sensor_matrices(engine, &work.join("dc.oct"), &work, &sel, &recv, 1, 7, 8192)?;
    let ab1 = dc::sensor_matrices(engine, &work.join("dc.oct"), &work, &sel, &recv, 1, 1, 8192)?;
    let t = std::time::Instant::now();
    let ab = std::env::var("AB").ok().and_then(|s| s.parse().ok()).unwrap_or(7);
    let new = cfsrad::annual::view::reflected(engine, &work.join("dc.oct"), &work, &sel, &[], &[], 1, ab, 8192, 23)?.c_ind;
    eprintln!("view::reflected {:.2} s for {} sensors", t.elapsed().as_secs_f64(), sel.len());
    for (j, &s) in pick.iter().enumerate() {
        let (mut so, mut sn, mut sd, mut su) = (0.0, 0.0, 0.0, 0.0);
        for p in 0..new.cols {
            so += (ab7.sky.at(j, p) - ab1.sky.at(j, p)).max(0.0);
            su += ab7.sky.at(j, p) - ab1.sky.at(j, p);
            sn += new.at(j, p);
            sd += ab1.sky.at(j, p);
        }
        println!("sensor {s} {:?}: sum over patches old {so:.4} (unclipped {su:.4}) new {sn:.4} (direct {sd:.4}, ab7 total {:.4})", &sensors[s][..3], sd + so);
        let mut idx: Vec<usize> = (0..new.cols).collect();
        idx.sort_by(|&a, &b| ab1.sky.at(j, b).partial_cmp(&ab1.sky.at(j, a)).unwrap());
        let extra: Vec<usize> = std::env::var("PATCHES").ok().map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect()).unwrap_or_default();
        for &p in idx.iter().take(6).chain(&extra) {
            println!("  patch {p}: direct {:.5} ab7 {:.5} old {:.5} new {:.5}", ab1.sky.at(j, p), ab7.sky.at(j, p), (ab7.sky.at(j, p) - ab1.sky.at(j, p)).max(0.0), new.at(j, p));
        }
    }
    Ok(())
}
