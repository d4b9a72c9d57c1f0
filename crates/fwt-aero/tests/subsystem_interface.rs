//! The rotor as a `fwt_core::Subsystem`: equilibrium, load bookkeeping, independence of
//! accelerations, the Oye dynamic-inflow response against its closed form, step convergence.
mod common;

use fwt_aero::driver::{self, DriverCase, RotorGeometry};
use fwt_aero::rotor::{AeroOptions, OYE_COUPLING, RotorModel, STATES_PER_NODE};
use fwt_aero::subsystem::AeroSubsystem;
use fwt_aero::wind::WindField;
use fwt_core::rigid::{LOADS_LEN, Loads, MOTION_LEN, RigidMotion};
use fwt_core::{DynamicsOut, PortValues, PortValuesMut, StateView, Subsystem, port_offsets};

fn steady_case(tilt_deg: f64) -> DriverCase {
    DriverCase {
        geometry: RotorGeometry {
            hub_height: 90.0,
            overhang: -5.0191,
            shaft_tilt: tilt_deg.to_radians(),
            precone: 0.0,
        },
        rotor_speed: 12.1 * std::f64::consts::PI / 30.0,
        pitch: 0.02,
        initial_azimuth: 0.4,
        base_motion: None,
        dt: 0.0125,
        t_max: 20.0,
    }
}

fn subsystem(opt: AeroOptions) -> AeroSubsystem {
    let model = RotorModel::new(common::case_rotor(), opt).unwrap();
    AeroSubsystem::new("aero", model, WindField::Uniform { speed: 11.4 }, vec![10]).unwrap()
}

fn outputs(sub: &mut AeroSubsystem, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
    let in_off = port_offsets(sub.input_ports());
    let out_off = port_offsets(sub.output_ports());
    let mut y = vec![0.0; *out_off.last().unwrap()];
    let s = StateView {
        t,
        q: &[],
        qd: &[],
        qdd: &[],
        x,
    };
    sub.outputs(
        &s,
        PortValues::new(u, &in_off),
        PortValuesMut::new(&mut y, &out_off),
    )
    .unwrap();
    y
}

#[test]
fn primed_states_are_in_equilibrium() {
    let mut sub = subsystem(AeroOptions::default());
    let case = steady_case(0.0);
    let off = port_offsets(sub.input_ports());
    let (u, _) = case.inputs(&sub, 0.0);
    sub.prime(0.0, &PortValues::new(&u, &off)).unwrap();
    let mut x = vec![0.0; sub.states().len()];
    sub.initial_conditions(&mut [], &mut [], &mut x);
    let mut xdot = vec![1.0; x.len()];
    let s = StateView {
        t: 0.0,
        q: &[],
        qd: &[],
        qdd: &[],
        x: &x,
    };
    sub.dynamics(
        &s,
        PortValues::new(&u, &off),
        DynamicsOut {
            residual: &mut [],
            xdot: &mut xdot,
        },
    )
    .unwrap();
    let worst = xdot.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        worst < 1e-9,
        "largest state derivative in equilibrium: {worst}"
    );
}

#[test]
fn section_loads_sum_to_hub_loads_and_rotor_integrals() {
    let mut sub = subsystem(AeroOptions::default());
    let case = steady_case(-5.0);
    let off = port_offsets(sub.input_ports());
    let (u, _) = case.inputs(&sub, 3.0);
    sub.prime(3.0, &PortValues::new(&u, &off)).unwrap();
    let mut x = vec![0.0; sub.states().len()];
    sub.initial_conditions(&mut [], &mut [], &mut x);
    let y = outputs(&mut sub, 3.0, &x, &u);
    let n = sub.model.n_nodes();
    let hub = RigidMotion::read(&u[..MOTION_LEN]);
    let (mut f, mut m) = (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros());
    for i in 0..n {
        let l = Loads::read(&y[i * LOADS_LEN..]);
        let p = RigidMotion::read(&u[MOTION_LEN * (1 + i)..]).position;
        f += l.force;
        m += l.moment + (p - hub.position).cross(&l.force);
    }
    let total = Loads::read(&y[n * LOADS_LEN..]);
    assert!((f - total.force).norm() < 1e-6 * total.force.norm());
    assert!((m - total.moment).norm() < 1e-6 * total.moment.norm());
    let shaft = hub.orientation * nalgebra::Vector3::x();
    let rotor = &y[(n + 1) * LOADS_LEN..];
    assert!((rotor[0] - total.force.dot(&shaft)).abs() < 1e-6 * rotor[0].abs());
    assert!((rotor[1] - total.moment.dot(&shaft)).abs() < 1e-6 * rotor[1].abs());
    assert!((rotor[2] - rotor[1] * case.rotor_speed).abs() < 1e-6 * rotor[2].abs());
    assert!(
        rotor[0] > 5e5 && rotor[1] > 3e6,
        "rated thrust and torque expected, got {rotor:?}"
    );
}

#[test]
fn outputs_do_not_depend_on_accelerations() {
    // feedthrough is declared per port; within the motion ports only positions, orientations and
    // velocities act (no added mass in air): the acceleration entries must not change anything
    let mut sub = subsystem(AeroOptions::default());
    let case = steady_case(0.0);
    let (u, _) = case.inputs(&sub, 1.0);
    let off = port_offsets(sub.input_ports());
    sub.prime(1.0, &PortValues::new(&u, &off)).unwrap();
    let mut x = vec![0.0; sub.states().len()];
    sub.initial_conditions(&mut [], &mut [], &mut x);
    let y0 = outputs(&mut sub, 1.0, &x, &u);
    let mut u2 = u.clone();
    for frame in 0..=sub.model.n_nodes() {
        for k in 13..19 {
            u2[frame * MOTION_LEN + k] = 7.0 + k as f64;
        }
    }
    assert_eq!(y0, outputs(&mut sub, 1.0, &x, &u2));
}

#[test]
fn dynamic_inflow_follows_the_closed_form_oye_response() {
    // cold start (no induction) under constant inputs: the held quasi-steady induction is a step
    // W1; Oye's filter from zero gives
    //   z(t) = (1 - k) W1 (1 - e^{-t/tau1}),
    //   W(t) = W1 - (1 - k) W1 (tau1 e^{-t/tau1} - tau2 e^{-t/tau2}) / (tau1 - tau2) - k W1 e^{-t/tau2}
    let mut sub = subsystem(AeroOptions {
        skewed_wake: false,
        ..Default::default()
    });
    let case = steady_case(0.0);
    let off = port_offsets(sub.input_ports());
    let (u, _) = case.inputs(&sub, 0.0);
    let pv = PortValues::new(&u, &off);
    sub.prime(0.0, &pv).unwrap();
    let mut x = vec![0.0; sub.states().len()];
    sub.initial_conditions(&mut [], &mut [], &mut x);
    let node = 9; // blade 1, station 10
    let w1 = x[node * STATES_PER_NODE + 1];
    for i in 0..sub.model.n_nodes() {
        for j in 0..4 {
            x[i * STATES_PER_NODE + j] = 0.0;
        }
    }
    let r = sub.evaluate(0.0, &x, &pv).unwrap().clone();
    let tip = sub.model.def.tip_radius();
    let tau1 = 1.1 / (1.0 - 1.3 * r.mean_induction.min(0.5)) * tip / r.disk_speed;
    let rr = sub.model.radius(node) / tip;
    let tau2 = (0.39 - 0.26 * rr * rr) * tau1;
    let h = 0.0125;
    let mut xdot = vec![0.0; x.len()];
    let mut t = 0.0;
    let k = OYE_COUPLING;
    let mut worst: f64 = 0.0;
    while t < 15.0 {
        // explicit RK4 with constant inputs (the held quasi-steady induction does not change)
        let mut stage = |x: &[f64], out: &mut Vec<f64>| {
            let s = StateView {
                t,
                q: &[],
                qd: &[],
                qdd: &[],
                x,
            };
            sub.dynamics(
                &s,
                pv,
                DynamicsOut {
                    residual: &mut [],
                    xdot: out,
                },
            )
            .unwrap();
        };
        let mut k1 = vec![0.0; x.len()];
        stage(&x, &mut k1);
        let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let mut k2 = vec![0.0; x.len()];
        stage(&x2, &mut k2);
        let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let mut k3 = vec![0.0; x.len()];
        stage(&x3, &mut k3);
        let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        stage(&x4, &mut xdot);
        for i in 0..x.len() {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + xdot[i]);
        }
        t += h;
        let e1 = (-t / tau1).exp();
        let e2 = (-t / tau2).exp();
        let w = w1 - (1.0 - k) * w1 * (tau1 * e1 - tau2 * e2) / (tau1 - tau2) - k * w1 * e2;
        let z = (1.0 - k) * w1 * (1.0 - e1);
        worst = worst
            .max((x[node * STATES_PER_NODE + 1] - w).abs())
            .max((x[node * STATES_PER_NODE] - z).abs());
    }
    assert!(
        worst < 1e-6 * w1.abs(),
        "deviation from the closed form {worst} (W1 = {w1})"
    );
}

#[test]
fn time_step_halving_changes_the_pitching_response_little() {
    let run = |dt: f64| {
        let mut sub = subsystem(AeroOptions::default());
        let case = DriverCase {
            dt,
            t_max: 12.0,
            base_motion: Some(driver::BaseMotion {
                dof: 5,
                amplitude: 0.0698,
                frequency: 0.1,
            }),
            ..steady_case(0.0)
        };
        let ts = driver::run(&mut sub, &case).unwrap();
        let t = ts.column("Time").unwrap();
        let q = ts.column("RtAeroMxh").unwrap();
        let i = t.iter().position(|&x| (x - 7.5).abs() < 1e-9).unwrap();
        q[i]
    };
    let (coarse, fine) = (run(0.025), run(0.0125));
    assert!(
        (coarse - fine).abs() < 2e-3 * fine.abs(),
        "torque at 7.5 s: dt 0.025 -> {coarse}, dt 0.0125 -> {fine}"
    );
}
