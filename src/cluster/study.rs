//! A study as a plan: one stage per independent unit (one (model, weather, CFS variant)
//! year, what `cfsrad annual` does) and a summary stage gathering their metrics.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::{Deserialize, Serialize};
use serde_json::json;

use super::plan::{Cost, Plan, Work};
use crate::annual::{METHODS, Settings};

/// `annual::Settings` as the plan stores it (read back by `stage run`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct UnitSettings {
    pub mf: u32,
    pub ab: u32,
    pub v_ab: u32,
    pub ad: u32,
    pub d_rays: usize,
    pub sunny_checks: usize,
    pub overcast_checks: usize,
    pub truth_samples: u32,
    pub truth_ab: u32,
    pub truth_ad: u32,
}

impl From<&Settings> for UnitSettings {
    fn from(s: &Settings) -> Self {
        UnitSettings { mf: s.mf, ab: s.ab, v_ab: s.v_ab, ad: s.ad, d_rays: s.d_rays, sunny_checks: s.sunny_checks, overcast_checks: s.overcast_checks, truth_samples: s.truth_samples, truth_ab: s.truth_ab, truth_ad: s.truth_ad }
    }
}

impl From<&UnitSettings> for Settings {
    fn from(s: &UnitSettings) -> Self {
        Settings { mf: s.mf, ab: s.ab, v_ab: s.v_ab, ad: s.ad, d_rays: s.d_rays, sunny_checks: s.sunny_checks, overcast_checks: s.overcast_checks, truth_samples: s.truth_samples, truth_ab: s.truth_ab, truth_ad: s.truth_ad }
    }
}

/// One unit: a year of one weather file through one CFS variant.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct UnitWork {
    /// The model (None: the built-in LESO office).
    pub model: Option<PathBuf>,
    pub weather: PathBuf,
    /// The CFS variant (None: the model's own, or the demo's synthetic sample).
    pub xml: Option<PathBuf>,
    /// With a model: the CFS window the variant is for.
    #[serde(default)]
    pub window: Option<String>,
    pub quick: bool,
    pub settings: UnitSettings,
    /// The unit's output folder, relative to the plan's.
    pub out: PathBuf,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SummaryWork {
    pub units: Vec<UnitRef>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct UnitRef {
    pub name: String,
    pub model: String,
    pub weather: String,
    pub variant: String,
    pub out: PathBuf,
}

/// What the study varies: every model × weather × variant is one unit.
#[derive(Debug, Clone)]
pub struct Spec {
    pub models: Vec<PathBuf>,
    pub weathers: Vec<PathBuf>,
    /// CFS files, each for a window of the models (None: the LESO office's one).
    pub variants: Vec<(Option<String>, PathBuf)>,
    pub quick: bool,
    pub settings: Settings,
}

fn stem(p: Option<&Path>, none: &str) -> String {
    let s = p.and_then(|p| p.file_stem()).map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| none.into());
    let s: String = s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if s.is_empty() { none.into() } else { s }
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    p.canonicalize().with_context(|| format!("{}: cannot read it", p.display()))
}

/// CPU seconds and memory of one unit, from its size: measured on the LESO office here
/// (docs/cluster.md: a quick unit of 24 h and 40 sensors took 6 s of CPU); the constant
/// part (matrices, check hours) dominates short years.
pub fn unit_cost(st: &Settings, sensors: usize, hours: usize, quick: bool) -> Cost {
    let sensors = sensors as f64;
    let checks = (st.sunny_checks + st.overcast_checks) as f64;
    let base = if quick { 10.0 } else { 120.0 } * (st.ad as f64 / 1024.0).max(1.0).sqrt();
    let cpu_s = base + checks * if quick { 20.0 } else { 200.0 } + 2e-5 * sensors * hours as f64;
    // The year's matrices: sensors × hours f32 for a dozen products, plus the engine.
    let mem_mb = 300 + (sensors * hours as f64 * 4.0 * 24.0 / 1e6) as u64;
    Cost { cpu_s, mem_mb, threads: 1 }
}

/// The model's sensor count and grid names (the LESO office's without one); a model that
/// does not load fails at its stage, with its own message.
fn grids_of(model: Option<&Path>) -> (usize, Vec<String>) {
    let m = match model {
        Some(m) => crate::model::Model::load(m),
        None => crate::model::Model::load(&crate::model::leso::source_dir().join("cfsrad.toml")),
    };
    m.map(|m| (m.all_sensors().0.len(), m.grids.iter().map(|g| g.name.clone()).collect())).unwrap_or((100, Vec::new()))
}

fn hours_of(weather: &Path) -> usize {
    crate::annual::weather::read(weather).map(|w| w.hours.len()).unwrap_or(8760)
}

/// The plan of a study, written into `dir` (not run).
pub fn build(spec: &Spec, dir: &Path) -> anyhow::Result<Plan> {
    if spec.weathers.is_empty() {
        anyhow::bail!("a study needs at least one --weather");
    }
    let mut plan = Plan::new(dir)?;
    let models: Vec<Option<PathBuf>> = if spec.models.is_empty() { vec![None] } else { spec.models.iter().map(|m| absolute(m).map(Some)).collect::<anyhow::Result<_>>()? };
    let variants: Vec<Option<(Option<String>, PathBuf)>> = if spec.variants.is_empty() { vec![None] } else { spec.variants.iter().map(|(w, v)| absolute(v).map(|v| Some((w.clone(), v)))).collect::<anyhow::Result<_>>()? };
    let weathers: Vec<PathBuf> = spec.weathers.iter().map(|w| absolute(w)).collect::<anyhow::Result<_>>()?;
    let mut units = Vec::new();
    for m in &models {
        let (sensors, grids) = grids_of(m.as_deref());
        for w in &weathers {
            let hours = hours_of(w);
            for v in &variants {
                let (window, v) = (v.as_ref().and_then(|x| x.0.clone()), v.as_ref().map(|x| x.1.clone()));
                let (ms, ws, vs) = (stem(m.as_deref(), "leso"), stem(Some(w), "weather"), stem(v.as_deref(), "demo"));
                let mut name = format!("{ms}-{ws}-{vs}");
                if units.iter().any(|u: &UnitRef| u.name == name) {
                    name = format!("{name}-{}", units.len());
                }
                let out = PathBuf::from("units").join(&name);
                let work = UnitWork { model: m.clone(), weather: w.clone(), xml: v.clone(), window, quick: spec.quick, settings: (&spec.settings).into(), out: out.clone() };
                let inputs: Vec<PathBuf> = [m.clone(), Some(w.clone()), v.clone()].into_iter().flatten().filter(|p| p.is_file()).collect();
                let mut outputs = vec![out.join("annual.json")];
                for k in METHODS {
                    outputs.extend(grids.iter().map(|g| out.join(k).join(format!("{g}.csv"))));
                }
                let stage = format!("unit-{name}");
                plan.push(&stage, Work::Annual(work.clone()), inputs, outputs, vec![], unit_cost(&spec.settings, sensors, hours, spec.quick));
                plan.stages.last_mut().unwrap().equivalent = Some(equivalent(&work, &plan.dir));
                units.push(UnitRef { name: stage, model: ms, weather: ws, variant: vs, out });
            }
        }
    }
    let inputs = units.iter().map(|u| u.out.join("annual.json")).collect();
    let after = units.iter().map(|u| u.name.clone()).collect();
    plan.push("summary", Work::Summary(SummaryWork { units }), inputs, vec!["study.json".into(), "study.csv".into()], after, Cost { cpu_s: 1.0, mem_mb: 100, threads: 1 });
    plan.write()?;
    Ok(plan)
}

/// The `cfsrad annual` line doing a unit's work alone.
fn equivalent(u: &UnitWork, dir: &Path) -> String {
    let s = &u.settings;
    let mut c = format!("cfsrad annual --weather {}", u.weather.display());
    if let Some(m) = &u.model {
        c += &format!(" --model {}", m.display());
    }
    match (&u.xml, &u.window) {
        (Some(x), Some(w)) => c += &format!(" --variant {w}={}", x.display()),
        (Some(x), None) => c += &format!(" --xml {}", x.display()),
        _ => {}
    }
    if u.quick {
        c += " --quick";
    }
    c += &format!(" --ab {} --v-ab {} --ad {} --truth-ab {} --sunny-checks {} --overcast-checks {} --out {}", s.ab, s.v_ab, s.ad, s.truth_ab, s.sunny_checks, s.overcast_checks, dir.join(&u.out).display());
    c
}

/// A unit's year, as `cfsrad annual` runs it.
pub fn run_unit(plan: &Plan, u: &UnitWork) -> anyhow::Result<()> {
    let out = plan.path(&u.out);
    // A model's variant names its window; the LESO office's replaces its one CFS.
    let (xml, variants) = match (&u.xml, &u.window) {
        (Some(x), Some(w)) => (None, vec![(w.clone(), vec![x.clone()])]),
        (x, _) => (x.clone(), vec![]),
    };
    let opts = crate::annual::Options { weather: u.weather.clone(), model: u.model.clone(), xml, variants, quick: u.quick, out, bench: false, settings: Some((&u.settings).into()) };
    let v = crate::annual::run(&opts)?;
    for m in METHODS {
        let r = &v["methods"][m];
        eprintln!("{m:>12}: DA {:.1} %  sDA {:.1} %  UDI {:.1} %  ASE {:.1} %", r["DA_mean"].as_f64().unwrap_or(0.0), r["sDA"].as_f64().unwrap_or(0.0), r["UDI_mean"].as_f64().unwrap_or(0.0), r["ASE"].as_f64().unwrap_or(0.0));
    }
    Ok(())
}

const METRICS: [&str; 4] = ["DA_mean", "sDA", "UDI_mean", "ASE"];

/// study.json (every unit's metrics per method) and study.csv (one row per unit × method).
pub fn run_summary(plan: &Plan, s: &SummaryWork) -> anyhow::Result<()> {
    let mut rows = Vec::new();
    let mut csv = format!("unit,model,weather,variant,method,hours,sensors,{}\n", METRICS.join(","));
    for u in &s.units {
        let f = plan.path(&u.out).join("annual.json");
        let text = std::fs::read_to_string(&f).with_context(|| format!("cannot read {}", f.display()))?;
        let j: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}:{}: {e}", f.display(), e.line()))?;
        let mut methods = serde_json::Map::new();
        for m in METHODS {
            let r = &j["methods"][m];
            let vals: Vec<f64> = METRICS.iter().map(|k| r[k].as_f64()).collect::<Option<_>>().ok_or_else(|| anyhow::anyhow!("{}: methods.{m} lacks a metric", f.display()))?;
            csv += &format!("{},{},{},{},{m},{},{}", u.name, u.model, u.weather, u.variant, j["hours"], j["sensors"]);
            for v in &vals {
                csv += &format!(",{v:.3}");
            }
            csv.push('\n');
            methods.insert(m.into(), METRICS.iter().zip(&vals).map(|(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<_, _>>().into());
        }
        rows.push(json!({ "unit": u.name, "model": u.model, "weather": u.weather, "variant": u.variant, "out": u.out, "hours": j["hours"], "sensors": j["sensors"], "methods": methods }));
    }
    let study = json!({ "plan": plan.dir.join(super::plan::PLAN_FILE), "units": rows });
    crate::fsutil::write_bytes_atomic(&plan.dir.join("study.json"), serde_json::to_string_pretty(&study)?.as_bytes())?;
    crate::fsutil::write_bytes_atomic(&plan.dir.join("study.csv"), csv.as_bytes())?;
    Ok(())
}
