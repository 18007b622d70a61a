//! The IEA 21 reader on arbitrary bytes: it must answer Ok or a located error, never panic;
//! what it accepts must be finite and convertible without a panic.
#![no_main]
use cfsrad::iea21::{self, reader, ConvertOptions, ReadOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for clamp in [false, true] {
        let Ok(f) = reader::parse(data, "fuzz.txt", &ReadOptions { clamp_negative: clamp }) else {
            continue;
        };
        assert!(f.cells.iter().all(|c| c.value.is_finite() && c.t0 < c.t1 && c.p0 < c.p1));
        assert!(f.tau().is_finite());
        assert!(f.grid.dtheta > 0.0 && f.grid.dphi > 0.0);
        // One file alone: converted, or refused (missing incidences), never a panic.
        let _ = iea21::convert_measured(std::slice::from_ref(&f), &ConvertOptions::default());
    }
});
