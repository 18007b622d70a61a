//! Drop-in mkillum (not yet implemented).

/// Entry point of the `mkillum` binary; returns the exit code.
pub fn cli_main() -> i32 {
    eprintln!("mkillum: not implemented yet");
    1
}
