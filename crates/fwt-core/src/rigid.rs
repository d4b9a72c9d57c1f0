//! Rigid-body motion and loads as carried by [`PortKind::Motion`](crate::PortKind::Motion) and
//! [`PortKind::Loads`](crate::PortKind::Loads) ports, and the platform rotation parameterisation.
//!
//! Rotation convention (thesis Fig. 2.1): roll `phi` about X, then pitch `theta` about the rotated
//! Y, then yaw `psi` about the twice-rotated Z, so the body-to-earth rotation is
//! `R = Rx(phi) Ry(theta) Rz(psi)`. The earth-frame angular velocity is `omega = H(angles) * rates`
//! with the columns of `H` given in [`angular_velocity_map`]; `H` is singular only at
//! `theta = +-90 deg`. No small-angle approximation is made anywhere.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Flat length of one frame's motion.
pub const MOTION_LEN: usize = 19;
/// Flat length of one frame's loads.
pub const LOADS_LEN: usize = 6;

/// Motion of one frame (all vectors in earth-frame components, SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMotion {
    pub position: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub velocity: Vector3<f64>,
    pub angular_velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub angular_acceleration: Vector3<f64>,
}

impl Default for RigidMotion {
    fn default() -> Self {
        RigidMotion {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }
}

fn v3(s: &[f64]) -> Vector3<f64> {
    Vector3::new(s[0], s[1], s[2])
}

impl RigidMotion {
    /// Reads one frame from a flat slice of at least [`MOTION_LEN`] values.
    pub fn read(s: &[f64]) -> Self {
        let q = Quaternion::new(s[3], s[4], s[5], s[6]);
        RigidMotion {
            position: v3(&s[0..3]),
            orientation: UnitQuaternion::from_quaternion(q),
            velocity: v3(&s[7..10]),
            angular_velocity: v3(&s[10..13]),
            acceleration: v3(&s[13..16]),
            angular_acceleration: v3(&s[16..19]),
        }
    }
    /// Writes one frame into a flat slice of at least [`MOTION_LEN`] values.
    pub fn write(&self, s: &mut [f64]) {
        s[0..3].copy_from_slice(self.position.as_slice());
        let q = self.orientation.quaternion();
        s[3] = q.w;
        s[4] = q.i;
        s[5] = q.j;
        s[6] = q.k;
        s[7..10].copy_from_slice(self.velocity.as_slice());
        s[10..13].copy_from_slice(self.angular_velocity.as_slice());
        s[13..16].copy_from_slice(self.acceleration.as_slice());
        s[16..19].copy_from_slice(self.angular_acceleration.as_slice());
    }
    /// Roll, pitch, yaw (rad) of the orientation in the X-Y'-Z'' convention of this module.
    pub fn euler_xyz(&self) -> Vector3<f64> {
        euler_xyz_from_rotation(&self.orientation.to_rotation_matrix().into_inner())
    }
}

/// Force and moment on one frame (earth-frame components; moment about the frame origin).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
}

impl Loads {
    /// Reads one frame from a flat slice of at least [`LOADS_LEN`] values.
    pub fn read(s: &[f64]) -> Self {
        Loads {
            force: v3(&s[0..3]),
            moment: v3(&s[3..6]),
        }
    }
    /// Writes one frame into a flat slice of at least [`LOADS_LEN`] values.
    pub fn write(&self, s: &mut [f64]) {
        s[0..3].copy_from_slice(self.force.as_slice());
        s[3..6].copy_from_slice(self.moment.as_slice());
    }
    /// The same loads expressed about another point `p` (`r` is the current point): M_p = M_r + (r - p) x F.
    pub fn shifted(&self, from: &Vector3<f64>, to: &Vector3<f64>) -> Self {
        Loads {
            force: self.force,
            moment: self.moment + (from - to).cross(&self.force),
        }
    }
}

/// `R = Rx(roll) Ry(pitch) Rz(yaw)`.
pub fn rotation_xyz(angles: &Vector3<f64>) -> Matrix3<f64> {
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), angles[0]);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), angles[1]);
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), angles[2]);
    (rx * ry * rz).into_inner()
}

/// Inverse of [`rotation_xyz`] for |pitch| < 90 deg.
pub fn euler_xyz_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    // R = Rx Ry Rz gives R[0,2] = sin(pitch), R[1,2] = -sin(roll)cos(pitch), R[2,2] = cos(roll)cos(pitch),
    // R[0,1] = -cos(pitch)sin(yaw), R[0,0] = cos(pitch)cos(yaw).
    let pitch = r[(0, 2)].clamp(-1.0, 1.0).asin();
    let roll = (-r[(1, 2)]).atan2(r[(2, 2)]);
    let yaw = (-r[(0, 1)]).atan2(r[(0, 0)]);
    Vector3::new(roll, pitch, yaw)
}

/// `H` with `omega = H * d(angles)/dt` (earth-frame angular velocity), columns
/// `e_x`, `Rx e_y`, `Rx Ry e_z`.
pub fn angular_velocity_map(angles: &Vector3<f64>) -> Matrix3<f64> {
    let (sr, cr) = angles[0].sin_cos();
    let (sp, cp) = angles[1].sin_cos();
    Matrix3::new(1.0, 0.0, sp, 0.0, cr, -sr * cp, 0.0, sr, cr * cp)
}

/// `dH/dt * rates`, the velocity-product part of the angular acceleration
/// `alpha = H * d2(angles)/dt2 + dH/dt * d(angles)/dt`.
pub fn angular_acceleration_bias(angles: &Vector3<f64>, rates: &Vector3<f64>) -> Vector3<f64> {
    let (sr, cr) = angles[0].sin_cos();
    let (sp, cp) = angles[1].sin_cos();
    let (dr, dp, dy) = (rates[0], rates[1], rates[2]);
    let dh2 = Vector3::new(0.0, -sr, cr) * dr;
    let dh3 = Vector3::new(0.0, -cr * cp, -sr * cp) * dr + Vector3::new(cp, sr * sp, -cr * sp) * dp;
    dh2 * dp + dh3 * dy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip_at_large_angles() {
        for &a in &[[0.3, -1.2, 2.5], [-2.9, 0.7, -0.1], [1.0, 1.5, 3.0]] {
            let ang = Vector3::new(a[0], a[1], a[2]);
            let back = euler_xyz_from_rotation(&rotation_xyz(&ang));
            assert!((back - ang).norm() < 1e-12, "{ang:?} -> {back:?}");
        }
    }

    #[test]
    fn positive_pitch_moves_the_tower_top_downwind() {
        let r = rotation_xyz(&Vector3::new(0.0, 0.1, 0.0));
        let top = r * Vector3::new(0.0, 0.0, 90.0);
        assert!(top.x > 8.9 && top.x < 9.0);
    }

    #[test]
    fn angular_velocity_map_matches_finite_difference_of_rotation() {
        let ang = Vector3::new(0.4, -0.8, 1.3);
        let rates = Vector3::new(0.2, -0.5, 0.9);
        let dt = 1e-6;
        let r0 = rotation_xyz(&(ang - rates * dt));
        let r1 = rotation_xyz(&(ang + rates * dt));
        let rdot = (r1 - r0) / (2.0 * dt);
        let w = rdot * rotation_xyz(&ang).transpose(); // skew(omega)
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        let h = angular_velocity_map(&ang) * rates;
        assert!((omega - h).norm() < 1e-8, "{omega:?} vs {h:?}");
    }

    #[test]
    fn angular_acceleration_bias_matches_finite_difference() {
        let ang = Vector3::new(-0.3, 0.6, 0.2);
        let rates = Vector3::new(0.7, 0.4, -1.1);
        let dt = 1e-6;
        let w = |a: Vector3<f64>| angular_velocity_map(&a) * rates;
        let fd = (w(ang + rates * dt) - w(ang - rates * dt)) / (2.0 * dt);
        assert!((fd - angular_acceleration_bias(&ang, &rates)).norm() < 1e-8);
    }

    #[test]
    fn motion_and_loads_round_trip_through_flat_layout() {
        let m = RigidMotion {
            position: Vector3::new(1.0, 2.0, 3.0),
            orientation: UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
            velocity: Vector3::new(4.0, 5.0, 6.0),
            angular_velocity: Vector3::new(7.0, 8.0, 9.0),
            acceleration: Vector3::new(10.0, 11.0, 12.0),
            angular_acceleration: Vector3::new(13.0, 14.0, 15.0),
        };
        let mut buf = [0.0; MOTION_LEN];
        m.write(&mut buf);
        let back = RigidMotion::read(&buf);
        assert!((back.orientation.angle_to(&m.orientation)).abs() < 1e-14);
        assert_eq!(back.angular_acceleration, m.angular_acceleration);
        let l = Loads {
            force: Vector3::new(1.0, 0.0, 0.0),
            moment: Vector3::zeros(),
        };
        // A force along x applied at z = 10 gives a moment about the origin of +10 about y... with r x F = (0,0,10) x (1,0,0) = (0,10,0).
        let about_origin = l.shifted(&Vector3::new(0.0, 0.0, 10.0), &Vector3::zeros());
        assert!((about_origin.moment - Vector3::new(0.0, 10.0, 0.0)).norm() < 1e-14);
    }
}
