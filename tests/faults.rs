//! Faults: a missing or broken engine, an unwritable or full output, a killed child, Ctrl-C.
//! Each run must end with a message and a non-zero exit, leave no partial output and no
//! temporary files, and leave no child process behind.
//!
//! The broken engines are fake `RADIANCE_ROOT`s whose `bin/rtrace` is a shell script.
//! Real runs (the killed rtrace, Ctrl-C) use the real engine on a one-window scene whose
//! BSDF has 5 patches and s = 2 000 000 rays per patch: far longer than the test waits
//! before it strikes, so the strike always lands mid-run.

use std::os::unix::fs::PermissionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const MKILLUM: &str = env!("CARGO_BIN_EXE_mkillum");
const CFSRAD: &str = env!("CARGO_BIN_EXE_cfsrad");
const B2R: &str = env!("CARGO_BIN_EXE_btdf2radiance");

/// A 5-patch basis (cap + 4), Lambertian τ = π·0.1·... : enough for a BSDF run.
const TINY_XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<WindowElement xmlns="http://windows.lbl.gov">
<Optical><Layer>
<Material><Name>tiny</Name><DeviceType>Other</DeviceType></Material>
<DataDefinition>
<IncidentDataStructure>Columns</IncidentDataStructure>
<AngleBasis><AngleBasisName>Tiny</AngleBasisName>
<AngleBasisBlock><Theta>0</Theta><nPhis>1</nPhis><ThetaBounds><LowerTheta>0</LowerTheta><UpperTheta>45</UpperTheta></ThetaBounds></AngleBasisBlock>
<AngleBasisBlock><Theta>67.5</Theta><nPhis>4</nPhis><ThetaBounds><LowerTheta>45</LowerTheta><UpperTheta>90</UpperTheta></ThetaBounds></AngleBasisBlock>
</AngleBasis>
</DataDefinition>
<WavelengthData><Wavelength unit="Integral">Visible</Wavelength>
<WavelengthDataBlock>
<WavelengthDataDirection>Transmission Front</WavelengthDataDirection>
<ColumnAngleBasis>Tiny</ColumnAngleBasis>
<RowAngleBasis>Tiny</RowAngleBasis>
<ScatteringData>
0.1 0.1 0.1 0.1 0.1
0.1 0.1 0.1 0.1 0.1
0.1 0.2 0.1 0.1 0.1
0.1 0.1 0.1 0.1 0.1
0.1 0.1 0.1 0.1 0.3
</ScatteringData>
</WavelengthDataBlock>
</WavelengthData>
</Layer></Optical>
</WindowElement>
"#;

/// A sky glow on the +Y side; the window's normal is −Y, so its exterior sees the sky.
const SKY: &str = "void glow sky_glow\n0\n0\n4 1 1 1 0\nsky_glow source sky\n0\n0\n4 0 1 0 180\n";

fn window_input(samples: u64, extra: &str) -> String {
    format!("#@mkillum d=tiny.xml s={samples} {extra}\nvoid polygon win\n0\n0\n12 0 0 1  1 0 1  1 0 2  0 0 2\n")
}

/// A working directory with the BSDF, the input and an octree, plus a private TMPDIR.
struct Work {
    _dir: tempfile::TempDir,
    cwd: PathBuf,
    tmp: PathBuf,
    inputs: Vec<String>,
}

impl Work {
    /// `real_octree`: make it with the real engine; otherwise a dummy file (enough for
    /// runs whose fake rtrace fails before the octree matters).
    fn new(samples: u64, extra: &str, real_octree: bool) -> Work {
        let dir = tempfile::tempdir().unwrap();
        let cwd = dir.path().join("work");
        let tmp = dir.path().join("tmp");
        std::fs::create_dir_all(&cwd).unwrap();
        std::fs::create_dir_all(&tmp).unwrap();
        std::fs::write(cwd.join("tiny.xml"), TINY_XML).unwrap();
        std::fs::write(cwd.join("sky.rad"), SKY).unwrap();
        std::fs::write(cwd.join("in.rad"), window_input(samples, extra)).unwrap();
        let oct = if real_octree {
            let e = cfsrad::engine::Engine::ensure().unwrap();
            let o = e.command("oconv").arg("sky.rad").current_dir(&cwd).output().unwrap();
            assert!(o.status.success(), "oconv: {}", String::from_utf8_lossy(&o.stderr));
            o.stdout
        } else {
            b"#?RADIANCE\nnot an octree\n".to_vec()
        };
        std::fs::write(cwd.join("scene.oct"), oct).unwrap();
        let inputs = names(&cwd);
        Work { _dir: dir, cwd, tmp, inputs }
    }

    fn mkillum(&self, args: &[&str]) -> Command {
        let mut c = Command::new(MKILLUM);
        c.args(args).arg("scene.oct").current_dir(&self.cwd).env("TMPDIR", &self.tmp);
        c.stdin(std::fs::File::open(self.cwd.join("in.rad")).unwrap());
        c
    }

    /// Nothing new in the working directory, nothing left in TMPDIR.
    fn assert_clean(&self, what: &str) {
        let now = names(&self.cwd);
        assert_eq!(now, self.inputs, "{what}: files appeared in the working directory");
        let left = names(&self.tmp);
        assert!(left.is_empty(), "{what}: temporary files left: {left:?}");
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fake engine whose rtrace is `script` (a POSIX shell body).
fn fake_root(dir: &Path, script: Option<&str>) -> PathBuf {
    let root = dir.join("fake-radiance");
    std::fs::create_dir_all(root.join("bin")).unwrap();
    std::fs::create_dir_all(root.join("lib")).unwrap();
    if let Some(s) = script {
        let p = root.join("bin/rtrace");
        std::fs::write(&p, format!("#!/bin/sh\n{s}\n")).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    root
}

// ---------------------------------------------------------------------------------------
// /proc: children and whether they live

fn children(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    if let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) {
        for t in tasks.flatten() {
            if let Ok(s) = std::fs::read_to_string(t.path().join("children")) {
                out.extend(s.split_whitespace().filter_map(|w| w.parse::<u32>().ok()));
            }
        }
    }
    out
}

fn descendants(pid: u32) -> Vec<u32> {
    let mut all = Vec::new();
    let mut todo = vec![pid];
    while let Some(p) = todo.pop() {
        for c in children(p) {
            if !all.contains(&c) {
                all.push(c);
                todo.push(c);
            }
        }
    }
    all
}

fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline")).map(|b| String::from_utf8_lossy(&b).replace('\0', " ")).unwrap_or_default()
}

/// Running (not gone, not a zombie waiting for a reaper).
fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(s) => !s.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// Polls until `f` gives Some, for at most `limit` (a liveness bound, not a timing check).
fn poll<T>(limit: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// The persistent rtrace of the random rays (the direct-light one has `-I+`).
fn ray_rtrace(parent: u32) -> Option<u32> {
    ray_rtraces(parent).first().copied()
}

fn ray_rtraces(parent: u32) -> Vec<u32> {
    descendants(parent)
        .into_iter()
        .filter(|&c| {
            let cl = cmdline(c);
            cl.contains("rtrace") && cl.contains("-ff") && !cl.contains("-I+")
        })
        .collect()
}

fn assert_all_gone(pids: &[u32], what: &str) {
    let left = poll(Duration::from_secs(20), || {
        let l: Vec<u32> = pids.iter().copied().filter(|&p| alive(p)).collect();
        l.is_empty().then_some(())
    });
    if left.is_none() {
        let l: Vec<String> = pids.iter().filter(|&&p| alive(p)).map(|&p| format!("{p} {}", cmdline(p))).collect();
        panic!("{what}: child processes outlived the run: {l:?}");
    }
}

fn wait(child: Child) -> Output {
    child.wait_with_output().unwrap()
}

// ---------------------------------------------------------------------------------------
// A missing or broken engine

#[test]
fn engine_with_a_wrong_version_is_refused() {
    let d = tempfile::tempdir().unwrap();
    for (line, words) in [
        ("RADIANCE 4.2a lastmod Sat Jan 1", &["RADIANCE 4.2a", "5.3 or later"][..]),
        ("hello", &["printed 'hello'", "not a Radiance version line"][..]),
    ] {
        let root = fake_root(d.path(), Some(&format!("echo '{line}'")));
        let o = Command::new(CFSRAD).args(["engine", "check"]).env("RADIANCE_ROOT", &root).output().unwrap();
        let e = text(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        for w in words {
            assert!(e.contains(w), "lacks {w:?}: {e}");
        }
    }
}

#[test]
fn engine_missing_rtrace() {
    let d = tempfile::tempdir().unwrap();
    let root = fake_root(d.path(), None);
    let o = Command::new(CFSRAD).args(["engine", "check"]).env("RADIANCE_ROOT", &root).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("rtrace (in ") && e.contains("is missing or cannot run"), "{e}");
    // mkillum with a BSDF: the first rtrace cannot start.
    let w = Work::new(4, "", false);
    let o = w.mkillum(&[]).env("RADIANCE_ROOT", &root).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("cannot start rtrace") && e.contains("cfsrad engine check"), "{e}");
    assert!(o.stdout.is_empty());
    w.assert_clean("mkillum without rtrace");
}

#[test]
fn engine_rtrace_that_exits_1() {
    let d = tempfile::tempdir().unwrap();
    let root = fake_root(d.path(), Some("echo 'rtrace: fatal - out of memory in fake engine' >&2\nexit 1"));
    let o = Command::new(CFSRAD).args(["engine", "check"]).env("RADIANCE_ROOT", &root).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("`rtrace -version` exited with"), "{e}");
    let w = Work::new(4, "", false);
    let o = w.mkillum(&["-ab", "0"]).env("RADIANCE_ROOT", &root).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("rtrace -ff") && e.contains("exit status 1") && e.contains("out of memory in fake engine"), "{e}");
    assert!(o.stdout.is_empty());
    w.assert_clean("rtrace exits 1");
}

#[test]
fn engine_rtrace_that_kills_itself_mid_run() {
    let d = tempfile::tempdir().unwrap();
    // Answers -version, then reads part of its first batch and dies of SIGKILL.
    let root = fake_root(
        d.path(),
        Some("if [ \"$1\" = -version ]; then echo 'RADIANCE 6.0a'; exit 0; fi\nhead -c 240 >/dev/null\nkill -9 $$"),
    );
    let o = Command::new(CFSRAD).args(["engine", "check"]).env("RADIANCE_ROOT", &root).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let w = Work::new(4, "", false);
    let o = w.mkillum(&["-ab", "0"]).env("RADIANCE_ROOT", &root).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("rtrace") && e.contains("stopped answering") && e.contains("killed by signal 9"), "{e}");
    assert!(o.stdout.is_empty());
    w.assert_clean("rtrace killed itself");
}

// ---------------------------------------------------------------------------------------
// Unwritable and full outputs

/// A directory nobody may write into: a 0555 directory, or /sys where we are root (root
/// ignores the mode bits; sysfs refuses new files even to root).
fn unwritable_dir(base: &Path) -> PathBuf {
    let d = base.join("read-only");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(d.join("probe"), b"x").is_ok() {
        let _ = std::fs::remove_file(d.join("probe"));
        return PathBuf::from("/sys");
    }
    d
}

#[test]
fn unwritable_output_directory() {
    let d = tempfile::tempdir().unwrap();
    let ro = unwritable_dir(d.path());
    let before = names(&ro);
    let out = ro.join("cfsrad-out.xml");
    let o = Command::new(B2R).args(["-q", "--identity", "-o"]).arg(&out).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains(&format!("cannot create a file in {}", ro.display())), "{e}");
    assert_eq!(names(&ro), before);

    // mkillum: the data files go to the working directory, the scene to o= in the read-only
    // directory; that fails last, and the data files already written are taken back.
    let w = Work::new(16, &format!("c=d o={}/cfsrad-out.rad", ro.display()), true);
    let o = w.mkillum(&["-ab", "0"]).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("cfsrad-out.rad") && e.contains(&ro.display().to_string()), "{e}");
    assert_eq!(names(&ro), before);
    w.assert_clean("mkillum o= unwritable");
}

#[test]
fn full_disk() {
    let full = Path::new("/dev/full");
    if !full.exists() {
        eprintln!("no /dev/full here: skipped");
        return;
    }
    let o = Command::new(B2R).args(["-q", "--identity", "-o", "/dev/full"]).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("/dev/full") && e.contains("No space left on device"), "{e}");
    assert!(!std::fs::metadata(full).unwrap().is_file(), "/dev/full was replaced by a file");

    // mkillum's scene to a full standard output: its data files must not stay behind.
    let w = Work::new(16, "c=d", true);
    let o = w.mkillum(&["-ab", "0"]).stdout(std::fs::File::create(full).unwrap()).output().unwrap();
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("(standard output)") && e.contains("No space left on device"), "{e}");
    w.assert_clean("mkillum > /dev/full");
}

// ---------------------------------------------------------------------------------------
// A killed child, Ctrl-C

#[test]
fn killing_the_rtrace_child_of_mkillum() {
    let w = Work::new(2_000_000, "c=d", true);
    let child = w.mkillum(&["-ab", "0"]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let pid = child.id();
    let rt = poll(Duration::from_secs(60), || ray_rtrace(pid)).expect("the persistent rtrace never started");
    let seen = descendants(pid);
    unsafe {
        libc::kill(rt as i32, libc::SIGKILL);
    }
    let o = wait(child);
    let e = text(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("mkillum: fatal - rtrace") && e.contains("killed by signal 9"), "{e}");
    assert!(o.stdout.is_empty(), "scene text written after a failure");
    w.assert_clean("rtrace killed");
    assert_all_gone(&seen, "rtrace killed");
}

fn interrupt_mkillum(group: bool, nproc: &str) {
    let w = Work::new(2_000_000, "c=d", true);
    let mut c = w.mkillum(&["-n", nproc, "-ab", "0"]);
    if group {
        c.process_group(0);
    }
    let child = c.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let pid = child.id();
    poll(Duration::from_secs(60), || ray_rtrace(pid)).expect("the persistent rtrace never started");
    // `-n N`: N persistent rtrace processes; strike when all of them run.
    let n: usize = nproc.parse().unwrap();
    poll(Duration::from_secs(60), || (ray_rtraces(pid).len() >= n).then_some(()))
        .expect("not all rtrace processes started");
    let seen = descendants(pid);
    unsafe {
        libc::kill(if group { -(pid as i32) } else { pid as i32 }, libc::SIGINT);
    }
    let o = wait(child);
    let e = text(&o);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("mkillum: interrupted"), "{e}");
    assert!(!e.contains("fatal"), "an interrupt is not reported as a failure: {e}");
    assert!(o.stdout.is_empty());
    w.assert_clean("Ctrl-C");
    assert_all_gone(&seen, "Ctrl-C during mkillum");
}

#[test]
fn ctrl_c_to_mkillum_alone() {
    // Only our process gets the signal: it must stop its children itself (two rtraces).
    interrupt_mkillum(false, "2");
}

#[test]
fn ctrl_c_to_the_process_group_of_mkillum() {
    interrupt_mkillum(true, "1");
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        }
        out.push(p);
    }
}

#[test]
fn ctrl_c_during_the_demo() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("demo");
    let tmp = d.path().join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let child = Command::new(CFSRAD)
        .args(["demo", "--quick", "--no-progress", "--out"])
        .arg(&out)
        .env("TMPDIR", &tmp)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    // Strike while our mkillum is tracing rays for a CFS window.
    let mut seen: Vec<u32> = Vec::new();
    poll(Duration::from_secs(120), || {
        for p in descendants(pid) {
            if !seen.contains(&p) {
                seen.push(p);
            }
        }
        seen.iter().any(|&p| cmdline(p).contains("mkillum") && ray_rtrace(p).is_some()).then_some(())
    })
    .expect("the demo never reached mkillum's rtrace");
    for p in descendants(pid) {
        if !seen.contains(&p) {
            seen.push(p);
        }
    }
    unsafe {
        libc::kill(pid as i32, libc::SIGINT);
    }
    let o = wait(child);
    let e = text(&o);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("cfsrad: interrupted"), "{e}");
    assert_all_gone(&seen, "Ctrl-C during the demo");
    let left = names(&tmp);
    assert!(left.is_empty(), "temporary files left: {left:?}");
    let mut files = Vec::new();
    walk(&out, &mut files);
    for f in &files {
        let n = f.file_name().unwrap().to_string_lossy();
        assert!(!n.ends_with(".part"), "partial file {}", f.display());
        assert!(
            !(n == "summary.json" || n == "index.html" || n.ends_with(".png") || n.ends_with(".hdr") && f.parent() == Some(&out)),
            "{} written although the demo was interrupted",
            f.display()
        );
    }
}
