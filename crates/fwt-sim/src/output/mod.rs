//! Result files (OpenFAST `.out` and `.outb`, CSV, MCAP), the readers of OpenFAST outputs, and
//! the metrics used to compare a simulation with a reference.
//!
//! A simulation reports its outputs through an [`OutputSink`]: [`OutputSink::begin`] once with
//! the list of channels ([`ChannelInfo`]: OpenFAST name, OpenFAST unit, subsystem group),
//! [`OutputSink::row`] once per output time with the values in that order (without `Time`,
//! which every writer puts first), and [`OutputSink::finish`] at the end.
//!
//! | writer | file | crash-safe | notes |
//! |---|---|---|---|
//! | [`OpenFastOutWriter`] | `<stem>.out` | yes, flushed per row | OpenFAST text layout, `ES15.7E2` numbers |
//! | [`OpenFastOutbWriter`] | `<stem>.outb` | yes: rows flushed per row to `<stem>.outb.part`, the `.outb` built in `finish()` (also of a failed run) or by [`recover_outb`] after a kill | OpenFAST binary, FileFmtID 4 (16-bit packed, as OpenFAST v5 writes it) by default |
//! | [`CsvWriter`] | `<stem>.csv` | yes, flushed per row | header `Time [s],PtfmPitch [deg],...`, full precision |
//! | [`McapWriter`] | `<stem>.mcap` | **no**: valid only after `finish()` | one JSON channel per group, for Foxglove |
//!
//! A run that fails at time `t` therefore keeps every row before `t` in the `.out`, `.outb` and
//! `.csv` files; a killed run keeps them in the `.out`, `.csv` and `.outb.part` files; the MCAP
//! file of such a run has no summary and footer and most readers refuse it.
//! [`MultiSink`] fans rows out to several writers and [`open_sinks`] builds one from format
//! names (`"out"`, `"outb"`, `"csv"`, `"mcap"`). File layouts are described in
//! `docs/output-formats.md`.
//!
//! [`read_openfast_out`] reads OpenFAST text outputs (plain or `.gz`) and
//! [`read_openfast_outb`] binary ones (FileFmtID 1-4) into the same [`OutFile`]
//! ([`read_openfast_output`] picks one by the file name), and
//! [`metrics`] holds linear resampling, the normalised RMS error
//! `NRMSE = RMS(sim - ref) / (max(ref) - min(ref))`, peak detection, damped periods and the
//! logarithmic decrement `δ = ln(h_k / h_{k+1})` with damping ratio `ζ = δ / sqrt(4π² + δ²)`;
//! [`rainflow`] counts cycles (ASTM E1049) for damage-equivalent loads, [`stats`] makes the
//! per-channel table of `fwt-sim stats` and [`spectrum`] the Welch PSD of `fwt-sim plot`.
//!
//! Values are written as given: the caller converts from SI/radians to the OpenFAST unit it
//! declares in [`ChannelInfo::unit`] (e.g. `PtfmPitch` in `deg`).
//!
//! ## Example
//! ```
//! use fwt_sim::output::{open_sinks, read_openfast_out, ChannelInfo, OutHeader, OutputSink};
//! let dir = std::env::temp_dir().join(format!("fwt-output-doc-{}", std::process::id()));
//! let channels = [ChannelInfo::new("PtfmPitch", "deg", "platform")];
//! let mut sink = open_sinks(&dir, "decay", &["out", "csv"], &OutHeader::new("doc example"))?;
//! sink.begin(&channels)?;
//! for k in 0..5 {
//!     let t = 0.05 * k as f64;
//!     sink.row(t, &[4.0 * (0.55 * t).cos()])?;
//! }
//! sink.finish()?;
//! let out = read_openfast_out(dir.join("decay.out"))?;
//! assert_eq!(out.channel("PtfmPitch").unwrap()[0], 4.0);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), fwt_sim::output::OutputError>(())
//! ```

mod csv_writer;
mod error;
mod mcap_writer;
pub mod metrics;
mod multi;
mod openfast_out;
mod outb;
pub mod rainflow;
mod reader;
pub mod spectrum;
pub mod stats;
mod text_file;

pub use csv_writer::CsvWriter;
pub(crate) use csv_writer::push_csv_field as csv_writer_field;
pub use error::OutputError;
pub use mcap_writer::McapWriter;
pub use multi::{KNOWN_FORMATS, MultiSink, open_sinks};
pub use openfast_out::{OpenFastOutWriter, OutHeader, format_es15_7e2, format_time_f10_4};
pub use outb::{
    OUTB_MAX_NAME_LEN, OpenFastOutbWriter, OutbFileFmt, outb_part_path, read_openfast_outb,
    recover_outb,
};
pub use reader::{OutFile, read_openfast_out, read_openfast_output};

/// One output channel: OpenFAST name and unit, and the subsystem it belongs to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    /// OpenFAST channel name, e.g. `PtfmPitch`.
    pub name: String,
    /// OpenFAST unit without parentheses, e.g. `deg`, `m/s`, `N-m`.
    pub unit: String,
    /// Subsystem name, e.g. `platform`; each group becomes one MCAP channel (`/platform`).
    pub group: String,
}

impl ChannelInfo {
    pub fn new(name: impl Into<String>, unit: impl Into<String>, group: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            group: group.into(),
        }
    }
}

/// A destination for simulation outputs. `values` never includes `Time`.
pub trait OutputSink {
    /// Declares the channels, in the order of every later `row`. Called once, before any row.
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError>;
    /// Appends one output time. `values.len()` must equal the number of channels.
    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError>;
    /// Completes the file (MCAP writes its summary here). Further rows are refused.
    fn finish(&mut self) -> Result<(), OutputError>;
}

impl<S: OutputSink + ?Sized> OutputSink for Box<S> {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError> {
        (**self).begin(channels)
    }
    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        (**self).row(time, values)
    }
    fn finish(&mut self) -> Result<(), OutputError> {
        (**self).finish()
    }
}

/// The life cycle shared by the writers, so that each checks call order the same way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SinkState {
    Created,
    Started { n_channels: usize },
    Finished,
}

impl SinkState {
    pub(crate) fn check_begin(&self, path: &std::path::Path) -> Result<(), OutputError> {
        match self {
            SinkState::Created => Ok(()),
            _ => Err(OutputError::Sequence {
                path: path.to_owned(),
                what: "begin() called twice",
            }),
        }
    }

    pub(crate) fn check_row(
        &self,
        path: &std::path::Path,
        values: &[f64],
    ) -> Result<(), OutputError> {
        match *self {
            SinkState::Started { n_channels } if n_channels == values.len() => Ok(()),
            SinkState::Started { n_channels } => Err(OutputError::RowLength {
                path: path.to_owned(),
                expected: n_channels,
                got: values.len(),
            }),
            SinkState::Created => Err(OutputError::Sequence {
                path: path.to_owned(),
                what: "row() before begin()",
            }),
            SinkState::Finished => Err(OutputError::Sequence {
                path: path.to_owned(),
                what: "row() after finish()",
            }),
        }
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    use std::path::{Path, PathBuf};

    /// A fresh, empty folder under the system temp dir, unique per test name and process,
    /// removed when dropped.
    pub struct ScratchDir(PathBuf);

    impl std::ops::Deref for ScratchDir {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for ScratchDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    pub fn scratch_dir(test_name: &str) -> ScratchDir {
        let dir = std::env::temp_dir().join(format!(
            "fwt-sim-output-{}-{}",
            test_name,
            std::process::id()
        ));
        if dir.exists() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        std::fs::create_dir_all(&dir).unwrap();
        ScratchDir(dir)
    }
}
