//! The complete identification of a radiation or excitation model as in the thesis
//! (Sec. 2.2.1.1–2.2.1.2, 2.4.1): scaling, weighted N4SID, stability and pruning, refit,
//! output-error refinement (as `ssest` does after N4SID), optional passivity enforcement, un-scaling and per-entry fit errors; and the conventional
//! multi-SISO baseline (one fit per non-zero entry, then assembly; Fig. 2.2 and 2.4).

use crate::error::{IdentError, Result};
use crate::frequency::{FrequencyResponse, entry_error, entry_errors};
use crate::modal::{Mode, PostOptions, PruneRule, UnstableRule, postprocess};
use crate::n4sid::{N4sidOptions, n4sid};
use crate::passivity::{EnforceOptions, check_passivity, enforce_passivity, log_grid};
use crate::refine::refine;
use crate::statespace::StateSpace;
use faer::Mat;
use num_complex::Complex64 as C64;

/// Settings of [`identify`].
#[derive(Clone, Debug)]
pub struct IdentSettings {
    /// Order of the N4SID model before pruning (thesis: 18 for radiation, 14 for excitation).
    pub order: usize,
    /// Weight `weight` on the frequencies above `omega` (rad/s), 1 below (thesis: 0.001 above 3 rad/s).
    pub high_frequency_weight: Option<(f64, f64)>,
    /// Beyond the thesis: multiply the weight of isolated unresolved spikes
    /// ([`FrequencyResponse::isolated_spikes`] with factor `.0`) by `.1`, so that a resonance
    /// sampled at a single frequency does not take states from the rest of the fit.
    pub spike_weight: Option<(f64, f64)>,
    /// Output scaling Kf (one per output) and input scaling Ku (one per input): the data are
    /// divided element-wise by K = Kf Kuᵀ (thesis Sec. 2.2.1.1).
    pub kf: Vec<f64>,
    pub ku: Vec<f64>,
    pub unstable: UnstableRule,
    pub prune: Option<PruneRule>,
    /// Time advance tc (s) of the excitation model (identification with the delay −tc); 0 for radiation.
    pub time_advance: f64,
    /// Estimate D (false: strictly proper, D = 0).
    pub estimate_d: bool,
    /// Alternating B/C LS sweeps after the post-processing.
    pub refit_sweeps: usize,
    /// Output-error refinement sweeps after the post-processing ([`crate::refine::refine`]); 0: none.
    pub refine_iterations: usize,
    /// Check (and enforce, if violated) passivity of a square radiation model.
    pub enforce_passivity: bool,
    /// Frequency band (rad/s) over which the per-entry errors are reported.
    pub metric_band: (f64, f64),
}

/// What [`identify`] returns.
#[derive(Clone, Debug)]
pub struct Identified {
    /// The final model in SI units (real Jordan basis of the scaled model, then un-scaled).
    pub model: StateSpace,
    /// The same in the scaled units the identification worked in.
    pub scaled_model: StateSpace,
    pub singular_values: Vec<f64>,
    pub modes: Vec<Mode>,
    pub unstable_poles: Vec<C64>,
    pub pruned_poles: Vec<C64>,
    /// Worst relative eigenvalue of the Hermitian part before/after enforcement, the number of
    /// QP iterations and the relative response change (radiation only).
    pub passivity: Option<PassivitySummary>,
    /// Normalised error of every entry over `metric_band` (see [`entry_error`]), isolated
    /// spikes excluded when `spike_weight` is set.
    pub entry_errors: Mat<f64>,
    /// The same with every sample of the band included.
    pub entry_errors_all: Mat<f64>,
}

#[derive(Clone, Debug)]
pub struct PassivitySummary {
    pub worst_before: f64,
    pub worst_omega_before: f64,
    pub worst_after: f64,
    pub iterations: usize,
    pub relative_change: f64,
}

/// 1 up to `cut`, `w` above.
pub fn frequency_weights(omega: &[f64], high: Option<(f64, f64)>) -> Vec<f64> {
    omega
        .iter()
        .map(|&x| match high {
            Some((cut, w)) if x > cut => w,
            _ => 1.0,
        })
        .collect()
}

/// The identification weights of `settings` for (scaled) samples `data`.
pub fn fit_weights(data: &FrequencyResponse, settings: &IdentSettings) -> Vec<f64> {
    let mut w = frequency_weights(&data.omega, settings.high_frequency_weight);
    if let Some((factor, ws)) = settings.spike_weight {
        for (wk, spike) in w.iter_mut().zip(data.isolated_spikes(factor)) {
            if spike {
                *wk *= ws;
            }
        }
    }
    w
}

fn band_weights(omega: &[f64], band: (f64, f64)) -> Vec<f64> {
    omega
        .iter()
        .map(|&w| if w >= band.0 && w <= band.1 { 1.0 } else { 0.0 })
        .collect()
}

/// Metric weights: 1 inside the band, 0 outside and at isolated spikes when `spike_weight` is set.
pub fn metric_weights(data: &FrequencyResponse, settings: &IdentSettings) -> Vec<f64> {
    let mut w = band_weights(&data.omega, settings.metric_band);
    if let Some((factor, _)) = settings.spike_weight {
        for (wk, spike) in w.iter_mut().zip(data.isolated_spikes(factor)) {
            if spike {
                *wk = 0.0;
            }
        }
    }
    w
}

fn check_settings(data: &FrequencyResponse, s: &IdentSettings) -> Result<()> {
    if s.kf.len() != data.n_outputs() || s.ku.len() != data.n_inputs() {
        return Err(IdentError::Dimension(format!(
            "scaling Kf has {} entries for {} outputs, Ku {} for {} inputs",
            s.kf.len(),
            data.n_outputs(),
            s.ku.len(),
            data.n_inputs()
        )));
    }
    if s.metric_band.0.partial_cmp(&s.metric_band.1) != Some(std::cmp::Ordering::Less) {
        return Err(IdentError::InvalidInput(
            "metric band must have lo < hi".into(),
        ));
    }
    Ok(())
}

/// Identifies a model from `data` (SI units) with `settings`.
pub fn identify(data: &FrequencyResponse, settings: &IdentSettings) -> Result<Identified> {
    check_settings(data, settings)?;
    let shifted = if settings.time_advance != 0.0 {
        data.delayed(settings.time_advance)
    } else {
        data.clone()
    };
    let scaled = shifted.scaled(&settings.kf, &settings.ku)?;
    let weights = fit_weights(&scaled, settings);
    let id = n4sid(
        &scaled,
        &N4sidOptions {
            weights: Some(weights.clone()),
            estimate_d: settings.estimate_d,
            ..N4sidOptions::with_order(settings.order)
        },
    )?;
    let post = postprocess(
        &id.model,
        &scaled,
        &weights,
        &PostOptions {
            unstable: settings.unstable,
            prune: settings.prune,
            estimate_d: settings.estimate_d,
            refit_sweeps: settings.refit_sweeps,
        },
    )?;
    let mut pruned_poles = post.pruned_poles.clone();
    let (mut scaled_model, modes) = if settings.refine_iterations > 0 {
        let r = refine(
            &post.model,
            &post.modes,
            &scaled,
            &weights,
            settings.estimate_d,
            settings.refine_iterations,
        )?;
        // The refinement can drive a pole towards the axis: apply the pruning rule again.
        let again = postprocess(
            &r.model,
            &scaled,
            &weights,
            &PostOptions {
                unstable: settings.unstable,
                prune: settings.prune,
                estimate_d: settings.estimate_d,
                refit_sweeps: settings.refit_sweeps,
            },
        )?;
        pruned_poles.extend(again.pruned_poles);
        (again.model, again.modes)
    } else {
        (post.model, post.modes)
    };
    let mut passivity = None;
    if settings.enforce_passivity && scaled_model.n_inputs() == scaled_model.n_outputs() {
        let (lo, hi) = (data.omega[0], data.omega[data.len() - 1]);
        // From three decades below the data (and ω = 0, which check_passivity always adds) to
        // 20x above: a fitted model can be non-passive below the first sample (issue 19).
        let opts = EnforceOptions {
            grid: log_grid(lo / 1000.0, hi * 20.0, 2000),
            congruence: None,
            margin: 1e-6,
            tol: 1e-9,
            max_iterations: 15,
        };
        let e = enforce_passivity(&scaled_model, &scaled, &weights, &opts)?;
        passivity = Some(PassivitySummary {
            worst_before: e.before.worst_relative(),
            worst_omega_before: e.before.worst_omega,
            worst_after: e.after.worst_relative(),
            iterations: e.iterations,
            relative_change: e.relative_change,
        });
        scaled_model = e.model;
    }
    let model = scaled_model
        .unscaled(&settings.kf, &settings.ku)?
        .with_time_advance(settings.time_advance);
    let scaled_model = scaled_model.with_time_advance(settings.time_advance);
    let errs = entry_errors(data, &model, Some(&metric_weights(data, settings)))?;
    let errs_all = entry_errors(
        data,
        &model,
        Some(&band_weights(&data.omega, settings.metric_band)),
    )?;
    Ok(Identified {
        entry_errors_all: errs_all,
        model,
        scaled_model,
        singular_values: id.singular_values,
        modes,
        unstable_poles: post.unstable_poles,
        pruned_poles,
        passivity,
        entry_errors: errs,
    })
}

/// Passivity check of a radiation model in SI units, with the Hermitian part balanced by `ku`.
pub fn radiation_passivity(
    model: &StateSpace,
    omega_lo: f64,
    omega_hi: f64,
    ku: &[f64],
) -> Result<crate::passivity::PassivityReport> {
    check_passivity(model, &log_grid(omega_lo, omega_hi, 1500), Some(ku), 1e-9)
}

/// Order of each SISO fit of the baseline.
#[derive(Clone, Debug)]
pub enum SisoOrder {
    /// The same order for every entry.
    Fixed(usize),
    /// For each entry, the smallest even order up to `max` whose error over the metric band is at
    /// most `targets[(i, j)]` (e.g. the direct-MIMO model's error), else `max`.
    ToMatch { targets: Mat<f64>, max: usize },
}

/// The assembled multi-SISO model.
#[derive(Clone, Debug)]
pub struct SisoBaseline {
    pub model: StateSpace,
    /// (i, j, order) of every fitted entry.
    pub orders: Vec<(usize, usize, usize)>,
    pub entry_errors: Mat<f64>,
    pub entry_errors_all: Mat<f64>,
}

/// Conventional multi-SISO identification: each entry of `entries` is fitted alone (same
/// scaling, weights, delay and stability rule as `settings`, no pruning), then the SISO models
/// are assembled block-diagonally: the states of entry (i, j) are driven by input j and feed
/// output i.
pub fn multi_siso(
    data: &FrequencyResponse,
    entries: &[(usize, usize)],
    order: &SisoOrder,
    settings: &IdentSettings,
) -> Result<SisoBaseline> {
    check_settings(data, settings)?;
    let shifted = if settings.time_advance != 0.0 {
        data.delayed(settings.time_advance)
    } else {
        data.clone()
    };
    let scaled = shifted.scaled(&settings.kf, &settings.ku)?;
    let weights = fit_weights(&scaled, settings);
    let band = metric_weights(data, settings);
    let (l, m) = (data.n_outputs(), data.n_inputs());
    let mut parts: Vec<(usize, usize, StateSpace)> = Vec::new();
    for &(i, j) in entries {
        if i >= l || j >= m {
            return Err(IdentError::InvalidInput(format!(
                "entry ({i}, {j}) outside the {l}x{m} response"
            )));
        }
        let sub = FrequencyResponse::new(
            scaled.omega.clone(),
            scaled
                .k
                .iter()
                .map(|k| Mat::from_fn(1, 1, |_, _| k[(i, j)]))
                .collect(),
        )?;
        let fit = |n: usize| -> Result<StateSpace> {
            let id = n4sid(
                &sub,
                &N4sidOptions {
                    weights: Some(weights.clone()),
                    estimate_d: settings.estimate_d,
                    ..N4sidOptions::with_order(n)
                },
            )?;
            let post = postprocess(
                &id.model,
                &sub,
                &weights,
                &PostOptions {
                    unstable: settings.unstable,
                    prune: None,
                    estimate_d: settings.estimate_d,
                    refit_sweeps: settings.refit_sweeps,
                },
            )?;
            if settings.refine_iterations > 0 {
                Ok(refine(
                    &post.model,
                    &post.modes,
                    &sub,
                    &weights,
                    settings.estimate_d,
                    settings.refine_iterations,
                )?
                .model)
            } else {
                Ok(post.model)
            }
        };
        let err_of = |mdl: &StateSpace| -> f64 {
            // Error in SI units equals the scaled error (per-entry relative measure).
            let f: Vec<C64> = sub
                .omega
                .iter()
                .map(|&w| mdl.freq_response(w)[(0, 0)])
                .collect();
            entry_error(&sub.entry(0, 0), &f, &band)
        };
        let chosen = match order {
            SisoOrder::Fixed(n) => fit(*n)?,
            SisoOrder::ToMatch { targets, max } => {
                let mut best: Option<StateSpace> = None;
                let mut n = 2;
                while n <= *max {
                    let mdl = fit(n)?;
                    let ok = err_of(&mdl) <= targets[(i, j)];
                    best = Some(mdl);
                    if ok {
                        break;
                    }
                    n += 2;
                }
                best.ok_or_else(|| {
                    IdentError::InvalidInput("SISO order search needs max >= 2".into())
                })?
            }
        };
        parts.push((i, j, chosen));
    }
    let ntot: usize = parts.iter().map(|p| p.2.n_states()).sum();
    let mut a = Mat::<f64>::zeros(ntot, ntot);
    let mut b = Mat::<f64>::zeros(ntot, m);
    let mut c = Mat::<f64>::zeros(l, ntot);
    let mut d = Mat::<f64>::zeros(l, m);
    let mut off = 0;
    let mut orders = Vec::new();
    for (i, j, p) in &parts {
        let n = p.n_states();
        for r in 0..n {
            for s in 0..n {
                a[(off + r, off + s)] = p.a[(r, s)];
            }
            b[(off + r, *j)] = p.b[(r, 0)];
            c[(*i, off + r)] = p.c[(0, r)];
        }
        d[(*i, *j)] += p.d[(0, 0)];
        orders.push((*i, *j, n));
        off += n;
    }
    let scaled_model = StateSpace::new(a, b, c, d)?;
    let model = scaled_model
        .unscaled(&settings.kf, &settings.ku)?
        .with_time_advance(settings.time_advance);
    let errs = entry_errors(data, &model, Some(&band))?;
    let errs_all = entry_errors(
        data,
        &model,
        Some(&band_weights(&data.omega, settings.metric_band)),
    )?;
    Ok(SisoBaseline {
        model,
        orders,
        entry_errors: errs,
        entry_errors_all: errs_all,
    })
}

/// Proposes the time advance tc (s) of an excitation model from its impulse response
/// k_e(t) = (1/π) ∫₀^∞ Re{K_e(iω) e^{iωt}} dω (trapezoid over the samples, K_e(0) taken as the
/// first sample): the smallest tc such that |k_e(t)| ≤ `fraction` × max|k_e| for all t < −tc
/// (thesis Sec. 2.2.1.2: e.g. 2 %), searched on [−t_max, 0] with step dt, over all outputs.
pub fn propose_time_advance(
    data: &FrequencyResponse,
    fraction: f64,
    t_max: f64,
    dt: f64,
) -> Result<f64> {
    if !(fraction > 0.0 && t_max > 0.0 && dt > 0.0) {
        return Err(IdentError::InvalidInput(
            "fraction, t_max and dt must be positive".into(),
        ));
    }
    let nt = (2.0 * t_max / dt).round() as usize + 1;
    let times: Vec<f64> = (0..nt).map(|k| -t_max + k as f64 * dt).collect();
    let mut worst_tc = 0.0f64;
    for i in 0..data.n_outputs() {
        for j in 0..data.n_inputs() {
            let e = data.entry(i, j);
            let mut w = vec![0.0];
            w.extend_from_slice(&data.omega);
            let mut v = vec![e[0]];
            v.extend_from_slice(&e);
            let irf: Vec<f64> = times
                .iter()
                .map(|&t| {
                    let f = |k: usize| (v[k] * C64::from_polar(1.0, w[k] * t)).re;
                    (1..w.len())
                        .map(|k| 0.5 * (f(k) + f(k - 1)) * (w[k] - w[k - 1]))
                        .sum::<f64>()
                        / std::f64::consts::PI
                })
                .collect();
            let peak = irf.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if peak == 0.0 {
                continue;
            }
            // Latest negative time at which |k| exceeds the threshold.
            if let Some(k) = (0..nt).find(|&k| times[k] < 0.0 && irf[k].abs() > fraction * peak) {
                worst_tc = worst_tc.max(-times[k]);
            }
        }
    }
    Ok(worst_tc)
}
