//! Typed errors of the crate.

use std::path::PathBuf;

/// Why hydrodynamic data could not be read or a model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum HydroError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A line of a data file does not have the expected layout.
    #[error("{path}:{line}: expected {expected}, found `{found}`")]
    Parse {
        path: PathBuf,
        line: usize,
        expected: String,
        found: String,
    },
    /// A field of a delimited (CSV) file is missing or not what its column holds.
    #[error("{path}:{line}: column {column} (`{name}`): {reason}")]
    Field {
        path: PathBuf,
        line: usize,
        /// 1-based column number.
        column: usize,
        /// The column's header name.
        name: String,
        reason: String,
    },
    /// The file parsed but its content is inconsistent (missing entries, duplicate periods ...).
    #[error("{path}: {reason}")]
    Content { path: PathBuf, reason: String },
    /// A constructor received parameters it cannot use.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter { name: String, reason: String },
    /// A numerical step failed (SVD, eigen-decomposition ...).
    #[error("numerical failure in {what}: {reason}")]
    Numerical { what: String, reason: String },
}

impl HydroError {
    pub(crate) fn invalid(name: &str, reason: impl Into<String>) -> Self {
        HydroError::InvalidParameter {
            name: name.to_string(),
            reason: reason.into(),
        }
    }
}
