//! `cargo xtask slurm-test`: a real single-node Slurm cluster (`scripts/slurm-single-node.sh`:
//! Debian's slurm-wlm and munge, started on this machine) runs a sweep as a job array, and its
//! collected results must equal the local sweep's bit for bit: every run's `.out` and
//! `.stats.csv`, and the sweep's `stats.csv`. Needs root (apt-get, the daemons) and, for the
//! default sweep `cases/sweeps/dlc_demo.toml`, `../shared`. See docs/sweeps.md.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::{target_dir, workspace_root};

#[derive(clap::Args)]
pub struct SlurmTestArgs {
    /// The sweep to run (default: cases/sweeps/dlc_demo.toml).
    #[arg(long)]
    sweep: Option<PathBuf>,
    /// Local worker processes (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Leave the cluster running afterwards.
    #[arg(long)]
    keep_cluster: bool,
    /// Do not run `cargo build --release -p fwt-sim` first.
    #[arg(long)]
    no_build: bool,
    /// Give up waiting for the Slurm job after this many seconds.
    #[arg(long, default_value_t = 1800)]
    timeout: u64,
}

fn run(cmd: &mut Command) -> Result<String> {
    let out = cmd.output().with_context(|| format!("starting {cmd:?}"))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        bail!(
            "{cmd:?} failed ({}):\n{text}{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(text)
}

/// Relative paths of the files to compare, and the bytes of each, of a sweep folder.
fn results(dir: &Path) -> Result<Vec<(String, Vec<u8>)>> {
    let mut files = Vec::new();
    let mut runs: Vec<PathBuf> = std::fs::read_dir(dir.join("runs"))
        .with_context(|| format!("{}/runs", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    runs.sort();
    for r in runs {
        let mut names: Vec<PathBuf> = std::fs::read_dir(&r)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                let n = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                n.ends_with(".out") || n.ends_with(".stats.csv") || n.ends_with(".csv")
            })
            .collect();
        names.sort();
        for p in names {
            let rel = p.strip_prefix(dir)?.display().to_string();
            files.push((rel, std::fs::read(&p)?));
        }
    }
    files.push(("stats.csv".into(), std::fs::read(dir.join("stats.csv"))?));
    Ok(files)
}

pub fn slurm_test(args: &SlurmTestArgs) -> Result<bool> {
    let start = Instant::now();
    let root = workspace_root();
    let sweep = args
        .sweep
        .clone()
        .unwrap_or_else(|| root.join("cases/sweeps/dlc_demo.toml"));
    if !args.no_build {
        let status = Command::new("cargo")
            .args(["build", "--release", "-p", "fwt-sim"])
            .current_dir(&root)
            .status()?;
        if !status.success() {
            bail!("cargo build --release -p fwt-sim failed");
        }
    }
    let fwt = target_dir().join("release/fwt-sim");
    let work = target_dir().join("slurm-test");
    let local = work.join("local");
    let slurm = work.join("slurm");
    for d in [&local, &slurm] {
        if d.exists() {
            std::fs::remove_dir_all(d).with_context(|| format!("removing {}", d.display()))?;
        }
    }
    let cluster_dir = std::env::var_os("FWT_SLURM_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp/fwt-slurm"));
    let conf = cluster_dir.join("slurm.conf");
    let script = root.join("scripts/slurm-single-node.sh");
    let already_up = cluster_dir.join("slurmctld.pid").is_file()
        && Command::new("sinfo")
            .env("SLURM_CONF", &conf)
            .output()
            .is_ok_and(|o| o.status.success());

    // 1. the cluster
    let t = Instant::now();
    run(Command::new("bash")
        .arg(&script)
        .arg("start")
        .env("FWT_SLURM_DIR", &cluster_dir))?;
    let t_cluster = t.elapsed().as_secs_f64();
    println!(
        "cluster up in {t_cluster:.1} s (SLURM_CONF={})",
        conf.display()
    );

    let outcome = (|| -> Result<bool> {
        // 2. the local sweep
        let t = Instant::now();
        let mut cmd = Command::new(&fwt);
        cmd.arg("sweep")
            .arg(&sweep)
            .arg("--out")
            .arg(&local)
            .arg("--quiet");
        if let Some(j) = args.jobs {
            cmd.arg("-j").arg(j.to_string());
        }
        print!("{}", run(&mut cmd)?);
        let t_local = t.elapsed().as_secs_f64();
        println!("local sweep: {t_local:.1} s");

        // 3. the same sweep as a Slurm job array
        let t = Instant::now();
        let text = run(Command::new(&fwt)
            .arg("sweep")
            .arg(&sweep)
            .arg("--out")
            .arg(&slurm)
            .args(["--slurm", "--submit", "--time", "00:30:00", "--mem", "2G"])
            .env("SLURM_CONF", &conf))?;
        print!("{text}");
        let job = std::fs::read_to_string(slurm.join("slurm/job_id"))?
            .trim()
            .to_string();
        loop {
            let q = run(Command::new("squeue")
                .args(["-h", "-j", &job, "-o", "%i %T"])
                .env("SLURM_CONF", &conf))
            .unwrap_or_default();
            if q.trim().is_empty() {
                break;
            }
            if t.elapsed() > Duration::from_secs(args.timeout) {
                bail!(
                    "job {job} still queued or running after {} s:\n{q}",
                    args.timeout
                );
            }
            std::thread::sleep(Duration::from_millis(500));
        }
        let t_slurm = t.elapsed().as_secs_f64();
        print!(
            "{}",
            run(Command::new(&fwt).arg("sweep").arg("--collect").arg(&slurm))?
        );
        println!("Slurm job {job}: submitted, ran and finished in {t_slurm:.1} s");

        // 4. bit for bit
        let a = results(&local)?;
        let b = results(&slurm)?;
        let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        if names(&a) != names(&b) {
            println!("FAIL: the local and the Slurm sweep wrote different files");
            return Ok(false);
        }
        let differing: Vec<&String> = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.1 != y.1)
            .map(|(x, _)| &x.0)
            .collect();
        if !differing.is_empty() {
            println!(
                "FAIL: {} files differ, e.g. {}",
                differing.len(),
                differing[0]
            );
            return Ok(false);
        }
        let bytes: usize = a.iter().map(|(_, v)| v.len()).sum();
        println!(
            "PASS: {} files ({:.1} MB) of the Slurm sweep equal the local sweep's bit for bit",
            a.len(),
            bytes as f64 / 1e6
        );
        Ok(true)
    })();

    if !(already_up || args.keep_cluster) {
        run(Command::new("bash")
            .arg(&script)
            .arg("stop")
            .env("FWT_SLURM_DIR", &cluster_dir))?;
    }
    println!("slurm-test took {:.1} s", start.elapsed().as_secs_f64());
    outcome
}
