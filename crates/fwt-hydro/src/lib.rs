//! fwt-hydro (work in progress)
pub mod error;
pub mod wamit;

pub use error::HydroError;
