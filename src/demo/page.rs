//! The demo's page (index.html) from its summary: the summary's figures formatted here
//! ([`View`]), laid out by the template `page.html` (minijinja), every value HTML-escaped.

use serde::Serialize;
use serde_json::{Value, json};

use super::{GLASS_T, VARIANTS, room};
use crate::run::Settings;

pub fn assumptions(st: &Settings, spacing: f64) -> Value {
    let r = room();
    json!([
        format!("Room (assumed; the paper gives only the upper window): {} m wide (x, west→east), {} m deep (y, façade at y = 0 facing south), {} m high.", r.width, r.depth, r.height),
        format!("Materials (assumed): ceiling white, reflectance {}; walls {}; floor grey {}; all Lambertian (Radiance plastic).", r.ceiling, r.walls, r.floor),
        format!("Lower window (assumed): x 0.1–3.35 m, z 0.8–2.05 m, double glazing as one Radiance glass surface with normal transmittance {GLASS_T}."),
        "Upper window (paper, Table 2): (0.1,0,2.7) (3.35,0,2.7) (3.35,0,2.1) (0.1,0,2.1), normal into the room.".to_string(),
        format!("CFS: `#@mkillum i=void c=d d=<xml> s={} l+ u=+Z` (the paper's settings{}), run by cfsrad's mkillum.", st.mkillum.samples, if st.mkillum.samples < 40000 { ", samples scaled down for --quick" } else { "" }),
        "CFS data: SYNTHETIC Lumitop-like sample (part diffuse, part redirected upward for low and middle sun, little transmission for high sun); the measured Lumitop data are not available.".to_string(),
        "Sky: CIE clear sky with sun (gensky +s) for Lausanne, 46.52° N 6.57° E, 12:00 CET (UTC+1); ground reflectance 0.2 (gensky default); sky and ground as glow sources.".to_string(),
        format!("Reference: the same office with plain double glazing (transmittance {GLASS_T}) in the upper window."),
        format!("Rendering: rpict {} × {}, {}; sensor grids: rtrace -I, {} m spacing, 0.5 m from the walls, {}.", st.x, st.y, st.render.to_args().join(" "), spacing, st.grid.to_args().join(" ")),
    ])
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn num(v: &Value, digits: usize) -> String {
    match v.as_f64() {
        Some(x) => format!("{x:.digits$}"),
        None => "–".into(),
    }
}

fn text(v: &Value) -> String {
    v.as_str().unwrap_or("").to_string()
}

/// What the page shows, formatted.
#[derive(Serialize)]
struct View {
    title: String,
    quick: bool,
    complete: bool,
    sample: SampleView,
    share_definition: String,
    sun_definition: String,
    variant_labels: Vec<&'static str>,
    dates: Vec<DateView>,
    assumptions: Vec<String>,
    engine: String,
    total_seconds: String,
}

#[derive(Serialize)]
struct SampleView {
    files: String,
    description: String,
    xml: String,
    matrix: String,
    tau_normal: String,
    error: Option<String>,
}

#[derive(Serialize)]
struct DateView {
    label: String,
    tau_sample: String,
    sun_altitude: String,
    sun_azimuth: String,
    gensky: String,
    sun_on_upper: String,
    variants: Vec<VariantView>,
    /// Rows of pictures: a cell per variant.
    figures: Vec<Vec<Figure>>,
}

#[derive(Serialize)]
struct VariantView {
    key: &'static str,
    workplane_mean: String,
    workplane_min: String,
    workplane_max: String,
    uniformity: String,
    ceiling_mean: String,
    ceiling_share: String,
    sun_through: String,
    /// Share of the sun on the upper window that goes through it.
    sun_share: String,
    times: String,
    /// The CSV and HDR files: (href, name).
    links: Vec<Link>,
}

#[derive(Serialize)]
struct Link {
    href: String,
    name: String,
}

/// A picture of a variant, or why there is none.
#[derive(Serialize)]
struct Figure {
    variant: &'static str,
    caption: &'static str,
    src: Option<String>,
    error: Option<String>,
}

/// The pictures of each variant: the summary's key and the caption.
const FIGURES: [(&str, &str); 3] = [
    ("png", "interior view from the façade into the room, east on the right (same exposure for both)"),
    ("luminance_png", "luminance, false colour (cd/m²)"),
    ("workplane_png", "work-plane illuminance at 0.8 m (lux)"),
];

impl View {
    fn of(s: &Value) -> View {
        let sm = &s["sample"];
        View {
            title: text(&s["title"]),
            quick: s["quick"].as_bool() == Some(true),
            complete: s["complete"].as_bool() == Some(true),
            sample: SampleView {
                files: sm["files"].to_string(),
                description: text(&sm["description"]),
                xml: text(&sm["xml"]),
                matrix: text(&sm["matrix"]),
                tau_normal: num(&sm["tau_normal"], 3),
                error: sm["error"].as_str().map(str::to_string),
            },
            share_definition: text(&s["share_definition"]),
            sun_definition: text(&s["sun_definition"]),
            variant_labels: VARIANTS.iter().map(|(_, l)| *l).collect(),
            dates: s["dates"].as_array().into_iter().flatten().map(DateView::of).collect(),
            assumptions: s["assumptions"].as_array().into_iter().flatten().map(text).collect(),
            engine: text(&s["engine"]),
            total_seconds: format!("{:.1}", s["total_seconds"].as_f64().unwrap_or(0.0)),
        }
    }
}

impl DateView {
    fn of(d: &Value) -> DateView {
        let figures = FIGURES
            .iter()
            .map(|&(file, caption)| {
                VARIANTS
                    .iter()
                    .map(|&(vk, _)| {
                        let v = &d["variants"][vk];
                        let src = v["files"][file].as_str().map(str::to_string);
                        let error = v["error"].as_str().map(str::to_string);
                        Figure { variant: vk, caption, src, error }
                    })
                    .collect()
            })
            .collect();
        DateView {
            label: text(&d["label"]),
            tau_sample: num(&d["tau_sample_for_sun"], 3),
            sun_altitude: num(&d["sun_altitude_deg"], 1),
            sun_azimuth: num(&d["sun_azimuth_deg_west_of_south"], 1),
            gensky: text(&d["gensky"]),
            sun_on_upper: num(&d["sun_on_upper_window_lm"], 0),
            variants: VARIANTS.iter().map(|&(vk, _)| VariantView::of(vk, &d["variants"][vk], d)).collect(),
            figures,
        }
    }
}

impl VariantView {
    fn of(key: &'static str, v: &Value, d: &Value) -> VariantView {
        let sun_share = match (v["sun_through_upper_window_lm"].as_f64(), d["sun_on_upper_window_lm"].as_f64()) {
            (Some(a), Some(b)) if b > 0.0 => format!("{:.3}", a / b),
            _ => "–".into(),
        };
        let times: Vec<String> = v["times_s"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|t| format!("{} {:.1} s", t["step"].as_str().unwrap_or(""), t["seconds"].as_f64().unwrap_or(0.0)))
            .collect();
        let links = v["files"]
            .as_object()
            .into_iter()
            .flatten()
            .filter(|(k, _)| k.ends_with("csv") || *k == "hdr")
            .map(|(k, f)| Link { href: text(f), name: k.clone() })
            .collect();
        VariantView {
            key,
            workplane_mean: num(&v["workplane"]["mean_lux"], 0),
            workplane_min: num(&v["workplane"]["min_lux"], 0),
            workplane_max: num(&v["workplane"]["max_lux"], 0),
            uniformity: num(&v["workplane"]["uniformity"], 3),
            ceiling_mean: num(&v["ceiling"]["mean_lux"], 0),
            ceiling_share: num(&v["ceiling_share"], 3),
            sun_through: num(&v["sun_through_upper_window_lm"], 0),
            sun_share,
            times: times.join(", "),
            links,
        }
    }
}

/// index.html: everything side by side.
pub fn page(s: &Value) -> Result<String, minijinja::Error> {
    let mut env = minijinja::Environment::new();
    env.set_syntax(minijinja::syntax::SyntaxConfig::builder().trim_blocks(true).lstrip_blocks(true).keep_trailing_newline(true).build()?);
    // Every value is text: escaped as HTML, the page's own markup is the template's.
    env.set_formatter(|out, _state, value| {
        let s = value.as_str().map_or_else(|| value.to_string(), esc);
        out.write_str(&s).map_err(minijinja::Error::from)
    });
    env.template_from_str(include_str!("page.html"))?.render(minijinja::Value::from(minijinja::value::Serde(View::of(s))))
}
