//! The BSDF XML reader on arbitrary bytes (as `read_file` sees them: UTF-8 first). What it
//! accepts must write back and read again to the same matrices.
#![no_main]
use cfsrad::basis::Registry;
use cfsrad::bsdf::{self, WriteOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut reg = Registry::global().clone();
    let Ok(file) = bsdf::read_str(text, "fuzz.xml", &mut reg) else { return };
    let mut out = Vec::new();
    bsdf::write_to(&mut out, &file, &WriteOptions::default()).expect("an accepted file writes");
    let text2 = String::from_utf8(out).expect("we write UTF-8");
    let mut reg2 = Registry::global().clone();
    let back = bsdf::read_str(&text2, "rewritten.xml", &mut reg2).expect("what we write reads back");
    assert_eq!(back.components.len(), file.components.len());
    for (a, b) in file.components.iter().zip(&back.components) {
        assert_eq!(a.matrix.data, b.matrix.data);
    }
});
