//! mkillum's input side on arbitrary text: the scene reader (no `!command` is run), every
//! `#@mkillum` line through the option parser, and the command line (NUL-separated words).
#![no_main]
use cfsrad::mkillum::options::{self, Settings};
use cfsrad::mkillum::{parse_command_line, scene};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = options::uses_bsdf(&text);
    let mut st = Settings::default();
    // Each line on its own, as if it followed `#@mkillum`.
    for line in text.lines() {
        let o = options::apply_line(line, &mut st);
        assert_eq!(o.errors, o.messages.len());
    }
    let no_commands = |_: &str| -> Result<String, String> { Err("commands are not run here".into()) };
    let mut items = Vec::new();
    if scene::read(&text, "fuzz.rad", &no_commands, &mut items).is_ok() {
        let mut st = Settings::default();
        let mut out = String::new();
        for it in items {
            match it {
                scene::Item::Options { rest, .. } => {
                    options::apply_line(&rest, &mut st);
                }
                scene::Item::Prim(p) => scene::write_prim(&p, &mut out),
                scene::Item::Comment(_) => {}
            }
        }
    }
    let argv: Vec<String> = text.split('\0').map(str::to_string).collect();
    let _ = parse_command_line(&argv);
});
