//! The one reader of OpenFAST text outputs (`.out`, `.out.gz`: OpenFAST's, the AeroDyn
//! driver's, ROSCO's `.dbg`, and `fwt-sim`'s own), usable by every crate's tests without
//! depending on `fwt-sim` (which re-exports it as `fwt_sim::output::read_openfast_out`, with
//! its typed error, beside the binary `.outb` reader).
//!
//! The channel-name line is the first line whose first word is `Time` and that is followed by
//! a line of parenthesised units; everything above it is kept as [`OutFile::header`]. Columns
//! may be separated by tabs or spaces (the AeroDyn driver pads with spaces). Numbers are read
//! as Rust floats, with Fortran's exponent-without-`E` (`1.2345678-100`) and `D` exponents
//! accepted. A row with the wrong number of fields or a field that is not a number is an
//! error naming the file, the line and the channel.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use crate::openfast_file::ReadError;

/// The contents of an OpenFAST text output: the free-text header, the channel names and units
/// (including `Time` and, for OpenFAST v5, the solver diagnostics `ConvIter`, `ConvError`,
/// `NumUJac`, which are ordinary columns here) and one column of values per channel.
#[derive(Clone, Debug)]
pub struct OutFile {
    pub path: PathBuf,
    /// The lines above the channel names, as written.
    pub header: Vec<String>,
    pub names: Vec<String>,
    /// Units without their parentheses, e.g. `deg`, `N-m`, `-`.
    pub units: Vec<String>,
    /// `columns[j][i]` is channel `names[j]` at row `i`.
    pub columns: Vec<Vec<f64>>,
}

impl OutFile {
    /// The values of a channel, found by its exact OpenFAST name.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channel_index(name).map(|j| self.columns[j].as_slice())
    }

    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    pub fn unit(&self, name: &str) -> Option<&str> {
        self.channel_index(name).map(|j| self.units[j].as_str())
    }

    /// The `Time` column, or an empty slice if the file has none.
    pub fn time(&self) -> &[f64] {
        self.channel("Time").unwrap_or(&[])
    }

    pub fn n_rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }
}

/// Reads an OpenFAST text output; a name ending in `.gz` is decompressed on the fly.
pub fn read_openfast_out(path: impl AsRef<Path>) -> Result<OutFile, ReadError> {
    let path = path.as_ref().to_owned();
    let file = File::open(&path).map_err(|e| ReadError {
        file: path.clone(),
        line: 0,
        field: "file".into(),
        reason: format!("cannot read: {e}"),
    })?;
    parse_out(BufReader::new(decompressed(file, &path)), path)
}

/// `file` as a reader, gunzipped on the fly when `path` ends in `.gz` (any case).
pub fn decompressed(file: File, path: &Path) -> Box<dyn Read> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
    {
        Box::new(flate2::read::MultiGzDecoder::new(file))
    } else {
        Box::new(file)
    }
}

fn parse_error(path: &Path, line: usize, message: impl Into<String>) -> ReadError {
    ReadError {
        file: path.to_owned(),
        line,
        field: "output".into(),
        reason: message.into(),
    }
}

/// Parses an OpenFAST text output from `reader` (`path` names it in errors).
pub fn parse_out(reader: impl BufRead, path: PathBuf) -> Result<OutFile, ReadError> {
    let mut header = Vec::new();
    let mut names: Option<Vec<String>> = None;
    let mut units: Vec<String> = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    // The candidate name line waits here until the next line shows whether units follow it.
    let mut pending_names: Option<(usize, String)> = None;

    for (index, line) in reader.lines().enumerate() {
        let line_no = index + 1;
        let line =
            line.map_err(|e| parse_error(&path, line_no, format!("cannot read line: {e}")))?;
        if let Some(names) = &names {
            if line.trim().is_empty() {
                continue;
            }
            let mut n_fields = 0;
            for (j, field) in line.split_whitespace().enumerate() {
                n_fields += 1;
                if j >= names.len() {
                    continue;
                }
                let value = parse_fortran_number(field).ok_or_else(|| {
                    parse_error(
                        &path,
                        line_no,
                        format!("field {} ({}) is not a number: {field:?}", j + 1, names[j]),
                    )
                })?;
                columns[j].push(value);
            }
            if n_fields != names.len() {
                return Err(parse_error(
                    &path,
                    line_no,
                    format!(
                        "row has {n_fields} fields, expected {} (one per channel)",
                        names.len()
                    ),
                ));
            }
            continue;
        }
        if let Some((name_line_no, name_line)) = pending_names.take() {
            if line.trim_start().starts_with(['(', '[']) {
                let candidate: Vec<String> =
                    name_line.split_whitespace().map(str::to_owned).collect();
                units = parse_units(&line).map_err(|m| parse_error(&path, line_no, m))?;
                if units.len() != candidate.len() {
                    return Err(parse_error(
                        &path,
                        line_no,
                        format!(
                            "{} units for {} channel names (names on line {name_line_no})",
                            units.len(),
                            candidate.len()
                        ),
                    ));
                }
                columns = vec![Vec::new(); candidate.len()];
                names = Some(candidate);
                continue;
            }
            header.push(name_line);
        }
        if line.split_whitespace().next() == Some("Time") {
            pending_names = Some((line_no, line));
        } else {
            header.push(line);
        }
    }
    let Some(names) = names else {
        return Err(parse_error(
            &path,
            1,
            "no channel-name line starting with `Time` followed by a line of units in parentheses",
        ));
    };
    Ok(OutFile {
        path,
        header,
        names,
        units,
        columns,
    })
}

/// Splits `(s)\t(m)  (N-m)` into `["s", "m", "N-m"]`; parentheses (or the square brackets of
/// ROSCO's debug files) delimit, so a unit may contain spaces.
fn parse_units(line: &str) -> Result<Vec<String>, String> {
    let mut units = Vec::new();
    let mut rest = line.trim();
    while !rest.is_empty() {
        let close_char = match rest.chars().next() {
            Some('(') => ')',
            Some('[') => ']',
            _ => return Err(format!("expected a unit in parentheses at {rest:?}")),
        };
        let after_open = &rest[1..];
        let Some(close) = after_open.find(close_char) else {
            return Err(format!("unclosed {close_char:?} in units at {rest:?}"));
        };
        units.push(after_open[..close].trim().to_owned());
        rest = after_open[close + 1..].trim_start();
    }
    Ok(units)
}

/// Parses a number as Fortran may write it. Besides Rust float syntax (which includes `NaN`,
/// `inf` and `Infinity`) it accepts `D` exponents and the exponent without `E` that Fortran
/// writes when three exponent digits do not fit an `E2` field (`1.2345678-100`).
fn parse_fortran_number(field: &str) -> Option<f64> {
    if let Ok(v) = field.parse::<f64>() {
        return Some(v);
    }
    let with_e = field.replace(['D', 'd'], "E");
    if let Ok(v) = with_e.parse::<f64>() {
        return Some(v);
    }
    let bytes = with_e.as_bytes();
    let sign_at = (1..bytes.len())
        .rev()
        .find(|&i| matches!(bytes[i], b'+' | b'-') && bytes[i - 1].is_ascii_digit())?;
    format!("{}E{}", &with_e[..sign_at], &with_e[sign_at..])
        .parse()
        .ok()
}
