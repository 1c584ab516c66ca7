//! One error type for the player: a message that already names the file and the problem.

use std::fmt;
use std::path::Path;

/// A player error, printed as one line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error(pub String);

impl Error {
    /// An error about a file: `"<file>: <problem>"`.
    pub fn file(path: &Path, msg: impl fmt::Display) -> Self {
        Error(format!("{}: {msg}", path.display()))
    }

    /// An error that is not about a particular file.
    pub fn msg(msg: impl fmt::Display) -> Self {
        Error(msg.to_string())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

/// Result with the player's error.
pub type Result<T> = std::result::Result<T, Error>;
