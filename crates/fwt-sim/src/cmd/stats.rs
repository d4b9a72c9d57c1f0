//! `fwt-sim stats RUN.out|RUN.outb... [--wohler CHANNEL=m]... --out DIR`: per-channel statistics and
//! damage-equivalent loads (`fwt_sim::output::stats`, `docs/sweeps.md`).

use std::io::Write;
use std::path::PathBuf;

use fwt_sim::output::read_openfast_output;
use fwt_sim::output::stats::{WohlerOverride, write_stats_file};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// OpenFAST outputs (`.out`, `.out.gz`, `.outb`), ours or OpenFAST's.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Wöhler exponent of a channel, `CHANNEL=m` (a trailing `*` matches a prefix; repeatable).
    /// Default: 10 for blade-root moments, 4 for tower moments, 3 otherwise.
    #[arg(long = "wohler", value_name = "CHANNEL=m")]
    pub wohler: Vec<String>,
    /// Output folder: `<DIR>/<stem>.stats.csv` per file.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let wohler: Vec<WohlerOverride> = args
        .wohler
        .iter()
        .map(|s| WohlerOverride::parse(s))
        .collect::<Result<_, _>>()?;
    for f in &args.files {
        let out = read_openfast_output(f)?;
        let path = write_stats_file(&out, &wohler, &args.out)?;
        let _ = writeln!(std::io::stdout(), "wrote {}", path.display());
    }
    Ok(())
}
