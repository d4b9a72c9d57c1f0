//! `fwt-sim aero CASE.toml --out DIR`: stand-alone rotor aerodynamics with prescribed rotor
//! speed, pitch and base motion (the equivalent of AeroDyn's driver). Writes `DIR/<stem>.out`
//! in OpenFAST text format. The case format is documented in `fwt_aero::case` and
//! `cases/nrel5mw/aero_pitching_platform.toml`.
//!
//! It integrates with `fwt_aero::driver`'s own RK4, not the coordinator: that integrator is kept
//! on purpose as the independent oracle of the coupled runs (the top-level test
//! `pitching_platform_through_the_coordinator_matches_aerodyn` checks the coordinator's
//! `fwt-sim run cases/nrel5mw/pitching_platform_run.toml` against it). Results in docs/ come from
//! the coordinator.

use anyhow::Context;
use fwt_sim::output::{ChannelInfo, OpenFastOutWriter, OutHeader, OutputSink};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: std::path::PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: std::path::PathBuf,
    /// Override a case value, e.g. `--set wind.speed=8` (repeatable; as for `fwt-sim run`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let text = super::case_text(&args.case, &args.overrides)?;
    let mut case = fwt_aero::case::load_str(&args.case, &text)
        .with_context(|| format!("loading case {}", args.case.display()))?;
    let series = fwt_aero::driver::run(&mut case.subsystem, &case.driver)
        .map_err(|e| anyhow::anyhow!("aero driver failed: {e}"))?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let stem = args
        .case
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "aero".into());
    let path = args.out.join(format!("{stem}.out"));
    let mut writer = OpenFastOutWriter::create(&path, OutHeader::new(case.description.clone()))?
        .with_flush_interval(1000);
    let channels: Vec<ChannelInfo> = series.names[1..]
        .iter()
        .zip(&series.units[1..])
        .map(|(n, u)| ChannelInfo::new(n, u, "aero"))
        .collect();
    writer.begin(&channels)?;
    for row in &series.rows {
        writer.row(row[0], &row[1..])?;
    }
    writer.finish()?;
    let torque = series.column("RtAeroMxh").unwrap_or_default();
    let mean = torque.iter().sum::<f64>() / torque.len().max(1) as f64;
    println!(
        "wrote {} ({} rows, {} channels); mean RtAeroMxh {:.4e} N-m",
        path.display(),
        series.rows.len(),
        channels.len(),
        mean
    );
    Ok(())
}
