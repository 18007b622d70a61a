//! Tensor-tree BSDFs (`IncidentDataStructure` `TensorTree3` / `TensorTree4`), as upstream
//! Radiance reads them, and their conversion to matrices in our bases.
//!
//! The format, as upstream defines it (docs/bsdf-files.md has the checks against upstream):
//!
//! - Each `WavelengthDataBlock` has `AngleBasis` `LBNL/Shirley-Chiu` and a ScatteringData
//!   that is one node: `{` then either 2^d child nodes (d = 3 or 4) or a grid of 2^(d·k)
//!   values, then `}`; a comma may follow any value or node.
//! - Coordinates are in [0, 1)^d. Child n holds the upper half of coordinate i where bit i of
//!   n is set; in a grid, coordinate 0 varies slowest (index = ((c0·G + c1)·G + c2)·G + c3).
//! - TensorTree4: (c0, c1) = disk-to-square of (−in.x, −in.y), (c2, c3) = of (out.x, out.y),
//!   with Shirley and Chiu's concentric map; `in` points towards the source.
//! - TensorTree3 (isotropic): c0 = ½ − ½·|in.xy| (only [0, ½) is used), (c1, c2) = square of
//!   `out` turned about the normal by −atan2(−in.y, −in.x).
//! - The value is the leaf's (nearest, no interpolation); negative values count as 0.
//! - Transmission blocks answer the reversed path too (reciprocity): a `Transmission Back`
//!   tree gives light going the other way by swapping `in` and `out`.
//! - Colour trees are CIE-u and CIE-v blocks (not CIE-X/Z); we use Visible (Y) only.

use super::{BsdfFile, Component, Direction, Error, Material, Matrix, Wavelength};
use crate::basis::Basis;
use quick_xml::events::Event;
use std::f64::consts::{FRAC_PI_4, PI};
use std::sync::Arc;

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Branch(Vec<Node>),
    /// log2 of the grid side, and the 2^(d·lg) values.
    Grid(u32, Vec<f32>),
}

/// One tree (one block).
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    pub ndim: usize,
    root: Node,
}

impl Tree {
    /// The leaf value at grid position `pos` (each in [0, 1)).
    pub fn lookup(&self, pos: &[f64]) -> f64 {
        let mut p = [0.0; 4];
        p[..self.ndim].copy_from_slice(&pos[..self.ndim]);
        let mut node = &self.root;
        loop {
            match node {
                Node::Branch(kids) => {
                    let mut n = 0;
                    for (i, c) in p.iter_mut().enumerate().take(self.ndim) {
                        let s = 2.0 * *c;
                        let t = (s >= 1.0) as usize;
                        n |= t << i;
                        *c = s - t as f64;
                    }
                    node = &kids[n];
                }
                Node::Grid(lg, v) => {
                    let g = 1usize << lg;
                    let mut idx = 0;
                    for c in p.iter().take(self.ndim) {
                        idx = idx * g + ((c * g as f64) as usize).min(g - 1);
                    }
                    return v[idx] as f64;
                }
            }
        }
    }

    /// Side of the smallest leaf cell, as a fraction of the unit square.
    pub fn smallest_leaf(&self) -> f64 {
        fn walk(n: &Node) -> f64 {
            match n {
                Node::Branch(k) => 0.5 * k.iter().map(walk).fold(1.0, f64::min),
                Node::Grid(lg, _) => 1.0 / (1u64 << lg) as f64,
            }
        }
        walk(&self.root)
    }

    /// Number of leaf values.
    pub fn leaves(&self) -> usize {
        fn walk(n: &Node) -> usize {
            match n {
                Node::Branch(k) => k.iter().map(walk).sum(),
                Node::Grid(_, v) => v.len(),
            }
        }
        walk(&self.root)
    }
}

/// One block of a tensor-tree file.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeBlock {
    pub direction: Direction,
    pub tree: Tree,
}

/// A tensor-tree file: its Visible blocks, and one-line notes on what was left out.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeFile {
    pub material: Material,
    pub ndim: usize,
    pub blocks: Vec<TreeBlock>,
    pub notes: Vec<String>,
}

impl TreeFile {
    pub fn block(&self, d: Direction) -> Option<&TreeBlock> {
        self.blocks.iter().find(|b| b.direction == d)
    }

    /// Both transmission blocks as matrices in `cols` × `rows` (see [`to_matrix`]), the one
    /// the file lacks through reciprocity, as bsdf2klems writes them; reflection blocks are
    /// left out (notes say so).
    pub fn to_bsdf_file(&self, cols: &Arc<Basis>, rows: &Arc<Basis>) -> (BsdfFile, Vec<String>) {
        let mut notes = Vec::new();
        let mut components = Vec::new();
        let (tf, tb) = (Direction::TransmissionFront, Direction::TransmissionBack);
        for d in [tf, tb] {
            let other = if d == tf { tb } else { tf };
            let (src, note) = match (self.block(d), self.block(other)) {
                (Some(b), _) => (b, None),
                (None, Some(b)) => (b, Some(format!("'{}' made from the '{}' tree by reciprocity (as Radiance)", d.as_str(), other.as_str()))),
                (None, None) => continue,
            };
            notes.extend(note);
            components.push(Component {
                direction: d,
                wavelength: Wavelength::Visible,
                matrix: to_matrix_as(src, d, cols.clone(), rows.clone(), None),
            });
        }
        for b in &self.blocks {
            if matches!(b.direction, Direction::ReflectionFront | Direction::ReflectionBack) {
                notes.push(format!("'{}' tensor tree not converted (transmission only)", b.direction.as_str()));
            }
        }
        (BsdfFile { material: self.material.clone(), components }, notes)
    }
}

/// Shirley and Chiu's concentric map from the unit disk to [0, 1)².
pub fn disk_to_square(x: f64, y: f64) -> [f64; 2] {
    let r = (x * x + y * y).sqrt();
    let mut phi = y.atan2(x);
    if phi < -FRAC_PI_4 {
        phi += 2.0 * PI;
    }
    let (a, b) = if phi < FRAC_PI_4 {
        (r, phi * r / FRAC_PI_4)
    } else if phi < 3.0 * FRAC_PI_4 {
        (-(phi - 2.0 * FRAC_PI_4) * r / FRAC_PI_4, r)
    } else if phi < 5.0 * FRAC_PI_4 {
        (-r, -(phi - 4.0 * FRAC_PI_4) * r / FRAC_PI_4)
    } else {
        ((phi - 6.0 * FRAC_PI_4) * r / FRAC_PI_4, -r)
    };
    [0.5 * (a + 1.0), 0.5 * (b + 1.0)]
}

/// The inverse: [0, 1)² to the unit disk.
pub fn square_to_disk(u: f64, v: f64) -> [f64; 2] {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    let (r, phi) = if a > -b {
        if a > b { (a, FRAC_PI_4 * (b / a)) } else { (b, FRAC_PI_4 * (2.0 - a / b)) }
    } else if a < b {
        (-a, FRAC_PI_4 * (4.0 + b / a))
    } else if b != 0.0 {
        (-b, FRAC_PI_4 * (6.0 - a / b))
    } else {
        (0.0, 0.0)
    };
    [r * phi.cos(), r * phi.sin()]
}

/// The grid position of a pair of Radiance vectors (`inv` towards the source, `outv` away),
/// after upstream's side rules; None where the block does not apply.
pub fn grid_pos(b: &TreeBlock, inv: [f64; 3], outv: [f64; 3]) -> Option<[f64; 4]> {
    let (mut i, mut o) = (inv, outv);
    match b.direction {
        // Radiance's back-to-front transmission (it swaps the front and back of WINDOW).
        Direction::TransmissionFront => {
            if i[2] > 0.0 {
                if o[2] > 0.0 {
                    return None;
                }
                std::mem::swap(&mut i, &mut o);
            } else if o[2] < 0.0 {
                return None;
            }
        }
        Direction::TransmissionBack => {
            if o[2] > 0.0 {
                if i[2] > 0.0 {
                    return None;
                }
                std::mem::swap(&mut i, &mut o);
            } else if i[2] < 0.0 {
                return None;
            }
        }
        Direction::ReflectionBack => {
            if i[2] < 0.0 || o[2] < 0.0 {
                return None;
            }
        }
        Direction::ReflectionFront => {
            if i[2] > 0.0 || o[2] > 0.0 {
                return None;
            }
        }
    }
    Some(match b.tree.ndim {
        3 => {
            let a = -(-i[1]).atan2(-i[0]);
            let (s, c) = a.sin_cos();
            let (rx, ry) = (o[0] * c - o[1] * s, o[0] * s + o[1] * c);
            let sq = disk_to_square(rx, ry);
            [(0.5 - 1e-6) - 0.5 * (i[0] * i[0] + i[1] * i[1]).sqrt(), sq[0], sq[1], 0.0]
        }
        _ => {
            let a = disk_to_square(-i[0], -i[1]);
            let c = disk_to_square(o[0], o[1]);
            [a[0], a[1], c[0], c[1]]
        }
    })
}

/// f (sr⁻¹) for Radiance vectors; 0 where the block does not apply.
pub fn eval(b: &TreeBlock, inv: [f64; 3], outv: [f64; 3]) -> f64 {
    grid_pos(b, inv, outv).map_or(0.0, |p| b.tree.lookup(&p))
}

/// Radiance's (in, out) vectors for our matrix conventions of a block: column direction c
/// and row direction o, both with z > 0 in the block's own frame (conventions.md §4: the
/// column is the incident light's propagation direction). For `Transmission Back` the frame
/// is ours with z flipped (checked against bsdf2klems, docs/bsdf-files.md).
fn vectors(d: Direction, c: [f64; 3], o: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    match d {
        Direction::TransmissionFront => ([-c[0], -c[1], -c[2]], o),
        Direction::TransmissionBack => ([-c[0], -c[1], c[2]], [o[0], o[1], -o[2]]),
        // Not used for matrices (transmission only); kept consistent with the above.
        Direction::ReflectionBack => ([-c[0], -c[1], c[2]], o),
        Direction::ReflectionFront => ([-c[0], -c[1], -c[2]], [o[0], o[1], -o[2]]),
    }
}

/// Direction of the centre of cell (k, l) of an n × n grid over the Shirley–Chiu square.
fn cell_dir(k: usize, l: usize, n: usize) -> [f64; 3] {
    let d = square_to_disk((k as f64 + 0.5) / n as f64, (l as f64 + 0.5) / n as f64);
    [d[0], d[1], (1.0 - d[0] * d[0] - d[1] * d[1]).max(0.0).sqrt()]
}

/// Sampling resolution: outgoing cells at least as fine as the tree's finest leaf (so that
/// Σ f · π/N² is the tree's exact hemispherical integral), within [64, 256]; incident 32.
fn resolution(t: &Tree) -> (usize, usize) {
    let leaf = (1.0 / t.smallest_leaf()).round() as usize;
    (32, leaf.next_power_of_two().clamp(64, 256))
}

/// For `to_matrix`: enough outgoing cells that the smallest row patch holds about 16, a
/// power of two no coarser than `n` and no finer than 512.
fn resolution_for(rows: &Basis, n: usize) -> usize {
    let wmin = rows.proj_solid_angles().into_iter().fold(f64::INFINITY, f64::min);
    let need = (16.0 * PI / wmin).sqrt().ceil() as usize;
    need.next_power_of_two().clamp(n, 512)
}

/// Hemispherical transmittance (or reflectance) for incident light propagating along the
/// column direction `c` (z > 0, our frame for the block), exact for the tree at resolution
/// `n_out` (a multiple of its finest leaf).
pub fn hemispherical(b: &TreeBlock, c: [f64; 3], n_out: usize) -> f64 {
    let mut s = 0.0;
    for k in 0..n_out {
        for l in 0..n_out {
            let o = cell_dir(k, l, n_out);
            let (i, ov) = vectors(b.direction, c, o);
            s += eval(b, i, ov);
        }
    }
    s * PI / (n_out * n_out) as f64
}

/// Hemispherical values over a fine grid of incidences (n × n cells of the square for
/// TensorTree4, n radial steps for TensorTree3): (largest, smallest, incidence θ of the
/// largest in degrees). Comparable to checkBSDF's "Max. Tot. Dir" (it averages 1/32 boxes).
pub fn hemispherical_extrema(b: &TreeBlock) -> (f64, f64, f64) {
    let (n_in, n_out) = resolution(&b.tree);
    let (mut hi, mut lo, mut at) = (f64::NEG_INFINITY, f64::INFINITY, 0.0);
    let mut visit = |c: [f64; 3]| {
        let t = hemispherical(b, c, n_out);
        if t > hi {
            hi = t;
            at = c[2].clamp(-1.0, 1.0).acos().to_degrees();
        }
        lo = lo.min(t);
    };
    if b.tree.ndim == 3 {
        for k in 0..n_in {
            // Radial cells of c0 over [0, ½): sin θ = 1 − 2·c0.
            let s = 1.0 - (k as f64 + 0.5) / n_in as f64;
            visit([s, 0.0, (1.0 - s * s).max(0.0).sqrt()]);
        }
    } else {
        for k in 0..n_in {
            for l in 0..n_in {
                visit(cell_dir(k, l, n_in));
            }
        }
    }
    (hi, lo, at)
}

/// The block as a matrix in our conventions for its direction, f(o, c) averaged over the
/// columns' incident cells and integrated over the rows' outgoing cells: for every column,
/// Σ_o f(o, c) Ω(o) is the tree's hemispherical value averaged over the column (exactly, up
/// to the incident sampling). `res` overrides the resolution: (incident directions per side of each column, outgoing
/// cells per side of the square).
pub fn to_matrix(b: &TreeBlock, cols: Arc<Basis>, rows: Arc<Basis>, res: Option<(usize, usize)>) -> Matrix {
    to_matrix_as(b, b.direction, cols, rows, res)
}

/// [`to_matrix`] for the matrix of direction `as_dir`: a transmission tree gives the other
/// transmission direction through reciprocity (upstream's swap of in and out), which keeps
/// the per-column conservation that reversing a converted matrix would lose.
pub fn to_matrix_as(b: &TreeBlock, as_dir: Direction, cols: Arc<Basis>, rows: Arc<Basis>, res: Option<(usize, usize)>) -> Matrix {
    let (n_in, n_out) = res.unwrap_or_else(|| (4, resolution_for(&rows, resolution(&b.tree).1)));
    let outs: Vec<([f64; 3], usize)> = (0..n_out)
        .flat_map(|k| (0..n_out).map(move |l| (k, l)))
        .filter_map(|(k, l)| {
            let o = cell_dir(k, l, n_out);
            rows.patch_of(o).map(|r| (o, r))
        })
        .collect();
    let ninc = cols.len();
    let mut acc = vec![0.0; rows.len() * ninc];
    let mut count = vec![0usize; ninc];
    let add = |c: [f64; 3], col: usize, acc: &mut [f64], count: &mut [usize]| {
        count[col] += 1;
        for (o, r) in &outs {
            let (i, ov) = vectors(as_dir, c, *o);
            let f = eval(b, i, ov);
            if f != 0.0 {
                acc[r * ninc + col] += f;
            }
        }
    };
    // Columns: n_in × n_in directions stratified in projected solid angle over each patch.
    for col in 0..ninc {
        for k in 0..n_in {
            for l in 0..n_in {
                let c = cols.sample(col, (k as f64 + 0.5) / n_in as f64, (l as f64 + 0.5) / n_in as f64);
                add(c, col, &mut acc, &mut count);
            }
        }
    }
    // Rows: the average of f over the row's outgoing cells (the cells alias against the
    // patches, so counts differ from Ω/cell); then each column is scaled so that its
    // hemispherical value is the tree's exact integral over all cells.
    let mut nrow = vec![0usize; rows.len()];
    for (_, r) in &outs {
        nrow[*r] += 1;
    }
    let w = rows.proj_solid_angles();
    let cell = PI / (n_out * n_out) as f64;
    let mut m = Matrix::zeros(cols, rows);
    for col in 0..ninc {
        let exact: f64 = (0..w.len()).map(|r| acc[r * ninc + col]).sum::<f64>() * cell / count[col] as f64;
        let mut got = 0.0;
        for r in 0..w.len() {
            let v = if nrow[r] > 0 { acc[r * ninc + col] / (nrow[r] * count[col]) as f64 } else { 0.0 };
            m.data[r * ninc + col] = v;
            got += v * w[r];
        }
        if got > 0.0 {
            let k = exact / got;
            for r in 0..w.len() {
                m.data[r * ninc + col] *= k;
            }
        }
    }
    m
}

mod parse;
pub use parse::{is_tree, read_str};
#[cfg(test)]
use parse::{Ctx, parse_tree};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concentric_map_round_trips() {
        for k in 0..40 {
            for l in 0..40 {
                let (u, v) = ((k as f64 + 0.5) / 40.0, (l as f64 + 0.5) / 40.0);
                let d = square_to_disk(u, v);
                let s = disk_to_square(d[0], d[1]);
                assert!((s[0] - u).abs() < 1e-12 && (s[1] - v).abs() < 1e-12, "{u} {v} -> {d:?} -> {s:?}");
            }
        }
    }

    fn tree_text(nd: usize) -> String {
        // Root branch: child n holds value n everywhere.
        let kids: Vec<String> = (0..1 << nd).map(|n| format!("{{ {n} }}")).collect();
        format!("{{ {} }}", kids.join(",\n"))
    }

    #[test]
    fn branch_bits_and_grid_order() {
        let cx = Ctx { text: "", file: "t" };
        let (t, _) = parse_tree(&cx, &tree_text(4), 0, 4).unwrap();
        // Upper half of coordinate 0 only: child 1.
        assert_eq!(t.lookup(&[0.7, 0.2, 0.2, 0.2]), 1.0);
        assert_eq!(t.lookup(&[0.2, 0.2, 0.2, 0.7]), 8.0);
        // A grid of side 2 in 3 dimensions: coordinate 0 is the slowest.
        let (g, _) = parse_tree(&cx, "{ 0 1 2 3 4 5 6 7 }", 0, 3).unwrap();
        assert_eq!(g.lookup(&[0.7, 0.2, 0.2]), 4.0);
        assert_eq!(g.lookup(&[0.2, 0.2, 0.7]), 1.0);
    }

    #[test]
    fn broken_trees_say_where() {
        let text = "{ { 1 } { 2 } }";
        let cx = Ctx { text, file: "t.xml" };
        let e = parse_tree(&cx, text, 0, 3).unwrap_err().to_string();
        assert!(e.contains("needs 8 child nodes") && e.contains("t.xml:1:"), "{e}");
        let e = parse_tree(&cx, "{ 1 2 3 }", 0, 3).unwrap_err().to_string();
        assert!(e.contains("leaf grid of 3 values"), "{e}");
        let e = parse_tree(&cx, "{ 1 2 3 4 5 6 7 8", 0, 3).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        let e = parse_tree(&cx, "{ 1 } 5", 0, 3).unwrap_err().to_string();
        assert!(e.contains("after the end"), "{e}");
    }
}
