//! Readers of structural section properties from OpenFAST input files, and their conversion to
//! [`crate::beam::BeamStation`]s.
//!
//! - [`elastodyn`]: ElastoDyn blade (`BlFract, [PitchAxis,] StrcTwst, BMassDen, FlpStff,
//!   EdgStff`) and tower (`HtFract, TMassDen, TwFAStif, TwSSStif`) files, with the adjustment
//!   factors applied as ElastoDyn does. ElastoDyn has no axial or torsional stiffness, no section
//!   inertias and no offsets: the conversions take them from a stated source
//!   ([`elastodyn::MissingBladeProperties`], [`elastodyn::TowerMaterial`]).
//! - [`beamdyn`]: BeamDyn primary file (key points with the initial twist) and blade file (6 x 6
//!   stiffness and mass matrices per station).
//!
//! Every error names the file, the line (1-based; 0 when the whole file is concerned) and the
//! field.

use std::path::{Path, PathBuf};

pub mod beamdyn;
pub mod elastodyn;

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
pub(crate) struct TextFile {
    pub path: PathBuf,
    pub lines: Vec<String>,
}

impl TextFile {
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let text = std::fs::read_to_string(path).map_err(|e| ReadError {
            file: path.to_path_buf(),
            line: 0,
            field: "file".into(),
            reason: format!("cannot read: {e}"),
        })?;
        Ok(TextFile {
            path: path.to_path_buf(),
            lines: text.lines().map(str::to_string).collect(),
        })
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
        self.lines
            .iter()
            .position(|l| {
                l.split_whitespace()
                    .nth(1)
                    .is_some_and(|t| t.eq_ignore_ascii_case(name))
            })
            .ok_or_else(|| self.error(0, name, "entry not found"))
    }

    /// The value of an OpenFAST "value  Name  - description" entry as a number.
    pub fn number(&self, name: &str) -> Result<f64, ReadError> {
        let i = self.find_entry(name)?;
        let token = self.lines[i].split_whitespace().next().unwrap_or("");
        parse_number(token)
            .ok_or_else(|| self.error(i + 1, name, format!("not a number: \"{token}\"")))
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
}

/// Fortran-style numbers (1.0E+01, 1.0D+01, 1.0d0) as f64; finite values only.
pub(crate) fn parse_number(token: &str) -> Option<f64> {
    let t = token.trim_end_matches(',').replace(['D', 'd'], "E");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Linear interpolation of `values` tabulated at increasing `xs`, clamped at the ends.
pub(crate) fn interpolate(xs: &[f64], values: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return values[0];
    }
    for k in 1..xs.len() {
        if x <= xs[k] {
            let t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
            return values[k - 1] + t * (values[k] - values[k - 1]);
        }
    }
    values[values.len() - 1]
}
