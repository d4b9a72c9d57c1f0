//! The rigid chain (free platform + tilted, coned, spinning rotor + generator; no aero, no
//! gravity, no water) integrated by the coordinator, checked against the conservation laws of the
//! free system computed independently from the components: the total angular momentum about the
//! system's mass centre, the linear momentum and the kinetic energy, each summed over platform,
//! tower, nacelle, hub, every blade at its actual azimuth and the generator. A wrong gyroscopic
//! or Coriolis coupling in the chain shows as a drift of these.

use fwt_sim::{AssemblyBuilder, IntegratorSettings};
use fwt_struct::rigid_turbine::{
    BaseMotion, GeneratorTorqueSource, PitchSource, RigidTurbineSettings, RotorSpeed,
};
use fwt_struct::{RigidTurbine, TurbineMassInput};
use nalgebra::Vector3;

use fwt_integration_tests::{rigid_turbine_invariants, turbine_structure as structure};

const N: f64 = 97.0;
const J_G: f64 = 534.116;

fn invariants(
    input: &TurbineMassInput,
    q: &[f64],
    qd: &[f64],
) -> (Vector3<f64>, Vector3<f64>, f64) {
    rigid_turbine_invariants(input, q, qd, N, J_G)
}

/// Largest relative drift of (linear momentum, angular momentum, kinetic energy) over `t_end`
/// seconds at step `dt`, and the largest platform pitch reached.
fn drift(input: &TurbineMassInput, dt: f64, t_end: f64) -> (f64, f64, f64, f64) {
    let settings = RigidTurbineSettings {
        held_platform_dofs: [false; 6],
        gravity: 0.0,
        gearbox_ratio: N,
        generator_inertia: J_G,
        generator_efficiency: 1.0,
        base: BaseMotion::Free,
        rotor_speed: RotorSpeed::Free { initial: 1.27 },
        initial_azimuth: 0.4,
        pitch: PitchSource::Fixed([0.0; 3]),
        generator_torque: GeneratorTorqueSource::Constant(0.0),
        aero_loads: false,
        platform_loads: vec![],
        rotor_loads: vec![],
        tower: None,
        // Tumbling at large angles: platform rotations of tens of degrees over the run.
        initial_pose: [1.0, -2.0, 0.5, 0.2, -0.3, 0.4],
        initial_rates: [0.3, -0.1, 0.2, 0.05, 0.08, -0.06],
        section_radii: vec![],
        imu_offset: [0.0; 3],
        drivetrain_torsion: None,
        yaw_bearing: None,
    };
    let turbine = RigidTurbine::new("turbine", input, settings).unwrap();
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(turbine));
    let mut c = b
        .build(
            IntegratorSettings {
                dt,
                rho_inf: 1.0,
                // Tight: at 1e-12 the Newton stopping error (2.9e-7, the same at dt/2) hides the
                // scheme's; at 1e-9 the drift is 2e-4.
                tolerance: 1e-15,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
    c.initialize().unwrap();
    let (q, qd, _) = c.coordinates();
    let (p0, h0, t0) = invariants(input, q, qd);
    let (mut dp, mut dh, mut de, mut pitch) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..(t_end / dt).round() as usize {
        c.step().unwrap();
        let (q, qd, _) = c.coordinates();
        pitch = pitch.max(q[4].abs());
        let (p, h, t) = invariants(input, q, qd);
        dp = dp.max((p - p0).norm() / p0.norm());
        dh = dh.max((h - h0).norm() / h0.norm());
        de = de.max((t - t0).abs() / t0);
    }
    (dp, dh, de, pitch)
}

#[test]
fn free_spinning_turbine_in_vacuum_conserves_momentum_and_energy() {
    let input = structure();
    let (dp, dh, de, pitch) = drift(&input, 0.0125, 60.0);
    let (dp2, dh2, de2, _) = drift(&input, 0.00625, 60.0);
    println!(
        "60 s free flight, rotor at 12.1 rpm, platform pitch up to {:.1} deg: drift of momentum {dp:.2e}, angular momentum {dh:.2e}, kinetic energy {de:.2e} (dt 0.0125 s); {dp2:.2e}, {dh2:.2e}, {de2:.2e} (dt 0.00625 s)",
        pitch.to_degrees()
    );
    assert!(
        pitch > 0.5,
        "the platform should tumble through large angles"
    );
    // Measured 2.75e-7, 6.0e-7, 2.8e-7 at 0.0125 s and about 4x less at half the step: the
    // scheme's error, second order.
    assert!(dp < 1e-6 && dh < 2e-6 && de < 1e-6, "{dp} {dh} {de}");
    for (a, b) in [(dp, dp2), (dh, dh2), (de, de2)] {
        let order = (a / b).log2();
        assert!(order > 1.7 && order < 2.3, "order {order}");
    }
}
