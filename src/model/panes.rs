//! A window's panes as the annual method needs them: points spread over all panes by area
//! (just outside, for rays toward the sky), and the panes as Radiance text under a modifier
//! of cfsrad's own (a glow receiver, a black closure).

use rand::Rng;

use super::Window;
use super::geometry::{Polygon, plane_axes};
use crate::mkillum::geometry::{V3, add, dot, scale, sub};

/// `n` points (about: at least one per pane) jittered over the window's panes, each pane's
/// share by its area, moved `offset` model units off the panes to the side away from the
/// room. Stratified on each pane's bounding rectangle, points outside a pane drawn again.
pub fn exterior_points(w: &Window, n: usize, offset: f64, rng: &mut impl Rng) -> Vec<V3> {
    let total = w.area();
    let out_n = scale(w.room_normal, -offset);
    let mut pts = Vec::with_capacity(n + w.polygons.len());
    for p in &w.polygons {
        let k = ((n as f64 * p.area() / total).round() as usize).max(1);
        pts.extend(pane_points(p, k, rng).into_iter().map(|q| add(q, out_n)));
    }
    pts
}

/// About `n` stratified points on the window's panes (at least one per pane), each with the
/// area it stands for: the quadrature of an integral over the window.
pub fn area_samples(w: &Window, n: usize, rng: &mut impl Rng) -> Vec<(V3, f64)> {
    let total = w.area();
    let mut out = Vec::with_capacity(n + w.polygons.len());
    for p in &w.polygons {
        let k = ((n as f64 * p.area() / total).round() as usize).max(1);
        let pts = pane_points(p, k, rng);
        let a = p.area() / pts.len() as f64;
        out.extend(pts.into_iter().map(|q| (q, a)));
    }
    out
}

/// `k` stratified points inside one polygon.
fn pane_points(p: &Polygon, k: usize, rng: &mut impl Rng) -> Vec<V3> {
    let (u, v) = plane_axes(p.normal());
    let o = p.vertices[0];
    let (mut u0, mut u1, mut v0, mut v1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for x in &p.vertices {
        let (a, b) = (dot(sub(*x, o), u), dot(sub(*x, o), v));
        (u0, u1, v0, v1) = (u0.min(a), u1.max(a), v0.min(b), v1.max(b));
    }
    let (du, dv) = ((u1 - u0).max(1e-12), (v1 - v0).max(1e-12));
    let nu = ((k as f64 * du / dv).sqrt().round() as usize).clamp(1, k);
    let nv = k.div_ceil(nu);
    let at = |a: f64, b: f64| add(o, add(scale(u, u0 + a * du), scale(v, v0 + b * dv)));
    let mut out = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            // A cell outside a non-rectangular pane: a few more tries in the same cell, then
            // anywhere in the pane.
            let mut q = None;
            for _ in 0..16 {
                let c = at((i as f64 + rng.r#gen::<f64>()) / nu as f64, (j as f64 + rng.r#gen::<f64>()) / nv as f64);
                if p.contains(c) {
                    q = Some(c);
                    break;
                }
            }
            while q.is_none() {
                let c = at(rng.r#gen(), rng.r#gen());
                if p.contains(c) {
                    q = Some(c);
                }
            }
            out.extend(q);
        }
    }
    out
}

/// The window's panes (facing the room) as polygons of `modifier`, named `{prefix}_{k}`.
pub fn panes_text(w: &Window, modifier: &str, prefix: &str) -> String {
    let mut s = String::new();
    for (k, p) in w.room_polygons().iter().enumerate() {
        s += &format!("{modifier} polygon {prefix}_{k}\n0\n0\n{}\n", p.len() * 3);
        for v in p {
            s += &format!("  {} {} {}\n", v[0], v[1], v[2]);
        }
        s.push('\n');
    }
    s
}

/// The window's `up` as rfluxmtx takes it (`u=ux,uy,uz`).
pub fn up_text(w: &Window) -> String {
    let u = w.up_vector;
    format!("{},{},{}", u[0], u[1], u[2])
}
