//! What the room-side reflection tests share: a Lambertian Klems matrix, and an output
//! without its reflecting layers.

use cfsrad::basis::{self, KLEMS_FULL};
use cfsrad::bsdf::Matrix;
use std::f64::consts::PI;

pub fn lambertian(v: f64) -> Matrix {
    let k = basis::standard(KLEMS_FULL);
    let mut m = Matrix::zeros(k.clone(), k);
    m.data.iter_mut().for_each(|x| *x = v / PI);
    m
}

/// Drops the reflecting layers (each a `BRTDfunc` and its surface `NAME.refl`) from an output.
pub fn without_layer(text: &str) -> String {
    let mut t = text.to_string();
    while let Some(a) = t.find("\nvoid BRTDfunc ") {
        let b = a + t[a..].find(".refl\n0\n0\n").expect("the layer's surface");
        let end = t[b..].find("\n\n").map_or(t.len(), |k| b + k + 1);
        t = format!("{}{}", &t[..a], &t[end..]);
    }
    t
}
