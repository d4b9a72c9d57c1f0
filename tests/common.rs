//! Helpers of the cross-crate integration tests: run a shipped case through `fwt-sim`'s runner
//! (the one coordinator) into memory, read OpenFAST references.

use std::path::{Path, PathBuf};

use fwt_core::rigid::{angular_velocity_map, rotation_xyz};
use fwt_sim::case::Case;
use fwt_sim::runner::{MemorySink, RunSummary, run_with_sink};
use fwt_struct::{MassProperties, TurbineMassInput};
use nalgebra::Vector3;

/// A shipped case file, by its path relative to `cases/`.
pub fn case_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cases")
        .join(relative)
}

/// Runs a shipped case with `--set` overrides; returns the channels in memory and the summary.
pub fn run_case(relative: &str, overrides: &[&str]) -> (MemorySink, RunSummary) {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let case = Case::load(&case_path(relative), &overrides)
        .unwrap_or_else(|e| panic!("case {relative}: {e}"));
    let mut sink = MemorySink::default();
    let summary = run_with_sink(&case, &mut sink, false)
        .unwrap_or_else(|e| panic!("run of {relative} failed: {e:#}"));
    (sink, summary)
}

/// Channel `name` of a run (panics naming the channel when absent).
pub fn channel(sink: &MemorySink, name: &str) -> Vec<f64> {
    sink.channel(name)
        .unwrap_or_else(|| panic!("channel {name} missing"))
}

/// Mean of `values` over the samples with `times` in `[t0, t1]`.
pub fn mean_between(times: &[f64], values: &[f64], t0: f64, t1: f64) -> f64 {
    let (s, n) = times
        .iter()
        .zip(values)
        .filter(|(t, _)| **t >= t0 - 1e-9 && **t <= t1 + 1e-9)
        .fold((0.0, 0usize), |(s, n), (_, v)| (s + v, n + 1));
    s / n.max(1) as f64
}

/// True when the shared reference data is there; otherwise prints why the caller skips.
pub fn have_reference(relative: &str) -> Option<PathBuf> {
    fwt_core::testdata::reference_file(relative)
}

/// The NREL 5-MW on the ITI barge: mass and geometry figures of the shipped structure file.
pub fn turbine_structure() -> TurbineMassInput {
    let path = case_path("nrel5mw_itibarge/structure.toml");
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// (linear momentum, angular momentum about the origin, kinetic energy) of the rigid turbine's
/// components summed one by one (platform, tower, nacelle, hub, every blade at its actual
/// azimuth, the generator turning at `gearbox_ratio` times the rotor), for the coordinates
/// `[6 platform DoFs, azimuth]` and their rates: an independent reference for the chain's
/// conservation laws.
pub fn rigid_turbine_invariants(
    input: &TurbineMassInput,
    q: &[f64],
    qd: &[f64],
    gearbox_ratio: f64,
    generator_inertia: f64,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let ang = Vector3::new(q[3], q[4], q[5]);
    let r = rotation_xyz(&ang);
    let omega = angular_velocity_map(&ang) * Vector3::new(qd[3], qd[4], qd[5]);
    let origin = Vector3::new(q[0], q[1], q[2]);
    let v0 = Vector3::new(qd[0], qd[1], qd[2]);
    let (psi, psi_d) = (q[6], qd[6]);
    let mut a = input.clone();
    a.rotor.azimuth_deg = psi.to_degrees();
    let m = a.assemble().unwrap();
    let rt = &input.rotor;
    let tilt = rt.shaft_tilt_deg.to_radians();
    let shaft_body = Vector3::new(tilt.cos(), 0.0, tilt.sin());
    let apex_body =
        Vector3::new(0.0, 0.0, input.tower.top_height + rt.twr2shft) + shaft_body * rt.overhang;
    let e = r * shaft_body;
    let omega_r = omega + e * psi_d;
    let body_velocity = |c: &MassProperties| v0 + omega.cross(&(r * c.center_of_mass));
    let rotor_velocity = |c: &MassProperties| {
        v0 + omega.cross(&(r * apex_body)) + omega_r.cross(&(r * (c.center_of_mass - apex_body)))
    };
    let mut p = Vector3::zeros();
    let mut h = Vector3::zeros();
    let mut t = 0.0;
    let mut part = |c: &MassProperties, v: Vector3<f64>, w: Vector3<f64>| {
        let pos = origin + r * c.center_of_mass;
        let i = r * c.inertia_about_cm * r.transpose();
        p += c.mass * v;
        h += pos.cross(&(c.mass * v)) + i * w;
        t += 0.5 * c.mass * v.norm_squared() + 0.5 * w.dot(&(i * w));
    };
    for c in [m.platform, m.tower, m.nacelle] {
        part(&c, body_velocity(&c), omega);
    }
    part(&m.hub, rotor_velocity(&m.hub), omega_r);
    for b in &m.blades {
        part(b, rotor_velocity(b), omega_r);
    }
    // The generator: axial inertia J_g about the shaft, turning at omega + N psi' e.
    let w_g = omega + e * (gearbox_ratio * psi_d);
    let i_g = e * e.transpose() * generator_inertia;
    h += i_g * w_g;
    t += 0.5 * w_g.dot(&(i_g * w_g));
    (p, h, t)
}

/// A tapered 40 m blade with offsets, pre-twist and shear flexibility, undamped.
pub fn tapered_test_blade() -> (fwt_struct::FlexibleChain, f64) {
    let section = |s: f64, twist: f64| fwt_struct::beam::BeamSection {
        mass_per_length: 500.0 * s,
        inertia_x: 40.0 * s,
        inertia_y: 8.0 * s,
        inertia_polar: 50.0 * s,
        axial_stiffness: 8.0e9 * s,
        bending_stiffness_x: 1.5e10 * s * s,
        bending_stiffness_y: 5.0e9 * s * s,
        torsional_stiffness: 6.0e8 * s * s,
        tension_centre: [0.02, 0.05 * s],
        shear_centre: [-0.03, 0.02],
        mass_centre: [0.05, 0.15 * s],
        shear_stiffness: [1.0e9 * s, 1.5e9 * s],
        principal_bending_angle: 0.03,
        principal_inertia_angle: -0.02,
        twist,
        ..Default::default()
    };
    let stations = [
        fwt_struct::beam::BeamStation {
            z: 0.0,
            section: section(1.0, -0.23),
        },
        fwt_struct::beam::BeamStation {
            z: 20.0,
            section: section(0.6, -0.08),
        },
        fwt_struct::beam::BeamStation {
            z: 40.0,
            section: section(0.25, 0.0),
        },
    ];
    let member = fwt_struct::beam::BeamMember::from_stations(&stations, 8).unwrap();
    let reduced = fwt_struct::beam::ReducedMember::split_evenly(
        &member,
        8,
        fwt_struct::beam::ModeSelection::Count(1),
    )
    .unwrap();
    (
        fwt_struct::FlexibleChain::new(&member, &reduced).unwrap(),
        40.0,
    )
}

/// The free NREL 5-MW-like turbine in vacuum of the flexible-blade tests: platform free and
/// tumbling (initial pose and rates off equilibrium), rotor free at 1.267 rad/s, no gravity,
/// aerodynamics or water; three undamped `FlexibleBlade`s of [`tapered_test_blade`], each
/// released from the shape it takes under 40 m/s^2 at its own azimuth, connected to the
/// turbine's hub. The callers choose the generator torque and the drivetrain torsion.
pub struct FreeFlexibleTurbine {
    /// The turbine and the blades, wired; build it with the caller's integrator settings.
    pub builder: fwt_sim::AssemblyBuilder,
    /// A copy of the turbine, for its outputs at a state (the hub motion).
    pub probe: fwt_struct::RigidTurbine,
    pub input: TurbineMassInput,
    pub chain: fwt_struct::FlexibleChain,
    pub mountings: Vec<fwt_struct::BladeMounting>,
}

/// The hub motion of `turbine` at its coordinates `q`, `qd` (accelerations zero).
pub fn hub_motion(
    turbine: &fwt_struct::RigidTurbine,
    q: &[f64],
    qd: &[f64],
) -> fwt_core::rigid::RigidMotion {
    use fwt_struct::rigid_turbine::output;
    let y = turbine.outputs_at(0.0, q, qd, &vec![0.0; q.len()], [0.0; 3]);
    let off = fwt_core::port_offsets(fwt_core::Subsystem::output_ports(turbine));
    let start = off[output::HUB_MOTION];
    fwt_core::rigid::RigidMotion::read(&y[start..start + fwt_core::rigid::MOTION_LEN])
}

/// Builds [`FreeFlexibleTurbine`] with a constant `generator_torque` (N m) and the drivetrain
/// torsion, if any.
pub fn free_flexible_turbine_in_vacuum(
    generator_torque: f64,
    drivetrain_torsion: Option<fwt_struct::rigid_turbine::DrivetrainTorsion>,
) -> FreeFlexibleTurbine {
    use fwt_struct::rigid_turbine::{
        BaseMotion, GeneratorTorqueSource, PitchSource, RigidTurbineSettings, RotorSpeed,
    };
    use fwt_struct::{BladeMounting, FlexibleBlade, RigidTurbine};
    let mut input = turbine_structure();
    input.rotor.blade.density_scale = 0.0; // the chains carry the blades
    let (chain, length) = tapered_test_blade();
    let settings = RigidTurbineSettings {
        held_platform_dofs: [false; 6],
        gravity: 0.0,
        gearbox_ratio: 97.0,
        generator_inertia: 534.116,
        generator_efficiency: 1.0,
        base: BaseMotion::Free,
        rotor_speed: RotorSpeed::Free { initial: 1.267 },
        initial_azimuth: 0.4,
        pitch: PitchSource::Fixed([0.0; 3]),
        generator_torque: GeneratorTorqueSource::Constant(generator_torque),
        aero_loads: false,
        platform_loads: vec![],
        rotor_loads: (1..=3).map(|k| (format!("blade{k}_loads"), 1)).collect(),
        tower: None,
        initial_pose: [1.0, -2.0, 0.5, 0.05, -0.08, 0.1],
        initial_rates: [0.1, -0.05, 0.05, 0.02, 0.03, -0.02],
        section_radii: vec![],
        imu_offset: [0.0; 3],
        drivetrain_torsion,
        yaw_bearing: None,
    };
    let probe = RigidTurbine::new("turbine", &input, settings.clone()).unwrap();
    let mut builder = fwt_sim::AssemblyBuilder::new();
    builder.add(Box::new(
        RigidTurbine::new("turbine", &input, settings).unwrap(),
    ));
    let mountings: Vec<BladeMounting> = (0..3)
        .map(|k| BladeMounting {
            index: k,
            blades: 3,
            hub_radius: 1.5,
            precone: -0.0436,
            pitch: 0.05,
            gravity: 0.0,
        })
        .collect();
    let mut turbine = FreeFlexibleTurbine {
        builder,
        probe,
        input,
        chain,
        mountings,
    };
    let (q0, qd0) = turbine.probe.initial_state();
    let hub = hub_motion(&turbine.probe, &q0, &qd0);
    for (k, m) in turbine.mountings.iter().enumerate() {
        let bent = FlexibleBlade::new(
            "probe",
            turbine.chain.clone(),
            BladeMounting {
                gravity: 40.0,
                ..m.clone()
            },
            length,
        )
        .unwrap();
        let shape = bent.static_deflection(&hub).unwrap();
        let name = format!("blade{}", k + 1);
        let blade = FlexibleBlade::new(&name, turbine.chain.clone(), m.clone(), length)
            .unwrap()
            .with_initial_deflection(shape)
            .unwrap();
        turbine.builder.add(Box::new(blade));
        turbine
            .builder
            .connect("turbine.hub_motion", &format!("{name}.hub_motion"));
        turbine.builder.connect(
            &format!("{name}.root_loads"),
            &format!("turbine.{name}_loads"),
        );
    }
    turbine
}
