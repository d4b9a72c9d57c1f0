//! Comparison metrics between a simulated and a reference time series on their own time bases,
//! and measurements of one record (peaks, free decay, crossings); `fwt_sim::output::metrics`
//! re-exports them.
//!
//! * [`resample_linear`]: piecewise-linear interpolation onto another time base.
//! * [`nrmse`]: `RMS(sim - ref) / (max(ref) - min(ref))` over a time window, evaluated at the
//!   reference samples in the window (the simulation is interpolated onto them).
//! * [`find_peaks`] / [`find_troughs`]: local extrema refined by the vertex of the parabola
//!   through the three samples around each, so that periods are not quantised to the sample
//!   interval.
//! * [`analyse_free_decay`]: damped period `T_d` from the spacing of successive extrema and
//!   logarithmic decrement `δ` from the decay of the peak-to-trough heights
//!   `h_k = |y(e_k) - y(e_{k+1})|` between successive extrema `e_k`. For
//!   `y = c + A e^{-ζω_n t} cos(ω_d t + φ)` extrema are exactly `T_d/2` apart and
//!   `h_{k+1}/h_k = e^{-δ/2}` exactly, whatever the offset `c`; `δ` is the least-squares slope of
//!   `ln h_k` against `k` (times −2), `ζ = δ / sqrt(4π² + δ²)` and the undamped period is
//!   `T_n = T_d sqrt(1 - ζ²)`.
//! * [`zero_up_crossings`]: linearly interpolated up-crossing times of a level.

use std::f64::consts::PI;

/// Errors of the metrics: bad input signals or a signal that does not allow the metric.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    #[error("{times} times but {values} values")]
    LengthMismatch { times: usize, values: usize },
    #[error("times must increase strictly: sample {index} is at {time} s after {previous} s")]
    NotIncreasing {
        index: usize,
        previous: f64,
        time: f64,
    },
    #[error("needs at least {needed} samples, got {got}")]
    TooFewSamples { needed: usize, got: usize },
    #[error("time {time} s is outside the signal's span [{start}, {end}] s")]
    OutOfRange { time: f64, start: f64, end: f64 },
    #[error("no reference sample in the window [{start}, {end}] s")]
    EmptyWindow { start: f64, end: f64 },
    #[error("reference is constant over [{start}, {end}] s (max - min = 0), so NRMSE is undefined")]
    FlatReference { start: f64, end: f64 },
    #[error("found {found} usable extrema in [{start}, {end}] s, at least {needed} are needed")]
    TooFewExtrema {
        found: usize,
        needed: usize,
        start: f64,
        end: f64,
    },
}

/// A closed time interval `[start, end]` in seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub start: f64,
    pub end: f64,
}

impl Window {
    pub fn new(start: f64, end: f64) -> Self {
        Self { start, end }
    }

    pub fn contains(&self, t: f64) -> bool {
        t >= self.start && t <= self.end
    }
}

fn check_signal(times: &[f64], values: &[f64], needed: usize) -> Result<(), MetricsError> {
    if times.len() != values.len() {
        return Err(MetricsError::LengthMismatch {
            times: times.len(),
            values: values.len(),
        });
    }
    if times.len() < needed {
        return Err(MetricsError::TooFewSamples {
            needed,
            got: times.len(),
        });
    }
    for (index, pair) in times.windows(2).enumerate() {
        if pair[0] >= pair[1] || pair[0].is_nan() || pair[1].is_nan() {
            return Err(MetricsError::NotIncreasing {
                index: index + 1,
                previous: pair[0],
                time: pair[1],
            });
        }
    }
    Ok(())
}

/// Statistics of a signal over a window (samples with times in it, unweighted).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowStatistics {
    pub mean: f64,
    /// Population standard deviation.
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

impl WindowStatistics {
    /// Half the range, (max - min) / 2: the amplitude of an oscillation about its mean.
    pub fn half_range(&self) -> f64 {
        0.5 * (self.max - self.min)
    }
}

/// Mean, standard deviation, minimum and maximum of the samples inside `window`.
pub fn window_statistics(
    times: &[f64],
    values: &[f64],
    window: Window,
) -> Result<WindowStatistics, MetricsError> {
    check_signal(times, values, 2)?;
    let inside: Vec<f64> = times
        .iter()
        .zip(values)
        .filter(|(t, _)| window.contains(**t))
        .map(|(_, v)| *v)
        .collect();
    if inside.len() < 2 {
        return Err(MetricsError::TooFewSamples {
            needed: 2,
            got: inside.len(),
        });
    }
    let n = inside.len() as f64;
    let mean = inside.iter().sum::<f64>() / n;
    let var = inside.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    Ok(WindowStatistics {
        mean,
        std: var.sqrt(),
        min: inside.iter().copied().fold(f64::INFINITY, f64::min),
        max: inside.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// Linear interpolation of `(times, values)` at each of `at`. Times outside the signal's span by
/// more than 1e-9 of it are an error (no extrapolation); within that they take the end value.
pub fn resample_linear(
    times: &[f64],
    values: &[f64],
    at: &[f64],
) -> Result<Vec<f64>, MetricsError> {
    check_signal(times, values, 2)?;
    let start = times[0];
    let end = times[times.len() - 1];
    let slack = 1e-9 * (end - start);
    at.iter()
        .map(|&t| {
            if !(t >= start - slack && t <= end + slack) {
                return Err(MetricsError::OutOfRange {
                    time: t,
                    start,
                    end,
                });
            }
            let t = t.clamp(start, end);
            // Index of the first sample after t, kept inside 1..len so that [i-1, i] brackets t.
            let i = times.partition_point(|&s| s <= t).clamp(1, times.len() - 1);
            let (t0, t1) = (times[i - 1], times[i]);
            let w = (t - t0) / (t1 - t0);
            Ok(values[i - 1] + w * (values[i] - values[i - 1]))
        })
        .collect()
}

/// `RMS(sim - ref) / (max(ref) - min(ref))` over the reference samples inside `window`, with
/// the simulation linearly interpolated onto those times (it must cover them).
pub fn nrmse(
    sim_times: &[f64],
    sim_values: &[f64],
    ref_times: &[f64],
    ref_values: &[f64],
    window: Window,
) -> Result<f64, MetricsError> {
    check_signal(ref_times, ref_values, 1)?;
    let (times, reference): (Vec<f64>, Vec<f64>) = ref_times
        .iter()
        .zip(ref_values)
        .filter(|(t, _)| window.contains(**t))
        .map(|(&t, &v)| (t, v))
        .unzip();
    if times.is_empty() {
        return Err(MetricsError::EmptyWindow {
            start: window.start,
            end: window.end,
        });
    }
    let sim = resample_linear(sim_times, sim_values, &times)?;
    // A flat reference has no range to normalise by: an error here (the project-wide
    // `super::nrmse` would fall back to the absolute RMS).
    let range = super::range(&reference);
    if range.is_nan() || range <= 0.0 {
        return Err(MetricsError::FlatReference {
            start: window.start,
            end: window.end,
        });
    }
    Ok(super::nrmse(&sim, &reference))
}

/// A local extremum, at the vertex of the parabola through the sample `index` and its neighbours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// The sample that is the discrete extremum.
    pub index: usize,
    pub time: f64,
    pub value: f64,
}

/// Local maxima (`y[i-1] < y[i] >= y[i+1]`), each refined by a parabola through three samples.
pub fn find_peaks(times: &[f64], values: &[f64]) -> Result<Vec<Peak>, MetricsError> {
    check_signal(times, values, 3)?;
    let mut peaks = Vec::new();
    for i in 1..values.len() - 1 {
        if values[i - 1] < values[i] && values[i] >= values[i + 1] {
            peaks.push(parabola_vertex(times, values, i));
        }
    }
    Ok(peaks)
}

/// Local minima, refined like [`find_peaks`].
pub fn find_troughs(times: &[f64], values: &[f64]) -> Result<Vec<Peak>, MetricsError> {
    let negated: Vec<f64> = values.iter().map(|v| -v).collect();
    let mut troughs = find_peaks(times, &negated)?;
    for t in &mut troughs {
        t.value = -t.value;
    }
    Ok(troughs)
}

/// Vertex of the parabola through samples i-1, i, i+1 (any spacing). Falls back to the sample
/// itself when the three points are collinear.
fn parabola_vertex(times: &[f64], values: &[f64], i: usize) -> Peak {
    // Abscissae relative to sample i, so the parabola's constant term is y1.
    let (x0, x2) = (times[i - 1] - times[i], times[i + 1] - times[i]);
    let (y0, y1, y2) = (values[i - 1], values[i], values[i + 1]);
    let d0 = (y0 - y1) / x0;
    let d2 = (y2 - y1) / x2;
    let a = (d2 - d0) / (x2 - x0);
    let b = d0 - a * x0;
    if a == 0.0 || !a.is_finite() {
        return Peak {
            index: i,
            time: times[i],
            value: y1,
        };
    }
    let x = (-b / (2.0 * a)).clamp(x0, x2);
    Peak {
        index: i,
        time: times[i] + x,
        value: y1 + b * x + a * x * x,
    }
}

/// Times at which `values` crosses `level` upwards, linearly interpolated between samples.
pub fn zero_up_crossings(
    times: &[f64],
    values: &[f64],
    level: f64,
) -> Result<Vec<f64>, MetricsError> {
    check_signal(times, values, 2)?;
    let mut crossings = Vec::new();
    for i in 1..values.len() {
        let (a, b) = (values[i - 1] - level, values[i] - level);
        if a < 0.0 && b >= 0.0 {
            crossings.push(times[i - 1] + (times[i] - times[i - 1]) * (-a / (b - a)));
        }
    }
    Ok(crossings)
}

/// Mean spacing of successive event times, `(t_last - t_first) / (n - 1)`; `None` below two.
pub fn mean_period(event_times: &[f64]) -> Option<f64> {
    match event_times {
        [first, .., last] => Some((last - first) / (event_times.len() - 1) as f64),
        _ => None,
    }
}

/// Result of [`analyse_free_decay`].
#[derive(Clone, Debug, PartialEq)]
pub struct FreeDecay {
    /// Damped period `T_d` (s).
    pub damped_period: f64,
    /// Logarithmic decrement per full cycle `δ`.
    pub log_decrement: f64,
    /// `ζ = δ / sqrt(4π² + δ²)`.
    pub damping_ratio: f64,
    /// Undamped natural period `T_n = T_d sqrt(1 - ζ²)` (s).
    pub natural_period: f64,
    /// The alternating maxima and minima that were used, in time order.
    pub extrema: Vec<Peak>,
}

/// Damped period, logarithmic decrement and damping ratio of a free-decay record inside `window`.
///
/// Extrema are taken in time order while they alternate (maximum, minimum, ...) and while the
/// peak-to-trough height stays above `min_relative_height` times the first one, so the analysis
/// stops where the oscillation has decayed into drift or numerical noise. At least three extrema
/// (one full cycle) are required.
pub fn analyse_free_decay(
    times: &[f64],
    values: &[f64],
    window: Window,
    min_relative_height: f64,
) -> Result<FreeDecay, MetricsError> {
    check_signal(times, values, 3)?;
    let first = times.partition_point(|&t| t < window.start);
    let last = times.partition_point(|&t| t <= window.end);
    let (t, y) = (&times[first..last], &values[first..last]);
    let too_few = |found| MetricsError::TooFewExtrema {
        found,
        needed: 3,
        start: window.start,
        end: window.end,
    };
    if t.len() < 3 {
        return Err(too_few(0));
    }
    let mut all: Vec<(Peak, bool)> = find_peaks(t, y)?.into_iter().map(|p| (p, true)).collect();
    all.extend(find_troughs(t, y)?.into_iter().map(|p| (p, false)));
    all.sort_by(|a, b| a.0.time.total_cmp(&b.0.time));

    let mut extrema: Vec<Peak> = Vec::new();
    let mut last_is_max: Option<bool> = None;
    let mut first_height: Option<f64> = None;
    for (peak, is_max) in all {
        if last_is_max == Some(is_max) {
            break;
        }
        if let Some(previous) = extrema.last() {
            let height = (peak.value - previous.value).abs();
            let h0 = *first_height.get_or_insert(height);
            if height.is_nan() || height <= min_relative_height * h0 {
                break;
            }
        }
        last_is_max = Some(is_max);
        extrema.push(Peak {
            index: peak.index + first,
            ..peak
        });
    }
    if extrema.len() < 3 {
        return Err(too_few(extrema.len()));
    }

    let times_of_extrema: Vec<f64> = extrema.iter().map(|p| p.time).collect();
    let half_period = mean_period(&times_of_extrema).expect("at least three extrema");
    let damped_period = 2.0 * half_period;

    let log_heights: Vec<f64> = extrema
        .windows(2)
        .map(|w| (w[1].value - w[0].value).abs().ln())
        .collect();
    let half_cycle_decrement = -least_squares_slope(&log_heights);
    let log_decrement = 2.0 * half_cycle_decrement;
    let damping_ratio = log_decrement / (4.0 * PI * PI + log_decrement * log_decrement).sqrt();
    let natural_period = damped_period * (1.0 - damping_ratio * damping_ratio).sqrt();
    Ok(FreeDecay {
        damped_period,
        log_decrement,
        damping_ratio,
        natural_period,
        extrema,
    })
}

/// Slope of the least-squares line through `(k, y_k)`, k = 0, 1, ...; 0 for a single point.
fn least_squares_slope(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    if y.len() < 2 {
        return 0.0;
    }
    let mean_k = (n - 1.0) / 2.0;
    let mean_y = y.iter().sum::<f64>() / n;
    let (mut num, mut den) = (0.0, 0.0);
    for (k, &v) in y.iter().enumerate() {
        let dk = k as f64 - mean_k;
        num += dk * (v - mean_y);
        den += dk * dk;
    }
    num / den
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(start: f64, end: f64, dt: f64) -> Vec<f64> {
        let n = ((end - start) / dt).round() as usize;
        (0..=n).map(|k| start + k as f64 * dt).collect()
    }

    /// `c + A e^{-ζ ω_n t} cos(ω_d t + φ)` with the damped period `td`.
    fn damped_sinusoid(
        t: &[f64],
        td: f64,
        zeta: f64,
        amplitude: f64,
        offset: f64,
        phase: f64,
    ) -> Vec<f64> {
        let wd = 2.0 * PI / td;
        let wn = wd / (1.0 - zeta * zeta).sqrt();
        t.iter()
            .map(|&t| offset + amplitude * (-zeta * wn * t).exp() * (wd * t + phase).cos())
            .collect()
    }

    #[test]
    fn damped_sinusoid_gives_back_its_period_and_damping() {
        // The barge pitch decay: T_d = 11.44 s, ζ ≈ 6 %, sampled at the reference's 0.05 s.
        for &(td, zeta, offset, phase) in &[
            (11.44, 0.06, 0.3, 0.0),
            (7.5, 0.02, -1.0, 1.1),
            (5.3, 0.15, 0.0, -0.4),
        ] {
            let t = grid(0.0, 200.0, 0.05);
            let y = damped_sinusoid(&t, td, zeta, 4.0, offset, phase);
            let decay = analyse_free_decay(&t, &y, Window::new(0.0, 200.0), 0.02).unwrap();
            let period_error = (decay.damped_period - td).abs() / td;
            let zeta_error = (decay.damping_ratio - zeta).abs() / zeta;
            assert!(
                period_error < 1e-3,
                "T_d {} vs {td}: {period_error:e}",
                decay.damped_period
            );
            assert!(
                zeta_error < 1e-3,
                "ζ {} vs {zeta}: {zeta_error:e}",
                decay.damping_ratio
            );
            let tn = td * (1.0 - zeta * zeta).sqrt();
            assert!((decay.natural_period - tn).abs() / tn < 1e-3);
            assert!(decay.extrema.len() >= 5);
        }
    }

    #[test]
    fn extrema_stop_where_the_decay_meets_a_constant_offset_noise_floor() {
        // After the oscillation has decayed below 1e-4 of its start a tiny fast ripple remains;
        // the height threshold must stop before it pollutes the period.
        let t = grid(0.0, 300.0, 0.05);
        let mut y = damped_sinusoid(&t, 10.0, 0.08, 1.0, 0.0, 0.0);
        for (yi, ti) in y.iter_mut().zip(&t) {
            *yi += 1e-6 * (2.0 * PI * ti / 0.7).sin();
        }
        let decay = analyse_free_decay(&t, &y, Window::new(0.0, 300.0), 0.01).unwrap();
        assert!(
            (decay.damped_period - 10.0).abs() / 10.0 < 1e-3,
            "{}",
            decay.damped_period
        );
    }

    #[test]
    fn zero_up_crossings_of_a_sine_are_one_period_apart() {
        let t = grid(0.0, 100.0, 0.05);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| (2.0 * PI * t / 9.0 + 0.3).sin())
            .collect();
        let crossings = zero_up_crossings(&t, &y, 0.0).unwrap();
        let period = mean_period(&crossings).unwrap();
        assert!((period - 9.0).abs() / 9.0 < 1e-4, "{period}");
        // First up-crossing where 2πt/9 + 0.3 = 2π.
        assert!((crossings[0] - 9.0 * (1.0 - 0.3 / (2.0 * PI))).abs() < 1e-3);
    }

    #[test]
    fn parabolic_refinement_locates_a_peak_between_samples() {
        let t = grid(0.0, 10.0, 0.5);
        let y: Vec<f64> = t.iter().map(|&t| 3.0 - (t - 4.2).powi(2)).collect();
        let peaks = find_peaks(&t, &y).unwrap();
        assert_eq!(peaks.len(), 1);
        assert!((peaks[0].time - 4.2).abs() < 1e-12);
        assert!((peaks[0].value - 3.0).abs() < 1e-12);
        let troughs = find_troughs(&t, &y.iter().map(|v| -v).collect::<Vec<_>>()).unwrap();
        assert!((troughs[0].value + 3.0).abs() < 1e-12);
    }

    #[test]
    fn linear_resampling_is_exact_for_a_linear_signal_and_refuses_extrapolation() {
        let t = [0.0, 0.3, 1.0, 2.5];
        let y: Vec<f64> = t.iter().map(|t| 2.0 * t - 1.0).collect();
        let at = [0.0, 0.1, 0.3, 1.7, 2.5];
        let r = resample_linear(&t, &y, &at).unwrap();
        for (ri, ti) in r.iter().zip(at) {
            assert!((ri - (2.0 * ti - 1.0)).abs() < 1e-14);
        }
        assert!(matches!(
            resample_linear(&t, &y, &[2.6]),
            Err(MetricsError::OutOfRange { .. })
        ));
        assert!(matches!(
            resample_linear(&[0.0, 0.0], &[1.0, 2.0], &[0.0]),
            Err(MetricsError::NotIncreasing { .. })
        ));
        assert!(matches!(
            resample_linear(&t, &y[..3], &[0.0]),
            Err(MetricsError::LengthMismatch { .. })
        ));
    }

    #[test]
    fn nrmse_of_known_errors() {
        let t_ref = grid(0.0, 90.0, 0.05);
        let reference: Vec<f64> = t_ref
            .iter()
            .map(|&t| 2.0 * (2.0 * PI * t / 9.0).sin())
            .collect();
        // A constant offset e gives e / range = e / 4.
        let shifted: Vec<f64> = reference.iter().map(|r| r + 0.1).collect();
        let e = nrmse(&t_ref, &shifted, &t_ref, &reference, Window::new(0.0, 90.0)).unwrap();
        assert!((e - 0.1 / 4.0).abs() < 1e-6, "{e}");
        // 10 % gain over whole periods: RMS = 0.1 · A/√2, range 2A, so 0.1 / (2√2).
        let t_sim = grid(0.0, 90.0, 0.0125);
        let scaled: Vec<f64> = t_sim
            .iter()
            .map(|&t| 2.2 * (2.0 * PI * t / 9.0).sin())
            .collect();
        let e = nrmse(&t_sim, &scaled, &t_ref, &reference, Window::new(0.0, 90.0)).unwrap();
        assert!((e - 0.1 / (2.0 * 2f64.sqrt())).abs() < 1e-4, "{e}");
        // The identical signal on a finer grid: only the interpolation error, O((ω dt)²/8).
        let same: Vec<f64> = t_sim
            .iter()
            .map(|&t| 2.0 * (2.0 * PI * t / 9.0).sin())
            .collect();
        let e = nrmse(&t_sim, &same, &t_ref, &reference, Window::new(10.0, 50.0)).unwrap();
        assert!(e < 1e-5, "{e}");
        assert!(matches!(
            nrmse(
                &t_ref,
                &reference,
                &t_ref,
                &vec![1.0; t_ref.len()],
                Window::new(0.0, 90.0)
            ),
            Err(MetricsError::FlatReference { .. })
        ));
        assert!(matches!(
            nrmse(
                &t_ref,
                &reference,
                &t_ref,
                &reference,
                Window::new(100.0, 200.0)
            ),
            Err(MetricsError::EmptyWindow { .. })
        ));
    }

    #[test]
    fn window_statistics_of_a_sine_over_whole_periods() {
        let t: Vec<f64> = (0..=4000).map(|i| i as f64 * 0.005).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|t| 1.5 + 2.0 * (2.0 * PI * 0.5 * t).sin())
            .collect();
        // 5 periods: 2000 samples from t = 2 (the window ends between two samples)
        let s = window_statistics(&t, &v, Window::new(2.0, 11.9975)).unwrap();
        assert!((s.mean - 1.5).abs() < 1e-12, "{}", s.mean);
        assert!((s.std - 2.0 / 2f64.sqrt()).abs() < 1e-12, "{}", s.std);
        assert!((s.half_range() - 2.0).abs() < 1e-9 && (s.max - 3.5).abs() < 1e-9);
        assert!(window_statistics(&t, &v, Window::new(50.0, 60.0)).is_err());
    }
}
