//! Finite, bounded loads in every operating state: a grid over wind speed (including zero and
//! reversed flow), rotor speed (reversed, parked, idling, rated, overspeed / propeller state)
//! and pitch (negative to feathered), evaluated in equilibrium and integrated in time.
mod common;

use fwt_aero::driver::{self, BaseMotion, DriverCase, RotorGeometry};
use fwt_aero::rotor::{AeroOptions, RotorModel, STATES_PER_NODE};
use fwt_aero::subsystem::AeroSubsystem;
use fwt_aero::wind::WindField;
use fwt_core::{PortValues, Subsystem, port_offsets};

fn case(rpm: f64, pitch_deg: f64, t_max: f64) -> DriverCase {
    DriverCase {
        geometry: RotorGeometry {
            hub_height: 90.0,
            overhang: -5.0191,
            shaft_tilt: -5f64.to_radians(),
            precone: -2.5f64.to_radians(),
        },
        rotor_speed: rpm * std::f64::consts::PI / 30.0,
        pitch: pitch_deg.to_radians(),
        initial_azimuth: 0.3,
        base_motion: Some(BaseMotion {
            dof: 5,
            amplitude: 0.1,
            frequency: 0.1,
        }),
        dt: 0.0125,
        t_max,
    }
}

#[test]
fn every_operating_state_gives_finite_bounded_loads() {
    let rotor = common::case_rotor();
    let mut count = 0;
    for wind in [-12.0, -3.0, 0.0, 0.5, 3.0, 11.4, 25.0, 50.0] {
        for rpm in [-12.1, 0.0, 1.0, 6.9, 12.1, 25.0, 40.0] {
            for pitch in [-20.0, 0.0, 15.0, 45.0, 90.0] {
                let model = RotorModel::new(rotor.clone(), AeroOptions::default()).unwrap();
                let mut sub = AeroSubsystem::new(
                    "aero",
                    model,
                    WindField::PowerLaw {
                        speed: wind,
                        ref_height: 90.0,
                        exponent: 0.14,
                    },
                    vec![10],
                )
                .unwrap();
                let c = case(rpm, pitch, 0.0);
                let offsets = port_offsets(sub.input_ports());
                let (u, _) = c.inputs(&sub, 1.3);
                let pv = PortValues::new(&u, &offsets);
                sub.prime(1.3, &pv).unwrap();
                let mut x = vec![0.0; sub.states().len()];
                sub.initial_conditions(&mut [], &mut [], &mut x);
                // equilibrium states, then zero induction with attached flow (a cold start)
                let mut cold = vec![0.0; x.len()];
                for i in 0..cold.len() / STATES_PER_NODE {
                    cold[i * STATES_PER_NODE + 4] = 1.0;
                }
                for states in [&x, &cold] {
                    let r = sub.evaluate(1.3, states, &pv).unwrap().clone();
                    let ctx = format!("wind {wind} rpm {rpm} pitch {pitch}");
                    assert!(
                        r.thrust.is_finite() && r.torque.is_finite() && r.power.is_finite(),
                        "{ctx}"
                    );
                    assert!(
                        r.xdot.iter().all(|v| v.is_finite()),
                        "{ctx}: state derivative"
                    );
                    for s in &r.sections {
                        let inflow = s.vx.hypot(s.vy);
                        assert!(
                            s.vrel <= 3.0 * inflow + 1e-9,
                            "{ctx}: relative speed {} for inflow {}",
                            s.vrel,
                            inflow
                        );
                        // the attached-flow lift of the stall model is bounded by the 45 deg cut-out:
                        // |Cl| <= Cl_alpha (< 9 / rad here) x 45 deg < 7.5 even with a lagging separation state
                        assert!(
                            s.fn_.is_finite() && s.ft.is_finite() && s.cl.abs() < 7.5,
                            "{ctx}: {s:?}"
                        );
                    }
                    if wind == 0.0 && rpm == 0.0 {
                        // still air, parked: the only flow is from the platform pitching the rotor
                        // downwind (about 4-7 m/s at t = 1.3 s), so the force is pure drag, upwind,
                        // and below Cd = 2 on the blade planform (3 x 214 m^2) at the top speed
                        let top = 0.1
                            * 2.0
                            * std::f64::consts::PI
                            * 0.1
                            * (2.0 * std::f64::consts::PI * 0.1 * 1.3).cos()
                            * 153.0;
                        assert!(
                            r.thrust < 0.0
                                && r.thrust.abs() < 0.5 * 1.225 * 2.0 * 3.0 * 214.0 * top * top,
                            "{ctx}: thrust {}",
                            r.thrust
                        );
                    }
                }
                count += 1;
            }
        }
    }
    assert_eq!(count, 8 * 7 * 5);
}

#[test]
fn time_integration_stays_finite_in_extreme_states() {
    let rotor = common::case_rotor();
    // parked in a storm, idling in reversed flow, propeller state, feathered overspeed
    for (wind, rpm, pitch) in [
        (50.0, 0.0, 90.0),
        (-10.0, 1.0, 0.0),
        (3.0, 25.0, -5.0),
        (25.0, 40.0, 90.0),
        (0.0, 12.1, 0.0),
    ] {
        let model = RotorModel::new(rotor.clone(), AeroOptions::default()).unwrap();
        let mut sub =
            AeroSubsystem::new("aero", model, WindField::Uniform { speed: wind }, vec![10])
                .unwrap();
        let ts = driver::run(&mut sub, &case(rpm, pitch, 3.0)).unwrap();
        for name in ["RtAeroFxh", "RtAeroMxh", "B1N1Alpha", "AB1N010UA_x4"] {
            let v = ts.column(name).unwrap();
            assert!(
                v.iter().all(|x| x.is_finite()),
                "wind {wind} rpm {rpm} pitch {pitch}: {name} not finite"
            );
        }
        let f = ts.column("AB1N010UA_x4").unwrap();
        assert!(
            f.iter().all(|&x| (-1e-9..=1.0 + 1e-9).contains(&x)),
            "separation state left [0, 1]"
        );
    }
}
