//! Multi-blade coordinates of a case: builds it, integrates it to the operating point and averages
//! its linear models over one revolution. The transformation itself is [`fwt_coordinator::mbc`],
//! re-exported here.

pub use fwt_coordinator::mbc::*;

use crate::linearize::LinearizeError;

/// Builds the case, integrates it to `time` (s), then linearises it at `samples` instants spread
/// over the next revolution of the rotor (the `Azimuth` coordinate) and averages the models in
/// multi-blade coordinates.
pub fn linearize_case_mbc(
    case: &crate::case::Case,
    time: f64,
    samples: usize,
) -> Result<MbcModel, LinearizeError> {
    let mut co = crate::linearize::integrate_case_to(case, time)?;
    linearize_mbc(&mut co, case.dt, samples)
}
