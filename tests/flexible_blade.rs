//! Flexible blades on the turning rotor through the one coordinator: the conservation law of a
//! blade spinning at a constant speed (the Jacobi integral), and the thesis' rotating-blade test
//! against BeamDyn.

use fwt_core::rigid::{MOTION_LEN, RigidMotion};
use fwt_integration_tests::{
    FreeFlexibleTurbine, channel, free_flexible_turbine_in_vacuum, have_reference, hub_motion,
    rigid_turbine_invariants, run_case,
};
use fwt_sim::output::metrics::{Window, window_statistics};
use fwt_sim::output::read_openfast_out;
use fwt_sim::{AssemblyBuilder, IntegratorSettings};
use fwt_struct::flexible_blade::root_motion;
use fwt_struct::rigid_turbine::{
    BaseMotion, GeneratorTorqueSource, PitchSource, RigidTurbineSettings, RotorSpeed, output,
};
use fwt_struct::{BladeMounting, FlexibleBlade, FlexibleChain, RigidTurbine, TurbineMassInput};
use nalgebra::Vector3;

/// The tapered 40 m test blade (offsets, pre-twist, shear flexibility, undamped).
fn blade() -> (FlexibleChain, f64) {
    fwt_integration_tests::tapered_test_blade()
}

fn structure() -> TurbineMassInput {
    fwt_integration_tests::turbine_structure()
}

const SPIN: f64 = 1.6; // rad/s, well above the NREL 5-MW's rated speed

fn turbine(input: &TurbineMassInput) -> RigidTurbine {
    let settings = RigidTurbineSettings {
        held_platform_dofs: [false; 6],
        gravity: 0.0,
        gearbox_ratio: 97.0,
        generator_inertia: 534.116,
        generator_efficiency: 1.0,
        base: BaseMotion::Fixed,
        rotor_speed: RotorSpeed::Held { speed: SPIN },
        initial_azimuth: 0.3,
        pitch: PitchSource::Fixed([0.0; 3]),
        generator_torque: GeneratorTorqueSource::Constant(0.0),
        aero_loads: false,
        platform_loads: vec![],
        rotor_loads: vec![],
        tower: None,
        initial_pose: [0.0; 6],
        initial_rates: [0.0; 6],
        section_radii: vec![],
        imu_offset: [0.0; 3],
        drivetrain_torsion: None,
        yaw_bearing: None,
    };
    RigidTurbine::new("turbine", input, settings).unwrap()
}

fn hub_at(t: &RigidTurbine, time: f64) -> RigidMotion {
    let y = t.outputs_at(time, &[], &[], &[], [0.0; 3]);
    let off = fwt_core::port_offsets(fwt_core::Subsystem::output_ports(t));
    let hub = &y[off[output::HUB_MOTION]..off[output::HUB_MOTION] + MOTION_LEN];
    RigidMotion::read(hub)
}

/// Largest drift of the Jacobi integral `T + V - Omega . L` over `t_end` for step `dt`,
/// relative to the blade's initial strain energy and to the integral itself.
fn jacobi_drift(dt: f64, t_end: f64) -> (f64, f64) {
    let input = structure();
    let (chain, length) = blade();
    let mounting = BladeMounting {
        index: 1,
        blades: 3,
        hub_radius: 1.5,
        precone: -0.05,
        pitch: 0.1,
        gravity: 0.0,
    };
    // released from the shape it would take under gravity at this speed
    let deflected = FlexibleBlade::new(
        "blade2",
        chain.clone(),
        BladeMounting {
            gravity: 60.0,
            ..mounting.clone()
        },
        length,
    )
    .unwrap();
    let t = turbine(&input);
    let q0 = deflected.static_deflection(&hub_at(&t, 0.0)).unwrap();
    let blade = FlexibleBlade::new("blade2", chain.clone(), mounting.clone(), length)
        .unwrap()
        .with_initial_deflection(q0.clone())
        .unwrap();
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(turbine(&input)));
    b.add(Box::new(blade));
    b.connect("turbine.hub_motion", "blade2.hub_motion");
    let mut c = b
        .build(
            IntegratorSettings {
                dt,
                rho_inf: 1.0,
                tolerance: 1e-13,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
    c.initialize().unwrap();
    let g = Vector3::zeros();
    let jacobi = |time: f64, q: &[f64], qd: &[f64]| {
        let hub = hub_at(&t, time);
        let root = root_motion(&hub, &mounting);
        let omega = hub.angular_velocity;
        chain.kinetic_energy(&root, q, qd) + chain.potential_energy(&root, q, &g)
            - omega.dot(&chain.angular_momentum(&root, q, qd, &hub.position))
    };
    let strain = chain.potential_energy(&root_motion(&hub_at(&t, 0.0), &mounting), &q0, &g);
    let (q, qd, _) = c.coordinates();
    let j0 = jacobi(0.0, q, qd);
    let mut drift: f64 = 0.0;
    for k in 1..=(t_end / dt).round() as usize {
        c.step().unwrap();
        let (q, qd, _) = c.coordinates();
        drift = drift.max((jacobi(k as f64 * dt, q, qd) - j0).abs());
    }
    (drift / strain, drift / j0.abs())
}

#[test]
fn a_spinning_undamped_blade_conserves_its_jacobi_integral() {
    let (d1, r1) = jacobi_drift(0.01, 20.0);
    let (d2, r2) = jacobi_drift(0.005, 20.0);
    println!(
        "Jacobi integral drift over 20 s at 1.6 rad/s: {d1:.2e} / {d2:.2e} of the initial strain energy, {r1:.2e} / {r2:.2e} of the integral (dt 0.01 / 0.005 s)"
    );
    // Measured 3.8e-4 and 9.7e-5 of the strain energy (second order: the scheme's error, not
    // the equations'); 1.7e-6 and 4.4e-7 of the integral itself.
    let order = (d1 / d2).log2();
    assert!(d1 < 1e-3 && r1 < 5e-6, "{d1:e} {r1:e}");
    assert!(order > 1.7 && order < 2.3, "order {order}");
}

/// Energy and angular momentum drift of the free flexible turbine in vacuum: platform free and
/// tumbling, rotor free at 12.1 rpm, three undamped flexible blades released from a deflected
/// shape; no gravity, aerodynamics, hydrodynamics or generator torque. Returns the largest
/// relative drift of (energy, angular momentum) over `t_end` at step `dt`.
fn free_flexible_turbine_drift(dt: f64, t_end: f64) -> (f64, f64, f64) {
    let FreeFlexibleTurbine {
        builder: b,
        probe,
        input,
        chain,
        mountings,
    } = free_flexible_turbine_in_vacuum(0.0, None);
    let (n_gear, j_gen) = (97.0, 534.116);
    let hub_of = |q: &[f64], qd: &[f64]| hub_motion(&probe, q, qd);
    let mut c = b
        .build(
            IntegratorSettings {
                dt,
                rho_inf: 1.0,
                tolerance: 1e-13,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
    c.initialize().unwrap();
    let nb = chain.n_coordinates();
    let g = Vector3::zeros();
    let invariants = |q: &[f64], qd: &[f64]| {
        assert_eq!(q.len(), 7 + 3 * nb);
        let (_, mut h, mut e) = rigid_turbine_invariants(&input, &q[..7], &qd[..7], n_gear, j_gen);
        let hub = hub_of(&q[..7], &qd[..7]);
        for (k, m) in mountings.iter().enumerate() {
            let (qb, qdb) = (
                &q[7 + k * nb..7 + (k + 1) * nb],
                &qd[7 + k * nb..7 + (k + 1) * nb],
            );
            let root = root_motion(&hub, m);
            e += chain.kinetic_energy(&root, qb, qdb) + chain.potential_energy(&root, qb, &g);
            h += chain.angular_momentum(&root, qb, qdb, &Vector3::zeros());
        }
        (e, h)
    };
    let (q, qd, _) = c.coordinates();
    let (e0, h0) = invariants(q, qd);
    let (mut de, mut dh, mut pitch): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for _ in 0..(t_end / dt).round() as usize {
        c.step().unwrap();
        let (q, qd, _) = c.coordinates();
        let (e, h) = invariants(q, qd);
        de = de.max((e - e0).abs() / e0);
        dh = dh.max((h - h0).norm() / h0.norm());
        pitch = pitch.max(q[4].abs());
    }
    (de, dh, pitch)
}

#[test]
fn the_free_flexible_turbine_in_vacuum_conserves_energy_and_angular_momentum() {
    let (de, dh, pitch) = free_flexible_turbine_drift(0.01, 20.0);
    let (de2, dh2, _) = free_flexible_turbine_drift(0.005, 20.0);
    println!(
        "free flexible turbine, 20 s, platform pitch up to {:.1} deg: energy drift {de:.2e} / {de2:.2e}, angular momentum {dh:.2e} / {dh2:.2e} (dt 0.01 / 0.005 s)",
        pitch.to_degrees()
    );
    // Measured over 20 s (platform pitch up to 28 deg): energy 1.3e-5 / 3.8e-6, angular
    // momentum 4.1e-5 / 1.05e-5; over 60 s (up to 48 deg) 1.5e-5 / 3.8e-6 and 4.1e-5 / 1.1e-5:
    // the largest error comes early and does not accumulate. Second order: the scheme's error,
    // the equations conserve both. The 1e-6 over 60 s needs a finer step
    // (`the_free_flexible_turbine_conserves_energy_to_1e_6_over_60_s`, ignored: minutes).
    assert!(pitch > 0.1, "the platform should tumble ({pitch})");
    assert!(de < 3e-5 && dh < 8e-5, "{de:e} {dh:e}");
    for (a, b) in [(de, de2), (dh, dh2)] {
        let order = (a / b).log2();
        assert!(order > 1.7 && order < 2.3, "order {order}");
    }
}

// The 60 s energy figure at a fine step: 20 s in release (17 Dec 2026; 4 min when it was
// first written), so it runs in CI with the rest.
#[test]
fn the_free_flexible_turbine_conserves_energy_to_1e_6_over_60_s() {
    let (de, dh, pitch) = free_flexible_turbine_drift(0.0025, 60.0);
    println!(
        "free flexible turbine, 60 s at dt 0.0025 s, platform pitch up to {:.1} deg: energy drift {de:.2e}, angular momentum {dh:.2e}",
        pitch.to_degrees()
    );
    assert!(de < 1e-6, "{de:e}");
}

/// Amplitude (half range) and mean over t >= 20 s of a channel, ours and BeamDyn's.
fn compare(
    sink: &fwt_sim::runner::MemorySink,
    reference: &fwt_sim::output::OutFile,
    name: &str,
) -> (f64, f64, f64, f64) {
    let w = Window::new(20.0, 60.0);
    let ours = window_statistics(&sink.time, &channel(sink, name), w).unwrap();
    let theirs = window_statistics(reference.time(), reference.channel(name).unwrap(), w).unwrap();
    (
        ours.half_range(),
        theirs.half_range(),
        ours.mean,
        theirs.mean,
    )
}

#[test]
fn rotating_blade_under_gravity_matches_beamdyn_with_the_thesis_substructures() {
    let Some(path) =
        have_reference("openfast/rotating_blade_gravity/rotating_blade_gravity_BD.out.gz")
    else {
        return;
    };
    let reference = read_openfast_out(&path).unwrap();
    let (sink, _) = run_case(
        "nrel5mw/rotating_blade_gravity.toml",
        &[
            "blades.substructures=10",
            "blades.modes=0.125",
            "blades.elements_per_interval=2",
        ],
    );
    // Issue target 5 % (amplitudes and means of tip deflections and root moments); measured
    // +2.4, +0.9, +1.2, +0.2, +0.4, +1.2 %; means TipTDzr +0.6 %, RootFzr +0.06 %.
    for (name, tolerance) in [
        ("B1TipTDxr", 0.05),
        ("B1TipTDyr", 0.02),
        ("B1TipTDzr", 0.03),
        ("B1RootMxr", 0.01),
        ("B1RootMyr", 0.02),
        ("B1RootMzr", 0.03),
    ] {
        let (a, b, _, _) = compare(&sink, &reference, name);
        println!(
            "{name}: amplitude {a:.5e} vs BeamDyn {b:.5e} ({:+.2} %)",
            100.0 * (a / b - 1.0)
        );
        assert!((a / b - 1.0).abs() < tolerance, "{name}: {a} vs {b}");
    }
    for (name, tolerance) in [("B1TipTDzr", 0.015), ("B1RootFzr", 0.003)] {
        let (_, _, m, r) = compare(&sink, &reference, name);
        println!(
            "{name}: mean {m:.5e} vs BeamDyn {r:.5e} ({:+.2} %)",
            100.0 * (m / r - 1.0)
        );
        assert!((m / r - 1.0).abs() < tolerance, "{name}: {m} vs {r}");
    }
    // The rotor turns at exactly 12.1 rpm (held), blade 1 up at t = 0.
    let speed = channel(&sink, "RotSpeed");
    assert!(speed.iter().all(|v| (v - 12.1).abs() < 1e-9));
}
