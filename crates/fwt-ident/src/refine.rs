//! Refinement of an identified model by frequency-domain output-error minimisation (the
//! "subsequent refinement step" of N4SID-based tools such as MATLAB's `ssest`, thesis Sec. 4.2.1).
//!
//! The model is kept in real Jordan form (Eq. 2.10) and the weighted error
//! E = Σ_k w_k² ‖K_k − C (iω_k I − A)⁻¹ B − D‖²_F is reduced by block-coordinate descent:
//! an exact LS solve for B (and D), an exact LS solve for C (and D), and a Levenberg–Marquardt
//! step on the poles (σ, ς of each block) with B, C fixed. Every accepted step lowers E. Poles are
//! kept in the left half-plane (Re p ≤ −1e-4 |p|), so the result stays stable.

use crate::error::Result;
use crate::frequency::FrequencyResponse;
use crate::lsfit::{fit_b_d, fit_c_d, lstsq};
use crate::modal::Mode;
use crate::statespace::StateSpace;
use faer::Mat;
use num_complex::Complex64 as C64;

/// Result of [`refine`]: the refined model (real Jordan form), its modes and E per iteration.
#[derive(Clone, Debug)]
pub struct Refined {
    pub model: StateSpace,
    pub modes: Vec<Mode>,
    pub cost_history: Vec<f64>,
}

/// Block-diagonal resolvent (iωI − A)⁻¹ of a real Jordan A, as one small complex block per mode.
fn block_resolvent(mode: &Mode, w: f64) -> [[C64; 2]; 2] {
    let s = C64::new(-mode.pole.re, w); // iω − σ
    if mode.size == 1 {
        return [
            [s.inv(), C64::new(0.0, 0.0)],
            [C64::new(0.0, 0.0), C64::new(0.0, 0.0)],
        ];
    }
    let q = mode.pole.im;
    let det = s * s + q * q;
    [
        [s / det, C64::new(q, 0.0) / det],
        [C64::new(-q, 0.0) / det, s / det],
    ]
}

struct Evaluated {
    /// X_k B per frequency (n × m) and C X_k (l × n).
    xb: Vec<Mat<C64>>,
    cx: Vec<Mat<C64>>,
    cost: f64,
}

fn evaluate(
    model: &StateSpace,
    modes: &[Mode],
    data: &FrequencyResponse,
    weights: &[f64],
) -> Evaluated {
    let (n, m, l) = (model.n_states(), model.n_inputs(), model.n_outputs());
    let mut xb = Vec::with_capacity(data.len());
    let mut cx = Vec::with_capacity(data.len());
    let mut cost = 0.0;
    for (k, &w) in data.omega.iter().enumerate() {
        let mut xbk = Mat::<C64>::zeros(n, m);
        let mut cxk = Mat::<C64>::zeros(l, n);
        for md in modes {
            let r = block_resolvent(md, w);
            let o = md.offset;
            for a in 0..md.size {
                for b in 0..md.size {
                    for j in 0..m {
                        xbk[(o + a, j)] += r[a][b] * model.b[(o + b, j)];
                    }
                    for i in 0..l {
                        cxk[(i, o + b)] += model.c[(i, o + a)] * r[a][b];
                    }
                }
            }
        }
        let wk = weights[k];
        for i in 0..l {
            for j in 0..m {
                let mut y = C64::new(model.d[(i, j)], 0.0);
                for s in 0..n {
                    y += model.c[(i, s)] * xbk[(s, j)];
                }
                cost += wk * wk * (y - data.k[k][(i, j)]).norm_sqr();
            }
        }
        xb.push(xbk);
        cx.push(cxk);
    }
    Evaluated { xb, cx, cost }
}

fn set_poles(model: &mut StateSpace, modes: &mut [Mode], params: &[f64]) {
    let mut p = 0;
    for md in modes.iter_mut() {
        let o = md.offset;
        let mag = C64::new(params[p], if md.size == 2 { params[p + 1] } else { 0.0 }).norm();
        let sigma = params[p].min(-1e-4 * mag.max(1e-6));
        model.a[(o, o)] = sigma;
        if md.size == 2 {
            let q = params[p + 1].abs().max(1e-6);
            model.a[(o, o + 1)] = q;
            model.a[(o + 1, o)] = -q;
            model.a[(o + 1, o + 1)] = sigma;
            md.pole = C64::new(sigma, q);
            p += 2;
        } else {
            md.pole = C64::new(sigma, 0.0);
            p += 1;
        }
    }
}

fn pole_params(modes: &[Mode]) -> Vec<f64> {
    let mut v = Vec::new();
    for md in modes {
        v.push(md.pole.re);
        if md.size == 2 {
            v.push(md.pole.im);
        }
    }
    v
}

/// Joint Levenberg–Marquardt on (poles, B, C) with D fixed, `iterations` steps, from a model in
/// real Jordan form. Analytic Jacobian: ∂K/∂B_sj = C X e_s e_jᵀ, ∂K/∂C_is = e_i e_sᵀ X B,
/// ∂K/∂(σ, ς) = C X (∂A) X B.
pub fn refine_joint(
    model: &StateSpace,
    modes: &[Mode],
    data: &FrequencyResponse,
    weights: &[f64],
    iterations: usize,
) -> Result<Refined> {
    let mut model = model.clone();
    let mut modes = modes.to_vec();
    let (n, m, l) = (model.n_states(), model.n_inputs(), model.n_outputs());
    let mut history = vec![evaluate(&model, &modes, data, weights).cost];
    if n == 0 {
        return Ok(Refined {
            model,
            modes,
            cost_history: history,
        });
    }
    let np = pole_params(&modes).len();
    let nparam = np + n * m + l * n;
    let rows = 2 * data.len() * l * m;
    let mut lambda = 1e-3;
    for _ in 0..iterations {
        let ev = evaluate(&model, &modes, data, weights);
        let mut jac = Mat::<f64>::zeros(rows, nparam);
        let mut res = Mat::<f64>::zeros(rows, 1);
        for k in 0..data.len() {
            let wk = weights[k];
            if wk == 0.0 {
                continue;
            }
            let (xb, cx) = (&ev.xb[k], &ev.cx[k]);
            for i in 0..l {
                for j in 0..m {
                    let r0 = 2 * ((k * l + i) * m + j);
                    let mut y = C64::new(model.d[(i, j)], 0.0);
                    for s in 0..n {
                        y += model.c[(i, s)] * xb[(s, j)];
                    }
                    let e = (y - data.k[k][(i, j)]) * wk;
                    res[(r0, 0)] = e.re;
                    res[(r0 + 1, 0)] = e.im;
                    let mut p = 0;
                    for md in &modes {
                        let o = md.offset;
                        let dsig: C64 = (0..md.size).map(|a| cx[(i, o + a)] * xb[(o + a, j)]).sum();
                        jac[(r0, p)] = wk * dsig.re;
                        jac[(r0 + 1, p)] = wk * dsig.im;
                        p += 1;
                        if md.size == 2 {
                            let dq = cx[(i, o)] * xb[(o + 1, j)] - cx[(i, o + 1)] * xb[(o, j)];
                            jac[(r0, p)] = wk * dq.re;
                            jac[(r0 + 1, p)] = wk * dq.im;
                            p += 1;
                        }
                    }
                    for s in 0..n {
                        let db = cx[(i, s)] * wk;
                        jac[(r0, np + s * m + j)] = db.re;
                        jac[(r0 + 1, np + s * m + j)] = db.im;
                        let dc = xb[(s, j)] * wk;
                        jac[(r0, np + n * m + i * n + s)] = dc.re;
                        jac[(r0 + 1, np + n * m + i * n + s)] = dc.im;
                    }
                }
            }
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &res;
        let params = pole_params(&modes);
        let mut accepted = false;
        for _ in 0..8 {
            let mut lhs = jtj.clone();
            for p in 0..nparam {
                lhs[(p, p)] += lambda * jtj[(p, p)].max(1e-300);
            }
            let step = lstsq(&lhs, &jtr)?;
            let trial_params: Vec<f64> = (0..np).map(|p| params[p] - step[(p, 0)]).collect();
            let mut trial = model.clone();
            let mut trial_modes = modes.clone();
            set_poles(&mut trial, &mut trial_modes, &trial_params);
            for s in 0..n {
                for j in 0..m {
                    trial.b[(s, j)] -= step[(np + s * m + j, 0)];
                }
                for i in 0..l {
                    trial.c[(i, s)] -= step[(np + n * m + i * n + s, 0)];
                }
            }
            let c = evaluate(&trial, &trial_modes, data, weights).cost;
            if c < ev.cost {
                model = trial;
                modes = trial_modes;
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
                break;
            }
            lambda *= 4.0;
        }
        history.push(evaluate(&model, &modes, data, weights).cost);
        if !accepted {
            break;
        }
    }
    Ok(Refined {
        model,
        modes,
        cost_history: history,
    })
}

/// Refines `model` (in real Jordan form with `modes`, e.g. from [`crate::modal::postprocess`])
/// against `data` with `weights` for `iterations` sweeps.
pub fn refine(
    model: &StateSpace,
    modes: &[Mode],
    data: &FrequencyResponse,
    weights: &[f64],
    estimate_d: bool,
    iterations: usize,
) -> Result<Refined> {
    let mut model = model.clone();
    let mut modes = modes.to_vec();
    let (m, l) = (model.n_inputs(), model.n_outputs());

    let mut lambda = 1e-3;
    let mut history = vec![evaluate(&model, &modes, data, weights).cost];
    if model.n_states() == 0 {
        return Ok(Refined {
            model,
            modes,
            cost_history: history,
        });
    }
    for _ in 0..iterations {
        let (b, d) = fit_b_d(&model.a, &model.c, data, weights, estimate_d)?;
        model.b = b;
        model.d = d;
        let (c, d) = fit_c_d(&model.a, &model.b, data, weights, estimate_d)?;
        model.c = c;
        model.d = d;
        // Levenberg–Marquardt step on the poles with B, C, D fixed.
        let ev = evaluate(&model, &modes, data, weights);
        let params = pole_params(&modes);
        let np = params.len();
        let rows = 2 * data.len() * l * m;
        let mut jac = Mat::<f64>::zeros(rows, np);
        let mut res = Mat::<f64>::zeros(rows, 1);
        for k in 0..data.len() {
            let wk = weights[k];
            let (xb, cx) = (&ev.xb[k], &ev.cx[k]);
            for i in 0..l {
                for j in 0..m {
                    let r0 = 2 * ((k * l + i) * m + j);
                    let mut y = C64::new(model.d[(i, j)], 0.0);
                    for s in 0..model.n_states() {
                        y += model.c[(i, s)] * xb[(s, j)];
                    }
                    let e = (y - data.k[k][(i, j)]) * wk;
                    res[(r0, 0)] = e.re;
                    res[(r0 + 1, 0)] = e.im;
                    // dK = C X dA X B; dA = I (σ) or [[0, 1], [−1, 0]] (ς) on the block.
                    let mut p = 0;
                    for md in &modes {
                        let o = md.offset;
                        let dsig: C64 = (0..md.size).map(|a| cx[(i, o + a)] * xb[(o + a, j)]).sum();
                        jac[(r0, p)] = wk * dsig.re;
                        jac[(r0 + 1, p)] = wk * dsig.im;
                        p += 1;
                        if md.size == 2 {
                            let dq = cx[(i, o)] * xb[(o + 1, j)] - cx[(i, o + 1)] * xb[(o, j)];
                            jac[(r0, p)] = wk * dq.re;
                            jac[(r0 + 1, p)] = wk * dq.im;
                            p += 1;
                        }
                    }
                }
            }
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &res;
        let mut accepted = false;
        for _ in 0..8 {
            let mut lhs = jtj.clone();
            for p in 0..np {
                lhs[(p, p)] += lambda * jtj[(p, p)].max(1e-300);
            }
            let step = lstsq(&lhs, &jtr)?;
            let trial_params: Vec<f64> = (0..np).map(|p| params[p] - step[(p, 0)]).collect();
            let mut trial = model.clone();
            let mut trial_modes = modes.clone();
            set_poles(&mut trial, &mut trial_modes, &trial_params);
            let c = evaluate(&trial, &trial_modes, data, weights).cost;
            if c < ev.cost {
                model = trial;
                modes = trial_modes;
                lambda = (lambda / 3.0).max(1e-9);
                accepted = true;
                break;
            }
            lambda *= 4.0;
        }
        history.push(evaluate(&model, &modes, data, weights).cost);
        if !accepted && history.len() > 2 {
            let n = history.len();
            if (history[n - 2] - history[n - 1]).abs() <= 1e-12 * history[n - 2] {
                break;
            }
        }
    }
    Ok(Refined {
        model,
        modes,
        cost_history: history,
    })
}
