//! Platform displacement, velocity and acceleration 6-vectors from a `Motion(1)` port value, and
//! the derivative of the X-Y'-Z'' Euler angles with respect to the (raw, not necessarily unit)
//! quaternion components, for analytic Jacobians.

use fwt_core::rigid::{MOTION_LEN, RigidMotion};
use nalgebra::{Matrix3x4, Matrix4, Vector4, Vector6};

/// Offsets of the blocks of one frame in the flat motion layout.
pub(crate) const POS: usize = 0;
pub(crate) const QUAT: usize = 3;
pub(crate) const VEL: usize = 7;
pub(crate) const ANG_VEL: usize = 10;
pub(crate) const ACC: usize = 13;
pub(crate) const ANG_ACC: usize = 16;

/// `xi = [position; roll, pitch, yaw]`, `xi_dot = [v; omega]`, `xi_ddot = [a; alpha]` of a platform
/// reference point (earth-frame components).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlatformDofs {
    pub displacement: Vector6<f64>,
    pub velocity: Vector6<f64>,
    pub acceleration: Vector6<f64>,
}

impl PlatformDofs {
    /// Reads the first frame of a flat `Motion` value.
    pub fn from_motion(flat: &[f64]) -> Self {
        debug_assert!(flat.len() >= MOTION_LEN);
        let m = RigidMotion::read(flat);
        let e = m.euler_xyz();
        PlatformDofs {
            displacement: Vector6::new(m.position.x, m.position.y, m.position.z, e.x, e.y, e.z),
            velocity: Vector6::new(
                flat[VEL],
                flat[VEL + 1],
                flat[VEL + 2],
                flat[ANG_VEL],
                flat[ANG_VEL + 1],
                flat[ANG_VEL + 2],
            ),
            acceleration: Vector6::new(
                flat[ACC],
                flat[ACC + 1],
                flat[ACC + 2],
                flat[ANG_ACC],
                flat[ANG_ACC + 1],
                flat[ANG_ACC + 2],
            ),
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.displacement
            .iter()
            .chain(self.velocity.iter())
            .chain(self.acceleration.iter())
            .all(|v| v.is_finite())
    }
}

/// `d (roll, pitch, yaw) / d (qw, qx, qy, qz)` at the raw quaternion `q` (the port value is
/// normalised before use, so the derivative includes the normalisation).
pub fn euler_quaternion_jacobian(q: [f64; 4]) -> Matrix3x4<f64> {
    let raw = Vector4::new(q[0], q[1], q[2], q[3]);
    let norm = raw.norm();
    let u = raw / norm;
    let (w, x, y, z) = (u[0], u[1], u[2], u[3]);
    let r00 = 1.0 - 2.0 * (y * y + z * z);
    let r01 = 2.0 * (x * y - w * z);
    let r02 = 2.0 * (x * z + w * y);
    let r12 = 2.0 * (y * z - w * x);
    let r22 = 1.0 - 2.0 * (x * x + y * y);
    let d_r00 = Vector4::new(0.0, 0.0, -4.0 * y, -4.0 * z);
    let d_r01 = Vector4::new(-2.0 * z, 2.0 * y, 2.0 * x, -2.0 * w);
    let d_r02 = Vector4::new(2.0 * y, 2.0 * z, 2.0 * w, 2.0 * x);
    let d_r12 = Vector4::new(-2.0 * x, -2.0 * w, 2.0 * z, 2.0 * y);
    let d_r22 = Vector4::new(0.0, -4.0 * x, -4.0 * y, 0.0);
    // atan2(num, den): d = (den d num - num d den) / (num^2 + den^2)
    let d_roll = ((-d_r12) * r22 - d_r22 * (-r12)) / (r12 * r12 + r22 * r22);
    let d_pitch = d_r02 / (1.0 - r02 * r02).max(f64::MIN_POSITIVE).sqrt();
    let d_yaw = ((-d_r01) * r00 - d_r00 * (-r01)) / (r01 * r01 + r00 * r00);
    let projector = (Matrix4::identity() - u * u.transpose()) / norm;
    let mut j = Matrix3x4::zeros();
    j.set_row(0, &(d_roll.transpose() * projector));
    j.set_row(1, &(d_pitch.transpose() * projector));
    j.set_row(2, &(d_yaw.transpose() * projector));
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use fwt_core::rigid::euler_xyz_from_rotation;
    use nalgebra::{Quaternion, UnitQuaternion};

    fn euler_of(q: [f64; 4]) -> nalgebra::Vector3<f64> {
        let u = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
        euler_xyz_from_rotation(&u.to_rotation_matrix().into_inner())
    }

    #[test]
    fn euler_jacobian_matches_central_differences_for_non_unit_quaternions() {
        for q in [
            [0.9, 0.1, -0.3, 0.2],
            [1.3, -0.2, 0.4, 0.7],
            [0.2, 0.5, 0.1, -0.6],
            [1.0, 0.0, 0.0, 0.0],
        ] {
            let j = euler_quaternion_jacobian(q);
            for c in 0..4 {
                let h = 1e-6;
                let (mut qp, mut qm) = (q, q);
                qp[c] += h;
                qm[c] -= h;
                let fd = (euler_of(qp) - euler_of(qm)) / (2.0 * h);
                for r in 0..3 {
                    assert!(
                        (j[(r, c)] - fd[r]).abs() < 1e-7,
                        "q {q:?} row {r} col {c}: {} vs {}",
                        j[(r, c)],
                        fd[r]
                    );
                }
            }
        }
    }
}
