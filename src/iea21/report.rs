//! What a conversion did: per incidence the transmittance in and out, derived incidences,
//! warnings, the unmeasured share. Printed to stderr and optionally written as JSON.

use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    pub file: String,
    pub line: Option<usize>,
    pub what: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file, self.what),
            None => write!(f, "{}: {}", self.file, self.what),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct IncidenceReport {
    /// Measurement frame (IEA 21 header values, snapped to the Tregenza centre).
    pub theta1: f64,
    pub phi1: f64,
    /// Matrix column (EPFL/Tregenza Full, 0-based): the propagation direction's patch.
    pub column: usize,
    /// "measured", "derived" (IEA 21 input) or "matrix"/"identity".
    pub source: String,
    /// The file the data come from.
    pub file: Option<String>,
    /// For derived incidences: the symmetry map applied.
    pub map: Option<String>,
    /// Σ f·Ω over the input cells.
    pub tau_input: f64,
    /// Σ_o f(o, i)·Ω(o) over the output matrix column (before any column rebinning).
    pub tau_output: f64,
    pub rel_diff: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Derived {
    pub theta1: f64,
    pub phi1: f64,
    pub from_theta1: f64,
    pub from_phi1: f64,
    pub from_file: String,
    pub map: String,
}

#[derive(Debug, Clone, Serialize, Default)]
pub struct Report {
    pub material: String,
    pub isym: u8,
    pub column_basis: String,
    pub row_basis: String,
    pub files_read: usize,
    pub measured: usize,
    pub derived_count: usize,
    /// Grid of the input (first file), degrees.
    pub grid_dphi: Option<f64>,
    pub grid_dtheta: Option<f64>,
    /// Share of the projected hemisphere that no measured cell covers (largest over files).
    pub unmeasured_share: f64,
    /// What the converter puts there.
    pub unmeasured_treatment: String,
    pub negative_values: usize,
    pub negatives_clamped: bool,
    /// Largest |τ_out − τ_in| / τ_in over the incidences.
    pub max_rel_diff: f64,
    pub incidences: Vec<IncidenceReport>,
    pub derived: Vec<Derived>,
    pub warnings: Vec<Warning>,
}

impl Report {
    /// The human summary for stderr.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write;
        let _ = writeln!(s, "material: {}", self.material);
        let _ = writeln!(
            s,
            "basis: columns {}, rows {}",
            self.column_basis, self.row_basis
        );
        if let (Some(dp), Some(dt)) = (self.grid_dphi, self.grid_dtheta) {
            let _ = writeln!(
                s,
                "input: {} file(s), grid {dp}° (φ2) × {dt}° (θ2), Isym {}: {} incidences measured, {} derived",
                self.files_read, self.isym, self.measured, self.derived_count
            );
            let _ = writeln!(
                s,
                "unmeasured (next to grazing): {:.4}% of the projected hemisphere, {}",
                100.0 * self.unmeasured_share,
                self.unmeasured_treatment
            );
        }
        for d in &self.derived {
            let _ = writeln!(
                s,
                "  ({}°, {}°) <- ({}°, {}°) by {} [{}]",
                d.theta1, d.phi1, d.from_theta1, d.from_phi1, d.map, d.from_file
            );
        }
        let _ = writeln!(
            s,
            "  θ1     φ1   column  source    τ(samples)    τ(matrix)   rel.diff"
        );
        for r in &self.incidences {
            let _ = writeln!(
                s,
                "  {:4} {:6}  {:5}   {:8}  {:11.6}  {:11.6}  {:9.2e}",
                r.theta1, r.phi1, r.column, r.source, r.tau_input, r.tau_output, r.rel_diff
            );
        }
        let _ = writeln!(
            s,
            "largest relative difference τ(matrix) vs τ(samples): {:.3e}",
            self.max_rel_diff
        );
        if self.negative_values > 0 {
            let _ = writeln!(
                s,
                "negative values: {} ({})",
                self.negative_values,
                if self.negatives_clamped {
                    "clamped to 0"
                } else {
                    "kept"
                }
            );
        }
        for w in &self.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        s
    }
}
