//! The line-oriented file under the text writers (.out and .csv): one buffered line at a time,
//! the begin/row/finish sequence checked, rows handed to the operating system every
//! `flush_interval` rows so that a run that stops early keeps what it wrote.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{OutputError, SinkState};

pub(crate) struct TextRowFile {
    path: PathBuf,
    file: BufWriter<File>,
    state: SinkState,
    flush_interval: usize,
    rows_since_flush: usize,
    /// The line being composed; the writers append to it and call [`Self::end_line`].
    pub(crate) line: String,
}

impl TextRowFile {
    /// Creates (truncates) the file. Its parent folder must exist.
    pub(crate) fn create(path: &Path) -> Result<Self, OutputError> {
        let file = File::create(path).map_err(OutputError::io(path))?;
        Ok(Self {
            path: path.to_owned(),
            file: BufWriter::new(file),
            state: SinkState::Created,
            flush_interval: 1,
            rows_since_flush: 0,
            line: String::new(),
        })
    }

    pub(crate) fn set_flush_interval(&mut self, rows: usize) {
        self.flush_interval = rows.max(1);
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    pub(crate) fn check_begin(&self) -> Result<(), OutputError> {
        self.state.check_begin(&self.path)
    }

    pub(crate) fn check_row(&self, values: &[f64]) -> Result<(), OutputError> {
        self.state.check_row(&self.path, values)
    }

    /// Writes the composed line with its newline and clears it.
    pub(crate) fn end_line(&mut self) -> Result<(), OutputError> {
        self.line.push('\n');
        self.file
            .write_all(self.line.as_bytes())
            .map_err(OutputError::io(&self.path))?;
        self.line.clear();
        Ok(())
    }

    /// Ends the header: flushed at once, rows accepted from now on.
    pub(crate) fn end_header(&mut self, n_channels: usize) -> Result<(), OutputError> {
        self.flush()?;
        self.state = SinkState::Started { n_channels };
        Ok(())
    }

    /// Ends a data row, flushing every `flush_interval` rows.
    pub(crate) fn end_row(&mut self) -> Result<(), OutputError> {
        self.end_line()?;
        self.rows_since_flush += 1;
        if self.rows_since_flush >= self.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Idempotent. Handing the data to the OS is what survives a crash of the process; an fsync
    /// (which only adds safety against a crash of the machine) would cost more than the file.
    pub(crate) fn finish(&mut self) -> Result<(), OutputError> {
        if self.state == SinkState::Finished {
            return Ok(());
        }
        self.state = SinkState::Finished;
        self.flush()
    }

    fn flush(&mut self) -> Result<(), OutputError> {
        self.rows_since_flush = 0;
        self.file.flush().map_err(OutputError::io(&self.path))
    }
}
