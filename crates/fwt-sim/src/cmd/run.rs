//! `fwt-sim run CASE.toml` and `fwt-sim check CASE.toml`.

use std::io::Write;
use std::path::PathBuf;

use fwt_sim::case::Case;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder; files are named after the case file's stem.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override a case value, e.g. `--set initial.pitch=8.59` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// No progress bar even on a terminal.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Override a case value, e.g. `--set initial.pitch=8.59` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let case = Case::load(&args.case, &args.overrides)?;
    let summary = fwt_sim::runner::run(&case, &args.out, !args.quiet)?;
    // A closed stdout (e.g. piped into `head`) must not turn a finished run into a panic.
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", summary.line());
    for f in &summary.files {
        let _ = writeln!(out, "wrote {}", f.display());
    }
    Ok(())
}

pub fn check(args: &CheckArgs) -> anyhow::Result<()> {
    let case = Case::load(&args.case, &args.overrides)?;
    let summary = fwt_sim::runner::check(&case)?;
    let _ = writeln!(std::io::stdout(), "{}", summary.line());
    Ok(())
}
