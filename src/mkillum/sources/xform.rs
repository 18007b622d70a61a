//! An instance's transform, as far as finding its light sources needs it.

use super::super::geometry::V3;

/// An instance's transform (xform's -t, -rx/-ry/-rz, -s, -mx/-my/-mz), applied in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Xform {
    /// Row-major 3 × 3 and a translation: p' = m p + t.
    m: [[f64; 3]; 3],
    t: V3,
    pub(super) scale: f64,
}

impl Xform {
    pub(super) fn identity() -> Xform {
        Xform {
            m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            t: [0.0; 3],
            scale: 1.0,
        }
    }
    #[allow(clippy::needless_range_loop)] // i, j: row and column of the 3 x 3 matrix
    pub(super) fn apply(&self, p: V3) -> V3 {
        let mut o = self.t;
        for i in 0..3 {
            for j in 0..3 {
                o[i] += self.m[i][j] * p[j];
            }
        }
        o
    }
    /// `self` followed by `outer`.
    #[allow(clippy::needless_range_loop)] // i, j, k: rows and columns of 3 x 3 matrices
    pub(super) fn then(&self, outer: &Xform) -> Xform {
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    m[i][j] += outer.m[i][k] * self.m[k][j];
                }
            }
        }
        Xform {
            m,
            t: outer.apply(self.t),
            scale: self.scale * outer.scale,
        }
    }
    pub(super) fn parse(args: &[String]) -> Result<Xform, String> {
        let mut x = Xform::identity();
        let mut k = 0;
        let num = |k: usize| -> Result<f64, String> {
            let w = args
                .get(k)
                .ok_or_else(|| format!("transform option '{}' lacks its value", args[k - 1]))?;
            w.parse::<f64>()
                .map_err(|_| format!("transform value '{w}' is not a number"))
        };
        while k < args.len() {
            let step = match args[k].as_str() {
                "-t" => {
                    let t = [num(k + 1)?, num(k + 2)?, num(k + 3)?];
                    k += 4;
                    Xform {
                        t,
                        ..Xform::identity()
                    }
                }
                a @ ("-rx" | "-ry" | "-rz") => {
                    let (s, c) = num(k + 1)?.to_radians().sin_cos();
                    k += 2;
                    let m = match a {
                        "-rx" => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
                        "-ry" => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
                        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
                    };
                    Xform {
                        m,
                        ..Xform::identity()
                    }
                }
                "-s" => {
                    let f = num(k + 1)?;
                    k += 2;
                    Xform {
                        m: [[f, 0.0, 0.0], [0.0, f, 0.0], [0.0, 0.0, f]],
                        scale: f.abs(),
                        ..Xform::identity()
                    }
                }
                a @ ("-mx" | "-my" | "-mz") => {
                    k += 1;
                    let mut m = Xform::identity().m;
                    let i = match a {
                        "-mx" => 0,
                        "-my" => 1,
                        _ => 2,
                    };
                    m[i][i] = -1.0;
                    Xform {
                        m,
                        ..Xform::identity()
                    }
                }
                other => {
                    return Err(format!(
                        "transform option '{other}' is not one mkillum follows to find light sources (use -t, -rx, -ry, -rz, -s, -mx, -my, -mz)"
                    ));
                }
            };
            x = x.then(&step);
        }
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_compose_in_order() {
        let a: Vec<String> = "-rz 90 -t 1 0 0 -s 2"
            .split(' ')
            .map(String::from)
            .collect();
        let x = Xform::parse(&a).unwrap();
        let p = x.apply([1.0, 0.0, 0.0]);
        // (1,0,0) → rz 90 → (0,1,0) → +x → (1,1,0) → ×2 → (2,2,0)
        assert!(
            (p[0] - 2.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12 && p[2].abs() < 1e-12,
            "{p:?}"
        );
        assert_eq!(x.scale, 2.0);
        assert!(Xform::parse(&["-a".to_string(), "3".to_string()]).is_err());
    }
}
