//! A study as a plan: one stage per independent unit (one (model, weather, CFS variant)
//! year, what `cfsrad annual` does) and a summary stage gathering their metrics.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::{Deserialize, Serialize};
use serde_json::json;

use super::plan::{Cost, Plan, Work};
use crate::annual::{METHODS, Settings};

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
    /// `annual::Settings`, as the unit runs them.
    pub settings: Settings,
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
    // A model's cfsrad.toml is named by its folder.
    let p = p.map(|p| if p.file_name().is_some_and(|f| f == "cfsrad.toml") { p.parent().unwrap_or(p) } else { p });
    let s = p.and_then(|p| p.file_stem()).map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| none.into());
    let s: String = s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if s.is_empty() { none.into() } else { s }
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    p.canonicalize().with_context(|| format!("{}: cannot read it", p.display()))
}

/// What the plan needs of a model: its sensor count, grid names and CFS window names.
struct ModelInfo {
    sensors: usize,
    grids: Vec<String>,
    windows: Vec<String>,
}

/// The model's sizes (the LESO office's without one): its stages are laid out from them.
fn model_info(model: Option<&Path>, xml: Option<&Path>) -> anyhow::Result<ModelInfo> {
    let m = match model {
        Some(m) => crate::model::Model::load(m)?,
        None => {
            // The office's layout, written beside a CFS file (loading it reads the file).
            let t = tempfile::tempdir()?;
            let xml = match xml {
                Some(x) => x.to_path_buf(),
                None => crate::annual::cfs::demo_sample(t.path())?.xml,
            };
            crate::model::leso::write(&t.path().join("leso"), &xml)?
        }
    };
    let windows: Vec<String> = m.cfs_windows().map(|w| w.name.clone()).collect();
    if windows.is_empty() {
        anyhow::bail!("{}: the model has no CFS window (a [[window]] with bsdf = \"...\")", m.path.display());
    }
    Ok(ModelInfo { sensors: m.all_sensors().0.len(), grids: m.grids.iter().map(|g| g.name.clone()).collect(), windows })
}

fn hours_of(weather: &Path) -> usize {
    crate::annual::weather::read(weather).map(|w| w.hours.len()).unwrap_or(8760)
}

/// The study's (model, weather, variant) lists, absolute.
type Axes = (Vec<Option<PathBuf>>, Vec<PathBuf>, Vec<Option<(Option<String>, PathBuf)>>);

fn axes(spec: &Spec) -> anyhow::Result<Axes> {
    if spec.weathers.is_empty() {
        anyhow::bail!("a study needs at least one --weather");
    }
    let models = if spec.models.is_empty() { vec![None] } else { spec.models.iter().map(|m| absolute(m).map(Some)).collect::<anyhow::Result<_>>()? };
    let variants = if spec.variants.is_empty() { vec![None] } else { spec.variants.iter().map(|(w, v)| absolute(v).map(|v| Some((w.clone(), v)))).collect::<anyhow::Result<_>>()? };
    let weathers = spec.weathers.iter().map(|w| absolute(w)).collect::<anyhow::Result<_>>()?;
    Ok((models, weathers, variants))
}

/// The plan of a study, written into `dir` (not run): per (model, weather) its shared
/// stages, per variant its unit stage, and the summary.
pub fn build(spec: &Spec, dir: &Path) -> anyhow::Result<Plan> {
    let (models, weathers, variants) = axes(spec)?;
    let mut plan = Plan::new(dir)?;
    let mut refs: Vec<UnitRef> = Vec::new();
    for m in &models {
        let leso_xml = variants.iter().flatten().map(|v| v.1.as_path()).find(|p| p.is_file());
        let info = model_info(m.as_deref(), leso_xml)?;
        let mut ms = stem(m.as_deref(), "leso");
        if refs.iter().any(|r| r.model == ms) {
            ms = format!("{ms}{}", refs.len());
        }
        for w in &weathers {
            let ws = stem(Some(w), "weather");
            let (mut works, mut group) = (Vec::new(), Vec::<UnitRef>::new());
            for v in &variants {
                let (window, v) = (v.as_ref().and_then(|x| x.0.clone()), v.as_ref().map(|x| x.1.clone()));
                if let (Some(win), Some(_)) = (&window, m)
                    && !info.windows.contains(win)
                {
                    // Not run with the model's own CFS instead: its rows in study.csv
                    // would read as the variant's.
                    anyhow::bail!("--variant {win}=...: the model {} has no CFS window '{win}' (its CFS windows: {}); every model of a study needs the windows its variants name", m.as_deref().unwrap_or(Path::new("?")).display(), info.windows.join(", "));
                }
                let vs = stem(v.as_deref(), "demo");
                let mut name = format!("{ms}-{ws}-{vs}");
                if refs.iter().chain(&group).any(|u| u.name == format!("unit-{name}")) {
                    name = format!("{name}-{}", refs.len() + group.len());
                }
                let out = PathBuf::from("units").join(&name);
                works.push(UnitWork { model: m.clone(), weather: w.clone(), xml: v, window, quick: spec.quick, settings: spec.settings.clone(), out: out.clone() });
                group.push(UnitRef { name: format!("unit-{name}"), model: ms.clone(), weather: ws.clone(), variant: vs, out });
            }
            let g = super::group::Group { name: format!("{ms}-{ws}"), grids: info.grids.clone(), windows: info.windows.clone(), sensors: info.sensors, hours: hours_of(w) };
            super::group::push(&mut plan, &g, &works, &group)?;
            refs.extend(group);
        }
    }
    let inputs = refs.iter().map(|u| u.out.join("annual.json")).collect();
    let after = refs.iter().map(|u| u.name.clone()).collect();
    plan.push("summary", Work::Summary(SummaryWork { units: refs }), inputs, vec!["study.json".into(), "study.csv".into()], after, Cost { cpu_s: 1.0, mem_mb: 100, threads: 1 });
    plan.write()?;
    Ok(plan)
}

/// The `cfsrad annual` line doing a unit's work alone.
pub(crate) fn equivalent(u: &UnitWork, dir: &Path) -> String {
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

/// A unit's year in one stage, as `cfsrad annual` runs it (kind `annual`: plans written
/// before the unit was cut into stages).
pub fn run_unit(plan: &Plan, u: &UnitWork) -> anyhow::Result<()> {
    let v = crate::annual::run(&super::staged::options(u, plan.path(&u.out)))?;
    crate::annual::output::print_metrics(&v);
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
