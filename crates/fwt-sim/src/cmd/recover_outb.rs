//! `fwt-sim recover-outb RUN.outb.part...`: builds the `.outb` of a killed run from the row file
//! its writer left (`fwt_sim::output::recover_outb`, docs/output-formats.md).

use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Row files `<stem>.outb.part`; each becomes `<stem>.outb` and is removed.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    for part in &args.parts {
        let (outb, rows) = fwt_sim::output::recover_outb(part)?;
        let _ = writeln!(std::io::stdout(), "wrote {} ({rows} rows)", outb.display());
    }
    Ok(())
}
