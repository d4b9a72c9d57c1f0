//! `fwt-sim run CASE.toml` and `fwt-sim check CASE.toml`.

use std::io::Write;
use std::path::PathBuf;

use fwt_sim::case::Case;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML), or an OpenFAST deck (`.fst`, docs/decks.md).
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
    /// Write the complete state every T simulated seconds (a multiple of the step) to
    /// `OUT/checkpoints/<stem>_<t>.chk` (docs/checkpoints.md).
    #[arg(long, value_name = "T")]
    pub checkpoint_every: Option<f64>,
    /// Continue from a checkpoint of the same case: the output holds the rows after its time,
    /// equal bit for bit to the uninterrupted run's.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Energy audit (docs/turbine.md): the structure's stored energy against the integral of
    /// the power at its ports, every step; writes `OUT/<stem>_energy.csv` at the output rate and
    /// prints the closure.
    #[arg(long)]
    pub energy: bool,
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Case file (TOML), or an OpenFAST deck (`.fst`).
    pub case: PathBuf,
    /// Override a case value, e.g. `--set initial.pitch=8.59` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// Prints what loading a case reported (a deck's approximated and ignored options) on stderr.
pub fn print_notes(case: &Case) {
    let mut err = std::io::stderr().lock();
    for n in &case.notes {
        let _ = writeln!(err, "{n}");
    }
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let case = Case::load(&args.case, &args.overrides)?;
    print_notes(&case);
    let restart = fwt_sim::runner::Restart {
        checkpoint_every: args
            .checkpoint_every
            .map(|t| (t, args.out.join("checkpoints"))),
        resume: args.resume.clone(),
    };
    let mut audit = args.energy.then(fwt_sim::energy::EnergyAudit::new);
    let summary = match audit.as_mut() {
        Some(a) => {
            fwt_sim::runner::run_with_energy_audit(&case, &args.out, !args.quiet, &restart, a)?
        }
        None => fwt_sim::runner::run_with_restart(&case, &args.out, !args.quiet, &restart)?,
    };
    // A closed stdout (e.g. piped into `head`) must not turn a finished run into a panic.
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", summary.line());
    if let Some(a) = &audit {
        let path = args.out.join(format!("{}_energy.csv", case.stem));
        a.write_csv(&path)?;
        let _ = writeln!(out, "{}", a.summary());
        let _ = writeln!(out, "wrote {}", path.display());
    }
    if let Some(file) = &args.resume {
        // The checkpoint carries the solver counters and the time: say which part this run did.
        let _ = writeln!(
            out,
            "resumed from {}: the steps and counters above include the run up to the checkpoint; the wall time is this run's",
            file.display()
        );
    }
    for f in &summary.files {
        let _ = writeln!(out, "wrote {}", f.display());
    }
    Ok(())
}

pub fn check(args: &CheckArgs) -> anyhow::Result<()> {
    let case = Case::load(&args.case, &args.overrides)?;
    print_notes(&case);
    let summary = fwt_sim::runner::check(&case)?;
    let _ = writeln!(std::io::stdout(), "{}", summary.line());
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    /// OpenFAST glue-code file (`.fst`) whose deck is imported.
    pub deck: PathBuf,
    /// The case file to write (TOML); its paths are made relative to its folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// `fwt-sim import X.fst --out case.toml`: the deck's equivalent case, for editing.
pub fn import(args: &ImportArgs) -> anyhow::Result<()> {
    use anyhow::Context;
    let out_dir = match args.out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // The folder first: the check below resolves `out_dir/../...` paths through it.
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let deck = fwt_sim::deck::import(&args.deck, Some(&out_dir))?;
    // The written case must be one `run` accepts: check it as if read from its final place.
    let case = Case::from_table(&args.out, deck.table.clone())
        .context("the imported case does not pass the case checks")?;
    fwt_sim::runner::check(&case)?;
    let mut text = format!(
        "# Imported by `fwt-sim import` from the OpenFAST deck {}.\n# Files read: {}.\n",
        args.deck.display(),
        deck.files.len()
    );
    for line in deck.summary().lines() {
        text.push_str("# ");
        text.push_str(line);
        text.push('\n');
    }
    text.push('\n');
    text.push_str(&toml::to_string(&deck.table).context("writing the case")?);
    std::fs::write(&args.out, text).with_context(|| format!("writing {}", args.out.display()))?;
    print!("{}", deck.summary());
    println!("wrote {}", args.out.display());
    Ok(())
}
