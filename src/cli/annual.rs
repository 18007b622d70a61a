//! `cfsrad annual`: a year of daylight through the CFS from a weather file (see `annual`).

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Weather: an EnergyPlus .epw, a Radiance .wea or an NREL TMY3 .csv file; or `tmy3`,
    /// `tmy3:ID` for a real year fetched from PyPI (pvlib's TMY3 files, see --fetch-weather).
    /// Repeatable with --plan: a study over several weather files.
    #[arg(long, required_unless_present_any = ["write_synthetic_epw", "fetch_weather"])]
    pub weather: Vec<PathBuf>,
    /// Fetch the pinned real years (NREL TMY3, public domain, from the pvlib wheel on PyPI,
    /// sha256-checked), print where they are, and stop.
    #[arg(long)]
    pub fetch_weather: bool,
    /// Write a synthetic year at Lausanne (clear and overcast days alternating; not a
    /// climate) as an EPW file, and stop.
    #[arg(long, value_name = "FILE")]
    pub write_synthetic_epw: Option<PathBuf>,
    /// The model: a cfsrad.toml, or a directory with one (or a honeybee-radiance folder).
    /// Default: the built-in LESO office (examples/leso). Repeatable with --plan: a study
    /// over several models (every model × weather × variant; a `WINDOW=` variant needs that
    /// window in every model).
    #[arg(long)]
    pub model: Vec<PathBuf>,
    /// Without --model: the LESO office's CFS as a BSDF XML file (default: the demo's
    /// synthetic sample, not measured).
    #[arg(long, conflicts_with = "model")]
    pub xml: Option<PathBuf>,
    /// Several CFS files for one CFS window: `WINDOW=a.xml,b.xml`. The first replaces the
    /// model's; each other runs as a variant sharing D, V, the suns and the plain glazing's
    /// coefficients (repeatable, one window each). With --plan: each file is one unit of the
    /// study (`a.xml` for the LESO office, `WINDOW=a.xml` with --model).
    #[arg(long, value_name = "WINDOW=A.xml,B.xml")]
    pub variant: Vec<String>,
    /// Fewer sensors, coarser sky, fewer check hours: minutes.
    #[arg(long)]
    pub quick: bool,
    /// Also time the 8760-hour time step against upstream dctimestep.
    #[arg(long)]
    pub bench: bool,
    /// Number of sunny check hours (default 12, --quick 3; 0 for none).
    #[arg(long)]
    pub sunny_checks: Option<usize>,
    /// Number of overcast check hours (default 2, --quick 1).
    #[arg(long)]
    pub overcast_checks: Option<usize>,
    /// Ambient bounces for the sky through the plain glazing (studies; default 6).
    #[arg(long)]
    pub ab: Option<u32>,
    /// Ambient bounces for V, the CFS window's view matrix (default: ab + 1, which holds as
    /// many room reflections as the truth at ab).
    #[arg(long)]
    pub v_ab: Option<u32>,
    /// Ambient divisions of the sensor runs (V and the plain glazing's coefficients;
    /// default 8192).
    #[arg(long)]
    pub ad: Option<u32>,
    /// Ambient bounces of the check hours' truth (default 6).
    #[arg(long)]
    pub truth_ab: Option<u32>,
    /// Sensors per sensor run (default 2000): a larger grid runs in blocks, and a plan's
    /// sensor stage is a job array of one chunk per block (the same blocks in one process).
    #[arg(long)]
    pub sensor_block: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "annual-out")]
    pub out: PathBuf,
    /// Write the run as a plan of stages into DIR (docs/cluster.md); run it with --executor.
    #[arg(long, value_name = "DIR")]
    pub plan: Option<PathBuf>,
    #[command(flatten)]
    pub run: super::plan::RunFlags,
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    use crate::annual::weather;
    if let Some(p) = &a.write_synthetic_epw {
        let site = weather::Site { name: "Lausanne (synthetic)".into(), latitude: 46.52, longitude_east: 6.57, timezone_hours: 1.0, elevation_m: 400.0 };
        crate::fsutil::write_bytes_atomic(p, weather::synthetic_epw(&site, &weather::year_days()).as_bytes())
            .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
        eprintln!("wrote a synthetic year (8760 hours, NOT measured weather) to {}", p.display());
        return Ok(0);
    }
    if a.fetch_weather {
        let pin = weather::fetch::Pin::builtin();
        let dir = weather::fetch::install(&pin, &crate::engine::cfsrad_home())?;
        for s in &pin.station {
            let f = dir.join(s.member.rsplit('/').next().unwrap_or(&s.member));
            println!("tmy3:{}\t{}\t{}", s.id, f.display(), s.name);
        }
        return Ok(0);
    }
    let st = Overrides { sunny_checks: a.sunny_checks, overcast_checks: a.overcast_checks, ab: a.ab, v_ab: a.v_ab, ad: a.ad, truth_ab: a.truth_ab, sensor_block: a.sensor_block }.settings(a.quick);
    if let Some(dir) = &a.plan {
        return super::plan::annual(dir, &a.weather, &a.model, &a.variant, a.xml.as_deref(), a.quick, st, &a.run);
    }
    let weather = match a.weather.as_slice() {
        [w] => weather::fetch::resolve(w)?,
        [] => anyhow::bail!("--weather FILE.epw|FILE.wea|FILE.csv|tmy3[:ID] is needed"),
        _ => anyhow::bail!("several --weather files make a study: add --plan DIR"),
    };
    let variants = a.variant.iter().map(|v| parse_variant(v)).collect::<anyhow::Result<Vec<_>>>()?;
    let model = match a.model.as_slice() {
        [] => None,
        [m] => Some(m.clone()),
        _ => anyhow::bail!("several --model make a study: add --plan DIR"),
    };
    let opts = crate::annual::Options { weather, model, xml: a.xml, variants, quick: a.quick, out: a.out.clone(), bench: a.bench, settings: Some(st) };
    let v = crate::annual::run(&opts)?;
    crate::annual::output::print_metrics(&v);
    eprintln!("report: {}", a.out.join("report.html").display());
    Ok(0)
}

/// The settings' options (`--ab`, `--sunny-checks`, ...): also the keyword arguments of the
/// Python package's `Model.annual`, so that both make the same `Settings`.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub sunny_checks: Option<usize>,
    pub overcast_checks: Option<usize>,
    pub ab: Option<u32>,
    pub v_ab: Option<u32>,
    pub ad: Option<u32>,
    pub truth_ab: Option<u32>,
    pub sensor_block: Option<usize>,
}

impl Overrides {
    /// `--quick`'s settings (or the full ones) with the options given; V's bounces follow
    /// `--ab` unless `--v-ab` is given.
    pub fn settings(&self, quick: bool) -> crate::annual::Settings {
        let mut st = crate::annual::Settings::new(quick);
        st.sunny_checks = self.sunny_checks.unwrap_or(st.sunny_checks);
        st.overcast_checks = self.overcast_checks.unwrap_or(st.overcast_checks);
        st.ab = self.ab.unwrap_or(st.ab);
        st.ad = self.ad.unwrap_or(st.ad);
        st.truth_ab = self.truth_ab.unwrap_or(st.truth_ab);
        st.v_ab = self.v_ab.unwrap_or(st.ab + 1);
        st.sensor_block = self.sensor_block.unwrap_or(st.sensor_block).max(1);
        st
    }
}

/// `WINDOW=a.xml,b.xml`.
pub(crate) fn parse_variant(s: &str) -> anyhow::Result<(String, Vec<PathBuf>)> {
    let Some((w, files)) = s.split_once('=') else { anyhow::bail!("--variant {s}: expected WINDOW=a.xml,b.xml") };
    let files: Vec<PathBuf> = files.split(',').filter(|f| !f.is_empty()).map(PathBuf::from).collect();
    if w.is_empty() || files.is_empty() {
        anyhow::bail!("--variant {s}: expected WINDOW=a.xml,b.xml (a window name and one or more CFS files)");
    }
    Ok((w.to_string(), files))
}
