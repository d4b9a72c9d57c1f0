//! HydroDyn's state-space model files, so that models identified here run in OpenFAST and models
//! from OpenFAST's tools run here.
//!
//! # Radiation, `<root>.ss` (HydroDyn `RdtnMod = 2`, module SS_Radiation)
//!
//! ```text
//! line 1            title (free text)
//! line 2            6·NBody integers: 1 if the DOF is in the model, 0 otherwise
//! line 3            N, the number of states (first token)
//! line 4            6·NBody integers: states per DOF (must sum to N)
//! N lines           A, one row per line (N values)
//! N lines           B, one row per line (6·NBody values)
//! 6·NBody lines     C, one row per line (N values)
//! ```
//!
//! HydroDyn adds the output `C x` to the platform loads as it is, so the file's model maps the
//! platform velocities (m/s, rad/s) to the radiation force **acting on the body** (N, N m),
//! −Fr in the sign of thesis Eq. 2.2. [`StateSpace`] radiation models in this crate carry +Fr (the
//! fluid-memory term of Kr(iω) = B(ω) + iω[A(ω) − A∞], Eq. 2.4), so [`read_ss`] and [`write_ss`]
//! flip the sign of C. When HydroDyn runs with some platform DOFs disabled it keeps only the
//! states listed for the enabled DOFs (line 4); a direct-MIMO model shares its states among all
//! DOFs, so its file should be used with all six platform DOFs enabled ([`write_ss`] spreads the
//! count evenly over the DOFs only to satisfy the format).
//!
//! # Excitation, `<root>.ssexctn` (HydroDyn `ExctnMod = 2`, module SS_Excitation)
//!
//! ```text
//! line 1            title (free text)
//! line 2            wave direction (deg), must equal HydroDyn's WaveDir
//! line 3            tc, time offset (s): the model is driven by the wave elevation at t + tc
//! line 4            N, the number of states
//! line 5            6·NBody integers: states per DOF
//! N lines           A, one row per line
//! N lines           B, one value per line (single input: wave elevation at the origin, m)
//! 6·NBody lines     C, one row per line (outputs in N/m·m = N, N m)
//! ```
//!
//! The excitation output is the force on the body in both conventions; no sign change.
//!
//! Scalars may be followed by a comment on the same line (HydroDyn reads the first token).
//! Fortran `D` exponents are accepted. Numbers are written as `%23.15E` so a round trip loses
//! nothing beyond the 16th significant digit.

use crate::error::{IdentError, Result};
use crate::statespace::StateSpace;
use faer::Mat;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A HydroDyn `.ssexctn` model and the wave direction it was made for.
#[derive(Clone, Debug)]
pub struct SsExcitation {
    /// Wave elevation at the origin (m) → excitation forces (N, N m); `time_advance` = tc.
    pub model: StateSpace,
    /// Direction of wave propagation (rad, from +x towards +y). Stored in degrees in the file.
    pub wave_direction: f64,
}

/// Reads a HydroDyn radiation `.ss` file. The returned model maps velocities to +Fr (see the
/// module documentation): the force on the body is −y.
pub fn read_ss(path: impl AsRef<Path>) -> Result<StateSpace> {
    let path = path.as_ref();
    let mut r = LineReader::open(path)?;
    r.next_line("a title line")?;
    let enabled = r.int_row_any("the enabled-DOF flags (6 integers per body)")?;
    if enabled.is_empty() || !enabled.len().is_multiple_of(6) {
        return Err(r.error(
            "6·NBody enabled-DOF flags (0 or 1)",
            &format!("{} integers", enabled.len()),
        ));
    }
    let ndof = enabled.len();
    let n = r.count("the number of states")?;
    let spdof = r.int_row(ndof, "the number of states per DOF")?;
    check_states_per_dof(&r, &spdof, n)?;
    let a = r.matrix(n, n, "a row of A")?;
    let b = r.matrix(n, ndof, "a row of B")?;
    let c = r.matrix(ndof, n, "a row of C")?;
    r.expect_end()?;
    let mut c_fr = c;
    negate(&mut c_fr);
    StateSpace::strictly_proper(a, b, c_fr)
        .and_then(|m| m.with_names(dof_names(ndof, "Vel"), dof_names(ndof, "F")))
}

/// Writes a radiation model (velocities → +Fr, 6·NBody inputs and outputs, D = 0) as a HydroDyn
/// `.ss` file; C is written with the opposite sign (force on the body), see the module docs.
pub fn write_ss(path: impl AsRef<Path>, model: &StateSpace, title: &str) -> Result<()> {
    let path = path.as_ref();
    let ndof = model.n_inputs();
    if ndof == 0 || !ndof.is_multiple_of(6) || model.n_outputs() != ndof {
        return Err(IdentError::Dimension(format!(
            "a HydroDyn radiation model needs 6·NBody inputs and outputs, this one is {}x{}",
            model.n_outputs(),
            ndof
        )));
    }
    check_no_feedthrough(model, "a .ss radiation file")?;
    if model.time_advance != 0.0 {
        return Err(IdentError::InvalidInput(
            "a radiation model must be causal (time advance 0)".into(),
        ));
    }
    let n = model.n_states();
    let mut s = String::new();
    writeln!(s, "{}", one_line(title)).unwrap();
    writeln!(s, "{}   enabled DOFs", vec!["1"; ndof].join(" ")).unwrap();
    writeln!(s, "{n}   number of states").unwrap();
    writeln!(s, "{}   states per DOF", ints(&spread(n, ndof))).unwrap();
    write_matrix(&mut s, &model.a, 1.0);
    write_matrix(&mut s, &model.b, 1.0);
    write_matrix(&mut s, &model.c, -1.0);
    write_file(path, &s)
}

/// Reads a HydroDyn excitation `.ssexctn` file.
pub fn read_ssexctn(path: impl AsRef<Path>) -> Result<SsExcitation> {
    let path = path.as_ref();
    let mut r = LineReader::open(path)?;
    r.next_line("a title line")?;
    let wave_dir_deg = r.scalar("the wave direction (deg)")?;
    let tc = r.scalar("the time offset tc (s)")?;
    let n = r.count("the number of states")?;
    let spdof = r.int_row_any("the number of states per DOF (6 integers per body)")?;
    if spdof.is_empty() || !spdof.len().is_multiple_of(6) {
        return Err(r.error(
            "6·NBody states-per-DOF integers",
            &format!("{} integers", spdof.len()),
        ));
    }
    let ndof = spdof.len();
    check_states_per_dof(&r, &spdof, n)?;
    let a = r.matrix(n, n, "a row of A")?;
    let b = r.matrix(n, 1, "one entry of B")?;
    let c = r.matrix(ndof, n, "a row of C")?;
    r.expect_end()?;
    let model = StateSpace::strictly_proper(a, b, c)?
        .with_time_advance(tc)
        .with_names(vec!["WaveElev0".into()], dof_names(ndof, "F"))?;
    Ok(SsExcitation {
        model,
        wave_direction: wave_dir_deg.to_radians(),
    })
}

/// Writes an excitation model (1 input = wave elevation at the origin, 6·NBody outputs, D = 0,
/// `time_advance` = tc) as a HydroDyn `.ssexctn` file. `wave_direction` in rad.
pub fn write_ssexctn(
    path: impl AsRef<Path>,
    model: &StateSpace,
    wave_direction: f64,
    title: &str,
) -> Result<()> {
    let path = path.as_ref();
    let ndof = model.n_outputs();
    if model.n_inputs() != 1 || ndof == 0 || !ndof.is_multiple_of(6) {
        return Err(IdentError::Dimension(format!(
            "a HydroDyn excitation model needs 1 input and 6·NBody outputs, this one is {}x{}",
            ndof,
            model.n_inputs()
        )));
    }
    check_no_feedthrough(model, "a .ssexctn excitation file")?;
    let n = model.n_states();
    let mut s = String::new();
    writeln!(s, "{}", one_line(title)).unwrap();
    writeln!(
        s,
        "{}   wave direction (deg)",
        fmt_e(wave_direction.to_degrees())
    )
    .unwrap();
    writeln!(s, "{}   time offset tc (s)", fmt_e(model.time_advance)).unwrap();
    writeln!(s, "{n}   number of states").unwrap();
    writeln!(s, "{}   states per DOF", ints(&spread(n, ndof))).unwrap();
    write_matrix(&mut s, &model.a, 1.0);
    write_matrix(&mut s, &model.b, 1.0);
    write_matrix(&mut s, &model.c, 1.0);
    write_file(path, &s)
}

fn check_no_feedthrough(model: &StateSpace, what: &str) -> Result<()> {
    let dmax = (0..model.d.ncols())
        .flat_map(|j| (0..model.d.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| model.d[(i, j)].abs())
        .fold(0.0, f64::max);
    if dmax != 0.0 {
        return Err(IdentError::InvalidInput(format!(
            "{what} cannot hold a feed-through matrix D (max |D| = {dmax:e}); identify a strictly proper model"
        )));
    }
    Ok(())
}

fn check_states_per_dof(r: &LineReader, spdof: &[i64], n: usize) -> Result<()> {
    let sum = spdof.iter().try_fold(0i64, |acc, &k| acc.checked_add(k));
    if spdof.iter().any(|&k| k < 0) || sum != i64::try_from(n).ok() {
        return Err(r.error(
            &format!("non-negative states per DOF summing to the number of states ({n})"),
            &ints_i64(spdof),
        ));
    }
    Ok(())
}

/// DOF names for one or more bodies: surge..yaw with a body suffix when NBody > 1.
fn dof_names(ndof: usize, prefix: &str) -> Vec<String> {
    const DOF: [&str; 6] = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"];
    (0..ndof)
        .map(|k| {
            if ndof == 6 {
                format!("{prefix}{}", DOF[k])
            } else {
                format!("B{}{prefix}{}", k / 6 + 1, DOF[k % 6])
            }
        })
        .collect()
}

/// `n` states spread as evenly as possible over `k` slots (the format needs a per-DOF count).
fn spread(n: usize, k: usize) -> Vec<usize> {
    (0..k).map(|i| n / k + usize::from(i < n % k)).collect()
}

fn ints(v: &[usize]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}
fn ints_i64(v: &[i64]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

fn one_line(title: &str) -> String {
    let t = title.replace(['\n', '\r'], " ");
    if t.trim().is_empty() {
        "fwt-ident state-space model".into()
    } else {
        t
    }
}

fn negate(m: &mut Mat<f64>) {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            m[(i, j)] = -m[(i, j)];
        }
    }
}

fn write_matrix(s: &mut String, m: &Mat<f64>, sign: f64) {
    for i in 0..m.nrows() {
        let row: Vec<String> = (0..m.ncols()).map(|j| fmt_e(sign * m[(i, j)])).collect();
        s.push_str(&row.join(" "));
        s.push('\n');
    }
}

/// Fortran-style `%23.15E` with a signed, at-least-two-digit exponent (e.g. `-1.234500000000000E+05`).
pub(crate) fn fmt_e(x: f64) -> String {
    let s = format!("{:.15E}", if x == 0.0 { 0.0 } else { x });
    let (mant, exp) = s.split_once('E').unwrap_or((&s, "0"));
    let e: i32 = exp.parse().unwrap_or(0);
    let sign = if e < 0 { '-' } else { '+' };
    format!("{:>23}", format!("{mant}E{sign}{:02}", e.abs()))
}

fn write_file(path: &Path, s: &str) -> Result<()> {
    std::fs::write(path, s).map_err(|source| IdentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Line-oriented reader with 1-based line numbers for error messages.
struct LineReader {
    path: PathBuf,
    lines: Vec<String>,
    next: usize,
}

impl LineReader {
    fn open(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| IdentError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            lines: text.lines().map(str::to_owned).collect(),
            next: 0,
        })
    }

    fn error(&self, expected: &str, found: &str) -> IdentError {
        IdentError::Parse {
            path: self.path.clone(),
            line: self.next.max(1),
            expected: expected.to_owned(),
            found: found.chars().take(120).collect(),
        }
    }

    fn next_line(&mut self, expected: &str) -> Result<String> {
        if self.next >= self.lines.len() {
            self.next += 1;
            return Err(self.error(expected, "end of file"));
        }
        self.next += 1;
        Ok(self.lines[self.next - 1].clone())
    }

    fn tokens(line: &str) -> Vec<String> {
        line.split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .map(str::to_owned)
            .collect()
    }

    fn scalar(&mut self, expected: &str) -> Result<f64> {
        let line = self.next_line(expected)?;
        let tok = Self::tokens(&line);
        tok.first()
            .and_then(|t| parse_f64(t))
            .ok_or_else(|| self.error(expected, &line))
    }

    fn count(&mut self, expected: &str) -> Result<usize> {
        let line = self.next_line(expected)?;
        let tok = Self::tokens(&line);
        tok.first()
            .and_then(|t| t.parse::<usize>().ok())
            .ok_or_else(|| self.error(expected, &line))
    }

    /// The leading integer tokens of the next line (a trailing comment ends the list).
    fn int_row_any(&mut self, expected: &str) -> Result<Vec<i64>> {
        let line = self.next_line(expected)?;
        let v: Vec<i64> = Self::tokens(&line)
            .iter()
            .map_while(|t| t.parse::<i64>().ok())
            .collect();
        if v.is_empty() {
            return Err(self.error(expected, &line));
        }
        Ok(v)
    }

    fn int_row(&mut self, k: usize, expected: &str) -> Result<Vec<i64>> {
        let line = self.next_line(expected)?;
        let v: Vec<i64> = Self::tokens(&line)
            .iter()
            .take(k)
            .map_while(|t| t.parse::<i64>().ok())
            .collect();
        if v.len() != k {
            return Err(self.error(&format!("{expected} ({k} integers)"), &line));
        }
        Ok(v)
    }

    /// A `rows` x `cols` matrix, one row per line. The sizes come from the file: the numbers are
    /// read first and the matrix allocated only once they are all there, so an absurd size in the
    /// header is an error (end of file, short row), never an allocation of that size.
    fn matrix(&mut self, rows: usize, cols: usize, expected: &str) -> Result<Mat<f64>> {
        let mut values = Vec::new();
        for _ in 0..rows {
            let line = self.next_line(expected)?;
            let tok = Self::tokens(&line);
            if tok.len() < cols {
                return Err(self.error(&format!("{expected} ({cols} numbers)"), &line));
            }
            for t in tok.iter().take(cols) {
                values.push(
                    parse_f64(t).ok_or_else(|| self.error(&format!("{expected} (a number)"), t))?,
                );
            }
        }
        Ok(Mat::from_fn(rows, cols, |i, j| values[i * cols + j]))
    }

    fn expect_end(&mut self) -> Result<()> {
        while self.next < self.lines.len() {
            self.next += 1;
            let line = &self.lines[self.next - 1];
            if !line.trim().is_empty() {
                return Err(self.error("the end of the file (all matrices read)", line));
            }
        }
        Ok(())
    }
}

fn parse_f64(t: &str) -> Option<f64> {
    let v: f64 = t.replace(['D', 'd'], "E").parse().ok()?;
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Issue 19: the number of states is taken from the file; A (n x n) was allocated before the
    // rows were read, so a claimed 10^12 states aborted the process. Now: an error naming the line.
    #[test]
    fn an_absurd_state_count_is_an_error_not_an_allocation() {
        let dir = std::env::temp_dir().join(format!("fwt_ident_ss_huge_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("huge.ss");
        std::fs::write(
            &p,
            "title\n1 1 1 1 1 1\n1000000000000\n1000000000000 0 0 0 0 0\n-1.0\n",
        )
        .unwrap();
        let e = read_ss(&p).unwrap_err().to_string();
        assert!(e.contains("huge.ss"), "{e}");
        // per-DOF counts whose sum overflows i64
        std::fs::write(
            &p,
            "title\n1 1 1 1 1 1\n3\n9223372036854775807 9223372036854775807 0 0 0 0\n",
        )
        .unwrap();
        assert!(read_ss(&p).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }

    fn sample_model(nin: usize, nout: usize, n: usize) -> StateSpace {
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                -0.3 - 0.1 * i as f64
            } else {
                0.05 * (i as f64 - j as f64)
            }
        });
        let b = Mat::<f64>::from_fn(n, nin, |i, j| 1.0e3 * ((i + 2 * j) as f64).sin());
        let c = Mat::<f64>::from_fn(nout, n, |i, j| -2.5e-2 * ((3 * i + j) as f64).cos() + 1e-7);
        StateSpace::strictly_proper(a, b, c).unwrap()
    }

    fn max_abs_diff(x: &Mat<f64>, y: &Mat<f64>) -> f64 {
        let mut d = 0.0f64;
        for j in 0..x.ncols() {
            for i in 0..x.nrows() {
                d = d.max((x[(i, j)] - y[(i, j)]).abs() / x[(i, j)].abs().max(1e-300));
            }
        }
        d
    }

    #[test]
    fn ss_round_trip_preserves_matrices_and_flips_sign_in_file() {
        let dir = std::env::temp_dir().join(format!("fwt_ident_ss_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("m.ss");
        let m = sample_model(6, 6, 7);
        write_ss(&p, &m, "test").unwrap();
        let back = read_ss(&p).unwrap();
        assert!(max_abs_diff(&m.a, &back.a) < 1e-15);
        assert!(max_abs_diff(&m.b, &back.b) < 1e-15);
        assert!(max_abs_diff(&m.c, &back.c) < 1e-15);
        // The file holds the force on the body: its C rows are the negated +Fr rows.
        let text = std::fs::read_to_string(&p).unwrap();
        let c_line = text.lines().nth(4 + 7 + 7).unwrap();
        let first: f64 = c_line.split_whitespace().next().unwrap().parse().unwrap();
        assert!((first + m.c[(0, 0)]).abs() < 1e-15 * m.c[(0, 0)].abs());
        assert_eq!(
            text.lines()
                .nth(3)
                .unwrap()
                .split_whitespace()
                .take(6)
                .map(|t| t.parse::<usize>().unwrap())
                .sum::<usize>(),
            7
        );
    }

    #[test]
    fn ssexctn_round_trip_keeps_tc_and_direction() {
        let dir = std::env::temp_dir().join(format!("fwt_ident_ssx_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("m.ssexctn");
        let m = sample_model(1, 6, 5).with_time_advance(12.0);
        write_ssexctn(&p, &m, 30f64.to_radians(), "exc").unwrap();
        let back = read_ssexctn(&p).unwrap();
        assert_eq!(back.model.time_advance, 12.0);
        assert!((back.wave_direction - 30f64.to_radians()).abs() < 1e-14);
        assert!(max_abs_diff(&m.c, &back.model.c) < 1e-15);
        assert!(max_abs_diff(&m.b, &back.model.b) < 1e-15);
    }

    #[test]
    fn malformed_ss_names_file_and_line() {
        let dir = std::env::temp_dir().join(format!("fwt_ident_bad_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bad.ss");
        // Header declares 2 states but spdof sums to 3.
        std::fs::write(&p, "t\n1 1 1 1 1 1\n2\n1 1 1 0 0 0\n").unwrap();
        let e = read_ss(&p).unwrap_err().to_string();
        assert!(e.contains("bad.ss") && e.contains("line 4"), "{e}");
        // A row of A with a missing number.
        std::fs::write(&p, "t\n1 1 1 1 1 1\n1\n1 0 0 0 0 0\n\n").unwrap();
        let e = read_ss(&p).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("row of A"), "{e}");
    }

    #[test]
    fn fortran_d_exponent_and_trailing_comment_are_read() {
        let dir = std::env::temp_dir().join(format!("fwt_ident_d_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("d.ss");
        let mut s = String::from("title\n1 1 1 1 1 1   dofs\n1  states\n1 0 0 0 0 0\n-2.5D-01\n");
        s.push_str("1.0 0 0 0 0 0\n");
        for i in 0..6 {
            s.push_str(&format!("{}\n", if i == 2 { "3.0E+00" } else { "0" }));
        }
        std::fs::write(&p, s).unwrap();
        let m = read_ss(&p).unwrap();
        assert_eq!(m.a[(0, 0)], -0.25);
        assert_eq!(m.c[(2, 0)], -3.0);
    }
}
