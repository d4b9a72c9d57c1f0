//! Reader of OpenFAST text outputs (`.out`, `.out.gz`), ours and OpenFAST's: the parser is the
//! one of `fwt_core::openfast_out` (so every crate's tests read `.out` files without this
//! crate); here it reports this crate's [`OutputError`], and [`read_openfast_output`] picks the
//! text or the binary reader by the file name.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use super::OutputError;
use fwt_core::openfast_file::ReadError;
pub use fwt_core::openfast_out::OutFile;
use fwt_core::openfast_out::{decompressed, parse_out};

/// Reads an OpenFAST text output; a name ending in `.gz` is decompressed on the fly (the rules
/// of `fwt_core::openfast_out`; an unreadable file is [`OutputError::Io`], a malformed one
/// [`OutputError::Parse`] with the file, the line and the channel).
pub fn read_openfast_out(path: impl AsRef<Path>) -> Result<OutFile, OutputError> {
    let path = path.as_ref().to_owned();
    let file = File::open(&path).map_err(OutputError::io(&path))?;
    parse(BufReader::new(decompressed(file, &path)), path)
}

/// Reads an OpenFAST output of either kind: a name ending in `.outb` with
/// [`read_openfast_outb`](super::read_openfast_outb), anything else (`.out`, `.out.gz`, ROSCO's
/// `.dbg`) with [`read_openfast_out`]. The command-line tools read their inputs through this.
pub fn read_openfast_output(path: impl AsRef<Path>) -> Result<OutFile, OutputError> {
    let path = path.as_ref();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("outb"))
    {
        super::read_openfast_outb(path)
    } else {
        read_openfast_out(path)
    }
}

/// A parse problem of the shared reader as this crate's typed error (same message).
fn parse_error_of(e: ReadError) -> OutputError {
    OutputError::Parse {
        path: e.file,
        line: e.line,
        message: e.reason,
    }
}

fn parse(reader: impl std::io::BufRead, path: PathBuf) -> Result<OutFile, OutputError> {
    parse_out(reader, path).map_err(parse_error_of)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_support::scratch_dir;
    use std::io::Write;

    fn parse_text(text: &str) -> Result<OutFile, OutputError> {
        parse(text.as_bytes(), PathBuf::from("mem.out"))
    }

    #[test]
    fn openfast_reference_free_decay_file_is_read_with_its_known_values() {
        let Some(path) =
            fwt_core::testdata::reference_file("openfast/free_decay_pitch4/free_decay_pitch4.out")
        else {
            return;
        };
        let out = read_openfast_out(&path).unwrap();
        // Facts from the reference README: 0-200 s at 0.05 s, 41 columns including Time and the
        // three v5 solver columns, initial pitch 4 deg and heave -0.127 m.
        assert_eq!(out.n_rows(), 4001);
        assert_eq!(out.names.len(), 41);
        assert_eq!(
            &out.names[..5],
            ["Time", "ConvIter", "ConvError", "NumUJac", "PtfmSurge"]
        );
        assert_eq!(out.unit("PtfmPitch"), Some("deg"));
        assert_eq!(out.unit("B1HdSMyi"), Some("N-m"));
        assert_eq!(out.channel("PtfmPitch").unwrap()[0], 4.0);
        assert_eq!(out.channel("PtfmHeave").unwrap()[0], -0.127);
        assert_eq!(out.time()[4000], 200.0);
        assert!(
            out.header
                .iter()
                .any(|l| l.starts_with("Predictions were generated"))
        );
    }

    #[test]
    fn every_openfast_and_rosco_output_of_the_reference_pack_is_read() {
        let Some(dir) = fwt_core::testdata::reference_file("openfast") else {
            return;
        };
        let mut files = Vec::new();
        let mut pending = vec![dir];
        while let Some(d) = pending.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let path = entry.unwrap().path();
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                if path.is_dir() {
                    pending.push(path);
                } else if name.ends_with(".out")
                    || name.ends_with(".out.gz")
                    || name.ends_with(".dbg.gz")
                {
                    files.push(path);
                }
            }
        }
        // README: 3a-3d, the steady points, the rotating blade and the ROSCO debug files.
        assert!(files.len() >= 20, "{files:?}");
        for path in files {
            let out = read_openfast_out(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(out.n_rows() > 0, "{}", path.display());
            assert_eq!(out.names[0], "Time", "{}", path.display());
            assert!(
                out.time().iter().all(|t| t.is_finite()),
                "{}",
                path.display()
            );
        }
    }

    #[test]
    fn space_separated_columns_and_fortran_number_forms() {
        let text = "Driver output\n\nTime  RtAeroCp  B1N1Alpha\n(s)  (-)  [deg]\n\
                    0.0  1.0D+00  1.2345678-100\n0.5 NaN  -2.5E+02\n\n";
        let out = parse_text(text).unwrap();
        assert_eq!(out.header, ["Driver output", ""]);
        assert_eq!(out.channel("RtAeroCp").unwrap()[0], 1.0);
        assert_eq!(out.channel("B1N1Alpha").unwrap(), &[1.2345678e-100, -250.0]);
        assert!(out.channel("RtAeroCp").unwrap()[1].is_nan());
    }

    #[test]
    fn a_time_line_without_units_below_it_is_header_text() {
        let text = "Time was short for this run\nTime\tA\n(s)\t(m)\n1.0\t2.0\n";
        let out = parse_text(text).unwrap();
        assert_eq!(out.header, ["Time was short for this run"]);
        assert_eq!(out.channel("A").unwrap(), &[2.0]);
    }

    #[test]
    fn malformed_files_give_the_line_and_what_was_expected() {
        let short_row =
            parse_text("Time\tA\tB\n(s)\t(m)\t(m)\n0.0\t1.0\t2.0\n0.05\t1.0\n").unwrap_err();
        assert!(
            short_row
                .to_string()
                .starts_with("mem.out:4: row has 2 fields, expected 3"),
            "{short_row}"
        );

        let bad_number = parse_text("Time\tA\n(s)\t(m)\n0.0\t*******\n").unwrap_err();
        assert!(
            bad_number
                .to_string()
                .contains("mem.out:3: field 2 (A) is not a number"),
            "{bad_number}"
        );

        let bad_units = parse_text("Time\tA\tB\n(s)\t(m)\n").unwrap_err();
        assert!(
            bad_units
                .to_string()
                .contains("mem.out:2: 2 units for 3 channel names"),
            "{bad_units}"
        );

        let no_names = parse_text("just\nsome text\n").unwrap_err();
        assert!(
            no_names.to_string().contains("no channel-name line"),
            "{no_names}"
        );
    }

    #[test]
    fn gzip_compressed_output_reads_like_the_plain_one() {
        let dir = scratch_dir("reader-gz");
        let text = "\nheader\nTime\tPtfmPitch\n(s)\t(deg)\n    0.0000\t  4.0000000E+00\n    0.0500\t  3.9984319E+00\n";
        let plain = dir.join("a.out");
        std::fs::write(&plain, text).unwrap();
        let gz = dir.join("a.out.gz");
        let mut encoder = flate2::write::GzEncoder::new(
            File::create(&gz).unwrap(),
            flate2::Compression::default(),
        );
        encoder.write_all(text.as_bytes()).unwrap();
        encoder.finish().unwrap();
        let a = read_openfast_out(&plain).unwrap();
        let b = read_openfast_out(&gz).unwrap();
        assert_eq!(a.columns, b.columns);
        assert_eq!(b.channel("PtfmPitch").unwrap(), &[4.0, 3.9984319]);
    }

    #[test]
    fn missing_file_error_names_it() {
        let err = read_openfast_out("/nonexistent/dir/case.out").unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent/dir/case.out"),
            "{err}"
        );
    }
}
