//! The controller as a discrete `fwt_core::Subsystem`: declared ports, no feedthrough, sample
//! period, channels, and a closed loop driven through the port interface only (native and, when
//! installed, the ROSCO library: both plug in the same way).
mod common;
use common::*;
use fwt_control::subsystem::{input, output};
use fwt_control::{
    Controller, ControllerCommands, ControllerSubsystem, DisconConfig, DisconLibrary, Rosco,
};
use fwt_core::{PortValues, PortValuesMut, StateView, Subsystem, port_offsets};

const DT: f64 = 0.0125;

fn state(t: f64) -> StateView<'static> {
    StateView {
        t,
        q: &[],
        qd: &[],
        qdd: &[],
        x: &[],
    }
}

fn inputs(gen_speed: f64, wind: f64, pitch: f64) -> Vec<f64> {
    vec![
        gen_speed,
        gen_speed / 97.0,
        pitch,
        pitch,
        pitch,
        wind,
        0.0,
        0.0,
        0.0,
    ]
}

fn read_outputs(s: &mut ControllerSubsystem, u: &[f64]) -> Vec<f64> {
    let (ui, yo) = (
        port_offsets(s.input_ports()),
        port_offsets(s.output_ports()),
    );
    let mut y = vec![0.0; *yo.last().unwrap()];
    s.outputs(
        &state(0.0),
        PortValues::new(u, &ui),
        PortValuesMut::new(&mut y, &yo),
    )
    .unwrap();
    y
}

fn native_subsystem() -> ControllerSubsystem {
    let c = Rosco::from_file(&discon(false), DT).unwrap();
    ControllerSubsystem::new(
        "controller",
        Box::new(c),
        ControllerCommands::default(),
        0.944,
    )
}

#[test]
fn outputs_are_held_between_samples_and_do_not_feed_through() {
    if !discon_available() {
        return;
    }
    let mut s = native_subsystem();
    assert_eq!(s.sample_period(), Some(DT));
    assert_eq!(s.input_ports().len(), 7);
    assert_eq!(port_offsets(s.input_ports()).last().copied(), Some(9));
    for o in 0..s.output_ports().len() {
        for i in 0..s.input_ports().len() {
            assert!(!s.feedthrough(o, i));
        }
    }
    let ui = port_offsets(s.input_ports());
    let u1 = inputs(100.0, 9.0, 0.0);
    let u2 = inputs(120.0, 15.0, 0.1);
    s.update_discrete(0.0, PortValues::new(&u1, &ui)).unwrap();
    // declared without feedthrough: changing the inputs does not change the outputs
    let y1 = read_outputs(&mut s, &u1);
    let y2 = read_outputs(&mut s, &u2);
    assert_eq!(y1, y2);
    assert!(y1[output::GENERATOR_TORQUE] > 0.0);
    // ... until the next sample
    for k in 1..400 {
        s.update_discrete(k as f64 * DT, PortValues::new(&u2, &ui))
            .unwrap();
    }
    let y3 = read_outputs(&mut s, &u1);
    assert_ne!(y3, y1);
    // channels: GenTq (kN-m), BldPitch1-3 (deg), then the controller's diagnostics
    assert_eq!(s.channels()[0].name, "GenTq");
    assert_eq!(s.channels()[0].unit, "kN-m");
    let mut values = vec![0.0; s.channels().len()];
    s.write_channels(&state(5.0), PortValues::new(&u2, &ui), &mut values);
    assert!((values[0] - y3[output::GENERATOR_TORQUE] / 1000.0).abs() < 1e-12);
    assert!((values[1] - y3[output::BLADE_PITCH].to_degrees()).abs() < 1e-12);
    let gen_f = s
        .channels()
        .iter()
        .position(|c| c.name == "GenSpeedF")
        .unwrap();
    assert_eq!(s.channels()[gen_f].unit, "rpm");
    assert!((values[gen_f] - 120.0 * 30.0 / std::f64::consts::PI).abs() < 1.0);
}

/// A minimal coordinator: the 1-DoF drivetrain integrated between samples, the controller seen
/// only through its ports.
fn closed_loop_through_ports(mut s: ControllerSubsystem, wind: f64, duration: f64) -> (f64, f64) {
    let (plant, _) = plant(&discon(false));
    let ui = port_offsets(s.input_ports());
    let mut omega = 6.0 * RPM;
    let mut u = vec![0.0; *ui.last().unwrap()];
    let n = (duration / DT) as usize;
    let (mut sum_w, mut sum_p, mut m) = (0.0, 0.0, 0);
    for k in 0..n {
        let t = k as f64 * DT;
        let y = read_outputs(&mut s, &u);
        u[input::GENERATOR_SPEED] = omega * 97.0;
        u[input::ROTOR_SPEED] = omega;
        for b in 0..3 {
            u[ui[input::BLADE_PITCH] + b] = y[output::BLADE_PITCH + b];
        }
        u[ui[input::HUB_WIND_SPEED]] = wind;
        s.update_discrete(t, PortValues::new(&u, &ui)).unwrap();
        let y = read_outputs(&mut s, &u);
        let (tg, beta) = (y[output::GENERATOR_TORQUE], y[output::BLADE_PITCH]);
        for _ in 0..2 {
            let h = DT / 2.0;
            let acc =
                |w: f64| (plant.aerodynamic_torque(w, beta, wind) - 97.0 * tg) / plant.inertia;
            let k1 = acc(omega);
            let k2 = acc(omega + h / 2.0 * k1);
            let k3 = acc(omega + h / 2.0 * k2);
            let k4 = acc(omega + h * k3);
            omega += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        if t > duration - 60.0 {
            sum_w += omega;
            sum_p += 0.944 * tg * omega * 97.0;
            m += 1;
        }
    }
    (sum_w / m as f64 / RPM, sum_p / m as f64)
}

#[test]
fn native_and_library_plug_in_the_same_way() {
    if !discon_available() {
        return;
    }
    let (rpm, power) = closed_loop_through_ports(native_subsystem(), 14.0, 200.0);
    println!("native through ports: {rpm:.3} rpm, {:.1} kW", power / 1e3);
    assert!((rpm - 12.1).abs() < 0.05 && (power - 5e6).abs() < 0.005 * 5e6);
    let Some(lib) = fwt_core::testdata::or_skip(
        fwt_control::find_rosco_library(),
        "(library part) ROSCO library not available",
    ) else {
        return;
    };
    let out = std::env::temp_dir().join(format!("fwt_control_subsystem_{}", std::process::id()));
    let ext = DisconLibrary::load(DisconConfig {
        library: lib,
        procedure: "DISCON".into(),
        input_file: discon(false),
        output_root: out.join("rosco"),
        dt: DT,
        pitch_limits: (0.0, 1.57),
    })
    .unwrap();
    assert_eq!(ext.sample_period(), DT);
    let s = ControllerSubsystem::new(
        "controller",
        Box::new(ext),
        ControllerCommands::default(),
        0.944,
    );
    let (rpm_l, power_l) = closed_loop_through_ports(s, 14.0, 200.0);
    println!(
        "library through ports: {rpm_l:.3} rpm, {:.1} kW",
        power_l / 1e3
    );
    assert!((rpm_l - rpm).abs() < 1e-3 && (power_l - power).abs() < 1e-4 * power);
    std::fs::remove_dir_all(&out).ok();
}
