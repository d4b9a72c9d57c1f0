//! Linearisation of a case: builds it, integrates it to the operating point and linearises the
//! coordinator there. The linearisation itself (the state matrix, modes, participation) is
//! [`fwt_coordinator::linearize`], re-exported here.

pub use fwt_coordinator::linearize::*;

use fwt_coordinator::Coordinator;

use crate::case::Case;

/// Builds the case, integrates it to `time` (s; rounded to the nearest step; 0: the initial
/// conditions) and linearises it there.
pub fn linearize_case(case: &Case, time: f64) -> Result<LinearModel, LinearizeError> {
    let mut co = integrate_case_to(case, time)?;
    linearize(&mut co)
}

/// Builds the case, initialises it and integrates it to `time` (s; rounded to the nearest step).
pub fn integrate_case_to(case: &Case, time: f64) -> Result<Coordinator, LinearizeError> {
    if !(time.is_finite() && time >= 0.0) {
        return Err(LinearizeError::BadTime {
            time,
            reason: "must be finite and not negative".into(),
        });
    }
    let mut co = crate::runner::build(case).map_err(|e| LinearizeError::Build(format!("{e:#}")))?;
    co.initialize()?;
    let steps = (time / case.dt).round() as u64;
    for _ in 0..steps {
        co.step()?;
    }
    Ok(co)
}
