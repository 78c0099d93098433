fn main() {
    std::process::exit(rehabtune::cli::main());
}
