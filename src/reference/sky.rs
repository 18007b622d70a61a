//! Skies as radiance functions, read from the text gensky and gendaylit write.
//!
//! The distributions are the published ones: the CIE clear sky (Kittler; CIE 110-1994,
//! gradation 1 − e^(−0.32/cos Z), indicatrix 0.91 + 10 e^(−3γ) + 0.45 cos²γ), the CIE
//! overcast sky (Moon & Spencer, (1 + 2 cos Z)/3), the uniform sky, the intermediate sky
//! gensky makes (Matsuura's), and the Perez all-weather model (Perez, Seals & Michalsky 1993,
//! (1 + a e^(b/cos Z))(1 + c e^(dγ) + e cos²γ)). The numbers that scale them (zenith
//! brightness, normalisations, ground brightness, Perez coefficients, sun direction) are
//! not recomputed: they are read from the `brightfunc skyfunc` arguments the programs print,
//! so the radiance here is the radiance those programs' skies put into a scene.
//!
//! Conventions of those skies that a reference must follow (checked against upstream
//! `rtrace -ab 0` rays into the sky, `tests/reference.rs`):
//! - one function covers sky and ground: below the horizon it tends to the ground
//!   brightness, blended with the sky's value with weights (1.01 + z)^10 and (1.01 + z)^−10
//!   (z = the direction's vertical component), so that the horizon has no step;
//! - the gradation terms are not evaluated below z = 0.01 (clear: the factor is 1 there;
//!   Perez: z is held at 0.01).

use super::{Error, V3, dot};

/// gensky's CIE distributions (`brightfunc` first argument 1..4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CieKind {
    Clear,
    Overcast,
    Uniform,
    Intermediate,
}

/// A sky's radiance (W sr⁻¹ m⁻², Radiance's units) as a function of the direction toward it.
#[derive(Debug, Clone, PartialEq)]
pub enum SkyModel {
    /// The same radiance in every direction, sky and ground alike.
    Constant(f64),
    /// gensky: `brightfunc skyfunc 2 skybr skybright.cal 0 {3|7} kind zenith ground [norm sx sy sz]`.
    Cie { kind: CieKind, zenith: f64, ground: f64, norm: f64, sun: V3 },
    /// gendaylit: `brightfunc skyfunc 2 skybright perezlum.cal 0 10 norm ground a b c d e sx sy sz`.
    Perez { norm: f64, ground: f64, coef: [f64; 5], sun: V3 },
}

impl SkyModel {
    /// Radiance arriving from direction `s` (unit vector toward the sky; world frame, z up).
    pub fn radiance(&self, s: V3) -> f64 {
        let z = s[2];
        let (sky, ground) = match *self {
            SkyModel::Constant(l) => return l,
            SkyModel::Cie { kind, zenith, ground, norm, sun } => {
                let cg = dot(s, sun).clamp(-1.0, 1.0);
                let g = cg.acos();
                let sky = match kind {
                    CieKind::Clear => {
                        let grad = if z > 0.01 { 1.0 - (-0.32 / z).exp() } else { 1.0 };
                        zenith * (0.91 + 10.0 * (-3.0 * g).exp() + 0.45 * cg * cg) * grad / norm
                    }
                    CieKind::Overcast => zenith * (1.0 + 2.0 * z) / 3.0,
                    CieKind::Uniform => zenith,
                    CieKind::Intermediate => {
                        let eta = z.clamp(-1.0, 1.0).acos();
                        let zt = sun[2].clamp(-1.0, 1.0).acos();
                        zenith * ((1.35 * (5.631 - 3.59 * eta).sin() + 3.12) * (4.396 - 2.6 * zt).sin() + 6.37 - eta)
                            / 2.326
                            * (-0.563 * g * ((2.629 - eta) * (1.562 - zt) + 0.812)).exp()
                            / norm
                    }
                };
                (sky, ground)
            }
            SkyModel::Perez { norm, ground, coef: [a, b, c, d, e], sun } => {
                let cg = dot(s, sun).clamp(-1.0, 1.0);
                let g = cg.acos();
                let zz = if z > 0.01 { z } else { 0.01 };
                (norm * (1.0 + a * (b / zz).exp()) * (1.0 + c * (d * g).exp() + e * cg * cg), ground)
            }
        };
        let (wa, wb) = ((z + 1.01).powi(10), (z + 1.01).powi(-10));
        (wa * sky + wb * ground) / (wa + wb)
    }
}

/// A distant light source (`light` + `source`): radiance and angular diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sun {
    /// Unit vector toward the sun (world frame).
    pub direction: V3,
    /// The `light` radiance (first channel; gensky's are grey).
    pub radiance: f64,
    /// Angular diameter in degrees (gensky 0.5, gendaylit 0.533).
    pub diameter: f64,
}

impl Sun {
    /// Solid angle of the disk, 2π(1 − cos(d/2)): what Radiance multiplies a distant
    /// source's radiance by.
    pub fn solid_angle(&self) -> f64 {
        2.0 * std::f64::consts::PI * (1.0 - (0.5 * self.diameter.to_radians()).cos())
    }
    /// Irradiance on a surface facing the sun.
    pub fn normal_irradiance(&self) -> f64 {
        self.radiance * self.solid_angle()
    }
}

/// What a gensky/gendaylit text puts into a scene: the sky function (used for the sky and
/// the ground glows alike, as `Scene::sky_text` does) and the sun, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Daylight {
    pub sky: Option<SkyModel>,
    pub sun: Option<Sun>,
}

impl Daylight {
    /// A uniform sky of radiance `l` over every exterior direction, no sun.
    pub fn uniform(l: f64) -> Daylight {
        Daylight { sky: Some(SkyModel::Constant(l)), sun: None }
    }
    /// The sky's radiance toward `s` (0 without a sky).
    pub fn sky_radiance(&self, s: V3) -> f64 {
        self.sky.as_ref().map_or(0.0, |m| m.radiance(s))
    }
    /// Only the sun (a `sun_only` scene).
    pub fn sun_only(&self) -> Daylight {
        Daylight { sky: None, sun: self.sun }
    }
    /// Only the sky.
    pub fn sky_only(&self) -> Daylight {
        Daylight { sky: self.sky.clone(), sun: None }
    }

    /// Reads gensky's or gendaylit's output text. `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Daylight, Error> {
        let prims = primitives(text, source)?;
        let bad = |line: usize, what: String| Error::Sky { file: source.to_string(), line, what };
        let mut sky = None;
        let mut sun = None;
        for p in &prims {
            match p.ptype.as_str() {
                "brightfunc" if p.name == "skyfunc" => {
                    let file = p.strings.get(1).map(String::as_str).unwrap_or("");
                    let r = &p.reals;
                    sky = Some(if file.ends_with("skybright.cal") {
                        let kind = match r.first().copied().map(|k| k.round() as i64) {
                            Some(1) => CieKind::Clear,
                            Some(2) => CieKind::Overcast,
                            Some(3) => CieKind::Uniform,
                            Some(4) => CieKind::Intermediate,
                            k => return Err(bad(p.line, format!("skybright.cal sky type {k:?}: expected 1, 2, 3 or 4"))),
                        };
                        let needs = if matches!(kind, CieKind::Clear | CieKind::Intermediate) { 7 } else { 3 };
                        if r.len() < needs {
                            return Err(bad(p.line, format!("skybright.cal needs {needs} real arguments, found {}", r.len())));
                        }
                        let (norm, sun) = if needs == 7 { (r[3], unit([r[4], r[5], r[6]])) } else { (1.0, [0.0, 0.0, 1.0]) };
                        SkyModel::Cie { kind, zenith: r[1], ground: r[2], norm, sun }
                    } else if file.ends_with("perezlum.cal") {
                        if r.len() < 10 {
                            return Err(bad(p.line, format!("perezlum.cal needs 10 real arguments, found {}", r.len())));
                        }
                        SkyModel::Perez { norm: r[0], ground: r[1], coef: [r[2], r[3], r[4], r[5], r[6]], sun: unit([r[7], r[8], r[9]]) }
                    } else {
                        return Err(bad(p.line, format!("skyfunc uses '{file}': only skybright.cal (gensky) and perezlum.cal (gendaylit) are known")));
                    });
                }
                "source" if p.modifier != "void" => {
                    let Some(l) = prims.iter().find(|q| q.ptype == "light" && q.name == p.modifier) else {
                        continue; // a glow source (sky, ground): not a sun
                    };
                    if p.reals.len() < 4 || l.reals.is_empty() {
                        return Err(bad(p.line, "a sun needs `source` with 4 reals and `light` with 3".into()));
                    }
                    sun = Some(Sun { direction: unit([p.reals[0], p.reals[1], p.reals[2]]), radiance: l.reals[0], diameter: p.reals[3] });
                }
                _ => {}
            }
        }
        if sky.is_none() && sun.is_none() {
            return Err(bad(1, "no `brightfunc skyfunc` and no sun found: is this gensky or gendaylit output?".into()));
        }
        Ok(Daylight { sky, sun })
    }
}

fn unit(v: V3) -> V3 {
    let n = dot(v, v).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// One Radiance primitive as read from a scene text (integer arguments skipped).
pub(crate) struct Prim {
    pub modifier: String,
    pub ptype: String,
    pub name: String,
    pub strings: Vec<String>,
    pub reals: Vec<f64>,
    pub line: usize,
}

/// Radiance primitives of a scene text (comments and `!` commands skipped).
pub(crate) fn primitives(text: &str, source: &str) -> Result<Vec<Prim>, Error> {
    let mut toks: Vec<(usize, &str)> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if t.starts_with('#') || t.starts_with('!') {
            continue;
        }
        toks.extend(t.split_whitespace().map(|w| (n + 1, w)));
    }
    let mut out = Vec::new();
    let mut k = 0;
    let next = |k: &mut usize, what: &str| -> Result<(usize, &str), Error> {
        let t = toks.get(*k).copied().ok_or_else(|| Error::Sky {
            file: source.to_string(),
            line: toks.last().map_or(1, |t| t.0),
            what: format!("the text ends where {what} was expected"),
        })?;
        *k += 1;
        Ok(t)
    };
    let count = |k: &mut usize, what: &str| -> Result<usize, Error> {
        let (line, t) = next(k, what)?;
        t.parse().map_err(|_| Error::Sky { file: source.to_string(), line, what: format!("expected {what}, found '{t}'") })
    };
    while k < toks.len() {
        let (line, modifier) = next(&mut k, "a modifier")?;
        let ptype = next(&mut k, "a primitive type")?.1.to_string();
        let name = next(&mut k, "a primitive name")?.1.to_string();
        let ns = count(&mut k, "the number of string arguments")?;
        let strings = (0..ns).map(|_| next(&mut k, "a string argument").map(|t| t.1.to_string())).collect::<Result<_, _>>()?;
        let ni = count(&mut k, "the number of integer arguments")?;
        for _ in 0..ni {
            next(&mut k, "an integer argument")?;
        }
        let nr = count(&mut k, "the number of real arguments")?;
        let mut reals = Vec::with_capacity(nr);
        for _ in 0..nr {
            let (l, t) = next(&mut k, "a real argument")?;
            reals.push(t.parse().map_err(|_| Error::Sky { file: source.to_string(), line: l, what: format!("expected a number, found '{t}'") })?);
        }
        out.push(Prim { modifier: modifier.to_string(), ptype, name, strings, reals, line });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_horizon_blend_is_continuous_and_tends_to_the_ground() {
        let m = SkyModel::Cie { kind: CieKind::Overcast, zenith: 30.0, ground: 4.0, norm: 1.0, sun: [0.0, 0.0, 1.0] };
        assert!((m.radiance([0.0, 0.0, -1.0]) - 4.0).abs() < 1e-3);
        assert!((m.radiance([0.0, 0.0, 1.0]) - 30.0).abs() < 1e-3 * 30.0);
        let a = m.radiance(unit([1.0, 0.0, 1e-6]));
        let b = m.radiance(unit([1.0, 0.0, -1e-6]));
        assert!((a - b).abs() < 1e-4);
    }
}
