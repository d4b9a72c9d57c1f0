//! One rigid body with six degrees of freedom and large rotations.
//!
//! Coordinates `q = [x, y, z, phi, theta, psi]`: the position of the reference point and the
//! X-Y'-Z'' angles of [`fwt_core::rigid`]. With `c = R(q) r_G` the arm from the reference point to
//! the centre of mass, `omega = H(q) q_rot'` and `alpha = H q_rot'' + H' q_rot'`, the equations are
//! Newton-Euler about the reference point, projected on the coordinates with `H^T`
//! (virtual work, so the generalized mass matrix is symmetric):
//!
//! ```text
//!   m (x'' + alpha x c + omega x (omega x c))                      = F + m g
//!   H^T [ c x m a_G + I_G alpha + omega x (I_G omega) - M ]        = H^T (c x m g)
//! ```
//!
//! where `a_G` is the acceleration of the centre of mass, `I_G = R I_G^body R^T`, and `F`, `M` the
//! sum of the load inputs (earth components, moment about the reference point). No small-angle
//! approximation is made; the parameterisation is singular only at `theta = +-90 deg`.

use fwt_core::rigid::{self, Loads, RigidMotion};
use fwt_core::{
    ChannelSpec, DynamicsOut, EnergyReport, PortSpec, PortValues, PortValuesMut, StateView,
    Subsystem, SubsystemError, VariableSpec,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::mass::MassProperties;

/// A free rigid body (the platform with the rigid turbine on it).
pub struct RigidBody6 {
    name: String,
    mass: MassProperties,
    gravity: f64,
    initial_q: [f64; 6],
    initial_qd: [f64; 6],
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    coords: Vec<VariableSpec>,
    channels: Vec<ChannelSpec>,
}

/// Kinematics of the body at one state.
struct Kinematics {
    rotation: Matrix3<f64>,
    h: Matrix3<f64>,
    omega: Vector3<f64>,
    alpha: Vector3<f64>,
    arm: Vector3<f64>,
}

fn kinematics(mass: &MassProperties, q: &[f64], qd: &[f64], qdd: &[f64]) -> Kinematics {
    let ang = Vector3::new(q[3], q[4], q[5]);
    let rate = Vector3::new(qd[3], qd[4], qd[5]);
    let acc = Vector3::new(qdd[3], qdd[4], qdd[5]);
    let rotation = rigid::rotation_xyz(&ang);
    let h = rigid::angular_velocity_map(&ang);
    Kinematics {
        omega: h * rate,
        alpha: h * acc + rigid::angular_acceleration_bias(&ang, &rate),
        arm: rotation * mass.center_of_mass,
        rotation,
        h,
    }
}

impl RigidBody6 {
    /// A body with the given mass properties (body frame = earth frame at `q = 0`, origin at the
    /// reference point), gravity `g` (m/s^2, acting along -Z), one `Loads(1)` input port per name
    /// in `load_inputs` (all about the reference point), initial coordinates and rates.
    pub fn new(
        name: impl Into<String>,
        mass: MassProperties,
        gravity: f64,
        load_inputs: &[&str],
        initial_q: [f64; 6],
        initial_qd: [f64; 6],
    ) -> Self {
        let m = mass.mass.max(1.0);
        let inertia = mass
            .inertia_about(&Vector3::zeros())
            .diagonal()
            .max()
            .max(1.0);
        let inputs = load_inputs
            .iter()
            .map(|n| {
                PortSpec::loads(*n, 1)
                    .at("platform reference point")
                    .nominal(m * gravity.max(1.0))
            })
            .collect();
        let outputs = vec![PortSpec::motion("platform_motion", 1).at("platform reference point")];
        let lin = m * gravity.max(1.0) * 0.01;
        let rot = inertia * 0.01;
        let coords = vec![
            VariableSpec::new("PtfmSurge", "m", 1.0, lin),
            VariableSpec::new("PtfmSway", "m", 1.0, lin),
            VariableSpec::new("PtfmHeave", "m", 1.0, lin),
            VariableSpec::new("PtfmRoll", "rad", 0.1, rot),
            VariableSpec::new("PtfmPitch", "rad", 0.1, rot),
            VariableSpec::new("PtfmYaw", "rad", 0.1, rot),
        ];
        let channels = [
            ("PtfmSurge", "m"),
            ("PtfmSway", "m"),
            ("PtfmHeave", "m"),
            ("PtfmRoll", "deg"),
            ("PtfmPitch", "deg"),
            ("PtfmYaw", "deg"),
            ("PtfmTVxi", "m/s"),
            ("PtfmTVyi", "m/s"),
            ("PtfmTVzi", "m/s"),
            ("PtfmRVxi", "deg/s"),
            ("PtfmRVyi", "deg/s"),
            ("PtfmRVzi", "deg/s"),
            ("PtfmTAxi", "m/s^2"),
            ("PtfmTAyi", "m/s^2"),
            ("PtfmTAzi", "m/s^2"),
            ("PtfmRAxi", "deg/s^2"),
            ("PtfmRAyi", "deg/s^2"),
            ("PtfmRAzi", "deg/s^2"),
        ]
        .iter()
        .map(|(n, u)| ChannelSpec::new(*n, *u))
        .collect();
        RigidBody6 {
            name: name.into(),
            mass,
            gravity,
            initial_q,
            initial_qd,
            inputs,
            outputs,
            coords,
            channels,
        }
    }

    /// The body's mass properties.
    pub fn mass_properties(&self) -> &MassProperties {
        &self.mass
    }

    /// Motion of the reference point at a state.
    pub fn motion(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> RigidMotion {
        let k = kinematics(&self.mass, q, qd, qdd);
        RigidMotion {
            position: Vector3::new(q[0], q[1], q[2]),
            orientation: orientation_xyz(q[3], q[4], q[5]),
            velocity: Vector3::new(qd[0], qd[1], qd[2]),
            angular_velocity: k.omega,
            acceleration: Vector3::new(qdd[0], qdd[1], qdd[2]),
            angular_acceleration: k.alpha,
        }
    }

    /// Kinetic energy `1/2 m v_G^2 + 1/2 omega^T I_G omega` (J) at a state.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let k = kinematics(&self.mass, q, qd, &[0.0; 6]);
        let v_cm = Vector3::new(qd[0], qd[1], qd[2]) + k.omega.cross(&k.arm);
        let inertia_cm = k.rotation * self.mass.inertia_about_cm * k.rotation.transpose();
        0.5 * self.mass.mass * v_cm.norm_squared() + 0.5 * k.omega.dot(&(inertia_cm * k.omega))
    }

    /// Gravitational potential `m g z_G` (J, zero at the earth frame's origin) at a pose.
    pub fn gravitational_energy(&self, q: &[f64]) -> f64 {
        let k = kinematics(&self.mass, q, &[0.0; 6], &[0.0; 6]);
        self.mass.mass * self.gravity * (q[2] + k.arm.z)
    }

    /// Power (W) of loads about the reference point (earth components) on the body's motion:
    /// `F . v + M . omega`, with `omega = H(angles) angles'`.
    pub fn load_power(&self, q: &[f64], qd: &[f64], loads: &Loads) -> f64 {
        let k = kinematics(&self.mass, q, qd, &[0.0; 6]);
        loads.force.dot(&Vector3::new(qd[0], qd[1], qd[2])) + loads.moment.dot(&k.omega)
    }

    /// Residual of the equations of motion for given total external loads about the reference point.
    pub fn residual(&self, q: &[f64], qd: &[f64], qdd: &[f64], loads: &Loads, r: &mut [f64]) {
        let (unbalanced, h) = self.newton_euler(q, qd, qdd, loads);
        r[..3].copy_from_slice(unbalanced.force.as_slice());
        r[3..6].copy_from_slice((h.transpose() * unbalanced.moment).as_slice());
    }

    /// Newton-Euler about the reference point before the projection on the coordinates:
    /// `m a_G - F - m g` and `c x m a_G + I_G alpha + omega x I_G omega - M - c x m g` (earth
    /// components). Zero when the body moves as its loads say; otherwise the loads a support
    /// would have to add.
    pub fn unbalanced_loads(&self, q: &[f64], qd: &[f64], qdd: &[f64], loads: &Loads) -> Loads {
        self.newton_euler(q, qd, qdd, loads).0
    }

    /// [`Self::unbalanced_loads`] and the angular-velocity map `H` that projects the moment.
    fn newton_euler(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        loads: &Loads,
    ) -> (Loads, Matrix3<f64>) {
        let k = kinematics(&self.mass, q, qd, qdd);
        let m = self.mass.mass;
        let acc = Vector3::new(qdd[0], qdd[1], qdd[2]);
        let a_cm = acc + k.alpha.cross(&k.arm) + k.omega.cross(&k.omega.cross(&k.arm));
        let inertia_cm = k.rotation * self.mass.inertia_about_cm * k.rotation.transpose();
        let weight = Vector3::new(0.0, 0.0, -m * self.gravity);
        let unbalanced = Loads {
            force: m * a_cm - loads.force - weight,
            moment: k.arm.cross(&(m * a_cm))
                + inertia_cm * k.alpha
                + k.omega.cross(&(inertia_cm * k.omega))
                - loads.moment
                - k.arm.cross(&weight),
        };
        (unbalanced, k.h)
    }
}

/// The quaternion of `Rx(roll) Ry(pitch) Rz(yaw)`, composed directly (no matrix-to-quaternion iteration).
fn orientation_xyz(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
}

fn deg(v: f64) -> f64 {
    v.to_degrees()
}

impl Subsystem for RigidBody6 {
    fwt_core::stateless_checkpoint!();

    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn coordinates(&self) -> &[VariableSpec] {
        &self.coords
    }
    fn initial_conditions(&self, q: &mut [f64], qd: &mut [f64], _x: &mut [f64]) {
        q.copy_from_slice(&self.initial_q);
        qd.copy_from_slice(&self.initial_qd);
    }
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        // The motion follows from the coordinates alone; loads act through the residual.
        false
    }
    fn outputs(
        &mut self,
        s: &StateView,
        _inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        self.motion(s.q, s.qd, s.qdd).write(outputs.port(0));
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        let mut total = Loads::default();
        for i in 0..inputs.len() {
            let l = Loads::read(inputs.port(i));
            if !(l.force.iter().chain(l.moment.iter()).all(|v| v.is_finite())) {
                return Err(SubsystemError::InvalidInput {
                    port: self.inputs[i].name.clone(),
                    reason: "non-finite load".into(),
                });
            }
            total.force += l.force;
            total.moment += l.moment;
        }
        self.residual(s.q, s.qd, s.qdd, &total, out.residual);
        Ok(())
    }
    fn energy(
        &mut self,
        s: &StateView,
        inputs: PortValues,
    ) -> Result<Option<EnergyReport>, SubsystemError> {
        let mut report = EnergyReport {
            stored: vec![
                ("kinetic".into(), self.kinetic_energy(s.q, s.qd)),
                ("gravity".into(), self.gravitational_energy(s.q)),
            ],
            ..Default::default()
        };
        for (i, port) in self.inputs.iter().enumerate() {
            let l = Loads::read(inputs.port(i));
            report.port(port.name.clone(), self.load_power(s.q, s.qd, &l));
        }
        Ok(Some(report))
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, s: &StateView, _inputs: PortValues, v: &mut [f64]) {
        let m = self.motion(s.q, s.qd, s.qdd);
        v[..3].copy_from_slice(&s.q[..3]);
        for i in 0..3 {
            v[3 + i] = deg(s.q[3 + i]);
            v[6 + i] = s.qd[i];
            v[9 + i] = deg(m.angular_velocity[i]);
            v[12 + i] = s.qdd[i];
            v[15 + i] = deg(m.angular_acceleration[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> RigidBody6 {
        let mass = MassProperties {
            mass: 1000.0,
            center_of_mass: Vector3::new(0.3, -0.2, 2.0),
            inertia_about_cm: Matrix3::new(500.0, 10.0, -20.0, 10.0, 700.0, 5.0, -20.0, 5.0, 900.0),
        };
        RigidBody6::new("body", mass, 9.81, &["loads"], [0.0; 6], [0.0; 6])
    }

    fn kinetic_energy(b: &RigidBody6, q: &[f64], qd: &[f64]) -> f64 {
        b.kinetic_energy(q, qd)
    }

    #[test]
    fn residual_equals_lagrange_equations_at_large_angles() {
        // Lagrange: d/dt(dT/dqd) - dT/dq = Q. Check the residual (with g = 0, no loads) against
        // finite differences of the kinetic energy along a trajectory q(t) = q0 + qd0 t + qdd t^2/2.
        let mut b = body();
        b.gravity = 0.0;
        let q0 = [0.5, -0.3, 0.2, 0.6, -0.9, 1.4];
        let qd0 = [0.2, 0.1, -0.3, 0.5, 0.4, -0.7];
        let qdd = [0.3, -0.2, 0.1, -0.4, 0.6, 0.2];
        let at = |t: f64| -> ([f64; 6], [f64; 6]) {
            let mut q = [0.0; 6];
            let mut qd = [0.0; 6];
            for i in 0..6 {
                q[i] = q0[i] + qd0[i] * t + 0.5 * qdd[i] * t * t;
                qd[i] = qd0[i] + qdd[i] * t;
            }
            (q, qd)
        };
        let eps = 1e-5;
        let dt_dqd = |q: &[f64; 6], qd: &[f64; 6], j: usize| {
            let (mut p, mut m) = (*qd, *qd);
            p[j] += eps;
            m[j] -= eps;
            (kinetic_energy(&b, q, &p) - kinetic_energy(&b, q, &m)) / (2.0 * eps)
        };
        let mut r = [0.0; 6];
        b.residual(&q0, &qd0, &qdd, &Loads::default(), &mut r);
        let h = 1e-4;
        for j in 0..6 {
            let (qp, qdp) = at(h);
            let (qm, qdm) = at(-h);
            let ddt = (dt_dqd(&qp, &qdp, j) - dt_dqd(&qm, &qdm, j)) / (2.0 * h);
            let (mut qpj, mut qmj) = (q0, q0);
            qpj[j] += eps;
            qmj[j] -= eps;
            let dtdq =
                (kinetic_energy(&b, &qpj, &qd0) - kinetic_energy(&b, &qmj, &qd0)) / (2.0 * eps);
            let lagrange = ddt - dtdq;
            assert!(
                (lagrange - r[j]).abs() < 1e-3 * (1.0 + r[j].abs()),
                "coordinate {j}: Lagrange {lagrange} vs residual {}",
                r[j]
            );
        }
    }

    #[test]
    fn hanging_body_is_in_equilibrium_only_with_the_weight_carried() {
        let b = body();
        let mut r = [0.0; 6];
        let weight = b.mass.mass * 9.81;
        // Carrying the weight at the centre of mass: force +W, moment c x (0,0,W) about the reference point.
        let c = b.mass.center_of_mass;
        let support = Loads {
            force: Vector3::new(0.0, 0.0, weight),
            moment: c.cross(&Vector3::new(0.0, 0.0, weight)),
        };
        b.residual(&[0.0; 6], &[0.0; 6], &[0.0; 6], &support, &mut r);
        assert!(r.iter().all(|v| v.abs() < 1e-9), "{r:?}");
        b.residual(&[0.0; 6], &[0.0; 6], &[0.0; 6], &Loads::default(), &mut r);
        assert!((r[2] - weight).abs() < 1e-9);
    }

    #[test]
    fn orientation_quaternion_matches_the_rotation_matrix() {
        let b = body();
        let q = [0.0, 0.0, 0.0, 0.7, -1.1, 2.3];
        let m = b.motion(&q, &[0.0; 6], &[0.0; 6]);
        let r = rigid::rotation_xyz(&Vector3::new(q[3], q[4], q[5]));
        assert!((m.orientation.to_rotation_matrix().into_inner() - r).norm() < 1e-14);
    }

    #[test]
    fn motion_output_does_not_depend_on_loads() {
        let mut b = body();
        let q = [0.1, 0.2, 0.3, 0.1, 0.2, 0.3];
        let state = StateView {
            t: 0.0,
            q: &q,
            qd: &q,
            qdd: &q,
            x: &[],
        };
        let offsets_in = [0, 6];
        let offsets_out = [0, 19];
        let mut y1 = [0.0; 19];
        let mut y2 = [0.0; 19];
        b.outputs(
            &state,
            PortValues::new(&[0.0; 6], &offsets_in),
            PortValuesMut::new(&mut y1, &offsets_out),
        )
        .unwrap();
        b.outputs(
            &state,
            PortValues::new(&[1e6; 6], &offsets_in),
            PortValuesMut::new(&mut y2, &offsets_out),
        )
        .unwrap();
        assert_eq!(y1, y2);
    }
}
