//! The continuous-time state-space model type shared by the identification, the post-processing
//! and the model files.

use crate::error::{IdentError, Result};
use faer::Mat;
use num_complex::Complex64 as C64;

/// A continuous-time linear state-space model (thesis Eq. 2.6, 2.11, 4.1)
///
/// ```text
/// dx/dt = A x + B u(t + tc)
///     y = C x + D u(t + tc)
/// ```
///
/// with transfer function `K(iω) = exp(iω tc) [C (iωI − A)⁻¹ B + D]` (Eq. 2.7).
/// `tc = time_advance` is zero for causal models (radiation) and positive for the
/// non-causal wave-excitation model, which is driven by the wave elevation `tc` seconds
/// ahead (thesis Fig. 2.4).
///
/// Units are those of the data the model was identified from (SI inside the project):
/// for a radiation model the inputs are platform velocities (m/s, rad/s) and the outputs the
/// fluid-memory force `Fr = ∫ kr(t−τ) ξ̇(τ) dτ` (N, N m) of thesis Eq. 2.2, i.e. the force that
/// is *subtracted* in the equation of motion (the force acting on the body is −y).
#[derive(Clone, Debug)]
pub struct StateSpace {
    /// State matrix, n × n (1/s).
    pub a: Mat<f64>,
    /// Input matrix, n × m.
    pub b: Mat<f64>,
    /// Output matrix, l × n.
    pub c: Mat<f64>,
    /// Feed-through matrix, l × m (zero for strictly proper models).
    pub d: Mat<f64>,
    /// Time advance tc (s) of the input: the model is driven by u(t + tc). Zero for causal models.
    pub time_advance: f64,
    /// Optional input names (empty, or one per input).
    pub input_names: Vec<String>,
    /// Optional output names (empty, or one per output).
    pub output_names: Vec<String>,
}

impl StateSpace {
    /// A causal model from its four matrices; checks that the sizes fit and the entries are finite.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(IdentError::Dimension(format!(
                "A is {}x{}, not square",
                a.nrows(),
                a.ncols()
            )));
        }
        if b.nrows() != n {
            return Err(IdentError::Dimension(format!(
                "B has {} rows, A has {n}",
                b.nrows()
            )));
        }
        if c.ncols() != n {
            return Err(IdentError::Dimension(format!(
                "C has {} columns, A has {n}",
                c.ncols()
            )));
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(IdentError::Dimension(format!(
                "D is {}x{}, expected {}x{} (outputs x inputs)",
                d.nrows(),
                d.ncols(),
                c.nrows(),
                b.ncols()
            )));
        }
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if !all_finite(m) {
                return Err(IdentError::InvalidInput(format!(
                    "matrix {name} has non-finite entries"
                )));
            }
        }
        Ok(Self {
            a,
            b,
            c,
            d,
            time_advance: 0.0,
            input_names: Vec::new(),
            output_names: Vec::new(),
        })
    }

    /// A strictly proper model (D = 0).
    pub fn strictly_proper(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>) -> Result<Self> {
        let d = Mat::zeros(c.nrows(), b.ncols());
        Self::new(a, b, c, d)
    }

    /// The same model with a time advance tc (s) of the input.
    pub fn with_time_advance(mut self, tc: f64) -> Self {
        self.time_advance = tc;
        self
    }

    /// The same model with input and output names (checked against the sizes).
    pub fn with_names(mut self, inputs: Vec<String>, outputs: Vec<String>) -> Result<Self> {
        if !inputs.is_empty() && inputs.len() != self.n_inputs() {
            return Err(IdentError::Dimension(format!(
                "{} input names for {} inputs",
                inputs.len(),
                self.n_inputs()
            )));
        }
        if !outputs.is_empty() && outputs.len() != self.n_outputs() {
            return Err(IdentError::Dimension(format!(
                "{} output names for {} outputs",
                outputs.len(),
                self.n_outputs()
            )));
        }
        self.input_names = inputs;
        self.output_names = outputs;
        Ok(self)
    }

    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }

    /// Frequency response K(iω) (l × m), including the time-advance factor exp(iω tc).
    pub fn freq_response(&self, omega: f64) -> Mat<C64> {
        let mut k = self.rational_response(omega);
        if self.time_advance != 0.0 {
            let shift = C64::from_polar(1.0, omega * self.time_advance);
            for j in 0..k.ncols() {
                for i in 0..k.nrows() {
                    k[(i, j)] *= shift;
                }
            }
        }
        k
    }

    /// Frequency response at every frequency of `omegas` (rad/s).
    pub fn freq_responses(&self, omegas: &[f64]) -> Vec<Mat<C64>> {
        omegas.iter().map(|&w| self.freq_response(w)).collect()
    }

    /// C (iωI − A)⁻¹ B + D, without the time-advance factor.
    pub fn rational_response(&self, omega: f64) -> Mat<C64> {
        let n = self.n_states();
        let (l, m) = (self.n_outputs(), self.n_inputs());
        let mut k = Mat::<C64>::from_fn(l, m, |i, j| C64::new(self.d[(i, j)], 0.0));
        if n == 0 {
            return k;
        }
        let s = C64::new(0.0, omega);
        let resolvent = Mat::<C64>::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { C64::new(0.0, 0.0) };
            diag - C64::new(self.a[(i, j)], 0.0)
        });
        let bc = Mat::<C64>::from_fn(n, m, |i, j| C64::new(self.b[(i, j)], 0.0));
        let x = resolvent.partial_piv_lu().solve(&bc);
        for j in 0..m {
            for i in 0..l {
                let mut acc = C64::new(0.0, 0.0);
                for q in 0..n {
                    acc += self.c[(i, q)] * x[(q, j)];
                }
                k[(i, j)] += acc;
            }
        }
        k
    }

    /// Eigenvalues of A (the poles), in the order returned by the eigen solver.
    pub fn poles(&self) -> Result<Vec<C64>> {
        if self.n_states() == 0 {
            return Ok(Vec::new());
        }
        self.a
            .eigenvalues()
            .map_err(|e| IdentError::Numerical(format!("eigenvalues of A: {e:?}")))
    }

    /// True when every pole has a strictly negative real part.
    pub fn is_stable(&self) -> Result<bool> {
        Ok(self.poles()?.iter().all(|p| p.re < 0.0))
    }

    /// Un-scaling (thesis Sec. 2.2.1.1): if `self` fits the scaled response K_ij / (kf_i ku_j),
    /// the result fits K = diag(kf) K_s diag(ku), i.e. B ← B diag(ku), C ← diag(kf) C,
    /// D ← diag(kf) D diag(ku) ("velocities and forces scaled back by multiplying Ku and Kf").
    pub fn unscaled(&self, kf: &[f64], ku: &[f64]) -> Result<Self> {
        if kf.len() != self.n_outputs() || ku.len() != self.n_inputs() {
            return Err(IdentError::Dimension(format!(
                "scaling vectors of length {}/{} for a {}x{} model",
                kf.len(),
                ku.len(),
                self.n_outputs(),
                self.n_inputs()
            )));
        }
        let mut out = self.clone();
        for j in 0..self.n_inputs() {
            for i in 0..self.n_states() {
                out.b[(i, j)] *= ku[j];
            }
        }
        for i in 0..self.n_outputs() {
            for q in 0..self.n_states() {
                out.c[(i, q)] *= kf[i];
            }
            for j in 0..self.n_inputs() {
                out.d[(i, j)] *= kf[i] * ku[j];
            }
        }
        Ok(out)
    }

    /// State-basis change x = T z: returns (T⁻¹ A T, T⁻¹ B, C T, D).
    pub fn transformed(&self, t: &Mat<f64>) -> Result<Self> {
        let n = self.n_states();
        if t.nrows() != n || t.ncols() != n {
            return Err(IdentError::Dimension(format!(
                "transformation is {}x{}, need {n}x{n}",
                t.nrows(),
                t.ncols()
            )));
        }
        let lu = t.partial_piv_lu();
        let a = lu.solve(&(&self.a * t));
        let b = lu.solve(&self.b);
        let c = &self.c * t;
        if !all_finite(&a) || !all_finite(&b) {
            return Err(IdentError::Numerical(
                "singular state transformation".into(),
            ));
        }
        let mut out = self.clone();
        out.a = a;
        out.b = b;
        out.c = c;
        Ok(out)
    }
}

pub(crate) fn all_finite(m: &Mat<f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

use faer::linalg::solvers::Solve;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unscaled_model_reproduces_the_unscaled_response() {
        let a = Mat::from_fn(2, 2, |i, j| [[-0.3, 1.0], [-1.0, -0.3]][i][j]);
        let b = Mat::from_fn(2, 2, |i, j| [[1.0, 0.5], [0.2, -1.0]][i][j]);
        let c = Mat::from_fn(2, 2, |i, j| [[0.7, 0.1], [-0.4, 2.0]][i][j]);
        let scaled = StateSpace::strictly_proper(a, b, c).unwrap();
        let (kf, ku) = ([3.0, 20.0], [2.0, 0.1]);
        let full = scaled.unscaled(&kf, &ku).unwrap();
        let (ks, k) = (scaled.freq_response(0.7), full.freq_response(0.7));
        for i in 0..2 {
            for j in 0..2 {
                assert!((k[(i, j)] - ks[(i, j)] * kf[i] * ku[j]).norm() < 1e-12);
            }
        }
    }
}
