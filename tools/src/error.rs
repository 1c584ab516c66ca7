//! One error type for the whole library: a file, and one line that says what is wrong with it.

use std::fmt;
use std::path::{Path, PathBuf};

/// What went wrong, and with which file.
#[derive(Debug)]
pub struct Error {
    /// The file the problem is in (input, resource or output).
    pub file: PathBuf,
    /// One line, no trailing period, that names the problem.
    pub message: String,
    /// Whether the input was at fault or writing the output failed.
    pub kind: ErrorKind,
}

/// Broad class of an error: whose fault it is (both exit 1 on the command line; usage errors,
/// exit 2, never reach the library).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The input is malformed, unsupported or missing.
    BadInput,
    /// Writing the output failed (disk full, permissions).
    Output,
}

/// Result alias used throughout celhull.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A problem with an input file.
    pub fn input(file: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error {
            file: file.as_ref().to_path_buf(),
            message: message.into(),
            kind: ErrorKind::BadInput,
        }
    }

    /// A problem while writing an output file.
    pub fn output(file: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error {
            file: file.as_ref().to_path_buf(),
            message: message.into(),
            kind: ErrorKind::Output,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Keep the whole message on one line, whatever the underlying error printed.
        let message = self.message.replace(['\n', '\r'], " ");
        write!(f, "{}: {}", self.file.display(), message)
    }
}

impl std::error::Error for Error {}

/// Attach a file name to errors from std and other crates.
pub(crate) trait Context<T> {
    /// Map the error to a bad-input [`Error`] about `file`, prefixed by `what`.
    fn input_err(self, file: &Path, what: &str) -> Result<T>;
    /// Map the error to an output [`Error`] about `file`, prefixed by `what`.
    fn output_err(self, file: &Path, what: &str) -> Result<T>;
}

impl<T, E: fmt::Display> Context<T> for std::result::Result<T, E> {
    fn input_err(self, file: &Path, what: &str) -> Result<T> {
        self.map_err(|e| Error::input(file, format!("{what}: {e}")))
    }
    fn output_err(self, file: &Path, what: &str) -> Result<T> {
        self.map_err(|e| Error::output(file, format!("{what}: {e}")))
    }
}
