fn main() {
    std::process::exit(cfsrad::cli::main());
}
