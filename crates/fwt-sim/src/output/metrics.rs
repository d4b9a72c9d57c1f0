//! Comparison metrics between a simulated and a reference time series (windowed NRMSE,
//! resampling, window statistics), peaks, the free-decay analysis and up-crossings: the one
//! implementation in `fwt_core::metrics::series`, re-exported here for the outputs.

pub use fwt_core::metrics::series::*;
