//! Local execution of a sweep on N worker processes: each run is one child process
//! `fwt-sim sweep --task K --out DIR` (stdout and stderr into `runs/<id>/run.log`), so a run that
//! fails, panics or aborts is recorded and the others go on. Finished runs whose case hash is
//! unchanged are skipped, so a sweep interrupted with Ctrl-C resumes where it stopped.

use std::collections::VecDeque;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Instant;

use super::collect::{Manifest, RunState, write_manifest};
use super::plan::Plan;
use super::task::{new_status, read_status, write_status};
use super::{SweepError, io_err};

/// How to run a sweep locally.
#[derive(Clone, Debug)]
pub struct LocalOptions {
    /// Worker processes (>= 1).
    pub jobs: usize,
    /// Redo finished runs too.
    pub force: bool,
    /// Show a progress bar (on a terminal; otherwise one line per finished run on stderr).
    pub progress: bool,
    /// The `fwt-sim` executable the workers run.
    pub exe: PathBuf,
}

/// What a local sweep did.
#[derive(Clone, Debug)]
pub struct LocalReport {
    pub manifest: Manifest,
    /// Runs executed now.
    pub ran: usize,
    /// Runs skipped as finished with the same case hash.
    pub skipped: usize,
    /// Wall time of the execution (s).
    pub wall_time: f64,
    /// Sum of the wall times of the runs executed now (s).
    pub run_time: f64,
    pub jobs: usize,
}

impl LocalReport {
    /// `sum of run times / (workers x wall time)`, if anything ran: how busy the workers were.
    /// (The parallel efficiency proper compares the wall time with the sum of the run times of
    /// a one-worker sweep, since runs sharing cores each take longer; docs/sweeps.md.)
    pub fn utilisation(&self) -> Option<f64> {
        (self.ran > 0 && self.wall_time > 0.0)
            .then(|| self.run_time / (self.jobs.min(self.ran) as f64 * self.wall_time))
    }
}

/// Writes the plan, records the invalid runs as failed, recomputes the statistics of finished
/// runs whose Wöhler exponents changed, and returns the indices of the runs to execute and the
/// number skipped.
pub fn prepare(dir: &Path, plan: &Plan, force: bool) -> Result<(Vec<usize>, usize), SweepError> {
    plan.write(dir)?;
    let mut todo = Vec::new();
    let mut skipped = 0;
    for r in &plan.runs {
        let status = read_status(dir, r)?;
        if let Some(e) = &r.invalid {
            let s = new_status(r, "failed", Some(e.clone()));
            if status.as_ref().map(|x| (&x.status, &x.hash, &x.error))
                != Some((&s.status, &s.hash, &s.error))
            {
                write_status(dir, r, &s)?;
                let log = Plan::run_dir(dir, r).join("run.log");
                let text = format!("sweep run {}: invalid case, not run\nerror: {e}\n", r.id);
                std::fs::write(&log, text).map_err(io_err(&log))?;
            }
            continue;
        }
        if !force && RunState::of(r, status.as_ref()) == RunState::Ok {
            skipped += 1;
            // the simulation is unchanged, the statistics' Wöhler exponents may not be
            if let Some(mut s) = status.filter(|s| s.wohler != plan.wohler) {
                match super::task::write_run_stats(plan, &Plan::run_dir(dir, r)) {
                    Ok(()) => s.wohler = plan.wohler.clone(),
                    Err(e) => {
                        s.status = "failed".into();
                        s.error = Some(format!("statistics with the new Wöhler exponents: {e}"));
                    }
                }
                write_status(dir, r, &s)?;
            }
        } else {
            todo.push(r.index);
        }
    }
    Ok((todo, skipped))
}

/// Runs the sweep planned as `plan` in `dir` on `opts.jobs` worker processes.
pub fn run_local(dir: &Path, plan: &Plan, opts: &LocalOptions) -> Result<LocalReport, SweepError> {
    let (todo, skipped) = prepare(dir, plan, opts.force)?;
    let start = Instant::now();
    let jobs = opts.jobs.max(1);
    let total = todo.len();
    let queue = Arc::new(Mutex::new(todo.into_iter().collect::<VecDeque<usize>>()));
    let (tx, rx) = mpsc::channel::<(usize, Result<(), String>)>();
    let mut workers = Vec::new();
    for _ in 0..jobs.min(total) {
        let queue = Arc::clone(&queue);
        let tx = tx.clone();
        let dir = dir.to_path_buf();
        let plan = plan.clone();
        let exe = opts.exe.clone();
        workers.push(std::thread::spawn(move || {
            loop {
                let next = queue.lock().ok().and_then(|mut q| q.pop_front());
                let Some(index) = next else { break };
                let outcome = run_child(&exe, &dir, &plan, index);
                if tx.send((index, outcome)).is_err() {
                    break;
                }
            }
        }));
    }
    drop(tx);
    let bar = (opts.progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs ({msg}), {elapsed} elapsed, eta {eta}",
            )
            .expect("static template"),
        );
        b.set_message("0 failed");
        b
    });
    let mut done = 0;
    let mut failed = 0;
    let mut run_time = 0.0;
    for (index, outcome) in rx {
        done += 1;
        let run = &plan.runs[index];
        let status = read_status(dir, run).ok().flatten();
        let state = RunState::of(run, status.as_ref());
        if state != RunState::Ok {
            failed += 1;
        }
        let wall = status.as_ref().and_then(|s| s.wall_time_s).unwrap_or(0.0);
        run_time += wall;
        let what = match (&outcome, state) {
            (Err(e), _) => format!("failed: {e}"),
            (_, RunState::Ok) => format!("ok in {wall:.2} s"),
            _ => format!(
                "failed: {}",
                status
                    .and_then(|s| s.error)
                    .unwrap_or_default()
                    .lines()
                    .next()
                    .unwrap_or("")
            ),
        };
        match &bar {
            Some(b) => {
                if state != RunState::Ok {
                    b.println(format!("{} {what}", run.id));
                }
                b.set_message(format!("{failed} failed"));
                b.inc(1);
            }
            None if opts.progress => eprintln!("[{done:>4}/{total}] {} {what}", run.id),
            None => {}
        }
        // a manifest that cannot be written now is written at the end; the runs go on
        if let Err(e) = write_manifest(dir, plan) {
            eprintln!("warning: {e}");
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    for w in workers {
        let _ = w.join();
    }
    let manifest = write_manifest(dir, plan)?;
    Ok(LocalReport {
        manifest,
        ran: total,
        skipped,
        wall_time: start.elapsed().as_secs_f64(),
        run_time,
        jobs,
    })
}

/// Runs one task as a child process; records a crash (no final status) as a failure, except
/// an interruption by SIGINT/SIGTERM, which leaves the run `incomplete` for the next sweep.
fn run_child(exe: &Path, dir: &Path, plan: &Plan, index: usize) -> Result<(), String> {
    let run = &plan.runs[index];
    let run_dir = Plan::run_dir(dir, run);
    let log_path = run_dir.join("run.log");
    let log =
        std::fs::File::create(&log_path).map_err(|e| format!("{}: {e}", log_path.display()))?;
    let log2 = log
        .try_clone()
        .map_err(|e| format!("{}: {e}", log_path.display()))?;
    let status = Command::new(exe)
        .arg("sweep")
        .arg("--task")
        .arg(index.to_string())
        .arg("--out")
        .arg(dir)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log2)
        .status()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
    let recorded = read_status(dir, run).ok().flatten();
    let finished = recorded
        .as_ref()
        .is_some_and(|s| s.hash == run.hash && (s.status == "ok" || s.status == "failed"));
    if finished {
        return Ok(());
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if matches!(status.signal(), Some(2) | Some(15)) {
            return Err("interrupted".into());
        }
    }
    let mut s = new_status(
        run,
        "failed",
        Some(format!(
            "the task process ended without a result ({status}); see run.log"
        )),
    );
    s.wall_time_s = recorded.and_then(|r| r.wall_time_s);
    write_status(dir, run, &s).map_err(|e| e.to_string())?;
    Err(format!("task process ended with {status}"))
}
