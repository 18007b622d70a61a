//! A study as a plan of stages, run here and on a one-node Slurm cluster started by the test
//! (tests/cluster/start.sh: slurm-wlm + munge, a generated slurm.conf in a temp dir), stopped
//! by its pid files at the end, even on failure. Without sbatch the Slurm test fails in CI
//! (CI=true) and is skipped elsewhere with a message.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use cfsrad::annual::weather::{self, Site};
use cfsrad::cluster::plan::{Cost, Plan, Work};

const EXE: &str = env!("CARGO_BIN_EXE_cfsrad");

struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(script("stop.sh")).arg(self.dir.path()).status();
    }
}

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cluster").join(name)
}

fn cluster() -> Option<Cluster> {
    if Command::new("sbatch").arg("--version").output().is_err() {
        assert!(std::env::var("CI").as_deref() != Ok("true"), "CI: sbatch is missing (.ci/run installs slurm-wlm and munge)");
        eprintln!("SKIPPED: Slurm is not installed (apt-get install slurm-wlm munge)");
        return None;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(script("start.sh")).arg(dir.path()).output().unwrap();
    let c = Cluster { dir, conf: PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()) };
    assert!(out.status.success(), "start.sh: {}", String::from_utf8_lossy(&out.stderr));
    Some(c)
}

fn cfsrad(args: &[&str], conf: Option<&Path>) -> Output {
    let mut c = Command::new(EXE);
    c.args(args);
    if let Some(p) = conf {
        c.env("SLURM_CONF", p);
    }
    c.output().unwrap()
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "exit {:?}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
    o
}

fn run_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap()
}

fn one_day(dir: &Path, name: &str, day: (u32, u32)) -> PathBuf {
    let site = Site { name: "Lausanne (synthetic)".into(), latitude: 46.52, longitude_east: 6.57, timezone_hours: 1.0, elevation_m: 400.0 };
    let p = dir.join(name);
    std::fs::write(&p, weather::synthetic_epw(&site, &[day])).unwrap();
    p
}

/// The small units' settings: a day of weather, no check hours; the LESO office's 55
/// sensors in blocks of 20 (the sensor stage is a job array of 3 chunks).
const SMALL: [&str; 13] = ["--quick", "--ab", "3", "--v-ab", "4", "--ad", "1024", "--sunny-checks", "0", "--overcast-checks", "0", "--sensor-block", "20"];

fn study(plan: &Path, weathers: &[&Path], variants: &[&Path]) -> Vec<String> {
    let mut a: Vec<String> = vec!["annual".into()];
    for w in weathers {
        a.extend(["--weather".into(), w.display().to_string()]);
    }
    for v in variants {
        a.extend(["--variant".into(), v.display().to_string()]);
    }
    a.extend(SMALL.iter().map(|s| s.to_string()));
    a.extend(["--plan".into(), plan.display().to_string()]);
    a
}

/// `cfsrad annual` in one process into `out`, `extra` its other options.
fn one_process(weather: &Path, out: &Path, extra: &[&str]) {
    let w = weather.display().to_string();
    let o = out.display().to_string();
    ok(cfsrad(&[&["annual", "--weather", &w, "--out", &o][..], &SMALL, extra].concat(), None));
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Every method's workplane.csv (the LESO office's grid) of `a` and `b`, byte for byte.
fn same_csv(a: &Path, b: &Path) {
    for m in cfsrad::annual::METHODS {
        let f = Path::new(m).join("workplane.csv");
        let (x, y) = (std::fs::read(a.join(&f)), std::fs::read(b.join(&f)));
        let first = match (&x, &y) {
            (Ok(x), Ok(y)) => String::from_utf8_lossy(x).lines().zip(String::from_utf8_lossy(y).lines()).enumerate().find(|(_, (p, q))| p != q).map(|(k, (p, q))| {
                let d: Vec<String> = p.split(',').zip(q.split(',')).enumerate().filter(|(_, (u, v))| u != v).map(|(c, (u, v))| format!("column {c}: {u} | {v}")).collect();
                format!("line {}: {}", k + 1, d.join(", "))
            }),
            _ => None,
        };
        assert!(x.is_ok() && x.as_ref().ok() == y.as_ref().ok(), "{} differs between {} and {}: {first:?}", f.display(), a.display(), b.display());
    }
}

/// Every unit's workplane.csv, byte for byte, and the study's table.
fn same_results(a: &Path, b: &Path) {
    let mut n = 0;
    for u in std::fs::read_dir(a.join("units")).unwrap() {
        let u = Path::new("units").join(u.unwrap().file_name());
        same_csv(&a.join(&u), &b.join(&u));
        n += 1;
    }
    assert_eq!(n, 2, "two units");
    assert_eq!(std::fs::read(a.join("study.csv")).unwrap(), std::fs::read(b.join("study.csv")).unwrap());
}

fn plan_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap()
}

/// The plan's stages whose names start with `prefix`, with their chunks.
fn stages_named(dir: &Path, prefix: &str) -> Vec<(String, u64)> {
    let p = plan_json(dir);
    p["stages"].as_array().unwrap().iter().filter(|s| s["name"].as_str().unwrap().starts_with(prefix)).map(|s| (s["name"].as_str().unwrap().to_string(), s["chunks"].as_u64().unwrap())).collect()
}

fn wait_running(conf: &Path, id: &str) {
    let t0 = Instant::now();
    loop {
        let o = Command::new("squeue").args(["-h", "-j", id, "-o", "%T"]).env("SLURM_CONF", conf).output().unwrap();
        if String::from_utf8_lossy(&o.stdout).lines().any(|l| l.trim() == "RUNNING") {
            return;
        }
        assert!(t0.elapsed() < Duration::from_secs(300), "job {id} never ran");
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The staged plan, run here, against the one-process `cfsrad annual`: the same bytes, for
/// the first CFS and for a variant sharing its group's stages; those ran once.
#[test]
fn a_staged_unit_gives_the_one_process_bytes() {
    let d = tempfile::tempdir().unwrap();
    let w1 = one_day(d.path(), "spring.epw", (3, 21));
    let one = d.path().join("one");
    one_process(&w1, &one, &[]);
    let (good, good2) = (d.path().join("good.xml"), d.path().join("good2.xml"));
    std::fs::copy(one.join("scene/upper.xml"), &good).unwrap();
    std::fs::copy(&good, &good2).unwrap();
    // One process, good2 as a variant of good (it shares D, V, the suns).
    let onev = d.path().join("onev");
    one_process(&w1, &onev, &["--variant", &format!("upper={},{}", good.display(), good2.display())]);
    let p = d.path().join("plan");
    ok(cfsrad(&[strs(&study(&p, &[&w1], &[&good, &good2])), vec!["--executor", "local"]].concat(), None));
    same_csv(&onev, &p.join("units/leso-spring-good"));
    same_csv(&onev.join("variants/upper-good2"), &p.join("units/leso-spring-good2"));
    // The two variants share one group: its stages are in the plan once, ran once.
    assert_eq!(stages_named(&p, "skies-"), vec![("skies-leso-spring".to_string(), 1)]);
    assert_eq!(stages_named(&p, "sensors-"), vec![("sensors-leso-spring".to_string(), 3)]);
    assert_eq!(stages_named(&p, "window-"), vec![("window-leso-spring-upper".to_string(), 1)]);
    assert_eq!(stages_named(&p, "unit-").len(), 2);
    let stamps: Vec<String> = std::fs::read_dir(p.join("stamps")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(stamps.len(), 8, "skies, 3 sensor chunks, window, 2 units, summary: {stamps:?}");
    assert_eq!(run_json(&p)["ran"], 8);
    // The matrices between the stages are Radiance binary matrices.
    let v = std::fs::read(p.join("groups/leso-spring/sensors/1/v0.mtx")).unwrap();
    assert!(v.starts_with(b"#?RADIANCE\nNROWS=20\nNCOLS=") && v.windows(13).any(|w| w == b"FORMAT=float\n"));
}

/// The check hours' truth as a stage of its own (a job array, one chunk per hour asked)
/// gives the one-process run's check hours exactly; a chunk the weather has no hour for
/// writes an empty matrix.
#[test]
fn check_hours_run_as_their_own_stages() {
    let d = tempfile::tempdir().unwrap();
    let w = one_day(d.path(), "spring.epw", (3, 21)).display().to_string();
    let set = ["--quick", "--ab", "3", "--v-ab", "4", "--ad", "1024", "--sunny-checks", "2", "--overcast-checks", "1", "--truth-ab", "1", "--sensor-block", "20"];
    let one = d.path().join("one");
    ok(cfsrad(&[&["annual", "--weather", &w, "--out", &one.display().to_string()][..], &set].concat(), None));
    let p = d.path().join("plan");
    ok(cfsrad(&[&["annual", "--weather", &w, "--plan", &p.display().to_string(), "--executor", "local"][..], &set].concat(), None));
    let truth = stages_named(&p, "truth-");
    assert_eq!(truth.len(), 1, "one truth stage: {truth:?}");
    assert_eq!(truth[0].1, 3, "one chunk per check hour asked");
    let unit = std::fs::read_dir(p.join("units")).unwrap().next().unwrap().unwrap().path();
    let checks = |dir: &Path| -> serde_json::Value {
        let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("annual.json")).unwrap()).unwrap();
        j["check_hours"].clone()
    };
    let (a, b) = (checks(&one), checks(&unit));
    let n = a.as_array().map_or(0, |v| v.len());
    assert!((1..3).contains(&n), "the day gives fewer check hours than asked (1 or 2): {n}");
    assert_eq!(a, b, "the staged check hours differ from the one-process run's");
    // The unit read its truth stage's files; it traced nothing itself.
    assert!(one.join("work/truth").is_dir() && !unit.join("work/truth").exists(), "the unit stage traced the check hours again");
    let group = std::fs::read_dir(p.join("groups")).unwrap().next().unwrap().unwrap().path();
    let empty = std::fs::read(group.join("truth").join(unit.file_name().unwrap()).join("2.mtx"));
    assert!(empty.is_ok_and(|e| e.starts_with(b"#?RADIANCE\nNROWS=0\n")), "chunk 2 has no hour: an empty matrix");
    same_csv(&one, &unit);
}

/// Slurm against local and the one-process run, a stage cancelled and resumed, a bad CFS
/// variant: one cluster for all.
#[test]
fn study_on_a_one_node_slurm_cluster() {
    let Some(cl) = cluster() else { return };
    let conf = Some(cl.conf.as_path());
    let d = tempfile::tempdir().unwrap();
    let (w1, w2) = (one_day(d.path(), "spring.epw", (3, 21)), one_day(d.path(), "summer.epw", (6, 21)));

    // Local and Slurm: the same files, and the one-process run's.
    let (local, slurm) = (d.path().join("local"), d.path().join("slurm"));
    ok(cfsrad(&[strs(&study(&local, &[&w1, &w2], &[])), vec!["--executor", "local"]].concat(), None));
    ok(cfsrad(&[strs(&study(&slurm, &[&w1, &w2], &[])), vec!["--executor", "slurm", "--poll", "0.5"]].concat(), conf));
    same_results(&local, &slurm);
    let one = d.path().join("one");
    one_process(&w1, &one, &[]);
    same_csv(&one, &slurm.join("units/leso-spring-demo"));
    let stamp: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(slurm.join("stamps/unit-leso-spring-demo.json")).unwrap()).unwrap();
    assert!(stamp["job"].as_str().unwrap().parse::<u64>().is_ok(), "ran as a Slurm job: {stamp}");
    let chunk: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(slurm.join("stamps/sensors-leso-spring.2.json")).unwrap()).unwrap();
    assert!(chunk["job"].as_str().unwrap().ends_with("_2"), "sensor block 2 as array task 2: {chunk}");
    ok(cfsrad(&["plan", "run", slurm.to_str().unwrap(), "--executor", "slurm", "--resume"], conf));
    assert_eq!((run_json(&slurm)["ran"].as_u64(), run_json(&slurm)["skipped"].as_u64()), (Some(0), Some(13)));

    // A window stage cancelled mid-run is reported; --resume redoes it, the unit waiting for
    // it and the summary only.
    let killed = d.path().join("killed");
    ok(cfsrad(&strs(&study(&killed, &[&w1, &w2], &[])), None));
    let child = Command::new(EXE).args(["plan", "run", killed.to_str().unwrap(), "--executor", "slurm", "--poll", "0.5"]).env("SLURM_CONF", &cl.conf).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let jobs = killed.join("jobs.json");
    let t0 = Instant::now();
    while !jobs.exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no jobs.json");
        std::thread::sleep(Duration::from_millis(100));
    }
    let ids: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&jobs).unwrap()).unwrap();
    let victim = ids["window-leso-spring-upper"].as_str().unwrap().to_string();
    wait_running(&cl.conf, &victim);
    assert!(Command::new("scancel").arg(&victim).env("SLURM_CONF", &cl.conf).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a cancelled job must fail the run: {err}");
    assert!(err.contains("window-leso-spring-upper") && err.contains("CANCELLED"), "{err}");
    let r = run_json(&killed);
    assert_eq!(r["failed"], serde_json::json!(["window-leso-spring-upper"]), "{r}");
    assert_eq!(r["blocked"], serde_json::json!(["unit-leso-spring-demo", "summary"]), "{r}");
    let kept = ["unit-leso-summer-demo", "skies-leso-spring", "sensors-leso-spring.0"].map(|t| std::fs::read(killed.join(format!("stamps/{t}.json"))).unwrap());
    ok(cfsrad(&["plan", "run", killed.to_str().unwrap(), "--executor", "slurm", "--resume", "--poll", "0.5"], conf));
    let r = run_json(&killed);
    assert_eq!((r["ran"].as_u64(), r["skipped"].as_u64()), (Some(3), Some(10)), "{r}");
    let again = ["unit-leso-summer-demo", "skies-leso-spring", "sensors-leso-spring.0"].map(|t| std::fs::read(killed.join(format!("stamps/{t}.json"))).unwrap());
    assert!(kept == again, "a finished stage was redone");
    same_results(&local, &killed);

    // A bad CFS file in one variant fails that variant's unit with its message; the other
    // variant's outputs remain. The good variant is the demo's sample the first run wrote.
    let good = d.path().join("good.xml");
    std::fs::copy(local.join("units/leso-spring-demo/scene/upper.xml"), &good).unwrap();
    let bad = d.path().join("broken.xml");
    std::fs::write(&bad, "<WindowElement><Optical>").unwrap();
    let failing = d.path().join("failing");
    let o = cfsrad(&[strs(&study(&failing, &[&w1], &[&good, &bad])), vec!["--executor", "slurm", "--poll", "0.5"]].concat(), conf);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("unit-leso-spring-broken") && err.contains("broken.xml"), "{err}");
    // Against the one-process run of the same file: the demo's sample written as XML and read
    // back is not the in-memory sample to the last bit (a printed value can move by 0.1 lx).
    let one_good = d.path().join("one-good");
    one_process(&w1, &one_good, &["--xml", &good.display().to_string()]);
    same_csv(&one_good, &failing.join("units/leso-spring-good"));
    assert!(failing.join("units/leso-spring-good/annual.json").is_file());
    assert!(!failing.join("units/leso-spring-broken/annual.json").exists());
    assert!(!failing.join("study.csv").exists(), "a summary of a failed study");
    let r = run_json(&failing);
    assert_eq!((r["ran"].as_u64(), r["failed"].clone()), (Some(6), serde_json::json!(["unit-leso-spring-broken"])), "{r}");
}

/// A plan of command stages: an array of chunks and a stage that waits for all of them.
fn chunk_plan(dir: &Path) -> Plan {
    let mut p = Plan::new(dir).unwrap();
    p.exe = PathBuf::from(EXE);
    let cost = Cost { cpu_s: 1.0, mem_mb: 50, threads: 1 };
    let part = Work::Command { program: vec!["sh".into(), "-c".into(), "echo part $CFSRAD_CHUNK > part$CFSRAD_CHUNK.txt".into()] };
    p.push("parts", part, vec![], vec!["part{chunk}.txt".into()], vec![], cost);
    p.stages[0].chunks = 3;
    let join = Work::Command { program: vec!["sh".into(), "-c".into(), "cat part0.txt part1.txt part2.txt > all.txt".into()] };
    p.push("join", join, vec!["part0.txt".into(), "part1.txt".into(), "part2.txt".into()], vec!["all.txt".into()], vec!["parts".into()], cost);
    p.write().unwrap();
    p
}

#[test]
fn chunks_resume_and_force_here_and_as_a_job_array() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("local");
    chunk_plan(&dir);
    let run = |extra: &[&str], conf: Option<&Path>, dir: &Path| ok(cfsrad(&[&["plan", "run", dir.to_str().unwrap(), "--poll", "0.5"][..], extra].concat(), conf));
    run(&[], None, &dir);
    assert_eq!(std::fs::read_to_string(dir.join("all.txt")).unwrap(), "part 0\npart 1\npart 2\n");
    assert_eq!(run_json(&dir)["ran"], 4);
    // Ran before: neither flag is an error (no silent reuse, no silent rerun).
    let o = cfsrad(&["plan", "run", dir.to_str().unwrap()], None);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--resume"));
    // One chunk's output gone: that chunk and the stage waiting for it run again.
    std::fs::remove_file(dir.join("part1.txt")).unwrap();
    run(&["--resume"], None, &dir);
    assert_eq!((run_json(&dir)["ran"].as_u64(), run_json(&dir)["skipped"].as_u64()), (Some(2), Some(2)));
    // An input changed: the stage that reads it runs again.
    std::fs::write(dir.join("part2.txt"), "changed\n").unwrap();
    run(&["--resume"], None, &dir);
    assert_eq!((run_json(&dir)["ran"].as_u64(), run_json(&dir)["skipped"].as_u64()), (Some(1), Some(3)));
    assert_eq!(std::fs::read_to_string(dir.join("all.txt")).unwrap(), "part 0\npart 1\nchanged\n");
    run(&["--force"], None, &dir);
    assert_eq!(run_json(&dir)["ran"], 4);

    let Some(cl) = cluster() else { return };
    let dir = d.path().join("slurm");
    chunk_plan(&dir);
    run(&["--executor", "slurm"], Some(&cl.conf), &dir);
    assert_eq!(std::fs::read_to_string(dir.join("all.txt")).unwrap(), "part 0\npart 1\npart 2\n");
    let st: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("stamps/parts.2.json")).unwrap()).unwrap();
    assert!(st["job"].as_str().unwrap().ends_with("_2"), "chunk 2 as array task 2: {st}");
}

#[test]
fn bad_plans_say_where_and_what() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("plan.json");
    std::fs::write(&f, "{\"format\": \"cfsrad-plan/1\",\n \"stages\": 3}\n").unwrap();
    let o = cfsrad(&["plan", "run", d.path().to_str().unwrap()], None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("plan.json:2:"), "{err}");
    let mut p = chunk_plan(&d.path().join("cycle"));
    p.stages[0].after = vec!["join".into()];
    let e = p.write().unwrap_err();
    assert!(format!("{e}").contains("depends on itself"), "{e}");
    let o = cfsrad(&["stage", "run", d.path().join("cycle").to_str().unwrap(), "nope"], None);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no stage named \"nope\""));
}

/// `--model` repeated: every model × weather × variant, a group of stages per (model,
/// weather); a variant naming a window one model lacks is an error before anything runs.
#[test]
fn several_models_make_one_study() {
    let d = tempfile::tempdir().unwrap();
    let w1 = one_day(d.path(), "spring.epw", (3, 21));
    let sample = cfsrad::annual::cfs::demo_sample(d.path()).unwrap();
    let (good, good2) = (d.path().join("good.xml"), d.path().join("good2.xml"));
    std::fs::copy(&sample.xml, &good).unwrap();
    std::fs::copy(&good, &good2).unwrap();
    let (a, b) = (d.path().join("office_a"), d.path().join("office_b"));
    for m in [&a, &b] {
        cfsrad::model::leso::write(m, &good).unwrap();
    }
    let p = d.path().join("plan");
    let models = |b: &Path| vec!["--model".to_string(), a.display().to_string(), "--model".into(), b.display().to_string()];
    let variant = format!("upper={},{}", good.display(), good2.display());
    let mut args = study(&p, &[&w1], &[]);
    args.extend(models(&b));
    args.extend(["--variant".into(), variant.clone(), "--executor".into(), "local".into()]);
    ok(cfsrad(&strs(&args), None));
    for m in ["office_a", "office_b"] {
        assert_eq!(stages_named(&p, &format!("skies-{m}-")).len(), 1, "one group per (model, weather)");
        assert_eq!(stages_named(&p, &format!("unit-{m}-")).len(), 2, "two variants");
    }
    // The same room in two folders: the same bytes, for the first CFS and the variant.
    for v in ["good", "good2"] {
        same_csv(&p.join(format!("units/office_a-spring-{v}")), &p.join(format!("units/office_b-spring-{v}")));
    }
    // A model without the variant's window.
    let toml = b.join("cfsrad.toml");
    std::fs::write(&toml, std::fs::read_to_string(&toml).unwrap().replace("name = \"upper\"", "name = \"top\"")).unwrap();
    let mut args = study(&d.path().join("bad"), &[&w1], &[]);
    args.extend(models(&b));
    args.extend(["--variant".into(), variant]);
    let o = cfsrad(&strs(&args), None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("office_b") && err.contains("no CFS window 'upper'"), "{err}");
    assert!(!d.path().join("bad/plan.json").exists());
}
