//! The picture reader against upstream rpict / pvalue / pfilt: same values, same
//! orientation, exposure divided out; bad files give errors, not panics.

use std::io::Write;
use std::path::Path;
use std::process::Command;

use cfsrad::engine::Engine;
use cfsrad::picture::{self, FalseColor, GridMap, Picture, Unit};

fn run(mut c: Command) -> Vec<u8> {
    let out = c.output().expect("run upstream program");
    assert!(
        out.status.success(),
        "{:?}: {}",
        c,
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// `pvalue -o -h -H -d`: original values in file (scanline) order.
fn pvalue_values(e: &Engine, pic: &Path) -> Vec<[f64; 3]> {
    let mut c = e.command("pvalue");
    c.args(["-o", "-h", "-H", "-d"]).arg(pic);
    let text = String::from_utf8(run(c)).unwrap();
    text.lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|s| s.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// A small scene with something different on the left, right, top and bottom.
fn render(e: &Engine, dir: &Path) -> std::path::PathBuf {
    std::fs::write(
        dir.join("t.rad"),
        "void plastic red 0 0 5 .8 .1 .1 0 0\nvoid plastic blue 0 0 5 .1 .1 .8 0 0\n\
         void light lamp 0 0 3 100 100 100\nred sphere s1 0 0 4 -1 0 0 0.8\n\
         blue sphere s2 0 0 4 1 0 0.5 0.6\nlamp sphere l1 0 0 4 0 -3 3 0.3\n",
    )
    .unwrap();
    let mut c = e.command("oconv");
    c.current_dir(dir).arg("t.rad");
    std::fs::write(dir.join("t.oct"), run(c)).unwrap();
    let mut c = e.command("rpict");
    c.current_dir(dir)
        .args("-vp 0 -6 1 -vd 0 1 -0.1 -vh 50 -vv 35 -x 64 -y 48 -ab 0 -u- t.oct".split(' '));
    let p = dir.join("t.hdr");
    std::fs::write(&p, run(c)).unwrap();
    p
}

#[test]
fn rpict_picture_matches_pvalue_and_orientation() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let p = render(e, d.path());
    let pic = Picture::read(&p).unwrap();
    assert_eq!((pic.width, pic.height), (64, 43)); // rpict keeps the -vh/-vv aspect
    assert!(pic.view.as_deref().unwrap().contains("-vp 0 -6 1"));
    let pv = pvalue_values(e, &p);
    assert_eq!(pv.len(), 64 * 43);
    let mut nonzero = 0;
    for (i, v) in pv.iter().enumerate() {
        let c = pic.data[i]; // -Y: file order is display order
        for k in 0..3 {
            // pvalue prints 4 significant digits
            assert!(
                (c[k] as f64 - v[k]).abs() <= 1e-3 * v[k].abs() + 1e-9,
                "pixel {i}: {c:?} vs {v:?}"
            );
        }
        if v[0] > 0.0 {
            nonzero += 1;
        }
    }
    assert!(nonzero > 300, "{nonzero} lit pixels"); // 362 with this scene
    // The red sphere is on the left (x = -1), the blue one on the right: red wins on the left half.
    let (mut lr, mut lb, mut rr, mut rb) = (0.0, 0.0, 0.0, 0.0);
    for y in 0..pic.height {
        for x in 0..pic.width {
            let c = pic.get(x, y);
            if x < 32 {
                lr += c[0];
                lb += c[2];
            } else {
                rr += c[0];
                rb += c[2];
            }
        }
    }
    assert!(
        lr > 3.0 * lb && rb > 3.0 * rr,
        "left r/b {lr}/{lb}, right r/b {rr}/{rb}"
    );
    // The lamp is above the spheres: the brightest pixel is in the top half.
    let lum = pic.luminance();
    let imax = (0..lum.len())
        .max_by(|&a, &b| lum[a].total_cmp(&lum[b]))
        .unwrap();
    assert!(
        imax / pic.width < pic.height / 2,
        "brightest pixel at row {}",
        imax / pic.width
    );
}

#[test]
fn exposure_is_divided_out() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let p = render(e, d.path());
    let mut c = e.command("pfilt");
    c.args(["-1", "-e", "2"]).arg(&p);
    let q = d.path().join("e.hdr");
    std::fs::write(&q, run(c)).unwrap();
    let a = Picture::read(&p).unwrap();
    let b = Picture::read(&q).unwrap();
    let (sa, sb): (f64, f64) = (
        a.data.iter().map(|c| c[1] as f64).sum(),
        b.data.iter().map(|c| c[1] as f64).sum(),
    );
    assert!(
        (sb / sa - 1.0).abs() < 0.01,
        "sum {sa} vs exposed-and-divided {sb}"
    );
    // and the stored bytes really are doubled: pvalue without -o sees twice the values
    let mut c = e.command("pvalue");
    c.args(["-h", "-H", "-d"]).arg(&q);
    let raw: f64 = String::from_utf8(run(c))
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap())
        .sum();
    assert!((raw / sa - 2.0).abs() < 0.02, "raw {raw} vs {sa}");
}

#[test]
fn bottom_up_and_flat_pictures_from_pvalue() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let vals: Vec<String> = (1..=18).map(|v| v.to_string()).collect();
    for (res, top_row_first_value) in [
        (["+y", "2", "+x", "3"], 10.0),
        (["-y", "2", "+x", "3"], 1.0),
    ] {
        let out = d.path().join("p.hdr");
        let mut c = e.command("pvalue");
        c.args(["-r", "-d", "-h", "-H"])
            .args(res)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped());
        let mut ch = c.spawn().unwrap();

        let mut pipe = ch.stdin.take().unwrap();
        let text = vals.join(" ");
        let w = std::thread::spawn(move || pipe.write_all(text.as_bytes()));
        let o = ch.wait_with_output().unwrap();
        w.join().unwrap().unwrap();
        assert!(o.status.success());
        std::fs::write(&out, &o.stdout).unwrap();
        let pic = Picture::read(&out).unwrap();
        assert_eq!((pic.width, pic.height), (3, 2));
        let v = pic.get(0, 0)[0] as f64;
        assert!(
            (v - top_row_first_value).abs() < 0.05 * top_row_first_value,
            "{res:?}: top-left {v}"
        );
        assert!(
            (pic.get(2, 1)[2] as f64
                - if top_row_first_value == 1.0 {
                    18.0
                } else {
                    9.0
                })
            .abs()
                < 0.2
        );
    }
}

#[test]
fn our_flat_writer_is_read_by_pvalue() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let mut pic = Picture::new(10, 3);
    for (i, c) in pic.data.iter_mut().enumerate() {
        *c = [i as f32 + 1.0, 0.5, 1e-3 * (i as f32 + 1.0)];
    }
    let p = d.path().join("w.hdr");
    pic.write_hdr(&p).unwrap();
    let pv = pvalue_values(e, &p);
    assert_eq!(pv.len(), 30);
    for (i, v) in pv.iter().enumerate() {
        assert!(
            (v[0] - (i as f64 + 1.0)).abs() < 0.01 * (i as f64 + 1.0),
            "{i}: {v:?}"
        );
    }
    assert_eq!(Picture::read(&p).unwrap().width, 10);
}

#[test]
fn bad_pictures_are_errors() {
    let d = tempfile::tempdir().unwrap();
    let cases: [(&[u8], &str); 5] = [
        (b"P6\n3 2\n255\n", "header line 1"),
        (
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n",
            "header does not end",
        ),
        (
            b"#?RADIANCE\nEXPOSURE=abc\n\n-Y 1 +X 1\n\0\0\0\0",
            "header line 2",
        ),
        (b"#?RADIANCE\n\n-Y 2 X 3\n", "bad resolution line"),
        (
            b"#?RADIANCE\n\n-Y 2 +X 3\n\x80\x80\x80\x80",
            "scanline 0 (of 2)",
        ),
    ];
    for (bytes, want) in cases {
        let p = d.path().join("bad.hdr");
        std::fs::write(&p, bytes).unwrap();
        let e = Picture::read(&p).unwrap_err().to_string();
        assert!(
            e.contains(want) && e.contains("bad.hdr"),
            "{e:?} lacks {want:?}"
        );
    }
    let e = Picture::read(&d.path().join("missing.hdr"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.hdr"));
}

#[test]
fn pngs_are_written_and_look_right() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let p = render(e, d.path());
    let pic = Picture::read(&p).unwrap();
    let png = d.path().join("t.png");
    let ex = pic.write_png(&png, None).unwrap();
    assert!(ex > 0.0);
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (64, 43));
    // not blank, not saturated
    let px: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    let white = px.iter().filter(|p| p.iter().all(|&c| c == 255)).count();
    let black = px.iter().filter(|p| p.iter().all(|&c| c == 0)).count();
    assert!(
        white < px.len() / 10 && black < px.len() * 9 / 10,
        "white {white} black {black}"
    );

    let fcp = d.path().join("fc.png");
    let fc = FalseColor {
        unit: Unit::CdM2,
        max: Some(100.0),
        ..Default::default()
    };
    let s = pic.write_falsecolor_png(&fcp, &fc).unwrap();
    assert_eq!(s.max, 100.0);
    let img = image::open(&fcp).unwrap().to_rgb8();
    assert!(img.width() > 64 && img.height() >= 43);
    // The legend has black label pixels right of the colour bar.
    let dark = (64 + 40..img.width())
        .flat_map(|x| (0..img.height()).map(move |y| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 80))
        .count();
    assert!(dark > 50, "legend text pixels: {dark}");

    let vals: Vec<f64> = (0..12).map(|i| 100.0 * i as f64).collect();
    let gp = d.path().join("g.png");
    let s = picture::write_grid_falsecolor(
        &gp,
        &GridMap {
            values: &vals,
            nx: 4,
            ny: 3,
            cell: 30,
            caption: Some("window".into()),
            numbers: true,
        },
        &FalseColor {
            unit: Unit::Lux,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.max, 1000.0); // 99th percentile of 100..1100 (11 positive values) is the 10th
    let g = image::open(&gp).unwrap().to_rgb8();
    // cell (0,0) is value 0: the bottom colour of the ramp; cell (3,2) the top end
    assert_eq!(g.get_pixel(1, 1).0, picture::ramp(0.0));
    assert!(
        picture::write_grid_falsecolor(
            &gp,
            &GridMap {
                values: &vals,
                nx: 5,
                ny: 3,
                cell: 30,
                caption: None,
                numbers: false
            },
            &FalseColor::default()
        )
        .is_err()
    );
}

/// Pictures reordered by upstream protate (`+X M +Y N`: columns as scanlines) and mirrored by
/// `pflip -h` (`-Y N -X M`). Radiance's resolution string names the picture's X and Y axes,
/// so protate's output keeps every pixel at its X, Y position (upstream `pvalue` prints the
/// same coordinates for both files; only the storage order, and so a display that shows
/// scanlines as rows, turns); pflip -h (`-Y N -X M`: scanlines stored right to left) likewise.
#[test]
fn rotated_and_flipped_pictures_from_upstream() {
    let e = Engine::ensure().unwrap();
    let d = tempfile::tempdir().unwrap();
    let p = render(e, d.path());
    let t = Picture::read(&p).unwrap();
    let mut c = e.command("protate");
    c.arg(&p);
    let rp = d.path().join("r.hdr");
    std::fs::write(&rp, run(c)).unwrap();
    assert!(std::fs::read(&rp).unwrap().windows(7).any(|w| w == b"+X     "), "protate wrote another orientation");
    let r = Picture::read(&rp).unwrap();
    assert_eq!((r.width, r.height), (t.width, t.height));
    for y in 0..r.height {
        for x in 0..r.width {
            assert_eq!(r.get(x, y), t.get(x, y), "reordered pixel ({x}, {y})");
        }
    }
    // The oracle: pvalue's position (x right, y up) of the brightest pixel of protate's file.
    let mut c = e.command("pvalue");
    c.args(["-h", "-H", "-b"]).arg(&rp);
    let text = String::from_utf8(run(c)).unwrap();
    let (mut best, mut at) = (-1.0f64, (0usize, 0usize));
    for l in text.lines() {
        let v: Vec<f64> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
        if v[2] > best {
            best = v[2];
            at = (v[0] as usize, v[1] as usize);
        }
    }
    let (mut ours, mut our_at) = (-1.0f64, (0usize, 0usize));
    for y in 0..r.height {
        for x in 0..r.width {
            let px = r.get(x, y);
            let b = 0.265 * px[0] as f64 + 0.670 * px[1] as f64 + 0.065 * px[2] as f64;
            if b > ours {
                ours = b;
                our_at = (x, r.height - 1 - y);
            }
        }
    }
    assert_eq!(our_at, at, "brightest pixel: ours (x, y from the bottom) vs pvalue's");
    let mut c = e.command("pflip");
    c.arg("-h").arg(&p);
    let fp = d.path().join("f.hdr");
    std::fs::write(&fp, run(c)).unwrap();
    assert!(std::fs::read(&fp).unwrap().windows(4).any(|w| w == b"-X  "), "pflip wrote another orientation");
    let f = Picture::read(&fp).unwrap();
    for y in 0..f.height {
        for x in 0..f.width {
            assert_eq!(f.get(x, y), t.get(x, y), "flipped file, pixel ({x}, {y})");
        }
    }
}

/// Old-style run-length repeats: (1, 1, 1, n) repeats the previous pixel n times, and
/// consecutive repeat codes count in higher bytes.
#[test]
fn old_style_run_lengths() {
    let mut b = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 300\n".to_vec();
    b.extend_from_slice(&[128, 64, 32, 129]); // (1.0, 0.5, 0.25) roughly
    b.extend_from_slice(&[1, 1, 1, 43]); // 43 more
    b.extend_from_slice(&[1, 1, 1, 1]); // then 1 << 8 = 256 more: 300 in all
    let pic = Picture::from_bytes(&b, "old.hdr").unwrap();
    assert_eq!(pic.width, 300);
    assert_eq!(pic.get(299, 0), pic.get(0, 0));
    assert!((pic.get(299, 0)[0] - 128.5 / 128.0).abs() < 1e-6);
    let mut short = b.clone();
    short.truncate(short.len() - 4);
    let e = Picture::from_bytes(&short, "old.hdr").unwrap_err().to_string();
    assert!(e.contains("old.hdr") && e.contains("scanline 0"), "{e}");
}
