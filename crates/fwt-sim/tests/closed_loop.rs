//! The closed-loop linear model of the floating turbine (`controller = "continuous_pi"`,
//! docs/linearisation.md "The closed loop"): ROSCO's speed loops as continuous states turn the
//! platform-pitch mode of the rigid NREL 5-MW on the ITI barge at 14 m/s from damped (pitch
//! frozen) to negatively damped (tuned gains), the platform-pitch/controller interaction that the
//! time domain shows as a limit cycle at the same frequency. Run with `--nocapture` for figures.

use std::path::{Path, PathBuf};

use fwt_core::testdata::reference_file;
use fwt_sim::case::Case;
use fwt_sim::linearize::{Mode, ModeKind};
use fwt_sim::mbc::linearize_case_mbc;
use fwt_sim::runner::{MemorySink, run_with_sink};

fn case_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/campbell_closed_loop.toml")
}

/// The oscillatory mode labelled `PtfmPitch` of a case, linearised at 240 s (the end of the
/// run-up) over 8 azimuths.
fn platform_pitch_mode_of(path: &Path, set: &[String]) -> Mode {
    let case = Case::load(path, set).unwrap();
    let model = linearize_case_mbc(&case, 240.0, 8).unwrap().model;
    model
        .modes()
        .unwrap()
        .into_iter()
        .find(|m| m.kind == ModeKind::Oscillatory && m.label == "PtfmPitch")
        .expect("a platform-pitch mode")
}

/// The platform-pitch mode of the rigid closed-loop case at 14 m/s, with the pitch gains scaled
/// by `gain_scale` after the run-up.
fn platform_pitch_mode(gain_scale: f64) -> Mode {
    platform_pitch_mode_of(&case_path(), &[format!("control.gain_scale={gain_scale}")])
}

#[test]
fn the_tuned_speed_loop_destabilises_the_platform_pitch_mode() {
    if reference_file("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    let frozen = platform_pitch_mode(0.0);
    let quarter = platform_pitch_mode(0.25);
    let tuned = platform_pitch_mode(1.0);
    for (what, m) in [
        ("frozen", &frozen),
        ("quarter gains", &quarter),
        ("tuned", &tuned),
    ] {
        eprintln!(
            "{what}: PtfmPitch {:.4} Hz, damping {:.2} %",
            m.natural_freq_hz,
            100.0 * m.damping_ratio
        );
    }
    // Measured 18 Dec 2026: frozen 0.0870 Hz, +12.5 %; quarter gains 0.0675 Hz, +3.1 %;
    // tuned 0.0830 Hz, -6.0 %. The target is the sign change the thesis and the literature
    // describe (a speed loop faster than the platform-pitch mode feeds it negative damping);
    // the bands guard the measured values.
    assert!(
        (frozen.damping_ratio - 0.125).abs() < 0.02,
        "{}",
        frozen.damping_ratio
    );
    assert!(
        (tuned.damping_ratio + 0.060).abs() < 0.015,
        "{}",
        tuned.damping_ratio
    );
    assert!(quarter.damping_ratio > 0.0 && quarter.damping_ratio < frozen.damping_ratio);
    assert!(
        (tuned.natural_freq_hz - 0.0830).abs() < 0.003,
        "{}",
        tuned.natural_freq_hz
    );
}

/// The same interaction in the time domain: with the tuned gains from t = 0 (no run-up) the
/// platform does not settle in steady wind and still water but oscillates in pitch at the
/// unstable mode's frequency.
#[test]
fn the_time_domain_limit_cycle_is_at_the_unstable_mode() {
    if reference_file("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    let set = [
        "control.run_up_gain_scale=[1.0, 0.0]".to_string(),
        "simulation.duration=250".to_string(),
    ];
    let case = Case::load(&case_path(), &set).unwrap();
    let mut sink = MemorySink::default();
    run_with_sink(&case, &mut sink, false).unwrap();
    let time = sink.time.clone();
    let pitch = sink.channel("PtfmPitch").unwrap();
    let window: Vec<f64> = time
        .iter()
        .zip(&pitch)
        .filter(|(t, _)| **t >= 100.0)
        .map(|(_, p)| *p)
        .collect();
    let mean = window.iter().sum::<f64>() / window.len() as f64;
    let std = (window.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / window.len() as f64).sqrt();
    // Zero crossings of the fluctuation give the period.
    let crossings: Vec<usize> = (1..window.len())
        .filter(|&k| (window[k - 1] - mean) < 0.0 && (window[k] - mean) >= 0.0)
        .collect();
    let dt = time[1] - time[0];
    let period =
        (crossings[crossings.len() - 1] - crossings[0]) as f64 * dt / (crossings.len() - 1) as f64;
    eprintln!(
        "limit cycle: PtfmPitch std {std:.2} deg, period {period:.2} s ({:.4} Hz)",
        1.0 / period
    );
    // Measured 18 Dec 2026: std 5.9 deg, period 12.2 s (0.082 Hz); the linear mode: 0.083 Hz, -6 %.
    assert!(std > 2.0, "the platform settled: std {std} deg");
    assert!((1.0 / period - 0.081).abs() < 0.006, "period {period} s");
}

/// The same interaction on the fully flexible turbine (`campbell_flexible.toml` with the
/// continuous controller and the run-up of the rigid case; tower, blades, drivetrain torsion):
/// the tower and blades shift the platform-pitch mode a little and keep the sign change.
#[test]
fn the_flexible_turbine_shows_the_same_interaction() {
    if reference_file("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    let mode = |gain_scale: f64| {
        let set = [
            "control.controller=\"continuous_pi\"".to_string(),
            "control.run_up_gain_scale=[0.25, 240.0]".to_string(),
            format!("control.gain_scale={gain_scale}"),
            "simulation.duration=300".to_string(),
            "rotor.initial_speed=\"12 rpm\"".to_string(),
            "rotor.pitch=\"8 deg\"".to_string(),
            "wind.speed=14.0".to_string(),
        ];
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/nrel5mw_itibarge/campbell_flexible.toml");
        platform_pitch_mode_of(&path, &set)
    };
    let (frozen, tuned) = (mode(0.0), mode(1.0));
    eprintln!(
        "flexible: frozen {:.4} Hz {:.2} %, tuned {:.4} Hz {:.2} %",
        frozen.natural_freq_hz,
        100.0 * frozen.damping_ratio,
        tuned.natural_freq_hz,
        100.0 * tuned.damping_ratio
    );
    // Measured 18 Dec 2026: frozen 0.0847 Hz, +14.3 %; tuned 0.0802 Hz, -7.4 % (rigid:
    // 0.0870 Hz, +12.5 %; 0.0830 Hz, -6.0 %).
    assert!(
        (frozen.damping_ratio - 0.143).abs() < 0.02,
        "{}",
        frozen.damping_ratio
    );
    assert!(
        (tuned.damping_ratio + 0.074).abs() < 0.015,
        "{}",
        tuned.damping_ratio
    );
    assert!(
        (tuned.natural_freq_hz - 0.0802).abs() < 0.003,
        "{}",
        tuned.natural_freq_hz
    );
}
