//! One error type for the crate: every failure names where it happened and what was wrong.

use std::path::PathBuf;

/// What went wrong, and where.
///
/// `Format` is for data read from a file (the file, the element inside it, the problem);
/// `Invalid` is for arguments of public functions (the argument or element, the problem).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: {element}: {problem}")]
    Format {
        file: String,
        element: String,
        problem: String,
    },
    #[error("{element}: {problem}")]
    Invalid { element: String, problem: String },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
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

    pub fn invalid(element: impl Into<String>, problem: impl Into<String>) -> Self {
        Error::Invalid {
            element: element.into(),
            problem: problem.into(),
        }
    }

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
