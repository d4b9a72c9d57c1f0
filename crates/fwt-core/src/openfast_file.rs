//! The one reader of OpenFAST's keyword input files (`.fst`, ElastoDyn, AeroDyn, ServoDyn,
//! InflowWind, SeaState, HydroDyn, and the ElastoDyn blade/tower files).
//!
//! OpenFAST input files are line oriented: a line `value  Name  - description` sets `Name`, a
//! list value is written before the name (`30, 60   LinTimes`), tables follow a count entry, and
//! section rulers (`---- ...`, `==== ...`) carry no data. OpenFAST itself reads them in a fixed
//! order; this reader finds an entry by its name instead, so a file from another version with
//! extra or missing lines is still read where the entries it needs are present, and an absent
//! entry is an error naming it (never a default taken silently).
//!
//! Every error is a [`ReadError`] naming the file, the 1-based line (0 when the whole file is
//! concerned) and the field.
//!
//! ```
//! use fwt_core::openfast_file::TextFile;
//! let f = TextFile::from_text("ED.dat", "header\n  97   GBRatio  - Gearbox ratio (-)\nTrue  GenDOF - flag\n");
//! assert_eq!(f.number("GBRatio").unwrap(), 97.0);
//! assert!(f.flag("GenDOF").unwrap());
//! assert!(f.number("NoSuch").unwrap_err().to_string().starts_with("ED.dat:0: NoSuch: entry not found"));
//! ```

use std::path::{Path, PathBuf};

/// A problem in an input file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}:{line}: {field}: {reason}", file.display())]
pub struct ReadError {
    pub file: PathBuf,
    /// 1-based line number, 0 when not tied to a line (missing field, unreadable file).
    pub line: usize,
    pub field: String,
    pub reason: String,
}

/// The lines of a text file with helpers that produce [`ReadError`]s.
#[derive(Clone, Debug)]
pub struct TextFile {
    pub path: PathBuf,
    pub lines: Vec<String>,
}

/// Files beyond this size are refused: OpenFAST input files are kilobytes, and a reader handed
/// a wrong (binary, huge) file should stop before allocating its lines.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

impl TextFile {
    /// Reads a file (at most [`MAX_INPUT_BYTES`]; invalid UTF-8 is replaced, not fatal, since
    /// descriptions written by other tools sometimes carry Latin-1 degree signs).
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let cannot = |reason: String| ReadError {
            file: path.to_path_buf(),
            line: 0,
            field: "file".into(),
            reason,
        };
        let meta = std::fs::metadata(path).map_err(|e| cannot(format!("cannot read: {e}")))?;
        if meta.len() > MAX_INPUT_BYTES {
            return Err(cannot(format!(
                "{} bytes: larger than any OpenFAST input file ({MAX_INPUT_BYTES} bytes at most)",
                meta.len()
            )));
        }
        let bytes = std::fs::read(path).map_err(|e| cannot(format!("cannot read: {e}")))?;
        Ok(Self::from_text(path, &String::from_utf8_lossy(&bytes)))
    }

    /// A file's text already in memory (`path` names it in errors).
    pub fn from_text(path: impl AsRef<Path>, text: &str) -> Self {
        TextFile {
            path: path.as_ref().to_path_buf(),
            lines: text.lines().map(str::to_string).collect(),
        }
    }

    pub fn error(&self, line: usize, field: &str, reason: impl Into<String>) -> ReadError {
        ReadError {
            file: self.path.clone(),
            line,
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    /// Index of the first line at or after `from` containing `marker` (case-insensitive).
    pub fn find_line(&self, from: usize, marker: &str, field: &str) -> Result<usize, ReadError> {
        let m = marker.to_ascii_lowercase();
        (from..self.lines.len())
            .find(|&i| self.lines[i].to_ascii_lowercase().contains(&m))
            .ok_or_else(|| self.error(0, field, format!("no line containing \"{marker}\"")))
    }

    /// Index of the line of an OpenFAST "value  Name  - description" entry.
    pub fn find_entry(&self, name: &str) -> Result<usize, ReadError> {
        self.try_find_entry(name).ok_or_else(|| {
            self.error(
                0,
                name,
                format!(
                    "entry not found in the file's {} lines (truncated, or another format version?)",
                    self.lines.len()
                ),
            )
        })
    }

    /// As [`TextFile::find_entry`], `None` when absent (for entries newer versions added).
    pub fn try_find_entry(&self, name: &str) -> Option<usize> {
        self.lines.iter().position(|l| {
            // A quoted value may hold spaces: the name follows its closing quote.
            let t = l.trim_start();
            if let Some(rest) = t.strip_prefix('"')
                && let Some(end) = rest.find('"')
            {
                return rest[end + 1..]
                    .split_whitespace()
                    .next()
                    .is_some_and(|n| n.eq_ignore_ascii_case(name));
            }
            let tokens: Vec<&str> = l.split_whitespace().collect();
            let Some(value) = tokens.first() else {
                return false;
            };
            // Section rulers (`---- FURLING ----`) name sections, not entries.
            if value.starts_with("--") || value.starts_with("==") {
                return false;
            }
            // The name follows the value; a list or matrix row of numbers (`0, 0, 0  NacCenB`,
            // `0 0 0 0 0 0  AddCLin`) puts it after the last number.
            let numbers = tokens
                .iter()
                .take_while(|t| t.trim_end_matches(',').is_empty() || parse_number(t).is_some())
                .count();
            let at = numbers.max(1);
            tokens.get(at).is_some_and(|t| t.eq_ignore_ascii_case(name))
        })
    }

    /// The value token of entry `name` (first token of its line) and the line index.
    pub fn token(&self, name: &str) -> Result<(String, usize), ReadError> {
        let i = self.find_entry(name)?;
        Ok((
            self.lines[i]
                .split_whitespace()
                .next()
                .unwrap_or("")
                .to_string(),
            i,
        ))
    }

    /// The value of an OpenFAST "value  Name  - description" entry as a number.
    pub fn number(&self, name: &str) -> Result<f64, ReadError> {
        let (token, i) = self.token(name)?;
        parse_number(&token)
            .ok_or_else(|| self.error(i + 1, name, format!("not a number: \"{token}\"")))
    }

    /// A number, or `None` for OpenFAST's `"default"`.
    pub fn number_or_default(&self, name: &str) -> Result<Option<f64>, ReadError> {
        let (token, i) = self.token(name)?;
        if unquote(&token).eq_ignore_ascii_case("default") {
            return Ok(None);
        }
        parse_number(&token).map(Some).ok_or_else(|| {
            self.error(
                i + 1,
                name,
                format!("expected a number or \"default\", got \"{token}\""),
            )
        })
    }

    /// A count entry (non-negative integer).
    pub fn count(&self, name: &str) -> Result<usize, ReadError> {
        let v = self.number(name)?;
        if v >= 0.0 && v.fract() == 0.0 && v < 1e9 {
            Ok(v as usize)
        } else {
            let i = self.find_entry(name)?;
            Err(self.error(
                i + 1,
                name,
                format!("must be a non-negative integer, got {v}"),
            ))
        }
    }

    /// An integer switch (e.g. `WaveMod`, `CompElast`).
    pub fn switch(&self, name: &str) -> Result<i64, ReadError> {
        let v = self.number(name)?;
        if v.fract() == 0.0 && v.abs() < 1e9 {
            Ok(v as i64)
        } else {
            let i = self.find_entry(name)?;
            Err(self.error(i + 1, name, format!("expected an integer switch, got {v}")))
        }
    }

    /// A flag: `True`/`False`, `T`/`F` in any case (OpenFAST reads Fortran logicals).
    pub fn flag(&self, name: &str) -> Result<bool, ReadError> {
        let (token, i) = self.token(name)?;
        match unquote(&token).to_ascii_lowercase().as_str() {
            "true" | "t" | ".true." => Ok(true),
            "false" | "f" | ".false." => Ok(false),
            _ => Err(self.error(
                i + 1,
                name,
                format!("expected True or False, got \"{token}\""),
            )),
        }
    }

    /// A string entry, quoted (`"file.dat"`, may contain spaces) or a bare word.
    pub fn string(&self, name: &str) -> Result<String, ReadError> {
        let i = self.find_entry(name)?;
        Ok(leading_string(&self.lines[i]))
    }

    /// The numbers of line `i` (0-based), each parsed; `field` names the row in errors.
    pub fn numbers(&self, i: usize, field: &str) -> Result<Vec<f64>, ReadError> {
        let line = self
            .lines
            .get(i)
            .ok_or_else(|| self.error(i + 1, field, "file ends here"))?;
        line.split_whitespace()
            .map(|t| {
                parse_number(t)
                    .ok_or_else(|| self.error(i + 1, field, format!("not a number: \"{t}\"")))
            })
            .collect()
    }

    /// The first `n` numbers of line `i` (0-based); the rest of the line (a description, extra
    /// columns) is not read.
    pub fn leading_numbers(&self, i: usize, n: usize, field: &str) -> Result<Vec<f64>, ReadError> {
        let line = self
            .lines
            .get(i)
            .ok_or_else(|| self.error(i + 1, field, "file ends here"))?;
        let tokens: Vec<&str> = line.split_whitespace().take(n).collect();
        if tokens.len() < n {
            return Err(self.error(
                i + 1,
                field,
                format!("expected {n} numbers, found {}", tokens.len()),
            ));
        }
        tokens
            .iter()
            .map(|t| {
                parse_number(t)
                    .ok_or_else(|| self.error(i + 1, field, format!("not a number: \"{t}\"")))
            })
            .collect()
    }
}

/// The string at the start of a line: the text between the first pair of double quotes when the
/// line starts with one, else the first token.
pub fn leading_string(line: &str) -> String {
    let t = line.trim_start();
    if let Some(rest) = t.strip_prefix('"') {
        match rest.find('"') {
            Some(end) => rest[..end].to_string(),
            None => rest.split_whitespace().next().unwrap_or("").to_string(),
        }
    } else if let Some(rest) = t.strip_prefix('\'') {
        match rest.find('\'') {
            Some(end) => rest[..end].to_string(),
            None => rest.split_whitespace().next().unwrap_or("").to_string(),
        }
    } else {
        t.split_whitespace().next().unwrap_or("").to_string()
    }
}

fn unquote(token: &str) -> &str {
    token.trim_matches(|c| c == '"' || c == '\'')
}

/// Fortran-style numbers (1.0E+01, 1.0D+01, 1.0d0) as f64; finite values only.
pub fn parse_number(token: &str) -> Option<f64> {
    let t = token.trim_end_matches(',').replace(['D', 'd'], "E");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_flags_strings_and_errors() {
        let f = TextFile::from_text(
            "X.dat",
            "title\n\"a b.dat\"  File - d\n  T  Flag - d\n\"default\" DT - d\n 1.5D0 Val\n  oops  Bad - d\n",
        );
        assert_eq!(f.string("File").unwrap(), "a b.dat");
        assert!(f.flag("flag").unwrap());
        assert_eq!(f.number_or_default("DT").unwrap(), None);
        assert_eq!(f.number("Val").unwrap(), 1.5);
        assert_eq!(
            f.number("Bad").unwrap_err().to_string(),
            "X.dat:6: Bad: not a number: \"oops\""
        );
        assert_eq!(
            f.flag("Val").unwrap_err().to_string(),
            "X.dat:5: Val: expected True or False, got \"1.5D0\""
        );
        assert!(f.leading_numbers(4, 2, "row").is_err());
        assert!(f.numbers(99, "row").is_err());
    }
}
