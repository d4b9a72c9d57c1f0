//! A straight member (blade or tower) meshed from stations, its assembled finite-element
//! matrices, supports, modes and static deflections.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Side};
use nalgebra::{Matrix6, Vector3};

use crate::beam::BeamError;
use crate::beam::element::{consistent_loads, element_matrices};
use crate::beam::section::{BeamSection, BeamStation, StiffnessDamping};
use crate::mass::MassProperties;

/// DoFs per node: (u, v, w, theta_x, theta_y, theta_z) in the member frame.
pub const NODE_DOFS: usize = 6;

/// Condition of one end of a member.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndCondition {
    /// All six DoFs of the end node fixed.
    Clamped,
    /// No constraint.
    Free,
}

/// Conditions at the first (root/base, z = 0) and last (tip/top) node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Supports {
    pub root: EndCondition,
    pub tip: EndCondition,
}

impl Supports {
    /// Clamped root, free tip.
    pub const CANTILEVER: Supports = Supports {
        root: EndCondition::Clamped,
        tip: EndCondition::Free,
    };
    /// Nothing fixed.
    pub const FREE: Supports = Supports {
        root: EndCondition::Free,
        tip: EndCondition::Free,
    };
}

/// Assembled mass, stiffness and damping matrices (Eq. 2.21), symmetric.
#[derive(Clone, Debug)]
pub struct FeMatrices {
    pub mass: Mat<f64>,
    pub stiffness: Mat<f64>,
    pub damping: Mat<f64>,
}

/// Natural modes: frequencies ascending, mass-normalised shapes over all DoFs of the model
/// (zeros on fixed DoFs), one column per mode.
#[derive(Clone, Debug)]
pub struct Modes {
    pub frequencies_hz: Vec<f64>,
    pub shapes: Mat<f64>,
}

#[derive(Clone, Debug)]
struct Element {
    first_node: usize,
    length: f64,
    start: BeamSection,
    end: BeamSection,
}

/// A straight beam member along its z axis: nodes at `z` positions, 2-node elements between
/// consecutive nodes, optional rigid bodies attached to nodes (e.g. the rotor-nacelle assembly
/// on a tower top, for checking the member on its own).
#[derive(Clone, Debug)]
pub struct BeamMember {
    node_z: Vec<f64>,
    elements: Vec<Element>,
    damping: StiffnessDamping,
    attached: Vec<(usize, Matrix6<f64>)>,
}

impl BeamMember {
    /// Elements between consecutive stations, each interval divided into
    /// `elements_per_interval` elements whose end sections are interpolated linearly.
    pub fn from_stations(
        stations: &[BeamStation],
        elements_per_interval: usize,
    ) -> Result<Self, BeamError> {
        if stations.len() < 2 {
            return Err(BeamError::invalid(
                "stations",
                format!("need at least 2 stations, got {}", stations.len()),
            ));
        }
        if elements_per_interval == 0 {
            return Err(BeamError::invalid(
                "elements_per_interval",
                "must be at least 1",
            ));
        }
        for (i, s) in stations.iter().enumerate() {
            if !s.z.is_finite() {
                return Err(BeamError::invalid(
                    &format!("stations[{i}].z"),
                    "must be finite",
                ));
            }
            if i > 0 && s.z <= stations[i - 1].z {
                return Err(BeamError::invalid(
                    &format!("stations[{i}].z"),
                    format!(
                        "must increase along the member ({} after {})",
                        s.z,
                        stations[i - 1].z
                    ),
                ));
            }
            s.section.validate(&format!("stations[{i}]"))?;
        }
        let mut node_z = vec![stations[0].z];
        let mut elements = Vec::new();
        for pair in stations.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let n = elements_per_interval;
            for k in 0..n {
                let (t0, t1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
                let z1 = a.z + (b.z - a.z) * t1;
                elements.push(Element {
                    first_node: node_z.len() - 1,
                    length: (b.z - a.z) / n as f64,
                    start: a.section.lerp(&b.section, t0),
                    end: a.section.lerp(&b.section, t1),
                });
                node_z.push(z1);
            }
        }
        Ok(BeamMember {
            node_z,
            elements,
            damping: StiffnessDamping::default(),
            attached: Vec::new(),
        })
    }

    /// A uniform member of `length` from z = 0 with `elements` equal elements.
    pub fn uniform(length: f64, section: BeamSection, elements: usize) -> Result<Self, BeamError> {
        if !(length.is_finite() && length > 0.0) {
            return Err(BeamError::invalid(
                "length",
                format!("must be positive, got {length}"),
            ));
        }
        let stations = [
            BeamStation { z: 0.0, section },
            BeamStation { z: length, section },
        ];
        Self::from_stations(&stations, elements)
    }

    /// Sets the stiffness-proportional damping coefficients (Eq. 2.20) for all elements.
    pub fn with_damping(mut self, damping: StiffnessDamping) -> Self {
        self.damping = damping;
        self
    }

    /// Attaches a rigid body to `node` (its 6 x 6 mass matrix about the node, member frame); used
    /// only by [`BeamMember::assemble`], not by the Craig-Bampton substructures (the multibody
    /// model carries such bodies itself).
    pub fn attach_rigid_body(&mut self, node: usize, mass: Matrix6<f64>) -> Result<(), BeamError> {
        if node >= self.node_z.len() {
            return Err(BeamError::invalid(
                "attach_rigid_body.node",
                format!("node {node} does not exist ({} nodes)", self.node_z.len()),
            ));
        }
        if mass.iter().any(|v| !v.is_finite()) {
            return Err(BeamError::invalid(
                "attach_rigid_body.mass",
                "must be finite",
            ));
        }
        self.attached.push((node, mass));
        Ok(())
    }

    pub fn n_nodes(&self) -> usize {
        self.node_z.len()
    }

    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }

    pub fn n_dofs(&self) -> usize {
        NODE_DOFS * self.node_z.len()
    }

    /// Axial positions of the nodes (m).
    pub fn node_z(&self) -> &[f64] {
        &self.node_z
    }

    /// Undeformed node positions in the member frame (the member is straight along z).
    pub fn node_positions(&self) -> Vec<Vector3<f64>> {
        self.node_z
            .iter()
            .map(|&z| Vector3::new(0.0, 0.0, z))
            .collect()
    }

    /// Length from the first to the last node (m).
    pub fn length(&self) -> f64 {
        self.node_z[self.node_z.len() - 1] - self.node_z[0]
    }

    /// Mass of the beam (attached bodies excluded), from the element mass matrices.
    pub fn beam_mass(&self) -> f64 {
        self.elements
            .iter()
            .map(|e| 0.5 * e.length * (e.start.mass_per_length + e.end.mass_per_length))
            .sum()
    }

    /// (length, start section, end section) of every element, root to tip.
    pub(crate) fn element_sections(&self) -> Vec<(f64, BeamSection, BeamSection)> {
        self.elements
            .iter()
            .map(|e| (e.length, e.start, e.end))
            .collect()
    }

    /// Free-free matrices of the whole member including attached rigid bodies.
    pub fn assemble(&self) -> FeMatrices {
        let mut m = self.assemble_nodes(0, self.n_nodes() - 1);
        for (node, mass) in &self.attached {
            let o = NODE_DOFS * node;
            for i in 0..6 {
                for j in 0..6 {
                    m.mass[(o + i, o + j)] += mass[(i, j)];
                }
            }
        }
        m
    }

    /// Free-free matrices of the elements between `first_node` and `last_node` (DoFs of those
    /// nodes only, first node first), without attached bodies. Panics if the range is invalid;
    /// callers check it (see `craig_bampton::reduce`).
    pub(crate) fn assemble_nodes(&self, first_node: usize, last_node: usize) -> FeMatrices {
        let n = NODE_DOFS * (last_node - first_node + 1);
        let mut mass = Mat::<f64>::zeros(n, n);
        let mut stiffness = Mat::<f64>::zeros(n, n);
        let mut damping = Mat::<f64>::zeros(n, n);
        for e in &self.elements[first_node..last_node] {
            let em = element_matrices(e.length, &e.start, &e.end, &self.damping);
            let o = NODE_DOFS * (e.first_node - first_node);
            for i in 0..12 {
                for j in 0..12 {
                    mass[(o + i, o + j)] += em.mass[(i, j)];
                    stiffness[(o + i, o + j)] += em.stiffness[(i, j)];
                    damping[(o + i, o + j)] += em.damping[(i, j)];
                }
            }
        }
        FeMatrices {
            mass,
            stiffness,
            damping,
        }
    }

    /// Consistent nodal loads (6 per node, member frame) of a distributed load given at the
    /// nodes as (fx, fy, fz, mx, my, mz) per unit length, linear between nodes (Eq. 2.14).
    pub fn nodal_loads_from_distributed(
        &self,
        per_length: &[[f64; 6]],
    ) -> Result<Vec<f64>, BeamError> {
        if per_length.len() != self.n_nodes() {
            return Err(BeamError::invalid(
                "distributed load",
                format!(
                    "{} nodal values for {} nodes",
                    per_length.len(),
                    self.n_nodes()
                ),
            ));
        }
        let mut out = vec![0.0; self.n_dofs()];
        for e in &self.elements {
            let f = consistent_loads(
                e.length,
                &per_length[e.first_node],
                &per_length[e.first_node + 1],
            );
            for i in 0..12 {
                out[NODE_DOFS * e.first_node + i] += f[i];
            }
        }
        Ok(out)
    }

    /// Natural modes with the given supports, the lowest `count` (all if fewer exist).
    pub fn modes(&self, supports: Supports, count: usize) -> Result<Modes, BeamError> {
        let fe = self.assemble();
        modes_of(&fe, &fixed_dofs(self.n_nodes(), supports), count)
    }

    /// Static displacements (all DoFs, zeros on fixed ones) under nodal `loads`.
    pub fn static_deflection(
        &self,
        supports: Supports,
        loads: &[f64],
    ) -> Result<Vec<f64>, BeamError> {
        if loads.len() != self.n_dofs() {
            return Err(BeamError::invalid(
                "loads",
                format!("{} values for {} DoFs", loads.len(), self.n_dofs()),
            ));
        }
        let fe = self.assemble();
        static_solution(&fe.stiffness, &fixed_dofs(self.n_nodes(), supports), loads)
    }
}

/// 6 x 6 mass matrix about `node` (member frame) of a rigid body: [m I, -m S(c); m S(c), J_node]
/// with c the centre of mass relative to the node and J_node from the parallel-axis theorem.
pub fn rigid_body_mass_matrix(body: &MassProperties, node: &Vector3<f64>) -> Matrix6<f64> {
    let c = body.center_of_mass - node;
    let s = c.cross_matrix();
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(nalgebra::Matrix3::identity() * body.mass));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-body.mass * s));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(body.mass * s));
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&body.inertia_about(node));
    m
}

/// DoF indices fixed by `supports` on a chain of `n_nodes` nodes.
pub(crate) fn fixed_dofs(n_nodes: usize, supports: Supports) -> Vec<usize> {
    let mut fixed = Vec::new();
    if supports.root == EndCondition::Clamped {
        fixed.extend(0..NODE_DOFS);
    }
    if supports.tip == EndCondition::Clamped {
        let o = NODE_DOFS * (n_nodes - 1);
        fixed.extend(o..o + NODE_DOFS);
    }
    fixed
}

fn free_dofs(n: usize, fixed: &[usize]) -> Vec<usize> {
    (0..n).filter(|i| !fixed.contains(i)).collect()
}

pub(crate) fn submatrix(a: MatRef<'_, f64>, rows: &[usize], cols: &[usize]) -> Mat<f64> {
    Mat::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

/// Modes of an assembled model with `fixed` DoFs removed.
pub(crate) fn modes_of(fe: &FeMatrices, fixed: &[usize], count: usize) -> Result<Modes, BeamError> {
    let n = fe.mass.nrows();
    let free = free_dofs(n, fixed);
    let k = submatrix(fe.stiffness.as_ref(), &free, &free);
    let m = submatrix(fe.mass.as_ref(), &free, &free);
    let (lambda, phi) = generalized_eigen(k.as_ref(), m.as_ref())?;
    let count = count.min(lambda.len());
    let frequencies_hz = lambda[..count]
        .iter()
        .map(|&l| l.signum() * l.abs().sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    let mut shapes = Mat::<f64>::zeros(n, count);
    for (r, &dof) in free.iter().enumerate() {
        for c in 0..count {
            shapes[(dof, c)] = phi[(r, c)];
        }
    }
    Ok(Modes {
        frequencies_hz,
        shapes,
    })
}

pub(crate) fn static_solution(
    stiffness: &Mat<f64>,
    fixed: &[usize],
    loads: &[f64],
) -> Result<Vec<f64>, BeamError> {
    let n = stiffness.nrows();
    let free = free_dofs(n, fixed);
    let k = submatrix(stiffness.as_ref(), &free, &free);
    let llt = k.llt(Side::Lower).map_err(|e| {
        BeamError::numerical(
            "static deflection",
            format!("stiffness not positive definite ({e:?}): is the member supported?"),
        )
    })?;
    let f = Mat::from_fn(free.len(), 1, |i, _| loads[free[i]]);
    let x = llt.solve(&f);
    let mut out = vec![0.0; n];
    for (r, &dof) in free.iter().enumerate() {
        out[dof] = x[(r, 0)];
    }
    Ok(out)
}

/// K phi = lambda M phi for symmetric positive semi-definite K and positive-definite M.
///
/// Solved in the inverse (flexibility) form, which resolves the low modes to round-off
/// relative to themselves: (K + sigma M) = L L^T (Cholesky), y = eigenvectors of the
/// self-adjoint L^-1 M L^-T with eigenvalues mu = 1 / (lambda + sigma), phi = L^-T y / sqrt(mu).
/// sigma = 0 when K is positive definite, else a small shift that admits rigid-body modes.
/// (The direct form, Cholesky of M, lost 3e-3 on the first bending frequency of a 100-element
/// cantilever: the rotational DoFs of Hermite elements carry little mass and blow up the
/// spectrum of L_M^-1 K L_M^-T.) Eigenvalues ascending, vectors mass-normalised.
pub fn generalized_eigen(
    stiffness: MatRef<'_, f64>,
    mass: MatRef<'_, f64>,
) -> Result<(Vec<f64>, Mat<f64>), BeamError> {
    let n = mass.nrows();
    if n == 0 {
        return Ok((Vec::new(), Mat::zeros(0, 0)));
    }
    let (sigma, llt) = match stiffness.llt(Side::Lower) {
        Ok(llt) => (0.0, llt),
        Err(_) => {
            let trace = |a: MatRef<'_, f64>| (0..n).map(|i| a[(i, i)]).sum::<f64>();
            let sigma = 1e-6 * trace(stiffness) / trace(mass);
            if !(sigma.is_finite() && sigma > 0.0) {
                return Err(BeamError::numerical(
                    "generalized eigenproblem",
                    "mass or stiffness matrix has a non-positive trace",
                ));
            }
            let shifted = Mat::from_fn(n, n, |i, j| stiffness[(i, j)] + sigma * mass[(i, j)]);
            let llt = shifted.llt(Side::Lower).map_err(|e| {
                BeamError::numerical(
                    "generalized eigenproblem",
                    format!(
                        "K + sigma M not positive definite ({e:?}): K indefinite or M singular"
                    ),
                )
            })?;
            (sigma, llt)
        }
    };
    let l = llt.L().to_owned();
    let mut x = mass.to_owned();
    l.solve_lower_triangular_in_place(x.as_mut());
    let mut c = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(c.as_mut());
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = c.self_adjoint_eigen(Side::Lower).map_err(|e| {
        BeamError::numerical(
            "generalized eigenproblem",
            format!("eigen-decomposition: {e:?}"),
        )
    })?;
    let s = evd.S().column_vector();
    let mut y = evd.U().to_owned();
    l.transpose().solve_upper_triangular_in_place(y.as_mut());
    // Largest mu first = lowest frequency first.
    let mut lambda = Vec::with_capacity(n);
    let mut phi = Mat::<f64>::zeros(n, n);
    for (out, col) in (0..n).rev().enumerate() {
        let mu = s[col];
        if mu.is_nan() || mu <= 0.0 {
            return Err(BeamError::numerical(
                "generalized eigenproblem",
                "mass matrix singular (a DoF without inertia)",
            ));
        }
        lambda.push(1.0 / mu - sigma);
        let scale = 1.0 / mu.sqrt();
        for r in 0..n {
            phi[(r, out)] = y[(r, col)] * scale;
        }
    }
    Ok((lambda, phi))
}
