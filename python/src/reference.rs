//! `cfsrad.reference.direct`: a window's direct light at sensors in a black room, exactly
//! (`cfsrad::reference::direct`), for scripted checks of any method.

use crate::Error;
use crate::bsdf::Bsdf;
use crate::call::interruptible;
use cfsrad::reference::{Daylight, Emitter, SunSpread, Window, direct::Distribution};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

/// The irradiance (W/m², Radiance's units: × 179 lm/W for illuminance) that one window sends
/// directly to each sensor of an otherwise black room, computed exactly (view-factor
/// integral over the window, no ray tracing; docs/reference.md).
///
/// window: the polygon's vertices, shape (k, 3), ordered so that the right-hand normal points
/// into the room; sensors: shape (n, 6), x y z dx dy dz per sensor (as rtrace reads them);
/// up: the BSDF up vector (mkillum's u=, world +Z by default). The window is one of:
/// bsdf= a Bsdf (its transmission front block) under sky=; lambertian= a constant radiance
/// (W/sr/m²); glass= Radiance glass of that transmissivity under sky=. sky: the text gensky
/// or gendaylit prints (sun included), or a number: a uniform sky of that radiance.
/// spread: how the sun enters a matrix: "column" (its own column, mkillum's default) or
/// "interpolated" (mkillum's x=i). Returns an array of shape (n,).
#[pyfunction]
#[pyo3(signature = (window, sensors, *, up=[0.0, 0.0, 1.0], bsdf=None, lambertian=None, glass=None, sky=None, spread="column"))]
#[allow(clippy::too_many_arguments)]
pub fn reference_direct<'py>(
    py: Python<'py>,
    window: PyReadonlyArray2<'py, f64>,
    sensors: PyReadonlyArray2<'py, f64>,
    up: [f64; 3],
    bsdf: Option<PyRef<'py, Bsdf>>,
    lambertian: Option<f64>,
    glass: Option<f64>,
    sky: Option<&Bound<'py, PyAny>>,
    spread: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let poly = rows::<3>(&window, "window")?;
    let pts = rows::<6>(&sensors, "sensors")?;
    let w = Window::new(&poly, up).map_err(|e| Error::new_err(e.to_string()))?;
    let light = match sky {
        None => None,
        Some(s) => Some(match s.extract::<f64>() {
            Ok(l) => Daylight::uniform(l),
            Err(_) => Daylight::parse(&s.extract::<String>()?, "(sky)").map_err(|e| Error::new_err(e.to_string()))?,
        }),
    };
    let need_sky = || light.clone().ok_or_else(|| Error::new_err("sky= is needed with bsdf= or glass="));
    let spread = match spread {
        "column" => SunSpread::Column,
        "interpolated" => SunSpread::Interpolated,
        s => return Err(Error::new_err(format!("spread '{s}': expected column or interpolated"))),
    };
    let emitter = match (bsdf, lambertian, glass) {
        (Some(b), None, None) => Emitter::matrix_window(w, &b.component("tf", "visible")?.matrix, &need_sky()?, spread),
        (None, Some(l), None) => Emitter::new(w, Distribution::Lambertian(l)),
        (None, None, Some(tn)) => Emitter::glass_window(w, tn, &need_sky()?),
        _ => return Err(Error::new_err("give exactly one of bsdf=, lambertian= or glass=")),
    };
    let e = interruptible(py, || {
        let mut v = Vec::with_capacity(pts.len());
        for s in &pts {
            cfsrad::interrupt::check()?;
            v.push(emitter.irradiance([s[0], s[1], s[2]], [s[3], s[4], s[5]]));
        }
        Ok(v)
    })?;
    Ok(e.into_pyarray(py))
}

/// The rows of an (n, N) array.
fn rows<const N: usize>(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<[f64; N]>> {
    let v = a.as_array();
    if v.ncols() != N {
        return Err(Error::new_err(format!("{what}: expected shape (n, {N}), got {:?}", v.shape())));
    }
    Ok(v.rows().into_iter().map(|r| std::array::from_fn(|k| r[k])).collect())
}
