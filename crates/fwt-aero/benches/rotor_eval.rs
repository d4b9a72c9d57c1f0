//! One rotor load evaluation (all sections, dynamic inflow and dynamic stall on), NREL 5-MW
//! rotor from the repository's case files at the rated pitching-platform operating point.

use fwt_aero::blade::{BladeDef, RotorDef};
use fwt_aero::driver::{BaseMotion, DriverCase, RotorGeometry};
use fwt_aero::rotor::{AeroOptions, RotorKinematics, RotorModel};
use fwt_aero::subsystem::AeroSubsystem;
use fwt_aero::wind::WindField;
use fwt_core::{PortValues, port_offsets};
use nalgebra::Vector3;

fn main() {
    divan::main();
}

fn rotor(stations: usize) -> RotorDef {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw/nrel5mw_rotor.toml");
    let mut r = RotorDef::read_toml(&p).unwrap();
    if stations == 17 {
        // 17 sections per blade: drop the root cylinder station and the duplicated tip station
        let st = r.blade.stations.clone();
        r.blade = BladeDef {
            stations: st[1..18].to_vec(),
        };
    }
    r
}

fn setup(
    stations: usize,
    hold: bool,
) -> (AeroSubsystem, RotorKinematics, Vec<Vector3<f64>>, Vec<f64>) {
    let opt = AeroOptions {
        hold_quasi_steady: hold,
        ..Default::default()
    };
    let model = RotorModel::new(rotor(stations), opt).unwrap();
    let mut sub =
        AeroSubsystem::new("aero", model, WindField::Uniform { speed: 11.4 }, vec![]).unwrap();
    let case = DriverCase {
        geometry: RotorGeometry {
            hub_height: 90.0,
            overhang: -5.0191,
            shaft_tilt: 0.0,
            precone: 0.0,
        },
        rotor_speed: 12.1 * std::f64::consts::PI / 30.0,
        pitch: 0.0,
        initial_azimuth: 0.0,
        base_motion: Some(BaseMotion {
            dof: 5,
            amplitude: 0.0698,
            frequency: 0.1,
        }),
        dt: 0.0125,
        t_max: 1.0,
    };
    let offsets = port_offsets(fwt_core::Subsystem::input_ports(&sub));
    let (u0, _) = case.inputs(&sub, 0.0);
    sub.prime(0.0, &PortValues::new(&u0, &offsets)).unwrap();
    // evaluate one step later: inputs differ from the committed ones, as inside a time step
    let (u1, _) = case.inputs(&sub, 0.0125);
    let kin = sub.kinematics(&PortValues::new(&u1, &offsets));
    let wind: Vec<_> = kin
        .sections
        .iter()
        .map(|s| sub.wind.velocity(0.0125, &s.position))
        .collect();
    let x = sub.model.equilibrium_states(&kin, &wind).unwrap();
    (sub, kin, wind, x)
}

/// Loads with the quasi-steady induction held over the step (the default): 3 x 17 sections.
#[divan::bench]
fn evaluate_3x17_held_induction(b: divan::Bencher) {
    let (sub, kin, wind, x) = setup(17, true);
    b.bench_local(|| {
        sub.model
            .evaluate(divan::black_box(&kin), &wind, &x)
            .unwrap()
            .torque
    });
}

/// Loads with the quasi-steady BEM solved at every evaluation: 3 x 17 sections.
#[divan::bench]
fn evaluate_3x17_solve_each_time(b: divan::Bencher) {
    let (sub, kin, wind, x) = setup(17, false);
    b.bench_local(|| {
        sub.model
            .evaluate(divan::black_box(&kin), &wind, &x)
            .unwrap()
            .torque
    });
}

/// The once-per-step quasi-steady update (BEM solve from the previous angles): 3 x 17 sections.
#[divan::bench]
fn quasi_steady_update_3x17(b: divan::Bencher) {
    let (sub, kin, wind, _) = setup(17, true);
    b.bench_local(|| {
        let mut m = sub.model.clone();
        m.update_quasi_steady(divan::black_box(&kin), &wind)
            .unwrap();
        m
    });
}

/// Held-induction loads for the full 19-station AeroDyn blade (3 x 19 sections).
#[divan::bench]
fn evaluate_3x19_held_induction(b: divan::Bencher) {
    let (sub, kin, wind, x) = setup(19, true);
    b.bench_local(|| {
        sub.model
            .evaluate(divan::black_box(&kin), &wind, &x)
            .unwrap()
            .torque
    });
}
