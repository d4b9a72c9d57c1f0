//! A flexible member as a multibody chain of floating-frame Craig-Bampton substructures (thesis
//! 2.2.2, Fig. 2.5, Eq. 2.22-2.27): the middle road between ElastoDyn's few assumed modes and
//! BeamDyn's geometrically exact beam.
//!
//! ## Model
//! The member (a blade or a tower, straight along its local z axis) is split into substructures
//! `k = 1..N`, each reduced by Craig-Bampton with its first boundary node clamped to a floating
//! frame `F_k` (position `p_k`, orientation `R_k`). Its elastic coordinates are
//! `q_k = [u_tip (3), theta_tip (3), modal amplitudes (p_k)]` (the floating-frame rows of
//! [`crate::beam::CraigBamptonSubstructure::floating_frame_matrices`]). Within a substructure the
//! deformation is small and linear in `q_k`; between substructures the rotations are large and
//! exact: frame `k+1` sits at the deformed tip of substructure `k`,
//!
//! ```text
//!   p_{k+1} = p_k + R_k (d_k + u_tip),    R_{k+1} = R_k E(theta_tip),
//!   E = Rx Ry Rz (Cardan angles; equal to the small rotation theta_tip to first order),
//! ```
//!
//! so geometric stiffening (centrifugal, gravity) and large overall deflections come from the
//! chain, as in the thesis, without a geometrically nonlinear element. The first frame is the
//! member root (the pitch bearing of a blade, the tower base), whose motion is an input.
//!
//! ## Mass and energy
//! The mass of each element is carried by its four Gauss-point mass points
//! ([`crate::beam::element::ElementMassPoint`]): at the section's mass centre, a mass `m_g`
//! moving with the exact large motion of its frame plus the small elastic displacement
//! `u_g = P_g q_k`, and a rotary inertia `J_g` (fixed in the frame) spinning at
//! `omega_k + theta_g'` with `theta_g = Q_g q_k`. The kinetic energy
//!
//! ```text
//!   T = sum_g 1/2 m_g |v_g|^2 + 1/2 (w_g^T J_g w_g),   w_g = R_k^T omega_k + Q_g q_k',
//!   v_g = v_k + omega_k x R_k r_g + R_k P_g q_k',      r_g = r_g0 + P_g q_k,
//! ```
//!
//! is in its linear limit exactly the consistent finite-element mass of the substructures, and
//! exactly the member's total mass, first and second moments. The potential energy is
//! `V = sum_k 1/2 q_k^T K_k q_k - sum_g m_g g . x_g`; damping `D_k q_k'` is stiffness-proportional
//! (Eq. 2.20). The equations are Lagrange's for this `T` and `V`, evaluated by a recursive
//! Newton-Euler pass: kinematics from root to tip, inertial wrenches from tip to root,
//!
//! ```text
//!   a_g = a_k + alpha_k x r + omega_k x (omega_k x r) + 2 omega_k x R_k u_g' + R_k u_g'',
//!   F_g = m_g (a_g - g),   H_g = J_g (R_k^T alpha_k + theta_g'') + (R_k^T omega_k) x (J_g w_g),
//!   residual_k = sum_g [P_g^T R_k^T F_g + Q_g^T H_g] + [R_k^T F_{k+1}; H(theta)^T R_k^T M_{k+1}; 0]
//!                + K_k q_k + D_k q_k' - (external generalized forces),
//! ```
//!
//! with `(F_{k+1}, M_{k+1})` the resultant inertial-minus-applied wrench of everything beyond
//! the tip, about `p_{k+1}`, and `H(theta)` the Cardan rate map. The rotary-inertia term is
//! that of a gyrostat (the section's elastic spin rate is relative to a frame that carries the
//! inertia), which is what Lagrange's equations give for `T` above. The resultant at the root is
//! the load the member applies to its support. The unit tests check these equations against
//! finite differences of `T` and `V`, the linear limit against the assembled Craig-Bampton
//! matrices, and (in `tests/flexible_blade.rs`) the conservation of energy and of the Jacobi
//! integral of a spinning member under the coordinator.

use faer::Mat;
use fwt_core::rigid::{
    Loads, RigidMotion, angular_acceleration_bias, angular_velocity_map, rotation_xyz,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::beam::element::element_mass_points;
use crate::beam::{BeamError, BeamMember, NODE_DOFS, ReducedMember};

/// A mass point of a link (see the module documentation), in the link's frame.
#[derive(Clone, Debug)]
struct ChainMassPoint {
    mass: f64,
    inertia: Matrix3<f64>,
    rest: Vector3<f64>,
    /// 3 x n: translation of the point from the link coordinates.
    translation: DMatrix<f64>,
    /// 3 x n: small rotation of the section from the link coordinates.
    rotation: DMatrix<f64>,
}

/// One substructure of the chain in its floating frame.
#[derive(Clone, Debug)]
pub struct ChainLink {
    /// Index of this link's first coordinate in the chain's coordinate vector.
    pub offset: usize,
    /// Number of coordinates (6 tip DoFs + kept modes).
    pub n: usize,
    /// Undeformed tip position in the link frame (m).
    pub tip_rest: Vector3<f64>,
    /// Undeformed node positions in the link frame (m), first node (the frame origin) first.
    pub node_rest: Vec<Vector3<f64>>,
    /// Nodal DoFs (6 per node, link frame) from the link coordinates.
    pub recovery: DMatrix<f64>,
    points: Vec<ChainMassPoint>,
    stiffness: DMatrix<f64>,
    damping: DMatrix<f64>,
}

/// Motion of every link frame, and of the tip frame, for given coordinates and rates.
#[derive(Clone, Debug)]
pub struct ChainKinematics {
    /// Frame of each link (root first), then the tip frame of the last link.
    pub frames: Vec<RigidMotion>,
    /// Rotation matrices of `frames` (the same orientations).
    pub rotations: Vec<Matrix3<f64>>,
}

/// A point load on a node of the chain (earth-frame force and moment, applied at the deformed
/// node).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeLoad {
    /// Link index and node index within the link (node 0 is the link's frame origin).
    pub link: usize,
    pub node: usize,
    pub loads: Loads,
}

/// The flexible member as a chain of floating-frame substructures.
#[derive(Clone, Debug)]
pub struct FlexibleChain {
    pub links: Vec<ChainLink>,
    n: usize,
}

fn faer_to_nalgebra(a: &Mat<f64>, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows.start + i, cols.start + j)])
}

impl FlexibleChain {
    /// Builds the chain from a member and its reduction (both from the same [`BeamMember`]).
    pub fn new(member: &BeamMember, reduced: &ReducedMember) -> Result<Self, BeamError> {
        let mut links = Vec::new();
        let mut offset = 0;
        let elements = member.element_sections();
        for sub in &reduced.substructures {
            let n = sub.n_reduced() - NODE_DOFS;
            let origin = sub.node_positions[0];
            let ff = sub.floating_frame_matrices();
            let full = NODE_DOFS..sub.n_reduced();
            let recovery = faer_to_nalgebra(&sub.recovery, 0..sub.recovery.nrows(), full);
            let mut points = Vec::new();
            for e in sub.first_node..sub.last_node {
                let (length, a, b) = &elements[e];
                let local = NODE_DOFS * (e - sub.first_node);
                let element_dofs = recovery.rows(local, 2 * NODE_DOFS);
                let node_start = sub.node_positions[e - sub.first_node] - origin;
                for p in element_mass_points(*length, a, b) {
                    let map = DMatrix::from_fn(6, 12, |i, j| p.motion_map[(i, j)]) * element_dofs;
                    points.push(ChainMassPoint {
                        mass: p.mass,
                        inertia: p.inertia,
                        rest: node_start + p.position,
                        translation: map.rows(0, 3).into_owned(),
                        rotation: map.rows(3, 3).into_owned(),
                    });
                }
            }
            if points.iter().any(|p| !(p.mass.is_finite() && p.mass > 0.0)) {
                return Err(BeamError::invalid("flexible chain", "a mass point has no positive mass"));
            }
            let [_, tip] = sub.boundary_positions();
            links.push(ChainLink {
                offset,
                n,
                tip_rest: tip - origin,
                node_rest: sub.node_positions.iter().map(|x| x - origin).collect(),
                recovery,
                points,
                stiffness: faer_to_nalgebra(&ff.stiffness, 0..n, 0..n),
                damping: faer_to_nalgebra(&ff.damping, 0..n, 0..n),
            });
            offset += n;
        }
        if links.is_empty() {
            return Err(BeamError::invalid("flexible chain", "no substructures"));
        }
        Ok(FlexibleChain { links, n: offset })
    }

    /// Number of coordinates of the whole chain.
    pub fn n_coordinates(&self) -> usize {
        self.n
    }

    /// Total mass of the mass points (kg): the member's mass.
    pub fn mass(&self) -> f64 {
        self.links.iter().flat_map(|l| &l.points).map(|p| p.mass).sum()
    }

    /// Motion of the link frames and of the tip frame from the root motion and the coordinates
    /// `q`, rates `qd` and accelerations `qdd`.
    pub fn kinematics(&self, root: &RigidMotion, q: &[f64], qd: &[f64], qdd: &[f64]) -> ChainKinematics {
        let mut frames = Vec::with_capacity(self.links.len() + 1);
        let mut rotations = Vec::with_capacity(self.links.len() + 1);
        let mut f = *root;
        let mut r = root.orientation.to_rotation_matrix().into_inner();
        for link in &self.links {
            frames.push(f);
            rotations.push(r);
            let (next, rn) = link.tip_frame(&f, &r, &q[link.offset..], &qd[link.offset..], &qdd[link.offset..]);
            f = next;
            r = rn;
        }
        frames.push(f);
        rotations.push(r);
        ChainKinematics { frames, rotations }
    }

    /// Residual of the chain's equations of motion (see the module documentation) into `out`
    /// (length [`Self::n_coordinates`]); returns the load the chain applies to its root support
    /// (earth frame, about the root frame origin). `gravity` is the gravity acceleration vector
    /// (earth frame); `loads` are applied point loads.
    #[allow(clippy::too_many_arguments)]
    pub fn residual(
        &self,
        root: &RigidMotion,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        loads: &[NodeLoad],
        out: &mut [f64],
    ) -> Loads {
        let kin = self.kinematics(root, q, qd, qdd);
        let mut beyond = Loads { force: Vector3::zeros(), moment: Vector3::zeros() };
        for (k, link) in self.links.iter().enumerate().rev() {
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let o = link.offset;
            let (qk, qdk, qddk) = (
                DVector::from_column_slice(&q[o..o + link.n]),
                DVector::from_column_slice(&qd[o..o + link.n]),
                DVector::from_column_slice(&qdd[o..o + link.n]),
            );
            let mut res = &link.stiffness * &qk + &link.damping * &qdk;
            let omega_b = r.transpose() * f.angular_velocity;
            let alpha_b = r.transpose() * f.angular_acceleration;
            let accel_b = r.transpose() * (f.acceleration - gravity);
            let mut force_b = Vector3::zeros();
            let mut moment_b = Vector3::zeros();
            for p in &link.points {
                let x = p.rest + v3(&(&p.translation * &qk));
                let xd = v3(&(&p.translation * &qdk));
                let xdd = v3(&(&p.translation * &qddk));
                // acceleration (minus gravity) in the link frame
                let a = accel_b + alpha_b.cross(&x) + omega_b.cross(&omega_b.cross(&x))
                    + 2.0 * omega_b.cross(&xd) + xdd;
                let fg = p.mass * a;
                let thd = v3(&(&p.rotation * &qdk));
                let thdd = v3(&(&p.rotation * &qddk));
                // Gyrostat: the section's own equation has no velocity-product term (T does
                // not depend on theta); the frame's moment has omega_k x (J w).
                let spin = p.inertia * (alpha_b + thdd);
                let hg = spin + omega_b.cross(&(p.inertia * (omega_b + thd)));
                res += p.translation.transpose() * DVector::from_column_slice(fg.as_slice())
                    + p.rotation.transpose() * DVector::from_column_slice(spin.as_slice());
                force_b += fg;
                moment_b += x.cross(&fg) + hg;
            }
            for l in loads.iter().filter(|l| l.link == k) {
                let rows = NODE_DOFS * l.node;
                let tr = link.recovery.rows(rows, 3);
                let rot = link.recovery.rows(rows + 3, 3);
                let x = link.node_rest[l.node] + v3(&(tr * &qk));
                let fb = r.transpose() * l.loads.force;
                let mb = r.transpose() * l.loads.moment;
                res -= tr.transpose() * DVector::from_column_slice(fb.as_slice())
                    + rot.transpose() * DVector::from_column_slice(mb.as_slice());
                force_b -= fb;
                moment_b -= x.cross(&fb) + mb;
            }
            // what lies beyond the tip, moved into this frame
            let fb = r.transpose() * beyond.force;
            let mb = r.transpose() * beyond.moment;
            let tip = link.tip_rest + Vector3::new(qk[0], qk[1], qk[2]);
            let hmap = angular_velocity_map(&Vector3::new(qk[3], qk[4], qk[5]));
            let mt = hmap.transpose() * mb;
            for i in 0..3 {
                res[i] += fb[i];
                res[3 + i] += mt[i];
            }
            force_b += fb;
            moment_b += mb + tip.cross(&fb);
            out[o..o + link.n].copy_from_slice(res.as_slice());
            beyond = Loads { force: r * force_b, moment: r * moment_b };
        }
        beyond
    }

    /// Kinetic energy (J) of the chain.
    pub fn kinetic_energy(&self, root: &RigidMotion, q: &[f64], qd: &[f64]) -> f64 {
        let zero = vec![0.0; self.n];
        let kin = self.kinematics(root, q, qd, &zero);
        let mut t = 0.0;
        for (k, link) in self.links.iter().enumerate() {
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let (qk, qdk) = link.slices(q, qd);
            let omega_b = r.transpose() * f.angular_velocity;
            let v_b = r.transpose() * f.velocity;
            for p in &link.points {
                let x = p.rest + v3(&(&p.translation * &qk));
                let v = v_b + omega_b.cross(&x) + v3(&(&p.translation * &qdk));
                let w = omega_b + v3(&(&p.rotation * &qdk));
                t += 0.5 * p.mass * v.norm_squared() + 0.5 * w.dot(&(p.inertia * w));
            }
        }
        t
    }

    /// Potential energy (J): elastic strain energy plus the gravity potential `-m g . x`.
    pub fn potential_energy(&self, root: &RigidMotion, q: &[f64], gravity: &Vector3<f64>) -> f64 {
        let zero = vec![0.0; self.n];
        let kin = self.kinematics(root, q, &zero, &zero);
        let mut v = 0.0;
        for (k, link) in self.links.iter().enumerate() {
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let (qk, _) = link.slices(q, &zero);
            v += 0.5 * qk.dot(&(&link.stiffness * &qk));
            for p in &link.points {
                let x = f.position + r * (p.rest + v3(&(&p.translation * &qk)));
                v -= p.mass * gravity.dot(&x);
            }
        }
        v
    }

    /// Angular momentum about the earth-frame point `about` (kg m^2/s).
    pub fn angular_momentum(&self, root: &RigidMotion, q: &[f64], qd: &[f64], about: &Vector3<f64>) -> Vector3<f64> {
        let zero = vec![0.0; self.n];
        let kin = self.kinematics(root, q, qd, &zero);
        let mut h = Vector3::zeros();
        for (k, link) in self.links.iter().enumerate() {
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let (qk, qdk) = link.slices(q, qd);
            let omega_b = r.transpose() * f.angular_velocity;
            for p in &link.points {
                let x = p.rest + v3(&(&p.translation * &qk));
                let v = r * (r.transpose() * f.velocity + omega_b.cross(&x) + v3(&(&p.translation * &qdk)));
                let w = omega_b + v3(&(&p.rotation * &qdk));
                let pos = f.position + r * x;
                h += (pos - about).cross(&(p.mass * v)) + r * (p.inertia * w);
            }
        }
        h
    }

    /// Nodal displacements of every node of the member relative to its undeformed position in
    /// the root frame, and the rotation of each node's section relative to the root frame:
    /// (positions of the deformed nodes in the root frame, rotation matrices root -> node).
    pub fn deformed_nodes(&self, q: &[f64]) -> Vec<(Vector3<f64>, Matrix3<f64>)> {
        let root = RigidMotion::default();
        let zero = vec![0.0; self.n];
        let kin = self.kinematics(&root, q, &zero, &zero);
        let mut out = Vec::new();
        for (k, link) in self.links.iter().enumerate() {
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let (qk, _) = link.slices(q, &zero);
            let u = &link.recovery * &qk;
            let first = if k == 0 { 0 } else { 1 };
            for (i, x0) in link.node_rest.iter().enumerate().skip(first) {
                let d = Vector3::new(u[6 * i], u[6 * i + 1], u[6 * i + 2]);
                let th = Vector3::new(u[6 * i + 3], u[6 * i + 4], u[6 * i + 5]);
                out.push((f.position + r * (x0 + d), r * rotation_xyz(&th)));
            }
        }
        out
    }
}

fn v3(v: &DVector<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

impl ChainLink {
    fn slices(&self, q: &[f64], qd: &[f64]) -> (DVector<f64>, DVector<f64>) {
        (
            DVector::from_column_slice(&q[self.offset..self.offset + self.n]),
            DVector::from_column_slice(&qd[self.offset..self.offset + self.n]),
        )
    }

    /// The tip frame's motion from this link's frame motion and coordinates (slices starting at
    /// this link's first coordinate).
    fn tip_frame(
        &self,
        f: &RigidMotion,
        r: &Matrix3<f64>,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> (RigidMotion, Matrix3<f64>) {
        let d = r * (self.tip_rest + Vector3::new(q[0], q[1], q[2]));
        let dd = r * Vector3::new(qd[0], qd[1], qd[2]);
        let ddd = r * Vector3::new(qdd[0], qdd[1], qdd[2]);
        let th = Vector3::new(q[3], q[4], q[5]);
        let thd = Vector3::new(qd[3], qd[4], qd[5]);
        let thdd = Vector3::new(qdd[3], qdd[4], qdd[5]);
        let h = angular_velocity_map(&th);
        let w_rel = r * (h * thd);
        let w = f.angular_velocity;
        let rn = r * rotation_xyz(&th);
        let next = RigidMotion {
            position: f.position + d,
            orientation: nalgebra::UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(rn)),
            velocity: f.velocity + w.cross(&d) + dd,
            angular_velocity: w + w_rel,
            acceleration: f.acceleration
                + f.angular_acceleration.cross(&d)
                + w.cross(&w.cross(&d))
                + 2.0 * w.cross(&dd)
                + ddd,
            angular_acceleration: f.angular_acceleration
                + w.cross(&w_rel)
                + r * (h * thdd + angular_acceleration_bias(&th, &thd)),
        };
        (next, rn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beam::{BeamSection, BeamStation, ModeSelection, Supports, generalized_eigen};
    use nalgebra::{Rotation3, UnitQuaternion};

    /// A tapered member whose sections have every offset and angle, so that no coupling term of
    /// the chain is trivially zero.
    fn member() -> BeamMember {
        let section = |s: f64| BeamSection {
            mass_per_length: 300.0 * s,
            inertia_x: 20.0 * s,
            inertia_y: 4.0 * s,
            inertia_polar: 25.0 * s,
            axial_stiffness: 3.0e9 * s,
            bending_stiffness_x: 8.0e8 * s,
            bending_stiffness_y: 2.0e8 * s,
            torsional_stiffness: 1.0e8 * s,
            bend_twist_coupling_x: 0.0,
            bend_twist_coupling_y: 0.0,
            tension_centre: [0.03 * s, -0.01],
            shear_centre: [-0.02, 0.03 * s],
            mass_centre: [0.10 * s, -0.05],
            principal_bending_angle: 0.05 * s,
            principal_inertia_angle: -0.1,
            twist: 0.25 * s,
        };
        let stations = [
            BeamStation { z: 0.0, section: section(1.0) },
            BeamStation { z: 10.0, section: section(0.7) },
            BeamStation { z: 20.0, section: section(0.4) },
        ];
        BeamMember::from_stations(&stations, 4).unwrap()
    }

    fn chain(parts: usize, modes: ModeSelection) -> (BeamMember, ReducedMember, FlexibleChain) {
        let m = member();
        let r = ReducedMember::split_evenly(&m, parts, modes).unwrap();
        let c = FlexibleChain::new(&m, &r).unwrap();
        (m, r, c)
    }

    /// Mass matrix from the residual's q''-linear part; stiffness by central differences.
    fn linear_matrices(c: &FlexibleChain, root: &RigidMotion, g: &Vector3<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = c.n_coordinates();
        let zero = vec![0.0; n];
        let mut r0 = vec![0.0; n];
        c.residual(root, &zero, &zero, &zero, g, &[], &mut r0);
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        let mut r = vec![0.0; n];
        for j in 0..n {
            let mut e = zero.clone();
            e[j] = 1.0;
            c.residual(root, &zero, &zero, &e, g, &[], &mut r);
            for i in 0..n {
                m[(i, j)] = r[i] - r0[i];
            }
            let h = 1e-6;
            let mut rp = vec![0.0; n];
            let mut rm = vec![0.0; n];
            e[j] = h;
            c.residual(root, &e, &zero, &zero, g, &[], &mut rp);
            e[j] = -h;
            c.residual(root, &e, &zero, &zero, g, &[], &mut rm);
            for i in 0..n {
                k[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        (m, k)
    }

    fn frequencies(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<f64> {
        let n = m.nrows();
        let to_faer = |a: &DMatrix<f64>| Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
        let (lambda, _) = generalized_eigen(to_faer(k).as_ref(), to_faer(m).as_ref()).unwrap();
        lambda.iter().map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect()
    }

    #[test]
    fn the_chain_carries_the_member_mass() {
        let (m, _, c) = chain(3, ModeSelection::Count(2));
        assert!((c.mass() / m.beam_mass() - 1.0).abs() < 1e-13);
    }

    #[test]
    fn at_rest_without_gravity_the_chain_has_the_modes_of_the_coupled_substructures() {
        for (parts, modes) in [(1, ModeSelection::Count(3)), (4, ModeSelection::Count(1)), (8, ModeSelection::All)] {
            let (_, reduced, c) = chain(parts, modes);
            // any root pose: the linear limit does not depend on it
            let root = RigidMotion {
                position: Vector3::new(1.0, -2.0, 3.0),
                orientation: UnitQuaternion::from_euler_angles(0.4, -0.3, 1.1),
                ..Default::default()
            };
            let (m, k) = linear_matrices(&c, &root, &Vector3::zeros());
            let chain_f = frequencies(&m, &k);
            let linear = reduced.modes(Supports::CANTILEVER, 8).unwrap().frequencies_hz;
            for (i, f) in linear.iter().enumerate() {
                let err = (chain_f[i] / f - 1.0).abs();
                assert!(err < 1e-11, "{parts} parts, mode {i}: chain {} Hz, coupled {f} Hz ({err:e})", chain_f[i]);
            }
        }
    }

    /// A root moving along a parabola and turning about a fixed axis with constant angular
    /// acceleration: (motion, orientation) at time t.
    fn root_at(t: f64) -> RigidMotion {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
        let (phi, phid, phidd) = (0.2 + 0.9 * t + 0.25 * t * t, 0.9 + 0.5 * t, 0.5);
        let base = Rotation3::from_euler_angles(0.1, 0.2, -0.3);
        let rot = Rotation3::from_axis_angle(&axis, phi) * base;
        RigidMotion {
            position: Vector3::new(1.0, 2.0, 3.0) + Vector3::new(0.5, -0.2, 0.1) * t + Vector3::new(0.3, 0.4, -0.6) * (0.5 * t * t),
            orientation: UnitQuaternion::from_rotation_matrix(&rot),
            velocity: Vector3::new(0.5, -0.2, 0.1) + Vector3::new(0.3, 0.4, -0.6) * t,
            angular_velocity: axis.into_inner() * phid,
            acceleration: Vector3::new(0.3, 0.4, -0.6),
            angular_acceleration: axis.into_inner() * phidd,
        }
    }

    #[test]
    fn residual_equals_lagrange_equations_of_the_kinetic_and_potential_energy() {
        let (_, _, c) = chain(3, ModeSelection::Count(2));
        let n = c.n_coordinates();
        let g = Vector3::new(0.0, 0.0, -9.80665);
        // a large deflection state (tip rotations of 0.1-0.2 rad per link) with large rates
        let q: Vec<f64> = (0..n).map(|i| 0.15 * ((i as f64) * 1.7).sin()).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.8 * ((i as f64) * 0.9 + 0.3).cos()).collect();
        let qdd: Vec<f64> = (0..n).map(|i| 2.0 * ((i as f64) * 2.3 + 1.0).sin()).collect();
        let t0 = 0.7;
        let mut r = vec![0.0; n];
        // undamped comparison: the damping term is D q', checked separately
        let mut c0 = c.clone();
        for l in &mut c0.links {
            l.damping.fill(0.0);
        }
        c0.residual(&root_at(t0), &q, &qd, &qdd, &g, &[], &mut r);

        // p = dT/dq' (T is quadratic in q': central differences are exact up to round-off)
        let momentum = |t: f64, q: &[f64], qd: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|j| {
                    let h = 1e-3;
                    let mut a = qd.to_vec();
                    a[j] += h;
                    let tp = c0.kinetic_energy(&root_at(t), q, &a);
                    a[j] -= 2.0 * h;
                    let tm = c0.kinetic_energy(&root_at(t), q, &a);
                    (tp - tm) / (2.0 * h)
                })
                .collect()
        };
        let eps = 1e-4;
        let shift = |s: f64| -> (Vec<f64>, Vec<f64>) {
            (
                q.iter().zip(&qd).map(|(a, b)| a + s * b).collect(),
                qd.iter().zip(&qdd).map(|(a, b)| a + s * b).collect(),
            )
        };
        let (qp, qdp) = shift(eps);
        let (qm, qdm) = shift(-eps);
        let pp = momentum(t0 + eps, &qp, &qdp);
        let pm = momentum(t0 - eps, &qm, &qdm);
        let lagrangian = |q: &[f64]| c0.kinetic_energy(&root_at(t0), q, &qd) - c0.potential_energy(&root_at(t0), q, &g);
        let mut worst: f64 = 0.0;
        let scale = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for j in 0..n {
            let h = 1e-6;
            let mut a = q.clone();
            a[j] += h;
            let lp = lagrangian(&a);
            a[j] -= 2.0 * h;
            let lm = lagrangian(&a);
            let lagrange = (pp[j] - pm[j]) / (2.0 * eps) - (lp - lm) / (2.0 * h);
            worst = worst.max((lagrange - r[j]).abs() / scale);
        }
        // measured 8e-11 (finite-difference error; 7e-7 when the gyrostat term was wrong)
        assert!(worst < 1e-9, "largest difference {worst:e} of the largest residual {scale:e}");
    }

    #[test]
    fn the_root_load_is_the_resultant_of_weight_and_inertia() {
        // a member hanging still at rest under gravity: the support carries its weight
        let (m, _, c) = chain(2, ModeSelection::Count(1));
        let n = c.n_coordinates();
        let zero = vec![0.0; n];
        let g = Vector3::new(0.0, 0.0, -9.80665);
        let root = RigidMotion::default();
        let mut r = vec![0.0; n];
        let load = c.residual(&root, &zero, &zero, &zero, &g, &[], &mut r);
        // W = sum m (a - g): the support pushes up with the weight; the member loads it down.
        let weight = m.beam_mass() * 9.80665;
        assert!((load.force.z - weight).abs() < 1e-9 * weight, "{:?}", load.force);
        let _ = load;
    }
}
