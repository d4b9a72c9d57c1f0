//! Evaluation of the validation checks on a simulated and a reference output.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use fwt_sim::output::OutFile;
use fwt_sim::output::metrics::{FreeDecay, Window, analyse_free_decay, nrmse, window_statistics};

use crate::cases::{Check, Metric, ValidationCase};

/// A result for the simulation and one for the reference.
type SimAndReference<T> = (Result<T, String>, Result<T, String>);

/// The result of one check.
#[derive(Clone, Debug)]
pub struct CheckOutcome {
    pub check: Check,
    /// The compared quantity itself where there is one (period in s, damping ratio), sim and ref.
    pub sim_value: Option<f64>,
    pub ref_value: Option<f64>,
    /// The metric, or why it could not be computed.
    pub error: Result<f64, String>,
}

impl CheckOutcome {
    /// A check with a tolerance fails when its metric exceeds it or cannot be computed;
    /// report-only checks never fail.
    pub fn failed(&self) -> bool {
        match (self.check.tolerance, &self.error) {
            (None, _) => false,
            (Some(tol), Ok(e)) => e.is_nan() || *e > tol,
            (Some(_), Err(_)) => true,
        }
    }
}

fn column<'a>(file: &'a OutFile, name: &str, role: &str) -> Result<&'a [f64], String> {
    file.channel(name).ok_or_else(|| {
        format!(
            "{role} output {} has no channel {name}",
            file.path.display()
        )
    })
}

fn time_column<'a>(file: &'a OutFile, role: &str) -> Result<&'a [f64], String> {
    column(file, "Time", role)
}

fn check_units(sim: &OutFile, reference: &OutFile, channel: &str) -> Result<(), String> {
    match (sim.unit(channel), reference.unit(channel)) {
        (Some(s), Some(r)) if !s.eq_ignore_ascii_case(r) => Err(format!(
            "unit mismatch for {channel}: simulation ({s}) vs reference ({r})"
        )),
        _ => Ok(()),
    }
}

fn decay_of(
    file: &OutFile,
    role: &str,
    channel: &str,
    case: &ValidationCase,
) -> Result<FreeDecay, String> {
    let time = time_column(file, role)?;
    let values = column(file, channel, role)?;
    let window = Window::new(case.window.0, case.window.1);
    analyse_free_decay(time, values, window, case.decay_min_relative_height)
        .map_err(|e| format!("free-decay analysis of {role} {channel}: {e}"))
}

/// Runs every check of `case` on the simulation output `sim` against `reference`.
pub fn evaluate_case(
    case: &ValidationCase,
    sim: &OutFile,
    reference: &OutFile,
) -> Vec<CheckOutcome> {
    let mut decays: BTreeMap<&str, SimAndReference<FreeDecay>> = BTreeMap::new();
    case.checks
        .iter()
        .map(|check| {
            let channel = check.channel;
            let mut outcome = CheckOutcome {
                check: *check,
                sim_value: None,
                ref_value: None,
                error: Err(String::new()),
            };
            if let Err(e) = check_units(sim, reference, channel) {
                outcome.error = Err(e);
                return outcome;
            }
            match check.metric {
                Metric::Nrmse => {
                    outcome.error = (|| {
                        let window = Window::new(case.window.0, case.window.1);
                        nrmse(
                            time_column(sim, "simulation")?,
                            column(sim, channel, "simulation")?,
                            time_column(reference, "reference")?,
                            column(reference, channel, "reference")?,
                            window,
                        )
                        .map_err(|e| format!("NRMSE of {channel}: {e}"))
                    })();
                }
                Metric::HalfRangeRelativeError
                | Metric::MeanRelativeError
                | Metric::StdRelativeError => {
                    let stats = |file: &OutFile, role: &str| -> Result<f64, String> {
                        let s = window_statistics(
                            time_column(file, role)?,
                            column(file, channel, role)?,
                            Window::new(case.window.0, case.window.1),
                        )
                        .map_err(|e| format!("statistics of {role} {channel}: {e}"))?;
                        Ok(match check.metric {
                            Metric::HalfRangeRelativeError => s.half_range(),
                            Metric::StdRelativeError => s.std,
                            _ => s.mean,
                        })
                    };
                    let (s, r) = (stats(sim, "simulation"), stats(reference, "reference"));
                    outcome.sim_value = s.as_ref().ok().copied();
                    outcome.ref_value = r.as_ref().ok().copied();
                    outcome.error = match (s, r) {
                        (Ok(s), Ok(r)) if r != 0.0 => Ok((s / r - 1.0).abs()),
                        (Ok(_), Ok(_)) => Err(format!("reference {channel} is zero")),
                        (Err(e), _) | (_, Err(e)) => Err(e),
                    };
                }
                Metric::DampedPeriodRelativeError | Metric::DampingRatioAbsoluteError => {
                    let (sim_decay, ref_decay) = decays.entry(channel).or_insert_with(|| {
                        (
                            decay_of(sim, "simulation", channel, case),
                            decay_of(reference, "reference", channel, case),
                        )
                    });
                    let pick = |d: &FreeDecay| match check.metric {
                        Metric::DampedPeriodRelativeError => d.damped_period,
                        _ => d.damping_ratio,
                    };
                    outcome.sim_value = sim_decay.as_ref().ok().map(pick);
                    outcome.ref_value = ref_decay.as_ref().ok().map(pick);
                    outcome.error = match (sim_decay, ref_decay) {
                        (Ok(s), Ok(r)) => Ok(match check.metric {
                            Metric::DampedPeriodRelativeError => {
                                (pick(s) - pick(r)).abs() / pick(r)
                            }
                            _ => (pick(s) - pick(r)).abs(),
                        }),
                        (Err(e), _) | (_, Err(e)) => Err(e.clone()),
                    };
                }
            }
            outcome
        })
        .collect()
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.5}"))
}

/// A fixed-width table of the outcomes of one case.
pub fn format_table(case: &ValidationCase, outcomes: &[CheckOutcome]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "case {} ({} vs {}), window {}-{} s",
        case.name, case.case_file, case.reference, case.window.0, case.window.1
    );
    let _ = writeln!(
        s,
        "  {:<10} {:<26} {:>10} {:>10} {:>11} {:>10}  result",
        "channel", "metric", "sim", "ref", "value", "tolerance"
    );
    for o in outcomes {
        let (value, result) = match &o.error {
            Ok(e) => (
                format!("{:.3}%", 100.0 * e),
                if o.failed() {
                    "FAIL".to_owned()
                } else if o.check.tolerance.is_some() {
                    "ok".to_owned()
                } else {
                    "(info)".to_owned()
                },
            ),
            Err(reason) => (
                "-".to_owned(),
                format!("{}: {reason}", if o.failed() { "FAIL" } else { "n/a" }),
            ),
        };
        let tolerance = o
            .check
            .tolerance
            .map_or_else(|| "-".to_owned(), |t| format!("{:.3}%", 100.0 * t));
        let _ = writeln!(
            s,
            "  {:<10} {:<26} {:>10} {:>10} {:>11} {:>10}  {}",
            o.check.channel,
            o.check.metric.label(),
            fmt_opt(o.sim_value),
            fmt_opt(o.ref_value),
            value,
            tolerance,
            result
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::CASES;
    use fwt_sim::output::metrics::resample_linear;

    fn synthetic(names: &[&str], units: &[&str], columns: Vec<Vec<f64>>) -> OutFile {
        OutFile {
            path: "synthetic.out".into(),
            header: vec![],
            names: names.iter().map(|s| s.to_string()).collect(),
            units: units.iter().map(|s| s.to_string()).collect(),
            columns,
        }
    }

    /// The free-decay reference, or a skip (a failure with `FWT_REQUIRE_REFERENCE=1`).
    fn free_decay_reference() -> Option<OutFile> {
        let case = &CASES[0];
        let Some(path) = crate::reference_path(None, case) else {
            fwt_core::testdata::require_or_skip(&format!(
                "free-decay reference {} not found",
                case.reference
            ));
            return None;
        };
        Some(fwt_sim::output::read_openfast_out(path).unwrap())
    }

    #[test]
    fn reference_against_itself_passes_every_check_with_zero_error() {
        let Some(reference) = free_decay_reference() else {
            return;
        };
        let outcomes = evaluate_case(&CASES[0], &reference, &reference);
        for o in &outcomes {
            assert_eq!(o.error, Ok(0.0), "{:?}", o.check);
            assert!(!o.failed());
        }
        // The reference README states a pitch period of 11.44 s and ζ of 5.7-6.8 %.
        let period = outcomes
            .iter()
            .find(|o| o.check.metric == Metric::DampedPeriodRelativeError)
            .unwrap();
        let period = period.ref_value.unwrap();
        assert!((period - 11.44).abs() < 0.03, "{period}");
        let zeta = outcomes
            .iter()
            .find(|o| o.check.metric == Metric::DampingRatioAbsoluteError)
            .unwrap();
        let zeta = zeta.ref_value.unwrap();
        assert!((0.05..0.075).contains(&zeta), "{zeta}");
    }

    #[test]
    fn a_two_percent_longer_pitch_period_fails_the_period_check() {
        let Some(reference) = free_decay_reference() else {
            return;
        };
        // sim(t) = ref(t / 1.02): every period 2 % longer, amplitudes per cycle unchanged.
        let mut sim = reference.clone();
        let j = sim.channel_index("PtfmPitch").unwrap();
        let time = reference.time();
        let stretched: Vec<f64> = time.iter().map(|t| t / 1.02).collect();
        sim.columns[j] =
            resample_linear(time, reference.channel("PtfmPitch").unwrap(), &stretched).unwrap();
        let outcomes = evaluate_case(&CASES[0], &sim, &reference);
        let period = outcomes
            .iter()
            .find(|o| o.check.metric == Metric::DampedPeriodRelativeError)
            .unwrap();
        assert!(period.failed());
        let error = *period.error.as_ref().unwrap();
        assert!((error - 0.02).abs() < 1e-3, "{error}");
        // Per cycle the decay is the same, so ζ is unchanged up to the resampling.
        let zeta = outcomes
            .iter()
            .find(|o| o.check.metric == Metric::DampingRatioAbsoluteError)
            .unwrap();
        assert!(*zeta.error.as_ref().unwrap() < 1e-3, "{:?}", zeta.error);
    }

    #[test]
    fn nrmse_of_a_pitch_gain_is_the_gain_times_rms_over_range() {
        let Some(reference) = free_decay_reference() else {
            return;
        };
        let mut sim = reference.clone();
        let j = sim.channel_index("PtfmPitch").unwrap();
        sim.columns[j].iter_mut().for_each(|v| *v *= 1.3);
        let pitch = reference.channel("PtfmPitch").unwrap();
        let rms = (pitch.iter().map(|p| p * p).sum::<f64>() / pitch.len() as f64).sqrt();
        let range = pitch.iter().copied().fold(f64::MIN, f64::max)
            - pitch.iter().copied().fold(f64::MAX, f64::min);
        let outcomes = evaluate_case(&CASES[0], &sim, &reference);
        let nrmse = outcomes
            .iter()
            .find(|o| o.check.channel == "PtfmPitch" && o.check.metric == Metric::Nrmse)
            .unwrap();
        let value = *nrmse.error.as_ref().unwrap();
        assert!((value - 0.3 * rms / range).abs() < 1e-12, "{value}");
        // 30 % on every value of this decaying record is only about 3.3 % NRMSE: over the limit.
        assert!(nrmse.failed(), "{value}");
        // A pure gain leaves the period unchanged.
        let period = outcomes
            .iter()
            .find(|o| o.check.metric == Metric::DampedPeriodRelativeError)
            .unwrap();
        assert!(period.error.as_ref().unwrap().abs() < 1e-12);
    }

    #[test]
    fn missing_channel_and_unit_mismatch_fail_with_a_reason() {
        let t: Vec<f64> = (0..=4000).map(|k| 0.05 * k as f64).collect();
        let pitch: Vec<f64> = t
            .iter()
            .map(|&t| 4.0 * (-0.03 * t).exp() * (2.0 * std::f64::consts::PI * t / 11.44).cos())
            .collect();
        let reference = synthetic(
            &["Time", "PtfmPitch", "PtfmHeave", "PtfmSurge"],
            &["s", "deg", "m", "m"],
            vec![t.clone(), pitch.clone(), pitch.clone(), pitch.clone()],
        );
        let radians: Vec<f64> = pitch.iter().map(|p| p.to_radians()).collect();
        let sim = synthetic(&["Time", "PtfmPitch"], &["s", "rad"], vec![t, radians]);
        let outcomes = evaluate_case(&CASES[0], &sim, &reference);
        assert!(
            outcomes
                .iter()
                .filter(|o| o.check.tolerance.is_some())
                .all(CheckOutcome::failed)
        );
        let pitch = &outcomes[0];
        assert!(
            pitch.error.as_ref().unwrap_err().contains("unit mismatch"),
            "{:?}",
            pitch.error
        );
        let heave = outcomes
            .iter()
            .find(|o| o.check.channel == "PtfmHeave")
            .unwrap();
        assert!(
            heave
                .error
                .as_ref()
                .unwrap_err()
                .contains("has no channel PtfmHeave"),
            "{:?}",
            heave.error
        );
        let table = format_table(&CASES[0], &outcomes);
        assert!(table.contains("FAIL"));
    }
}
