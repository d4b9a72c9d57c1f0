//! State-space wave excitation (HydroDyn `ExctnMod = 2`, module SS_Excitation; thesis
//! section 2.4.1.2): a model identified from the `.3` data with a time advance `tc`, driven by
//! the wave elevation at the origin `tc` seconds ahead (the excitation is non-causal with respect
//! to the elevation there, thesis Fig. 2.4):
//!
//! ```text
//!   x' = A x + B eta(t + tc),    F_e = C x
//! ```
//!
//! As the sea is known at all times, the states start on the periodic steady state of the wave
//! record, `x(0) = Re sum_k (i w_k I - A)^-1 B A_k exp(i w_k tc)`, so there is no start-up
//! transient.

use faer::Mat;
use nalgebra::{Complex, DMatrix, DVector, Vector6};

use crate::error::HydroError;
use crate::waves::WaveTrain;

/// `x' = A x + B u(t + tc)`, `y = C x`: one input (wave elevation at the origin, m), six outputs
/// (N, N m about the WAMIT origin, earth components).
#[derive(Clone, Debug)]
pub struct ExcitationStateSpace {
    /// `n x n` (1/s).
    pub a: Mat<f64>,
    /// `n x 1`.
    pub b: Mat<f64>,
    /// `6 x n`.
    pub c: Mat<f64>,
    /// `tc` (s): the model is driven by the elevation at `t + tc`.
    pub time_advance: f64,
}

impl ExcitationStateSpace {
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    pub fn validate(&self) -> Result<(), HydroError> {
        let n = self.order();
        if n == 0
            || self.a.ncols() != n
            || self.b.nrows() != n
            || self.b.ncols() != 1
            || self.c.nrows() != 6
            || self.c.ncols() != n
        {
            return Err(HydroError::invalid(
                "excitation state space",
                format!(
                    "need A n x n, B n x 1, C 6 x n; got A {}x{}, B {}x{}, C {}x{}",
                    self.a.nrows(),
                    self.a.ncols(),
                    self.b.nrows(),
                    self.b.ncols(),
                    self.c.nrows(),
                    self.c.ncols()
                ),
            ));
        }
        let finite = (0..n).all(|i| {
            (0..n).all(|k| self.a[(i, k)].is_finite())
                && self.b[(i, 0)].is_finite()
                && (0..6).all(|r| self.c[(r, i)].is_finite())
        });
        if !finite || !self.time_advance.is_finite() {
            return Err(HydroError::invalid(
                "excitation state space",
                "non-finite entry",
            ));
        }
        Ok(())
    }

    /// `A x + B eta`.
    pub fn derivative(&self, x: &[f64], eta: f64, xdot: &mut [f64]) {
        let n = self.order();
        for i in 0..n {
            let mut s = self.b[(i, 0)] * eta;
            for k in 0..n {
                s += self.a[(i, k)] * x[k];
            }
            xdot[i] = s;
        }
    }

    /// `C x`.
    pub fn force(&self, x: &[f64]) -> Vector6<f64> {
        Vector6::from_fn(|r, _| (0..self.order()).map(|k| self.c[(r, k)] * x[k]).sum())
    }

    /// The complex state amplitudes `(i w_k I - A)^-1 B A_k exp(i w_k tc)` of the periodic
    /// steady state in `waves` (`x(t) = Re sum_k X_k exp(i w_k t)`).
    pub fn steady_state(
        &self,
        waves: &WaveTrain,
    ) -> Result<Vec<DVector<Complex<f64>>>, HydroError> {
        let n = self.order();
        let a = DMatrix::from_fn(n, n, |i, k| Complex::new(self.a[(i, k)], 0.0));
        let b = DVector::from_fn(n, |i, _| Complex::new(self.b[(i, 0)], 0.0));
        waves
            .omega
            .iter()
            .zip(&waves.amplitude)
            .map(|(&w, amp)| {
                let m = DMatrix::from_diagonal_element(n, n, Complex::new(0.0, w)) - &a;
                let rhs = &b * (amp * Complex::from_polar(1.0, w * self.time_advance));
                m.lu().solve(&rhs).ok_or_else(|| HydroError::Numerical {
                    what: "excitation state-space steady state".into(),
                    reason: format!("i w I - A is singular at w = {w} rad/s (a pole on the axis)"),
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_state_solves_the_state_equation_for_a_first_order_lag() {
        // x' = -a x + b eta(t + tc), F_x = c x: for eta = Re(A e^{iwt}) the steady state is
        // x = Re(b A e^{iw tc} / (iw + a) e^{iwt}); check the ODE by differences in time.
        let (a, b, c, tc) = (0.7, 2.0, 3.0, 1.5);
        let ss = ExcitationStateSpace {
            a: Mat::from_fn(1, 1, |_, _| -a),
            b: Mat::from_fn(1, 1, |_, _| b),
            c: Mat::from_fn(6, 1, |r, _| if r == 0 { c } else { 0.0 }),
            time_advance: tc,
        };
        ss.validate().unwrap();
        let waves = WaveTrain {
            omega: vec![0.4, 1.1],
            amplitude: vec![Complex::new(0.5, -0.2), Complex::new(0.1, 0.3)],
        };
        let xk = ss.steady_state(&waves).unwrap();
        let x = |t: f64| -> f64 {
            xk.iter()
                .zip(&waves.omega)
                .map(|(v, w)| (v[0] * Complex::from_polar(1.0, w * t)).re)
                .sum()
        };
        for t in [0.0, 2.3, 7.9] {
            let h = 1e-5;
            let dxdt = (x(t + h) - x(t - h)) / (2.0 * h);
            let mut xd = [0.0];
            ss.derivative(&[x(t)], waves.elevation(t + tc), &mut xd);
            assert!((dxdt - xd[0]).abs() < 1e-8, "t {t}: {dxdt} vs {}", xd[0]);
            assert!((ss.force(&[x(t)])[0] - c * x(t)).abs() < 1e-14);
        }
        let bad = ExcitationStateSpace {
            c: Mat::zeros(5, 1),
            ..ss
        };
        assert!(bad.validate().is_err());
    }
}
