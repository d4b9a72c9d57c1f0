//! The yaw bearing as a degree of freedom (ElastoDyn YawDOF with ServoDyn's yaw spring and
//! damper; `[tower] yaw_stiffness`, `yaw_damping`, docs/structure.md "The yaw bearing"): the
//! nacelle turns on the flexible tower's top about its z axis.

use fwt_integration_tests::{channel, have_reference, mean_between, run_case, turbine_structure};
use fwt_sim::case::Case;
use nalgebra::Vector3;

/// YawSpr and YawDamp of the deck's ServoDyn file.
const YAW_STIFFNESS: f64 = 9.02832e9;
const YAW_DAMPING: f64 = 1.916e7;

/// The nacelle, hub, rigid blades and generator about the tower axis (the structure file's mass
/// figures; the held rotor turns with the nacelle).
fn yaw_inertia() -> f64 {
    let input = turbine_structure();
    let m = input.assemble().unwrap();
    let mut above = m.nacelle.combine(&m.hub);
    for b in &m.blades {
        above = above.combine(b);
    }
    let top = Vector3::new(0.0, 0.0, input.tower.top_height);
    // the generator's axial inertia on the tilted shaft
    let tilt = input.rotor.shaft_tilt_deg.to_radians();
    above.inertia_about(&top)[(2, 2)] + 534.116 * tilt.sin().powi(2)
}

/// Free yaw vibration of the parked turbine on a fixed base, its tower made stiff (bending x 1e4,
/// torsion x 1e6) so that the bearing alone is the spring: period and decrement from the zero
/// crossings and the peaks of `NacYaw`.
fn free_yaw_vibration(damping: f64) -> (f64, f64) {
    let stiffness = format!("tower.yaw_stiffness={YAW_STIFFNESS}");
    let damping = format!("tower.yaw_damping={damping}");
    let (sink, _) = run_case(
        "nrel5mw_itibarge/parked_modes.toml",
        &[
            "simulation.fidelity=flexible_tower",
            "base_motion={mode=\"fixed\"}",
            &stiffness,
            &damping,
            "tower.initial_yaw=\"0.5 deg\"",
            "tower.bending_stiffness_scale=1e4",
            "tower.torsional_stiffness_scale=1e6",
            "simulation.dt=0.001",
            "simulation.output_dt=0.001",
            "simulation.duration=2",
        ],
    );
    let t = sink.time.clone();
    let yaw = channel(&sink, "NacYaw");
    assert!((yaw[0] - 0.5).abs() < 1e-12, "initial yaw {}", yaw[0]);
    let crossings: Vec<f64> = (0..yaw.len() - 1)
        .filter(|&k| yaw[k].signum() != yaw[k + 1].signum())
        .map(|k| t[k] - yaw[k] * (t[k + 1] - t[k]) / (yaw[k + 1] - yaw[k]))
        .collect();
    assert!(crossings.len() >= 10, "{} zero crossings", crossings.len());
    let half_periods = crossings.len() - 1;
    let frequency = half_periods as f64 / (2.0 * (crossings[half_periods] - crossings[0]));
    // positive peaks: the decrement per period
    let peaks: Vec<f64> = (1..yaw.len() - 1)
        .filter(|&k| yaw[k] > yaw[k - 1] && yaw[k] >= yaw[k + 1] && yaw[k] > 0.0)
        .map(|k| yaw[k])
        .collect();
    let decrement = (peaks[0] / peaks[peaks.len() - 1]).ln() / (peaks.len() - 1) as f64;
    (frequency, decrement)
}

#[test]
fn yaw_mode_is_the_bearing_spring_on_the_nacelle_and_rotor_yaw_inertia() {
    if have_reference("openfast/deck/NRELOffshrBsline5MW_ElastoDyn_Tower.dat").is_none() {
        return;
    }
    let inertia = yaw_inertia();
    let expected = (YAW_STIFFNESS / inertia).sqrt() / (2.0 * std::f64::consts::PI);
    let (undamped, decrement) = free_yaw_vibration(0.0);
    println!(
        "yaw inertia {inertia:.6e} kg m^2: expected {expected:.5} Hz, measured {undamped:.5} Hz ({:+.3e}), decrement {decrement:.2e}",
        undamped / expected - 1.0
    );
    // measured 3.00344 Hz against 3.00356 Hz (-3.8e-5: the stiff tower's own compliance and the
    // step); no damping but the scheme's (rho_inf 0.9 at omega dt = 0.019: measured 1.6e-6)
    assert!((undamped / expected - 1.0).abs() < 2e-4);
    assert!(decrement.abs() < 1e-5, "decrement {decrement:e}");
    // YawDamp: zeta = c / (2 sqrt(k I)), the decrement 2 pi zeta / sqrt(1 - zeta^2)
    let zeta = YAW_DAMPING / (2.0 * (YAW_STIFFNESS * inertia).sqrt());
    let expected_decrement = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
    let (_, decrement) = free_yaw_vibration(YAW_DAMPING);
    println!("damped: zeta {zeta:.5}, decrement {decrement:.5} against {expected_decrement:.5}");
    // measured zeta 0.02003, decrement 0.12584 against 0.12585 (-8e-5)
    assert!((decrement / expected_decrement - 1.0).abs() < 1e-3);
}

#[test]
fn the_bearing_spring_carries_the_nacelle_yaw_moment_in_the_floating_turbine() {
    if have_reference("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    // The steady 14 m/s floating turbine with the flexible tower (rigid blades): the moment the
    // nacelle puts on the tower top about its axis (YawBrMzp) is the spring's and damper's; over
    // a window the damper's mean is the change of the angle, so the means match k NacYaw.
    let (sink, _) = run_case(
        "nrel5mw_itibarge/full_14mps_steady.toml",
        &[
            "simulation.fidelity=flexible_tower",
            "simulation.duration=40",
        ],
    );
    let t = &sink.time;
    let yaw = mean_between(t, &channel(&sink, "NacYaw"), 20.0, 40.0).to_radians();
    let moment = 1e3 * mean_between(t, &channel(&sink, "YawBrMzp"), 20.0, 40.0);
    println!(
        "mean NacYaw {:.3e} deg, k NacYaw {:.4e} N m, YawBrMzp {moment:.4e} N m",
        yaw.to_degrees(),
        YAW_STIFFNESS * yaw
    );
    // measured -0.0033 deg; OpenFAST's full_14mps_steady (fully flexible) -0.0039 deg over the
    // same window: the bearing turns by thousandths of a degree in both
    assert!(yaw.to_degrees() < -0.0015 && yaw.to_degrees() > -0.007);
    // measured relative difference 9e-4 (the damper's mean over a window that is not a whole
    // number of cycles)
    assert!((YAW_STIFFNESS * yaw / moment - 1.0).abs() < 5e-3);
}

#[test]
fn the_rigid_preset_keeps_the_rigid_bearing_and_a_rigid_tower_refuses_the_keys() {
    let path = fwt_integration_tests::case_path("nrel5mw_itibarge/full_14mps_turb.toml");
    if have_reference("wind/turb_14mps.bts").is_none() {
        return;
    }
    // the rigid preset (the thesis' 7 DoF) drops the yaw keys
    let case = Case::load(&path, &["simulation.fidelity=rigid".to_string()]).unwrap();
    let co = fwt_sim::runner::build(&case).unwrap();
    assert!(!co.unknown_names().iter().any(|n| n.contains("NacYaw")));
    let case = Case::load(&path, &["simulation.fidelity=flexible_tower".to_string()]).unwrap();
    let co = fwt_sim::runner::build(&case).unwrap();
    assert!(co.unknown_names().iter().any(|n| n.contains("NacYaw")));
    // a rigid tower with the keys: refused, saying why
    let case = Case::load(&path, &["tower.model=\"rigid\"".to_string()]).unwrap();
    let message = format!(
        "{:#}",
        fwt_sim::runner::build(&case).err().expect("refused")
    );
    assert!(message.contains("tower.yaw_stiffness"), "{message}");
}
