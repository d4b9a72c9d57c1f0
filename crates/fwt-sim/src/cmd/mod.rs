//! One module per `fwt-sim` subcommand.

use std::path::Path;

use anyhow::Context;

/// The text of a case file with `--set KEY=VALUE` overrides applied by the rule of `fwt-sim
/// run` ([`fwt_sim::case::apply_override`]); without overrides the file's own text, so that
/// parse errors keep its line numbers.
pub fn case_text(path: &Path, overrides: &[String]) -> anyhow::Result<String> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read case file {}", path.display()))?;
    if overrides.is_empty() {
        return Ok(text);
    }
    let mut table: toml::Table = text
        .parse()
        .with_context(|| format!("{}: not a TOML case file", path.display()))?;
    for o in overrides {
        fwt_sim::case::apply_override(&mut table, o)
            .map_err(|e| anyhow::anyhow!("--set {o}: {e}"))?;
    }
    Ok(toml::to_string(&table)?)
}
pub mod aero;
pub mod bvp2d;
pub mod campbell;
pub mod control_replay;
pub mod ident;
pub mod modes;
pub mod mooring;
pub mod plot;
pub mod recover_outb;
pub mod run;
pub mod stats;
pub mod sweep;
