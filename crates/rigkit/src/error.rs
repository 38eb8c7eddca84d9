//! One error type for the crate: every failure names where it happened and what was wrong.

use std::path::PathBuf;

/// What went wrong, and where.
///
/// `Format` is for data read from a file (the file, the element inside it, the problem);
/// `Invalid` is for arguments of public functions (the argument or element, the problem).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A file's content is malformed or unsupported.
    #[error("{file}: {element}: {problem}")]
    Format {
        /// The file.
        file: String,
        /// The element of the file at fault.
        element: String,
        /// What is wrong with it.
        problem: String,
    },
    /// An argument or element that is not from a file is invalid.
    #[error("{element}: {problem}")]
    Invalid {
        /// The argument or element at fault.
        element: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// `std::result::Result` with rigkit's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A problem with `element` of `file`.
    pub fn format(
        file: impl Into<String>,
        element: impl Into<String>,
        problem: impl Into<String>,
    ) -> Self {
        Error::Format {
            file: file.into(),
            element: element.into(),
            problem: problem.into(),
        }
    }

    /// A problem with an argument or element that is not from a file.
    pub fn invalid(element: impl Into<String>, problem: impl Into<String>) -> Self {
        Error::Invalid {
            element: element.into(),
            problem: problem.into(),
        }
    }

    /// An I/O failure on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// Attaches a file name to an `Invalid` error raised while building objects from that file.
    pub fn in_file(self, file: &str) -> Self {
        match self {
            Error::Invalid { element, problem } => Error::Format {
                file: file.to_string(),
                element,
                problem,
            },
            other => other,
        }
    }
}

/// Checks that a caller-owned buffer has the length a job needs.
pub(crate) fn check_len(argument: &str, got: usize, expected: usize) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::invalid(
            argument,
            format!("has {got} elements, expected {expected}"),
        ))
    }
}
