//! The manifest (`manifest.csv`, `manifest.json`) and the statistics table (`stats.csv`) of a
//! sweep folder, built from the plan and what the tasks wrote: the local executor calls
//! [`collect`] as runs finish, `fwt-sim sweep --collect DIR` after a Slurm job.

use std::path::Path;

use serde::Serialize;

use super::plan::{Plan, PlannedRun};
use super::task::{RunStatus, read_status};
use super::{SweepError, write_atomic, write_json};
use crate::output::stats::STATS_COLUMNS;

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunState {
    /// Finished, results and statistics written.
    Ok,
    /// Failed (invalid case, or the run stopped with an error); the error is recorded.
    Failed,
    /// Started but never finished: still running, or killed (Ctrl-C, a Slurm time limit).
    Incomplete,
    /// Not started, or its results belong to a case that has changed since.
    Pending,
}

impl RunState {
    pub fn as_str(&self) -> &'static str {
        match self {
            RunState::Ok => "ok",
            RunState::Failed => "failed",
            RunState::Incomplete => "incomplete",
            RunState::Pending => "pending",
        }
    }

    /// The state of a run given its status file.
    pub fn of(run: &PlannedRun, status: Option<&RunStatus>) -> RunState {
        match status {
            None => RunState::Pending,
            Some(s) if s.hash != run.hash => RunState::Pending,
            Some(s) => match s.status.as_str() {
                "ok" => RunState::Ok,
                "failed" => RunState::Failed,
                _ => RunState::Incomplete,
            },
        }
    }
}

/// One manifest row.
#[derive(Clone, Debug, Serialize)]
pub struct ManifestRow {
    pub run: String,
    pub status: RunState,
    pub wall_time_s: Option<f64>,
    /// The axis keys' values (TOML text); in JSON an object of the values.
    #[serde(serialize_with = "axes_as_object")]
    pub axes: Vec<(String, String)>,
    pub overrides: Vec<String>,
    pub hash: String,
    pub host: Option<String>,
    pub error: Option<String>,
}

/// `[("wind.speed", "8.0"), ("wind.type", "\"kaimal\"")]` as `{"wind.speed": 8.0,
/// "wind.type": "kaimal"}`: the TOML values as JSON values (null where an extra run does not
/// set the key).
fn axes_as_object<S: serde::Serializer>(
    axes: &[(String, String)],
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut map = s.serialize_map(Some(axes.len()))?;
    for (k, text) in axes {
        if text.is_empty() {
            // an extra run that does not set this key
            map.serialize_entry(k, &serde_json::Value::Null)?;
            continue;
        }
        let value = toml::from_str::<toml::Table>(&format!("v = {text}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .and_then(|v| serde_json::to_value(v).ok())
            .unwrap_or_else(|| serde_json::Value::String(text.clone()));
        map.serialize_entry(k, &value)?;
    }
    map.end()
}

/// The manifest of a sweep folder.
#[derive(Clone, Debug, Serialize)]
pub struct Manifest {
    pub sweep_file: String,
    pub case: String,
    pub axis_keys: Vec<String>,
    pub runs: Vec<ManifestRow>,
}

impl Manifest {
    pub fn count(&self, state: RunState) -> usize {
        self.runs.iter().filter(|r| r.status == state).count()
    }

    /// Sum of the wall times of the finished and failed runs (s).
    pub fn total_run_time(&self) -> f64 {
        self.runs.iter().filter_map(|r| r.wall_time_s).sum()
    }

    /// `24 runs: 23 ok, 1 failed, 0 incomplete, 0 pending`.
    pub fn counts_line(&self) -> String {
        format!(
            "{} runs: {} ok, {} failed, {} incomplete, {} pending",
            self.runs.len(),
            self.count(RunState::Ok),
            self.count(RunState::Failed),
            self.count(RunState::Incomplete),
            self.count(RunState::Pending)
        )
    }
}

/// Reads every run's status into a manifest (without writing anything).
pub fn manifest(dir: &Path, plan: &Plan) -> Result<Manifest, SweepError> {
    let mut runs = Vec::with_capacity(plan.runs.len());
    for r in &plan.runs {
        let status = read_status(dir, r)?;
        let state = RunState::of(r, status.as_ref());
        let current = status.filter(|s| s.hash == r.hash);
        runs.push(ManifestRow {
            run: r.id.clone(),
            status: state,
            wall_time_s: current.as_ref().and_then(|s| s.wall_time_s),
            axes: r.axis_values.clone(),
            overrides: r.overrides.clone(),
            hash: r.hash.clone(),
            host: current.as_ref().and_then(|s| s.host.clone()),
            error: current.and_then(|s| s.error),
        });
    }
    Ok(Manifest {
        sweep_file: plan.sweep_file.display().to_string(),
        case: plan.case.display().to_string(),
        axis_keys: plan.axis_keys.clone(),
        runs,
    })
}

fn csv_line(fields: &[String]) -> String {
    let mut s = String::new();
    for (i, f) in fields.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        crate::output::csv_writer_field(&mut s, f);
    }
    s.push('\n');
    s
}

/// The text of `manifest.csv`: `run,status,wall_time_s,<axis keys>,overrides,hash,host,error`.
pub fn manifest_csv(m: &Manifest) -> String {
    let mut header: Vec<String> = ["run", "status", "wall_time_s"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(m.axis_keys.iter().cloned());
    header.extend(["overrides", "hash", "host", "error"].map(String::from));
    let mut s = csv_line(&header);
    for r in &m.runs {
        let mut row = vec![
            r.run.clone(),
            r.status.as_str().to_string(),
            r.wall_time_s.map(|t| format!("{t:.3}")).unwrap_or_default(),
        ];
        for k in &m.axis_keys {
            row.push(
                r.axes
                    .iter()
                    .find(|(kk, _)| kk == k)
                    .map(|(_, v)| v.clone())
                    .unwrap_or_default(),
            );
        }
        row.push(r.overrides.join(" "));
        row.push(r.hash.clone());
        row.push(r.host.clone().unwrap_or_default());
        row.push(r.error.clone().unwrap_or_default().replace('\n', " "));
        s.push_str(&csv_line(&row));
    }
    s
}

/// The sweep's statistics table: every finished run's `<stem>.stats.csv` rows behind its run
/// id and axis values (`run,<axis keys>,channel,unit,mean,std,min,max,del,m`), in run order.
/// The rows are copied as text, so the table is as reproducible as the runs' files.
///
/// A run whose status still says `ok` while its statistics file is gone is being redone (its
/// task removes the file when it starts, `--force`): it is left out and marked `incomplete` in
/// `m`, so that a manifest written while tasks run is never ahead of the table.
pub fn stats_table(dir: &Path, plan: &Plan, m: &mut Manifest) -> Result<String, SweepError> {
    let mut header: Vec<String> = vec!["run".into()];
    header.extend(plan.axis_keys.iter().cloned());
    let mut s = csv_line(&header);
    s.pop();
    s.push(',');
    s.push_str(&STATS_COLUMNS.join(","));
    s.push('\n');
    for (r, row) in plan.runs.iter().zip(m.runs.iter_mut()) {
        if row.status != RunState::Ok {
            continue;
        }
        let path = Plan::run_dir(dir, r).join(format!("{}.stats.csv", plan.stem));
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                row.status = RunState::Incomplete;
                continue;
            }
            Err(e) => return Err(super::io_err(&path)(e)),
        };
        let mut prefix = vec![r.id.clone()];
        prefix.extend(row.axes.iter().map(|(_, v)| v.clone()));
        let mut p = csv_line(&prefix);
        p.pop();
        for line in text.lines().skip(1) {
            s.push_str(&p);
            s.push(',');
            s.push_str(line);
            s.push('\n');
        }
    }
    Ok(s)
}

/// Writes `manifest.csv`, `manifest.json` and `stats.csv` of the sweep folder `dir` from what
/// the tasks wrote, and returns the manifest.
pub fn collect(dir: &Path) -> Result<Manifest, SweepError> {
    let plan = Plan::read(dir)?;
    write_manifest(dir, &plan)
}

/// As [`collect`] with the plan at hand.
pub fn write_manifest(dir: &Path, plan: &Plan) -> Result<Manifest, SweepError> {
    let mut m = manifest(dir, plan)?;
    let table = stats_table(dir, plan, &mut m)?;
    write_atomic(&dir.join("manifest.csv"), manifest_csv(&m).as_bytes())?;
    write_json(&dir.join("manifest.json"), &m)?;
    write_atomic(&dir.join("stats.csv"), table.as_bytes())?;
    Ok(m)
}
