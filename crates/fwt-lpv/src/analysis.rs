//! Measurements on simulated responses: periods and logarithmic decrements of free
//! oscillations, and the frequency-sweep driver for pseudo frequency responses (thesis
//! Fig. 4.27-4.28).

use crate::body::{RollModel, Simulator};
use crate::error::Result;

/// Period and damping of a free oscillation.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeDecay {
    /// Mean time between successive positive peaks (s).
    pub period: f64,
    /// Mean logarithmic decrement ln(a_k / a_{k+1}) of successive positive peaks.
    pub log_decrement: f64,
    /// Number of peaks used.
    pub peaks: usize,
}

/// Positive peaks (time, value) of a sampled signal, parabola-refined, skipping the start.
pub fn positive_peaks(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for k in 1..y.len().saturating_sub(1) {
        if y[k] > 0.0 && y[k] >= y[k - 1] && y[k] > y[k + 1] {
            let (a, b, c) = (y[k - 1], y[k], y[k + 1]);
            let den = a - 2.0 * b + c;
            let d = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
            let dt = t[k + 1] - t[k];
            out.push((t[k] + d * dt, b - 0.25 * (a - c) * d));
        }
    }
    out
}

/// Period and log decrement over the first `max_peaks` positive peaks (t = 0 excluded).
pub fn free_decay(t: &[f64], y: &[f64], max_peaks: usize) -> Option<FreeDecay> {
    let peaks: Vec<(f64, f64)> = positive_peaks(t, y).into_iter().take(max_peaks).collect();
    if peaks.len() < 2 {
        return None;
    }
    let m = peaks.len() - 1;
    Some(FreeDecay {
        period: (peaks[m].0 - peaks[0].0) / m as f64,
        log_decrement: (peaks[0].1 / peaks[m].1).ln() / m as f64,
        peaks: peaks.len(),
    })
}

/// One frequency of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// Excitation frequency (Hz).
    pub frequency: f64,
    /// Steady-state response amplitude (max − min)/2 over the measuring periods (rad).
    pub amplitude: f64,
}

/// Sinusoidal moments `mean + amplitude sin(2π f t)` at each frequency in turn (the order
/// given: pass them increasing for a sweep up, decreasing for a sweep down), continuing from
/// the state the previous frequency left; at each, `settle` periods are run before the
/// amplitude is measured over `measure` periods. Starts at rest at θ = 0.
pub fn frequency_sweep(
    model: RollModel,
    frequencies: &[f64],
    mean: f64,
    amplitude: f64,
    settle: usize,
    measure: usize,
) -> Result<Vec<SweepPoint>> {
    let mut sim = Simulator::new(model, 0.0);
    let mut out = Vec::with_capacity(frequencies.len());
    for &f in frequencies {
        let w = 2.0 * std::f64::consts::PI * f;
        let t0 = sim.t;
        let moment = move |t: f64| mean + amplitude * (w * (t - t0)).sin();
        let period = 1.0 / f;
        let settle_steps = (settle as f64 * period / sim.model.dt).round() as usize;
        let measure_steps = (measure as f64 * period / sim.model.dt).round() as usize;
        for _ in 0..settle_steps {
            sim.step(&moment)?;
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..measure_steps {
            sim.step(&moment)?;
            lo = lo.min(sim.theta);
            hi = hi.max(sim.theta);
        }
        out.push(SweepPoint {
            frequency: f,
            amplitude: 0.5 * (hi - lo),
        });
    }
    Ok(out)
}
