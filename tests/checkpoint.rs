//! `fwt-sim run CASE --checkpoint-every T` and `--resume FILE` through the runner the CLI uses:
//! the resumed run's rows equal the uninterrupted run's bit for bit (CSV written with the
//! shortest round-trip text of every f64), for the assemblies whose subsystems keep state
//! between steps: the floating turbine (aero induction memory, ROSCO filters, radiation
//! convolution, wave phasors advanced by recurrence, catenary warm starts, drag), the fully
//! flexible turbine in turbulent wind, and the LPV barge.

use std::path::Path;

use fwt_integration_tests::case_path;
use fwt_sim::case::Case;
use fwt_sim::runner::{Restart, checkpoint_name, run_with_restart};

/// Runs `case` for `duration` s with checkpoints every `every` s, resumes a second run from the
/// checkpoint at `resume_at`, and returns (uninterrupted rows, resumed rows) of the CSV files.
fn run_and_resume(
    relative: &str,
    duration: f64,
    every: f64,
    resume_at: f64,
) -> (Vec<String>, Vec<String>) {
    let overrides = vec![
        format!("simulation.duration={duration}"),
        "simulation.outputs=[\"csv\"]".to_string(),
    ];
    let case = Case::load(&case_path(relative), &overrides)
        .unwrap_or_else(|e| panic!("case {relative}: {e}"));
    let root = std::env::temp_dir().join(format!("fwt_checkpoint_{}", case.stem));
    let (whole, resumed) = (root.join("whole"), root.join("resumed"));
    let _ = std::fs::remove_dir_all(&root);
    let checkpoints = whole.join("checkpoints");
    run_with_restart(
        &case,
        &whole,
        false,
        &Restart {
            checkpoint_every: Some((every, checkpoints.clone())),
            resume: None,
        },
    )
    .unwrap_or_else(|e| panic!("{relative}: {e:#}"));
    let file = checkpoints.join(checkpoint_name(&case.stem, resume_at));
    assert!(file.is_file(), "no checkpoint {}", file.display());
    run_with_restart(
        &case,
        &resumed,
        false,
        &Restart {
            checkpoint_every: None,
            resume: Some(file),
        },
    )
    .unwrap_or_else(|e| panic!("{relative} resumed: {e:#}"));
    let rows = |dir: &Path| -> Vec<String> {
        std::fs::read_to_string(dir.join(format!("{}.csv", case.stem)))
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    };
    (rows(&whole), rows(&resumed))
}

/// The resumed file holds the header and the rows after `resume_at`, equal to the same rows of
/// the uninterrupted file.
fn assert_resumed_equal(relative: &str, duration: f64, every: f64, resume_at: f64) {
    let (whole, resumed) = run_and_resume(relative, duration, every, resume_at);
    assert_eq!(whole[0], resumed[0], "{relative}: headers differ");
    let after: Vec<&String> = whole[1..]
        .iter()
        .filter(|r| {
            let t: f64 = r.split(',').next().unwrap().parse().unwrap();
            t > resume_at + 1e-9
        })
        .collect();
    assert!(!after.is_empty());
    assert_eq!(after.len(), resumed.len() - 1, "{relative}: row counts");
    for (a, b) in after.iter().zip(&resumed[1..]) {
        assert_eq!(*a, b, "{relative}: first differing row");
    }
}

fn have_reference() -> bool {
    fwt_core::testdata::reference_dir().is_some()
        || fwt_core::testdata::require_or_skip(
            "../shared/reference (DISCON.IN, wave components, wind)",
        )
}

#[test]
fn floating_turbine_resumes_bit_for_bit() {
    if !have_reference() {
        return;
    }
    assert_resumed_equal(
        "nrel5mw_itibarge/controller_14mps_flon.toml",
        20.0,
        5.0,
        10.0,
    );
}

#[test]
fn flexible_turbine_in_turbulence_resumes_bit_for_bit() {
    if !have_reference() {
        return;
    }
    assert_resumed_equal("nrel5mw_itibarge/full_14mps_turb.toml", 4.0, 2.0, 2.0);
}

#[test]
fn lpv_barge_resumes_bit_for_bit() {
    if !have_reference() {
        return;
    }
    assert_resumed_equal("nrel5mw_itibarge/hs5_lpv_balanced.toml", 20.0, 10.0, 10.0);
}

#[test]
fn the_discon_library_is_refused_at_the_start() {
    if !have_reference()
        || fwt_core::testdata::or_skip(fwt_control::find_rosco_library(), "no ROSCO library")
            .is_none()
    {
        return;
    }
    let case = Case::load(
        &case_path("nrel5mw/startup_14mps_fixed.toml"),
        &[
            "simulation.duration=2".to_string(),
            "control.controller=\"library\"".to_string(),
            "simulation.outputs=[\"csv\"]".to_string(),
        ],
    )
    .unwrap();
    let out = std::env::temp_dir().join("fwt_checkpoint_library");
    let err = run_with_restart(
        &case,
        &out,
        false,
        &Restart {
            checkpoint_every: Some((1.0, out.join("checkpoints"))),
            resume: None,
        },
    )
    .unwrap_err();
    let text = format!("{err:#}");
    assert!(
        text.contains("cannot be checkpointed") && text.contains("after t = 0.0000 s"),
        "{text}"
    );
}
