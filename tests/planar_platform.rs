//! `[base_motion] mode = "planar"`: the planar joint of thesis 4.4 (surge, heave and pitch free;
//! sway, roll and yaw held at the initial pose). For the holonomic constraint the free DoFs'
//! equations are the rows of the unconstrained ones, so in head seas on the symmetric barge,
//! where the free platform hardly leaves the plane, both runs give the same surge, heave and
//! pitch, and the held DoFs stay exactly at their initial values.

use fwt_core::metrics::nrmse;
use fwt_integration_tests::{channel, run_case};

#[test]
fn planar_platform_holds_sway_roll_yaw_and_matches_the_free_platform_in_head_seas() {
    if fwt_core::testdata::reference_dir().is_none()
        && !fwt_core::testdata::require_or_skip("../shared/reference (the Hs 5 m wave components)")
    {
        return;
    }
    let run = |mode: &str| {
        run_case(
            "nrel5mw_itibarge/hs5_linear.toml",
            &[
                &format!("base_motion={{mode=\"{mode}\"}}"),
                "simulation.duration=60",
            ],
        )
        .0
    };
    let (free, planar) = (run("free"), run("planar"));
    for held in ["PtfmSway", "PtfmRoll", "PtfmYaw"] {
        let v = channel(&planar, held);
        assert!(
            v.iter().all(|&x| x == 0.0),
            "{held} moved: {:?}",
            v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
        );
        // the free platform leaves the plane a little (the parked rotor is not symmetric)
        assert!(
            channel(&free, held).iter().any(|&x| x != 0.0),
            "{held} of the free run"
        );
    }
    for dof in ["PtfmSurge", "PtfmHeave", "PtfmPitch"] {
        let e = nrmse(&channel(&planar, dof), &channel(&free, dof));
        // measured over 100 s: surge 1.4e-8, heave 1.0e-10, pitch 2.9e-10
        assert!(e < 1e-7, "{dof}: planar vs free NRMSE {e:.3e}");
    }
}
