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
            return Err(IdentError::Dimension(format!(
                "{} frequencies and {} response matrices",
                omega.len(),
                k.len()
            )));
        }
        if omega.iter().any(|w| !w.is_finite() || *w <= 0.0)
            || omega.windows(2).any(|p| p[1] <= p[0])
        {
            return Err(IdentError::InvalidInput(
                "frequencies must be positive, finite and strictly increasing".into(),
            ));
        }
        let (l, m) = (k[0].nrows(), k[0].ncols());
        if l == 0 || m == 0 {
            return Err(IdentError::Dimension("empty response matrices".into()));
        }
        for (idx, kk) in k.iter().enumerate() {
            if kk.nrows() != l || kk.ncols() != m {
                return Err(IdentError::Dimension(format!(
                    "response matrix {idx} is {}x{}, expected {l}x{m}",
                    kk.nrows(),
                    kk.ncols()
                )));
            }
            for j in 0..m {
                for i in 0..l {
                    let v = kk[(i, j)];
                    if !v.re.is_finite() || !v.im.is_finite() {
                        return Err(IdentError::InvalidInput(format!(
                            "non-finite response at ω = {} rad/s",
                            omega[idx]
                        )));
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
            return Err(IdentError::InvalidInput(
                "scaling factors must be finite and non-zero".into(),
            ));
        }
        let k = self
            .k
            .iter()
            .map(|m| Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] / (kf[i] * ku[j])))
            .collect();
        Ok(Self {
            omega: self.omega.clone(),
            k,
        })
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
        Self {
            omega: self.omega.clone(),
            k,
        }
    }

    /// The samples restricted to ω in [lo, hi].
    pub fn band(&self, lo: f64, hi: f64) -> Result<Self> {
        let idx: Vec<usize> = (0..self.len())
            .filter(|&k| self.omega[k] >= lo && self.omega[k] <= hi)
            .collect();
        Self::new(
            idx.iter().map(|&k| self.omega[k]).collect(),
            idx.iter().map(|&k| self.k[k].clone()).collect(),
        )
    }

    /// Flags isolated, unresolved spikes: sample k (not the first or last) is flagged when, for
    /// some entry, it departs from the linear interpolation of its two neighbours by more than
    /// `factor` times their mean magnitude. A resonance sampled at a single frequency (e.g. the
    /// moonpool sloshing of a Capytaine database) is flagged at factor 10; a resonance resolved by
    /// a few samples is not. Only the entries of [`Self::nonzero_entries`]`(0.01)` are examined.
    pub fn isolated_spikes(&self, factor: f64) -> Vec<bool> {
        let q = self.len();
        let mut out = vec![false; q];
        // Only the entries a fit has to reproduce: numerically zero entries (round-off of a
        // symmetric body, 1e-18 of the diagonal) would flag their noise everywhere.
        let entries = self.nonzero_entries(1e-2);
        for k in 1..q.saturating_sub(1) {
            let s = (self.omega[k] - self.omega[k - 1]) / (self.omega[k + 1] - self.omega[k - 1]);
            for &(i, j) in &entries {
                let (a, b, c) = (
                    self.k[k - 1][(i, j)],
                    self.k[k][(i, j)],
                    self.k[k + 1][(i, j)],
                );
                let interp = a + (c - a) * s;
                let mean = 0.5 * (a.norm() + c.norm());
                if mean > 0.0 && (b - interp).norm() > factor * mean {
                    out[k] = true;
                }
            }
        }
        out
    }

    /// The samples with every flagged isolated spike (see [`Self::isolated_spikes`]) replaced by
    /// the linear interpolation of its neighbours.
    pub fn without_spikes(&self, factor: f64) -> Self {
        let flags = self.isolated_spikes(factor);
        let mut k = self.k.clone();
        for q in 1..self.len().saturating_sub(1) {
            if flags[q] {
                let s =
                    (self.omega[q] - self.omega[q - 1]) / (self.omega[q + 1] - self.omega[q - 1]);
                let (a, c) = (&self.k[q - 1], &self.k[q + 1]);
                k[q] = Mat::from_fn(a.nrows(), a.ncols(), |i, j| {
                    a[(i, j)] + (c[(i, j)] - a[(i, j)]) * s
                });
            }
        }
        Self {
            omega: self.omega.clone(),
            k,
        }
    }

    /// Largest |K_ij| over all frequencies, per entry.
    pub fn entry_peaks(&self) -> Mat<f64> {
        Mat::from_fn(self.n_outputs(), self.n_inputs(), |i, j| {
            self.k.iter().map(|m| m[(i, j)].norm()).fold(0.0, f64::max)
        })
    }

    /// Entries whose peak magnitude exceeds `rel_tol` times the peak of the diagonal entries of the
    /// same row and column (geometric mean), i.e. the entries a fit has to reproduce. For a
    /// non-square response the largest peak overall is the reference.
    pub fn nonzero_entries(&self, rel_tol: f64) -> Vec<(usize, usize)> {
        let p = self.entry_peaks();
        let square = self.n_inputs() == self.n_outputs();
        let overall = (0..p.nrows())
            .flat_map(|i| (0..p.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| p[(i, j)])
            .fold(0.0, f64::max);
        let mut out = Vec::new();
        for i in 0..p.nrows() {
            for j in 0..p.ncols() {
                let reference = if square {
                    (p[(i, i)] * p[(j, j)]).sqrt()
                } else {
                    overall
                };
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
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

/// Normalised fit error (see [`entry_error`]) of every entry of `model` against `data`, with
/// optional per-frequency weights (default 1). The model's time advance is included.
pub fn entry_errors(
    data: &FrequencyResponse,
    model: &StateSpace,
    weights: Option<&[f64]>,
) -> Result<Mat<f64>> {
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
        return Err(IdentError::Dimension(format!(
            "{} weights for {} frequencies",
            w.len(),
            data.len()
        )));
    }
    let fit = model.freq_responses(&data.omega);
    Ok(Mat::from_fn(data.n_outputs(), data.n_inputs(), |i, j| {
        let d = data.entry(i, j);
        let f: Vec<C64> = fit.iter().map(|m| m[(i, j)]).collect();
        entry_error(&d, &f, w)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth 2×2 response with a single-sample spike in entry (0, 0) at sample 5 and round-off
    /// noise in the off-diagonal entries (1e-19 and 1e-17 alternately, which on its own scale is
    /// a spike at every other sample): only the spike is flagged.
    #[test]
    fn isolated_spike_is_flagged_and_round_off_entries_are_ignored() {
        let omega: Vec<f64> = (1..=12).map(|k| 0.1 * k as f64).collect();
        let k: Vec<Mat<C64>> = omega
            .iter()
            .enumerate()
            .map(|(q, &w)| {
                let noise = if q % 2 == 0 { 1e-19 } else { 1e-17 };
                Mat::from_fn(2, 2, |i, j| {
                    if i == j {
                        let spike = if i == 0 && q == 5 { 40.0 } else { 0.0 };
                        C64::new(1.0 + w + spike, w)
                    } else {
                        C64::new(noise, 0.0)
                    }
                })
            })
            .collect();
        let data = FrequencyResponse::new(omega, k).unwrap();
        let flags = data.isolated_spikes(10.0);
        let flagged: Vec<usize> = (0..flags.len()).filter(|&q| flags[q]).collect();
        assert_eq!(flagged, vec![5]);
        // The spike removed: sample 5 is the interpolation of its neighbours.
        let clean = data.without_spikes(10.0);
        assert!((clean.k[5][(0, 0)] - C64::new(1.6, 0.6)).norm() < 1e-12);
    }
}
