//! A synthetic IEA 21 sample, converted as a measured one: shared by the mkillum_panes and
//! mkillum_unbiased tests (included with `#[path]`).

use cfsrad::bsdf::Matrix;
use cfsrad::iea21::synth::{self, Kind, SynthParams};
use cfsrad::iea21::{self, ConvertOptions, OutputBasis, ReadOptions};
use std::fmt::Write as _;

/// The synthetic sample `kind` (default parameters, every incidence of the set) written as
/// IEA 21 text, read back and converted to `basis`: its transmission matrix.
pub fn converted(kind: Kind, basis: OutputBasis) -> Matrix {
    let params = SynthParams::default();
    let mut files = Vec::new();
    for inc in synth::incidences_for(0) {
        let data = synth::samples(kind, &params, inc.theta1, inc.phi1).unwrap();
        let mut t = format!("#theta_1: {}\n#phi_1: {}\n#Isym = 0\n", inc.theta1, inc.phi1);
        for (p2, t2, v) in data {
            let _ = writeln!(t, "{p2}\t{t2}\t{v:e}");
        }
        files.push(iea21::reader::parse(t.as_bytes(), "synthetic", &ReadOptions { clamp_negative: false }).unwrap());
    }
    let (f, _) = iea21::convert_measured(&files, &ConvertOptions { basis, ..Default::default() }).unwrap();
    f.components[0].matrix.clone()
}
