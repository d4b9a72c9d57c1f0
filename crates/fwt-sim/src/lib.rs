//! fwt-sim
pub mod output;
