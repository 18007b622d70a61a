//! The XML reader and writer against upstream Radiance (`checkBSDF`, `wrapBSDF`).

#[path = "common/bsdf.rs"]
mod common;

use cfsrad::basis::{self, EPFL_5DEG, EPFL_TREGENZA, KLEMS_FULL, KLEMS_HALF, Registry};
use cfsrad::bsdf::{self, BsdfFile, Direction, Error, WriteOptions, analysis};
use common::*;
use std::path::Path;

fn analyse_all(f: &BsdfFile) -> Vec<analysis::Report> {
    f.components.iter().map(|c| analysis::analyse(c, &Default::default())).collect()
}

/// Our max hemispherical value and Lambertian part against checkBSDF's table, which
/// prints percentages with one decimal: agreement within 0.1 percentage point.
fn assert_parity(path: &Path, f: &BsdfFile) {
    let up = check_bsdf(path);
    for r in analyse_all(f) {
        let (_, u) = up.iter().find(|(d, _)| *d == r.direction).unwrap_or_else(|| panic!("{:?} not reported", r.direction));
        let ours = 100.0 * r.max_hemispherical;
        assert!(
            (ours - u.max_total_pct).abs() <= 0.1,
            "{}: {:?} max: ours {ours:.3}% vs checkBSDF {}%",
            path.display(),
            r.direction,
            u.max_total_pct
        );
        let lam = 100.0 * r.lambertian;
        assert!(
            (lam - u.lambertian_pct).abs() <= 0.1,
            "{}: {:?} Lambertian: ours {lam:.3}% vs {}%",
            path.display(),
            r.direction,
            u.lambertian_pct
        );
    }
}

#[test]
fn klems_files_written_by_upstream_parity() {
    let dir = tempfile::tempdir().unwrap();
    let kf = basis::standard(KLEMS_FULL);
    let m: Vec<_> = [(0.55, 0.05, 0.1), (0.3, 0.1, 0.05), (0.05, 0.02, 0.08), (0.1, 0.0, 0.2)]
        .iter()
        .enumerate()
        .map(|(k, &(d, l, r))| test_matrix(kf.clone(), kf.clone(), d, l, r, 10 + k as u64))
        .collect();
    let dirs = [Direction::TransmissionFront, Direction::TransmissionBack, Direction::ReflectionFront, Direction::ReflectionBack];
    let comps: Vec<(Direction, &bsdf::Matrix)> = dirs.iter().copied().zip(m.iter()).collect();
    let path = wrap_bsdf(dir.path(), "kf4", "kf", &comps);
    let f = bsdf::read_file(&path).unwrap();
    assert_eq!(f.components.len(), 4);
    for (c, (d, want)) in f.components.iter().zip(&comps) {
        assert_eq!(c.direction, *d);
        // wrapBSDF copies our 10-digit values; the reader keeps f32 precision.
        for (a, b) in c.matrix.data.iter().zip(&want.data) {
            assert!((a - b).abs() <= 1e-7 * b.abs(), "{a} vs {b}");
        }
    }
    assert_parity(&path, &f);

    // Klems Half, transmission only.
    let kh = basis::standard(KLEMS_HALF);
    let mh = test_matrix(kh.clone(), kh.clone(), 0.7, 0.03, 0.02, 3);
    let path = wrap_bsdf(dir.path(), "kh", "kh", &[(Direction::TransmissionFront, &mh)]);
    let f = bsdf::read_file(&path).unwrap();
    assert_eq!(f.components[0].matrix.cols.name(), KLEMS_HALF);
    assert_parity(&path, &f);
}

#[test]
fn upstream_loads_every_file_we_write_with_parity() {
    let dir = tempfile::tempdir().unwrap();
    let (tr, d5, kf) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG), basis::standard(KLEMS_FULL));
    let cases = [
        ("epfl145x1297", test_matrix(tr.clone(), d5.clone(), 0.6, 0.05, 0.1, 1)),
        ("epfl145x145", test_matrix(tr.clone(), tr.clone(), 0.5, 0.1, 0.1, 2)),
        ("klems", test_matrix(kf.clone(), kf.clone(), 0.4, 0.1, 0.2, 4)),
        ("mixed", test_matrix(tr.clone(), kf.clone(), 0.3, 0.2, 0.1, 5)),
    ];
    for (name, m) in cases {
        let f = file_of(vec![(Direction::TransmissionFront, m)]);
        let path = dir.path().join(format!("{name}.xml"));
        bsdf::write_file(&path, &f, &WriteOptions::default()).unwrap();
        let back = bsdf::read_file(&path).unwrap();
        assert_parity(&path, &back);
    }
}

#[test]
fn legacy_files_name_bases_without_defining_them() {
    let dir = tempfile::tempdir().unwrap();
    let (tr, d5) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG));
    let f = file_of(vec![(Direction::TransmissionFront, test_matrix(tr, d5, 0.6, 0.05, 0.1, 1))]);
    let (modern, legacy) = (dir.path().join("modern.xml"), dir.path().join("legacy.xml"));
    bsdf::write_file(&modern, &f, &WriteOptions::default()).unwrap();
    bsdf::write_file(&legacy, &f, &WriteOptions { legacy: true }).unwrap();
    let text = std::fs::read_to_string(&legacy).unwrap();
    assert!(!text.contains("<AngleBasis>") && text.contains("EPFL/5deg Full"));
    assert_eq!(std::fs::read_to_string(&modern).unwrap().matches("<AngleBasis>").count(), 2);
    // With the patch set we read it, identical to the modern file.
    assert_eq!(bsdf::read_file(&legacy).unwrap(), bsdf::read_file(&modern).unwrap());
    // Stock Radiance does not know the EPFL bases; nor does a Klems-only registry.
    let mut cmd = engine().command("checkBSDF");
    cmd.arg(&legacy);
    assert!(!cmd.output().unwrap().status.success(), "stock checkBSDF unexpectedly loaded a legacy file");
    let e = bsdf::read_str(&text, "legacy.xml", &mut Registry::klems_only()).unwrap_err();
    assert!(e.to_string().contains("unknown angle basis 'EPFL/Tregenza Full'"), "{e}");
}

#[test]
fn round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let (tr, d5, kf) = (basis::standard(EPFL_TREGENZA), basis::standard(EPFL_5DEG), basis::standard(KLEMS_FULL));
    // Values over many decades, negatives and zeros included.
    let mut m = test_matrix(tr.clone(), d5, 0.6, 0.0, 0.1, 9);
    let mut rng = seeded(99);
    for v in m.data.iter_mut().step_by(7) {
        use rand::Rng;
        *v = (rng.r#gen::<f64>() - 0.3) * 10f64.powi(rng.gen_range(-30..12));
    }
    m.data[5] = 0.0;
    let f = file_of(vec![
        (Direction::TransmissionFront, m),
        (Direction::ReflectionBack, test_matrix(kf.clone(), kf, 0.1, 0.05, 0.01, 3)),
        (Direction::TransmissionBack, test_matrix(tr.clone(), tr, 0.2, 0.05, 0.01, 4)),
    ]);
    let mut f = f;
    let mut x = f.components[2].clone();
    x.wavelength = cfsrad::bsdf::Wavelength::CieX;
    let mut z = f.components[2].clone();
    z.wavelength = cfsrad::bsdf::Wavelength::CieZ;
    z.matrix.data.iter_mut().for_each(|v| *v *= 0.5);
    f.components.extend([x, z]);
    let (p1, p2) = (dir.path().join("a.xml"), dir.path().join("b.xml"));
    bsdf::write_file(&p1, &f, &WriteOptions::default()).unwrap();
    let r1 = bsdf::read_file(&p1).unwrap();
    bsdf::write_file(&p2, &r1, &WriteOptions::default()).unwrap();
    let r2 = bsdf::read_file(&p2).unwrap();
    for (a, b) in r1.components.iter().zip(&r2.components) {
        assert!(a.matrix.data.iter().zip(&b.matrix.data).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    assert_eq!(r1, r2);
    assert_eq!(r1.components.len(), 5);
    assert_eq!(r1.components[4].wavelength, cfsrad::bsdf::Wavelength::CieZ);
    assert_eq!(std::fs::read(&p1).unwrap(), std::fs::read(&p2).unwrap());
    // What we wrote is f32-exact: the first read differs from the f64 input by rounding only.
    for (a, b) in f.components[0].matrix.data.iter().zip(&r1.components[0].matrix.data) {
        assert_eq!(*b, (*a as f32) as f64);
    }
    assert_eq!(r1.material, f.material);
    // 145 x 1297 stays a compact file.
    let size = std::fs::metadata(dir.path().join("a.xml")).unwrap().len();
    assert!(size < 4_000_000, "{size}");
}

#[test]
fn patched_and_unpatched_registries_agree_on_klems_files() {
    let dir = tempfile::tempdir().unwrap();
    let kf = basis::standard(KLEMS_FULL);
    let m = test_matrix(kf.clone(), kf.clone(), 0.5, 0.1, 0.1, 7);
    let upstream = wrap_bsdf(dir.path(), "w", "kf", &[(Direction::TransmissionFront, &m)]);
    let ours = dir.path().join("ours.xml");
    bsdf::write_file(&ours, &file_of(vec![(Direction::TransmissionFront, m)]), &WriteOptions::default()).unwrap();
    for path in [upstream, ours] {
        let text = std::fs::read_to_string(&path).unwrap();
        let a = bsdf::read_str(&text, "x", &mut Registry::klems_only()).unwrap();
        let b = bsdf::read_str(&text, "x", &mut Registry::standard()).unwrap();
        for (ca, cb) in a.components.iter().zip(&b.components) {
            assert!(ca.matrix.data.iter().zip(&cb.matrix.data).all(|(x, y)| x.to_bits() == y.to_bits()));
            let (ra, rb) = (analysis::analyse(ca, &Default::default()), analysis::analyse(cb, &Default::default()));
            assert!(ra.hemispherical.iter().zip(&rb.hemispherical).all(|(x, y)| x.to_bits() == y.to_bits()));
            assert_eq!(ra, rb);
        }
        assert_eq!(a, b);
    }
}

const SMALL_BASIS: &str = "<AngleBasis><AngleBasisName>Test/Three</AngleBasisName>
<AngleBasisBlock><Theta>0</Theta><nPhis>1</nPhis><ThetaBounds><LowerTheta>0</LowerTheta><UpperTheta>30</UpperTheta></ThetaBounds></AngleBasisBlock>
<AngleBasisBlock><Theta>60</Theta><nPhis>2</nPhis><ThetaBounds><LowerTheta>30</LowerTheta><UpperTheta>90</UpperTheta></ThetaBounds></AngleBasisBlock>
</AngleBasis>";

fn small_file(structure: &str, basis: &str, data: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>
<WindowElement xmlns=\"http://windows.lbl.gov\"><Optical><Layer>
<Material><Name>A &amp; B</Name><Thickness unit=\"Millimeter\">6</Thickness><Width unit=\"Centimeter\">120</Width></Material>
<DataDefinition><IncidentDataStructure>{structure}</IncidentDataStructure>
{basis}
</DataDefinition>
<WavelengthData><Wavelength unit=\"Integral\">Solar</Wavelength><WavelengthDataBlock>
<WavelengthDataDirection>Transmission Front</WavelengthDataDirection>
<ColumnAngleBasis>Test/Three</ColumnAngleBasis><RowAngleBasis>Test/Three</RowAngleBasis>
<ScatteringData>9 9 9 9 9 9 9 9 9</ScatteringData></WavelengthDataBlock></WavelengthData>
<WavelengthData><Wavelength unit=\"Integral\">Visible</Wavelength><WavelengthDataBlock>
<WavelengthDataDirection>Transmission Front</WavelengthDataDirection>
<ColumnAngleBasis>Test/Three</ColumnAngleBasis><RowAngleBasis>Test/Three</RowAngleBasis>
<ScatteringDataType>BTDF</ScatteringDataType>
<ScatteringData>{data}</ScatteringData>
</WavelengthDataBlock></WavelengthData>
</Layer></Optical></WindowElement>
"
    )
}

#[test]
fn layouts_separators_units_and_skipped_wavelengths() {
    let data = "1, 2,3\n4\t5 ,6\r\n7 8 9";
    let cols = bsdf::read_str(&small_file("Columns", SMALL_BASIS, data), "c.xml", &mut Registry::standard()).unwrap();
    let rows = bsdf::read_str(&small_file("Rows", SMALL_BASIS, data), "r.xml", &mut Registry::standard()).unwrap();
    assert_eq!(cols.components.len(), 1, "Solar data is skipped");
    let (mc, mr) = (&cols.components[0].matrix, &rows.components[0].matrix);
    // Columns: line o lists f(o, i); Rows: line i lists f(o, i).
    assert_eq!((mc.get(0, 1), mc.get(1, 0), mc.get(2, 1)), (2.0, 4.0, 8.0));
    assert_eq!((mr.get(0, 1), mr.get(1, 0), mr.get(2, 1)), (4.0, 2.0, 6.0));
    let m = &cols.material;
    assert_eq!(m.name, "A & B");
    assert!((m.thickness.unwrap() - 0.006).abs() < 1e-15 && (m.width.unwrap() - 1.2).abs() < 1e-15);
    assert_eq!(m.height, None);
}

/// (line, column) of an error, and its text.
fn parse_error(text: &str) -> (usize, usize, String) {
    match bsdf::read_str(text, "bad.xml", &mut Registry::standard()) {
        Err(Error::Parse(p)) => {
            assert_eq!(p.file, "bad.xml");
            (p.line, p.col, p.what)
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

fn pos_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).unwrap_or_else(|| panic!("{needle} not in text"));
    let line = 1 + text[..at].matches('\n').count();
    let col = 1 + text[..at].rsplit('\n').next().unwrap().chars().count();
    (line, col)
}

#[test]
fn bad_files_give_line_and_column() {
    let good = small_file("Columns", SMALL_BASIS, "1 2 3 4 5 6 7 8 9");
    assert!(bsdf::read_str(&good, "ok.xml", &mut Registry::standard()).is_ok());

    // Wrong counts.
    let t = small_file("Columns", SMALL_BASIS, "1 2 3 4 5 6 7 8 9 10 11");
    let (l, c, what) = parse_error(&t);
    assert_eq!((l, c), pos_of(&t, "10 11"), "{what}");
    assert!(what.contains("11 values, expected 9"), "{what}");
    let t = small_file("Columns", SMALL_BASIS, "1 2 3 4 5 6 7 8");
    let (l, c, what) = parse_error(&t);
    assert_eq!((l, c), pos_of(&t, "<ScatteringData>1 2"), "{what}");
    assert!(what.contains("8 values, expected 9"), "{what}");

    // Not numbers, NaN, infinity, float overflow.
    for (bad, msg) in [("x", "not a number"), ("NaN", "not a finite"), ("inf", "not a finite"), ("1e40", "out of the range")] {
        let t = small_file("Columns", SMALL_BASIS, &format!("1 2 3 4\n 5 {bad} 7 8 9"));
        let (l, c, what) = parse_error(&t);
        assert_eq!((l, c), pos_of(&t, &format!("{bad} 7 8")), "{what}");
        assert!(what.contains(msg), "{bad}: {what}");
    }

    // Unknown basis.
    let t = small_file("Columns", "", "1 2 3 4 5 6 7 8 9");
    let (l, c, what) = parse_error(&t);
    assert_eq!(
        (l, c),
        pos_of(
            &t,
            "<ColumnAngleBasis>Test/Three</ColumnAngleBasis><RowAngleBasis>Test/Three</RowAngleBasis>\n<ScatteringDataType>"
        )
    );
    assert!(what.contains("unknown angle basis 'Test/Three'"), "{what}");

    // A gap between bands.
    let gap = SMALL_BASIS.replace("<LowerTheta>30</LowerTheta>", "<LowerTheta>35</LowerTheta>");
    let t = small_file("Columns", &gap, "1 2 3 4 5 6 7 8 9");
    let (l, c, what) = parse_error(&t);
    assert_eq!((l, c), pos_of(&t, "<LowerTheta>35"));
    assert!(what.contains("a gap between bands"), "{what}");
    let short = SMALL_BASIS.replace("<UpperTheta>90</UpperTheta>", "<UpperTheta>80</UpperTheta>");
    assert!(parse_error(&small_file("Columns", &short, "1 2 3 4 5 6 7 8 9")).2.contains("must end at UpperTheta 90"));

    // Redefining a known basis differently shows both definitions.
    let klems = SMALL_BASIS.replace("Test/Three", KLEMS_FULL);
    let t = small_file("Columns", &klems, "1 2 3 4 5 6 7 8 9");
    let (l, c, what) = parse_error(&t);
    assert_eq!((l, c), pos_of(&t, "<AngleBasis>"));
    assert!(what.contains("0 1, 5 8, 15 16") && what.contains("0 1, 30 2, 90 0"), "{what}");

    // Truncated anywhere: a clear error, never a panic, never a success.
    for cut in (0..good.len()).step_by(37).chain([good.len() - 3]) {
        let t = &good[..cut];
        match bsdf::read_str(t, "cut.xml", &mut Registry::standard()) {
            Err(Error::Parse(p)) => assert!(p.line >= 1 && p.col >= 1),
            Err(Error::Invalid { .. }) => {}
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
    let (_, _, what) = parse_error(&good[..good.find("7 8 9").unwrap()]);
    assert!(what.contains("file ends inside <ScatteringData>"), "{what}");

    // Bad structure names and malformed XML.
    let (_, _, what) = parse_error(&small_file("Diagonal", SMALL_BASIS, "1"));
    assert!(what.contains("IncidentDataStructure 'Diagonal'"), "{what}");
    let t = good.replace("</Name>", "</Nam>");
    let (l, _, what) = parse_error(&t);
    assert_eq!(l, pos_of(&t, "</Nam>").0, "{what}");
}

#[test]
fn templates_and_tensor_trees_are_reported_clearly() {
    let lib = engine().lib_dirs()[0].clone();
    for name in ["WINDOW6BSDFt.xml", "minimalBSDFt.xml"] {
        // Upstream ships these as templates without data; checkBSDF rejects them too.
        let path = lib.join(name);
        let e = bsdf::read_file(&path).unwrap_err();
        assert!(e.to_string().contains("missing IncidentDataStructure"), "{e}");
        let mut cmd = engine().command("checkBSDF");
        cmd.arg(&path);
        assert!(!cmd.output().unwrap().status.success());
    }
    let tt = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bsdf/tensor-tree-t3.xml");
    let e = bsdf::read_file(&tt).unwrap_err();
    assert!(matches!(e, Error::Unsupported { .. }) && e.to_string().contains("tensor-tree"), "{e}");
}

#[test]
fn writer_refuses_invalid_files_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let kf = basis::standard(KLEMS_FULL);
    let mut m = test_matrix(kf.clone(), kf.clone(), 0.5, 0.1, 0.1, 1);
    m.data[17] = f64::NAN;
    let path = dir.path().join("x.xml");
    let e = bsdf::write_file(&path, &file_of(vec![(Direction::TransmissionFront, m)]), &WriteOptions::default()).unwrap_err();
    assert!(e.to_string().contains("row 0, column 17"), "{e}");
    let fake = std::sync::Arc::new(basis::Basis::new(KLEMS_FULL, &[(0.0, 1), (45.0, 4), (90.0, 0)]).unwrap());
    let f = file_of(vec![(Direction::TransmissionFront, bsdf::Matrix::zeros(fake.clone(), fake))]);
    assert!(bsdf::write_file(&path, &f, &WriteOptions::default()).unwrap_err().to_string().contains("built-in"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
