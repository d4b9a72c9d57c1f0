//! Coherent state bases for interpolation (thesis 4.2.2.2, 4.3.2.2).
//!
//! *Pseudo-similarity* (Eq. 4.20): two neighbouring balanced models satisfy approximately
//! `A_j ≈ T⁻¹ A_i T`, `B_j ≈ T⁻¹ B_i`, `C_j ≈ C_i T`. Multiplied out these are linear in `T`,
//! and `T` is the least-squares solution of (Eq. 4.21)
//!
//! ```text
//! [ I ⊗ A_i − A_jᵀ ⊗ I ]            [ 0        ]
//! [ B_jᵀ ⊗ I           ] vec(T)  ≈  [ vec(B_i) ]
//! [ I ⊗ C_i            ]            [ vec(C_j) ]
//! ```
//!
//! For balanced models of nearby poses `T` is close to a signed permutation `P` (sign flips and
//! swapped states); rounding it to `P` and replacing model `j` by `(P A_j Pᵀ, P B_j, C_j Pᵀ)`
//! brings it to the basis of model `i`. The rounding is *ambiguous* when a row or column of `T`
//! has a second entry comparable with its largest one, or when the rounding does not pick the
//! largest entry of every row: the report says so and by how much.
//!
//! *MAC outliers* (Eq. 4.45): with the eigenvectors ψ of `A` in the coherent basis,
//! `MAC(ψ0, ψi) = |ψ0ᴴ ψi|² / (ψ0ᴴψ0 ψiᴴψi)`; a grid model whose best MAC against some mode of
//! the reference model falls below a threshold has a different modal structure and is flagged.

use crate::error::{LpvError, Result};
use crate::grid::Grid;
use faer::Mat;
use faer::linalg::solvers::SolveLstsq;
use fwt_ident::{C64, StateSpace};

/// Least-squares pseudo-similarity `T` from model `i` to model `j` (Eq. 4.21).
pub fn pseudo_similarity(mi: &StateSpace, mj: &StateSpace) -> Result<Mat<f64>> {
    let n = mi.n_states();
    let (m, p) = (mi.n_inputs(), mi.n_outputs());
    if mj.n_states() != n || mj.n_inputs() != m || mj.n_outputs() != p {
        return Err(LpvError::Dimension(format!(
            "models with (states, inputs, outputs) = ({n}, {m}, {p}) and ({}, {}, {})",
            mj.n_states(),
            mj.n_inputs(),
            mj.n_outputs()
        )));
    }
    let rows = n * n + n * m + p * n;
    let mut lhs = Mat::<f64>::zeros(rows, n * n);
    let mut rhs = Mat::<f64>::zeros(rows, 1);
    // vec is column-major: vec(T)[r + n c] = T[r, c].
    let idx = |r: usize, c: usize| r + n * c;
    // (A_i T − T A_j)[r, c] = Σ_k A_i[r,k] T[k,c] − T[r,k] A_j[k,c]
    for c in 0..n {
        for r in 0..n {
            let row = idx(r, c);
            for k in 0..n {
                lhs[(row, idx(k, c))] += mi.a[(r, k)];
                lhs[(row, idx(r, k))] -= mj.a[(k, c)];
            }
        }
    }
    // (T B_j)[r, c] = Σ_k T[r,k] B_j[k,c] = B_i[r, c]
    for c in 0..m {
        for r in 0..n {
            let row = n * n + r + n * c;
            for k in 0..n {
                lhs[(row, idx(r, k))] += mj.b[(k, c)];
            }
            rhs[(row, 0)] = mi.b[(r, c)];
        }
    }
    // (C_i T)[r, c] = Σ_k C_i[r,k] T[k,c] = C_j[r, c]
    for c in 0..n {
        for r in 0..p {
            let row = n * n + n * m + r + p * c;
            for k in 0..n {
                lhs[(row, idx(k, c))] += mi.c[(r, k)];
            }
            rhs[(row, 0)] = mj.c[(r, c)];
        }
    }
    // Scale each block so that A, B and C count alike whatever their units.
    let scale_a = mi.a.norm_l2().max(1e-300);
    let scale_bc = (mi.b.norm_l2() + mi.c.norm_l2()).max(1e-300) * 0.5;
    for r in 0..rows {
        let s = if r < n * n {
            1.0 / scale_a
        } else {
            1.0 / scale_bc
        };
        for c in 0..n * n {
            lhs[(r, c)] *= s;
        }
        rhs[(r, 0)] *= s;
    }
    let x = lhs.qr().solve_lstsq(&rhs);
    let t = Mat::from_fn(n, n, |r, c| x[(idx(r, c), 0)]);
    if !(0..n).all(|c| (0..n).all(|r| t[(r, c)].is_finite())) {
        return Err(LpvError::Numerical(
            "pseudo-similarity is not finite".into(),
        ));
    }
    Ok(t)
}

/// A signed permutation: row `i` of `P` has `sign[i]` in column `column[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SignedPermutation {
    pub column: Vec<usize>,
    pub sign: Vec<f64>,
}

impl SignedPermutation {
    /// The identity.
    pub fn identity(n: usize) -> Self {
        Self {
            column: (0..n).collect(),
            sign: vec![1.0; n],
        }
    }
    /// As a dense matrix.
    pub fn matrix(&self) -> Mat<f64> {
        let n = self.column.len();
        let mut p = Mat::zeros(n, n);
        for i in 0..n {
            p[(i, self.column[i])] = self.sign[i];
        }
        p
    }
    /// True for the identity.
    pub fn is_identity(&self) -> bool {
        self.column.iter().enumerate().all(|(i, &c)| c == i) && self.sign.iter().all(|&s| s > 0.0)
    }
    /// `(P A Pᵀ, P B, C Pᵀ)`: the model expressed in the basis `P` maps to.
    pub fn apply(&self, m: &StateSpace) -> StateSpace {
        let p = self.matrix();
        let mut out = m.clone();
        out.a = &p * &m.a * p.transpose();
        out.b = &p * &m.b;
        out.c = &m.c * p.transpose();
        out
    }
}

/// How a pseudo-similarity was rounded.
#[derive(Clone, Debug, PartialEq)]
pub struct Rounding {
    pub permutation: SignedPermutation,
    /// Largest ratio, over rows and columns of `|T|`, of the second-largest entry to the largest:
    /// near 0 for a clear permutation, near 1 when two states cannot be told apart.
    pub worst_ratio: f64,
    /// `‖ |T| − |P| ‖_F / ‖P‖_F`: how far `T` is from any signed permutation.
    pub distance: f64,
    /// True when `worst_ratio` exceeds the threshold or the assignment could not take the
    /// largest entry of every row.
    pub ambiguous: bool,
}

/// Rounds `t` to the nearest signed permutation (greedy on the largest remaining entry, exact
/// for near-permutations) and says whether the rounding is ambiguous (`ratio_threshold`,
/// e.g. 0.5).
pub fn round_to_signed_permutation(t: &Mat<f64>, ratio_threshold: f64) -> Rounding {
    let n = t.nrows();
    let mut entries: Vec<(f64, usize, usize)> = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| (t[(i, j)].abs(), i, j))
        .collect();
    entries.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut row_used, mut col_used) = (vec![false; n], vec![false; n]);
    let mut perm = SignedPermutation::identity(n);
    for &(_, i, j) in &entries {
        if !row_used[i] && !col_used[j] {
            row_used[i] = true;
            col_used[j] = true;
            perm.column[i] = j;
            perm.sign[i] = if t[(i, j)] < 0.0 { -1.0 } else { 1.0 };
        }
    }
    let ratio_of = |mut v: Vec<f64>| {
        v.sort_by(|a, b| b.total_cmp(a));
        if v.len() < 2 || v[0] == 0.0 {
            1.0
        } else {
            v[1] / v[0]
        }
    };
    let mut worst_ratio: f64 = 0.0;
    let mut takes_row_max = true;
    for i in 0..n {
        if n > 1 {
            worst_ratio = worst_ratio.max(ratio_of((0..n).map(|j| t[(i, j)].abs()).collect()));
            worst_ratio = worst_ratio.max(ratio_of((0..n).map(|j| t[(j, i)].abs()).collect()));
        }
        let row_max = (0..n).map(|j| t[(i, j)].abs()).fold(0.0, f64::max);
        if t[(i, perm.column[i])].abs() < row_max {
            takes_row_max = false;
        }
    }
    let mut dist = 0.0;
    for i in 0..n {
        for j in 0..n {
            let pij = if perm.column[i] == j { 1.0 } else { 0.0 };
            dist += (t[(i, j)].abs() - pij).powi(2);
        }
    }
    Rounding {
        permutation: perm,
        worst_ratio,
        distance: (dist / n as f64).sqrt(),
        ambiguous: worst_ratio > ratio_threshold || !takes_row_max,
    }
}

/// What the basis correction did at one grid node.
#[derive(Clone, Debug)]
pub struct CorrectionStep {
    /// Flat grid index of the node.
    pub node: usize,
    /// The already corrected neighbour it was aligned to (`None` for the reference node).
    pub parent: Option<usize>,
    pub rounding: Rounding,
}

/// Aligns the bases of all grid models with the model at `reference` (flat index), walking the
/// grid breadth-first so that every model is compared with an already aligned neighbour.
/// `models` are in flat grid order; returns the corrected models and the per-node report.
pub fn correct_bases(
    grid: &Grid,
    models: &[StateSpace],
    reference: usize,
    ratio_threshold: f64,
) -> Result<(Vec<StateSpace>, Vec<CorrectionStep>)> {
    if models.len() != grid.len() {
        return Err(LpvError::Dimension(format!(
            "{} models for a grid of {} nodes",
            models.len(),
            grid.len()
        )));
    }
    if reference >= grid.len() {
        return Err(LpvError::InvalidInput(format!(
            "reference node {reference} outside a grid of {} nodes",
            grid.len()
        )));
    }
    let mut out: Vec<Option<StateSpace>> = vec![None; models.len()];
    let mut report = Vec::with_capacity(models.len());
    out[reference] = Some(models[reference].clone());
    report.push(CorrectionStep {
        node: reference,
        parent: None,
        rounding: Rounding {
            permutation: SignedPermutation::identity(models[reference].n_states()),
            worst_ratio: 0.0,
            distance: 0.0,
            ambiguous: false,
        },
    });
    let mut queue = std::collections::VecDeque::from([reference]);
    while let Some(i) = queue.pop_front() {
        for j in grid.neighbours(i) {
            if out[j].is_some() {
                continue;
            }
            let parent = out[i].as_ref().expect("queued nodes are corrected");
            let t = pseudo_similarity(parent, &models[j])?;
            let rounding = round_to_signed_permutation(&t, ratio_threshold);
            out[j] = Some(rounding.permutation.apply(&models[j]));
            report.push(CorrectionStep {
                node: j,
                parent: Some(i),
                rounding,
            });
            queue.push_back(j);
        }
    }
    Ok((
        out.into_iter()
            .map(|m| m.expect("grid is connected"))
            .collect(),
        report,
    ))
}

/// Modal assurance criterion of two complex vectors (Eq. 4.45).
pub fn mac(a: &[C64], b: &[C64]) -> f64 {
    let dot: C64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let na: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let nb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    dot.norm_sqr() / (na * nb).max(1e-300)
}

/// Eigenvalues and eigenvectors (columns) of `A`.
pub fn modes(a: &Mat<f64>) -> Result<(Vec<C64>, Vec<Vec<C64>>)> {
    let e = a
        .eigen()
        .map_err(|e| LpvError::Numerical(format!("eigen decomposition: {e:?}")))?;
    let n = a.nrows();
    let values = (0..n).map(|i| e.S().column_vector()[i]).collect();
    let vectors = (0..n)
        .map(|j| (0..n).map(|i| e.U()[(i, j)]).collect())
        .collect();
    Ok((values, vectors))
}

/// For every model, the smallest over the reference modes of the best MAC with any of its
/// modes: 1 for the same mode shapes; low values flag outliers (thesis Fig. 4.13).
pub fn mac_against_reference(models: &[StateSpace], reference: usize) -> Result<Vec<f64>> {
    let (_, ref_vecs) = modes(&models[reference].a)?;
    models
        .iter()
        .map(|m| {
            let (_, vecs) = modes(&m.a)?;
            Ok(ref_vecs
                .iter()
                .map(|r| vecs.iter().map(|v| mac(r, v)).fold(0.0, f64::max))
                .fold(1.0, f64::min))
        })
        .collect()
}

/// Flat indices of the models whose MAC against the reference is below `threshold`.
pub fn mac_outliers(models: &[StateSpace], reference: usize, threshold: f64) -> Result<Vec<usize>> {
    Ok(mac_against_reference(models, reference)?
        .into_iter()
        .enumerate()
        .filter(|(_, v)| *v < threshold)
        .map(|(i, _)| i)
        .collect())
}
