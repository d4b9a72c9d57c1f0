//! Frequency-response samples K(iω_k) and fit metrics.

use crate::error::{IdentError, Result};
use crate::statespace::StateSpace;
use faer::Mat;
use num_complex::Complex64 as C64;

/// Samples K(iω_k) (each l × m, complex) of a MIMO frequency response at angular frequencies ω_k.
#[derive(Clone, Debug)]
pub struct FrequencyResponse {
    /// Angular frequencies (rad/s), positive, strictly increasing.
    pub omega: Vec<f64>,
    /// One l × m matrix per frequency.
    pub k: Vec<Mat<C64>>,
}

impl FrequencyResponse {
    /// Checks that there is one finite matrix per positive, increasing frequency, all of one size.
    pub fn new(omega: Vec<f64>, k: Vec<Mat<C64>>) -> Result<Self> {
        if omega.is_empty() || omega.len() != k.len() {
            return Err(IdentError::Dimension(format!("{} frequencies and {} response matrices", omega.len(), k.len())));
        }
        if omega.iter().any(|w| !w.is_finite() || *w <= 0.0) || omega.windows(2).any(|p| p[1] <= p[0]) {
            return Err(IdentError::InvalidInput("frequencies must be positive, finite and strictly increasing".into()));
        }
        let (l, m) = (k[0].nrows(), k[0].ncols());
        if l == 0 || m == 0 {
            return Err(IdentError::Dimension("empty response matrices".into()));
        }
        for (idx, kk) in k.iter().enumerate() {
            if kk.nrows() != l || kk.ncols() != m {
                return Err(IdentError::Dimension(format!("response matrix {idx} is {}x{}, expected {l}x{m}", kk.nrows(), kk.ncols())));
            }
            for j in 0..m {
                for i in 0..l {
                    let v = kk[(i, j)];
                    if !v.re.is_finite() || !v.im.is_finite() {
                        return Err(IdentError::InvalidInput(format!("non-finite response at ω = {} rad/s", omega[idx])));
                    }
                }
            }
        }
        Ok(Self { omega, k })
    }

    /// The response of a model sampled at `omega`.
    pub fn from_model(model: &StateSpace, omega: &[f64]) -> Result<Self> {
        Self::new(omega.to_vec(), model.freq_responses(omega))
    }

    pub fn len(&self) -> usize {
        self.omega.len()
    }
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }
    pub fn n_outputs(&self) -> usize {
        self.k[0].nrows()
    }
    pub fn n_inputs(&self) -> usize {
        self.k[0].ncols()
    }

    /// Entry (i, j) at all frequencies.
    pub fn entry(&self, i: usize, j: usize) -> Vec<C64> {
        self.k.iter().map(|m| m[(i, j)]).collect()
    }

    /// Element-wise division by K = kf ku^T (thesis Sec. 2.2.1.1).
    pub fn scaled(&self, kf: &[f64], ku: &[f64]) -> Result<Self> {
        if kf.len() != self.n_outputs() || ku.len() != self.n_inputs() {
            return Err(IdentError::Dimension(format!(
                "scaling vectors of length {}/{} for {}x{} samples",
                kf.len(),
                ku.len(),
                self.n_outputs(),
                self.n_inputs()
            )));
        }
        if kf.iter().chain(ku).any(|s| !s.is_finite() || *s == 0.0) {
            return Err(IdentError::InvalidInput("scaling factors must be finite and non-zero".into()));
        }
        let k = self.k.iter().map(|m| Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] / (kf[i] * ku[j]))).collect();
        Ok(Self { omega: self.omega.clone(), k })
    }

    /// Multiplies every sample by exp(−iω tc): the response of the causal part of a model driven
    /// by u(t + tc) (identification with a negative delay −tc, thesis Fig. 2.4).
    pub fn delayed(&self, tc: f64) -> Self {
        let k = self
            .omega
            .iter()
            .zip(&self.k)
            .map(|(&w, m)| {
                let f = C64::from_polar(1.0, -w * tc);
                Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * f)
            })
            .collect();
        Self { omega: self.omega.clone(), k }
    }

    /// The samples restricted to ω in [lo, hi].
    pub fn band(&self, lo: f64, hi: f64) -> Result<Self> {
        let idx: Vec<usize> = (0..self.len()).filter(|&k| self.omega[k] >= lo && self.omega[k] <= hi).collect();
        Self::new(idx.iter().map(|&k| self.omega[k]).collect(), idx.iter().map(|&k| self.k[k].clone()).collect())
    }

    /// Largest |K_ij| over all frequencies, per entry.
    pub fn entry_peaks(&self) -> Mat<f64> {
        Mat::from_fn(self.n_outputs(), self.n_inputs(), |i, j| self.k.iter().map(|m| m[(i, j)].norm()).fold(0.0, f64::max))
    }

    /// Entries whose peak magnitude exceeds `rel_tol` times the peak of the diagonal entries of the
    /// same row and column (geometric mean), i.e. the entries a fit has to reproduce. For a
    /// non-square response the largest peak overall is the reference.
    pub fn nonzero_entries(&self, rel_tol: f64) -> Vec<(usize, usize)> {
        let p = self.entry_peaks();
        let square = self.n_inputs() == self.n_outputs();
        let overall = (0..p.nrows()).flat_map(|i| (0..p.ncols()).map(move |j| (i, j))).map(|(i, j)| p[(i, j)]).fold(0.0, f64::max);
        let mut out = Vec::new();
        for i in 0..p.nrows() {
            for j in 0..p.ncols() {
                let reference = if square { (p[(i, i)] * p[(j, j)]).sqrt() } else { overall };
                if p[(i, j)] > rel_tol * reference && p[(i, j)] > 0.0 {
                    out.push((i, j));
                }
            }
        }
        out
    }
}

/// Normalised fit error of one entry: sqrt(Σ w_k |K_k − K̂_k|² / Σ w_k |K_k|²), over the
/// frequencies with weight > 0.
pub fn entry_error(data: &[C64], fit: &[C64], weights: &[f64]) -> f64 {
    let mut num = 0.0;
    let mut den = 0.0;
    for ((d, f), w) in data.iter().zip(fit).zip(weights) {
        num += w * (d - f).norm_sqr();
        den += w * d.norm_sqr();
    }
    if den > 0.0 { (num / den).sqrt() } else { num.sqrt() }
}

/// Normalised fit error (see [`entry_error`]) of every entry of `model` against `data`, with
/// optional per-frequency weights (default 1). The model's time advance is included.
pub fn entry_errors(data: &FrequencyResponse, model: &StateSpace, weights: Option<&[f64]>) -> Result<Mat<f64>> {
    if model.n_inputs() != data.n_inputs() || model.n_outputs() != data.n_outputs() {
        return Err(IdentError::Dimension(format!(
            "model is {}x{}, data {}x{}",
            model.n_outputs(),
            model.n_inputs(),
            data.n_outputs(),
            data.n_inputs()
        )));
    }
    let ones = vec![1.0; data.len()];
    let w = weights.unwrap_or(&ones);
    if w.len() != data.len() {
        return Err(IdentError::Dimension(format!("{} weights for {} frequencies", w.len(), data.len())));
    }
    let fit = model.freq_responses(&data.omega);
    Ok(Mat::from_fn(data.n_outputs(), data.n_inputs(), |i, j| {
        let d = data.entry(i, j);
        let f: Vec<C64> = fit.iter().map(|m| m[(i, j)]).collect();
        entry_error(&d, &f, w)
    }))
}
