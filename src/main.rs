//! The `shgrain` command-line tool; see `shgrain --help`.

fn main() {
    std::process::exit(shgrain::cli::main());
}
