//! Linear 6-DoF load laws shared by the platform and mooring subsystems:
//! `F = F0 - K xi - C xi_dot - M xi_ddot`, and their analytic input Jacobian.

use nalgebra::{Matrix6, Vector6};

use crate::kinematics::{
    ACC, ANG_ACC, ANG_VEL, POS, PlatformDofs, QUAT, VEL, euler_quaternion_jacobian,
};

/// Adds `d(-K xi - C xi_dot - M xi_ddot)/d(flat motion input)` into a `6 x 19` block
/// (`out(r, c)` accessor so that the caller chooses the destination matrix and offsets).
pub(crate) fn add_input_jacobian(
    motion: &[f64],
    stiffness: &Matrix6<f64>,
    damping: &Matrix6<f64>,
    mass: &Matrix6<f64>,
    mut add: impl FnMut(usize, usize, f64),
) {
    let dq = euler_quaternion_jacobian([
        motion[QUAT],
        motion[QUAT + 1],
        motion[QUAT + 2],
        motion[QUAT + 3],
    ]);
    for r in 0..6 {
        for c in 0..3 {
            add(r, POS + c, -stiffness[(r, c)]);
            add(r, VEL + c, -damping[(r, c)]);
            add(r, ANG_VEL + c, -damping[(r, c + 3)]);
            add(r, ACC + c, -mass[(r, c)]);
            add(r, ANG_ACC + c, -mass[(r, c + 3)]);
        }
        for c in 0..4 {
            let v: f64 = (0..3).map(|a| stiffness[(r, 3 + a)] * dq[(a, c)]).sum();
            add(r, QUAT + c, -v);
        }
    }
}

/// `-K xi - C xi_dot - M xi_ddot`.
pub(crate) fn linear_load(
    dofs: &PlatformDofs,
    stiffness: &Matrix6<f64>,
    damping: &Matrix6<f64>,
    mass: &Matrix6<f64>,
) -> Vector6<f64> {
    -(stiffness * dofs.displacement + damping * dofs.velocity + mass * dofs.acceleration)
}
