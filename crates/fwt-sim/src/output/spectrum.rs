//! One-sided power spectral density by Welch's method (as `scipy.signal.welch` with its
//! defaults): Hann-windowed segments overlapping by half, each detrended by its mean, scaled to
//! a density (`unit^2/Hz`) so that the integral over frequency is the variance.

use realfft::RealFftPlanner;

/// A one-sided spectrum.
#[derive(Clone, Debug, PartialEq)]
pub struct Psd {
    /// Frequencies (Hz), from 0 to the Nyquist frequency.
    pub frequency: Vec<f64>,
    /// Density (unit^2/Hz).
    pub density: Vec<f64>,
}

/// Welch PSD of `y` sampled every `dt` seconds with segments of `segment` samples (at most the
/// record; at least 8). `None` for fewer than 8 samples or a non-positive `dt`.
pub fn welch_psd(y: &[f64], dt: f64, segment: usize) -> Option<Psd> {
    if y.len() < 8 || !(dt > 0.0) {
        return None;
    }
    let n = segment.clamp(8, y.len());
    let step = (n / 2).max(1);
    let window: Vec<f64> = (0..n)
        .map(|i| {
            let x = std::f64::consts::PI * i as f64 / n as f64;
            x.sin().powi(2) // periodic Hann, as scipy's get_window("hann", n)
        })
        .collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let fs = 1.0 / dt;
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut input = fft.make_input_vec();
    let mut spectrum = fft.make_output_vec();
    let mut sum = vec![0.0; n / 2 + 1];
    let mut segments = 0usize;
    let mut start = 0;
    while start + n <= y.len() {
        let seg = &y[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for ((dst, v), w) in input.iter_mut().zip(seg).zip(&window) {
            *dst = (v - mean) * w;
        }
        fft.process(&mut input, &mut spectrum).ok()?;
        for (s, c) in sum.iter_mut().zip(&spectrum) {
            *s += c.norm_sqr();
        }
        segments += 1;
        start += step;
    }
    let scale = 1.0 / (fs * w2 * segments as f64);
    let last = n / 2;
    let density = sum
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let one_sided = if k == 0 || (n.is_multiple_of(2) && k == last) {
                1.0
            } else {
                2.0
            };
            s * scale * one_sided
        })
        .collect();
    let frequency = (0..=last).map(|k| k as f64 * fs / n as f64).collect();
    Some(Psd { frequency, density })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sine of amplitude A at a bin frequency: its variance A^2/2 is the integral of the
    /// density, concentrated around that frequency.
    #[test]
    fn variance_of_a_sine_is_the_integral_of_its_density() {
        let dt = 0.05;
        let f0 = 2.5; // 2.5 Hz: bin 32 of a 256-point segment at 20 Hz
        let y: Vec<f64> = (0..4096)
            .map(|i| 1.5 * (2.0 * std::f64::consts::PI * f0 * i as f64 * dt).sin())
            .collect();
        let p = welch_psd(&y, dt, 256).unwrap();
        let df = p.frequency[1] - p.frequency[0];
        let total: f64 = p.density.iter().sum::<f64>() * df;
        assert!((total - 1.125).abs() < 1e-9 * 1.125, "{total}");
        let peak = p
            .density
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        assert_eq!(p.frequency[peak], f0);
        assert!(welch_psd(&y[..4], dt, 256).is_none());
    }
}
