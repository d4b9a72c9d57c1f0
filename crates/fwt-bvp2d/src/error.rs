//! Typed errors of the crate.

/// Everything that can go wrong when building or solving a 2D wave-body problem.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Bvp2dError {
    /// A scalar input is outside its admissible range.
    #[error("invalid input `{name}` = {value}: {expected}")]
    InvalidInput {
        /// Name of the offending parameter.
        name: &'static str,
        /// Value that was given.
        value: f64,
        /// What was expected instead.
        expected: &'static str,
    },
    /// The section polygon is degenerate (fewer than 3 vertices, zero area, self-touching).
    #[error("invalid section polygon: {0}")]
    InvalidPolygon(String),
    /// No part of the body is below the still-water line at this pose.
    #[error("pose (xi1 = {xi1} m, xi3 = {xi3} m, xi5 = {xi5_deg} deg) leaves the body dry")]
    Dry {
        /// Surge (m).
        xi1: f64,
        /// Heave (m).
        xi3: f64,
        /// Pitch (deg).
        xi5_deg: f64,
    },
    /// The whole body is below the still-water line (no waterline).
    #[error(
        "pose (xi1 = {xi1} m, xi3 = {xi3} m, xi5 = {xi5_deg} deg) submerges the body completely"
    )]
    FullySubmerged {
        /// Surge (m).
        xi1: f64,
        /// Heave (m).
        xi3: f64,
        /// Pitch (deg).
        xi5_deg: f64,
    },
    /// The wetted surface exists but this method cannot represent it.
    #[error("wetted surface not representable by the {method} method: {reason}")]
    NotRepresentable {
        /// `bem`, `analytical` or `geometry`.
        method: &'static str,
        /// Why.
        reason: String,
    },
    /// A dispersion root could not be bracketed or did not converge.
    #[error("dispersion root {index} did not converge (omega = {omega} rad/s, depth = {depth} m)")]
    DispersionRoot {
        /// 1-based mode index.
        index: usize,
        /// Frequency (rad/s).
        omega: f64,
        /// Layer depth (m).
        depth: f64,
    },
    /// The linear system of a frequency was singular.
    #[error("singular linear system at omega = {omega} rad/s ({what})")]
    Singular {
        /// Frequency (rad/s).
        omega: f64,
        /// Which system.
        what: &'static str,
    },
    /// A field point lies inside the body or outside the fluid.
    #[error("field point ({x}, {z}) m is not in the fluid domain")]
    PointNotInFluid {
        /// x (m).
        x: f64,
        /// z (m).
        z: f64,
    },
    /// A polygon file could not be read or parsed.
    #[error("{file}:{line}: {message}")]
    PolygonFile {
        /// File path.
        file: String,
        /// 1-based line number (0 when the whole file is at fault).
        line: usize,
        /// What was expected.
        message: String,
    },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, Bvp2dError>;

pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Bvp2dError::InvalidInput {
            name,
            value,
            expected: "a finite positive number",
        })
    }
}
