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
use faer::linalg::solvers::Solve;
use fwt_core::rigid::{
    Loads, RigidMotion, angular_acceleration_bias, angular_velocity_map, rotation_xyz,
};
use nalgebra::UnitQuaternion;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use crate::beam::element::element_mass_points;
use crate::beam::{BeamError, BeamMember, NODE_DOFS, ReducedMember};

/// A mass point of a link (see the module documentation), in the link's frame.
#[derive(Clone, Debug, PartialEq)]
struct ChainMassPoint {
    mass: f64,
    inertia: Matrix3<f64>,
    rest: Vector3<f64>,
    /// Column j: (translation of the point, small rotation of the section) per unit of link
    /// coordinate j.
    columns: Vec<Vector6<f64>>,
}

impl ChainMassPoint {
    /// (translation, rotation) for link coordinates `q` (or their rates).
    fn motion(&self, q: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let mut m = Vector6::zeros();
        for (c, v) in self.columns.iter().zip(q) {
            m += c * *v;
        }
        (
            m.fixed_rows::<3>(0).into_owned(),
            m.fixed_rows::<3>(3).into_owned(),
        )
    }

    /// res_j += (force, moment) . column j: the generalized force of a load on the point.
    fn add_generalized(&self, force: &Vector3<f64>, moment: &Vector3<f64>, res: &mut [f64]) {
        let w = Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        for (c, r) in self.columns.iter().zip(res.iter_mut()) {
            *r += c.dot(&w);
        }
    }
}

/// One substructure of the chain in its floating frame.
#[derive(Clone, Debug, PartialEq)]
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
#[derive(Clone, Debug, Default)]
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
#[derive(Clone, Debug, PartialEq)]
pub struct FlexibleChain {
    pub links: Vec<ChainLink>,
    n: usize,
}

fn faer_to_nalgebra(
    a: &Mat<f64>,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| {
        a[(rows.start + i, cols.start + j)]
    })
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
            let own = &elements[sub.first_node..sub.last_node];
            for (i, (length, a, b)) in own.iter().enumerate() {
                let element_dofs = recovery.rows(NODE_DOFS * i, 2 * NODE_DOFS);
                let node_start = sub.node_positions[i] - origin;
                for p in element_mass_points(*length, a, b) {
                    let map = DMatrix::from_fn(6, 12, |i, j| p.motion_map[(i, j)]) * element_dofs;
                    points.push(ChainMassPoint {
                        mass: p.mass,
                        inertia: p.inertia,
                        rest: node_start + p.position,
                        columns: (0..n)
                            .map(|j| Vector6::from_fn(|i, _| map[(i, j)]))
                            .collect(),
                    });
                }
            }
            if points.iter().any(|p| !(p.mass.is_finite() && p.mass > 0.0)) {
                return Err(BeamError::invalid(
                    "flexible chain",
                    "a mass point has no positive mass",
                ));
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

    /// Floating-frame stiffness of link `k` (its coordinates).
    pub fn link_stiffness(&self, k: usize) -> &DMatrix<f64> {
        &self.links[k].stiffness
    }

    /// Total mass of the mass points (kg): the member's mass.
    pub fn mass(&self) -> f64 {
        self.links
            .iter()
            .flat_map(|l| &l.points)
            .map(|p| p.mass)
            .sum()
    }

    /// Motion of the link frames and of the tip frame from the root motion and the coordinates
    /// `q`, rates `qd` and accelerations `qdd`.
    pub fn kinematics(
        &self,
        root: &RigidMotion,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> ChainKinematics {
        let mut frames = Vec::with_capacity(self.links.len() + 1);
        let mut rotations = Vec::with_capacity(self.links.len() + 1);
        let mut f = *root;
        let mut r = root.orientation.to_rotation_matrix().into_inner();
        for link in &self.links {
            frames.push(f);
            rotations.push(r);
            let (next, rn) = link.tip_frame(
                &f,
                &r,
                &q[link.offset..],
                &qd[link.offset..],
                &qdd[link.offset..],
            );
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
        self.residual_with_kinematics(&kin, q, qd, qdd, gravity, loads, out)
    }

    /// [`FlexibleChain::residual`] with the kinematics of the same state already computed.
    #[allow(clippy::too_many_arguments)]
    pub fn residual_with_kinematics(
        &self,
        kin: &ChainKinematics,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        loads: &[NodeLoad],
        out: &mut [f64],
    ) -> Loads {
        let mut beyond = Loads {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
        };
        for (k, link) in self.links.iter().enumerate().rev() {
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let o = link.offset;
            let (qk, qdk, qddk) = (&q[o..o + link.n], &qd[o..o + link.n], &qdd[o..o + link.n]);
            let res = &mut out[o..o + link.n];
            for (i, r) in res.iter_mut().enumerate() {
                *r = (0..link.n)
                    .map(|j| link.stiffness[(i, j)] * qk[j] + link.damping[(i, j)] * qdk[j])
                    .sum();
            }
            let omega_b = r.transpose() * f.angular_velocity;
            let alpha_b = r.transpose() * f.angular_acceleration;
            let accel_b = r.transpose() * (f.acceleration - gravity);
            let mut force_b = Vector3::zeros();
            let mut moment_b = Vector3::zeros();
            for p in &link.points {
                let (u, _) = p.motion(qk);
                let (xd, thd) = p.motion(qdk);
                let (xdd, thdd) = p.motion(qddk);
                let x = p.rest + u;
                // acceleration (minus gravity) in the link frame
                let a = accel_b
                    + alpha_b.cross(&x)
                    + omega_b.cross(&omega_b.cross(&x))
                    + 2.0 * omega_b.cross(&xd)
                    + xdd;
                let fg = p.mass * a;
                // Gyrostat: the section's own equation has no velocity-product term (T does
                // not depend on theta); the frame's moment has omega_k x (J w).
                let spin = p.inertia * (alpha_b + thdd);
                let hg = spin + omega_b.cross(&(p.inertia * (omega_b + thd)));
                p.add_generalized(&fg, &spin, res);
                force_b += fg;
                moment_b += x.cross(&fg) + hg;
            }
            for l in loads.iter().filter(|l| l.link == k) {
                let rows = NODE_DOFS * l.node;
                let tr = link.recovery.rows(rows, 3);
                let rot = link.recovery.rows(rows + 3, 3);
                let qv = DVector::from_column_slice(qk);
                let x = link.node_rest[l.node] + v3(&(tr * &qv));
                let fb = r.transpose() * l.loads.force;
                let mb = r.transpose() * l.loads.moment;
                let g = tr.transpose() * DVector::from_column_slice(fb.as_slice())
                    + rot.transpose() * DVector::from_column_slice(mb.as_slice());
                for (ri, gi) in res.iter_mut().zip(g.iter()) {
                    *ri -= gi;
                }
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
            beyond = Loads {
                force: r * force_b,
                moment: r * moment_b,
            };
        }
        beyond
    }

    /// Quasi-static deflection for a root moving as `root` (its velocity and acceleration
    /// included: centrifugal, Coriolis-free since the deflection is at rest relative to the
    /// root), under `gravity` and `loads`: Newton on `r(q, 0, 0) = 0` with a finite-difference
    /// tangent, from `q = 0`. `scales` are the coordinates' typical magnitudes (finite-difference
    /// steps are 1e-6 of them); converged when every residual is below 1e-10 of the elastic force
    /// of that magnitude (`K_jj scale_j`) or the largest scaled increment below 1e-12.
    pub fn static_deflection(
        &self,
        root: &RigidMotion,
        gravity: &Vector3<f64>,
        loads: &[NodeLoad],
        scales: &[f64],
    ) -> Result<Vec<f64>, BeamError> {
        let n = self.n;
        if scales.len() != n || scales.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(BeamError::invalid(
                "static deflection",
                "one positive scale per coordinate",
            ));
        }
        let force_scale: Vec<f64> = self
            .links
            .iter()
            .flat_map(|l| (0..l.n).map(move |j| l.stiffness[(j, j)].abs()))
            .zip(scales)
            .map(|(k, s)| (k * s).max(1e-30))
            .collect();
        let zero = vec![0.0; n];
        let mut q = vec![0.0; n];
        let mut r = vec![0.0; n];
        let mut rp = vec![0.0; n];
        for _ in 0..50 {
            self.residual(root, &q, &zero, &zero, gravity, loads, &mut r);
            let worst = r
                .iter()
                .zip(&force_scale)
                .map(|(v, f)| (v / f).abs())
                .fold(0.0, f64::max);
            if worst < 1e-10 {
                return Ok(q);
            }
            let mut k = Mat::<f64>::zeros(n, n);
            for j in 0..n {
                let h = 1e-6 * scales[j];
                let mut qp = q.clone();
                qp[j] += h;
                self.residual(root, &qp, &zero, &zero, gravity, loads, &mut rp);
                for i in 0..n {
                    k[(i, j)] = (rp[i] - r[i]) / h;
                }
            }
            let rhs = Mat::from_fn(n, 1, |i, _| -r[i]);
            let dq = k.partial_piv_lu().solve(&rhs);
            let mut step: f64 = 0.0;
            for i in 0..n {
                if !dq[(i, 0)].is_finite() {
                    return Err(BeamError::numerical(
                        "static deflection",
                        "singular tangent",
                    ));
                }
                q[i] += dq[(i, 0)];
                step = step.max((dq[(i, 0)] / scales[i]).abs());
            }
            if step < 1e-12 {
                return Ok(q);
            }
        }
        Err(BeamError::numerical(
            "static deflection",
            "Newton did not converge in 50 iterations",
        ))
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
                let x = p.rest + p.motion(qk.as_slice()).0;
                let (ud, thd) = p.motion(qdk.as_slice());
                let v = v_b + omega_b.cross(&x) + ud;
                let w = omega_b + thd;
                t += 0.5 * p.mass * v.norm_squared() + 0.5 * w.dot(&(p.inertia * w));
            }
        }
        t
    }

    /// Elastic strain energy `sum_k 1/2 q_k^T K_k q_k` (J), the part of
    /// [`Self::potential_energy`] without gravity.
    pub fn strain_energy(&self, q: &[f64]) -> f64 {
        let zero = vec![0.0; self.n];
        self.links
            .iter()
            .map(|link| {
                let (qk, _) = link.slices(q, &zero);
                0.5 * qk.dot(&(&link.stiffness * &qk))
            })
            .sum()
    }

    /// Power dissipated by the structural damping, `-sum_k q_k'^T D_k q_k'` (W, <= 0).
    pub fn damping_power(&self, q: &[f64], qd: &[f64]) -> f64 {
        -self
            .links
            .iter()
            .map(|link| {
                let (_, qdk) = link.slices(q, qd);
                qdk.dot(&(&link.damping * &qdk))
            })
            .sum::<f64>()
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
                let x = f.position + r * (p.rest + p.motion(qk.as_slice()).0);
                v -= p.mass * gravity.dot(&x);
            }
        }
        v
    }

    /// Angular momentum about the earth-frame point `about` (kg m^2/s).
    pub fn angular_momentum(
        &self,
        root: &RigidMotion,
        q: &[f64],
        qd: &[f64],
        about: &Vector3<f64>,
    ) -> Vector3<f64> {
        let zero = vec![0.0; self.n];
        let kin = self.kinematics(root, q, qd, &zero);
        let mut h = Vector3::zeros();
        for (k, link) in self.links.iter().enumerate() {
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let (qk, qdk) = link.slices(q, qd);
            let omega_b = r.transpose() * f.angular_velocity;
            for p in &link.points {
                let x = p.rest + p.motion(qk.as_slice()).0;
                let (ud, thd) = p.motion(qdk.as_slice());
                let v = r * (r.transpose() * f.velocity + omega_b.cross(&x) + ud);
                let w = omega_b + thd;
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

/// A point of the deformed member at a span position (e.g. an aerodynamic section): which link
/// carries it, where it is at rest in that link's frame, and how it moves with the link's
/// coordinates (the element's Hermite interpolation of the nodal DoFs).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainPoint {
    pub link: usize,
    rest: Vector3<f64>,
    columns: Vec<Vector6<f64>>,
}

impl FlexibleChain {
    /// The point of the reference axis at `span` (m from the member root along z).
    pub fn point_at(&self, span: f64) -> Result<ChainPoint, BeamError> {
        let mut origin_z = 0.0;
        for (k, link) in self.links.iter().enumerate() {
            let z: Vec<f64> = link.node_rest.iter().map(|p| p.z + origin_z).collect();
            let last = k + 1 == self.links.len();
            if span >= z[0] - 1e-9 && (span <= z[z.len() - 1] + 1e-9 || last) {
                if span > z[z.len() - 1] + 1e-9 {
                    break;
                }
                let e = (0..z.len() - 1)
                    .find(|&i| span <= z[i + 1] + 1e-12)
                    .unwrap_or(z.len() - 2);
                let le = z[e + 1] - z[e];
                let xi = ((span - z[e]) / le).clamp(0.0, 1.0);
                let n = crate::beam::element::shape_matrix(xi, le);
                let dofs = link.recovery.rows(NODE_DOFS * e, 2 * NODE_DOFS);
                let map = DMatrix::from_fn(6, 12, |i, j| n[(i, j)]) * dofs;
                return Ok(ChainPoint {
                    link: k,
                    rest: Vector3::new(0.0, 0.0, span - origin_z),
                    columns: (0..link.n)
                        .map(|j| Vector6::from_fn(|i, _| map[(i, j)]))
                        .collect(),
                });
            }
            origin_z += link.tip_rest.z;
        }
        Err(BeamError::invalid(
            "chain point",
            format!("span {span} m is outside the member (0..{origin_z} m)"),
        ))
    }

    /// Motion of a point (position, orientation of its section frame = link frame turned by the
    /// section's small rotation, velocities, accelerations) from the chain's kinematics.
    pub fn point_motion(
        &self,
        kin: &ChainKinematics,
        point: &ChainPoint,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> (RigidMotion, Matrix3<f64>) {
        let link = &self.links[point.link];
        let o = link.offset;
        let motion = |v: &[f64]| {
            let mut m = Vector6::zeros();
            for (c, x) in point.columns.iter().zip(v) {
                m += c * *x;
            }
            (
                m.fixed_rows::<3>(0).into_owned(),
                m.fixed_rows::<3>(3).into_owned(),
            )
        };
        let (u, th) = motion(&q[o..o + link.n]);
        let (ud, thd) = motion(&qd[o..o + link.n]);
        let (udd, thdd) = motion(&qdd[o..o + link.n]);
        let (f, r) = (&kin.frames[point.link], &kin.rotations[point.link]);
        let x = r * (point.rest + u);
        let (xd, xdd) = (r * ud, r * udd);
        let (w, a) = (f.angular_velocity, f.angular_acceleration);
        let rot = r * rotation_xyz(&th);
        let w_rel = r * thd;
        (
            RigidMotion {
                position: f.position + x,
                orientation: UnitQuaternion::from_rotation_matrix(
                    &nalgebra::Rotation3::from_matrix_unchecked(rot),
                ),
                velocity: f.velocity + w.cross(&x) + xd,
                angular_velocity: w + w_rel,
                acceleration: f.acceleration
                    + a.cross(&x)
                    + w.cross(&w.cross(&x))
                    + 2.0 * w.cross(&xd)
                    + xdd,
                angular_acceleration: a + w.cross(&w_rel) + r * thdd,
            },
            rot,
        )
    }

    /// Adds to `out` the generalized forces of point loads (earth-frame force and moment at each
    /// point's current position), with the sign of the residual (`-` work), and returns their
    /// resultant about the root frame origin: the virtual work of a load through the point's
    /// own kinematics, plus its transmission to the upstream frames.
    pub fn add_point_loads(
        &self,
        kin: &ChainKinematics,
        q: &[f64],
        points: &[(&ChainPoint, Loads)],
        out: &mut [f64],
    ) -> Loads {
        let root = kin.frames[0].position;
        let mut total = Loads::default();
        for (p, l) in points {
            let k = p.link;
            let (f, r) = (&kin.frames[k], &kin.rotations[k]);
            let link = &self.links[k];
            let o = link.offset;
            let mut u = Vector3::zeros();
            for (c, x) in p.columns.iter().zip(&q[o..o + link.n]) {
                u += c.fixed_rows::<3>(0) * *x;
            }
            let x_link = p.rest + u;
            let (fb, mb) = (r.transpose() * l.force, r.transpose() * l.moment);
            // the point's own coordinates
            let w = Vector6::new(fb.x, fb.y, fb.z, mb.x, mb.y, mb.z);
            for (c, res) in p.columns.iter().zip(out[o..o + link.n].iter_mut()) {
                *res -= c.dot(&w);
            }
            // upstream links: the load moved to each frame, through its tip coordinates
            let pos = f.position + r * x_link;
            for j in (0..k).rev() {
                let lj = &self.links[j];
                let (fj, rj) = (&kin.frames[j + 1], &kin.rotations[j]);
                let at_tip = l.shifted(&pos, &fj.position);
                let fb = rj.transpose() * at_tip.force;
                let mb = rj.transpose() * at_tip.moment;
                let qj = &q[lj.offset..lj.offset + lj.n];
                let h = angular_velocity_map(&Vector3::new(qj[3], qj[4], qj[5]));
                let mt = h.transpose() * mb;
                for i in 0..3 {
                    out[lj.offset + i] -= fb[i];
                    out[lj.offset + 3 + i] -= mt[i];
                }
            }
            let at_root = l.shifted(&pos, &root);
            total.force += at_root.force;
            total.moment += at_root.moment;
        }
        total
    }
}

/// The last residual pass of a chain, reused while the state and the inputs it depended on are
/// unchanged (the coordinator evaluates outputs and dynamics at the same state).
#[derive(Clone, Debug, Default)]
pub(crate) struct ResidualCache {
    key: Vec<f64>,
    pub residual: Vec<f64>,
    pub reaction: Loads,
    /// The chain's kinematics at that state (for outputs at the same state).
    pub kinematics: ChainKinematics,
    valid: bool,
}

impl ResidualCache {
    /// The residual and root reaction of `chain` at (`q`, `qd`, `qdd`), `inputs` being every
    /// input value the pass depends on (root motion, applied loads); `None` if non-finite.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &mut self,
        chain: &FlexibleChain,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        inputs: &[f64],
        root: &RigidMotion,
        gravity: &Vector3<f64>,
        loads: &[NodeLoad],
    ) -> Option<&Self> {
        let n = q.len();
        let same = self.valid
            && self.key.len() == 3 * n + inputs.len()
            && self.key[..n] == *q
            && self.key[n..2 * n] == *qd
            && self.key[2 * n..3 * n] == *qdd
            && self.key[3 * n..] == *inputs;
        if !same {
            self.residual.resize(chain.n_coordinates(), 0.0);
            self.kinematics = chain.kinematics(root, q, qd, qdd);
            self.reaction = chain.residual_with_kinematics(
                &self.kinematics,
                q,
                qd,
                qdd,
                gravity,
                loads,
                &mut self.residual,
            );
            self.key.clear();
            for part in [q, qd, qdd, inputs] {
                self.key.extend_from_slice(part);
            }
            self.valid = self.residual.iter().all(|v| v.is_finite());
            if !self.valid {
                return None;
            }
        }
        Some(self)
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
            orientation: nalgebra::UnitQuaternion::from_rotation_matrix(
                &nalgebra::Rotation3::from_matrix_unchecked(rn),
            ),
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
            shear_stiffness: [4.0e8 * s, 6.0e8 * s],
            principal_bending_angle: 0.05 * s,
            principal_inertia_angle: -0.1,
            twist: 0.25 * s,
        };
        let stations = [
            BeamStation {
                z: 0.0,
                section: section(1.0),
            },
            BeamStation {
                z: 10.0,
                section: section(0.7),
            },
            BeamStation {
                z: 20.0,
                section: section(0.4),
            },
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
    fn linear_matrices(
        c: &FlexibleChain,
        root: &RigidMotion,
        g: &Vector3<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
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
        lambda
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }

    #[test]
    fn the_chain_carries_the_member_mass() {
        let (m, _, c) = chain(3, ModeSelection::Count(2));
        assert!((c.mass() / m.beam_mass() - 1.0).abs() < 1e-13);
    }

    #[test]
    fn at_rest_without_gravity_the_chain_has_the_modes_of_the_coupled_substructures() {
        for (parts, modes) in [
            (1, ModeSelection::Count(3)),
            (4, ModeSelection::Count(1)),
            (8, ModeSelection::All),
        ] {
            let (_, reduced, c) = chain(parts, modes);
            // any root pose: the linear limit does not depend on it
            let root = RigidMotion {
                position: Vector3::new(1.0, -2.0, 3.0),
                orientation: UnitQuaternion::from_euler_angles(0.4, -0.3, 1.1),
                ..Default::default()
            };
            let (m, k) = linear_matrices(&c, &root, &Vector3::zeros());
            let chain_f = frequencies(&m, &k);
            let linear = reduced
                .modes(Supports::CANTILEVER, 8)
                .unwrap()
                .frequencies_hz;
            for (i, f) in linear.iter().enumerate() {
                let err = (chain_f[i] / f - 1.0).abs();
                assert!(
                    err < 1e-11,
                    "{parts} parts, mode {i}: chain {} Hz, coupled {f} Hz ({err:e})",
                    chain_f[i]
                );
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
            position: Vector3::new(1.0, 2.0, 3.0)
                + Vector3::new(0.5, -0.2, 0.1) * t
                + Vector3::new(0.3, 0.4, -0.6) * (0.5 * t * t),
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
        let qd: Vec<f64> = (0..n)
            .map(|i| 0.8 * ((i as f64) * 0.9 + 0.3).cos())
            .collect();
        let qdd: Vec<f64> = (0..n)
            .map(|i| 2.0 * ((i as f64) * 2.3 + 1.0).sin())
            .collect();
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
        let lagrangian = |q: &[f64]| {
            c0.kinetic_energy(&root_at(t0), q, &qd) - c0.potential_energy(&root_at(t0), q, &g)
        };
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
        assert!(
            worst < 1e-9,
            "largest difference {worst:e} of the largest residual {scale:e}"
        );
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
        assert!(
            (load.force.z - weight).abs() < 1e-9 * weight,
            "{:?}",
            load.force
        );
        let _ = load;
    }

    /// Tip deflection of a uniform cantilever spinning at `spin` about an axis through the hub
    /// centre, perpendicular to it, under a uniform load `q` along the spin axis (flapwise: no
    /// centrifugal softening), from an independent Ritz solution of
    /// `EI w'''' - (T w')' = q`, `T(x) = m spin^2 (R (L - x) + (L^2 - x^2) / 2)`,
    /// `w = sum a_k (x / L)^(k + 2)`.
    fn ritz_spinning_tip(ei: f64, m: f64, length: f64, hub: f64, spin: f64, q: f64) -> f64 {
        let terms = 12;
        let mut k = DMatrix::<f64>::zeros(terms, terms);
        let mut f = DVector::<f64>::zeros(terms);
        let gauss = [
            (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
            (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
            (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
            (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
        ];
        let panels = 40;
        let h = length / panels as f64;
        for p in 0..panels {
            for (xi, w) in gauss {
                let x = (p as f64 + xi) * h;
                let wt = w * h;
                let tension =
                    m * spin * spin * (hub * (length - x) + 0.5 * (length * length - x * x));
                let xs = x / length;
                let power = |i: usize| (i + 2) as f64;
                let v: Vec<f64> = (0..terms).map(|i| xs.powi(i as i32 + 2)).collect();
                let d1: Vec<f64> = (0..terms)
                    .map(|i| power(i) * xs.powi(i as i32 + 1) / length)
                    .collect();
                let d2: Vec<f64> = (0..terms)
                    .map(|i| power(i) * (power(i) - 1.0) * xs.powi(i as i32) / (length * length))
                    .collect();
                for i in 0..terms {
                    f[i] += q * v[i] * wt;
                    for j in 0..terms {
                        k[(i, j)] += (ei * d2[i] * d2[j] + tension * d1[i] * d1[j]) * wt;
                    }
                }
            }
        }
        let a = k.lu().solve(&f).unwrap();
        a.iter().sum()
    }

    #[test]
    fn centrifugal_stiffening_emerges_from_the_chain_and_converges_to_the_rotating_beam() {
        // Uniform blade-like beam, flap along the spin axis (gravity as the flapwise load).
        let (length, m, ei, hub, spin, g) = (30.0, 200.0, 2.0e8, 2.0, 1.5, 9.80665);
        let section = BeamSection {
            inertia_polar: 10.0,
            ..BeamSection::centred(m, 5.0, 5.0, 4.0e10, 5.0 * ei, ei, 1.0e9)
        };
        let member = BeamMember::uniform(length, section, 32).unwrap();
        // root on the X axis at the hub radius, member z along X, member x (flap) along Z
        let r0 = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
        let omega = Vector3::new(0.0, 0.0, spin);
        let p0 = Vector3::new(hub, 0.0, 0.0);
        let root = RigidMotion {
            position: p0,
            orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                r0,
            )),
            velocity: omega.cross(&p0),
            angular_velocity: omega,
            acceleration: omega.cross(&omega.cross(&p0)),
            angular_acceleration: Vector3::zeros(),
        };
        let gravity = Vector3::new(0.0, 0.0, -g);
        let exact = ritz_spinning_tip(ei, m, length, hub, spin, -m * g);
        let still = ritz_spinning_tip(ei, m, length, hub, 0.0, -m * g);
        let mut errors = Vec::new();
        for parts in [1, 2, 4, 8, 16, 32] {
            let reduced =
                ReducedMember::split_evenly(&member, parts, ModeSelection::Count(4)).unwrap();
            let c = FlexibleChain::new(&member, &reduced).unwrap();
            let scales = vec![1e-2; c.n_coordinates()];
            let q = c.static_deflection(&root, &gravity, &[], &scales).unwrap();
            let tip = c.deformed_nodes(&q).last().unwrap().0; // root frame: x is flapwise
            println!(
                "{parts:2} substructures: tip flap {:.6} m, rotating beam {exact:.6} m ({:+.2e}), non-rotating {still:.6} m",
                tip.x,
                tip.x / exact - 1.0
            );
            errors.push((tip.x / exact - 1.0).abs());
        }
        // Measured: 1.9e-1 (one substructure: exactly the non-rotating deflection, the chain
        // being linear in its frame), 7.3e-2, 1.7e-2, 3.8e-3, 5.6e-4, 2.4e-4 (second order in
        // the substructure length); the rotating tip deflects 16 % less than the still one.
        assert!(
            errors.windows(2).all(|w| w[1] < w[0]),
            "no convergence: {errors:?}"
        );
        assert!(exact / still < 0.9, "{exact} vs {still}");
        assert!(errors[0] > 0.15);
        assert!(errors[3] < 1e-2 && errors[5] < 1e-3, "{errors:?}");
    }

    #[test]
    fn a_point_load_at_a_node_equals_the_node_load_and_moves_the_root_reaction() {
        let (_, _, c) = chain(3, ModeSelection::Count(2));
        let n = c.n_coordinates();
        let q: Vec<f64> = (0..n).map(|i| 0.05 * ((i as f64) * 1.3).sin()).collect();
        let zero = vec![0.0; n];
        let root = root_at(0.3);
        let g = Vector3::new(0.0, 0.0, -9.81);
        let load = Loads {
            force: Vector3::new(1.0e3, -2.0e3, 5.0e2),
            moment: Vector3::new(3.0e2, 1.0e2, -4.0e2),
        };
        // node 2 of link 1 sits at z = 10 m + 2 elements of 2.5 m... find it from the rest data
        let z_node = c.links[0].tip_rest.z + c.links[1].node_rest[2].z;
        let point = c.point_at(z_node).unwrap();
        let mut with = vec![0.0; n];
        let r_with = c.residual(
            &root,
            &q,
            &zero,
            &zero,
            &g,
            &[NodeLoad {
                link: 1,
                node: 2,
                loads: load,
            }],
            &mut with,
        );
        let mut without = vec![0.0; n];
        let r_without = c.residual(&root, &q, &zero, &zero, &g, &[], &mut without);
        let kin = c.kinematics(&root, &q, &zero, &zero);
        let mut added = without.clone();
        let total = c.add_point_loads(&kin, &q, &[(&point, load)], &mut added);
        let scale = with.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let worst = with
            .iter()
            .zip(&added)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9 * scale, "{worst:e} of {scale:e}");
        let df = (r_without.force - total.force - r_with.force).norm();
        let dm = (r_without.moment - total.moment - r_with.moment).norm();
        assert!(df < 1e-6 && dm < 1e-5, "{df:e} {dm:e}");
        // a section's motion at a node is the node's
        let (m, _) = c.point_motion(&kin, &point, &q, &zero, &zero);
        let nodes = c.deformed_nodes(&q);
        let rr = root.orientation.to_rotation_matrix().into_inner();
        let node_pos = root.position + rr * nodes[c.links[0].node_rest.len() - 1 + 2].0;
        assert!(
            (m.position - node_pos).norm() < 1e-9,
            "{:?} vs {:?}",
            m.position,
            node_pos
        );
    }
}
