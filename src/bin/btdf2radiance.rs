//! The paper's converter under its own name: `btdf2radiance [options] -o OUT.xml FILE...`.
fn main() {
    std::process::exit(cfsrad::cli::convert::main_as_btdf2radiance());
}
