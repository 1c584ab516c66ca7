//! `celhull-player`: thin binary over the library.

fn main() {
    std::process::exit(celhull_player::cli::main());
}
