//! Helpers of the cross-crate integration tests: run a shipped case through `fwt-sim`'s runner
//! (the one coordinator) into memory, read OpenFAST references.

use std::path::{Path, PathBuf};

use fwt_sim::case::Case;
use fwt_sim::runner::{MemorySink, RunSummary, run_with_sink};

/// A shipped case file, by its path relative to `cases/`.
pub fn case_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cases")
        .join(relative)
}

/// Runs a shipped case with `--set` overrides; returns the channels in memory and the summary.
pub fn run_case(relative: &str, overrides: &[&str]) -> (MemorySink, RunSummary) {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let case = Case::load(&case_path(relative), &overrides)
        .unwrap_or_else(|e| panic!("case {relative}: {e}"));
    let mut sink = MemorySink::default();
    let summary = run_with_sink(&case, &mut sink, false)
        .unwrap_or_else(|e| panic!("run of {relative} failed: {e:#}"));
    (sink, summary)
}

/// Channel `name` of a run (panics naming the channel when absent).
pub fn channel(sink: &MemorySink, name: &str) -> Vec<f64> {
    sink.channel(name)
        .unwrap_or_else(|| panic!("channel {name} missing"))
}

/// Mean of `values` over the samples with `times` in `[t0, t1]`.
pub fn mean_between(times: &[f64], values: &[f64], t0: f64, t1: f64) -> f64 {
    let (s, n) = times
        .iter()
        .zip(values)
        .filter(|(t, _)| **t >= t0 - 1e-9 && **t <= t1 + 1e-9)
        .fold((0.0, 0usize), |(s, n), (_, v)| (s + v, n + 1));
    s / n.max(1) as f64
}

/// True when the shared reference data is there; otherwise prints why the caller skips.
pub fn have_reference(relative: &str) -> Option<PathBuf> {
    fwt_core::testdata::reference_file(relative)
}
