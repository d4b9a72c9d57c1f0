//! `[hydro] nonlinear = ...` (fwt_lpv::platform through fwt_sim::nonlinear_hydro) in the
//! coupled runner, with the shipped model file `cases/nrel5mw_itibarge/hydro/barge_lpv.json`:
//! exact equality with the linear model at the equilibrium pose, convergence to it at small
//! motion, refusals. About 10 s in all.

use std::path::{Path, PathBuf};

use fwt_sim::case::Case;
use fwt_sim::runner::{MemorySink, run_with_sink};

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge")
}

/// A case in a scratch folder with absolute paths: the barge without mooring, `extra` appended.
fn scratch(test: &str, extra: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fwt-nl-hydro-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c = cases_dir();
    let text = format!(
        r#"description = "nonlinear hydro test"
[simulation]
duration = 30.0
dt = 0.0125
output_dt = 0.05
outputs = ["out"]
[environment]
gravity = 9.80665
water_density = 1025.0
water_depth = 150.0
[structure]
file = {structure:?}
[hydro]
potential_file = {barge:?}
displaced_volume = 6000.0
radiation = "convolution"
kernel_t_max = 60.0
nonlinear_models = {models:?}
nonlinear_physical_models = {physical:?}
{extra}
"#,
        structure = c.join("structure.toml"),
        barge = c.join("hydro/Barge"),
        models = c.join("hydro/barge_lpv.json"),
        physical = c.join("hydro/barge_lpv_physical.json"),
    );
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run(path: &Path, overrides: &[&str]) -> MemorySink {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let case = Case::load(path, &o).unwrap();
    let mut sink = MemorySink::default();
    run_with_sink(&case, &mut sink, false).unwrap();
    sink
}

/// Held at the undisplaced (equilibrium) pose in waves: the correction adds exactly nothing,
/// so every platform channel equals the linear run's bit for bit.
#[test]
fn held_at_the_equilibrium_pose_the_run_equals_the_linear_model_exactly() {
    let path = scratch(
        "held",
        "[base_motion]\nmode = \"fixed\"\n[waves]\nhs = 5.0\ntp = 10.0\nseed = 3\n",
    );
    let linear = run(&path, &["simulation.duration=10"]);
    for v in [
        "lpv_balanced",
        "lpv_physical",
        "nonlinear_conv",
        "lpv_raw_jordan",
        "partly_nonlinear",
    ] {
        let nl = run(
            &path,
            &["simulation.duration=10", &format!("hydro.nonlinear={v}")],
        );
        let fz = nl.channel("NlHydFzi").unwrap();
        let my = nl.channel("NlHydMyi").unwrap();
        assert!(
            fz.iter().chain(&my).all(|x| *x == 0.0),
            "{v}: correction not zero"
        );
        for ch in ["HydroFxi", "HydroFzi", "HydroMyi", "B1WvsFzi"] {
            assert_eq!(
                linear.channel(ch).unwrap(),
                nl.channel(ch).unwrap(),
                "{v}: {ch}"
            );
        }
    }
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// Free pitch decay in still water (no mooring): the nonlinear models approach the linear one
/// as the amplitude falls. The pitch nonlinearity of the symmetric barge is cubic in pitch
/// (wall-sided tan²θ, λ∞ and Kr even in ξ5): 16x less relative difference from 2 deg to
/// 0.5 deg; the quadratic terms that couple pitch into heave (Fb and λ∞ change with θ² in
/// heave) give 4x. So a converging model shows 4-16x, a model with an error that does not
/// vanish with the motion about 1x. Measured (30 s, shipped file with Fb and λ∞ on the full
/// thesis grid): nonlinear_conv 7.3x, lpv_tracked 14.1x, lpv_balanced 0.52x (11.2 / 13.0 /
/// 0.45 with the statics on the 0.2 m / 1 deg grid): the balanced basis turns quickly near
/// ξ5 = 0, where heave decouples (docs/hydro.md); the test records that. The gray box
/// (lpv_physical, 16 states): 8.48x.
#[test]
fn free_decay_difference_to_linear_vanishes_with_the_amplitude() {
    let path = scratch("decay", "");
    let ratio = |variant: &str| -> f64 {
        let mut rel = Vec::new();
        for p in [0.5, 2.0] {
            let pitch = format!("initial.pitch={p}");
            let lin = run(&path, &[&pitch]);
            let nl = run(&path, &[&pitch, &format!("hydro.nonlinear={variant}")]);
            let (a, b) = (
                lin.channel("PtfmPitch").unwrap(),
                nl.channel("PtfmPitch").unwrap(),
            );
            rel.push(rms_diff(&a, &b) / p);
        }
        rel[1] / rel[0]
    };
    let conv = ratio("nonlinear_conv");
    let tracked = ratio("lpv_tracked");
    let balanced = ratio("lpv_balanced");
    let physical = ratio("lpv_physical");
    eprintln!(
        "difference ratio 2 deg / 0.5 deg: conv {conv:.2}, tracked {tracked:.2}, balanced {balanced:.2}, physical {physical:.2}"
    );
    // target 4..16 (quadratic..cubic leading term); no convergence: about 1.
    assert!(conv > 3.5 && conv < 20.0, "nonlinear_conv: {conv}");
    assert!(tracked > 3.5 && tracked < 20.0, "lpv_tracked: {tracked}");
    // The gray box (measured 8.48): its one T basis interpolates coherently through ξ5 = 0.
    assert!(
        physical > 3.5 && physical < 20.0,
        "lpv_physical: {physical}"
    );
    assert!(
        balanced < 2.0,
        "lpv_balanced now converges ({balanced}): update docs/hydro.md"
    );
}

#[test]
fn unknown_unavailable_and_mismatched_models_are_refused() {
    let path = scratch("refuse", "");
    let msg = |o: &[&str]| -> String {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        match Case::load(&path, &o) {
            Err(e) => e.to_string(),
            Ok(case) => match fwt_sim::runner::build(&case) {
                Err(e) => format!("{e:#}"),
                Ok(_) => "accepted".into(),
            },
        }
    };
    let m = msg(&["hydro.nonlinear=lpv_fancy"]);
    assert!(
        m.contains("hydro.nonlinear") && m.contains("lpv_balanced"),
        "{m}"
    );
    let m = msg(&[
        "hydro.nonlinear=lpv_physical",
        "hydro.nonlinear_physical_models=\"/nonexistent/barge_lpv_physical.json\"",
    ]);
    assert!(
        m.contains("hydro.nonlinear_physical_models") && m.contains("nonexistent"),
        "{m}"
    );
    // The black-box file is not a gray-box file.
    let m = msg(&[
        "hydro.nonlinear=lpv_physical",
        &format!(
            "hydro.nonlinear_physical_models={:?}",
            cases_dir().join("hydro/barge_lpv.json")
        ),
    ]);
    assert!(m.contains("not a barge gray-box model file"), "{m}");
    let m = msg(&[
        "hydro.nonlinear=lpv_balanced",
        "environment.water_density=1000",
    ]);
    assert!(
        m.contains("environment.water_density") && m.contains("1025"),
        "{m}"
    );
    let m = msg(&[
        "hydro.nonlinear=lpv_balanced",
        "hydro.nonlinear_out_of_grid=wrap",
    ]);
    assert!(m.contains("hydro.nonlinear_out_of_grid"), "{m}");
    let m = msg(&[
        "hydro.nonlinear=lpv_balanced",
        "hydro.nonlinear_models=/nonexistent.json",
    ]);
    assert!(m.contains("nonexistent.json"), "{m}");
}
