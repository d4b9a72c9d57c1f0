//! The ITI-barge free decay against OpenFAST (`../shared/reference/openfast/free_decay_pitch4`),
//! with convolution and with state-space radiation. Skips when the reference data are absent.

use std::path::{Path, PathBuf};

use fwt_core::testdata::reference_file;
use fwt_sim::case::Case;
use fwt_sim::output::metrics::{Window, analyse_free_decay, nrmse};
use fwt_sim::output::read_openfast_out;
use fwt_sim::runner::{MemorySink, RunSummary, run_with_sink};

fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge")
        .join(name)
}

fn simulate(name: &str) -> (MemorySink, RunSummary) {
    let case = Case::load(&case_path(name), &[]).unwrap();
    let mut sink = MemorySink::default();
    let summary = run_with_sink(&case, &mut sink, false).unwrap();
    (sink, summary)
}

#[test]
fn free_decay_matches_openfast_with_convolution_and_state_space_radiation() {
    let Some(reference) = reference_file("openfast/free_decay_pitch4/free_decay_pitch4.out") else {
        return;
    };
    // shipped in the repository: a missing database is a failure, not a skip
    assert!(
        case_path("hydro/Barge.1").is_file(),
        "cases/nrel5mw_itibarge/hydro/Barge.1 is shipped with the repository"
    );
    let r = read_openfast_out(&reference).unwrap();
    let rt = r.channel("Time").unwrap();
    let window = Window::new(0.0, 200.0);
    let (conv, conv_summary) = simulate("free_decay_pitch4.toml");
    let (ss, ss_summary) = simulate("free_decay_pitch4_ss.toml");
    // Mildly nonlinear platform, linear radiation: the frozen Newton matrix contracts by orders
    // of magnitude, so one update per step must do, also with 160 fast radiation states whose
    // update within a step is large.
    for (label, summary) in [("convolution", &conv_summary), ("state-space", &ss_summary)] {
        let per_step = summary.stats.newton_iterations as f64 / summary.stats.steps as f64;
        println!("{label}: {per_step:.4} Newton iterations per step");
        assert!(
            per_step < 1.01,
            "{label}: {per_step} Newton iterations per step"
        );
    }
    // Regression guards about three times the measured NRMSE (convolution / state space:
    // pitch 0.016 / 0.043 %, heave 0.119 / 0.122 %, surge 3.01 / 2.94 %); the targets
    // are 3 %, 10 % and 10 % (docs/validation.md), far above.
    for (label, sim, guards) in [
        ("convolution", &conv, [0.0005, 0.004, 0.045]),
        ("state-space", &ss, [0.0013, 0.004, 0.045]),
    ] {
        for (ch, tol) in [
            ("PtfmPitch", guards[0]),
            ("PtfmHeave", guards[1]),
            ("PtfmSurge", guards[2]),
        ] {
            let e = nrmse(
                &sim.time,
                &sim.channel(ch).unwrap(),
                rt,
                r.channel(ch).unwrap(),
                window,
            )
            .unwrap();
            println!("{label}: {ch} NRMSE vs OpenFAST = {:.3}%", 100.0 * e);
            assert!(e <= tol, "{label}: {ch} NRMSE {e}");
        }
        let sim_decay =
            analyse_free_decay(&sim.time, &sim.channel("PtfmPitch").unwrap(), window, 0.05)
                .unwrap();
        let ref_decay =
            analyse_free_decay(rt, r.channel("PtfmPitch").unwrap(), window, 0.05).unwrap();
        let period_error = (sim_decay.damped_period / ref_decay.damped_period - 1.0).abs();
        println!(
            "{label}: pitch period {:.4} s vs {:.4} s ({:.3}%), damping ratio {:.4} vs {:.4}",
            sim_decay.damped_period,
            ref_decay.damped_period,
            100.0 * period_error,
            sim_decay.damping_ratio,
            ref_decay.damping_ratio
        );
        // Measured 0.006 % (convolution), 0.031 % (state space); target 1 %.
        assert!(period_error < 0.001, "{label}: period error {period_error}");
    }
    let e = nrmse(
        &ss.time,
        &ss.channel("PtfmPitch").unwrap(),
        &conv.time,
        &conv.channel("PtfmPitch").unwrap(),
        window,
    )
    .unwrap();
    println!(
        "state-space vs convolution: PtfmPitch NRMSE = {:.3}%",
        100.0 * e
    );
    // Measured 0.032 %; the issue asked for 1 %.
    assert!(e < 0.001, "state-space vs convolution PtfmPitch NRMSE {e}");
}

#[test]
fn hydrostatic_load_at_release_matches_hydrodyn() {
    // Reference README, t = 0: B1HdSFzi = 6.2226e7 N = rho g (V + Awp 0.127), B1HdSMyi = -1.4070e8 N m.
    // shipped in the repository: a missing database is a failure, not a skip
    assert!(
        case_path("hydro/Barge.1").is_file(),
        "cases/nrel5mw_itibarge/hydro/Barge.1 is shipped with the repository"
    );
    let mut case = Case::load(
        &case_path("free_decay_pitch4.toml"),
        &["simulation.duration=0.05".into()],
    )
    .unwrap();
    case.outputs.clear();
    let mut sink = MemorySink::default();
    run_with_sink(&case, &mut sink, false).unwrap();
    let fz = sink.channel("B1HdSFzi").unwrap()[0];
    let my = sink.channel("B1HdSMyi").unwrap()[0];
    assert!((fz / 6.2226e7 - 1.0).abs() < 1e-4, "B1HdSFzi {fz}");
    assert!((my / -1.4070e8 - 1.0).abs() < 1e-3, "B1HdSMyi {my}");
}

#[test]
fn structure_mass_matches_the_elastodyn_summary() {
    // ElastoDyn summary of the reference run (free_decay_pitch4.ED.sum): tower 347460.232 kg,
    // blade 17536.614 kg with first mass moment 362132.653 kg m about the root, total 6148850.074 kg.
    let case = Case::load(&case_path("free_decay_pitch4.toml"), &[]).unwrap();
    let m = case.structure.as_ref().unwrap().assemble().unwrap();
    assert!(
        (m.tower.mass / 347460.232 - 1.0).abs() < 1e-6,
        "tower {}",
        m.tower.mass
    );
    assert!(
        (m.blades[0].mass / 17536.614 - 1.0).abs() < 1e-6,
        "blade {}",
        m.blades[0].mass
    );
    assert!(
        (m.total.mass / 6148850.074 - 1.0).abs() < 1e-6,
        "total {}",
        m.total.mass
    );
    let root_to_cm = 362132.653 / 17536.614;
    let apex = m.hub.center_of_mass;
    let along = (m.blades[0].center_of_mass - apex).norm() - 1.5;
    assert!(
        (along - root_to_cm).abs() < 1e-3,
        "blade centre of mass {along} m from the root, ElastoDyn {root_to_cm}"
    );
    assert!((apex.z - 90.0).abs() < 1e-3, "hub height {}", apex.z);
}

#[test]
fn a_run_with_an_extra_sink_writes_the_files_and_keeps_the_rows_that_check_announces() {
    // The library functions behind the Python `fwt.run(case, out=DIR)` and `fwt.check(case)`.
    let case = Case::load(
        &case_path("free_decay_pitch4.toml"),
        &["simulation.duration=2".into()],
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("fwt-sim-extra-sink-{}", std::process::id()));
    let mut memory = MemorySink::default();
    let summary = fwt_sim::runner::run_with_extra_sink(&case, &dir, false, &mut memory).unwrap();
    assert_eq!(summary.files.len(), 3, "{:?}", summary.files);
    let out = read_openfast_out(dir.join("free_decay_pitch4.out")).unwrap();
    assert_eq!(out.time().len(), memory.time.len());
    let pitch = memory.channel("PtfmPitch").unwrap();
    for (printed, kept) in out.channel("PtfmPitch").unwrap().iter().zip(&pitch) {
        // ES15.7E2: 8 significant digits
        assert!(
            (printed - kept).abs() <= 5e-8 * kept.abs(),
            "{printed} vs {kept}"
        );
    }
    let check = fwt_sim::runner::check(&case).unwrap();
    assert_eq!(check.channels, memory.channels);
    assert!(
        check.line().ends_with(": ok (2 s at dt = 0.0125 s)"),
        "{}",
        check.line()
    );
    std::fs::remove_dir_all(&dir).ok();
}
