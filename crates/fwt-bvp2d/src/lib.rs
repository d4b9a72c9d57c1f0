//! fwt-bvp2d (placeholder docs, replaced below)
pub mod analytical;
pub mod bem;
pub mod coefficients;
pub mod dispersion;
pub mod error;
pub mod geometry;
pub(crate) mod linalg;
pub mod modes;
