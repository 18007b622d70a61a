//! Colour from CIE-X / CIE-Z blocks: R, G, B matrices in Radiance's primaries.
//!
//! Radiance's RGB has the primaries (x, y) R (0.640, 0.330), G (0.290, 0.600), B (0.150,
//! 0.060) and the equal-energy white (⅓, ⅓), so that X = Y = Z gives R = G = B = Y. The
//! matrix below is derived from those chromaticities (not copied from anywhere).

use super::Matrix;

/// The 3 × 3 matrix taking (X, Y, Z) to Radiance's (R, G, B).
pub fn xyz_to_rgb() -> [[f64; 3]; 3] {
    let prim = [(0.640, 0.330), (0.290, 0.600), (0.150, 0.060)];
    // Columns: each primary's XYZ at unit Y, scaled so that R = G = B = 1 is white (1, 1, 1).
    let col = |(x, y): (f64, f64)| [x / y, 1.0, (1.0 - x - y) / y];
    let p: Vec<[f64; 3]> = prim.iter().map(|&c| col(c)).collect();
    let m = [[p[0][0], p[1][0], p[2][0]], [p[0][1], p[1][1], p[2][1]], [p[0][2], p[1][2], p[2][2]]];
    let s = solve(&m, [1.0, 1.0, 1.0]);
    let rgb2xyz = [
        [m[0][0] * s[0], m[0][1] * s[1], m[0][2] * s[2]],
        [m[1][0] * s[0], m[1][1] * s[1], m[1][2] * s[2]],
        [m[2][0] * s[0], m[2][1] * s[1], m[2][2] * s[2]],
    ];
    invert(&rgb2xyz)
}

fn det(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

fn invert(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let d = det(m);
    // The adjugate (cofactors, transposed) over the determinant.
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let (a, b) = ((j + 1) % 3, (j + 2) % 3);
            let (c, e) = ((i + 1) % 3, (i + 2) % 3);
            (m[a][c] * m[b][e] - m[a][e] * m[b][c]) / d
        })
    })
}

fn solve(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    let inv = invert(m);
    [0, 1, 2].map(|i| inv[i][0] * v[0] + inv[i][1] * v[1] + inv[i][2] * v[2])
}

/// R, G, B matrices from X, Y, Z matrices of the same bases (negative channels count as 0,
/// as negative BSDF values do).
pub fn rgb_matrices(x: &Matrix, y: &Matrix, z: &Matrix) -> [Matrix; 3] {
    let k = xyz_to_rgb();
    let mut out = [y.clone(), y.clone(), y.clone()];
    for (n, ((a, b), c)) in x.data.iter().zip(&y.data).zip(&z.data).enumerate() {
        for (ch, m) in out.iter_mut().enumerate() {
            m.data[n] = (k[ch][0] * a + k[ch][1] * b + k[ch][2] * c).max(0.0);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_stays_white_and_primaries_come_back() {
        let k = xyz_to_rgb();
        for row in k {
            assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // The red primary at Y = 1: (x/y, 1, z/y) gives R only.
        let (x, y) = (0.640, 0.330);
        let v = [x / y, 1.0, (1.0 - x - y) / y];
        let rgb: Vec<f64> = k.iter().map(|r| r[0] * v[0] + r[1] * v[1] + r[2] * v[2]).collect();
        assert!(rgb[0] > 0.0 && rgb[1].abs() < 1e-9 && rgb[2].abs() < 1e-9, "{rgb:?}");
    }
}
