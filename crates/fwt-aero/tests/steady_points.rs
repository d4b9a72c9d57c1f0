//! Steady operation of the NREL 5-MW rotor against AeroDyn (`aero_steady_points`).
mod common;

use fwt_aero::driver::{DriverCase, RotorGeometry};
use fwt_aero::rotor::{AeroOptions, EndNodes, RotorModel};
use fwt_aero::subsystem::AeroSubsystem;
use fwt_aero::wind::WindField;
use fwt_core::port_offsets;

/// Rows of the AeroDyn summary: wind, rpm, pitch, power, thrust, torque.
fn summary() -> Option<Vec<[f64; 6]>> {
    let p = fwt_core::testdata::reference_file(
        "openfast/aero_steady_points/aero_steady_points_summary.tsv",
    )?;
    let text = std::fs::read_to_string(p).unwrap();
    Some(
        text.lines()
            .skip(1)
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                [v[0], v[1], v[2], v[3], v[4], v[5]]
            })
            .collect(),
    )
}

/// Steady power and thrust from equilibrium states (no skew: axisymmetric inflow).
pub fn steady(
    rotor: &fwt_aero::blade::RotorDef,
    wind: f64,
    rpm: f64,
    pitch_deg: f64,
) -> (f64, f64) {
    steady_with(rotor, wind, rpm, pitch_deg, EndNodes::Unloaded)
}

/// [`steady`] with the loads of the `F = 0` end nodes chosen.
pub fn steady_with(
    rotor: &fwt_aero::blade::RotorDef,
    wind: f64,
    rpm: f64,
    pitch_deg: f64,
    end_nodes: EndNodes,
) -> (f64, f64) {
    let opt = AeroOptions {
        end_nodes,
        ..Default::default()
    };
    let model = RotorModel::new(rotor.clone(), opt).unwrap();
    let mut sub =
        AeroSubsystem::new("aero", model, WindField::Uniform { speed: wind }, vec![10]).unwrap();
    let case = DriverCase {
        geometry: RotorGeometry {
            hub_height: 90.0,
            overhang: -5.0191,
            shaft_tilt: 0.0,
            precone: 0.0,
        },
        rotor_speed: rpm * std::f64::consts::PI / 30.0,
        pitch: pitch_deg.to_radians(),
        initial_azimuth: 0.0,
        base_motion: None,
        dt: 0.0125,
        t_max: 0.0,
    };
    let offsets = port_offsets(fwt_core::Subsystem::input_ports(&sub));
    let (u, _) = case.inputs(&sub, 0.0);
    let pv = fwt_core::PortValues::new(&u, &offsets);
    let kin = sub.kinematics(&pv);
    let winds: Vec<_> = kin
        .sections
        .iter()
        .map(|s| sub.wind.velocity(0.0, &s.position))
        .collect();
    let x = sub.model.equilibrium_states(&kin, &winds).unwrap();
    let r = sub.evaluate(0.0, &x, &pv).unwrap();
    (r.power, r.thrust)
}

/// With AeroDyn's convention at the tip node (`F = 0` gives `a = 1`, `a' = 0` and the lift and
/// drag at `alpha = -(twist + pitch)`), every steady point equals AeroDyn's: the 4.9 %
/// power gap of the default convention at 25 m/s is the tip node's load, nothing else (node by
/// node against an AeroDyn run with all nodal outputs: docs/aero.md).
#[test]
fn with_aerodyns_tip_node_every_steady_point_matches_aerodyn() {
    let (Some(rotor), Some(rows)) = (common::deck_rotor(), summary()) else {
        return;
    };
    let mut worst: f64 = 0.0;
    for r in &rows {
        let (p, t) = steady_with(&rotor, r[0], r[1], r[2], EndNodes::AeroDyn);
        let (ep, et) = (p / r[3] - 1.0, t / r[4] - 1.0);
        println!(
            "V {:5.1}: P {:+.4}%  T {:+.4}% (AeroDyn's tip-node convention)",
            r[0],
            100.0 * ep,
            100.0 * et
        );
        worst = worst.max(ep.abs()).max(et.abs());
    }
    println!("worst deviation {:.4}%", 100.0 * worst);
    // measured 0.028 % (thrust at 25 m/s; power within 0.022 % everywhere); target: AeroDyn's
    // numbers, so the guard is a few times the measured value
    assert!(worst < 1e-3, "worst deviation {:.4}%", 100.0 * worst);
}

#[test]
fn steady_power_and_thrust_match_aerodyn() {
    let (Some(rotor), Some(rows)) = (common::deck_rotor(), summary()) else {
        return;
    };
    let mut worst_region2: f64 = 0.0;
    for r in &rows {
        let (p, t) = steady(&rotor, r[0], r[1], r[2]);
        let (ep, et) = (p / r[3] - 1.0, t / r[4] - 1.0);
        println!(
            "V {:5.1} rpm {:5.2} pitch {:5.2}: P {:10.1} kW (AeroDyn {:10.1}, {:+.3}%)  T {:8.1} kN (AeroDyn {:8.1}, {:+.3}%)",
            r[0],
            r[1],
            r[2],
            p / 1e3,
            r[3] / 1e3,
            100.0 * ep,
            t / 1e3,
            r[4] / 1e3,
            100.0 * et
        );
        // Region 2 of the NREL 5-MW schedule (Jonkman et al. 2009, NREL/TP-500-38060): rotor speed
        // between 9.0 rpm (end of region 1.5) and rated, below rated wind: the 8, 9, 10 m/s points.
        // The default tip node carries no load, AeroDyn's does: measured up to +4.87 % power
        // and +3.80 % thrust at 25 m/s, all of it the tip node (the test above); a regression
        // guard just above that.
        assert!(
            ep.abs() < 0.05 && et.abs() < 0.05,
            "V {}: power {:+.2}%, thrust {:+.2}% beyond 5%",
            r[0],
            100.0 * ep,
            100.0 * et
        );
        if r[1] >= 9.0 && r[1] < 11.5 {
            worst_region2 = worst_region2.max(ep.abs()).max(et.abs());
        }
    }
    println!(
        "worst region-2 (8-10 m/s) deviation {:.3}%",
        100.0 * worst_region2
    );
    assert!(
        worst_region2 < 0.01,
        "region-2 power/thrust deviate by {:.2}% from AeroDyn",
        100.0 * worst_region2
    );
}

#[test]
fn case_files_reproduce_the_deck_rotor() {
    // the project-format rotor under cases/nrel5mw must give the same loads as the AeroDyn files
    let Some(deck) = common::deck_rotor() else {
        return;
    };
    let case = common::case_rotor();
    for (v, rpm, pitch) in [(5.0, 7.51, 0.0), (11.4, 12.1, 0.0), (18.0, 12.1, 14.92)] {
        let (p1, t1) = steady(&deck, v, rpm, pitch);
        let (p2, t2) = steady(&case, v, rpm, pitch);
        assert!(
            (p1 - p2).abs() <= 1e-9 * p1.abs() && (t1 - t2).abs() <= 1e-9 * t1.abs(),
            "{p1} {p2} {t1} {t2}"
        );
    }
}
