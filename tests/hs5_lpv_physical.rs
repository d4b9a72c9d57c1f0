//! The ITI barge free in Hs 5 m waves for 300 s (`cases/nrel5mw_itibarge/hs5_*.toml`, thesis
//! Fig. 4.44): the gray-box LPV radiation (`lpv_physical`) and the balanced black box
//! (`lpv_balanced`) against the basis-free nonlinear convolution in heave and pitch (issue
//! target: NRMSE within 5 %). Needs the wave record and the mooring file of `../shared`; a
//! missing input fails under `FWT_REQUIRE_REFERENCE=1` or `CI=true`. About 17 s (release).
//! Measured: lpv_physical 0.176 / 0.0134 / 0.0217, lpv_balanced 0.261 / 0.0213 / 0.0182
//! (surge, heave, pitch).

use fwt_core::metrics::nrmse;
use fwt_integration_tests::{channel, run_case};

#[test]
fn hs5_lpv_physical_and_balanced_follow_the_nonlinear_convolution_in_heave_and_pitch() {
    let ci = std::env::var("CI").is_ok_and(|v| v.trim() == "true");
    if fwt_core::testdata::shared_dir().is_none() {
        assert!(
            !ci,
            "CI=true: ../shared (wave record, MAP++ file) is required"
        );
        return;
    }
    let reference = run_case("nrel5mw_itibarge/hs5_nonlinear_conv.toml", &[]).0;
    let mut report = Vec::new();
    for v in ["lpv_physical", "lpv_balanced"] {
        let (sink, _) = run_case(&format!("nrel5mw_itibarge/hs5_{v}.toml"), &[]);
        for ch in ["PtfmSurge", "PtfmHeave", "PtfmPitch"] {
            let e = nrmse(&channel(&sink, ch), &channel(&reference, ch));
            report.push((v, ch, e));
        }
    }
    for (v, ch, e) in &report {
        eprintln!("{v} {ch}: NRMSE {e:.4} against nonlinear_conv");
    }
    for (v, ch, e) in &report {
        // Target 5 % (the issue) in heave and pitch; surge is reported, not checked.
        if *ch != "PtfmSurge" {
            assert!(*e < 0.05, "{v} {ch}: NRMSE {e}");
        }
    }
}
