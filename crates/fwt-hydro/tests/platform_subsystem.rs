//! The platform and mooring subsystems: HydroDyn's loads at t = 0 of the free decay, analytic
//! Jacobians against finite differences, and the convolution history mechanics.

mod common;

use common::*;
use fwt_core::Subsystem;
use fwt_hydro::kernel::{KernelSettings, RadiationKernel};
use fwt_hydro::mooring::{LinearMooring, LinearMooringParams};
use fwt_hydro::platform::{PlatformHydro, PlatformHydroParams, RadiationModel};
use fwt_hydro::statespace::{EraSettings, RadiationStateSpace};
use nalgebra::Vector6;

fn params(
    b: &Barge,
    radiation: RadiationModel,
    additional: Option<LinearMooringParams>,
) -> PlatformHydroParams {
    PlatformHydroParams {
        rho: DIMS.rho,
        g: DIMS.g,
        displaced_volume: 6000.0,
        centre_of_buoyancy_xy: [0.0, 0.0],
        hydrostatic_stiffness: b.stiffness,
        added_mass_inf: b.radiation.added_mass_inf.unwrap(),
        radiation,
        additional,
    }
}

/// First output row of `free_decay_pitch4.out` (t = 0: heave -0.127 m, pitch 4 deg, at rest):
/// B1HdSFzi = 6.2225768E+07, B1HdSMyi = -1.4070070E+08, B1AddFxi = -1.4318682E+04,
/// B1AddFzi = 2.3664299E+03, B1AddMxi = 7.5398224E+02, B1AddMyi = -1.8460766E+06.
#[test]
fn free_decay_initial_loads_match_hydrodyn() {
    let Some(b) = barge() else { return };
    let mut hydro = PlatformHydro::new(
        "hydro",
        params(
            &b,
            RadiationModel::None,
            Some(LinearMooringParams::thesis_iti_barge()),
        ),
    )
    .unwrap();
    let u = motion(
        [0.0, 0.0, -0.127, 0.0, 4f64.to_radians(), 0.0],
        [0.0; 6],
        [0.0; 6],
    );
    let ch = channels(&mut hydro, 0.0, &[], &u);
    let rel = |name: &str, expected: f64| {
        let v = channel(&hydro, &ch, name);
        assert!(
            (v - expected).abs() <= 2e-7 * expected.abs(),
            "{name}: {v} vs HydroDyn {expected}"
        );
    };
    rel("B1HdSFzi", 6.2225768e7);
    rel("B1HdSMyi", -1.4070070e8);
    rel("B1AddFxi", -1.4318682e4);
    rel("B1AddFzi", 2.3664299e3);
    rel("B1AddMxi", 7.5398224e2);
    rel("B1AddMyi", -1.8460766e6);
    assert_eq!(channel(&hydro, &ch, "B1HdSFxi"), 0.0);
    // The separate mooring subsystem gives the same additional loads.
    let mut moor = LinearMooring::new("mooring", LinearMooringParams::thesis_iti_barge()).unwrap();
    let y = outputs(&mut moor, 0.0, &[], &u);
    assert!((y[4] - -1.8460766e6).abs() < 1.0 && (y[2] - 2.3664299e3).abs() < 1e-3);
    // Total = parts.
    let total = channel(&hydro, &ch, "HydroFzi");
    let parts = channel(&hydro, &ch, "B1HdSFzi")
        + channel(&hydro, &ch, "B1RdtFzi")
        + channel(&hydro, &ch, "B1AddFzi");
    assert!((total - parts).abs() < 1e-6);
}

fn general_motion() -> Vec<f64> {
    motion(
        [0.7, -0.3, -0.2, 0.05, -0.12, 0.3],
        [0.4, -0.2, 0.1, 0.02, -0.03, 0.01],
        [0.3, 0.1, -0.2, 0.01, 0.02, -0.015],
    )
}

#[test]
fn jacobians_match_finite_differences_for_every_radiation_model() {
    let Some(b) = barge() else { return };
    let kernel = RadiationKernel::from_damping(
        &b.radiation,
        &KernelSettings {
            t_max: 30.0,
            dt: 0.05,
        },
    )
    .unwrap();
    let (ss, _) = RadiationStateSpace::from_kernel_era(
        &kernel,
        &EraSettings {
            order: 12,
            sample_step: 0.2,
            blocks: 40,
            rotation_scale: 10.0,
            min_damping_ratio: 0.02,
        },
    )
    .unwrap();
    let u = general_motion();
    let models = [
        RadiationModel::None,
        RadiationModel::Convolution(kernel),
        RadiationModel::StateSpace(ss),
    ];
    for model in models {
        let mut hydro = PlatformHydro::new(
            "hydro",
            params(&b, model, Some(LinearMooringParams::thesis_iti_barge())),
        )
        .unwrap();
        let n_x = hydro.states().len();
        // A non-trivial convolution history: three converged steps.
        for k in 0..3 {
            let t = k as f64 * 0.05;
            if k > 0 {
                hydro.begin_step(t, 0.05).unwrap();
            }
            let uk = motion(
                [0.0; 6],
                [0.1 * k as f64, 0.0, -0.05, 0.0, 0.01 * k as f64, 0.0],
                [0.0; 6],
            );
            let offsets = fwt_core::port_offsets(hydro.input_ports());
            hydro
                .end_step(&view(t, &[]), fwt_core::PortValues::new(&uk, &offsets))
                .unwrap();
        }
        hydro.begin_step(0.15, 0.05).unwrap();
        let x: Vec<f64> = (0..n_x).map(|k| 1e3 * ((k as f64) * 0.7).sin()).collect();
        let worst = check_jacobians(&mut hydro, 0.15, &x, &u);
        assert!(worst < 1e-6, "worst relative Jacobian error {worst}");
    }
    let mut moor = LinearMooring::new("mooring", LinearMooringParams::thesis_iti_barge()).unwrap();
    assert!(check_jacobians(&mut moor, 0.0, &[], &u) < 1e-6);
}

/// Loads are linear in the velocity and acceleration inputs with exactly the declared gains:
/// `-A_inf` on the acceleration, `-(B_add + h/2 K(0))` on the velocity for the convolution, and
/// no direct velocity dependence for the state-space model (its memory force comes from states).
#[test]
fn load_dependence_on_velocity_and_acceleration_is_as_declared() {
    let Some(b) = barge() else { return };
    let kernel = RadiationKernel::from_damping(&b.radiation, &KernelSettings::default()).unwrap();
    let k0 = kernel.values[0];
    let (ss, _) = RadiationStateSpace::from_kernel_era(
        &kernel,
        &EraSettings {
            order: 10,
            sample_step: 0.2,
            blocks: 30,
            rotation_scale: 10.0,
            min_damping_ratio: 0.02,
        },
    )
    .unwrap();
    let a_inf = b.radiation.added_mass_inf.unwrap();
    let base = [0.1, 0.0, -0.1, 0.0, 0.05, 0.0];
    let dv = [0.3, -0.1, 0.2, 0.01, -0.02, 0.03];
    let da = [0.2, 0.1, -0.3, 0.02, 0.01, -0.01];
    let y = |h: &mut PlatformHydro, x: &[f64], vel: [f64; 6], acc: [f64; 6]| {
        v6(outputs(h, 0.0, x, &motion(base, vel, acc))
            .try_into()
            .unwrap())
    };
    // Convolution at the kernel step with an empty history.
    let mut conv = PlatformHydro::new(
        "hydro",
        params(&b, RadiationModel::Convolution(kernel), None),
    )
    .unwrap();
    conv.begin_step(0.0125, 0.0125).unwrap();
    let y0 = y(&mut conv, &[], [0.0; 6], [0.0; 6]);
    let yv = y(&mut conv, &[], dv, [0.0; 6]);
    let ya = y(&mut conv, &[], [0.0; 6], da);
    let expected_v = -(k0 * 0.5 * 0.0125) * v6(dv);
    let expected_a = -(a_inf * v6(da));
    assert!((yv - y0 - expected_v).norm() <= 1e-9 * expected_v.norm());
    assert!((ya - y0 - expected_a).norm() <= 1e-9 * expected_a.norm());
    eprintln!("convolved kernel entries: {}", conv.convolution_pairs());
    assert!(
        conv.convolution_pairs() < 36 && conv.convolution_pairs() >= 6,
        "{} pairs",
        conv.convolution_pairs()
    );
    // State space: the velocity does not enter the output directly.
    let mut sshydro =
        PlatformHydro::new("hydro", params(&b, RadiationModel::StateSpace(ss), None)).unwrap();
    let x = vec![0.5; sshydro.states().len()];
    let d = y(&mut sshydro, &x, dv, [0.0; 6]) - y(&mut sshydro, &x, [0.0; 6], [0.0; 6]);
    assert!(d.norm() == 0.0, "{d:?}");
}

#[test]
fn invalid_inputs_and_parameters_are_reported_not_panicked() {
    let Some(b) = barge() else { return };
    let mut p = params(&b, RadiationModel::None, None);
    p.displaced_volume = f64::NAN;
    assert!(PlatformHydro::new("hydro", p).is_err());
    let mut hydro = PlatformHydro::new("hydro", params(&b, RadiationModel::None, None)).unwrap();
    let mut u = general_motion();
    u[8] = f64::NAN;
    let n_y = 6;
    let mut y = vec![0.0; n_y];
    let uo = fwt_core::port_offsets(hydro.input_ports());
    let yo = fwt_core::port_offsets(hydro.output_ports());
    let r = hydro.outputs(
        &view(0.0, &[]),
        fwt_core::PortValues::new(&u, &uo),
        fwt_core::PortValuesMut::new(&mut y, &yo),
    );
    assert!(matches!(
        r,
        Err(fwt_core::SubsystemError::InvalidInput { .. })
    ));
    let bad = RadiationStateSpace {
        a: faer::Mat::zeros(3, 3),
        b: faer::Mat::zeros(3, 5),
        c: faer::Mat::zeros(6, 3),
    };
    assert!(
        PlatformHydro::new("hydro", params(&b, RadiationModel::StateSpace(bad), None)).is_err()
    );
    let _ = Vector6::<f64>::zeros();
}
