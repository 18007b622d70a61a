//! Drop-in mkillum: upstream's, plus the BSDF input (`d=file.xml`, `u=`, `t=`).
fn main() {
    std::process::exit(cfsrad::mkillum::cli_main());
}
