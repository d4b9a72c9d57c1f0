//! Passivity of radiation models (beyond the thesis).
//!
//! A radiation model maps platform velocities to the fluid-memory force, so the power it takes
//! from the body, ξ̇ᵀ Fr, must be non-negative on average for every motion: the Hermitian part
//! H(ω) = [K(iω) + K(iω)ᴴ] / 2 must be positive semi-definite at every frequency (for Kr of
//! Eq. 2.4 with symmetric coefficient matrices, H(ω) = B(ω), the radiation damping). A fitted
//! model can violate this between or beyond the samples and then creates energy in long runs.
//!
//! [`check_passivity`] evaluates the smallest eigenvalue of H on a dense grid and always at the DC
//! end ω = 0 (K(0) = −C A⁻¹ B + D), which a log grid never reaches and below the data a fit is
//! least constrained.
//! [`enforce_passivity`] corrects C by the smallest change of the model's response on the data
//! grid, Σ_k w_k² ‖ΔC (iω_k I − A)⁻¹ B‖²_F, subject to linearised constraints
//! vᴴ H_ΔC(ω_j) v ≥ margin − λ at the violating frequencies ω_j with eigenpairs (λ < margin, v):
//! a convex QP solved with clarabel, repeated until the grid check passes. The poles (A) and B
//! are unchanged, so stability is preserved.

use crate::error::{IdentError, Result};
use crate::frequency::FrequencyResponse;
use crate::lsfit::resolvent_times;
use crate::statespace::StateSpace;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};
use faer::{Mat, Side};
use num_complex::Complex64 as C64;

/// Smallest eigenvalue of the Hermitian part of K(iω) on a frequency grid.
#[derive(Clone, Debug)]
pub struct PassivityReport {
    pub omega: Vec<f64>,
    /// λ_min(H(ω_k)) for every grid frequency.
    pub min_eigenvalue: Vec<f64>,
    /// Largest eigenvalue of H over the grid (the scale for the tolerance).
    pub reference: f64,
    pub worst_omega: f64,
    pub worst_eigenvalue: f64,
    /// min λ ≥ −tol · reference.
    pub passive: bool,
}

impl PassivityReport {
    /// Most negative eigenvalue relative to the largest one (≥ 0 when passive).
    pub fn worst_relative(&self) -> f64 {
        if self.reference > 0.0 {
            self.worst_eigenvalue / self.reference
        } else {
            self.worst_eigenvalue
        }
    }
}

/// `n` log-spaced frequencies from `lo` to `hi` (rad/s).
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![lo];
    }
    (0..n)
        .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
        .collect()
}

fn hermitian_part(k: &Mat<C64>, congruence: Option<&[f64]>) -> Mat<C64> {
    let s = |i: usize| congruence.map_or(1.0, |c| c[i]);
    Mat::from_fn(k.nrows(), k.ncols(), |i, j| {
        0.5 * (k[(i, j)] + k[(j, i)].conj()) / (s(i) * s(j))
    })
}

fn eig_h(h: &Mat<C64>) -> Result<(Vec<f64>, Mat<C64>)> {
    let e = h
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| IdentError::Numerical(format!("Hermitian eigen-decomposition: {e:?}")))?;
    let s = e.S().column_vector();
    Ok(((0..s.nrows()).map(|i| s[i].re).collect(), e.U().to_owned()))
}

/// Checks passivity of a square model on `grid` (rad/s, finite, ≥ 0) and always at ω = 0 (added
/// to the front of the report's grid when `grid` lacks it), so [`enforce_passivity`] enforces the
/// DC end too. `congruence` optionally divides H by
/// s_i s_j (e.g. the DOF scaling Ku), which does not change the sign of its eigenvalues but
/// balances translational and rotational entries. `tol` is relative to the largest eigenvalue.
pub fn check_passivity(
    model: &StateSpace,
    grid: &[f64],
    congruence: Option<&[f64]>,
    tol: f64,
) -> Result<PassivityReport> {
    if model.n_inputs() != model.n_outputs() {
        return Err(IdentError::Dimension(
            "passivity needs a square model (velocities -> forces)".into(),
        ));
    }
    if let Some(c) = congruence
        && (c.len() != model.n_inputs() || c.iter().any(|x| !(x.is_finite() && *x > 0.0)))
    {
        return Err(IdentError::InvalidInput(
            "congruence scaling: one positive factor per input".into(),
        ));
    }
    if grid.is_empty() {
        return Err(IdentError::InvalidInput("empty passivity grid".into()));
    }
    if let Some(w) = grid.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
        return Err(IdentError::InvalidInput(format!(
            "passivity grid frequency {w} rad/s: must be finite and >= 0"
        )));
    }
    for (name, m) in [
        ("A", &model.a),
        ("B", &model.b),
        ("C", &model.c),
        ("D", &model.d),
    ] {
        if !crate::statespace::all_finite(m) {
            return Err(IdentError::InvalidInput(format!(
                "passivity check: matrix {name} has non-finite entries"
            )));
        }
    }
    // The DC end is always checked: a log grid never reaches ω = 0, and a fitted radiation model
    // can be non-passive below the data (K(0) = −C A⁻¹ B + D).
    let omega: Vec<f64> = if grid.contains(&0.0) {
        grid.to_vec()
    } else {
        std::iter::once(0.0).chain(grid.iter().copied()).collect()
    };
    let mut min_eig = Vec::with_capacity(omega.len());
    let mut reference = 0.0f64;
    for &w in &omega {
        let k = model.rational_response(w);
        let (ev, _) = eig_h(&hermitian_part(&k, congruence))?;
        let (lo, hi) = (ev[0], ev[ev.len() - 1]);
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(IdentError::Numerical(format!(
                "passivity check: K(iω) is not finite at ω = {w} rad/s (a pole on the imaginary axis?)"
            )));
        }
        min_eig.push(lo);
        reference = reference.max(hi);
    }
    let (iw, &worst) = min_eig
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| IdentError::InvalidInput("empty passivity grid".into()))?;
    Ok(PassivityReport {
        omega: omega.clone(),
        passive: worst >= -tol * reference,
        reference,
        worst_omega: omega[iw],
        worst_eigenvalue: worst,
        min_eigenvalue: min_eig,
    })
}

/// Options of [`enforce_passivity`].
#[derive(Clone, Debug)]
pub struct EnforceOptions {
    /// Dense check grid (rad/s); should extend well beyond the data.
    pub grid: Vec<f64>,
    /// Congruence scaling of H (see [`check_passivity`]).
    pub congruence: Option<Vec<f64>>,
    /// Target: λ_min ≥ margin · reference after the correction.
    pub margin: f64,
    /// Accepted: λ_min ≥ −tol · reference.
    pub tol: f64,
    pub max_iterations: usize,
}

/// Result of [`enforce_passivity`].
#[derive(Clone, Debug)]
pub struct EnforceResult {
    pub model: StateSpace,
    pub before: PassivityReport,
    pub after: PassivityReport,
    pub iterations: usize,
    /// Relative change of the response on the data grid, sqrt(Σ w²‖ΔK‖²/Σ w²‖K‖²).
    pub relative_change: f64,
}

/// Enforces passivity by a minimal correction of C (module documentation). The model must be
/// square and strictly proper (D = 0; H at infinite frequency is then 0). When the QP becomes
/// infeasible the best model so far is returned and `after.passive` tells whether it passed.
pub fn enforce_passivity(
    model: &StateSpace,
    data: &FrequencyResponse,
    weights: &[f64],
    opts: &EnforceOptions,
) -> Result<EnforceResult> {
    let (l, n) = (model.n_outputs(), model.n_states());
    if weights.len() != data.len() {
        return Err(IdentError::Dimension(format!(
            "{} weights for {} frequencies",
            weights.len(),
            data.len()
        )));
    }
    let cong = opts.congruence.as_deref();
    let before = check_passivity(model, &opts.grid, cong, opts.tol)?;
    let mut current = model.clone();
    let mut report = before.clone();
    // Quadratic form of the response change on the data grid: the same n×n block per output row.
    let xd = resolvent_times(&model.a, &model.b, &data.omega);
    let mut g = Mat::<f64>::zeros(n, n);
    for (x, &w) in xd.iter().zip(weights) {
        for s in 0..n {
            for t in 0..n {
                let mut acc = 0.0;
                for j in 0..x.ncols() {
                    acc += (x[(s, j)] * x[(t, j)].conj()).re;
                }
                g[(s, t)] += w * w * acc;
            }
        }
    }
    let gmax = (0..n).map(|s| g[(s, s)]).fold(0.0, f64::max).max(1e-300);
    let mut iterations = 0;
    let mut constraints: Vec<(Vec<f64>, f64)> = Vec::new();
    while !report.passive && iterations < opts.max_iterations {
        iterations += 1;
        let target = opts.margin * report.reference;
        // Constraints at the local minima of λ_min below the target (and their neighbours).
        let me = &report.min_eigenvalue;
        let mut idx = Vec::new();
        for k in 0..me.len() {
            let local_min =
                (k == 0 || me[k] <= me[k - 1]) && (k + 1 == me.len() || me[k] <= me[k + 1]);
            if me[k] < target && local_min {
                idx.extend([k.saturating_sub(1), k, (k + 1).min(me.len() - 1)]);
            }
        }
        idx.sort_unstable();
        idx.dedup();
        let xs = resolvent_times(
            &current.a,
            &current.b,
            &idx.iter().map(|&k| report.omega[k]).collect::<Vec<_>>(),
        );
        let new_from = constraints.len();
        for (&k, x) in idx.iter().zip(&xs) {
            let kmat = current.rational_response(report.omega[k]);
            let (ev, u) = eig_h(&hermitian_part(&kmat, cong))?;
            for (r, &lam) in ev.iter().enumerate() {
                if lam >= target {
                    continue;
                }
                // With the congruence S, H_s = S⁻¹ Herm(ΔC X) S⁻¹, so use v' = S⁻¹ v.
                let v: Vec<C64> = (0..l)
                    .map(|i| u[(i, r)] / cong.map_or(1.0, |c| c[i]))
                    .collect();
                let xv: Vec<C64> = (0..n)
                    .map(|s| (0..l).map(|j| x[(s, j)] * v[j]).sum())
                    .collect();
                let mut a = vec![0.0; l * n];
                for i in 0..l {
                    for s in 0..n {
                        a[i * n + s] = (v[i].conj() * xv[s]).re;
                    }
                }
                constraints.push((a, target - lam));
            }
        }
        if constraints.len() == new_from {
            break;
        }
        // Older constraints were linearised about an earlier model: drop them, keep the new set.
        let cons: Vec<(Vec<f64>, f64)> = constraints.drain(..).skip(new_from).collect();
        // If the full set is infeasible (a violating direction that the fixed B cannot reach),
        // fall back to the single most violated constraint; if even that fails, stop with the
        // best model so far (the report then says it is not passive).
        let delta = match solve_qp(&g, gmax, l, n, &cons) {
            Ok(d) => d,
            Err(_) => {
                let worst = cons
                    .iter()
                    .cloned()
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .into_iter()
                    .collect::<Vec<_>>();
                match solve_qp(&g, gmax, l, n, &worst) {
                    Ok(d) => d,
                    Err(_) => break,
                }
            }
        };
        for i in 0..l {
            for s in 0..n {
                current.c[(i, s)] += delta[i * n + s];
            }
        }
        report = check_passivity(&current, &opts.grid, cong, opts.tol)?;
    }
    let fit0 = model.freq_responses(&data.omega);
    let fit1 = current.freq_responses(&data.omega);
    let (mut num, mut den) = (0.0, 0.0);
    for ((a, b), w) in fit0.iter().zip(&fit1).zip(weights) {
        for i in 0..a.nrows() {
            for j in 0..a.ncols() {
                num += w * w * (a[(i, j)] - b[(i, j)]).norm_sqr();
                den += w * w * a[(i, j)].norm_sqr();
            }
        }
    }
    Ok(EnforceResult {
        model: current,
        before,
        after: report,
        iterations,
        relative_change: if den > 0.0 { (num / den).sqrt() } else { 0.0 },
    })
}

/// min ½ δᵀ P δ with P = blockdiag(2G, …, 2G) (+ a tiny ridge), s.t. aᵀ δ ≥ b for each constraint.
fn solve_qp(
    g: &Mat<f64>,
    gmax: f64,
    l: usize,
    n: usize,
    cons: &[(Vec<f64>, f64)],
) -> Result<Vec<f64>> {
    let nv = l * n;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for blk in 0..l {
        for s in 0..n {
            for t in s..n {
                let mut v = 2.0 * g[(s, t)];
                if s == t {
                    v += 1e-9 * gmax;
                }
                if v != 0.0 {
                    pi.push(blk * n + s);
                    pj.push(blk * n + t);
                    pv.push(v);
                }
            }
        }
    }
    let p = CscMatrix::new_from_triplets(nv, nv, pi, pj, pv);
    let q = vec![0.0; nv];
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::with_capacity(cons.len());
    for (r, (a, rhs)) in cons.iter().enumerate() {
        // Normalise each row so the solver tolerances apply uniformly.
        let nrm = a.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
        for (c, &x) in a.iter().enumerate() {
            if x != 0.0 {
                ai.push(r);
                aj.push(c);
                av.push(-x / nrm);
            }
        }
        b.push(-rhs / nrm);
    }
    let a = CscMatrix::new_from_triplets(cons.len(), nv, ai, aj, av);
    let cones: Vec<SupportedConeT<f64>> = vec![NonnegativeConeT(cons.len())];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .presolve_enable(false)
        .build()
        .map_err(|e| IdentError::Numerical(format!("clarabel settings: {e:?}")))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| IdentError::Numerical(format!("clarabel setup: {e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
        s => Err(IdentError::Numerical(format!(
            "passivity QP not solved: {s:?}"
        ))),
    }
}
