//! Weighted linear least-squares refits of B, D (A, C fixed) and of C, D (A, B fixed), in
//! continuous time (thesis Eq. 4.10, written for the continuous-time model; the bilinear map is a
//! bijection between the two model sets, so the minimiser is the same model class).

use crate::error::{IdentError, Result};
use crate::frequency::FrequencyResponse;
use crate::statespace::StateSpace;
use faer::Mat;
use faer::linalg::solvers::Solve;
use num_complex::Complex64 as C64;

/// Minimum-norm least-squares solution of `m x = rhs` through the thin SVD, with the columns of
/// `m` equilibrated first and singular values below `1e-13 σ_max` discarded.
pub(crate) fn lstsq(m: &Mat<f64>, rhs: &Mat<f64>) -> Result<Mat<f64>> {
    let (r, c) = (m.nrows(), m.ncols());
    let scale: Vec<f64> = (0..c)
        .map(|j| {
            let s = (0..r).map(|i| m[(i, j)] * m[(i, j)]).sum::<f64>().sqrt();
            if s > 0.0 { s } else { 1.0 }
        })
        .collect();
    let ms = Mat::from_fn(r, c, |i, j| m[(i, j)] / scale[j]);
    let svd = ms
        .thin_svd()
        .map_err(|e| IdentError::Numerical(format!("SVD in least squares: {e:?}")))?;
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let k = s.nrows();
    let smax = if k > 0 { s[0] } else { 0.0 };
    let uth = u.transpose() * rhs;
    let mut y = Mat::<f64>::zeros(k, rhs.ncols());
    for i in 0..k {
        if s[i] > 1e-13 * smax {
            for j in 0..rhs.ncols() {
                y[(i, j)] = uth[(i, j)] / s[i];
            }
        }
    }
    let x = v * &y;
    let out = Mat::from_fn(c, rhs.ncols(), |i, j| x[(i, j)] / scale[i]);
    if !crate::statespace::all_finite(&out) {
        return Err(IdentError::Numerical(
            "least-squares solution is not finite".into(),
        ));
    }
    Ok(out)
}

/// (iω I − A)⁻¹ M for every frequency (n × cols each).
pub(crate) fn resolvent_times(a: &Mat<f64>, m: &Mat<f64>, omega: &[f64]) -> Vec<Mat<C64>> {
    let n = a.nrows();
    let mc = Mat::<C64>::from_fn(n, m.ncols(), |i, j| C64::new(m[(i, j)], 0.0));
    omega
        .iter()
        .map(|&w| {
            let r = Mat::<C64>::from_fn(n, n, |i, j| {
                C64::new(-a[(i, j)], if i == j { w } else { 0.0 })
            });
            r.partial_piv_lu().solve(&mc)
        })
        .collect()
}

/// C (iω I − A)⁻¹ for every frequency (l × n each).
pub(crate) fn c_resolvent(a: &Mat<f64>, c: &Mat<f64>, omega: &[f64]) -> Vec<Mat<C64>> {
    let at = a.transpose().to_owned();
    let ct = c.transpose().to_owned();
    resolvent_times(&at, &ct, omega)
        .into_iter()
        .map(|x| x.transpose().to_owned())
        .collect()
}

fn check_weights(data: &FrequencyResponse, weights: &[f64]) -> Result<()> {
    if weights.len() != data.len() || weights.iter().any(|w| !w.is_finite() || *w < 0.0) {
        return Err(IdentError::InvalidInput(format!(
            "{} weights for {} frequencies (weights must be finite and >= 0)",
            weights.len(),
            data.len()
        )));
    }
    Ok(())
}

/// Weighted LS estimate of B (and D when `estimate_d`) for fixed A and C:
/// min Σ_k w_k² ‖K_k − C (iω_k I − A)⁻¹ B − D‖²_F.
pub fn fit_b_d(
    a: &Mat<f64>,
    c: &Mat<f64>,
    data: &FrequencyResponse,
    weights: &[f64],
    estimate_d: bool,
) -> Result<(Mat<f64>, Mat<f64>)> {
    check_weights(data, weights)?;
    let (l, m, n, q) = (data.n_outputs(), data.n_inputs(), a.nrows(), data.len());
    if c.nrows() != l || c.ncols() != n {
        return Err(IdentError::Dimension(format!(
            "C is {}x{}, expected {l}x{n}",
            c.nrows(),
            c.ncols()
        )));
    }
    let nu = n + if estimate_d { l } else { 0 };
    let cr = c_resolvent(a, c, &data.omega);
    let mut phi = Mat::<f64>::zeros(2 * l * q, nu);
    let mut rhs = Mat::<f64>::zeros(2 * l * q, m);
    for k in 0..q {
        let w = weights[k];
        for i in 0..l {
            let (re, im) = (2 * (k * l + i), 2 * (k * l + i) + 1);
            for s in 0..n {
                phi[(re, s)] = w * cr[k][(i, s)].re;
                phi[(im, s)] = w * cr[k][(i, s)].im;
            }
            if estimate_d {
                phi[(re, n + i)] = w;
            }
            for j in 0..m {
                rhs[(re, j)] = w * data.k[k][(i, j)].re;
                rhs[(im, j)] = w * data.k[k][(i, j)].im;
            }
        }
    }
    let x = lstsq(&phi, &rhs)?;
    let b = Mat::from_fn(n, m, |i, j| x[(i, j)]);
    let d = if estimate_d {
        Mat::from_fn(l, m, |i, j| x[(n + i, j)])
    } else {
        Mat::zeros(l, m)
    };
    Ok((b, d))
}

/// Weighted LS estimate of C (and D when `estimate_d`) for fixed A and B.
///
/// By duality, `K_kᵀ = Bᵀ (iω_k I − Aᵀ)⁻¹ Cᵀ + Dᵀ`: fitting C and D is fitting the input matrix
/// and feedthrough of the transposed system, which [`fit_b_d`] does (the same least-squares rows).
pub fn fit_c_d(
    a: &Mat<f64>,
    b: &Mat<f64>,
    data: &FrequencyResponse,
    weights: &[f64],
    estimate_d: bool,
) -> Result<(Mat<f64>, Mat<f64>)> {
    let (m, n) = (data.n_inputs(), a.nrows());
    if b.nrows() != n || b.ncols() != m {
        return Err(IdentError::Dimension(format!(
            "B is {}x{}, expected {n}x{m}",
            b.nrows(),
            b.ncols()
        )));
    }
    let transposed = FrequencyResponse {
        omega: data.omega.clone(),
        k: data.k.iter().map(|k| k.transpose().to_owned()).collect(),
    };
    let (ct, dt) = fit_b_d(
        &a.transpose().to_owned(),
        &b.transpose().to_owned(),
        &transposed,
        weights,
        estimate_d,
    )?;
    Ok((ct.transpose().to_owned(), dt.transpose().to_owned()))
}

/// Refits B, D then C, D for fixed A, alternating `sweeps` times (each step cannot increase the
/// weighted error, because each solves its LS problem exactly).
pub fn refit_bc(
    model: &StateSpace,
    data: &FrequencyResponse,
    weights: &[f64],
    estimate_d: bool,
    sweeps: usize,
) -> Result<StateSpace> {
    let mut out = model.clone();
    for _ in 0..sweeps.max(1) {
        let (b, d) = fit_b_d(&out.a, &out.c, data, weights, estimate_d)?;
        out.b = b;
        out.d = d;
        let (c, d) = fit_c_d(&out.a, &out.b, data, weights, estimate_d)?;
        out.c = c;
        out.d = d;
    }
    Ok(out)
}
