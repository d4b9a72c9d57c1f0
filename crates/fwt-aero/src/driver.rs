//! Prescribed-motion driver (the equivalent of AeroDyn's driver): a rigid rotor on a base that
//! moves sinusoidally in one degree of freedom, constant rotor speed and pitch, the continuous
//! states integrated with the classical 4th-order Runge-Kutta method through the
//! [`fwt_core::Subsystem`] interface.
//!
//! An integrator of its own on purpose: it is kept as an independent oracle for the coupled
//! runs (the test `pitching_platform_through_the_coordinator_matches_aerodyn` in the top-level
//! `tests/` crate checks the coordinator's run of the same case against it, to 2.4e-5) and for
//! aerodynamic unit checks that need no structure. Coupled results come from the coordinator
//! (`fwt-sim run`).

use std::f64::consts::PI;

use fwt_core::rigid::{MOTION_LEN, RigidMotion};
use fwt_core::{PortValues, StateView, Subsystem, port_offsets};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::subsystem::AeroSubsystem;

/// Rigid rotor geometry in the base frame (AeroDyn driver "basic HAWT" inputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorGeometry {
    /// Hub height above the base origin (m).
    pub hub_height: f64,
    /// Distance from the tower axis to the hub along the shaft, negative upwind (m).
    pub overhang: f64,
    /// Shaft tilt (rad), OpenFAST sign: negative lifts the upwind end.
    pub shaft_tilt: f64,
    /// Precone (rad), OpenFAST sign: negative cones the blades upwind.
    pub precone: f64,
}

/// Sinusoidal motion of the base in one degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseMotion {
    /// 1..3: surge, sway, heave (m); 4..6: roll, pitch, yaw (rad) about the base origin.
    pub dof: usize,
    pub amplitude: f64,
    /// Frequency (Hz).
    pub frequency: f64,
}

/// A prescribed-motion case.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverCase {
    pub geometry: RotorGeometry,
    /// Constant rotor speed (rad/s) and pitch of all blades (rad).
    pub rotor_speed: f64,
    pub pitch: f64,
    /// Azimuth of blade 1 at t = 0 (rad), 0 = pointing up.
    pub initial_azimuth: f64,
    pub base_motion: Option<BaseMotion>,
    /// Time step and end time (s).
    pub dt: f64,
    pub t_max: f64,
}

/// Base displacement, rotation and rates at time `t`.
fn base_state(
    m: &Option<BaseMotion>,
    t: f64,
) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>, Vector3<f64>, f64) {
    let Some(m) = m else {
        return (
            Vector3::zeros(),
            Matrix3::identity(),
            Vector3::zeros(),
            Vector3::zeros(),
            0.0,
        );
    };
    let w = 2.0 * PI * m.frequency;
    let value = m.amplitude * (w * t).sin();
    let rate = m.amplitude * w * (w * t).cos();
    let axis = match m.dof {
        1 | 4 => Vector3::x(),
        2 | 5 => Vector3::y(),
        _ => Vector3::z(),
    };
    if m.dof <= 3 {
        (
            axis * value,
            Matrix3::identity(),
            axis * rate,
            Vector3::zeros(),
            value,
        )
    } else {
        (
            Vector3::zeros(),
            *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), value).matrix(),
            Vector3::zeros(),
            axis * rate,
            value,
        )
    }
}

impl DriverCase {
    /// The subsystem inputs (flat, in port order) at time `t`, and the base DOF value.
    pub fn inputs(&self, sub: &AeroSubsystem, t: f64) -> (Vec<f64>, f64) {
        let model = &sub.model;
        let nb = model.def.n_blades;
        let ns = model.stations();
        let g = &self.geometry;
        let (disp, rot, vel, omega_b, dof_value) = base_state(&self.base_motion, t);
        // shaft frame in the base frame: tilt about y (OpenFAST sign)
        let tilt = Rotation3::from_axis_angle(&Vector3::y_axis(), -g.shaft_tilt);
        let hub_local = Vector3::new(g.overhang * g.shaft_tilt.cos(), 0.0, g.hub_height);
        let hub_pos = disp + rot * hub_local;
        let hub_vel = vel + omega_b.cross(&(rot * hub_local));
        let azimuth = self.initial_azimuth + self.rotor_speed * t;
        let shaft = rot * tilt.matrix();
        let xh = shaft * Vector3::x();
        let omega = omega_b + xh * self.rotor_speed;
        let hub_rot = shaft * Rotation3::from_axis_angle(&Vector3::x_axis(), azimuth).matrix();
        let mut flat = vec![0.0; MOTION_LEN * (1 + nb * ns) + nb];
        RigidMotion {
            position: hub_pos,
            orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                hub_rot,
            )),
            velocity: hub_vel,
            angular_velocity: omega,
            ..Default::default()
        }
        .write(&mut flat[..MOTION_LEN]);
        for b in 0..nb {
            let psi = azimuth + 2.0 * PI * b as f64 / nb as f64;
            // radial direction in the shaft frame: blade up at psi = 0, rotating about +x
            let radial = shaft * Vector3::new(0.0, -psi.sin(), psi.cos());
            let span = radial * g.precone.cos() + xh * g.precone.sin();
            let te = radial.cross(&xh).normalize();
            let upwind = span.cross(&te);
            let frame = Matrix3::from_columns(&[te, upwind, span]);
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(frame));
            for k in 0..ns {
                let p = hub_pos + span * model.radius(k);
                let v = hub_vel + omega.cross(&(p - hub_pos));
                let at = MOTION_LEN * (1 + b * ns + k);
                RigidMotion {
                    position: p,
                    orientation: q,
                    velocity: v,
                    angular_velocity: omega,
                    ..Default::default()
                }
                .write(&mut flat[at..at + MOTION_LEN]);
            }
        }
        let at = MOTION_LEN * (1 + nb * ns);
        flat[at..at + nb].iter_mut().for_each(|p| *p = self.pitch);
        (flat, dof_value)
    }
}

/// Result of a driver run: channel names, units and one row per output time.
#[derive(Clone, Debug, Default)]
pub struct TimeSeries {
    pub names: Vec<String>,
    pub units: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl TimeSeries {
    /// Column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }
}

/// Runs a case: states primed to equilibrium at t = 0, RK4 with step `dt`, outputs every step.
pub fn run(
    sub: &mut AeroSubsystem,
    case: &DriverCase,
) -> Result<TimeSeries, fwt_core::SubsystemError> {
    if !(case.dt > 0.0 && case.t_max >= 0.0) {
        return Err(fwt_core::SubsystemError::Failed(
            "dt must be > 0 and t_max >= 0".into(),
        ));
    }
    let offsets = port_offsets(sub.input_ports());
    let nx = sub.states().len();
    let base_name = match case.base_motion.map(|m| m.dof) {
        Some(1) => ("PtfmSurge", "m"),
        Some(2) => ("PtfmSway", "m"),
        Some(3) => ("PtfmHeave", "m"),
        Some(4) => ("PtfmRoll", "deg"),
        Some(6) => ("PtfmYaw", "deg"),
        _ => ("PtfmPitch", "deg"),
    };
    let mut names: Vec<String> = vec![
        "Time".into(),
        base_name.0.into(),
        "Azimuth".into(),
        "RotSpeed".into(),
        "BldPitch1".into(),
    ];
    let mut units: Vec<String> = vec![
        "s".into(),
        base_name.1.into(),
        "deg".into(),
        "rpm".into(),
        "deg".into(),
    ];
    for c in sub.channels() {
        names.push(c.name.clone());
        units.push(c.unit.clone());
    }
    let n_ch = sub.channels().len();
    let (u0, _) = case.inputs(sub, 0.0);
    sub.prime(0.0, &PortValues::new(&u0, &offsets))?;
    let mut x = vec![0.0; nx];
    sub.initial_conditions(&mut [], &mut [], &mut x);
    let steps = (case.t_max / case.dt + 1e-9).floor() as usize;
    let mut rows = Vec::with_capacity(steps + 1);
    let mut xdot = vec![0.0; nx];
    let deriv = |sub: &mut AeroSubsystem,
                 t: f64,
                 x: &[f64],
                 out: &mut Vec<f64>|
     -> Result<(), fwt_core::SubsystemError> {
        let (u, _) = case.inputs(sub, t);
        let s = StateView {
            t,
            q: &[],
            qd: &[],
            qdd: &[],
            x,
        };
        sub.dynamics(
            &s,
            PortValues::new(&u, &offsets),
            fwt_core::DynamicsOut {
                residual: &mut [],
                xdot: out,
            },
        )
    };
    let mut k = [vec![0.0; nx], vec![0.0; nx], vec![0.0; nx], vec![0.0; nx]];
    let mut xs = vec![0.0; nx];
    for step in 0..=steps {
        let t = step as f64 * case.dt;
        let (u, dof_value) = case.inputs(sub, t);
        let s = StateView {
            t,
            q: &[],
            qd: &[],
            qdd: &[],
            x: &x,
        };
        let mut row = vec![0.0; 5 + n_ch];
        row[0] = t;
        row[1] = if case.base_motion.is_some_and(|m| m.dof >= 4) {
            dof_value.to_degrees()
        } else {
            dof_value
        };
        row[2] = (case.initial_azimuth + case.rotor_speed * t)
            .to_degrees()
            .rem_euclid(360.0);
        row[3] = case.rotor_speed * 30.0 / PI;
        row[4] = case.pitch.to_degrees();
        sub.write_channels(&s, PortValues::new(&u, &offsets), &mut row[5..]);
        sub.end_step(&s, PortValues::new(&u, &offsets))?;
        rows.push(row);
        if step == steps {
            break;
        }
        let h = case.dt;
        deriv(sub, t, &x, &mut k[0])?;
        for i in 0..nx {
            xs[i] = x[i] + 0.5 * h * k[0][i];
        }
        deriv(sub, t + 0.5 * h, &xs, &mut k[1])?;
        for i in 0..nx {
            xs[i] = x[i] + 0.5 * h * k[1][i];
        }
        deriv(sub, t + 0.5 * h, &xs, &mut k[2])?;
        for i in 0..nx {
            xs[i] = x[i] + h * k[2][i];
        }
        deriv(sub, t + h, &xs, &mut k[3])?;
        for i in 0..nx {
            xdot[i] = (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]) / 6.0;
            x[i] += h * xdot[i];
        }
    }
    Ok(TimeSeries { names, units, rows })
}
