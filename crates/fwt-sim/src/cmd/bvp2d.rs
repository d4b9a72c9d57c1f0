//! `fwt-sim bvp2d`: not implemented yet (being built in its own issue).

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: std::path::PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: std::path::PathBuf,
}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`fwt-sim bvp2d` is not implemented yet")
}
