//! The shared third-party corpus, for celhull's tests and the player's.

use std::path::PathBuf;

/// The shared third-party corpus (`CELHULL_MODELS`). Without it: under CI a failure, else a
/// loud note and `None`.
pub fn corpus() -> Option<PathBuf> {
    match std::env::var_os("CELHULL_MODELS").map(PathBuf::from) {
        Some(dir) if dir.join("MODELS.md").is_file() => Some(dir),
        other => {
            let message = format!(
                "\n*** CORPUS NOT FOUND: CELHULL_MODELS={other:?} does not point at the shared models \
                 (a folder with MODELS.md); the corpus tests are NOT being run. ***\n"
            );
            if std::env::var_os("CI").is_some() {
                panic!("{message}");
            }
            eprintln!("{message}");
            None
        }
    }
}
