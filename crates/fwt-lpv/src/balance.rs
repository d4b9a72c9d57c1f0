//! Gramians and the balanced realisation (thesis 4.2.2.2, Eq. 4.12-4.19).
//!
//! Controllability and observability Gramians of a stable model (Eq. 4.13-4.14):
//! `A Wc + Wc Aᵀ + B Bᵀ = 0`, `Aᵀ Wo + Wo A + Cᵀ C = 0`, solved by the matrix sign-function
//! Newton iteration (Roberts) because faer has no Lyapunov solver. The balancing transformation
//! (square-root method): `Wc = Lc Lcᵀ`, `Wo = Lo Loᵀ` (Cholesky), `Loᵀ Lc = U Σ Vᵀ` (SVD),
//! `T = Lc V Σ^(-1/2)`, `T⁻¹ = Σ^(-1/2) Uᵀ Loᵀ`, so that both Gramians of
//! `(T⁻¹ A T, T⁻¹ B, C T)` equal `Σ`, the Hankel singular values in decreasing order.

use crate::error::{LpvError, Result};
use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, Side};
use fwt_ident::StateSpace;

/// Solves `A X + X Aᵀ + Q = 0` for a stable `A` (all eigenvalues in the open left half plane)
/// by the scaled sign-function iteration `A ← (A/c + c A⁻¹)/2`, `Q ← (Q/c + c A⁻¹ Q A⁻ᵀ)/2`,
/// `X = Q∞ / 2` (A converges to −I).
pub fn lyapunov(a: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    if a.ncols() != n || q.nrows() != n || q.ncols() != n {
        return Err(LpvError::Dimension(format!(
            "Lyapunov equation with A {}x{} and Q {}x{}",
            a.nrows(),
            a.ncols(),
            q.nrows(),
            q.ncols()
        )));
    }
    let mut ak = a.clone();
    let mut qk = q.clone();
    for _ in 0..100 {
        let lu = ak.partial_piv_lu();
        let inv = lu.inverse();
        // Determinant scaling speeds up the first iterations when |eigenvalues| are far from 1.
        let log_det: f64 = (0..n).map(|i| lu.U()[(i, i)].abs().ln()).sum();
        let c = (log_det / n as f64).exp();
        if !c.is_finite() || c == 0.0 {
            return Err(LpvError::Numerical(
                "singular A in the Lyapunov iteration".into(),
            ));
        }
        let a_next = (&ak * (1.0 / c) + &inv * c) * 0.5;
        let q_next = (&qk * (1.0 / c) + &inv * &qk * inv.transpose() * c) * 0.5;
        let change = (&a_next - &ak).norm_l2() / a_next.norm_l2().max(1e-300);
        ak = a_next;
        qk = q_next;
        if change < 1e-13 {
            let minus_identity = (&ak + Mat::<f64>::identity(n, n)).norm_l2();
            if minus_identity > 1e-8 * (n as f64).sqrt() {
                return Err(LpvError::Numerical(
                    "Lyapunov equation needs a stable A (sign iteration did not reach -I)".into(),
                ));
            }
            let x = &qk * 0.5;
            // Symmetrise: rounding leaves a tiny skew part.
            return Ok((&x + x.transpose()) * 0.5);
        }
    }
    Err(LpvError::Numerical(
        "sign-function iteration did not converge in 100 steps".into(),
    ))
}

/// Controllability Gramian `Wc` (Eq. 4.13).
pub fn controllability_gramian(m: &StateSpace) -> Result<Mat<f64>> {
    lyapunov(&m.a, &(&m.b * m.b.transpose()))
}

/// Observability Gramian `Wo` (Eq. 4.14).
pub fn observability_gramian(m: &StateSpace) -> Result<Mat<f64>> {
    lyapunov(&m.a.transpose().to_owned(), &(m.c.transpose() * &m.c))
}

/// A model in its balanced basis.
#[derive(Clone, Debug)]
pub struct Balanced {
    /// `(T⁻¹ A T, T⁻¹ B, C T, D)`.
    pub model: StateSpace,
    /// Hankel singular values, decreasing (the common diagonal Gramian, Eq. 4.19).
    pub hankel_singular_values: Vec<f64>,
    /// The transformation `x = T z` from the balanced state `z` to the original state `x`.
    pub transformation: Mat<f64>,
}

/// Balanced realisation by the square-root method. Fails when a Gramian is not positive
/// definite (the model is not minimal: remove the uncontrollable or unobservable states first).
pub fn balanced_realisation(m: &StateSpace) -> Result<Balanced> {
    let n = m.n_states();
    let wc = controllability_gramian(m)?;
    let wo = observability_gramian(m)?;
    let lc = wc
        .llt(Side::Lower)
        .map_err(|e| LpvError::Numerical(format!("controllability Gramian not positive definite ({e:?}): the model is not controllable")))?
        .L()
        .to_owned();
    let lo = wo
        .llt(Side::Lower)
        .map_err(|e| {
            LpvError::Numerical(format!(
                "observability Gramian not positive definite ({e:?}): the model is not observable"
            ))
        })?
        .L()
        .to_owned();
    let product = lo.transpose() * &lc;
    let svd = product
        .thin_svd()
        .map_err(|e| LpvError::Numerical(format!("SVD of Lo^T Lc: {e:?}")))?;
    let s: Vec<f64> = (0..n).map(|i| svd.S().column_vector()[i]).collect();
    if s.iter().any(|&x| !(x > 0.0)) {
        return Err(LpvError::Numerical("zero Hankel singular value".into()));
    }
    let t = Mat::from_fn(n, n, |i, j| {
        (0..n).map(|k| lc[(i, k)] * svd.V()[(k, j)]).sum::<f64>() / s[j].sqrt()
    });
    let t_inv = Mat::from_fn(n, n, |i, j| {
        (0..n).map(|k| svd.U()[(k, i)] * lo[(j, k)]).sum::<f64>() / s[i].sqrt()
    });
    let mut model = m.clone();
    model.a = &t_inv * &m.a * &t;
    model.b = &t_inv * &m.b;
    model.c = &m.c * &t;
    Ok(Balanced {
        model,
        hankel_singular_values: s,
        transformation: t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> StateSpace {
        // Two lightly damped modes, coupled, in an arbitrary (non-modal) basis.
        let a = Mat::from_fn(4, 4, |i, j| {
            [
                [-0.2, 2.0, 0.3, 0.0],
                [-2.0, -0.3, 0.0, 0.5],
                [0.1, 0.0, -0.8, 6.0],
                [0.0, -0.2, -6.0, -0.5],
            ][i][j]
        });
        let b = Mat::from_fn(4, 1, |i, _| [1.0, 0.5, -0.3, 2.0][i]);
        let c = Mat::from_fn(1, 4, |_, j| [0.7, -1.2, 0.4, 0.9][j]);
        StateSpace::strictly_proper(a, b, c).unwrap()
    }

    #[test]
    fn lyapunov_residual_vanishes_and_scalar_case_is_exact() {
        let m = example();
        let q = &m.b * m.b.transpose();
        let x = lyapunov(&m.a, &q).unwrap();
        let r = &m.a * &x + &x * m.a.transpose() + &q;
        assert!(
            r.norm_l2() < 1e-10 * q.norm_l2(),
            "residual {}",
            r.norm_l2()
        );
        // a x + x a + q = 0 -> x = -q / (2 a)
        let x1 = lyapunov(
            &Mat::from_fn(1, 1, |_, _| -0.25),
            &Mat::from_fn(1, 1, |_, _| 3.0),
        )
        .unwrap();
        assert!((x1[(0, 0)] - 6.0).abs() < 1e-12);
    }

    #[test]
    fn unstable_a_is_refused() {
        let a = Mat::from_fn(2, 2, |i, j| [[0.1, 1.0], [-1.0, 0.1]][i][j]);
        assert!(lyapunov(&a, &Mat::identity(2, 2)).is_err());
    }

    #[test]
    fn balanced_gramians_are_equal_and_diagonal_and_response_is_kept() {
        let m = example();
        let bal = balanced_realisation(&m).unwrap();
        let wc = controllability_gramian(&bal.model).unwrap();
        let wo = observability_gramian(&bal.model).unwrap();
        let s = &bal.hankel_singular_values;
        for i in 0..4 {
            for j in 0..4 {
                let expect = if i == j { s[i] } else { 0.0 };
                assert!((wc[(i, j)] - expect).abs() < 1e-9 * s[0], "Wc {i}{j}");
                assert!((wo[(i, j)] - expect).abs() < 1e-9 * s[0], "Wo {i}{j}");
            }
        }
        assert!(s.windows(2).all(|w| w[0] >= w[1]));
        for w in [0.3, 2.0, 6.0] {
            let d = m.freq_response(w)[(0, 0)] - bal.model.freq_response(w)[(0, 0)];
            assert!(d.norm() < 1e-10 * m.freq_response(w)[(0, 0)].norm());
        }
    }
}
