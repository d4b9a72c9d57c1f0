//! CSV output: one header line `Time [s],PtfmSurge [m],PtfmPitch [deg],...` (unit in square
//! brackets after the OpenFAST name), then one line per output time. Numbers are written with
//! the shortest decimal text that reads back to the same `f64` (plain notation for moderate
//! magnitudes, `1.5e-9` style otherwise), so the CSV is the lossless text output.

use std::fs::File;
use std::path::{Path, PathBuf};

use super::{ChannelInfo, OutputError, OutputSink, SinkState};

/// Writes a CSV file, flushed after every row (see [`CsvWriter::with_flush_interval`]).
pub struct CsvWriter {
    path: PathBuf,
    writer: csv::Writer<File>,
    state: SinkState,
    flush_interval: usize,
    rows_since_flush: usize,
    record: Vec<String>,
}

impl CsvWriter {
    /// Creates (truncates) the file. Its parent folder must exist.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, OutputError> {
        let path = path.as_ref().to_owned();
        let file = File::create(&path).map_err(OutputError::io(&path))?;
        Ok(Self {
            path,
            writer: csv::Writer::from_writer(file),
            state: SinkState::Created,
            flush_interval: 1,
            rows_since_flush: 0,
            record: Vec::new(),
        })
    }

    /// Flushes only every `rows` rows (at least 1); a crash then loses at most `rows - 1` rows.
    pub fn with_flush_interval(mut self, rows: usize) -> Self {
        self.flush_interval = rows.max(1);
        self
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write_record(&mut self) -> Result<(), OutputError> {
        self.writer
            .write_record(&self.record)
            .map_err(|source| OutputError::Csv {
                path: self.path.clone(),
                source,
            })
    }

    fn flush(&mut self) -> Result<(), OutputError> {
        self.rows_since_flush = 0;
        self.writer.flush().map_err(OutputError::io(&self.path))
    }
}

/// Shortest round-trip text; Rust's `Display` never uses an exponent, which would spell 1e-300
/// with 300 zeros, so tiny and huge magnitudes switch to `{:e}`.
pub(crate) fn format_lossless(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || (1e-5..1e16).contains(&magnitude) || !value.is_finite() {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

impl OutputSink for CsvWriter {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError> {
        self.state.check_begin(&self.path)?;
        self.record.clear();
        self.record.push("Time [s]".to_owned());
        for c in channels {
            self.record.push(format!("{} [{}]", c.name, c.unit));
        }
        self.write_record()?;
        self.flush()?;
        self.state = SinkState::Started {
            n_channels: channels.len(),
        };
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        self.state.check_row(&self.path, values)?;
        self.record.clear();
        self.record.push(format_lossless(time));
        self.record
            .extend(values.iter().map(|&v| format_lossless(v)));
        self.write_record()?;
        self.rows_since_flush += 1;
        if self.rows_since_flush >= self.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), OutputError> {
        if self.state == SinkState::Finished {
            return Ok(());
        }
        self.state = SinkState::Finished;
        self.flush()?;
        self.writer
            .get_ref()
            .sync_all()
            .map_err(OutputError::io(&self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_support::scratch_dir;

    fn read_back(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
        let mut reader = csv::Reader::from_path(path).unwrap();
        let header = reader
            .headers()
            .unwrap()
            .iter()
            .map(str::to_owned)
            .collect();
        let rows = reader
            .records()
            .map(|r| {
                r.unwrap()
                    .iter()
                    .map(|f| f.parse::<f64>().unwrap())
                    .collect()
            })
            .collect();
        (header, rows)
    }

    #[test]
    fn values_read_back_bit_for_bit_under_a_header_with_units() {
        let dir = scratch_dir("csv-roundtrip");
        let path = dir.join("r.csv");
        let values = [
            1.0 / 3.0,
            -1.0e-300,
            6.02214076e23,
            0.0,
            -2.5e-6,
            123456.789,
        ];
        let mut w = CsvWriter::create(&path).unwrap();
        let channels: Vec<_> = (0..values.len())
            .map(|i| ChannelInfo::new(format!("C{i}"), "m/s", "g"))
            .collect();
        w.begin(&channels).unwrap();
        w.row(0.1, &values).unwrap();
        w.finish().unwrap();
        let (header, rows) = read_back(&path);
        assert_eq!(header[0], "Time [s]");
        assert_eq!(header[1], "C0 [m/s]");
        assert_eq!(rows[0][0], 0.1);
        for (written, read) in values.iter().zip(&rows[0][1..]) {
            assert_eq!(written.to_bits(), read.to_bits());
        }
    }

    #[test]
    fn rows_written_before_a_crash_survive_without_finish() {
        let dir = scratch_dir("csv-crash");
        let path = dir.join("crash.csv");
        let mut w = CsvWriter::create(&path).unwrap();
        w.begin(&[ChannelInfo::new("PtfmHeave", "m", "platform")])
            .unwrap();
        for k in 0..25 {
            w.row(0.05 * k as f64, &[-0.127 + k as f64]).unwrap();
        }
        // No destructor runs in a crash, so nothing is flushed after the last row().
        std::mem::forget(w);
        let (_, rows) = read_back(&path);
        assert_eq!(rows.len(), 25);
        assert_eq!(rows[24][1], -0.127 + 24.0);
    }
}
