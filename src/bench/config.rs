//! What a study runs: its parts, its settings (quick, full, tiny) and the options of a run.

use super::*;


/// Parts of the study (`--only`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Part {
    /// The demo office: all methods against the reference, auto.
    Office,
    /// The simpler scene: Lambertian CFS under an overcast sky, no lower window.
    Simple,
    /// How each basis smears a sharp sun (matrix level).
    Smear,
    /// The sun crossing patch boundaries in 0.5° steps.
    Sweep,
    /// Grazing exit angles: Lambertian window against the analytic answer.
    Grazing,
    /// Noisy near-grazing data and clamped negatives.
    Noise,
    /// Sky only against sky with sun: what each asks of the basis.
    Sky,
    /// A black room with the CFS window only: every method against the exact direct light.
    Direct,
}

pub const ALL_PARTS: [Part; 8] = [Part::Direct, Part::Office, Part::Simple, Part::Smear, Part::Sweep, Part::Grazing, Part::Noise, Part::Sky];

impl Part {
    pub fn name(self) -> &'static str {
        match self {
            Part::Office => "office",
            Part::Simple => "simple",
            Part::Smear => "smear",
            Part::Sweep => "sweep",
            Part::Grazing => "grazing",
            Part::Noise => "noise",
            Part::Sky => "sky",
            Part::Direct => "direct",
        }
    }
}

/// Settings of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Config {
    pub name: String,
    /// Ambient bounces of the mkillum scenes; the BSDF material gets one more where the CFS
    /// is the only opening ([`SceneSpec::cfs_only`]).
    pub ab: u32,
    /// Work-plane grid spacing (m), 0.5 m from the walls.
    pub spacing: f64,
    pub ref_ad: u32,
    pub bsdf_ads: Vec<u32>,
    /// (s, -ad) pairs for the mkillum methods.
    pub mk_ladder: Vec<(u32, u32)>,
    /// (s, -ad) pairs for the upstream workaround (d=145).
    pub workaround_ladder: Vec<(u32, u32)>,
    /// mkillum variants run on the office: (basis, x=i).
    #[serde(serialize_with = "ser_methods")]
    pub mk_methods: Vec<(OutputBasis, bool)>,
    /// mkillum with the cell-mean output (`r=c`) on the office and the simple scene, per
    /// basis (the mk_ladder).
    #[serde(serialize_with = "ser_bases")]
    pub mk_rc: Vec<OutputBasis>,
    /// Picture width (0: no pictures), reference -ad, and which ladder step gets a picture.
    pub render_x: u32,
    /// Ambient bounces of the pictures (mkillum scenes; the BSDF material one more).
    pub render_ab: u32,
    pub render_ref_ad: u32,
    pub render_step: usize,
    /// auto's requested errors.
    pub targets: Vec<f64>,
    /// Sun sweep: steps of 0.5° and the methods swept.
    pub sweep_steps: usize,
    #[serde(serialize_with = "ser_methods")]
    pub sweep_methods: Vec<(OutputBasis, bool)>,
    /// Settings of the simple scene: how many ladder steps.
    pub simple_steps: usize,
    /// The direct part: its skies ([`direct::SKIES`]), the BSDF material's -ad ladder,
    /// mkillum's s ladder and bases, the workaround's s ladder, and the exact reference's
    /// quadrature tolerance.
    pub direct_skies: Vec<String>,
    pub direct_ads: Vec<u32>,
    pub direct_s: Vec<u32>,
    #[serde(serialize_with = "ser_bases")]
    pub direct_bases: Vec<OutputBasis>,
    pub direct_workaround: Vec<u32>,
    pub direct_tol: f64,
    /// The direct part's work plane as a grid of this spacing (m) instead of six sensors on
    /// the axis (`--direct-grid`): a realistic sensor count.
    pub direct_grid: Option<f64>,
    /// rtrace -ds for the methods' sensor grids (`--ds`); None: rtrace's default 0.2.
    pub grid_ds: Option<f64>,
    /// Cell size (m) of the office's and simple scene's radiosity reference; None: none
    /// (38 s in a release build at 0.25 m, too long for the debug test suite).
    pub radiosity_h: Option<f64>,
    /// Width of the pictures against the exact picture (0: none; needs `radiosity_h`).
    pub picture_x: u32,
    /// Width of the one wider picture row (the office, the cheap setting; 0: none).
    pub picture_wide_x: u32,
}

fn ser_bases<S: serde::Serializer>(v: &[OutputBasis], s: S) -> Result<S::Ok, S::Error> {
    let names: Vec<&str> = v.iter().map(|&b| methods::basis_key(b)).collect();
    names.serialize(s)
}

fn ser_methods<S: serde::Serializer>(v: &[(OutputBasis, bool)], s: S) -> Result<S::Ok, S::Error> {
    let names: Vec<String> = v.iter().map(|&(b, i)| Method::Mkillum { basis: b, interp: i, cell_mean: false }.key()).collect();
    names.serialize(s)
}

impl Config {
    pub fn quick() -> Config {
        Config {
            name: "quick".into(),
            ab: 7,
            spacing: 0.75,
            ref_ad: 8192,
            bsdf_ads: vec![256, 1024, 4096],
            mk_ladder: vec![(128, 128), (512, 512), (2048, 2048)],
            workaround_ladder: vec![(16, 128), (64, 512), (256, 2048)],
            mk_methods: vec![
                (OutputBasis::Epfl, false),
                (OutputBasis::KlemsFull, false),
                (OutputBasis::KlemsFull, true),
            ],
            mk_rc: vec![OutputBasis::Epfl],
            render_x: 48,
            render_ab: 4,
            render_ref_ad: 1024,
            render_step: 1,
            targets: vec![0.05],
            sweep_steps: 21,
            sweep_methods: vec![(OutputBasis::KlemsFull, false), (OutputBasis::KlemsFull, true)],
            simple_steps: 2,
            direct_skies: vec!["uniform".into(), "clear".into(), "overcast".into()],
            direct_ads: vec![256, 1024, 4096, 16384],
            direct_s: vec![64, 256, 1024],
            direct_bases: vec![OutputBasis::Epfl, OutputBasis::Tregenza, OutputBasis::KlemsFull],
            direct_workaround: vec![16, 64],
            direct_tol: 1e-4,
            direct_grid: None,
            grid_ds: None,
            radiosity_h: Some(0.25),
            picture_x: 256,
            picture_wide_x: 512,
        }
    }

    pub fn full() -> Config {
        Config {
            name: "full".into(),
            ab: 8,
            spacing: 0.5,
            ref_ad: 32768,
            bsdf_ads: vec![256, 1024, 4096, 16384],
            mk_ladder: vec![(250, 256), (1000, 1024), (4000, 4096), (8000, 8192)],
            workaround_ladder: vec![(16, 256), (64, 1024), (256, 4096), (512, 8192)],
            mk_methods: vec![
                (OutputBasis::Epfl, false),
                (OutputBasis::Epfl, true),
                (OutputBasis::Tregenza, false),
                (OutputBasis::KlemsFull, false),
                (OutputBasis::KlemsFull, true),
            ],
            mk_rc: vec![OutputBasis::Epfl, OutputBasis::KlemsFull],
            render_x: 96,
            render_ab: 4,
            render_ref_ad: 2048,
            render_step: 2,
            targets: vec![0.05, 0.02],
            sweep_steps: 41,
            sweep_methods: vec![
                (OutputBasis::KlemsFull, false),
                (OutputBasis::KlemsFull, true),
                (OutputBasis::Epfl, false),
                (OutputBasis::Epfl, true),
            ],
            simple_steps: 3,
            direct_skies: vec!["uniform".into(), "clear".into(), "overcast".into()],
            direct_ads: vec![256, 1024, 4096, 16384, 65536],
            direct_s: vec![64, 256, 1024, 4096],
            direct_bases: vec![OutputBasis::Epfl, OutputBasis::Tregenza, OutputBasis::KlemsFull],
            direct_workaround: vec![16, 64, 256],
            direct_tol: 1e-4,
            direct_grid: None,
            grid_ds: None,
            radiosity_h: Some(0.25),
            picture_x: 256,
            picture_wide_x: 512,
        }
    }

    /// Smaller than quick, for the test suite (debug builds).
    pub fn tiny() -> Config {
        Config {
            name: "tiny".into(),
            ab: 6,
            spacing: 1.0,
            ref_ad: 2048,
            bsdf_ads: vec![128, 512],
            mk_ladder: vec![(64, 128), (256, 512)],
            workaround_ladder: vec![(16, 128)],
            mk_methods: vec![(OutputBasis::KlemsFull, false)],
            mk_rc: vec![OutputBasis::KlemsFull],
            render_x: 24,
            render_ab: 1,
            render_ref_ad: 256,
            render_step: 0,
            targets: vec![0.05],
            sweep_steps: 3,
            sweep_methods: vec![(OutputBasis::KlemsFull, false), (OutputBasis::KlemsFull, true)],
            simple_steps: 1,
            direct_skies: vec!["uniform".into(), "clear".into()],
            direct_ads: vec![256],
            direct_s: vec![64],
            direct_bases: vec![OutputBasis::KlemsFull, OutputBasis::Epfl],
            direct_workaround: Vec::new(),
            direct_tol: 1e-3,
            direct_grid: None,
            grid_ds: None,
            radiosity_h: None,
            picture_x: 0,
            picture_wide_x: 0,
        }
    }
}

impl Config {
    /// The exact reference's view-factor quadrature.
    pub fn direct_quadrature(&self) -> crate::reference::Quadrature {
        crate::reference::Quadrature { tol: self.direct_tol, ..Default::default() }
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub config: Config,
    pub out: PathBuf,
    pub parts: Vec<Part>,
    /// Progress on standard error.
    pub progress: bool,
    /// The command line that reproduces this run (for the report).
    pub command: String,
}

