//! Rendering options shared by rtrace, rpict (and mkillum, which passes them to rtrace).

/// Radiance's ray-tracing parameters. `None` leaves the program's default, except for `-u`
/// (see [`RenderOptions::uncorrelated`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RenderOptions {
    /// -ab: ambient bounces.
    pub ab: Option<u32>,
    /// -ad: ambient divisions.
    pub ad: Option<u32>,
    /// -as: ambient super-samples.
    pub as_: Option<u32>,
    /// -aa: ambient accuracy (0 turns off the ambient cache).
    pub aa: Option<f64>,
    /// -ar: ambient resolution.
    pub ar: Option<u32>,
    /// -av: ambient value.
    pub av: Option<[f64; 3]>,
    /// -lw: limit weight.
    pub lw: Option<f64>,
    /// -lr: limit reflections.
    pub lr: Option<i32>,
    /// -dj: source jitter.
    pub dj: Option<f64>,
    /// -ds: source substructuring.
    pub ds: Option<f64>,
    /// -dt: direct threshold.
    pub dt: Option<f64>,
    /// -dc: direct certainty.
    pub dc: Option<f64>,
    /// -dr: source relays.
    pub dr: Option<u32>,
    /// -u: uncorrelated (true) or correlated (false) sampling. `None` means `-u-`, not the
    /// program's default: upstream's `-u+` seeds its random numbers from the clock, so the
    /// same input gives other numbers a second later (findings.md §7). With `-u-` a run
    /// repeats exactly; independent streams come from distinct inputs (e.g. rays traced
    /// before the ones that count), which the caller records.
    pub uncorrelated: Option<bool>,
    /// Anything else, verbatim (e.g. `["-ss", "0"]`).
    pub extra: Vec<String>,
}

impl RenderOptions {
    /// The options as command-line arguments.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = Vec::new();
        let mut push = |k: &str, v: String| {
            a.push(k.to_string());
            a.push(v);
        };
        if let Some(v) = self.ab { push("-ab", v.to_string()) }
        if let Some(v) = self.ad { push("-ad", v.to_string()) }
        if let Some(v) = self.as_ { push("-as", v.to_string()) }
        if let Some(v) = self.aa { push("-aa", v.to_string()) }
        if let Some(v) = self.ar { push("-ar", v.to_string()) }
        if let Some(v) = self.lw { push("-lw", v.to_string()) }
        if let Some(v) = self.lr { push("-lr", v.to_string()) }
        if let Some(v) = self.dj { push("-dj", v.to_string()) }
        if let Some(v) = self.ds { push("-ds", v.to_string()) }
        if let Some(v) = self.dt { push("-dt", v.to_string()) }
        if let Some(v) = self.dc { push("-dc", v.to_string()) }
        if let Some(v) = self.dr { push("-dr", v.to_string()) }
        if let Some([r, g, b]) = self.av {
            a.extend(["-av".to_string(), r.to_string(), g.to_string(), b.to_string()]);
        }
        a.push(if self.uncorrelated == Some(true) { "-u+" } else { "-u-" }.to_string());
        a.extend(self.extra.iter().cloned());
        a
    }

    /// Accurate settings for sensor calculations with the ambient cache off.
    pub fn accurate(ab: u32, ad: u32) -> RenderOptions {
        RenderOptions { ab: Some(ab), ad: Some(ad), as_: Some(ad / 2), aa: Some(0.0), lw: Some(1e-5), ..Default::default() }
    }
}
