//! Craig-Bampton reduction of beam substructures (thesis Eq. 2.22-2.27).
//!
//! A substructure is the run of elements between two nodes of a member; its boundary is the
//! first and the last node (6 DoFs each), the rest is interior. With T = [S D] (Eq. 2.23, 2.24)
//! the nodal displacements are u = T [u_b1; u_b2; q]: S holds the constraint (static) modes
//! -K_ii^-1 K_ib, D the first `p` mass-normalised fixed-interface modes of (K_ii, M_ii). The
//! reduced matrices are T^T M T, T^T K T (block diagonal, Lambda_pp, Eq. 2.26) and T^T C T.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use nalgebra::Vector3;

use crate::beam::BeamError;
use crate::beam::member::{
    BeamMember, FeMatrices, Modes, NODE_DOFS, Supports, fixed_dofs, generalized_eigen, modes_of,
    static_solution, submatrix,
};

/// How many fixed-interface modes each substructure keeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModeSelection {
    /// Exactly this many (fewer if the substructure has fewer interior DoFs).
    Count(usize),
    /// This fraction of the interior DoFs, rounded to the nearest integer (the thesis keeps 1/8).
    Fraction(f64),
    /// Every interior mode: the reduction is then exact (a change of basis).
    All,
}

impl ModeSelection {
    /// The thesis default, the first 1/8 of the interior modes.
    pub const THESIS: ModeSelection = ModeSelection::Fraction(0.125);

    /// Number of modes kept for `interior_dofs` interior DoFs.
    pub fn count(&self, interior_dofs: usize) -> usize {
        match *self {
            ModeSelection::Count(p) => p.min(interior_dofs),
            ModeSelection::Fraction(f) => {
                ((f * interior_dofs as f64).round().max(0.0) as usize).min(interior_dofs)
            }
            ModeSelection::All => interior_dofs,
        }
    }

    fn validate(&self) -> Result<(), BeamError> {
        if let ModeSelection::Fraction(f) = *self
            && !(f.is_finite() && (0.0..=1.0).contains(&f))
        {
            return Err(BeamError::invalid(
                "mode selection",
                format!("fraction must be in [0, 1], got {f}"),
            ));
        }
        Ok(())
    }
}

/// A Craig-Bampton-reduced substructure, everything in the member's undeformed frame.
///
/// Reduced coordinates, in this order: the 6 DoFs of the first boundary node, the 6 of the last
/// boundary node, then the `p` modal amplitudes (the DoF order of a node is
/// u, v, w, theta_x, theta_y, theta_z).
#[derive(Clone, Debug)]
pub struct CraigBamptonSubstructure {
    /// Index in the member of the first and last node of this substructure.
    pub first_node: usize,
    pub last_node: usize,
    /// Undeformed positions of this substructure's nodes (member frame, first node first).
    pub node_positions: Vec<Vector3<f64>>,
    /// Reduced mass, stiffness and damping (12 + p square, Eq. 2.25-2.27).
    pub mass: Mat<f64>,
    pub stiffness: Mat<f64>,
    pub damping: Mat<f64>,
    /// T: nodal DoFs of this substructure (6 per node, first node first) from the reduced
    /// coordinates, u = T x (Eq. 2.23-2.24).
    pub recovery: Mat<f64>,
    /// Fixed-interface natural frequencies of the kept modes (Hz), ascending.
    pub kept_mode_frequencies_hz: Vec<f64>,
}

impl CraigBamptonSubstructure {
    /// Number of kept fixed-interface modes p.
    pub fn n_modes(&self) -> usize {
        self.mass.nrows() - 2 * NODE_DOFS
    }

    /// Number of reduced coordinates, 12 + p.
    pub fn n_reduced(&self) -> usize {
        self.mass.nrows()
    }

    /// The two boundary-node positions (member frame).
    pub fn boundary_positions(&self) -> [Vector3<f64>; 2] {
        [
            self.node_positions[0],
            self.node_positions[self.node_positions.len() - 1],
        ]
    }

    /// Reduced mass, stiffness and damping with the first boundary node fixed: the
    /// substructure seen from a floating frame attached to that node (Fig. 2.5), coordinates
    /// [u_b2 (6), q (p)].
    pub fn floating_frame_matrices(&self) -> FeMatrices {
        let n = self.n_reduced() - NODE_DOFS;
        let block = |a: &Mat<f64>| Mat::from_fn(n, n, |i, j| a[(NODE_DOFS + i, NODE_DOFS + j)]);
        FeMatrices {
            mass: block(&self.mass),
            stiffness: block(&self.stiffness),
            damping: block(&self.damping),
        }
    }

    /// R ((12 + p) x 6): reduced coordinates of a rigid motion (translation t, small rotation
    /// theta) of the substructure about its first boundary node: u_b1 = (t, theta),
    /// u_b2 = (t + theta x (p_b2 - p_b1), theta), q = 0 (the constraint modes reproduce rigid
    /// motion exactly). R^T M R is the substructure's rigid-body mass matrix about that node and
    /// K R = 0; the floating-frame multibody terms can be built from these blocks.
    pub fn rigid_body_modes(&self) -> Mat<f64> {
        let [p1, p2] = self.boundary_positions();
        let d = p2 - p1;
        let mut r = Mat::<f64>::zeros(self.n_reduced(), NODE_DOFS);
        for i in 0..NODE_DOFS {
            r[(i, i)] = 1.0;
            r[(NODE_DOFS + i, i)] = 1.0;
        }
        // theta x d = -d x theta: translation of the second node per unit rotation.
        let s = d.cross_matrix();
        for i in 0..3 {
            for j in 0..3 {
                r[(NODE_DOFS + i, 3 + j)] -= s[(i, j)];
            }
        }
        r
    }

    /// Generalized forces T^T f of nodal loads `f` (6 per node of this substructure, member frame;
    /// e.g. from [`BeamMember::nodal_loads_from_distributed`] restricted to these nodes).
    pub fn generalized_forces(&self, nodal_loads: &[f64]) -> Result<Vec<f64>, BeamError> {
        if nodal_loads.len() != self.recovery.nrows() {
            return Err(BeamError::invalid(
                "nodal loads",
                format!(
                    "{} values for {} DoFs",
                    nodal_loads.len(),
                    self.recovery.nrows()
                ),
            ));
        }
        Ok((0..self.recovery.ncols())
            .map(|j| {
                (0..self.recovery.nrows())
                    .map(|i| self.recovery[(i, j)] * nodal_loads[i])
                    .sum()
            })
            .collect())
    }

    /// Nodal displacements T x of reduced coordinates `x`.
    pub fn recover(&self, reduced: &[f64]) -> Result<Vec<f64>, BeamError> {
        if reduced.len() != self.recovery.ncols() {
            return Err(BeamError::invalid(
                "reduced coordinates",
                format!(
                    "{} values for {} coordinates",
                    reduced.len(),
                    self.recovery.ncols()
                ),
            ));
        }
        Ok((0..self.recovery.nrows())
            .map(|i| {
                (0..self.recovery.ncols())
                    .map(|j| self.recovery[(i, j)] * reduced[j])
                    .sum()
            })
            .collect())
    }
}

/// Reduces the part of `member` between `first_node` and `last_node` (at least one element).
pub fn reduce(
    member: &BeamMember,
    first_node: usize,
    last_node: usize,
    modes: ModeSelection,
) -> Result<CraigBamptonSubstructure, BeamError> {
    modes.validate()?;
    if !(first_node < last_node && last_node < member.n_nodes()) {
        return Err(BeamError::invalid(
            "substructure",
            format!(
                "node range {first_node}..={last_node} is not a non-empty range of the member's {} nodes",
                member.n_nodes()
            ),
        ));
    }
    let fe = member.assemble_nodes(first_node, last_node);
    let n = fe.mass.nrows();
    let boundary: Vec<usize> = (0..NODE_DOFS).chain(n - NODE_DOFS..n).collect();
    let interior: Vec<usize> = (NODE_DOFS..n - NODE_DOFS).collect();
    let ni = interior.len();
    let p = modes.count(ni);

    let mut t = Mat::<f64>::zeros(n, 2 * NODE_DOFS + p);
    for (c, &dof) in boundary.iter().enumerate() {
        t[(dof, c)] = 1.0;
    }
    let mut kept = Vec::new();
    if ni > 0 {
        let k_ii = submatrix(fe.stiffness.as_ref(), &interior, &interior);
        let k_ib = submatrix(fe.stiffness.as_ref(), &interior, &boundary);
        let llt = k_ii.llt(Side::Lower).map_err(|e| {
            BeamError::numerical(
                "Craig-Bampton constraint modes",
                format!("interior stiffness not positive definite ({e:?})"),
            )
        })?;
        let psi = -llt.solve(&k_ib);
        let m_ii = submatrix(fe.mass.as_ref(), &interior, &interior);
        let (lambda, phi) = generalized_eigen(k_ii.as_ref(), m_ii.as_ref())?;
        for (r, &dof) in interior.iter().enumerate() {
            for c in 0..2 * NODE_DOFS {
                t[(dof, c)] = psi[(r, c)];
            }
            for c in 0..p {
                t[(dof, 2 * NODE_DOFS + c)] = phi[(r, c)];
            }
        }
        kept = lambda[..p]
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect();
    }
    let project = |a: &Mat<f64>| {
        let r = t.transpose() * a * &t;
        Mat::from_fn(r.nrows(), r.ncols(), |i, j| 0.5 * (r[(i, j)] + r[(j, i)]))
    };
    let positions = member.node_positions();
    Ok(CraigBamptonSubstructure {
        first_node,
        last_node,
        node_positions: positions[first_node..=last_node].to_vec(),
        mass: project(&fe.mass),
        stiffness: project(&fe.stiffness),
        damping: project(&fe.damping),
        recovery: t,
        kept_mode_frequencies_hz: kept,
    })
}

/// Node indices splitting `n_elements` elements into `parts` runs as equal as possible
/// (the longer runs first); `parts + 1` entries from 0 to `n_elements`.
pub fn even_split(n_elements: usize, parts: usize) -> Result<Vec<usize>, BeamError> {
    if parts == 0 || parts > n_elements {
        return Err(BeamError::invalid(
            "substructures",
            format!("need 1..={n_elements} substructures for {n_elements} elements, got {parts}"),
        ));
    }
    let (base, extra) = (n_elements / parts, n_elements % parts);
    let mut cuts = vec![0];
    for k in 0..parts {
        let len = base + usize::from(k < extra);
        cuts.push(cuts[k] + len);
    }
    Ok(cuts)
}

/// A member split into consecutive Craig-Bampton substructures; substructure `k` runs from
/// boundary node `k` to boundary node `k + 1` of the chain.
#[derive(Clone, Debug)]
pub struct ReducedMember {
    pub substructures: Vec<CraigBamptonSubstructure>,
}

impl ReducedMember {
    /// Splits `member` at the given node indices (strictly increasing, first 0, last the tip
    /// node) and reduces every substructure with the same mode selection.
    pub fn split_at(
        member: &BeamMember,
        cut_nodes: &[usize],
        modes: ModeSelection,
    ) -> Result<Self, BeamError> {
        if cut_nodes.len() < 2
            || cut_nodes[0] != 0
            || cut_nodes[cut_nodes.len() - 1] != member.n_nodes() - 1
            || cut_nodes.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(BeamError::invalid(
                "cut nodes",
                format!(
                    "must increase strictly from 0 to {} (the tip node), got {cut_nodes:?}",
                    member.n_nodes() - 1
                ),
            ));
        }
        let substructures = cut_nodes
            .windows(2)
            .map(|w| reduce(member, w[0], w[1], modes))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ReducedMember { substructures })
    }

    /// `parts` substructures with element counts as equal as possible.
    pub fn split_evenly(
        member: &BeamMember,
        parts: usize,
        modes: ModeSelection,
    ) -> Result<Self, BeamError> {
        let cuts = even_split(member.n_elements(), parts)?;
        Self::split_at(member, &cuts, modes)
    }

    /// Total reduced coordinates once boundary nodes are shared: 6 (N + 1) + sum p.
    pub fn n_coordinates(&self) -> usize {
        NODE_DOFS * (self.substructures.len() + 1)
            + self
                .substructures
                .iter()
                .map(|s| s.n_modes())
                .sum::<usize>()
    }

    /// Index of the first reduced coordinate of each substructure's modal amplitudes in the
    /// coupled model of [`ReducedMember::assemble_linear`].
    fn modal_offsets(&self) -> Vec<usize> {
        let mut off = NODE_DOFS * (self.substructures.len() + 1);
        self.substructures
            .iter()
            .map(|s| {
                let o = off;
                off += s.n_modes();
                o
            })
            .collect()
    }

    /// The substructures coupled by shared boundary nodes, linear about the undeformed state
    /// (no floating frames): coordinates [boundary node 0..=N (6 each), modes of substructure
    /// 0, 1, ...]. This is the reference against which the multibody chain must agree at
    /// zero speed, and what the convergence tables use.
    pub fn assemble_linear(&self) -> FeMatrices {
        let n = self.n_coordinates();
        let mut out = FeMatrices {
            mass: Mat::zeros(n, n),
            stiffness: Mat::zeros(n, n),
            damping: Mat::zeros(n, n),
        };
        for (k, (s, off)) in self
            .substructures
            .iter()
            .zip(self.modal_offsets())
            .enumerate()
        {
            let map: Vec<usize> = (NODE_DOFS * k..NODE_DOFS * (k + 2))
                .chain(off..off + s.n_modes())
                .collect();
            for (i, &gi) in map.iter().enumerate() {
                for (j, &gj) in map.iter().enumerate() {
                    out.mass[(gi, gj)] += s.mass[(i, j)];
                    out.stiffness[(gi, gj)] += s.stiffness[(i, j)];
                    out.damping[(gi, gj)] += s.damping[(i, j)];
                }
            }
        }
        out
    }

    /// Generalized forces of the coupled model of [`ReducedMember::assemble_linear`] from
    /// nodal loads on the whole member (6 per member node, member frame): each substructure
    /// receives T^T f of its nodes, a shared boundary node's load counted once.
    pub fn generalized_forces(&self, member_loads: &[f64]) -> Result<Vec<f64>, BeamError> {
        let n_nodes = self.substructures.last().map_or(0, |s| s.last_node + 1);
        if member_loads.len() != NODE_DOFS * n_nodes {
            return Err(BeamError::invalid(
                "nodal loads",
                format!(
                    "{} values for {} member DoFs",
                    member_loads.len(),
                    NODE_DOFS * n_nodes
                ),
            ));
        }
        let mut out = vec![0.0; self.n_coordinates()];
        let last = self.substructures.len() - 1;
        for (k, (s, off)) in self
            .substructures
            .iter()
            .zip(self.modal_offsets())
            .enumerate()
        {
            let mut local =
                member_loads[NODE_DOFS * s.first_node..NODE_DOFS * (s.last_node + 1)].to_vec();
            if k < last {
                // The next substructure owns this boundary node's load.
                let n = local.len();
                local[n - NODE_DOFS..].fill(0.0);
            }
            let g = s.generalized_forces(&local)?;
            for (i, v) in g.iter().enumerate() {
                let target = if i < 2 * NODE_DOFS {
                    NODE_DOFS * k + i
                } else {
                    off + i - 2 * NODE_DOFS
                };
                out[target] += v;
            }
        }
        Ok(out)
    }

    /// Nodal displacements of the whole member (6 per node) from coupled coordinates.
    pub fn recover(&self, coupled: &[f64]) -> Result<Vec<f64>, BeamError> {
        if coupled.len() != self.n_coordinates() {
            return Err(BeamError::invalid(
                "coupled coordinates",
                format!(
                    "{} values for {} coordinates",
                    coupled.len(),
                    self.n_coordinates()
                ),
            ));
        }
        let n_nodes = self.substructures.last().map_or(0, |s| s.last_node + 1);
        let mut out = vec![0.0; NODE_DOFS * n_nodes];
        for (k, (s, off)) in self
            .substructures
            .iter()
            .zip(self.modal_offsets())
            .enumerate()
        {
            let x: Vec<f64> = (NODE_DOFS * k..NODE_DOFS * (k + 2))
                .chain(off..off + s.n_modes())
                .map(|i| coupled[i])
                .collect();
            let u = s.recover(&x)?;
            // Boundary nodes come out identical from both neighbours; interior ones once.
            out[NODE_DOFS * s.first_node..NODE_DOFS * (s.last_node + 1)].copy_from_slice(&u);
        }
        Ok(out)
    }

    /// Static coupled coordinates under coupled generalized forces with the given supports.
    pub fn static_deflection(
        &self,
        supports: Supports,
        forces: &[f64],
    ) -> Result<Vec<f64>, BeamError> {
        if forces.len() != self.n_coordinates() {
            return Err(BeamError::invalid(
                "generalized forces",
                format!(
                    "{} values for {} coordinates",
                    forces.len(),
                    self.n_coordinates()
                ),
            ));
        }
        let fe = self.assemble_linear();
        static_solution(
            &fe.stiffness,
            &fixed_dofs(self.substructures.len() + 1, supports),
            forces,
        )
    }

    /// Modes of the coupled reduced model with the member's supports (shapes over the coupled
    /// coordinates of [`ReducedMember::assemble_linear`]).
    pub fn modes(&self, supports: Supports, count: usize) -> Result<Modes, BeamError> {
        let fe = self.assemble_linear();
        let boundary_nodes = self.substructures.len() + 1;
        modes_of(&fe, &fixed_dofs(boundary_nodes, supports), count)
    }
}
