//! Regenerate the bundled sample models: `cargo run -p celhull --bin celhull-samples [DIR]`
//! (default: assets/ at the workspace root).

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets"));
    match celhull::frontend::samples::write_assets(&dir) {
        Ok(files) => {
            for f in files {
                println!("{}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("celhull-samples: error: {e}");
            ExitCode::from(1)
        }
    }
}
