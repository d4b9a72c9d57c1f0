//! Project tasks: `cargo xtask validate` (compare `fwt-sim run` outputs with the OpenFAST
//! references, with tolerances, tables and overlay plots) and `cargo xtask bench` (wall time of
//! `fwt-sim run` against OpenFAST's CPU time). See `docs/validation.md`. `cargo xtask
//! slurm-test`: a sweep on a real single-node Slurm cluster against the local sweep, bit for
//! bit (docs/sweeps.md).

mod cases;
mod plot;
mod slurm_test;
mod validate;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use cases::{CASES, ValidationCase};

#[derive(Parser)]
#[command(
    name = "xtask",
    about = "Validation and benchmark tasks of the fwt workspace"
)]
struct Cli {
    #[command(subcommand)]
    command: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Run every validation case and compare it with its OpenFAST reference.
    Validate(ValidateArgs),
    /// Time `fwt-sim run` on a validation case and compare with OpenFAST's CPU time.
    Bench(BenchArgs),
    /// List the validation cases and their checks.
    List,
    /// Run a sweep locally and as a job array on a single-node Slurm cluster started here
    /// (needs root), and compare the results bit for bit.
    SlurmTest(slurm_test::SlurmTestArgs),
}

#[derive(Args)]
struct CommonArgs {
    /// Only these cases (by name; default: all).
    #[arg(long = "case")]
    cases: Vec<String>,
    /// Reference folder (default: $FWT_REFERENCE_DIR, else <workspace>/../shared/reference).
    #[arg(long)]
    reference_dir: Option<PathBuf>,
    /// Do not run `cargo build --release -p fwt-sim` first.
    #[arg(long)]
    no_build: bool,
}

#[derive(Args)]
struct ValidateArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Compare this existing output file instead of running fwt-sim (needs exactly one case).
    #[arg(long)]
    sim_output: Option<PathBuf>,
}

#[derive(Args)]
struct BenchArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Timed runs after the warm-up run.
    #[arg(long, default_value_t = 5)]
    runs: usize,
}

pub(crate) fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(Path::to_owned).unwrap_or(manifest)
}

pub(crate) fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

fn reference_dir(explicit: Option<&Path>) -> PathBuf {
    if let Some(dir) = explicit {
        return dir.to_owned();
    }
    match std::env::var_os("FWT_REFERENCE_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => workspace_root().join("../shared/reference"),
    }
}

/// The case's reference file, or `None` if it is not there.
pub(crate) fn reference_path(
    explicit_dir: Option<&Path>,
    case: &ValidationCase,
) -> Option<PathBuf> {
    let path = reference_dir(explicit_dir).join(case.reference);
    path.is_file().then_some(path)
}

fn selected_cases(names: &[String]) -> Result<Vec<&'static ValidationCase>> {
    if names.is_empty() {
        return Ok(CASES.iter().collect());
    }
    names
        .iter()
        .map(|n| {
            cases::find(n).with_context(|| {
                let known: Vec<_> = CASES.iter().map(|c| c.name).collect();
                format!("unknown case {n:?} (known: {})", known.join(", "))
            })
        })
        .collect()
}

fn build_fwt_sim() -> Result<PathBuf> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("building: cargo build --release -p fwt-sim");
    let status = Command::new(cargo)
        .args(["build", "--release", "-p", "fwt-sim"])
        .current_dir(workspace_root())
        .status()
        .context("could not start cargo")?;
    if !status.success() {
        bail!("`cargo build --release -p fwt-sim` failed ({status})");
    }
    fwt_sim_binary()
}

fn fwt_sim_binary() -> Result<PathBuf> {
    let binary = target_dir()
        .join("release")
        .join(format!("fwt-sim{}", std::env::consts::EXE_SUFFIX));
    if !binary.is_file() {
        bail!(
            "{} does not exist; build it with `cargo build --release -p fwt-sim`",
            binary.display()
        );
    }
    Ok(binary)
}

fn case_output_dir(case: &ValidationCase) -> PathBuf {
    target_dir().join("validation").join(case.name)
}

fn case_stem(case: &ValidationCase) -> String {
    Path::new(case.case_file).file_stem().map_or_else(
        || case.name.to_owned(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// Case files written `deck:<dir>/<file>.fst` are OpenFAST decks in the reference folder whose
/// primary file in `<dir>` names the module files of `openfast/deck/` by name (as the reference
/// runs' `inputs/` folders do): both are linked into `target/validation/<name>/deck/`, and
/// `fwt-sim run` reads the deck from there (docs/decks.md).
const DECK_PREFIX: &str = "deck:";

fn case_path(case: &ValidationCase) -> Result<PathBuf> {
    let Some(relative) = case.case_file.strip_prefix(DECK_PREFIX) else {
        return Ok(workspace_root().join(case.case_file));
    };
    let reference = reference_dir(None);
    let primary = reference.join(relative);
    let folder = case_output_dir(case).join("deck");
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).with_context(|| format!("creating {}", folder.display()))?;
    for dir in [
        reference.join("openfast/deck"),
        primary.parent().unwrap_or(Path::new(".")).to_path_buf(),
    ] {
        let entries =
            std::fs::read_dir(&dir).with_context(|| format!("reading {}", dir.display()))?;
        for e in entries {
            let source = e?.path();
            let link = folder.join(source.file_name().unwrap_or_default());
            let _ = std::fs::remove_file(&link);
            let source = source.canonicalize().unwrap_or(source);
            std::os::unix::fs::symlink(&source, &link)
                .with_context(|| format!("linking {}", link.display()))?;
        }
    }
    Ok(folder.join(primary.file_name().unwrap_or_default()))
}

/// The `fwt-sim` command line of a case.
fn run_command(binary: &Path, case: &ValidationCase) -> Result<Command> {
    let case_file = case_path(case)?;
    if !case_file.is_file() {
        bail!(
            "case file {} does not exist (is the case written yet?)",
            case_file.display()
        );
    }
    let out_dir = case_output_dir(case);
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    // A stale output of an earlier run must not pass for the result of this one.
    for extension in fwt_sim::output::KNOWN_FORMATS {
        let stale = out_dir.join(format!("{}.{extension}", case_stem(case)));
        if stale.exists() {
            std::fs::remove_file(&stale)
                .with_context(|| format!("removing {}", stale.display()))?;
        }
    }
    let mut command = Command::new(binary);
    command
        .arg(case.runner.subcommand())
        .arg(&case_file)
        .arg("--out")
        .arg(format!("{}/", out_dir.display()));
    let reference = reference_dir(None);
    for set in case.overrides {
        command
            .arg("--set")
            .arg(set.replace("{reference}", &reference.display().to_string()));
    }
    command.current_dir(workspace_root());
    Ok(command)
}

fn describe(command: &Command) -> String {
    let mut s = command.get_program().to_string_lossy().into_owned();
    for a in command.get_args() {
        s.push(' ');
        s.push_str(&a.to_string_lossy());
    }
    s
}

/// Runs the case and returns the path of its `<stem>.out`.
fn run_case(binary: &Path, case: &ValidationCase) -> Result<PathBuf> {
    let mut command = run_command(binary, case)?;
    let line = describe(&command);
    eprintln!("running: {line}");
    let status = command
        .status()
        .with_context(|| format!("could not start {line}"))?;
    if !status.success() {
        bail!("`{line}` failed ({status}); see its messages above");
    }
    let expected = case_output_dir(case).join(format!("{}.out", case_stem(case)));
    if !expected.is_file() {
        let found: Vec<String> = std::fs::read_dir(case_output_dir(case))
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        bail!(
            "`{line}` succeeded but wrote no {} (folder holds: {})",
            expected.display(),
            found.join(", ")
        );
    }
    Ok(expected)
}

enum CaseResult {
    Passed,
    Failed,
    Skipped,
}

fn validate_one(
    case: &ValidationCase,
    args: &ValidateArgs,
    binary: Option<&Path>,
) -> Result<CaseResult> {
    let Some(reference_file) = reference_path(args.common.reference_dir.as_deref(), case) else {
        println!(
            "SKIPPED {}: reference {} not found (set FWT_REFERENCE_DIR or --reference-dir)",
            case.name,
            reference_dir(args.common.reference_dir.as_deref())
                .join(case.reference)
                .display()
        );
        return Ok(CaseResult::Skipped);
    };
    let sim_file = match (&args.sim_output, binary) {
        (Some(path), _) => path.clone(),
        (None, Some(binary)) => run_case(binary, case)?,
        (None, None) => unreachable!("a binary is resolved whenever no --sim-output is given"),
    };
    let reference = fwt_sim::output::read_openfast_out(&reference_file)?;
    let sim = fwt_sim::output::read_openfast_out(&sim_file)?;
    let outcomes = validate::evaluate_case(case, &sim, &reference);
    let table = validate::format_table(case, &outcomes);
    print!("{table}");

    let plot_dir = case_output_dir(case);
    std::fs::create_dir_all(&plot_dir)?;
    let report = plot_dir.join("report.txt");
    let header = format!(
        "simulation: {}\nreference: {}\n",
        sim_file.display(),
        reference_file.display()
    );
    std::fs::write(&report, header + &table)
        .with_context(|| format!("writing {}", report.display()))?;
    let mut plotted: Vec<&str> = Vec::new();
    for check in case.checks {
        if plotted.contains(&check.channel) {
            continue;
        }
        plotted.push(check.channel);
        let (Some(sim_values), Some(ref_values)) =
            (sim.channel(check.channel), reference.channel(check.channel))
        else {
            continue;
        };
        let unit = reference.unit(check.channel).unwrap_or("-");
        let path = plot_dir.join(format!("{}_{}.png", case.name, check.channel));
        let result = plot::overlay(
            &path,
            &format!("{}: {}", case.name, check.channel),
            &format!("{} ({unit})", check.channel),
            &plot::Series {
                label: "fwt-sim",
                time: sim.time(),
                values: sim_values,
            },
            &plot::Series {
                label: "OpenFAST",
                time: reference.time(),
                values: ref_values,
            },
            case.window,
        );
        match result {
            Ok(()) => println!("  plot: {}", path.display()),
            Err(e) => println!("  plot of {} not written: {e:#}", check.channel),
        }
    }
    Ok(if outcomes.iter().any(validate::CheckOutcome::failed) {
        CaseResult::Failed
    } else {
        CaseResult::Passed
    })
}

fn validate(args: &ValidateArgs) -> Result<bool> {
    let cases = selected_cases(&args.common.cases)?;
    if args.sim_output.is_some() && cases.len() != 1 {
        bail!(
            "--sim-output compares one file, so give exactly one --case (there are {} selected)",
            cases.len()
        );
    }
    let binary = match (&args.sim_output, args.common.no_build) {
        (Some(_), _) => None,
        (None, false) => Some(build_fwt_sim()?),
        (None, true) => Some(fwt_sim_binary()?),
    };
    let (mut passed, mut failed, mut skipped) = (0, 0, 0);
    for case in cases {
        match validate_one(case, args, binary.as_deref()) {
            Ok(CaseResult::Passed) => passed += 1,
            Ok(CaseResult::Skipped) => skipped += 1,
            Ok(CaseResult::Failed) => failed += 1,
            Err(e) => {
                println!("ERROR {}: {e:#}", case.name);
                failed += 1;
            }
        }
    }
    println!("validation: {passed} passed, {failed} failed, {skipped} skipped");
    Ok(failed == 0)
}

fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// The one-line summary of `fwt-sim run` ("simulated 200.00 s in ..."), on either stream; the
/// last line of standard output if there is no such line.
fn run_summary(stdout: &[u8], stderr: &[u8]) -> String {
    let (out, err) = (
        String::from_utf8_lossy(stdout),
        String::from_utf8_lossy(stderr),
    );
    let summary = out
        .lines()
        .chain(err.lines())
        .rfind(|l| l.starts_with("simulated "));
    summary
        .or_else(|| out.lines().last())
        .unwrap_or("")
        .to_owned()
}

fn bench(args: &BenchArgs) -> Result<bool> {
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let cases = selected_cases(&args.common.cases)?;
    let binary = if args.common.no_build {
        fwt_sim_binary()?
    } else {
        build_fwt_sim()?
    };
    for case in cases {
        let mut command = run_command(&binary, case)?;
        command.stdout(Stdio::piped()).stderr(Stdio::piped());
        let line = describe(&command);
        let mut wall = Vec::with_capacity(args.runs);
        let mut summary = String::new();
        for run in 0..=args.runs {
            let start = Instant::now();
            let output = command
                .output()
                .with_context(|| format!("could not start {line}"))?;
            let elapsed = start.elapsed().as_secs_f64();
            if !output.status.success() {
                bail!(
                    "`{line}` failed ({}):\n{}",
                    output.status,
                    String::from_utf8_lossy(&output.stderr)
                );
            }
            summary = run_summary(&output.stdout, &output.stderr);
            // Run 0 warms the page cache and the CPU frequency; it is not counted.
            if run > 0 {
                wall.push(elapsed);
            }
        }
        wall.sort_by(f64::total_cmp);
        let (min, med) = (wall[0], median(&wall));
        println!(
            "bench {}: {} runs after a warm-up, wall time min {min:.3} s, median {med:.3} s",
            case.name, args.runs
        );
        if !summary.is_empty() {
            println!("  fwt-sim summary of the last run: {summary}");
        }
        if let Some(openfast) = case.openfast_cpu_seconds {
            println!(
                "  OpenFAST user CPU time {openfast:.1} s: fwt-sim median is {:.3}x of it ({:.1}x faster)",
                med / openfast,
                openfast / med
            );
        }
    }
    Ok(true)
}

fn list() {
    for case in CASES {
        println!(
            "{}: {} vs {} over {}-{} s",
            case.name, case.case_file, case.reference, case.window.0, case.window.1
        );
        for c in case.checks {
            let tolerance = c.tolerance.map_or("report only".to_owned(), |t| {
                format!("<= {:.3}%", 100.0 * t)
            });
            println!("  {:<10} {:<26} {tolerance}", c.channel, c.metric.label());
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Task::Validate(args) => validate(args),
        Task::Bench(args) => bench(args),
        Task::List => {
            list();
            Ok(true)
        }
        Task::SlurmTest(args) => slurm_test::slurm_test(args),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
