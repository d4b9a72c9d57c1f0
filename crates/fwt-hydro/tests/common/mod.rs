//! Helpers shared by the integration tests: building motion inputs, evaluating a subsystem,
//! finite-difference Jacobians, and the ITI-barge model from the reference pack.
#![allow(dead_code)]

use fwt_core::rigid::{MOTION_LEN, RigidMotion, rotation_xyz};
use fwt_core::testdata::reference_file;
use fwt_core::{DynamicsOut, Jacobians, PortValues, PortValuesMut, StateView, Subsystem};
use fwt_hydro::wamit::{Dimensions, RadiationData, read_hst, read_wamit1};
use nalgebra::{Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

/// A subsystem evaluation `(subsystem, x, u) -> values` for finite differences.
type Eval<'a> = &'a dyn Fn(&mut dyn Subsystem, &[f64], &[f64]) -> Vec<f64>;

pub const DIMS: Dimensions = Dimensions {
    rho: 1025.0,
    g: 9.80665,
    ulen: 1.0,
};

/// Flat `Motion(1)` value from displacement `[x, y, z, roll, pitch, yaw]`, `[v; omega]`, `[a; alpha]`.
pub fn motion(xi: [f64; 6], vel: [f64; 6], acc: [f64; 6]) -> Vec<f64> {
    let r = rotation_xyz(&Vector3::new(xi[3], xi[4], xi[5]));
    let m = RigidMotion {
        position: Vector3::new(xi[0], xi[1], xi[2]),
        orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        velocity: Vector3::new(vel[0], vel[1], vel[2]),
        angular_velocity: Vector3::new(vel[3], vel[4], vel[5]),
        acceleration: Vector3::new(acc[0], acc[1], acc[2]),
        angular_acceleration: Vector3::new(acc[3], acc[4], acc[5]),
    };
    let mut flat = vec![0.0; MOTION_LEN];
    m.write(&mut flat);
    flat
}

pub fn view<'a>(t: f64, x: &'a [f64]) -> StateView<'a> {
    StateView {
        t,
        q: &[],
        qd: &[],
        qdd: &[],
        x,
    }
}

pub fn outputs(s: &mut dyn Subsystem, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
    let n_y: usize = s.output_ports().iter().map(|p| p.kind.len()).sum();
    let mut y = vec![0.0; n_y];
    let uo = fwt_core::port_offsets(s.input_ports());
    let yo = fwt_core::port_offsets(s.output_ports());
    s.outputs(
        &view(t, x),
        PortValues::new(u, &uo),
        PortValuesMut::new(&mut y, &yo),
    )
    .unwrap();
    y
}

pub fn xdot(s: &mut dyn Subsystem, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
    let mut xd = vec![0.0; x.len()];
    let uo = fwt_core::port_offsets(s.input_ports());
    s.dynamics(
        &view(t, x),
        PortValues::new(u, &uo),
        DynamicsOut {
            residual: &mut [],
            xdot: &mut xd,
        },
    )
    .unwrap();
    xd
}

pub fn channels(s: &mut dyn Subsystem, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
    let mut v = vec![0.0; s.channels().len()];
    let uo = fwt_core::port_offsets(s.input_ports());
    s.write_channels(&view(t, x), PortValues::new(u, &uo), &mut v);
    v
}

pub fn channel(s: &dyn Subsystem, values: &[f64], name: &str) -> f64 {
    let k = s
        .channels()
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no channel {name}"));
    values[k]
}

pub fn analytic_jacobians(s: &mut dyn Subsystem, t: f64, x: &[f64], u: &[f64]) -> Jacobians {
    let n_y: usize = s.output_ports().iter().map(|p| p.kind.len()).sum();
    let mut j = Jacobians::zeros(0, x.len(), u.len(), n_y);
    let uo = fwt_core::port_offsets(s.input_ports());
    assert!(
        s.jacobians(&view(t, x), PortValues::new(u, &uo), &mut j)
            .unwrap(),
        "analytic Jacobians not provided"
    );
    j
}

/// Compares analytic `y_u`, `y_x`, `g_u`, `g_x` with central differences; returns the worst
/// error relative to the largest entry of each block.
pub fn check_jacobians(s: &mut dyn Subsystem, t: f64, x: &[f64], u: &[f64]) -> f64 {
    let j = analytic_jacobians(s, t, x, u);
    let mut worst: f64 = 0.0;
    let mut compare = |block: &str,
                       analytic: &faer::Mat<f64>,
                       fd: &dyn Fn(usize) -> Vec<f64>,
                       cols: usize| {
        let scale = (0..analytic.nrows())
            .flat_map(|r| (0..cols).map(move |c| (r, c)))
            .map(|(r, c)| analytic[(r, c)].abs())
            .fold(0.0, f64::max);
        for c in 0..cols {
            let col = fd(c);
            for r in 0..analytic.nrows() {
                let e = (analytic[(r, c)] - col[r]).abs() / scale.max(1e-300);
                worst = worst.max(e);
                assert!(
                    e < 1e-6,
                    "{block} entry ({r}, {c}) (block scale {scale:.3e}): analytic {} vs finite difference {}",
                    analytic[(r, c)],
                    col[r]
                );
            }
        }
    };
    let step = |v: f64| 1e-6 * v.abs().max(1e-3);
    let cell = std::cell::RefCell::new(s);
    let fd_u = |f: Eval, c: usize| {
        let h = step(u[c]);
        let (mut up, mut um) = (u.to_vec(), u.to_vec());
        up[c] += h;
        um[c] -= h;
        let mut s = cell.borrow_mut();
        let a = f(&mut **s, x, &up);
        let b = f(&mut **s, x, &um);
        a.iter()
            .zip(&b)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect::<Vec<f64>>()
    };
    let fd_x = |f: Eval, c: usize| {
        // Outputs are ~1e7 N while state gains are ~1e3: a large step keeps round-off small
        // (the dependence on the states is linear).
        let h = 1e-2 * x[c].abs().max(1.0);
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[c] += h;
        xm[c] -= h;
        let mut s = cell.borrow_mut();
        let a = f(&mut **s, &xp, u);
        let b = f(&mut **s, &xm, u);
        a.iter()
            .zip(&b)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect::<Vec<f64>>()
    };
    let y = |s: &mut dyn Subsystem, x: &[f64], u: &[f64]| outputs(s, t, x, u);
    let g = |s: &mut dyn Subsystem, x: &[f64], u: &[f64]| xdot(s, t, x, u);
    compare("y_u", &j.y_u, &|c| fd_u(&y, c), u.len());
    if !x.is_empty() {
        compare("y_x", &j.y_x, &|c| fd_x(&y, c), x.len());
        compare("g_u", &j.g_u, &|c| fd_u(&g, c), u.len());
        compare("g_x", &j.g_x, &|c| fd_x(&g, c), x.len());
    }
    worst
}

pub struct Barge {
    pub radiation: RadiationData,
    pub stiffness: Matrix6<f64>,
}

pub fn barge() -> Option<Barge> {
    let one = reference_file("hydro/iti_barge/Barge.1")?;
    let hst = reference_file("hydro/iti_barge/Barge.hst")?;
    Some(Barge {
        radiation: read_wamit1(one, &DIMS).unwrap(),
        stiffness: read_hst(hst, &DIMS).unwrap(),
    })
}

pub fn v6(a: [f64; 6]) -> Vector6<f64> {
    Vector6::from_row_slice(&a)
}
