//! The energy audit of issue 15 (`fwt_sim::energy`, docs/turbine.md "Energy audit"): the
//! structure's stored energy, from its own kinetic, gravitational and strain-energy expressions,
//! against the time integral of the power at its ports (aerodynamic, hydrodynamic, mooring and
//! generator loads, internal damping), through the one coordinator on shipped cases.

use fwt_integration_tests::{case_path, have_reference};
use fwt_sim::case::Case;
use fwt_sim::energy::{EnergyAudit, PowerGroup};
use fwt_sim::runner::{MemorySink, Restart, build, drive_audited};

/// Runs a shipped case with overrides and its energy audit, every Newton step confirmed
/// (`integrator.verify_every = 1`): then every subsystem commits the accepted state, and the audit
/// checks the subsystems' energy and power expressions and the scheme alone. The default
/// accepts unconfirmed steps, whose commits lag the accepted state by less than the tolerance:
/// `unconfirmed_steps_cost_little_energy` measures what that adds.
fn audit(relative: &str, overrides: &[&str]) -> EnergyAudit {
    audit_with(
        relative,
        &[&["integrator.verify_every=1"], overrides].concat(),
    )
}

/// As [`audit`] with the case's own integrator settings.
fn audit_with(relative: &str, overrides: &[&str]) -> EnergyAudit {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let case = Case::load(&case_path(relative), &overrides)
        .unwrap_or_else(|e| panic!("case {relative}: {e}"));
    let mut co = build(&case).unwrap_or_else(|e| panic!("case {relative}: {e:#}"));
    let steps = (case.duration / case.dt).round() as u64;
    let mut audit = EnergyAudit::new();
    drive_audited(
        &mut co,
        &mut MemorySink::default(),
        steps,
        case.output_every,
        false,
        &case.stem,
        &Restart::default(),
        Some(&mut audit),
    )
    .unwrap_or_else(|e| panic!("run of {relative} failed: {e:#}"));
    println!("{relative} {overrides:?}\n{}", audit.summary());
    audit
}

/// The cases read the deck's controller, MAP++ file and wave record from `../shared`.
fn have_shared() -> bool {
    have_reference("openfast/deck/DISCON.IN").is_some()
        && have_reference("openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat").is_some()
}

#[test]
fn platform_free_decay_closes_at_second_order_in_the_step() {
    if !have_shared() {
        return;
    }
    // Hydrostatics, radiation, excitation-free hydrodynamics and moorings on the rigid platform:
    // the only inputs are known loads, so what is left is the time discretisation.
    let case = "nrel5mw_itibarge/free_decay_pitch4.toml";
    let coarse = audit(case, &[]);
    let fine = audit(case, &["simulation.dt=0.00625"]);
    let (c, f) = (coarse.closure(), fine.closure());
    println!(
        "free decay closure: dt 0.0125 s {c:.3e}, dt 0.00625 s {f:.3e}, ratio {:.2}",
        c / f
    );
    // measured 3.03e-6 and 7.57e-7 (ratio 4.00: second order) of the largest term
    assert!(c.abs() < 1e-5, "closure {c:e}");
    assert!(
        c / f > 3.0,
        "the residual must shrink as h^2: {c:e} -> {f:e}"
    );
    // the mooring takes energy out of the decay, the hydrodynamic loads put the initial
    // hydrostatic offset's energy in
    assert!(coarse.integral(PowerGroup::Mooring) < 0.0);
}

#[test]
fn rigid_floating_turbine_energy_closes_over_60_s() {
    if !have_shared() {
        return;
    }
    let a = audit(
        "nrel5mw_itibarge/controller_14mps_floff.toml",
        &["simulation.duration=60"],
    );
    let aero = a.integral(PowerGroup::Aero);
    let generator = a.integral(PowerGroup::Generator);
    println!("rigid FlOff 60 s: closure {:.3e}", a.closure());
    // The rotor's energy mostly goes to the generator (start-up from 6 rpm stores some).
    assert!(
        aero > 1e8 && generator < -0.5 * aero,
        "aero {aero:e}, gen {generator:e}"
    );
    // measured 7.2e-8 (60 s; 6.6e-9 over 300 s, the residual wanders by +-60 J in between);
    // the target is 1e-2
    assert!(a.closure().abs() < 3e-7, "closure {:e}", a.closure());
}

#[test]
fn fixed_base_start_up_energy_closes() {
    if !have_shared() {
        return;
    }
    // fixed base: the support does no work; native ROSCO
    let a = audit(
        "nrel5mw/startup_14mps_fixed.toml",
        &["simulation.duration=60"],
    );
    println!("fixed-base start-up 60 s: closure {:.3e}", a.closure());
    // measured 3.6e-8
    assert!(a.closure().abs() < 1.5e-7, "closure {:e}", a.closure());
}

#[test]
fn flexible_floating_turbine_closes_once_the_ideal_pitch_work_is_counted() {
    if !have_shared() {
        return;
    }
    let a = audit(
        "nrel5mw_itibarge/full_14mps_steady.toml",
        &["simulation.duration=5"],
    );
    let aero = a.integral(PowerGroup::Aero);
    let pitch = a.integral(PowerGroup::Prescribed);
    let interface = a.integral(PowerGroup::Interface);
    println!(
        "flexible 5 s: closure {:.3e}, pitch work {:.3e} of aero, interface {:.3e} of aero",
        a.closure(),
        pitch / aero,
        interface / aero
    );
    // The blades' root loads on the hub: what the turbine receives the rotor gives.
    assert!((interface / aero).abs() < 1e-12, "interface {interface:e}");
    // measured 1.3e-4 (5 s; 9.1e-5 over 10 s); the target is 1e-2
    assert!(a.closure().abs() < 5e-4, "closure {:e}", a.closure());
    // Without the ideal pitch's work the balance would miss by far more (measured 4.9e-3 of the
    // aero energy at 5 s, -2.3e-2 at 10 s: the finding of docs/turbine.md).
    assert!(pitch.abs() > 10.0 * (a.closure() * aero).abs());
    // The residual is the time discretisation's: half the step, 6.4x smaller (measured 2.0e-5).
    let fine = audit(
        "nrel5mw_itibarge/full_14mps_steady.toml",
        &["simulation.duration=5", "simulation.dt=0.00625"],
    );
    let ratio = a.closure() / fine.closure();
    println!(
        "flexible 5 s at dt/2: closure {:.3e}, ratio {ratio:.2}",
        fine.closure()
    );
    assert!(ratio > 4.0, "ratio {ratio}");
}

/// The default integrator accepts steps on their predicted Newton error without the confirming
/// evaluation (`integrator.verify_every = 4`, docs/architecture.md); the subsystems then commit
/// the inputs of the step's last evaluation, which lag the accepted state by less than the
/// tolerance. The audit sees that lag as unmatched work, most at the blades' roots, where the
/// rotor's and the turbine's views of the same interface differ.
#[test]
fn unconfirmed_steps_cost_little_energy() {
    if !have_shared() {
        return;
    }
    let rigid = audit_with(
        "nrel5mw_itibarge/controller_14mps_floff.toml",
        &["simulation.duration=60"],
    );
    let flexible = audit_with(
        "nrel5mw_itibarge/full_14mps_steady.toml",
        &["simulation.duration=5"],
    );
    let aero = flexible.integral(PowerGroup::Aero);
    let interface = flexible.integral(PowerGroup::Interface);
    println!(
        "unconfirmed steps: rigid FlOff 60 s closure {:.3e}; flexible 5 s closure {:.3e}, \
         interface {:.3e} of aero",
        rigid.closure(),
        flexible.closure(),
        interface / aero
    );
    // Measured 18 Dec 2026: rigid 6.0e-7 (confirmed: 7.2e-8), flexible start-up 1.45e-3
    // (confirmed: 1.3e-4) with an interface mismatch of 1.6e-3 (confirmed: 0); with the yaw
    // bearing's DoF (a different iteration history) -2.9e-4 and 3.7e-4. The target for
    // the closure is 1e-2.
    assert!(rigid.closure().abs() < 2e-6, "{:e}", rigid.closure());
    assert!(flexible.closure().abs() < 3e-3, "{:e}", flexible.closure());
    assert!((interface / aero).abs() < 3e-3, "{:e}", interface / aero);
}

#[test]
fn a_prescribed_base_or_held_rotor_is_refused_with_the_reason() {
    // the support of a prescribed base and the motor of a held rotor do work the model does
    // not compute: the audit says so instead of reporting a wrong balance
    if !have_shared() {
        return;
    }
    let case = Case::load(
        &case_path("nrel5mw/pitching_platform_run.toml"),
        &["simulation.duration=0.1".to_string()],
    )
    .unwrap();
    let mut co = build(&case).unwrap();
    let mut audit = EnergyAudit::new();
    let err = drive_audited(
        &mut co,
        &mut MemorySink::default(),
        4,
        1,
        false,
        "x",
        &Restart::default(),
        Some(&mut audit),
    )
    .unwrap_err();
    let text = format!("{err:#}");
    assert!(
        text.contains("energy audit") && (text.contains("prescribed") || text.contains("held")),
        "{text}"
    );
}

/// The free turbine in vacuum without gravity (as `tests/flexible_blade.rs`: platform tumbling,
/// three flexible blades, `FlexibleBlade` each, undamped, released bent), with drivetrain
/// torsion and its damper and a constant generator torque: no aerodynamics or water, so the
/// only power terms are the generator, the damper and the interfaces between the blades and the
/// hub, which must cancel. 5 s at step `dt`.
fn free_flexible_turbine_audit(dt: f64) -> EnergyAudit {
    use fwt_sim::IntegratorSettings;
    use fwt_struct::rigid_turbine::DrivetrainTorsion;
    let b = fwt_integration_tests::free_flexible_turbine_in_vacuum(
        2.0e4,
        Some(DrivetrainTorsion {
            stiffness: 8.676e8,
            damping: 6.215e6,
        }),
    )
    .builder;
    let mut co = b
        .build(
            IntegratorSettings {
                dt,
                // the Newton tolerance sets a floor of its own below the scheme's error
                // (docs/turbine.md, "The rigid chain in free flight")
                tolerance: 1e-10,
                // every step confirmed, as in `audit`
                verify_every: 1,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
    co.initialize().unwrap();
    let mut audit = EnergyAudit::new();
    audit.record(co.time(), &co.energy().unwrap()).unwrap();
    for _ in 0..(5.0 / dt).round() as usize {
        co.step().unwrap();
        audit.record(co.time(), &co.energy().unwrap()).unwrap();
    }
    println!("free flexible turbine, dt {dt}\n{}", audit.summary());
    audit
}

#[test]
fn the_free_flexible_turbine_with_generator_and_damper_closes() {
    let coarse = free_flexible_turbine_audit(0.005);
    let fine = free_flexible_turbine_audit(0.0025);
    let gen_energy = coarse.integral(PowerGroup::Generator);
    let interface = coarse.integral(PowerGroup::Interface);
    // the closure is relative to the largest term here, the generator's 10 MJ
    let (c, f) = (coarse.closure(), fine.closure());
    println!("closure {c:.3e} / {f:.3e} (dt 0.005 / 0.0025 s), interface {interface:.3e} J");
    assert!(gen_energy < -1e7 && coarse.integral(PowerGroup::Damping) < 0.0);
    assert!(interface.abs() < 1e-9 * gen_energy.abs(), "{interface:e}");
    // measured 2.9e-6 and 4.9e-7 (29 J and 4.9 J; 7.1e-6 at dt 0.01 s, of the other sign at
    // 0.02 s: several error terms of both signs at coarse steps)
    assert!(c.abs() < 1e-5, "closure {c:e}");
    assert!(c / f > 3.0, "ratio {}", c / f);
}
