//! Rotor performance tables (ROSCO `Cp_Ct_Cq.*.txt`) and ROSCO's table look-ups.
//!
//! The file holds a pitch-angle vector (deg, matrix columns), a tip-speed-ratio vector (matrix
//! rows), a wind-speed line, then the Cp, Ct and Cq matrices (rows = TSR). Lines starting with `#`
//! and blank lines separate the blocks.

use crate::ControlError;
use std::path::Path;

/// Steady rotor coefficients on a (pitch, tip-speed ratio) grid.
#[derive(Clone, Debug, PartialEq)]
pub struct RotorPerformance {
    /// Blade pitch, deg (increasing).
    pub pitch_deg: Vec<f64>,
    /// Tip-speed ratio (increasing).
    pub tsr: Vec<f64>,
    /// `cp[i][j]` at `tsr[i]`, `pitch_deg[j]`.
    pub cp: Vec<Vec<f64>>,
    pub ct: Vec<Vec<f64>>,
    pub cq: Vec<Vec<f64>>,
}

impl RotorPerformance {
    /// Reads a ROSCO performance file with `n_pitch` pitch angles and `n_tsr` tip-speed ratios.
    pub fn read(path: &Path, n_pitch: usize, n_tsr: usize) -> Result<Self, ControlError> {
        let text = std::fs::read_to_string(path).map_err(|source| ControlError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text, n_pitch, n_tsr)
    }

    /// Parses the text of a performance file (`path` for messages only).
    pub fn parse(
        path: &Path,
        text: &str,
        n_pitch: usize,
        n_tsr: usize,
    ) -> Result<Self, ControlError> {
        // the sizes come from DISCON.IN (PerfTableSize): an empty table would be indexed later
        if n_pitch == 0 || n_tsr == 0 {
            return Err(ControlError::MalformedTable {
                path: path.to_path_buf(),
                line: 0,
                what: format!(
                    "the table size must be at least 1 x 1 (PerfTableSize = {n_pitch} {n_tsr})"
                ),
            });
        }
        let mut rows: Vec<(usize, Vec<f64>)> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let values: Option<Vec<f64>> = line
                .split_whitespace()
                .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect();
            let values = values.ok_or_else(|| ControlError::MalformedTable {
                path: path.to_path_buf(),
                line: i + 1,
                what: format!("expected finite numbers, found `{line}`"),
            })?;
            rows.push((i + 1, values));
        }
        let needed = n_tsr.saturating_mul(3).saturating_add(3);
        if rows.len() < needed {
            return Err(ControlError::MalformedTable {
                path: path.to_path_buf(),
                line: rows.last().map_or(0, |r| r.0),
                what: format!(
                    "expected {needed} numeric lines (pitch, TSR, wind speed, 3 x {n_tsr} table rows), found {}",
                    rows.len()
                ),
            });
        }
        let take = |k: usize, n: usize, what: &str| -> Result<Vec<f64>, ControlError> {
            let (line, v) = &rows[k];
            if v.len() < n {
                return Err(ControlError::MalformedTable {
                    path: path.to_path_buf(),
                    line: *line,
                    what: format!("{what}: expected {n} values, found {}", v.len()),
                });
            }
            Ok(v[..n].to_vec())
        };
        let pitch_deg = take(0, n_pitch, "pitch-angle vector")?;
        let tsr = take(1, n_tsr, "tip-speed-ratio vector")?;
        let matrix = |first: usize, what: &str| -> Result<Vec<Vec<f64>>, ControlError> {
            (0..n_tsr).map(|i| take(first + i, n_pitch, what)).collect()
        };
        let cp = matrix(3, "Cp row")?;
        let ct = matrix(3 + n_tsr, "Ct row")?;
        let cq = matrix(3 + 2 * n_tsr, "Cq row")?;
        for (what, v, line) in [
            ("pitch-angle vector", &pitch_deg, rows[0].0),
            ("tip-speed-ratio vector", &tsr, rows[1].0),
        ] {
            if v.windows(2).any(|w| w[1] <= w[0]) {
                return Err(ControlError::MalformedTable {
                    path: path.to_path_buf(),
                    line,
                    what: format!("the {what} must be strictly increasing"),
                });
            }
        }
        Ok(RotorPerformance {
            pitch_deg,
            tsr,
            cp,
            ct,
            cq,
        })
    }

    /// Power coefficient at blade pitch `pitch_deg` (deg) and tip-speed ratio `tsr`, bilinear and
    /// clamped to the table edges (ROSCO `interp2d`).
    pub fn cp(&self, pitch_deg: f64, tsr: f64) -> f64 {
        interp2d(&self.pitch_deg, &self.tsr, &self.cp, pitch_deg, tsr)
    }

    /// Thrust coefficient, as [`Self::cp`].
    pub fn ct(&self, pitch_deg: f64, tsr: f64) -> f64 {
        interp2d(&self.pitch_deg, &self.tsr, &self.ct, pitch_deg, tsr)
    }
}

/// ROSCO's `interp1d`: linear, clamped to the end values outside the breakpoints.
pub fn interp1d(x: &[f64], y: &[f64], xq: f64) -> f64 {
    let n = x.len();
    if n == 0 {
        return 0.0;
    }
    if xq <= x[0] || xq.is_nan() {
        return y[0];
    }
    if xq >= x[n - 1] {
        return y[n - 1];
    }
    // first breakpoint at or above xq
    let i = x.partition_point(|&v| v < xq);
    y[i - 1] + (y[i] - y[i - 1]) / (x[i] - x[i - 1]) * (xq - x[i - 1])
}

/// ROSCO's `interp2d`: `z[i][j]` at `(x[j], y[i])`, bilinear, clamped at the edges.
pub fn interp2d(x: &[f64], y: &[f64], z: &[Vec<f64>], xq: f64, yq: f64) -> f64 {
    let column = |j: usize| -> Vec<f64> { z.iter().map(|row| row[j]).collect() };
    let nx = x.len();
    if xq <= x[0] || xq.is_nan() {
        return interp1d(y, &column(0), yq);
    }
    if xq >= x[nx - 1] {
        return interp1d(y, &column(nx - 1), yq);
    }
    let jj = x.partition_point(|&v| v < xq);
    if x[jj] == xq {
        return interp1d(y, &column(jj), yq);
    }
    let j = jj - 1;
    let ny = y.len();
    if yq <= y[0] || yq.is_nan() {
        return interp1d(x, &z[0], xq);
    }
    if yq >= y[ny - 1] {
        return interp1d(x, &z[ny - 1], xq);
    }
    let ii = y.partition_point(|&v| v < yq);
    if y[ii] == yq {
        return interp1d(x, &z[ii], xq);
    }
    let i = ii - 1;
    // ROSCO's expression order (rounding alike with the library)
    let dx = x[jj] - x[j];
    let f1 = (x[jj] - xq) / dx * z[i][j] + (xq - x[j]) / dx * z[i][jj];
    let f2 = (x[jj] - xq) / dx * z[ii][j] + (xq - x[j]) / dx * z[ii][jj];
    let dy = y[ii] - y[i];
    (y[ii] - yq) / dy * f1 + (yq - y[i]) / dy * f2
}

#[cfg(test)]
mod tests {
    use super::*;

    // Found by tests/fuzz_parsers.rs (issue 19): `PerfTableSize = 36 0` in DISCON.IN gave an
    // empty table that `interp2d` indexed at 0 on the first controller step; a NaN entry passed
    // the monotonicity check. Both are refused with the file (and line).
    #[test]
    fn empty_or_non_finite_tables_are_refused() {
        let p = Path::new("Cp.txt");
        let good = "0 1\n2 3\n5\n0.1 0.2\n0.3 0.4\n0.1 0.2\n0.3 0.4\n0.1 0.2\n0.3 0.4\n";
        assert!(RotorPerformance::parse(p, good, 2, 2).is_ok());
        let e = RotorPerformance::parse(p, good, 36, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 1 x 1"), "{e}");
        assert!(RotorPerformance::parse(p, good, 0, 2).is_err());
        assert!(RotorPerformance::parse(p, good, 2, usize::MAX).is_err());
        let nan = good.replacen("2 3", "2 NaN", 1);
        let e = RotorPerformance::parse(p, &nan, 2, 2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
    }

    #[test]
    fn interpolation_reproduces_bilinear_functions_and_clamps() {
        let x = [0.0, 1.0, 3.0];
        let y = [10.0, 20.0];
        // z = 2 x + 0.1 y + 0.05 x y is bilinear: reproduced exactly inside the grid
        let f = |x: f64, y: f64| 2.0 * x + 0.1 * y + 0.05 * x * y;
        let z: Vec<Vec<f64>> = y
            .iter()
            .map(|&yy| x.iter().map(|&xx| f(xx, yy)).collect())
            .collect();
        for (xq, yq) in [(0.5, 12.0), (2.0, 19.0), (1.0, 15.0), (2.9, 10.0)] {
            assert!((interp2d(&x, &y, &z, xq, yq) - f(xq, yq)).abs() < 1e-12);
        }
        assert!((interp2d(&x, &y, &z, -1.0, 15.0) - f(0.0, 15.0)).abs() < 1e-12);
        assert!((interp2d(&x, &y, &z, 2.0, 99.0) - f(2.0, 20.0)).abs() < 1e-12);
        assert_eq!(interp1d(&x, &[1.0, 2.0, 4.0], 2.0), 3.0);
        assert_eq!(interp1d(&x, &[1.0, 2.0, 4.0], 7.0), 4.0);
    }

    #[test]
    fn nrel5mw_cp_table_has_its_known_optimum() {
        let Some(p) = fwt_core::testdata::reference_file("openfast/deck/Cp_Ct_Cq.NREL5MW.txt")
        else {
            return;
        };
        let perf = RotorPerformance::read(&p, 36, 26).unwrap();
        let (mut best, mut at) = (0.0, (0.0, 0.0));
        for (i, row) in perf.cp.iter().enumerate() {
            for (j, &c) in row.iter().enumerate() {
                if c > best {
                    best = c;
                    at = (perf.pitch_deg[j], perf.tsr[i]);
                }
            }
        }
        // NREL 5-MW: Cp_max about 0.48 near TSR 7.5 and pitch 0 (below the Betz limit 16/27)
        assert!(best > 0.45 && best < 16.0 / 27.0, "Cp max {best}");
        assert!(
            (at.1 - 7.5).abs() <= 1.0 && at.0.abs() <= 1.0,
            "optimum at {at:?}"
        );
    }

    #[test]
    fn short_table_is_reported_with_its_line() {
        let e = RotorPerformance::parse(Path::new("cp.txt"), "# x\n1 2 3\n1 2\n", 3, 2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cp.txt") && e.contains("numeric lines"), "{e}");
    }
}
