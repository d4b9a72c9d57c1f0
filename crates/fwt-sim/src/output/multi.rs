//! Fan-out of one stream of rows to several writers.

use std::path::Path;

use super::{
    ChannelInfo, CsvWriter, McapWriter, OpenFastOutWriter, OpenFastOutbWriter, OutHeader,
    OutputError, OutputSink,
};

/// Format names accepted by [`open_sinks`], with the file extension each one writes.
pub const KNOWN_FORMATS: [&str; 4] = ["out", "outb", "csv", "mcap"];

/// Sends every call to each of its sinks in order.
///
/// `begin` and `row` stop at the first failing sink (the run cannot go on with a broken output
/// file); `finish` finishes every sink even if one fails, so that the others are complete, and
/// then reports the failures.
#[derive(Default)]
pub struct MultiSink {
    sinks: Vec<Box<dyn OutputSink>>,
}

impl MultiSink {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn push(&mut self, sink: Box<dyn OutputSink>) {
        self.sinks.push(sink);
    }

    pub fn with(mut self, sink: impl OutputSink + 'static) -> Self {
        self.sinks.push(Box::new(sink));
        self
    }

    pub fn len(&self) -> usize {
        self.sinks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sinks.is_empty()
    }
}

impl OutputSink for MultiSink {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError> {
        self.sinks.iter_mut().try_for_each(|s| s.begin(channels))
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        self.sinks.iter_mut().try_for_each(|s| s.row(time, values))
    }

    fn finish(&mut self) -> Result<(), OutputError> {
        let mut errors: Vec<OutputError> = self
            .sinks
            .iter_mut()
            .filter_map(|s| s.finish().err())
            .collect();
        match errors.len() {
            0 => Ok(()),
            1 => Err(errors.remove(0)),
            _ => Err(OutputError::Several(errors)),
        }
    }
}

/// Creates `dir` if needed and one writer per format name (`"out"`, `"outb"`, `"csv"`, `"mcap"`, see
/// [`KNOWN_FORMATS`]) writing `dir/<stem>.<format>`. A repeated name is written once.
pub fn open_sinks(
    dir: &Path,
    stem: &str,
    formats: &[&str],
    header: &OutHeader,
) -> Result<MultiSink, OutputError> {
    // Check every name before creating any file, so a typo leaves no half-made output folder.
    if let Some(bad) = formats.iter().find(|f| !KNOWN_FORMATS.contains(f)) {
        return Err(OutputError::UnknownFormat {
            name: bad.to_string(),
            known: KNOWN_FORMATS.join(", "),
        });
    }
    std::fs::create_dir_all(dir).map_err(OutputError::io(dir))?;
    let mut multi = MultiSink::new();
    let mut seen: Vec<&str> = Vec::new();
    for &format in formats {
        if seen.contains(&format) {
            continue;
        }
        seen.push(format);
        let path = dir.join(format!("{stem}.{format}"));
        let sink: Box<dyn OutputSink> = match format {
            "out" => Box::new(OpenFastOutWriter::create(&path, header.clone())?),
            "outb" => Box::new(OpenFastOutbWriter::create(&path, header.clone())?),
            "csv" => Box::new(CsvWriter::create(&path)?),
            "mcap" => Box::new(McapWriter::create(&path)?),
            _ => unreachable!("format names were checked above"),
        };
        multi.push(sink);
    }
    Ok(multi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::read_openfast_out;
    use crate::output::test_support::scratch_dir;

    #[test]
    fn all_formats_receive_the_same_rows() {
        let scratch = scratch_dir("multi-all");
        let dir = scratch.join("nested");
        let mut sink = open_sinks(
            &dir,
            "case",
            &["out", "csv", "mcap", "csv", "outb"],
            &OutHeader::new("multi"),
        )
        .unwrap();
        assert_eq!(sink.len(), 4);
        sink.begin(&[ChannelInfo::new("PtfmHeave", "m", "platform")])
            .unwrap();
        for k in 0..10 {
            sink.row(0.5 * k as f64, &[0.25 * k as f64]).unwrap();
        }
        sink.finish().unwrap();

        let out = read_openfast_out(dir.join("case.out")).unwrap();
        assert_eq!(
            out.channel("PtfmHeave").unwrap(),
            &[0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25]
        );
        let outb = crate::output::read_openfast_outb(dir.join("case.outb")).unwrap();
        assert_eq!(outb.names, out.names);
        assert_eq!(outb.units, out.units);
        for (a, b) in outb.columns[1]
            .iter()
            .zip(out.channel("PtfmHeave").unwrap())
        {
            assert!((a - b).abs() <= 0.51 * 2.25 / 65535.0, "{a} {b}");
        }
        let csv_rows = std::fs::read_to_string(dir.join("case.csv"))
            .unwrap()
            .lines()
            .count();
        assert_eq!(csv_rows, 11);
        let bytes = std::fs::read(dir.join("case.mcap")).unwrap();
        assert_eq!(mcap::MessageStream::new(&bytes).unwrap().count(), 10);
    }

    struct FailingFinish;
    impl OutputSink for FailingFinish {
        fn begin(&mut self, _: &[ChannelInfo]) -> Result<(), OutputError> {
            Ok(())
        }
        fn row(&mut self, _: f64, _: &[f64]) -> Result<(), OutputError> {
            Ok(())
        }
        fn finish(&mut self) -> Result<(), OutputError> {
            Err(OutputError::Sequence {
                path: "failing.sink".into(),
                what: "disk full",
            })
        }
    }

    #[test]
    fn a_failing_finish_does_not_keep_the_other_sinks_unfinished() {
        let dir = scratch_dir("multi-finish");
        let mcap_path = dir.join("after.mcap");
        let mut sink = MultiSink::new()
            .with(FailingFinish)
            .with(McapWriter::create(&mcap_path).unwrap());
        sink.begin(&[ChannelInfo::new("PtfmYaw", "deg", "platform")])
            .unwrap();
        sink.row(0.0, &[0.5]).unwrap();
        let err = sink.finish().unwrap_err();
        assert!(err.to_string().contains("failing.sink: disk full"), "{err}");
        // The MCAP writer after the failing sink was finished: its summary is there.
        let bytes = std::fs::read(&mcap_path).unwrap();
        assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    }

    #[test]
    fn unknown_format_is_refused_before_any_file_is_made() {
        let scratch = scratch_dir("multi-unknown");
        let dir = scratch.join("never-made");
        let err = open_sinks(&dir, "case", &["out", "hdf5"], &OutHeader::new("x"))
            .err()
            .unwrap();
        assert!(err.to_string().contains("\"hdf5\""), "{err}");
        assert!(!dir.exists());
    }
}
