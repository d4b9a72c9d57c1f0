//! The shipped van Daalen cases (thesis 4.3, Table 4.2) through the coordinator, as
//! `fwt-sim run` runs them: released from 20 deg for 60 s, PtfmPitch of the LPV variants
//! against the basis-free nonlinear convolution. The coherent balanced bases follow it; the
//! real-Jordan bases as identified (thesis 4.2.2.1, Fig. 4.26) are visibly wrong.
//! (crates/fwt-lpv/tests/van_daalen.rs checks the same cases with the fixed-step Heun driver.)

use fwt_core::metrics::nrmse;
use fwt_integration_tests::{channel, run_case};

fn pitch(case: &str) -> Vec<f64> {
    let (sink, _) = run_case(case, &[]);
    channel(&sink, "PtfmPitch")
}

#[test]
fn coherent_bases_follow_the_nonlinear_convolution_and_raw_jordan_bases_do_not() {
    let reference = pitch("van_daalen/nonlinear_conv.toml");
    let balanced = nrmse(&pitch("van_daalen/lpv_balanced.toml"), &reference);
    let jordan = nrmse(&pitch("van_daalen/lpv_raw_jordan.toml"), &reference);
    eprintln!(
        "theta NRMSE vs nonlinear_conv: lpv_balanced {balanced:.4}, lpv_raw_jordan {jordan:.4}"
    );
    // Measured 0.0121 (the Heun driver: 0.0108; docs/lpv.md).
    assert!(balanced < 0.036, "lpv_balanced {balanced}");
    // Measured 0.2272 (Heun 0.2262): visibly wrong, and stays so.
    assert!((0.11..0.46).contains(&jordan), "lpv_raw_jordan {jordan}");
    assert!(balanced < 0.1 * jordan, "{balanced} vs {jordan}");
}
