//! Measurements on simulated responses (the free-decay analysis is the project's one,
//! `fwt_core::metrics::series::analyse_free_decay`): the frequency-sweep drivers for pseudo frequency responses (thesis
//! Fig. 4.27-4.28): [`frequency_sweep`] (fixed number of periods per frequency) and
//! [`frequency_sweep_settled`] (settling time with a floor, phase-continuous excitation, drift
//! of the amplitude, reach and clamping reported), with [`clustered_frequencies`] for a sweep
//! that is fine around a resonance and [`largest_step`] to locate jumps.

use crate::body::{RollModel, Simulator};
use crate::error::Result;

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
/// amplitude is measured over `measure` periods. Starts at rest at θ = 0. The sine restarts
/// at phase 0 at each frequency (the moment jumps at the switch); for sweeps through a
/// bistable range use [`frequency_sweep_settled`], which keeps the phase continuous.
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

/// How long each frequency of [`frequency_sweep_settled`] runs.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSettings {
    /// Settling: at least this many periods...
    pub settle_periods: usize,
    /// ...and at least this long (s), whichever is longer.
    pub settle_seconds: f64,
    /// Periods of each of the two measuring windows (the drift compares them).
    pub measure_periods: usize,
}

/// One frequency of a settled sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResponse {
    /// Excitation frequency (Hz).
    pub frequency: f64,
    /// (max − min)/2 of θ over the last measuring window (rad).
    pub amplitude: f64,
    /// (max + min)/2 of θ over the last window (rad).
    pub mean: f64,
    /// Largest |θ| over the last window (rad).
    pub max_abs: f64,
    /// |a_last − a_previous| / a_last of the amplitudes of the last two windows: how far from
    /// steady the response still is.
    pub drift: f64,
    /// Largest |Fr| over the last window (N m/m).
    pub max_radiation: f64,
    /// Interpolations clamped at a grid end so far in the sweep (cumulative).
    pub clamped: usize,
}

/// Like [`frequency_sweep`] but each frequency runs `max(settle_periods / f, settle_seconds)`
/// before two windows of `measure_periods` periods (the last one measured, the one before only
/// for the drift), and the excitation is phase-continuous: `mean + amplitude sin φ(t)` with
/// φ continuous at every switch of frequency, so the moment has no jump there. Starts at rest
/// at θ = 0 and continues from state to state.
pub fn frequency_sweep_settled(
    model: RollModel,
    frequencies: &[f64],
    mean: f64,
    amplitude: f64,
    settings: &SweepSettings,
) -> Result<Vec<SweepResponse>> {
    if settings.measure_periods == 0 || frequencies.iter().any(|f| !(*f > 0.0)) {
        return Err(crate::error::LpvError::InvalidInput(
            "sweep: frequencies must be positive and the measuring window at least one period"
                .into(),
        ));
    }
    let mut sim = Simulator::new(model, 0.0);
    let dt = sim.model.dt;
    let mut out = Vec::with_capacity(frequencies.len());
    // Phase of the excitation at the switch: the moment stays continuous from one frequency to
    // the next (a restart at phase 0 would kick the response by up to `amplitude`).
    let mut phase = 0.0;
    for &f in frequencies {
        let w = 2.0 * std::f64::consts::PI * f;
        let (t0, p0) = (sim.t, phase);
        let moment = move |t: f64| mean + amplitude * (p0 + w * (t - t0)).sin();
        let period = 1.0 / f;
        let settle = (settings.settle_periods as f64 * period).max(settings.settle_seconds);
        for _ in 0..(settle / dt).round() as usize {
            sim.step(&moment)?;
        }
        let window = (settings.measure_periods as f64 * period / dt).round() as usize;
        let mut amp = [0.0; 2];
        let (mut lo, mut hi, mut fr_max) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for a in amp.iter_mut() {
            (lo, hi, fr_max) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
            for _ in 0..window {
                sim.step(&moment)?;
                lo = lo.min(sim.theta);
                hi = hi.max(sim.theta);
                fr_max = fr_max.max(sim.radiation_moment()?.abs());
            }
            *a = 0.5 * (hi - lo);
        }
        phase = (p0 + w * (sim.t - t0)).rem_euclid(2.0 * std::f64::consts::PI);
        out.push(SweepResponse {
            frequency: f,
            amplitude: amp[1],
            mean: 0.5 * (hi + lo),
            max_abs: hi.abs().max(lo.abs()),
            drift: (amp[1] - amp[0]).abs() / amp[1].max(f64::MIN_POSITIVE),
            max_radiation: fr_max,
            clamped: sim.model.clamped_count(),
        });
    }
    Ok(out)
}

/// `n_total` frequencies from `lo` to `hi` (Hz), increasing, with `n_band` of them evenly
/// spaced over `[band_lo, band_hi]` (both included) and the others evenly spaced below and
/// above the band (`lo` and `hi` included), shared in proportion to the lengths outside.
pub fn clustered_frequencies(
    lo: f64,
    hi: f64,
    band_lo: f64,
    band_hi: f64,
    n_band: usize,
    n_total: usize,
) -> Result<Vec<f64>> {
    if !(0.0 < lo && lo < band_lo && band_lo < band_hi && band_hi < hi)
        || n_band < 2
        || n_total < n_band + 2
    {
        return Err(crate::error::LpvError::InvalidInput(format!(
            "clustered frequencies: need 0 < lo < band_lo < band_hi < hi and n_total >= n_band + 2 >= 4 \
             (got {lo}, {band_lo}, {band_hi}, {hi}, {n_band}, {n_total})"
        )));
    }
    let rest = n_total - n_band;
    let below = ((rest as f64) * (band_lo - lo) / ((band_lo - lo) + (hi - band_hi)))
        .round()
        .clamp(1.0, (rest - 1) as f64) as usize;
    let above = rest - below;
    let mut f = Vec::with_capacity(n_total);
    // Below: lo, ..., the last one a step short of band_lo.
    let step_below = (band_lo - lo) / below as f64;
    f.extend((0..below).map(|i| lo + step_below * i as f64));
    let step_band = (band_hi - band_lo) / (n_band - 1) as f64;
    f.extend((0..n_band).map(|i| band_lo + step_band * i as f64));
    let step_above = (hi - band_hi) / above as f64;
    f.extend((1..=above).map(|i| band_hi + step_above * i as f64));
    Ok(f)
}

/// The largest change of amplitude between successive frequencies of a sweep (in sweep
/// order): (frequency before, frequency after, amplitude before, amplitude after) of the step
/// with the largest ratio max(a, b)/min(a, b).
pub fn largest_step(points: &[SweepResponse]) -> Option<(f64, f64, f64, f64)> {
    points
        .windows(2)
        .map(|w| {
            (
                w[0].frequency,
                w[1].frequency,
                w[0].amplitude,
                w[1].amplitude,
            )
        })
        .max_by(|a, b| {
            let r = |x: &(f64, f64, f64, f64)| x.2.max(x.3) / x.2.min(x.3);
            r(a).total_cmp(&r(b))
        })
}
