//! The one normalised RMS error of the project and the one free-decay analysis, usable by every
//! crate's tests without depending on `fwt-sim`: [`nrmse`] on equal sampling here, and in
//! [`series`] the windowed NRMSE of records on different time bases, peaks, the free-decay
//! analysis (damped period, logarithmic decrement) and up-crossings (`fwt_sim::output::metrics`
//! re-exports [`series`]).
//!
//! `NRMSE = RMS(a - b) / (max(b) - min(b))` over the first `min(len)` samples of a signal `a`
//! against a reference `b` sampled at the same times (the range normalisation of the thesis'
//! validation figures and of the project's reports).
//!
//! ```
//! use fwt_core::metrics::nrmse;
//! let reference = [0.0, 1.0, 2.0, 3.0];
//! let signal = [0.1, 1.1, 2.1, 3.1];
//! assert!((nrmse(&signal, &reference) - 0.1 / 3.0).abs() < 1e-15);
//! ```

pub mod series;

/// `RMS(a - b) / (max(b) - min(b))` over the first `min(a.len(), b.len())` samples. A flat
/// reference (zero range) gives the RMS difference itself, so that an identical flat signal
/// scores 0 and a different one a finite, visible number; no samples give 0; a NaN anywhere
/// gives NaN (a check against it then fails).
pub fn nrmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    let mse = a[..n]
        .iter()
        .zip(&b[..n])
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        / n as f64;
    let range = range(&b[..n]);
    if range > 0.0 {
        mse.sqrt() / range
    } else {
        mse.sqrt()
    }
}

/// `max(b) - min(b)`; NaN when a sample is NaN.
pub fn range(b: &[f64]) -> f64 {
    if b.iter().any(|v| v.is_nan()) {
        return f64::NAN;
    }
    let (lo, hi) = b
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    hi - lo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_errors() {
        // A constant offset e over a reference of range R: e / R.
        let reference: Vec<f64> = (0..101).map(|k| (k as f64 * 0.1).sin()).collect();
        let r = range(&reference);
        let shifted: Vec<f64> = reference.iter().map(|v| v + 0.01).collect();
        assert!((nrmse(&shifted, &reference) - 0.01 / r).abs() < 1e-15);
        assert_eq!(nrmse(&reference, &reference), 0.0);
        // Flat reference: the RMS itself; lengths: the common prefix.
        assert!((nrmse(&[1.5, 1.5], &[1.0, 1.0, 9.0]) - 0.5).abs() < 1e-15);
        assert!(nrmse(&[f64::NAN], &[1.0, 2.0]).is_nan());
        assert!(nrmse(&[1.0, 2.0], &[f64::NAN, 2.0]).is_nan());
    }
}
