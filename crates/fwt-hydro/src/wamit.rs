//! Readers for WAMIT output files as used by HydroDyn (`.1`, `.3`, `.hst`), converted to SI.
//!
//! WAMIT normalisation (length scale `L` = `ulen`, DoF `i`, `j` in 1..6, "rotational" = 4..6):
//!
//! ```text
//!   .1    A_ij = Abar_ij * rho * L^k            k = 3 + [i rot] + [j rot]
//!         B_ij = Bbar_ij * rho * omega * L^k
//!   .3    X_i  = Xbar_i  * rho * g * L^m        m = 2 + [i rot]        (per unit wave amplitude)
//!   .hst  C_ij = Cbar_ij * rho * g * L^k        k = 2 + [i rot] + [j rot]
//! ```
//!
//! Periods `PER = 2 pi / omega` (s); in `.1`, `PER = -1` is omega = 0 and `PER = 0` is omega = infinity
//! (added mass only). Phase convention of `.3` as in WAMIT/HydroDyn: `exp(+i omega t)`, i.e. the force
//! is `Re{a X exp(i omega t)}` for an incident elevation `Re{a exp(i omega t)}` at the origin.
//! An entry missing at every period (and heading) is zero: WAMIT omits negligible ones, the same
//! set at every period. An entry listed at some periods (headings) but missing at others is
//! refused with the file, the period and the missing entries: that is a truncated or edited file,
//! not an omission by WAMIT, and reading it as zero would change the model without a word. Only
//! single-body files (indices 1..6) are supported.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Complex, Matrix6, Vector6};

use crate::error::HydroError;

/// Constants that turn WAMIT's nondimensional values into SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dimensions {
    /// Water density (kg/m^3).
    pub rho: f64,
    /// Gravitational acceleration (m/s^2).
    pub g: f64,
    /// WAMIT length scale ULEN (m); HydroDyn's `WAMITULEN`.
    pub ulen: f64,
}

/// Frequency-dependent added mass and radiation damping, SI units, about the WAMIT body origin.
#[derive(Clone, Debug, PartialEq)]
pub struct RadiationData {
    /// Finite, positive wave frequencies (rad/s), strictly ascending.
    pub omega: Vec<f64>,
    /// Added mass `A(omega_k)` (kg, kg m, kg m^2); row = force DoF, column = motion DoF.
    pub added_mass: Vec<Matrix6<f64>>,
    /// Radiation damping `B(omega_k)` (N s/m, N s, N m s).
    pub damping: Vec<Matrix6<f64>>,
    /// Infinite-frequency added mass (`PER = 0` rows), if present.
    pub added_mass_inf: Option<Matrix6<f64>>,
    /// Zero-frequency added mass (`PER = -1` rows), if present.
    pub added_mass_zero: Option<Matrix6<f64>>,
}

/// Wave-excitation force and moment per unit wave amplitude, SI units (N/m, N m/m).
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitationData {
    /// Wave frequencies (rad/s), strictly ascending.
    pub omega: Vec<f64>,
    /// Wave headings (rad; direction of propagation from +x), strictly ascending.
    pub headings: Vec<f64>,
    /// `force[k][h]`: complex excitation vector at `omega[k]` and `headings[h]`.
    pub force: Vec<Vec<Vector6<Complex<f64>>>>,
}

impl ExcitationData {
    /// Excitation at every frequency for heading `beta` (rad), linearly interpolated between the
    /// two neighbouring headings of the table (no wrap-around).
    pub fn at_heading(&self, beta: f64) -> Result<Vec<Vector6<Complex<f64>>>, HydroError> {
        let h = &self.headings;
        let tol = 1e-9;
        if h.is_empty() || beta < h[0] - tol || beta > h[h.len() - 1] + tol {
            return Err(HydroError::invalid(
                "heading",
                format!(
                    "{beta} rad is outside the tabulated headings [{}, {}] rad",
                    h.first().unwrap_or(&0.0),
                    h.last().unwrap_or(&0.0)
                ),
            ));
        }
        if h.len() == 1 {
            return Ok(self.force.iter().map(|row| row[0]).collect());
        }
        let upper = h.partition_point(|&x| x < beta).clamp(1, h.len() - 1);
        let (lo, hi) = (upper - 1, upper);
        let s = ((beta - h[lo]) / (h[hi] - h[lo])).clamp(0.0, 1.0);
        Ok(self
            .force
            .iter()
            .map(|row| row[lo] * Complex::new(1.0 - s, 0.0) + row[hi] * Complex::new(s, 0.0))
            .collect())
    }
}

fn rotational(i: usize) -> i32 {
    i32::from(i >= 3)
}

fn read_text(path: &Path) -> Result<String, HydroError> {
    std::fs::read_to_string(path).map_err(|source| HydroError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Splits a line into numbers (Fortran `D` exponents accepted), or reports what was expected.
struct LineParser<'a> {
    path: &'a Path,
    line_no: usize,
    line: &'a str,
}

impl LineParser<'_> {
    fn error(&self, expected: &str) -> HydroError {
        HydroError::Parse {
            path: self.path.to_path_buf(),
            line: self.line_no,
            expected: expected.to_string(),
            found: self.line.trim().to_string(),
        }
    }
    fn numbers(&self, expected: &str) -> Result<Vec<f64>, HydroError> {
        self.line
            .split_whitespace()
            .map(|tok| {
                tok.replace(['D', 'd'], "E")
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
            })
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| self.error(expected))
    }
    fn dof_index(&self, value: f64, expected: &str) -> Result<usize, HydroError> {
        if value.fract() == 0.0 && (1.0..=6.0).contains(&value) {
            Ok(value as usize - 1)
        } else {
            Err(self.error(expected))
        }
    }
}

fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty())
}

/// Key that groups rows of the same period exactly as written.
fn period_key(per: f64) -> u64 {
    per.to_bits()
}

/// `(I, J)` pairs (1-based) of the bits set in `mask` (bit 6 i + j).
fn missing_pairs(mask: u64) -> String {
    (0..36)
        .filter(|b| mask & (1 << b) != 0)
        .map(|b| format!("({}, {})", b / 6 + 1, b % 6 + 1))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Reads a WAMIT `.1` file (added mass and damping).
pub fn read_wamit1(path: impl AsRef<Path>, dims: &Dimensions) -> Result<RadiationData, HydroError> {
    let path = path.as_ref();
    let text = read_text(path)?;
    const EXPECTED: &str =
        "`PER I J Abar Bbar` (5 numbers; 4 allowed for PER <= 0) with I, J in 1..6";
    let mut finite: BTreeMap<u64, (f64, Matrix6<f64>, Matrix6<f64>)> = BTreeMap::new();
    // per period: which (i, j) entries were listed (bit 6 i + j)
    let mut listed: BTreeMap<u64, (f64, u64)> = BTreeMap::new();
    let (mut zero, mut inf): (Option<Matrix6<f64>>, Option<Matrix6<f64>>) = (None, None);
    for (line_no, line) in data_lines(&text) {
        let p = LineParser {
            path,
            line_no,
            line,
        };
        let v = p.numbers(EXPECTED)?;
        if !(v.len() == 5 || (v.len() == 4 && v[0] <= 0.0)) {
            return Err(p.error(EXPECTED));
        }
        let (per, i, j) = (
            v[0],
            p.dof_index(v[1], EXPECTED)?,
            p.dof_index(v[2], EXPECTED)?,
        );
        let k = 3 + rotational(i) + rotational(j);
        let scale = dims.rho * dims.ulen.powi(k);
        if per == -1.0 {
            zero.get_or_insert_with(Matrix6::zeros)[(i, j)] = v[3] * scale;
        } else if per == 0.0 {
            inf.get_or_insert_with(Matrix6::zeros)[(i, j)] = v[3] * scale;
        } else if per > 0.0 {
            let omega = 2.0 * std::f64::consts::PI / per;
            let entry = finite.entry(period_key(per)).or_insert((
                omega,
                Matrix6::zeros(),
                Matrix6::zeros(),
            ));
            entry.1[(i, j)] = v[3] * scale;
            entry.2[(i, j)] = v[4] * scale * omega;
            listed.entry(period_key(per)).or_insert((per, 0)).1 |= 1 << (6 * i + j);
        } else {
            return Err(p.error(
                "a period PER > 0, or PER = -1 (zero frequency) or PER = 0 (infinite frequency)",
            ));
        }
    }
    if finite.is_empty() {
        return Err(HydroError::Content {
            path: path.to_path_buf(),
            reason: "no rows with a finite period".into(),
        });
    }
    let all = listed.values().fold(0u64, |acc, (_, m)| acc | m);
    if let Some((per, mask)) = listed.values().find(|(_, m)| *m != all) {
        return Err(HydroError::Content {
            path: path.to_path_buf(),
            reason: format!(
                "period {per} s lacks entries (I, J) {} that other periods list (a truncated file?)",
                missing_pairs(all & !mask)
            ),
        });
    }
    let mut rows: Vec<(f64, Matrix6<f64>, Matrix6<f64>)> = finite.into_values().collect();
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(RadiationData {
        omega: rows.iter().map(|r| r.0).collect(),
        added_mass: rows.iter().map(|r| r.1).collect(),
        damping: rows.iter().map(|r| r.2).collect(),
        added_mass_inf: inf,
        added_mass_zero: zero,
    })
}

/// Reads a WAMIT `.3` file (excitation per unit amplitude, columns `PER BETA I Mod Pha Re Im`).
/// Every period must list the same set of headings.
pub fn read_wamit3(
    path: impl AsRef<Path>,
    dims: &Dimensions,
) -> Result<ExcitationData, HydroError> {
    let path = path.as_ref();
    let text = read_text(path)?;
    const EXPECTED: &str = "`PER BETA I Mod Pha Re Im` (7 numbers, PER > 0, I in 1..6)";
    // period -> (omega, heading-deg bits -> (heading deg, vector))
    type Row = (f64, BTreeMap<u64, (f64, Vector6<Complex<f64>>)>);
    let mut table: BTreeMap<u64, Row> = BTreeMap::new();
    // per (period, heading): which DoFs were listed (bit i)
    let mut listed: BTreeMap<(u64, u64), (f64, f64, u8)> = BTreeMap::new();
    for (line_no, line) in data_lines(&text) {
        let p = LineParser {
            path,
            line_no,
            line,
        };
        let v = p.numbers(EXPECTED)?;
        if v.len() != 7 || v[0] <= 0.0 {
            return Err(p.error(EXPECTED));
        }
        let i = p.dof_index(v[2], EXPECTED)?;
        let scale = dims.rho * dims.g * dims.ulen.powi(2 + rotational(i));
        let omega = 2.0 * std::f64::consts::PI / v[0];
        let per_row = table
            .entry(period_key(v[0]))
            .or_insert((omega, BTreeMap::new()));
        let slot = per_row
            .1
            .entry(period_key(v[1]))
            .or_insert((v[1], Vector6::zeros()));
        slot.1[i] = Complex::new(v[5] * scale, v[6] * scale);
        listed
            .entry((period_key(v[0]), period_key(v[1])))
            .or_insert((v[0], v[1], 0))
            .2 |= 1 << i;
    }
    if table.is_empty() {
        return Err(HydroError::Content {
            path: path.to_path_buf(),
            reason: "no data rows".into(),
        });
    }
    let all = listed.values().fold(0u8, |acc, (_, _, m)| acc | m);
    if let Some((per, beta, mask)) = listed.values().find(|(_, _, m)| *m != all) {
        let missing: Vec<String> = (0..6)
            .filter(|i| (all & !mask) & (1 << i) != 0)
            .map(|i| (i + 1).to_string())
            .collect();
        return Err(HydroError::Content {
            path: path.to_path_buf(),
            reason: format!(
                "period {per} s, heading {beta} deg lacks DoF {} that other rows list (a truncated file?)",
                missing.join(", ")
            ),
        });
    }
    let mut rows: Vec<Row> = table.into_values().collect();
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut headings_deg: Vec<f64> = rows[0].1.values().map(|h| h.0).collect();
    headings_deg.sort_by(f64::total_cmp);
    let mut force = Vec::with_capacity(rows.len());
    for (omega, per_heading) in &rows {
        let mut hs: Vec<(f64, Vector6<Complex<f64>>)> = per_heading.values().copied().collect();
        hs.sort_by(|a, b| a.0.total_cmp(&b.0));
        if hs.len() != headings_deg.len() || hs.iter().zip(&headings_deg).any(|(a, b)| a.0 != *b) {
            return Err(HydroError::Content {
                path: path.to_path_buf(),
                reason: format!(
                    "omega = {omega:.6} rad/s does not list the same headings as the first period ({headings_deg:?} deg)"
                ),
            });
        }
        force.push(hs.into_iter().map(|h| h.1).collect());
    }
    Ok(ExcitationData {
        omega: rows.iter().map(|r| r.0).collect(),
        headings: headings_deg.iter().map(|d| d.to_radians()).collect(),
        force,
    })
}

/// Reads a WAMIT `.hst` file (hydrostatic restoring matrix, columns `I J Cbar`), SI units
/// (N/m, N/rad, N m/m, N m/rad). WAMIT/HydroDyn convention: buoyancy terms only, no body weight.
pub fn read_hst(path: impl AsRef<Path>, dims: &Dimensions) -> Result<Matrix6<f64>, HydroError> {
    let path = path.as_ref();
    let text = read_text(path)?;
    const EXPECTED: &str = "`I J Cbar` (3 numbers, I, J in 1..6)";
    let mut c = Matrix6::zeros();
    let mut any = false;
    for (line_no, line) in data_lines(&text) {
        let p = LineParser {
            path,
            line_no,
            line,
        };
        let v = p.numbers(EXPECTED)?;
        if v.len() != 3 {
            return Err(p.error(EXPECTED));
        }
        let (i, j) = (p.dof_index(v[0], EXPECTED)?, p.dof_index(v[1], EXPECTED)?);
        c[(i, j)] = v[2] * dims.rho * dims.g * dims.ulen.powi(2 + rotational(i) + rotational(j));
        any = true;
    }
    if !any {
        return Err(HydroError::Content {
            path: path.to_path_buf(),
            reason: "no data rows".into(),
        });
    }
    Ok(c)
}

/// The three WAMIT files of one body, read together (`root.1`, `root.3`, `root.hst`).
#[derive(Clone, Debug, PartialEq)]
pub struct WamitBody {
    pub radiation: RadiationData,
    pub excitation: ExcitationData,
    pub hydrostatic_stiffness: Matrix6<f64>,
}

/// Reads `root.1`, `root.3` and `root.hst` (HydroDyn's `PotFile` root name).
pub fn read_wamit_body(root: impl AsRef<Path>, dims: &Dimensions) -> Result<WamitBody, HydroError> {
    let root = root.as_ref();
    let with = |ext: &str| -> PathBuf {
        let mut s = root.as_os_str().to_owned();
        s.push(ext);
        PathBuf::from(s)
    };
    Ok(WamitBody {
        radiation: read_wamit1(with(".1"), dims)?,
        excitation: read_wamit3(with(".3"), dims)?,
        hydrostatic_stiffness: read_hst(with(".hst"), dims)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_tmp(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("fwt_hydro_wamit_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    const DIMS: Dimensions = Dimensions {
        rho: 1000.0,
        g: 10.0,
        ulen: 2.0,
    };

    #[test]
    fn scales_by_rho_omega_and_powers_of_ulen() {
        let p = write_tmp(
            "a.1",
            "-1 1 1 7.0\n0 1 1 5.0\n 6.283185307179586 1 1 2.0 3.0\n6.283185307179586 5 5 2.0 3.0\n6.283185307179586 1 5 1.0D0 1.0\n3.141592653589793 1 1 4.0 1.0\n3.141592653589793 5 5 0 0\n3.141592653589793 1 5 0 0\n",
        );
        let r = read_wamit1(&p, &DIMS).unwrap();
        assert_eq!(r.omega.len(), 2);
        assert!((r.omega[0] - 1.0).abs() < 1e-12 && (r.omega[1] - 2.0).abs() < 1e-12);
        // omega = 1: A11 = 2 rho L^3, B11 = 3 rho omega L^3, A55 = 2 rho L^5, A15 = rho L^4.
        assert_eq!(r.added_mass[0][(0, 0)], 2.0 * 1000.0 * 8.0);
        assert_eq!(r.damping[0][(0, 0)], 3.0 * 1000.0 * 8.0);
        assert_eq!(r.added_mass[0][(4, 4)], 2.0 * 1000.0 * 32.0);
        assert_eq!(r.added_mass[0][(0, 4)], 1000.0 * 16.0);
        // omega = 2: B11 = 1 * rho * 2 * L^3.
        assert_eq!(r.damping[1][(0, 0)], 1000.0 * 2.0 * 8.0);
        assert_eq!(r.added_mass_inf.unwrap()[(0, 0)], 5.0 * 8000.0);
        assert_eq!(r.added_mass_zero.unwrap()[(0, 0)], 7.0 * 8000.0);
    }

    #[test]
    fn malformed_lines_name_file_line_and_expectation() {
        let p = write_tmp("bad.1", "6.28 1 1 2.0 3.0\n\n6.28 1 7 2.0 3.0\n");
        let e = read_wamit1(&p, &DIMS).unwrap_err();
        match &e {
            HydroError::Parse { line, found, .. } => {
                assert_eq!(*line, 3);
                assert!(found.contains("1 7"));
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(e.to_string().contains("bad.1:3"), "{e}");
        let p = write_tmp("bad.hst", "1 1 abc\n");
        assert!(matches!(
            read_hst(&p, &DIMS),
            Err(HydroError::Parse { line: 1, .. })
        ));
        let p = write_tmp("bad.3", "10.0 0.0 1 1 0 1 0\n10.0 0.0 2 1 0 1\n");
        assert!(matches!(
            read_wamit3(&p, &DIMS),
            Err(HydroError::Parse { line: 2, .. })
        ));
        assert!(matches!(
            read_hst("/nonexistent/x.hst", &DIMS),
            Err(HydroError::Io { .. })
        ));
    }

    #[test]
    fn excitation_is_complex_scaled_and_interpolated_in_heading() {
        let p = write_tmp(
            "a.3",
            "6.283185307179586 0 1 1 0 1.0 2.0\n6.283185307179586 90 5 1 0 0.0 4.0\n6.283185307179586 0 5 1 0 0.0 2.0\n6.283185307179586 90 1 1 0 3.0 0.0\n",
        );
        let x = read_wamit3(&p, &DIMS).unwrap();
        assert_eq!(x.headings.len(), 2);
        let f = x.at_heading(45f64.to_radians()).unwrap();
        let s2 = 1000.0 * 10.0 * 4.0;
        let s3 = 1000.0 * 10.0 * 8.0;
        assert!((f[0][0] - Complex::new(2.0 * s2, 1.0 * s2)).norm() < 1e-9);
        assert!((f[0][4] - Complex::new(0.0, 3.0 * s3)).norm() < 1e-9);
        assert!(x.at_heading(2.0).is_err());
        let p = write_tmp(
            "ragged.3",
            "10 0 1 1 0 1 0\n10 90 1 1 0 1 0\n5 0 1 1 0 1 0\n",
        );
        assert!(matches!(
            read_wamit3(&p, &DIMS),
            Err(HydroError::Content { .. })
        ));
    }

    // Issue 19: an entry listed at some periods but not at others (a truncated file) was read as
    // zero without a word; an entry missing at every period is WAMIT's omission and stays zero.
    #[test]
    fn entries_missing_at_some_periods_are_refused_naming_them() {
        let p = write_tmp(
            "partial.1",
            "6.28 1 1 2.0 3.0\n6.28 3 5 1.0 1.0\n3.14 1 1 4.0 1.0\n",
        );
        let e = read_wamit1(&p, &DIMS).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, HydroError::Content { .. }), "{msg}");
        assert!(
            msg.contains("partial.1") && msg.contains("3.14") && msg.contains("(3, 5)"),
            "{msg}"
        );
        let p = write_tmp("omitted.1", "6.28 1 1 2.0 3.0\n3.14 1 1 4.0 1.0\n");
        let r = read_wamit1(&p, &DIMS).unwrap();
        assert_eq!(r.added_mass[1][(2, 4)], 0.0);
        let p = write_tmp(
            "partial.3",
            "10 0 1 1 0 1 0\n10 0 3 1 0 1 0\n5 0 1 1 0 1 0\n",
        );
        let msg = read_wamit3(&p, &DIMS).unwrap_err().to_string();
        assert!(
            msg.contains("partial.3") && msg.contains("period 5") && msg.contains("DoF 3"),
            "{msg}"
        );
    }

    // Issue 19: a NaN (or inf) anywhere in a row is refused with the file and line.
    #[test]
    fn non_finite_numbers_are_refused_with_file_and_line() {
        let p = write_tmp("nan.3", "10 0 1 1 0 1 0\n10 0 2 NaN 0 1 0\n");
        let msg = read_wamit3(&p, &DIMS).unwrap_err().to_string();
        assert!(msg.contains("nan.3:2"), "{msg}");
        let p = write_tmp("inf.1", "6.28 1 1 inf 3.0\n");
        let msg = read_wamit1(&p, &DIMS).unwrap_err().to_string();
        assert!(msg.contains("inf.1:1"), "{msg}");
    }
}
