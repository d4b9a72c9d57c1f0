//! Time-domain response of a [`StateSpace`] model to sampled inputs (for validation and for
//! simple stand-alone use; the coupled simulator integrates the states with its own scheme).

use crate::error::{IdentError, Result};
use crate::statespace::StateSpace;

/// Outputs y(t_k) for inputs u(t_k), t_k = k dt, from x(0) = 0. Classical RK4 with the input
/// linearly interpolated inside each interval; each interval is split into substeps so that
/// |λ|max h ≤ 0.5 (RK4 error ~ (|λ| h)⁵/120 per step). `inputs[k]` has one value per input and
/// must already include any time advance (u(t_k + tc) for an excitation model).
pub fn simulate(model: &StateSpace, dt: f64, inputs: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    let (n, m, l) = (model.n_states(), model.n_inputs(), model.n_outputs());
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(IdentError::InvalidInput(format!(
            "time step {dt} must be positive"
        )));
    }
    if let Some((k, _)) = inputs.iter().enumerate().find(|(_, u)| u.len() != m) {
        return Err(IdentError::Dimension(format!(
            "input sample {k} has {} values, the model {m} inputs",
            inputs[k].len()
        )));
    }
    let rho = model.poles()?.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let sub = ((rho * dt / 0.5).ceil() as usize).max(1);
    let h = dt / sub as f64;
    let deriv = |x: &[f64], u: &[f64], out: &mut [f64]| {
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += model.a[(i, j)] * x[j];
            }
            for j in 0..m {
                s += model.b[(i, j)] * u[j];
            }
            out[i] = s;
        }
    };
    let output = |x: &[f64], u: &[f64]| -> Vec<f64> {
        (0..l)
            .map(|i| {
                (0..n).map(|j| model.c[(i, j)] * x[j]).sum::<f64>()
                    + (0..m).map(|j| model.d[(i, j)] * u[j]).sum::<f64>()
            })
            .collect()
    };
    let mut x = vec![0.0; n];
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let mut ys = Vec::with_capacity(inputs.len());
    if inputs.is_empty() {
        return Ok(ys);
    }
    ys.push(output(&x, &inputs[0]));
    for kstep in 1..inputs.len() {
        let (u0, u1) = (&inputs[kstep - 1], &inputs[kstep]);
        let at = |s: f64| -> Vec<f64> { (0..m).map(|j| u0[j] + (u1[j] - u0[j]) * s).collect() };
        for q in 0..sub {
            let s0 = q as f64 / sub as f64;
            let (ua, ub, uc) = (at(s0), at(s0 + 0.5 / sub as f64), at(s0 + 1.0 / sub as f64));
            deriv(&x, &ua, &mut k1);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k1[i];
            }
            deriv(&tmp, &ub, &mut k2);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k2[i];
            }
            deriv(&tmp, &ub, &mut k3);
            for i in 0..n {
                tmp[i] = x[i] + h * k3[i];
            }
            deriv(&tmp, &uc, &mut k4);
            for i in 0..n {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        ys.push(output(&x, u1));
    }
    Ok(ys)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    #[test]
    fn step_response_of_first_order_lag_matches_exponential() {
        // dx/dt = -2 x + u, y = x: y(t) = (1 - e^{-2t})/2 for a unit step.
        let m = StateSpace::strictly_proper(
            Mat::from_fn(1, 1, |_, _| -2.0),
            Mat::from_fn(1, 1, |_, _| 1.0),
            Mat::from_fn(1, 1, |_, _| 1.0),
        )
        .unwrap();
        let dt = 0.1;
        let u: Vec<Vec<f64>> = (0..51).map(|_| vec![1.0]).collect();
        let y = simulate(&m, dt, &u).unwrap();
        for (k, yk) in y.iter().enumerate() {
            let t = k as f64 * dt;
            // RK4 with |λ|h = 0.2: local error ~ (|λ|h)^5/120 · 0.5 ≈ 1.3e-6 per step.
            assert!(
                (yk[0] - 0.5 * (1.0 - (-2.0 * t).exp())).abs() < 2e-5,
                "t = {t}"
            );
        }
    }
}
