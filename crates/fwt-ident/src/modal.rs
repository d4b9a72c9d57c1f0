//! Modal and real Jordan forms (thesis Eq. 2.8–2.10), stability enforcement and pruning of
//! lightly damped poles, with least-squares refits of B and C.

use crate::error::{IdentError, Result};
use crate::frequency::FrequencyResponse;
use crate::lsfit::refit_bc;
use crate::statespace::StateSpace;
use faer::Mat;
use faer::linalg::solvers::Solve;
use num_complex::Complex64 as C64;

/// One mode of a model in real Jordan form: a real pole (1 state) or a complex-conjugate pair
/// σ ± iς, ς > 0 (2 states, block [[σ, ς], [−ς, σ]] of Eq. 2.10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// The pole (for a pair, the one with positive imaginary part), 1/s.
    pub pole: C64,
    /// Index of the mode's first state.
    pub offset: usize,
    /// 1 (real pole) or 2 (complex pair).
    pub size: usize,
}

impl Mode {
    /// Damping ratio −Re(p)/|p| (thesis Sec. 2.2.1.1).
    pub fn damping_ratio(&self) -> f64 {
        damping_ratio(self.pole)
    }
    /// |p| (rad/s).
    pub fn natural_frequency(&self) -> f64 {
        self.pole.norm()
    }
}

/// −Re(p)/|p|; 1 for p = 0 by convention is avoided: returns 0 for p = 0.
pub fn damping_ratio(p: C64) -> f64 {
    let r = p.norm();
    if r > 0.0 { -p.re / r } else { 0.0 }
}

/// A model in complex diagonal (modal) form: dξ/dt = diag(poles) ξ + B_m u, y = C_m ξ + D u.
#[derive(Clone, Debug)]
pub struct ModalForm {
    pub poles: Vec<C64>,
    pub b: Mat<C64>,
    pub c: Mat<C64>,
    pub d: Mat<f64>,
    pub time_advance: f64,
}

/// The model in real Jordan form (Eq. 2.8–2.10): A block diagonal with 1×1 real poles first
/// (sorted by |p|) then 2×2 blocks [[σ, ς], [−ς, σ]] (sorted by |p|), with the list of modes.
///
/// The transformation is built from the eigenvectors of A: for p = σ + iς with eigenvector
/// v = v_r + i v_i, A [v_r v_i] = [v_r v_i] [[σ, ς], [−ς, σ]], so T = [v_r v_i ...] is real.
/// A is then set to the exact block-diagonal matrix of the poles, B ← T⁻¹B, C ← C T.
pub fn real_jordan(model: &StateSpace) -> Result<(StateSpace, Vec<Mode>)> {
    let n = model.n_states();
    if n == 0 {
        return Ok((model.clone(), Vec::new()));
    }
    // The fields are public: a model read from a file or edited may carry NaN/inf, which would
    // make the eigen-decomposition and the ordering below meaningless.
    for (name, m) in [("A", &model.a), ("B", &model.b), ("C", &model.c)] {
        if !crate::statespace::all_finite(m) {
            return Err(IdentError::InvalidInput(format!(
                "real Jordan form: matrix {name} has non-finite entries"
            )));
        }
    }
    let evd = model
        .a
        .eigen()
        .map_err(|e| IdentError::Numerical(format!("eigen-decomposition of A: {e:?}")))?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let lam: Vec<C64> = (0..n).map(|i| s[i]).collect();
    if lam.iter().any(|p| !(p.re.is_finite() && p.im.is_finite())) {
        return Err(IdentError::Numerical(
            "eigen-decomposition of A gave non-finite poles".into(),
        ));
    }
    let scale = lam.iter().map(|p| p.norm()).fold(0.0, f64::max).max(1e-300);
    let tol = 1e-9 * scale;
    let mut used = vec![false; n];
    let mut reals = Vec::new(); // (pole, index)
    let mut pairs = Vec::new(); // (pole with Im > 0, index)
    for i in 0..n {
        if used[i] {
            continue;
        }
        if lam[i].im.abs() <= tol {
            used[i] = true;
            reals.push((C64::new(lam[i].re, 0.0), i));
        } else {
            // Find the conjugate partner.
            let target = lam[i].conj();
            let partner = (0..n)
                .filter(|&j| j != i && !used[j])
                .min_by(|&a, &b| {
                    (lam[a] - target)
                        .norm()
                        .total_cmp(&(lam[b] - target).norm())
                })
                .ok_or_else(|| {
                    IdentError::Numerical("unpaired complex eigenvalue of a real matrix".into())
                })?;
            used[i] = true;
            used[partner] = true;
            let (pos, idx) = if lam[i].im > 0.0 {
                (lam[i], i)
            } else {
                (lam[partner], partner)
            };
            // Use the average of the pair so the block is exactly a conjugate pair.
            let other = if idx == i { lam[partner] } else { lam[i] };
            let p = C64::new(0.5 * (pos.re + other.re), 0.5 * (pos.im - other.im));
            pairs.push((p, idx));
        }
    }
    reals.sort_by(|a, b| a.0.norm().total_cmp(&b.0.norm()));
    pairs.sort_by(|a, b| a.0.norm().total_cmp(&b.0.norm()));
    let mut t = Mat::<f64>::zeros(n, n);
    let mut a = Mat::<f64>::zeros(n, n);
    let mut modes = Vec::with_capacity(reals.len() + pairs.len());
    let mut col = 0;
    for &(p, idx) in &reals {
        // Rotate the (possibly complex-phased) eigenvector to be real.
        let imax = (0..n)
            .max_by(|&x, &y| u[(x, idx)].norm().total_cmp(&u[(y, idx)].norm()))
            .unwrap();
        let ph = u[(imax, idx)].conj() / u[(imax, idx)].norm();
        let v: Vec<f64> = (0..n).map(|r| (u[(r, idx)] * ph).re).collect();
        let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for r in 0..n {
            t[(r, col)] = v[r] / nv;
        }
        a[(col, col)] = p.re;
        modes.push(Mode {
            pole: p,
            offset: col,
            size: 1,
        });
        col += 1;
    }
    for &(p, idx) in &pairs {
        let nv = (0..n).map(|r| u[(r, idx)].norm_sqr()).sum::<f64>().sqrt();
        for r in 0..n {
            t[(r, col)] = u[(r, idx)].re / nv;
            t[(r, col + 1)] = u[(r, idx)].im / nv;
        }
        a[(col, col)] = p.re;
        a[(col, col + 1)] = p.im;
        a[(col + 1, col)] = -p.im;
        a[(col + 1, col + 1)] = p.re;
        modes.push(Mode {
            pole: p,
            offset: col,
            size: 2,
        });
        col += 2;
    }
    let lu = t.partial_piv_lu();
    let b = lu.solve(&model.b);
    let c = &model.c * &t;
    if !crate::statespace::all_finite(&b) {
        return Err(IdentError::Numerical(
            "eigenvector matrix is singular (defective A); real Jordan form undefined".into(),
        ));
    }
    let mut out = model.clone();
    out.a = a;
    out.b = b;
    out.c = c;
    Ok((out, modes))
}

/// The complex modal form (the diagonal form before Eq. 2.8), from the real Jordan form with
/// the inverse of the transformation of Eq. 2.9.
pub fn modal_form(model: &StateSpace) -> Result<ModalForm> {
    let (rj, modes) = real_jordan(model)?;
    let n = rj.n_states();
    let (l, m) = (rj.n_outputs(), rj.n_inputs());
    let mut poles = Vec::with_capacity(n);
    let mut b = Mat::<C64>::zeros(n, m);
    let mut c = Mat::<C64>::zeros(l, n);
    let mut k = 0;
    for md in &modes {
        if md.size == 1 {
            poles.push(md.pole);
            for j in 0..m {
                b[(k, j)] = C64::new(rj.b[(md.offset, j)], 0.0);
            }
            for i in 0..l {
                c[(i, k)] = C64::new(rj.c[(i, md.offset)], 0.0);
            }
            k += 1;
        } else {
            poles.push(md.pole);
            poles.push(md.pole.conj());
            for j in 0..m {
                let (b1, b2) = (rj.b[(md.offset, j)], rj.b[(md.offset + 1, j)]);
                b[(k, j)] = C64::new(0.5 * b1, -0.5 * b2);
                b[(k + 1, j)] = C64::new(0.5 * b1, 0.5 * b2);
            }
            for i in 0..l {
                let (g1, g2) = (rj.c[(i, md.offset)], rj.c[(i, md.offset + 1)]);
                c[(i, k)] = C64::new(g1, g2);
                c[(i, k + 1)] = C64::new(g1, -g2);
            }
            k += 2;
        }
    }
    Ok(ModalForm {
        poles,
        b,
        c,
        d: rj.d.clone(),
        time_advance: rj.time_advance,
    })
}

/// Keeps only the modes with `keep[i]` of a model in real Jordan form (rows/columns removed).
pub fn keep_modes(rj: &StateSpace, modes: &[Mode], keep: &[bool]) -> (StateSpace, Vec<Mode>) {
    let mut idx = Vec::new();
    let mut new_modes = Vec::new();
    for (md, &k) in modes.iter().zip(keep) {
        if k {
            new_modes.push(Mode {
                pole: md.pole,
                offset: idx.len(),
                size: md.size,
            });
            idx.extend(md.offset..md.offset + md.size);
        }
    }
    let n = idx.len();
    let mut out = rj.clone();
    out.a = Mat::from_fn(n, n, |i, j| rj.a[(idx[i], idx[j])]);
    out.b = Mat::from_fn(n, rj.n_inputs(), |i, j| rj.b[(idx[i], j)]);
    out.c = Mat::from_fn(rj.n_outputs(), n, |i, j| rj.c[(i, idx[j])]);
    (out, new_modes)
}

/// What to do with poles in the closed right half-plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnstableRule {
    /// p → −|Re p| + i Im p (mirror about the imaginary axis).
    Reflect,
    /// Remove the mode.
    Remove,
}

/// Pruning of lightly damped modes (thesis Sec. 2.2.1.1).
#[derive(Clone, Copy, Debug)]
pub struct PruneRule {
    /// Modes with damping ratio below this are removed (thesis: 0.05).
    pub min_damping_ratio: f64,
    /// Only modes with |p| at or above this (rad/s) are candidates; lightly damped modes below
    /// it are kept as physical (e.g. moonpool resonances inside the reliable band). 0 applies
    /// the thesis' rule to all modes.
    pub min_frequency: f64,
    /// Modes with damping ratio below this floor are removed at every frequency: their
    /// half-power bandwidth 2ζω is far below the sample spacing, so the data cannot determine
    /// them (e.g. an undamped sloshing pole fitted to a single-sample spike). 0: no floor.
    pub floor_damping_ratio: f64,
}

/// Options of [`postprocess`].
#[derive(Clone, Debug)]
pub struct PostOptions {
    pub unstable: UnstableRule,
    pub prune: Option<PruneRule>,
    /// Estimate D in the refits (false: D = 0).
    pub estimate_d: bool,
    /// Alternating B/C least-squares sweeps after the poles are changed (0: no refit).
    pub refit_sweeps: usize,
}

impl Default for PostOptions {
    fn default() -> Self {
        Self {
            unstable: UnstableRule::Reflect,
            prune: None,
            estimate_d: false,
            refit_sweeps: 2,
        }
    }
}

/// The post-processed model (real Jordan form) and what was changed.
#[derive(Clone, Debug)]
pub struct PostResult {
    pub model: StateSpace,
    pub modes: Vec<Mode>,
    /// Unstable poles found (before reflection/removal).
    pub unstable_poles: Vec<C64>,
    /// Poles removed by pruning.
    pub pruned_poles: Vec<C64>,
}

/// Stability guarantee and pruning (thesis Sec. 2.2.1.1): converts to real Jordan form,
/// reflects or removes unstable poles, removes lightly damped poles per `prune`, then refits B
/// and C by least squares against `data` with `weights`. The result is always stable.
pub fn postprocess(
    model: &StateSpace,
    data: &FrequencyResponse,
    weights: &[f64],
    opts: &PostOptions,
) -> Result<PostResult> {
    let (mut rj, modes) = real_jordan(model)?;
    let mut keep = vec![true; modes.len()];
    let mut unstable_poles = Vec::new();
    let mut pruned_poles = Vec::new();
    let mut changed = false;
    for (k, md) in modes.iter().enumerate() {
        if md.pole.re >= 0.0 {
            unstable_poles.push(md.pole);
            changed = true;
            match opts.unstable {
                UnstableRule::Remove => keep[k] = false,
                UnstableRule::Reflect => {
                    // A pole exactly on the axis is moved to a small damping instead of staying marginal.
                    let re = -md.pole.re.abs().max(1e-6 * md.pole.norm().max(1e-6));
                    let o = md.offset;
                    rj.a[(o, o)] = re;
                    if md.size == 2 {
                        rj.a[(o + 1, o + 1)] = re;
                    }
                }
            }
        }
    }
    let modes: Vec<Mode> = modes
        .iter()
        .map(|md| {
            let o = md.offset;
            Mode {
                pole: C64::new(rj.a[(o, o)], md.pole.im),
                ..*md
            }
        })
        .collect();
    if let Some(rule) = opts.prune {
        for (k, md) in modes.iter().enumerate() {
            let z = md.damping_ratio();
            if keep[k]
                && (z < rule.floor_damping_ratio
                    || (z < rule.min_damping_ratio && md.natural_frequency() >= rule.min_frequency))
            {
                keep[k] = false;
                pruned_poles.push(md.pole);
                changed = true;
            }
        }
    }
    let (mut out, modes) = keep_modes(&rj, &modes, &keep);
    if changed && opts.refit_sweeps > 0 && out.n_states() > 0 {
        out = refit_bc(&out, data, weights, opts.estimate_d, opts.refit_sweeps)?;
    }
    Ok(PostResult {
        model: out,
        modes,
        unstable_poles,
        pruned_poles,
    })
}

#[cfg(test)]
mod nan_tests {
    use super::*;

    // Regression (issue 19): a NaN in A reached `partial_cmp(..).unwrap()` and panicked.
    #[test]
    fn a_nan_in_a_is_an_error_not_a_panic() {
        let mut a = Mat::<f64>::zeros(2, 2);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -4.0;
        a[(1, 1)] = -0.4;
        let mut m = StateSpace::strictly_proper(a, Mat::ones(2, 1), Mat::ones(1, 2)).unwrap();
        assert_eq!(real_jordan(&m).unwrap().1.len(), 1);
        m.a[(1, 1)] = f64::NAN;
        let e = real_jordan(&m).unwrap_err();
        assert!(matches!(e, IdentError::InvalidInput(_)), "{e}");
        assert!(e.to_string().contains("matrix A"), "{e}");
    }
}
