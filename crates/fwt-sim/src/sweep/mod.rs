//! Design-load-case sweeps (`fwt-sim sweep`): a base case and axes of `--set` overrides,
//! expanded into runs ([`spec`]), planned into an output folder with a content hash per run
//! ([`plan`]), each run executed by one single-run task ([`task`]: the same code whether the
//! task was started by the local executor, [`local`], or by a Slurm array, [`slurm`]), and the
//! results collected into a manifest and one statistics table ([`collect`]).
//!
//! Layout of a sweep folder `DIR`:
//!
//! | path | written by | what |
//! |---|---|---|
//! | `plan.json` | planning | the sweep file, the base case, one entry per run: id, overrides, hash |
//! | `runs/<id>/run.log` | the task's stdout and stderr | the run's summary line or its error |
//! | `runs/<id>/<stem>.out`, `<stem>.stats.csv` | the task | results and their statistics |
//! | `runs/<id>/status.json` | the task (planning for invalid cases) | `running`, `ok` or `failed`, hash, wall time, error |
//! | `manifest.csv`, `manifest.json` | the local executor / `--collect` | run id -> overrides -> status -> wall time |
//! | `stats.csv` | the local executor / `--collect` | every finished run's statistics, one table |
//! | `sweep.sbatch`, `slurm/` | `--slurm` | the job-array script and Slurm's own output files |

pub mod collect;
pub mod local;
pub mod plan;
pub mod sha256;
pub mod slurm;
pub mod spec;
pub mod task;

use std::path::PathBuf;

pub use collect::{Manifest, ManifestRow, RunState, collect};
pub use plan::{Plan, PlannedRun};
pub use spec::SweepSpec;

/// Errors of the sweep machinery; each names the file (and line or key) concerned.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// (The I/O error is part of the message, not a `source`, so that it is printed once.)
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}:{line}: {message}", file.display())]
    Syntax {
        file: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{}: {key}: {message}", file.display())]
    Spec {
        file: PathBuf,
        key: String,
        message: String,
    },
    #[error("{}: {message}", file.display())]
    Json { file: PathBuf, message: String },
    #[error("{}: no run with index {index} (the plan has {count} runs)", plan.display())]
    NoSuchRun {
        plan: PathBuf,
        index: usize,
        count: usize,
    },
    #[error("{0}")]
    Other(String),
}

pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |error| SweepError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Writes a file atomically (a temporary file renamed over it), so that a reader never sees
/// half a manifest or status, even when the writer is interrupted.
pub(crate) fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<(), SweepError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

pub(crate) fn read_json<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
) -> Result<T, SweepError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    serde_json::from_str(&text).map_err(|e| SweepError::Json {
        file: path.to_path_buf(),
        message: format!("line {}: {e}", e.line()),
    })
}

pub(crate) fn write_json<T: serde::Serialize>(
    path: &std::path::Path,
    value: &T,
) -> Result<(), SweepError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| SweepError::Json {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}
