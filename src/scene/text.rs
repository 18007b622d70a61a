//! A scene as Radiance text: the room, its glazing, a CFS window's mkillum input, the sky.

use std::fmt::Write as _;
use std::path::Path;

use super::{MkillumSettings, Pane, Scene, Window};
use crate::radiance::gensky::Sky;

/// Radiance `glass` transmissivity for a normal-incidence transmittance (Radiance's manual
/// gives this inversion of the Fresnel model of its glass material).
pub fn glass_transmissivity(t: f64) -> f64 {
    ((0.8402528435 + 0.0072522239 * t * t).sqrt() - 0.9166530661) / 0.0036261119 / t
}

fn fmt_poly(out: &mut String, mat: &str, name: &str, v: &[[f64; 3]]) {
    let _ = writeln!(out, "{mat} polygon {name}\n0\n0\n{}", v.len() * 3);
    for p in v {
        let _ = writeln!(out, "  {} {} {}", p[0], p[1], p[2]);
    }
}

impl Scene {
    /// Scene text of the room: materials and surfaces, the façade cut around the windows.
    pub fn room_text(&self) -> String {
        let Some(r) = &self.room else {
            return String::new();
        };
        let mut s = String::new();
        for (m, v) in [
            ("ceiling_mat", r.ceiling),
            ("wall_mat", r.walls),
            ("floor_mat", r.floor),
        ] {
            let _ = writeln!(s, "void plastic {m}\n0\n0\n5 {v} {v} {v} 0 0\n");
        }
        let (w, d, h) = (r.width, r.depth, r.height);
        // normals point into the room
        fmt_poly(
            &mut s,
            "floor_mat",
            "floor",
            &[[0.0, 0.0, 0.0], [0.0, d, 0.0], [w, d, 0.0], [w, 0.0, 0.0]],
        );
        fmt_poly(
            &mut s,
            "ceiling_mat",
            "ceiling",
            &[[0.0, 0.0, h], [w, 0.0, h], [w, d, h], [0.0, d, h]],
        );
        fmt_poly(
            &mut s,
            "wall_mat",
            "back_wall",
            &[[0.0, d, 0.0], [0.0, d, h], [w, d, h], [w, d, 0.0]],
        );
        fmt_poly(
            &mut s,
            "wall_mat",
            "west_wall",
            &[[0.0, 0.0, 0.0], [0.0, 0.0, h], [0.0, d, h], [0.0, d, 0.0]],
        );
        fmt_poly(
            &mut s,
            "wall_mat",
            "east_wall",
            &[[w, 0.0, 0.0], [w, d, 0.0], [w, d, h], [w, 0.0, h]],
        );
        // The façade as rectangles around the openings: cut along every window edge.
        let mut xs = vec![0.0, w];
        let mut zs = vec![0.0, h];
        for win in &self.windows {
            xs.extend([win.x0, win.x1]);
            zs.extend([win.z0, win.z1]);
        }
        let tidy = |v: &mut Vec<f64>| {
            v.sort_by(|a, b| a.total_cmp(b));
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        };
        tidy(&mut xs);
        tidy(&mut zs);
        let mut k = 0;
        for zi in 0..zs.len() - 1 {
            for xi in 0..xs.len() - 1 {
                let (xa, xb, za, zb) = (xs[xi], xs[xi + 1], zs[zi], zs[zi + 1]);
                let (xm, zm) = ((xa + xb) / 2.0, (za + zb) / 2.0);
                if self
                    .windows
                    .iter()
                    .any(|o| o.x0 < xm && xm < o.x1 && o.z0 < zm && zm < o.z1)
                {
                    continue;
                }
                fmt_poly(
                    &mut s,
                    "wall_mat",
                    &format!("facade.{k}"),
                    &[[xa, 0.0, za], [xb, 0.0, za], [xb, 0.0, zb], [xa, 0.0, zb]],
                );
                k += 1;
            }
        }
        s
    }

    /// Scene text of the glass windows.
    pub fn glazing_text(&self) -> String {
        let mut s = String::new();
        for w in &self.windows {
            if let Pane::Glass { transmittance } = w.pane {
                let tn = glass_transmissivity(transmittance);
                let _ = writeln!(
                    s,
                    "# {}: transmittance {transmittance}\nvoid glass {}_glass\n0\n0\n3 {tn:.4} {tn:.4} {tn:.4}\n",
                    w.name, w.name
                );
                fmt_poly(&mut s, &format!("{}_glass", w.name), &w.name, &w.vertices());
            }
        }
        s
    }

    /// The mkillum input for a CFS window: the `#@mkillum` line and the void polygon.
    pub fn cfs_text(w: &Window, xml: &Path, st: &MkillumSettings) -> String {
        let mut s = format!(
            "#@mkillum i=void c=d d={} s={} {} u={}",
            xml.display(),
            st.samples,
            if st.lights { "l+" } else { "l-" },
            st.up
        );
        for e in &st.extra {
            s.push(' ');
            s.push_str(e);
        }
        s.push('\n');
        fmt_poly(&mut s, "void", &w.name, &w.vertices());
        s
    }

    /// The sky text: gensky's output, the sky and ground glows.
    pub fn sky_text(sky: &Sky) -> String {
        Scene::sky_text_with(sky, true)
    }

    pub(super) fn sky_text_with(sky: &Sky, glows: bool) -> String {
        if !glows {
            return format!("{}\n", sky.text.trim_end());
        }
        format!(
            "{}\nskyfunc glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\n\
             skyfunc glow ground_glow\n0\n0\n4 1 1 1 0\n\nground_glow source ground\n0\n0\n4 0 0 -1 180\n",
            sky.text.trim_end()
        )
    }

}
