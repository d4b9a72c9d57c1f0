//! Typed errors of the crate.

/// Why an LPV computation failed.
#[derive(Debug, thiserror::Error)]
pub enum LpvError {
    /// Matrix sizes that do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// A numerical step failed (singular matrix, unstable model, non-converged iteration).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// Invalid user input (grid, settings).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A scheduling parameter left the grid and the policy is [`crate::grid::OutOfGrid::Error`].
    #[error("scheduling parameter {axis} = {value} is outside the grid [{lo}, {hi}]")]
    OutOfGrid {
        axis: usize,
        value: f64,
        lo: f64,
        hi: f64,
    },
    /// The 2D BEM failed at a pose.
    #[error("BEM at pitch {pitch_deg} deg: {source}")]
    Bem {
        pitch_deg: f64,
        #[source]
        source: fwt_bvp2d::error::Bvp2dError,
    },
    /// Identification failed at a pose.
    #[error("identification at pitch {pitch_deg} deg: {source}")]
    Ident {
        pitch_deg: f64,
        #[source]
        source: fwt_ident::IdentError,
    },
    /// Reading or writing a model file.
    #[error("{path}: {message}")]
    File { path: String, message: String },
}

/// Result with [`LpvError`].
pub type Result<T> = std::result::Result<T, LpvError>;
