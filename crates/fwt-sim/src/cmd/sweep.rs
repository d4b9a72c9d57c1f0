//! `fwt-sim sweep`: design-load-case sweeps on all local cores, as a Slurm job array, and the
//! collection of their results (`fwt_sim::sweep`, `docs/sweeps.md`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use fwt_sim::sweep::local::{LocalOptions, prepare, run_local};
use fwt_sim::sweep::slurm::{SlurmOptions, submit, write_script};
use fwt_sim::sweep::{Plan, RunState, SweepSpec, collect};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Sweep file (TOML: a base case and axes of overrides; see docs/sweeps.md).
    pub sweep: Option<PathBuf>,
    /// Sweep folder: plan, one folder per run, manifest and statistics table.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker processes (default: all cores).
    #[arg(short = 'j', long)]
    pub jobs: Option<usize>,
    /// Override a case value in every run, after the sweep's overrides (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Redo the runs that finished too (default: skip those whose case hash is unchanged).
    #[arg(long)]
    pub force: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Write a Slurm job-array script (DIR/sweep.sbatch) instead of running locally.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: submit the script with sbatch.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: time limit of each task.
    #[arg(long, default_value = "01:00:00", requires = "slurm")]
    pub time: String,
    /// With --slurm: CPUs per task.
    #[arg(long, default_value_t = 1, requires = "slurm")]
    pub cpus_per_task: usize,
    /// With --slurm: memory per task.
    #[arg(long, default_value = "2G", requires = "slurm")]
    pub mem: String,
    /// With --slurm: partition.
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// With --slurm: account.
    #[arg(long, requires = "slurm")]
    pub account: Option<String>,
    /// With --slurm: at most this many tasks at once.
    #[arg(long, requires = "slurm")]
    pub max_parallel: Option<usize>,
    /// With --slurm: a further `#SBATCH` option, verbatim (repeatable), e.g. `--qos=short`.
    #[arg(long = "sbatch-option", requires = "slurm")]
    pub sbatch_options: Vec<String>,
    /// Build the manifest and the statistics table of a sweep folder from what its tasks wrote.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["sweep", "out", "slurm", "task"])]
    pub collect: Option<PathBuf>,
    /// Run task K of the sweep planned in --out (what each worker and Slurm array task runs).
    #[arg(long, value_name = "K", conflicts_with_all = ["sweep", "slurm"])]
    pub task: Option<usize>,
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(p).with_context(|| format!("creating {}", p.display()))?;
    std::fs::canonicalize(p).with_context(|| format!("{}", p.display()))
}

fn print_counts(dir: &Path, m: &fwt_sim::sweep::Manifest) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", m.counts_line());
    for r in m.runs.iter().filter(|r| r.status == RunState::Failed) {
        let e = r
            .error
            .as_deref()
            .unwrap_or("")
            .lines()
            .next()
            .unwrap_or("");
        let _ = writeln!(out, "  {} failed: {e}", r.run);
    }
    let _ = writeln!(
        out,
        "wrote {}, {}, {}",
        dir.join("manifest.csv").display(),
        dir.join("manifest.json").display(),
        dir.join("stats.csv").display()
    );
}

fn failures(dir: &Path, m: &fwt_sim::sweep::Manifest) -> anyhow::Result<()> {
    let not_ok = m.runs.len() - m.count(RunState::Ok);
    if not_ok > 0 {
        bail!(
            "{not_ok} of {} runs did not finish (see {})",
            m.runs.len(),
            dir.join("manifest.csv").display()
        );
    }
    Ok(())
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(dir) = &args.collect {
        let m = collect(dir)?;
        print_counts(dir, &m);
        return failures(dir, &m);
    }
    let Some(out) = &args.out else {
        bail!("--out DIR is required (the sweep folder)");
    };
    if let Some(k) = args.task {
        let dir = absolute(out)?;
        let ok = fwt_sim::sweep::task::run_task(&dir, k)?;
        if !ok {
            bail!("sweep run {k} failed (recorded in its status.json)");
        }
        return Ok(());
    }
    let Some(sweep) = &args.sweep else {
        bail!("a sweep file is required: fwt-sim sweep SWEEP.toml --out DIR");
    };
    let spec = SweepSpec::load(sweep)?;
    let dir = absolute(out)?;
    let plan = Plan::build(&spec, &args.overrides);
    let exe = std::env::current_exe().context("locating the fwt-sim executable")?;
    if args.slurm {
        let (todo, skipped) = prepare(&dir, &plan, args.force)?;
        let opts = SlurmOptions {
            time: args.time.clone(),
            cpus_per_task: args.cpus_per_task,
            mem: args.mem.clone(),
            partition: args.partition.clone(),
            account: args.account.clone(),
            max_parallel: args.max_parallel,
            extra: args.sbatch_options.clone(),
            exe,
        };
        let invalid = plan.runs.iter().filter(|r| r.invalid.is_some()).count();
        let mut o = std::io::stdout().lock();
        let _ = writeln!(
            o,
            "{} runs: {} to do, {skipped} finished earlier, {invalid} invalid (recorded failed)",
            plan.runs.len(),
            todo.len()
        );
        if todo.is_empty() {
            let _ = writeln!(
                o,
                "nothing to submit; fwt-sim sweep --collect {}",
                dir.display()
            );
            return Ok(());
        }
        let script = write_script(&dir, &plan, &todo, &opts)?;
        let _ = writeln!(o, "wrote {}", script.display());
        if args.submit {
            let id = submit(&dir, &script)?;
            let _ = writeln!(
                o,
                "submitted job {id}; when it has finished: fwt-sim sweep --collect {}",
                dir.display()
            );
        }
        return Ok(());
    }
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let report = run_local(
        &dir,
        &plan,
        &LocalOptions {
            jobs,
            force: args.force,
            progress: !args.quiet,
            exe,
        },
    )?;
    if report.ran == 0 {
        let _ = writeln!(
            std::io::stdout(),
            "nothing to run: {} runs finished earlier with the same case hash (--force redoes them), {} invalid",
            report.skipped,
            plan.runs.iter().filter(|r| r.invalid.is_some()).count()
        );
    } else {
        let mut o = std::io::stdout().lock();
        let _ = writeln!(
            o,
            "ran {} runs on {} workers in {:.2} s wall (sum of run times {:.2} s{}); {} skipped as finished",
            report.ran,
            report.jobs.min(report.ran.max(1)),
            report.wall_time,
            report.run_time,
            report
                .utilisation()
                .map(|e| format!(", workers busy {:.0} % of the time", 100.0 * e))
                .unwrap_or_default(),
            report.skipped
        );
    }
    print_counts(&dir, &report.manifest);
    failures(&dir, &report.manifest)
}
