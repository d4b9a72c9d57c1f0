//! fwt-hydro (work in progress)
pub mod convolution;
pub mod error;
pub mod kernel;
pub mod kinematics;
mod linear;
pub mod mooring;
pub mod platform;
pub mod statespace;
pub mod wamit;

pub use error::HydroError;
