//! Reader of a sea state given as complex wave components (`*_wave_components.csv`): the
//! incident-wave DFT at the origin that OpenFAST's SeaState lists in its summary file, so that a
//! run sees OpenFAST's very wave record.
//!
//! Layout (comment lines start with `#`; one header line; one row per component):
//!
//! ```text
//! # ... N = WaveTMax/WaveDT = 14400
//! index,k_rad_per_m,omega_rad_s,direction_deg,ReDFT_m,ImDFT_m
//! 118,6.02366E-03,2.05949E-01,0.00000E+00,2.20856E-20,1.14557E-20
//! ```
//!
//! The columns are found by their header names (any order, extra columns ignored); `index` and
//! `k_rad_per_m` are optional. The elevation at the origin is
//!
//! ```text
//!   eta(t) = (2/N) Re sum_k (ReDFT_k + i ImDFT_k) exp(+i omega_k t)
//! ```
//!
//! The printed frequencies carry six digits; with the `index` column they are rebuilt on
//! SeaState's grid `omega_k = index_k 2 pi / WaveTMax` (the step recovered from the printed values,
//! each rebuilt frequency within the print precision of its row; see `grid_of_printed`), so that
//! the phases do not drift by the rounding of the print (5e-6 relative: 1.5e-3 rad after 300 s at
//! 1 rad/s), and the sea can be synthesised by an inverse FFT (`crate::waves::WaveRecord`).
//!
//! with `N` the number of points of SeaState's FFT (`WaveTMax / WaveDT`), read from a comment
//! of the form `N = <integer>` unless given by the caller. All rows must share one direction
//! (long-crested sea; no spreading).

use std::path::{Path, PathBuf};

use nalgebra::Complex;

use crate::error::HydroError;
use crate::waves::WaveTrain;

/// The components of a sea state as read from file (SI units, direction in rad).
#[derive(Clone, Debug, PartialEq)]
pub struct WaveComponents {
    pub path: PathBuf,
    /// SeaState's frequency index `k` (`omega = k 2 pi / WaveTMax`), if the file has it.
    pub index: Option<Vec<i64>>,
    /// Wavenumbers (rad/m), if the file has them.
    pub wavenumber: Option<Vec<f64>>,
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Propagation direction of the sea (rad, 0 = towards +x).
    pub direction: f64,
    /// DFT coefficients (m), before the `2/N` normalisation.
    pub dft: Vec<Complex<f64>>,
    /// `N` from the file's comments, if stated there.
    pub fft_points: Option<usize>,
}

const REQUIRED: [&str; 4] = ["omega_rad_s", "direction_deg", "ReDFT_m", "ImDFT_m"];

/// Reads a `*_wave_components.csv` file.
pub fn read_wave_components(path: impl AsRef<Path>) -> Result<WaveComponents, HydroError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| HydroError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_wave_components(path, &text)
}

/// `N = <integer>` in a comment line.
fn fft_points_in(comment: &str) -> Option<usize> {
    // `N = 14400` or `N = WaveTMax/WaveDT = 14400`: the integer after the last `=`.
    let at = comment.find("N =")?;
    let last = comment[at + 1..].rsplit('=').next()?.trim_start();
    let digits: String = last.chars().take_while(|c| c.is_ascii_digit()).collect();
    digits.parse().ok()
}

fn parse_wave_components(path: &Path, text: &str) -> Result<WaveComponents, HydroError> {
    let content = |reason: String| HydroError::Content {
        path: path.to_path_buf(),
        reason,
    };
    let mut fft_points = None;
    let mut header: Option<Vec<String>> = None;
    let mut cols = [0usize; 4];
    let (mut index_col, mut k_col) = (None, None);
    let mut omega_half_unit: Vec<f64> = Vec::new();
    let (mut index, mut wavenumber, mut omega, mut dft) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut direction: Option<(f64, usize)> = None;
    for (n, raw) in text.lines().enumerate() {
        let line_no = n + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(comment) = line.strip_prefix('#') {
            if fft_points.is_none() {
                fft_points = fft_points_in(comment);
            }
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some(names) = &header else {
            let names: Vec<String> = fields.iter().map(|s| s.to_string()).collect();
            for (slot, want) in cols.iter_mut().zip(REQUIRED) {
                *slot = names.iter().position(|h| h == want).ok_or_else(|| {
                    HydroError::Parse {
                        path: path.to_path_buf(),
                        line: line_no,
                        expected: format!(
                            "a header line naming the columns {} (and optionally index, k_rad_per_m)",
                            REQUIRED.join(", ")
                        ),
                        found: raw.to_string(),
                    }
                })?;
            }
            index_col = names.iter().position(|h| h == "index");
            k_col = names.iter().position(|h| h == "k_rad_per_m");
            header = Some(names);
            continue;
        };
        let field = |c: usize| -> Result<f64, HydroError> {
            let bad = |reason: String| HydroError::Field {
                path: path.to_path_buf(),
                line: line_no,
                column: c + 1,
                name: names[c].clone(),
                reason,
            };
            let s = fields
                .get(c)
                .ok_or_else(|| bad(format!("missing (the row has {} fields)", fields.len())))?;
            let v: f64 = s
                .parse()
                .map_err(|_| bad(format!("`{s}` is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(format!("`{s}` is not finite")))
            }
        };
        let w = field(cols[0])?;
        omega_half_unit.push(fields.get(cols[0]).map_or(0.0, |f| half_unit(f)));
        if !(w > 0.0) {
            return Err(HydroError::Field {
                path: path.to_path_buf(),
                line: line_no,
                column: cols[0] + 1,
                name: names[cols[0]].clone(),
                reason: format!("frequency must be positive, got {w}"),
            });
        }
        let dir = field(cols[1])?;
        match direction {
            None => direction = Some((dir, line_no)),
            Some((d0, l0)) if (dir - d0).abs() > 1e-6 => {
                return Err(HydroError::Field {
                    path: path.to_path_buf(),
                    line: line_no,
                    column: cols[1] + 1,
                    name: names[cols[1]].clone(),
                    reason: format!(
                        "direction {dir} deg differs from {d0} deg of line {l0}: only long-crested seas are supported"
                    ),
                });
            }
            _ => {}
        }
        omega.push(w);
        dft.push(Complex::new(field(cols[2])?, field(cols[3])?));
        if let Some(c) = index_col {
            let v = field(c)?;
            if v.fract() != 0.0 {
                return Err(HydroError::Field {
                    path: path.to_path_buf(),
                    line: line_no,
                    column: c + 1,
                    name: names[c].clone(),
                    reason: format!("`{v}` is not an integer"),
                });
            }
            index.push(v as i64);
        }
        if let Some(c) = k_col {
            wavenumber.push(field(c)?);
        }
    }
    if header.is_none() {
        return Err(content("no header line".into()));
    }
    let Some((direction_deg, _)) = direction else {
        return Err(content("no wave components".into()));
    };
    if omega.windows(2).any(|p| p[1] <= p[0]) {
        return Err(content(
            "frequencies must increase strictly from row to row".into(),
        ));
    }
    if index_col.is_some()
        && let Some(dw) = grid_of_printed(&omega, &omega_half_unit, &index)
    {
        for (w, k) in omega.iter_mut().zip(&index) {
            *w = *k as f64 * dw;
        }
    }
    Ok(WaveComponents {
        path: path.to_path_buf(),
        index: index_col.map(|_| index),
        wavenumber: k_col.map(|_| wavenumber),
        omega,
        direction: direction_deg.to_radians(),
        dft,
        fft_points,
    })
}

/// Half a unit of the last printed digit of a number as written (`2.05949E-01`: 5e-7).
fn half_unit(text: &str) -> f64 {
    let t = text.trim();
    let (mantissa, exponent) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], t[i + 1..].parse::<i32>().unwrap_or(0)),
        None => (t, 0),
    };
    let decimals = mantissa.find('.').map_or(0, |i| mantissa.len() - i - 1) as i32;
    0.5 * 10f64.powi(exponent - decimals)
}

/// SeaState's frequency step `dw = 2 pi / WaveTMax` recovered from the printed frequencies
/// `omega_k = index_k dw`: the steps every printed value allows (each within half a unit of its
/// last digit, plus SeaState's single-precision rounding) form an interval; of it, the step of a
/// whole number of seconds `WaveTMax` when there is one (SeaState's inputs are), else the
/// interval's middle. `None` when no step fits every row, or the printed values are on a grid
/// already (then they are used as they are).
fn grid_of_printed(omega: &[f64], half_unit: &[f64], index: &[i64]) -> Option<f64> {
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for ((w, h), &k) in omega.iter().zip(half_unit).zip(index) {
        if k < 1 {
            return None;
        }
        // SeaState forms and prints its frequencies in single precision (ReKi): two roundings
        // of 2^-24 relative before the print's own (18 of the 2174 rows of the 3b seas exceed
        // the print's half unit alone, by up to 6 %)
        let h = h + f64::from(f32::EPSILON) * w.abs();
        lo = lo.max((w - h) / k as f64);
        hi = hi.min((w + h) / k as f64);
    }
    if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
        return None;
    }
    // Printed values already on a grid (to rounding) are kept as they are.
    let m: Vec<f64> = index.iter().map(|&k| k as f64).collect();
    if crate::waves::grid_step(omega, &m, 1e-12).is_some() {
        return None;
    }
    let whole_seconds = (std::f64::consts::TAU / (0.5 * (lo + hi))).round();
    let dw = std::f64::consts::TAU / whole_seconds;
    Some(if dw >= lo && dw <= hi {
        dw
    } else {
        0.5 * (lo + hi)
    })
}

impl WaveComponents {
    /// The sea as complex amplitudes `A_k = (2/N) C_k`, `N` = `fft_points` if given, else the
    /// file's `N = ...` comment.
    pub fn wave_train(&self, fft_points: Option<usize>) -> Result<WaveTrain, HydroError> {
        let n = fft_points.or(self.fft_points).ok_or_else(|| HydroError::Content {
            path: self.path.clone(),
            reason: "the number of FFT points N (eta = 2/N Re sum C_k exp(i w_k t)) is neither in a `# ... N = <integer>` comment nor given".into(),
        })?;
        if n == 0 {
            return Err(HydroError::invalid("fft_points", "must be positive"));
        }
        let scale = 2.0 / n as f64;
        Ok(WaveTrain {
            omega: self.omega.clone(),
            amplitude: self.dft.iter().map(|c| c * scale).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "# Incident-wave DFT; N = WaveTMax/WaveDT = 400\n\
index,k_rad_per_m,omega_rad_s,direction_deg,ReDFT_m,ImDFT_m\n\
10,1.0E-02,3.0E-01,0.0,2.0,-1.0\n\
11,1.2E-02,3.3E-01,0.0,0.5,0.25\n";

    #[test]
    fn reads_columns_and_normalises_by_two_over_n() {
        let c = parse_wave_components(Path::new("x.csv"), GOOD).unwrap();
        assert_eq!(c.fft_points, Some(400));
        assert_eq!(c.index, Some(vec![10, 11]));
        assert_eq!(c.omega, vec![0.3, 0.33]);
        let train = c.wave_train(None).unwrap();
        assert_eq!(train.amplitude[0], Complex::new(0.01, -0.005));
        // eta(0) = (2/N) (2.0 + 0.5)
        assert!((train.elevation(0.0) - 2.5 * 2.0 / 400.0).abs() < 1e-15);
        // An explicit N wins over the comment.
        assert_eq!(
            c.wave_train(Some(4)).unwrap().amplitude[1],
            Complex::new(0.25, 0.125)
        );
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let bad = GOOD.replace("0.5,0.25", "0.5,abc");
        let e = parse_wave_components(Path::new("sea.csv"), &bad)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "sea.csv:4: column 6 (`ImDFT_m`): `abc` is not a number");
        let short = GOOD.replace(",0.5,0.25", "");
        let e = parse_wave_components(Path::new("sea.csv"), &short)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("sea.csv:4: column 5 (`ReDFT_m`): missing"),
            "{e}"
        );
        let spread = GOOD.replace("3.3E-01,0.0", "3.3E-01,15.0");
        let e = parse_wave_components(Path::new("sea.csv"), &spread)
            .unwrap_err()
            .to_string();
        assert!(e.contains("sea.csv:4: column 4 (`direction_deg`)"), "{e}");
        let no_header = GOOD.replace("omega_rad_s", "w");
        let e = parse_wave_components(Path::new("sea.csv"), &no_header)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("sea.csv:2: expected a header line"), "{e}");
        let unsorted = GOOD.replace("3.3E-01", "2.0E-01");
        assert!(parse_wave_components(Path::new("sea.csv"), &unsorted).is_err());
        let no_n = GOOD.replace("N = WaveTMax/WaveDT = 400", "");
        let c = parse_wave_components(Path::new("sea.csv"), &no_n).unwrap();
        assert!(c.wave_train(None).is_err());
        assert!(c.wave_train(Some(400)).is_ok());
    }

    #[test]
    fn printed_frequencies_are_rebuilt_on_seastate_grid_within_their_precision() {
        // omega_k = k 2 pi / 3600 printed with six digits, as SeaState's summary does
        let dw = std::f64::consts::TAU / 3600.0;
        let mut text =
            String::from("# N = 14400\nindex,omega_rad_s,direction_deg,ReDFT_m,ImDFT_m\n");
        for k in [118_i64, 119, 600, 1234, 2295] {
            text.push_str(&format!("{k},{:.5E},0.0,1.0,0.0\n", k as f64 * dw));
        }
        let c = parse_wave_components(Path::new("sea.csv"), &text).unwrap();
        for (w, k) in c.omega.iter().zip(c.index.as_ref().unwrap()) {
            assert_eq!(*w, *k as f64 * dw, "index {k}");
        }
        // a grid of another length (3600.3 s) is not forced onto whole seconds: the steps of
        // 3600 s would not reproduce the printed values of the high indices
        let dw2 = std::f64::consts::TAU / 3600.3;
        let mut text =
            String::from("# N = 14400\nindex,omega_rad_s,direction_deg,ReDFT_m,ImDFT_m\n");
        for k in [118_i64, 2295] {
            text.push_str(&format!("{k},{:.5E},0.0,1.0,0.0\n", k as f64 * dw2));
        }
        let c = parse_wave_components(Path::new("sea.csv"), &text).unwrap();
        let rebuilt = c.omega[1] / 2295.0;
        assert!((rebuilt / dw2 - 1.0).abs() < 3e-6, "{rebuilt} vs {dw2}");
        assert!((rebuilt / dw - 1.0).abs() > 5e-5);
        assert_eq!(half_unit("2.05949E-01"), 0.5e-6);
        assert_eq!(half_unit("0.25"), 0.005);
        assert_eq!(half_unit("12"), 0.5);
    }
}
