//! CSV output: one header line `Time [s],PtfmSurge [m],PtfmPitch [deg],...` (unit in square
//! brackets after the OpenFAST name), then one line per output time. Numbers are written with
//! the shortest decimal text that reads back to the same `f64` (plain notation for moderate
//! magnitudes, `1.5e-9` style otherwise), so the CSV is the lossless text output.

use std::fmt::Write as _;
use std::path::Path;

use super::text_file::TextRowFile;
use super::{ChannelInfo, OutputError, OutputSink};

/// Writes a CSV file, flushed after every row (see [`CsvWriter::with_flush_interval`]).
pub struct CsvWriter {
    out: TextRowFile,
}

impl CsvWriter {
    /// Creates (truncates) the file. Its parent folder must exist.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, OutputError> {
        Ok(Self {
            out: TextRowFile::create(path.as_ref())?,
        })
    }

    /// Flushes only every `rows` rows (at least 1). A crash then loses up to `rows - 1` rows and
    /// may leave a partial last line (the 8 KiB buffer also empties itself when full), which a
    /// CSV reader sees as a short or truncated row.
    pub fn with_flush_interval(mut self, rows: usize) -> Self {
        self.out.set_flush_interval(rows);
        self
    }

    pub fn path(&self) -> &Path {
        self.out.path()
    }
}

/// Appends the shortest text that reads back to the same `f64` (ryu: about three times cheaper
/// than `Display`, and it switches to an exponent for tiny and huge magnitudes by itself).
pub(crate) fn push_lossless(out: &mut String, value: f64) {
    if value.is_finite() {
        out.push_str(ryu::Buffer::new().format_finite(value));
    } else {
        let _ = write!(out, "{value}");
    }
}

/// RFC 4180 quoting, needed only for header fields: numbers never contain `,` `"` or newlines.
pub(crate) fn push_csv_field(out: &mut String, field: &str) {
    if field.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&field.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(field);
    }
}

impl OutputSink for CsvWriter {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError> {
        self.out.check_begin()?;
        let line = &mut self.out.line;
        line.clear();
        line.push_str("Time [s]");
        for c in channels {
            line.push(',');
            push_csv_field(line, &format!("{} [{}]", c.name, c.unit));
        }
        self.out.end_line()?;
        self.out.end_header(channels.len())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        self.out.check_row(values)?;
        let line = &mut self.out.line;
        push_lossless(line, time);
        for &v in values {
            line.push(',');
            push_lossless(line, v);
        }
        self.out.end_row()
    }

    fn finish(&mut self) -> Result<(), OutputError> {
        self.out.finish()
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
    fn header_fields_with_commas_or_quotes_are_quoted() {
        let dir = scratch_dir("csv-quote");
        let path = dir.join("q.csv");
        let mut w = CsvWriter::create(&path).unwrap();
        w.begin(&[
            ChannelInfo::new("T[1]", "N, total", "moor"),
            ChannelInfo::new("a\"b", "-", "g"),
        ])
        .unwrap();
        w.row(0.0, &[1.0, 2.0]).unwrap();
        w.finish().unwrap();
        let (header, rows) = read_back(&path);
        assert_eq!(header, ["Time [s]", "T[1] [N, total]", "a\"b [-]"]);
        assert_eq!(rows[0], [0.0, 1.0, 2.0]);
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
