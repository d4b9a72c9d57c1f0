//! Typed errors of the crate.

use std::path::PathBuf;

/// Everything that can go wrong in `fwt-ident`.
#[derive(Debug, thiserror::Error)]
pub enum IdentError {
    /// A file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A model file does not have the expected content.
    #[error("{path}, line {line}: expected {expected}, found `{found}`")]
    Parse {
        path: PathBuf,
        line: usize,
        expected: String,
        found: String,
    },
    /// Matrix or array sizes that do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// An argument outside its valid range (order, frequencies, weights...).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A numerical step failed (SVD/eigen decomposition did not converge, singular system, QP failed).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

pub type Result<T> = std::result::Result<T, IdentError>;
