//! Reproducibility: the same inputs (and seed) give the same bytes.
//!
//! - The converter has no randomness: same files, same bytes, whatever their order.
//! - mkillum's own sampling (ray origins and directions) is seeded with a constant per
//!   surface (`0x6d6b696c6c756d00 ^ surface number`, src/mkillum/mod.rs); upstream rtrace's
//!   Monte Carlo is fixed with `-u-`. Same input, same `-n`: same bytes. Across `-n`: the
//!   same bytes (but for the echoed command line) when rtrace does no Monte Carlo (`-ab 0`);
//!   with ambient sampling each rtrace process counts its own samples, so `-n 1` and `-n 2`
//!   differ at the noise level (docs/reliability.md).
//! - rpict with `-u-`: the same pixels; its header's CAPDATE=/GMT= lines carry the time.

use cfsrad::engine::Engine;
use cfsrad::radiance::RenderOptions;
use cfsrad::radiance::rpict::{Rpict, View};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const CFSRAD: &str = env!("CARGO_BIN_EXE_cfsrad");
const B2R: &str = env!("CARGO_BIN_EXE_btdf2radiance");
const MKILLUM: &str = env!("CARGO_BIN_EXE_mkillum");

fn run_ok(c: &mut Command) -> Vec<u8> {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{c:?}: {}", String::from_utf8_lossy(&o.stderr));
    o.stdout
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
    v.sort();
    v
}

#[test]
fn converter_gives_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    for s in ["s1", "s2"] {
        run_ok(Command::new(CFSRAD).args(["synth", "--kind", "redirect", "--sym", "3", "--out"]).arg(p.join(s)));
    }
    let (s1, s2) = (files_in(&p.join("s1")), files_in(&p.join("s2")));
    assert_eq!(s1.len(), 76, "Isym 3: the incidences with φ1 in [−90°, 90°]");
    for (a, b) in s1.iter().zip(&s2) {
        assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap(), "synth: {}", a.display());
    }
    let mut reversed = s1.clone();
    reversed.reverse();
    let mut outs = Vec::new();
    for (k, files) in [&s1, &s1, &reversed].into_iter().enumerate() {
        let x = p.join(format!("out{k}.xml"));
        let r = p.join(format!("report{k}.json"));
        run_ok(Command::new(B2R).args(["-q", "--report"]).arg(&r).arg("-o").arg(&x).args(files));
        outs.push((std::fs::read(&x).unwrap(), std::fs::read(&r).unwrap()));
    }
    assert!(outs[0].0.len() > 1_000_000, "a 145 x 1297 matrix");
    assert!(outs[0].0 == outs[1].0, "XML differs between two runs");
    assert!(outs[0].1 == outs[1].1, "report differs between two runs");
    assert!(outs[0].0 == outs[2].0, "XML depends on the order of the input files");
}

/// A 5-patch BSDF with some structure, so that mkillum writes distributions (c=d).
const TINY_XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<WindowElement xmlns="http://windows.lbl.gov"><Optical><Layer>
<Material><Name>tiny</Name></Material>
<DataDefinition><IncidentDataStructure>Columns</IncidentDataStructure>
<AngleBasis><AngleBasisName>Tiny</AngleBasisName>
<AngleBasisBlock><Theta>0</Theta><nPhis>1</nPhis><ThetaBounds><LowerTheta>0</LowerTheta><UpperTheta>45</UpperTheta></ThetaBounds></AngleBasisBlock>
<AngleBasisBlock><Theta>67.5</Theta><nPhis>4</nPhis><ThetaBounds><LowerTheta>45</LowerTheta><UpperTheta>90</UpperTheta></ThetaBounds></AngleBasisBlock>
</AngleBasis></DataDefinition>
<WavelengthData><Wavelength>Visible</Wavelength><WavelengthDataBlock>
<WavelengthDataDirection>Transmission Front</WavelengthDataDirection>
<ColumnAngleBasis>Tiny</ColumnAngleBasis><RowAngleBasis>Tiny</RowAngleBasis>
<ScatteringData>
0.3 0.1 0.1 0.1 0.1
0.1 0.2 0.1 0.1 0.1
0.1 0.1 0.4 0.1 0.1
0.1 0.1 0.1 0.1 0.1
0.1 0.1 0.1 0.1 0.2
</ScatteringData></WavelengthDataBlock></WavelengthData>
</Layer></Optical></WindowElement>
"#;

/// Sun, sky, a grey ground and a sphere (so that -ab 1 has something to sample), frozen.
fn scene_octree(engine: &Engine, dir: &Path) -> PathBuf {
    let sky = run_ok(engine.command("gensky").args(["3", "21", "11.5", "-a", "46.5", "-o", "-6.6", "-m", "-15", "+s"]));
    let mut text = String::from_utf8(sky).unwrap();
    text.push_str(
        "skyfunc glow skyglow\n0\n0\n4 1 1 1 0\nskyglow source sky\n0\n0\n4 0 0 1 180\n\
         void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n\
         grey polygon ground\n0\n0\n12 -50 -50 0  50 -50 0  50 50 0  -50 50 0\n\
         grey sphere ball\n0\n0\n4 0 3 1 0.5\n",
    );
    std::fs::write(dir.join("scene.rad"), text).unwrap();
    let oct = run_ok(engine.command("oconv").arg("-f").arg("scene.rad").current_dir(dir));
    let p = dir.join("scene.oct");
    std::fs::write(&p, oct).unwrap();
    p
}

/// One mkillum run in a fresh directory: (scene text, data files by name).
fn mkillum(oct: &Path, base: &Path, name: &str, args: &[&str]) -> (String, Vec<(String, Vec<u8>)>) {
    let d = base.join(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("tiny.xml"), TINY_XML).unwrap();
    let input = "#@mkillum d=tiny.xml c=d s=64 l+\nvoid polygon win\n0\n0\n12 0 0 1  1 0 1  1 0 2  0 0 2\n";
    std::fs::write(d.join("in.rad"), input).unwrap();
    let out = run_ok(
        Command::new(MKILLUM)
            .args(args)
            .arg(oct)
            .current_dir(&d)
            .stdin(std::fs::File::open(d.join("in.rad")).unwrap())
            .stderr(Stdio::piped()),
    );
    let data = files_in(&d)
        .into_iter()
        .filter(|p| !["tiny.xml", "in.rad"].contains(&p.file_name().unwrap().to_str().unwrap()))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    (String::from_utf8(out).unwrap(), data)
}

/// The scene text without its first line (`# mkillum ARGS`, the command line echoed).
fn body(s: &str) -> &str {
    s.split_once('\n').unwrap().1
}

#[test]
fn mkillum_with_a_fixed_seed_gives_the_same_bytes() {
    let engine = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let oct = scene_octree(engine, d.path());
    let amb = ["-ab", "1", "-ad", "64", "-aa", "0", "-u-"];
    let n1: Vec<&str> = amb.to_vec();
    let n2: Vec<&str> = ["-n", "2"].into_iter().chain(amb).collect();

    let a = mkillum(&oct, d.path(), "a", &n1);
    let b = mkillum(&oct, d.path(), "b", &n1);
    assert_eq!(a.1.len(), 4, "three data files and the .cal: {:?}", a.1.iter().map(|f| &f.0).collect::<Vec<_>>());
    assert!(a.0.contains("illumR.dat"));
    assert!(a == b, "-n 1: two runs differ");

    let c = mkillum(&oct, d.path(), "c", &n2);
    let e = mkillum(&oct, d.path(), "e", &n2);
    assert!(c == e, "-n 2: two runs differ");

    // No Monte Carlo in rtrace: -n 1 and -n 2 agree to the byte.
    let f = mkillum(&oct, d.path(), "f", &["-ab", "0"]);
    let g = mkillum(&oct, d.path(), "g", &["-n", "2", "-ab", "0"]);
    assert_eq!(body(&f.0), body(&g.0));
    assert!(f.1 == g.1, "-ab 0: data files differ between -n 1 and -n 2");

    // With ambient sampling, -n changes the samples, not the estimate.
    let colour = |s: &str| -> f64 {
        let l = s.lines().skip_while(|l| !l.contains(" light ")).nth(3).expect("the light's colour line");
        l.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    let (ca, cc) = (colour(&a.0), colour(&c.0));
    assert!(((ca - cc) / ca).abs() < 0.01, "-n 1 {ca} vs -n 2 {cc}");
}

/// The picture's bytes without the header lines that carry the time.
fn timeless(bytes: &[u8]) -> Vec<u8> {
    let end = bytes.windows(2).position(|w| w == b"\n\n").expect("a header") + 2;
    let header = String::from_utf8_lossy(&bytes[..end]);
    let kept: String = header.lines().filter(|l| !l.starts_with("CAPDATE=") && !l.starts_with("GMT=")).map(|l| format!("{l}\n")).collect();
    let mut out = kept.into_bytes();
    out.extend_from_slice(&bytes[end..]);
    out
}

#[test]
fn render_with_a_fixed_seed_gives_the_same_pixels() {
    let engine = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let oct = scene_octree(engine, d.path());
    let view = View::perspective([0.0, -4.0, 1.0], [0.0, 1.0, 0.0], 50.0, 50.0);
    let opts = RenderOptions { ab: Some(1), ad: Some(128), uncorrelated: Some(false), ..Default::default() };
    let mut pics = Vec::new();
    for k in 0..2 {
        let out = d.path().join(format!("p{k}.hdr"));
        Rpict::new(&oct, view.clone(), 48, 48).options(opts.clone()).render(engine, &out).unwrap();
        pics.push(std::fs::read(&out).unwrap());
    }
    assert!(timeless(&pics[0]) == timeless(&pics[1]), "two renderings with -u- differ");
    let p = cfsrad::picture::Picture::from_bytes(&pics[0], "p0.hdr").unwrap();
    assert!(p.data.iter().any(|v| v[0] > 0.0), "a black picture proves nothing");
}
