//! Typed errors of the crate.

use std::path::PathBuf;

/// Everything that can go wrong while reading aerodynamic input or evaluating the rotor.
#[derive(Debug, thiserror::Error)]
pub enum AeroError {
    /// A file could not be read.
    #[error("cannot read {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file was read but its content is not what was expected at some line.
    #[error("{path}:{line}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// Input that is syntactically fine but physically unusable.
    #[error("invalid input: {0}")]
    Invalid(String),
}

impl AeroError {
    pub(crate) fn parse(path: &std::path::Path, line: usize, message: impl Into<String>) -> Self {
        AeroError::Parse {
            path: path.to_owned(),
            line,
            message: message.into(),
        }
    }
    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| AeroError::Io {
            path: path.to_owned(),
            source,
        }
    }
}
