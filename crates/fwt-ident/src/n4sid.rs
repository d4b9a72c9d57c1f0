//! Frequency-domain subspace identification (N4SID) of a MIMO model from frequency-response
//! samples, through the bilinear map to discrete time and back (thesis Eq. 4.1–4.11).

use crate::error::{IdentError, Result};
use crate::frequency::FrequencyResponse;
use crate::lsfit::{fit_b_d, lstsq};
use crate::statespace::StateSpace;
use faer::Mat;
use faer::linalg::solvers::Solve;
use num_complex::Complex64 as C64;

/// How the model order n is chosen.
#[derive(Clone, Debug)]
pub enum Order {
    /// Exactly this many states.
    Fixed(usize),
    /// The number of singular values of the projected data (Eq. 4.8) above `rel_tol` times the
    /// largest one, at most `max`.
    FromSingularValues { rel_tol: f64, max: usize },
}

/// Options of [`n4sid`].
#[derive(Clone, Debug)]
pub struct N4sidOptions {
    pub order: Order,
    /// Per-frequency weights (default 1); they multiply the residuals of Eq. 4.7 and 4.10.
    pub weights: Option<Vec<f64>>,
    /// Number of block rows p of the data matrices (Eq. 4.6); default max(n + 1, 2 n), reduced if
    /// the data are too few. Must exceed n.
    pub horizon: Option<usize>,
    /// Sampling period Tsp (s) of the bilinear map (Eq. 4.2); default 2 / sqrt(ω_min ω_max),
    /// which maps the geometric centre of the band to ω_d = π/2.
    pub sampling_period: Option<f64>,
    /// Estimate D (true) or force D = 0 for a strictly proper model (false).
    pub estimate_d: bool,
}

impl N4sidOptions {
    /// A strictly proper model of order n, unit weights, default horizon and sampling period.
    pub fn with_order(n: usize) -> Self {
        Self { order: Order::Fixed(n), weights: None, horizon: None, sampling_period: None, estimate_d: false }
    }
}

/// The identified model and the by-products useful for choosing the order.
#[derive(Clone, Debug)]
pub struct N4sidResult {
    pub model: StateSpace,
    /// Singular values of the projected data matrix (Eq. 4.8), decreasing.
    pub singular_values: Vec<f64>,
    pub horizon: usize,
    pub sampling_period: f64,
}

/// Identifies a continuous-time model from `data` (thesis Sec. 4.2.1, steps 1–3).
///
/// Steps: map ω_k to ω_d,k = 2 atan(ω_k Tsp / 2) (Eq. 4.2); build the real data equation
/// G = O X + Γ W (Eq. 4.6–4.7) with the per-frequency weights on its columns; remove Γ W by an
/// LQ factorisation of [W; G] (the lower-right block L22 spans the range of G W⊥, avoiding the
/// explicit projector); take the n dominant left singular vectors as Ô (Eq. 4.8); A_d from the
/// shift structure (Eq. 4.9) and C_d = J3 Ô; convert A_d, C_d to continuous time (Eq. 4.11);
/// solve the weighted LS problem of Eq. 4.10 for B (and D) directly in continuous time.
pub fn n4sid(data: &FrequencyResponse, opts: &N4sidOptions) -> Result<N4sidResult> {
    let (l, m, q) = (data.n_outputs(), data.n_inputs(), data.len());
    let weights = match &opts.weights {
        Some(w) => {
            if w.len() != q || w.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(IdentError::InvalidInput(format!("{} weights for {q} frequencies (finite, >= 0)", w.len())));
            }
            w.clone()
        }
        None => vec![1.0; q],
    };
    let n_req = match opts.order {
        Order::Fixed(n) => n,
        Order::FromSingularValues { max, .. } => max,
    };
    if n_req == 0 {
        return Err(IdentError::InvalidInput("model order must be at least 1".into()));
    }
    // The LQ needs at least as many columns (2 m q) as rows ((m + l) p).
    let p_max = (2 * m * q) / (m + l);
    let p = opts.horizon.unwrap_or((2 * n_req).max(n_req + 1)).min(p_max);
    if p <= n_req || l * (p - 1) < n_req {
        return Err(IdentError::InvalidInput(format!(
            "order {n_req} needs a horizon p > n with l (p - 1) >= n; p = {p} ({q} frequencies, {l} outputs, {m} inputs)"
        )));
    }
    let (wmin, wmax) = (data.omega[0], data.omega[q - 1]);
    let tsp = opts.sampling_period.unwrap_or(2.0 / (wmin * wmax).sqrt());
    if !(tsp.is_finite() && tsp > 0.0) {
        return Err(IdentError::InvalidInput(format!("sampling period {tsp} must be positive")));
    }
    let z: Vec<C64> = data.omega.iter().map(|&w| C64::from_polar(1.0, 2.0 * (w * tsp / 2.0).atan())).collect();

    // Rows: [W (m p); G (l p)], columns: Re parts of the m q complex columns, then Im parts.
    let rows = (m + l) * p;
    let cols = 2 * m * q;
    let mut stacked_t = Mat::<f64>::zeros(cols, rows); // transposed, so the LQ is a QR
    for k in 0..q {
        let w = weights[k];
        let mut zr = C64::new(1.0, 0.0);
        for r in 0..p {
            for j in 0..m {
                let col = k * m + j;
                // W block r: z^r I_m
                let wv = zr * w;
                stacked_t[(col, r * m + j)] = wv.re;
                stacked_t[(col + m * q, r * m + j)] = wv.im;
                // G block r: z^r K_k
                for i in 0..l {
                    let g = zr * data.k[k][(i, j)] * w;
                    stacked_t[(col, m * p + r * l + i)] = g.re;
                    stacked_t[(col + m * q, m * p + r * l + i)] = g.im;
                }
            }
            zr *= z[k];
        }
    }
    let qr = stacked_t.qr();
    let rmat = qr.R();
    // L = Rᵀ; L22 = (R22)ᵀ, the lower-right l p × l p block.
    let l22 = Mat::<f64>::from_fn(l * p, l * p, |i, j| if j <= i { rmat[(m * p + j, m * p + i)] } else { 0.0 });
    let svd = l22.thin_svd().map_err(|e| IdentError::Numerical(format!("SVD of the projected data: {e:?}")))?;
    let sv: Vec<f64> = (0..svd.S().column_vector().nrows()).map(|i| svd.S().column_vector()[i]).collect();
    let n = match opts.order {
        Order::Fixed(n) => n,
        Order::FromSingularValues { rel_tol, max } => sv.iter().take(max).filter(|s| **s > rel_tol * sv[0]).count().max(1),
    };
    if n > sv.len() {
        return Err(IdentError::InvalidInput(format!("order {n} exceeds the rank bound {}", sv.len())));
    }
    let u = svd.U();
    let obs = Mat::<f64>::from_fn(l * p, n, |i, j| u[(i, j)] * sv[j].sqrt());
    let upper = Mat::<f64>::from_fn(l * (p - 1), n, |i, j| obs[(i, j)]);
    let lower = Mat::<f64>::from_fn(l * (p - 1), n, |i, j| obs[(i + l, j)]);
    let ad = lstsq(&upper, &lower)?;
    let cd = Mat::<f64>::from_fn(l, n, |i, j| obs[(i, j)]);

    // Back to continuous time (Eq. 4.11): A = (2/T)(A_d + I)⁻¹(A_d − I), C = (2/√T) C_d (A_d + I)⁻¹.
    let ident = Mat::<f64>::identity(n, n);
    let adp = &ad + &ident;
    let lu = adp.partial_piv_lu();
    let a = lu.solve(&(&ad - &ident)) * faer::Scale(2.0 / tsp);
    let c = &cd * lu.solve(&ident) * faer::Scale(2.0 / tsp.sqrt());
    if !crate::statespace::all_finite(&a) || !crate::statespace::all_finite(&c) {
        return Err(IdentError::Numerical("A_d has an eigenvalue at −1 (bilinear map undefined); change the sampling period".into()));
    }
    let (b, d) = fit_b_d(&a, &c, data, &weights, opts.estimate_d)?;
    let model = StateSpace::new(a, b, c, d)?;
    Ok(N4sidResult { model, singular_values: sv, horizon: p, sampling_period: tsp })
}
