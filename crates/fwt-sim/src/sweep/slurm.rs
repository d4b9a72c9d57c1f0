//! The Slurm job array of a sweep (`fwt-sim sweep SWEEP.toml --out DIR --slurm [--submit]`):
//! one array task per run still to do, each running `fwt-sim sweep --task $SLURM_ARRAY_TASK_ID
//! --out DIR` (the same single-run task as the local executor); Slurm does the distribution.
//! `fwt-sim sweep --collect DIR` then builds the manifest and the statistics table.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::plan::Plan;
use super::{SweepError, io_err, write_atomic};

/// Resources and limits of the array tasks.
#[derive(Clone, Debug)]
pub struct SlurmOptions {
    /// `--time` of each task, e.g. `00:30:00`.
    pub time: String,
    /// `--cpus-per-task`.
    pub cpus_per_task: usize,
    /// `--mem` of each task, e.g. `2G`.
    pub mem: String,
    pub partition: Option<String>,
    pub account: Option<String>,
    /// At most this many tasks at once (`--array=...%N`).
    pub max_parallel: Option<usize>,
    /// Further `#SBATCH` options, verbatim (`--qos=short`).
    pub extra: Vec<String>,
    /// The `fwt-sim` executable the tasks run (an absolute path on the cluster's file system).
    pub exe: PathBuf,
}

/// `0-5,7,9-23`: the indices as Slurm's array ranges.
pub fn array_ranges(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        parts.push(if end == start {
            format!("{start}")
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    parts.join(",")
}

/// Single-quoted for bash.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

fn sbatch_value(name: &str, v: &str) -> Result<String, SweepError> {
    if v.contains(['\n', '\r']) || v.trim().is_empty() {
        return Err(SweepError::Other(format!(
            "--{name}: `{v}` is not a single-line value"
        )));
    }
    Ok(v.trim().to_string())
}

/// The text of the job-array script for the runs `todo` of the plan in `dir` (absolute).
pub fn script(
    dir: &Path,
    plan: &Plan,
    todo: &[usize],
    opts: &SlurmOptions,
) -> Result<String, SweepError> {
    let dir_s = dir.display().to_string();
    let name = plan
        .sweep_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    let mut array = array_ranges(todo);
    if let Some(n) = opts.max_parallel {
        array.push_str(&format!("%{n}"));
    }
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# Written by fwt-sim {} sweep --slurm: one array task per run still to do ({} of {}) of\n# {}\n# Submit: sbatch {dir_s}/sweep.sbatch; then: fwt-sim sweep --collect {dir_s}\n",
        env!("CARGO_PKG_VERSION"),
        todo.len(),
        plan.runs.len(),
        plan.sweep_file.display()
    ));
    s.push_str(&format!(
        "#SBATCH --job-name=fwt-{}\n",
        sbatch_value("job-name", &name)?
    ));
    s.push_str(&format!("#SBATCH --array={array}\n"));
    s.push_str("#SBATCH --ntasks=1\n");
    s.push_str(&format!(
        "#SBATCH --cpus-per-task={}\n",
        opts.cpus_per_task.max(1)
    ));
    s.push_str(&format!(
        "#SBATCH --mem={}\n",
        sbatch_value("mem", &opts.mem)?
    ));
    s.push_str(&format!(
        "#SBATCH --time={}\n",
        sbatch_value("time", &opts.time)?
    ));
    s.push_str(&format!("#SBATCH --output={dir_s}/slurm/%A_%a.txt\n"));
    if let Some(p) = &opts.partition {
        s.push_str(&format!(
            "#SBATCH --partition={}\n",
            sbatch_value("partition", p)?
        ));
    }
    if let Some(a) = &opts.account {
        s.push_str(&format!(
            "#SBATCH --account={}\n",
            sbatch_value("account", a)?
        ));
    }
    for e in &opts.extra {
        s.push_str(&format!("#SBATCH {}\n", sbatch_value("sbatch-option", e)?));
    }
    s.push_str("set -u\n");
    s.push_str("# one thread per run: the same numbers as the local executor's workers\n");
    s.push_str("export RAYON_NUM_THREADS=1\n");
    s.push_str(&format!("dir={}\n", sh_quote(&dir_s)));
    s.push_str("printf -v id 'r%04d' \"$SLURM_ARRAY_TASK_ID\"\n");
    s.push_str(&format!(
        "exec {} sweep --task \"$SLURM_ARRAY_TASK_ID\" --out \"$dir\" >\"$dir/runs/$id/run.log\" 2>&1\n",
        sh_quote(&opts.exe.display().to_string())
    ));
    Ok(s)
}

/// Writes `DIR/sweep.sbatch` (and the `slurm/` folder for Slurm's output) and returns its path.
pub fn write_script(
    dir: &Path,
    plan: &Plan,
    todo: &[usize],
    opts: &SlurmOptions,
) -> Result<PathBuf, SweepError> {
    let text = script(dir, plan, todo, opts)?;
    let slurm_dir = dir.join("slurm");
    std::fs::create_dir_all(&slurm_dir).map_err(io_err(&slurm_dir))?;
    let path = dir.join("sweep.sbatch");
    write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// Submits the script with `sbatch --parsable` and returns the job id (also written to
/// `DIR/slurm/job_id`).
pub fn submit(dir: &Path, script: &Path) -> Result<String, SweepError> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| {
            SweepError::Other(format!(
                "cannot run sbatch ({e}): is Slurm installed here? The script is {}",
                script.display()
            ))
        })?;
    if !out.status.success() {
        return Err(SweepError::Other(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        return Err(SweepError::Other(format!(
            "sbatch printed no job id (stdout: {text:?})"
        )));
    }
    let p = dir.join("slurm").join("job_id");
    write_atomic(&p, format!("{id}\n").as_bytes())?;
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_compress_consecutive_indices() {
        assert_eq!(array_ranges(&[0, 1, 2, 3, 5, 7, 8, 23]), "0-3,5,7-8,23");
        assert_eq!(array_ranges(&[4]), "4");
        assert_eq!(array_ranges(&[]), "");
    }

    #[test]
    fn quoting() {
        assert_eq!(sh_quote("/a b/it's"), "'/a b/it'\\''s'");
        assert!(sbatch_value("time", "1:00\n#SBATCH --x").is_err());
    }
}
