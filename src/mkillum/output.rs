//! What the BSDF mode writes: data file names (upstream's rules), the `.cal` file that maps a
//! direction to a patch of the BSDF's output basis, the data files and the illum text.

use super::geometry::Frame;
use super::options::{Colour, OutputForm, Settings};
use super::scene::{Prim, fmt_e, write_prim};
use crate::basis::Basis;
use sha2::{Digest, Sha256};
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Data file names, as upstream picks them: base + number (none for the first) + `.dat`, with
/// `R`/`G`/`B` before the number for colour; numbering restarts when the base changes; with
/// `f=` files are overwritten, otherwise names of existing files are skipped.
#[derive(Debug, Default)]
pub struct Namer {
    counter: usize,
    reserved: HashSet<PathBuf>,
}

impl Namer {
    pub fn restart(&mut self) {
        self.counter = 0;
    }

    /// Names for one distribution: one file, or three for `c=d`.
    pub fn next(&mut self, st: &Settings, dir: &Path, colour: bool) -> Vec<String> {
        self.next_ext(st, dir, colour, "dat")
    }

    /// As `next`, with another extension (the cell-mean output's function file).
    pub fn next_ext(&mut self, st: &Settings, dir: &Path, colour: bool, ext: &str) -> Vec<String> {
        let names = |k: usize| -> Vec<String> {
            let num = if k == 0 { String::new() } else { k.to_string() };
            if colour {
                ["R", "G", "B"]
                    .iter()
                    .map(|c| format!("{}{c}{num}.{ext}", st.data_base))
                    .collect()
            } else {
                vec![format!("{}{num}.{ext}", st.data_base)]
            }
        };
        loop {
            let n = names(self.counter);
            self.counter += 1;
            let taken = n.iter().any(|f| {
                let p = dir.join(f);
                self.reserved.contains(&p) || (!st.data_explicit && p.exists())
            });
            if !taken || st.data_explicit {
                for f in &n {
                    self.reserved.insert(dir.join(f));
                }
                return n;
            }
        }
    }
}

/// Radiance's brightness of an RGB triple.
pub fn bright(c: [f64; 3]) -> f64 {
    0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2]
}

/// The name of our `.cal` file for a basis: readable, and unique per definition.
pub fn cal_name(b: &Basis) -> String {
    let slug: String = b
        .name()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let mut h = Sha256::new();
    h.update(b.to_string().as_bytes());
    let d = h.finalize();
    format!(
        "cfsrad_{slug}_{:02x}{:02x}{:02x}{:02x}.cal",
        d[0], d[1], d[2], d[3]
    )
}

/// Our own function file (not upstream's illum.cal): `cf_patch(x, y, z)` is the index of the
/// patch of the basis that holds a direction in the BSDF frame (mkillum's output calls it with
/// the surface's frame as constants, [`out_expr`]). `cf_out`, the same with the frame as nine
/// real arguments, is what outputs written before 36c9227 call: the file's name depends only
/// on the basis, so a rerun in their directory replaces it and they must still render.
/// The renderer evaluates it for every shadow ray that reaches the source, so the lookup is
/// a tree of comparisons with the basis's constants inlined: calc's `select` and a recursive
/// band search made it 4.8× slower (rcalc on 400 000 directions, EPFL 5°: 2.55 against 0.53 µs each).
pub fn cal_text(b: &Basis) -> String {
    let bands = b.bands();
    let mut s = String::new();
    let _ = writeln!(s, "{{ cfsrad mkillum: patch index of a direction in the angle basis");
    let _ = writeln!(s, "  \"{}\" ({} patches).", b.name(), b.len());
    let _ = writeln!(s, "  cf_patch(x,y,z) takes a direction in the BSDF frame (z = surface normal);");
    let _ = writeln!(s, "  cf_out is the emitted direction -D in the frame A1..A3 (x), A4..A6 (y),");
    let _ = writeln!(s, "  A7..A9 (z). Bands: theta in [tmin, tmax), patch k of a band centred on");
    let _ = writeln!(s, "  phi = 360*k/n. }}");
    let _ = writeln!(s, "cf_pos(v) = if(v, v, 0);");
    let _ = writeln!(s, "cf_deg(a) = a * 180 / 3.14159265358979323846;");
    let _ = writeln!(s, "cf_clamp(c) = if(c - 1, 1, if(-1 - c, -1, c));");
    let _ = writeln!(s, "cf_k(a, n) = a - floor(a / n) * n;");
    let _ = writeln!(s, "cf_pt(t, p) = {};", band_tree(bands, 0, bands.len() - 1));
    let _ = writeln!(
        s,
        "cf_patch(x, y, z) = cf_pt(cf_deg(acos(cf_clamp(z / sqrt(x*x + y*y + z*z)))), cf_deg(atan2(y, x)));"
    );
    let _ = writeln!(
        s,
        "cf_out = cf_patch(-(Dx*A1 + Dy*A2 + Dz*A3), -(Dx*A4 + Dy*A5 + Dz*A6), -(Dx*A7 + Dy*A8 + Dz*A9));"
    );
    s
}

/// The patch of (θ = t, φ = p in degrees, p in (-180, 180]) among bands lo..=hi: a binary
/// search on the bands' lower θ (t ≥ tmin goes up, as [`Basis::band_of_theta`]), then the
/// band's patch (φ rounded to the nearest of its n centres, taken modulo n).
fn band_tree(bands: &[crate::basis::Band], lo: usize, hi: usize) -> String {
    if lo == hi {
        let b = &bands[lo];
        return match b.nphis {
            1 => b.first.to_string(),
            n => format!("{} + cf_k(floor(p * {n} / 360 + .5), {n})", b.first),
        };
    }
    let mid = (lo + hi).div_ceil(2);
    format!(
        "if({} - t, {}, {})",
        bands[mid].tmin,
        band_tree(bands, lo, mid - 1),
        band_tree(bands, mid, hi)
    )
}

/// The patch of the emitted direction −D in the surface's BSDF frame, the frame written into
/// the expression: the renderer parses a pattern's coordinate arguments as expressions, and
/// constants cost less per evaluation than nine real arguments (`cf_out`'s A1..A9).
fn out_expr(frame: &[[f64; 3]; 3]) -> String {
    let axis = |v: &[f64; 3]| format!("-(Dx*({:.9})+Dy*({:.9})+Dz*({:.9}))", v[0], v[1], v[2]);
    format!("cf_patch({},{},{})", axis(&frame[0]), axis(&frame[1]), axis(&frame[2]))
}

/// A one-dimensional data file over the patch index 0 .. n-1 (Radiance interpolates
/// between grid points; at the integer indices the lookup gives, the values are exact).
pub fn data_text(values: &[f64]) -> String {
    let n = values.len();
    let mut s = format!("1\n0 {} {}\n\n", n - 1, n);
    for (k, v) in values.iter().enumerate() {
        s.push(' ');
        s.push_str(&fmt_e(*v));
        if k % 5 == 4 || k + 1 == n {
            s.push('\n');
        }
    }
    s
}

/// What a BSDF surface becomes.
pub struct Emitter<'a> {
    pub prim: &'a Prim,
    pub frame: Frame,
    pub settings: &'a Settings,
    /// Outgoing radiance per row of the output basis, RGB.
    pub radiance: &'a [[f64; 3]],
    pub rows: &'a Basis,
}

/// Projected-solid-angle mean of the outgoing radiance (exitance / π).
pub fn average(radiance: &[[f64; 3]], rows: &Basis) -> [f64; 3] {
    let w = rows.proj_solid_angles();
    let mut a = [0.0; 3];
    for (l, w) in radiance.iter().zip(&w) {
        for c in 0..3 {
            a[c] += l[c] * w;
        }
    }
    a.map(|v| v / std::f64::consts::PI)
}

/// Files to write and text to output for one emitter; None when it is below `b=`.
pub struct Emitted {
    pub text: String,
    pub files: Vec<(String, String)>,
}

pub fn emit(e: &Emitter, namer: &mut Namer, dir: &Path) -> Option<Emitted> {
    let st = e.settings;
    let avg = average(e.radiance, e.rows);
    // Not above b= (a NaN brightness is not above it either).
    if bright(avg).partial_cmp(&st.min_bright) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    if st.output_form == OutputForm::CellMean && super::emit_cellmean::parallelogram(&e.prim.rargs).is_some() {
        return super::emit_cellmean::emit(e, namer, dir);
    }
    let m = &st.material;
    let mut text = String::new();
    let mut files = Vec::new();
    let uniform = e
        .radiance
        .iter()
        .all(|l| (0..3).all(|c| (l[c] - e.radiance[0][c]).abs() <= 1e-9 * e.radiance[0][c].abs()));
    let colour = match st.colour {
        Colour::None => {
            let b = bright(avg);
            [b, b, b]
        }
        _ => avg,
    };
    let modifier = if uniform || e.rows.len() < 2 {
        "void".to_string()
    } else {
        let cal = cal_name(e.rows);
        files.push((cal.clone(), cal_text(e.rows)));
        let frame = [e.frame.x, e.frame.y, e.frame.z];
        let mut head = String::new();
        if st.colour == Colour::Distribution {
            let names = namer.next(st, dir, true);
            for (c, name) in names.iter().enumerate() {
                let v: Vec<f64> = e
                    .radiance
                    .iter()
                    .map(|l| if avg[c] > 0.0 { l[c] / avg[c] } else { 0.0 })
                    .collect();
                files.push((name.clone(), data_text(&v)));
            }
            let _ = write!(
                head,
                "\nvoid colordata {m}.dist\n8 cf_pos cf_pos cf_pos {} {} {}\n\t{cal} {}\n",
                names[0], names[1], names[2], out_expr(&frame)
            );
        } else {
            let names = namer.next(st, dir, false);
            let b = bright(avg);
            let v: Vec<f64> = e.radiance.iter().map(|l| bright(*l) / b).collect();
            files.push((names[0].clone(), data_text(&v)));
            let _ = write!(
                head,
                "\nvoid brightdata {m}.dist\n4 cf_pos {}\n\t{cal} {}\n",
                names[0], out_expr(&frame)
            );
        }
        head.push_str("0\n0\n");
        text.push_str(&head);
        format!("{m}.dist")
    };
    write_emitting_surface(&mut text, e, st.light, &modifier, m, colour);
    Some(Emitted { text, files })
}

/// The `light`/`illum` material `m` (modified by the distribution `modifier`, with the
/// surface's own material as the illum's alternate) and the surface itself made of it.
pub(super) fn write_emitting_surface(text: &mut String, e: &Emitter, light: bool, modifier: &str, m: &str, colour: [f64; 3]) {
    let (kind, alt) = if light {
        ("light", "0".to_string())
    } else if e.prim.modifier == "void" {
        ("illum", "0".to_string())
    } else {
        ("illum", format!("1 {}", e.prim.modifier))
    };
    let _ = write!(
        text,
        "\n{modifier} {kind} {m}\n{alt}\n0\n3 {:.6} {:.6} {:.6}\n",
        colour[0], colour[1], colour[2]
    );
    let mut p = e.prim.clone();
    p.modifier = m.to_string();
    write_prim(&p, text);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{KLEMS_FULL, standard};

    #[test]
    fn names_follow_upstream() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("illum1.dat"), "").unwrap();
        let mut st = Settings::default();
        let mut n = Namer::default();
        let got: Vec<String> = (0..3)
            .map(|_| n.next(&st, d.path(), false).remove(0))
            .collect();
        assert_eq!(got, ["illum.dat", "illum2.dat", "illum3.dat"]);
        st.data_base = "ff".into();
        st.data_explicit = true;
        n.restart();
        std::fs::write(d.path().join("ffR.dat"), "").unwrap();
        assert_eq!(
            n.next(&st, d.path(), true),
            ["ffR.dat", "ffG.dat", "ffB.dat"]
        );
        assert_eq!(n.next(&st, d.path(), false), ["ff1.dat"]);
    }

    #[test]
    fn data_file_layout() {
        assert_eq!(
            data_text(&[1.0, 2.0, 0.5]),
            "1\n0 2 3\n\n 1.000000e+00 2.000000e+00 5.000000e-01\n"
        );
        let c = cal_text(&standard(KLEMS_FULL));
        // Klems Full: bands from θ 0, 5, 15 ... 75; the tree's first split at band 4 (θ 35).
        assert!(c.contains("cf_pt(t, p) = if(35 - t, if(15 - t, if(5 - t, 0, 1 + cf_k("), "{c}");
        assert!(c.contains("133 + cf_k(floor(p * 12 / 360 + .5), 12)"), "{c}");
    }
}
