//! The `fwt-sim` command-line tool.
// NaN-aware checks such as `!(x > 0.0)` are intended, as in the library.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
mod cmd;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "fwt-sim",
    version,
    about = "Coupled aero-hydro-servo-elastic simulation of floating wind turbines"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Runs a coupled simulation case and writes OpenFAST-style results.
    Run(cmd::run::Args),
    /// Validates a case file (and builds its model) without running it.
    Check(cmd::run::CheckArgs),
    /// Writes the case file equivalent to an OpenFAST deck (`.fst`), for editing.
    Import(cmd::run::ImportArgs),
    /// 2D linear wave-body coefficients over poses and frequencies (analytical and BEM).
    Bvp2d(cmd::bvp2d::Args),
    /// Frequency-domain subspace identification of radiation/excitation state-space models.
    Ident(cmd::ident::Args),
    /// Stand-alone aerodynamics driver with prescribed rotor speed, pitch and base motion: its own
    /// RK4, kept as the independent oracle of the coupled runs (`run` integrates the same cases,
    /// e.g. cases/nrel5mw/pitching_platform_run.toml, in the coordinator).
    Aero(cmd::aero::Args),
    /// Replays a recorded measurement sequence through a controller.
    ControlReplay(cmd::control_replay::Args),
    /// Replays the platform motion of an OpenFAST output through a MAP++ catenary mooring.
    Mooring(cmd::mooring::Args),
    /// Linearises a case (at t = 0 or --time T) and writes its modes (CSV) and mode shapes (PNG).
    Modes(cmd::modes::Args),
    /// Campbell diagram: modes in multi-blade coordinates over steady wind speeds (CSV, PNG).
    Campbell(cmd::campbell::Args),
    /// Runs a design-load-case sweep locally on all cores or as a Slurm job array (docs/sweeps.md).
    Sweep(cmd::sweep::Args),
    /// Per-channel statistics and damage-equivalent loads of result files (`<stem>.stats.csv`).
    Stats(cmd::stats::Args),
    /// PNG time series and power spectral densities of channels, optionally over a reference.
    Plot(cmd::plot::Args),
    /// Builds the `.outb` of a killed run from its `<stem>.outb.part` row file.
    RecoverOutb(cmd::recover_outb::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(a) => cmd::run::run(a),
        Command::Check(a) => cmd::run::check(a),
        Command::Import(a) => cmd::run::import(a),
        Command::Bvp2d(a) => cmd::bvp2d::run(a),
        Command::Ident(a) => cmd::ident::run(a),
        Command::Aero(a) => cmd::aero::run(a),
        Command::ControlReplay(a) => cmd::control_replay::run(a),
        Command::Mooring(a) => cmd::mooring::run(a),
        Command::Modes(a) => cmd::modes::run(a),
        Command::Campbell(a) => cmd::campbell::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Stats(a) => cmd::stats::run(a),
        Command::Plot(a) => cmd::plot::run(a),
        Command::RecoverOutb(a) => cmd::recover_outb::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
