//! OpenFAST text output (`.out`), laid out like OpenFAST's own files: a blank line, a generator
//! line, a "linked with" line, a blank line, a description, a blank line, the channel names,
//! the units in parentheses, then one tab-delimited row per output time with `Time` as `F10.4`
//! and every other value as `ES15.7E2`.

use std::fmt::Write as _;
use std::path::Path;

use super::text_file::TextRowFile;
use super::{ChannelInfo, OutputError, OutputSink};

/// The free-text part of the `.out` header.
#[derive(Clone, Debug, Default)]
pub struct OutHeader {
    /// Written as `Description from the case file: <description>`.
    pub description: String,
    /// Replaces the generated `Predictions were generated on <date> at <time> UTC using fwt-sim
    /// <version>` line; set it to get byte-reproducible files.
    pub generator_line: Option<String>,
}

impl OutHeader {
    pub fn new(description: impl Into<String>) -> Self {
        Self {
            description: description.into(),
            generator_line: None,
        }
    }
}

/// Formats `value` like Fortran `ES15.7E2`: one digit before the point, seven after, a signed
/// two-digit exponent, right-aligned in 15 characters (`  1.2345678E+00`, ` -4.0000000E-03`).
///
/// Where Fortran would print asterisks (exponent beyond ±99) a three-digit exponent is written
/// instead, so that no value is lost; NaN and infinities are written as `NaN`, `Infinity`,
/// `-Infinity`, right-aligned, as gfortran does.
pub fn format_es15_7e2(value: f64) -> String {
    let mut s = String::with_capacity(16);
    push_es15_7e2(&mut s, value);
    s
}

/// `10^k` for `k = 0 ..= 22`, all exact in f64 (the same values `10f64.powi(k)` gives).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `round(a / 10^e * 1e7)`, the eight significant digits of `a` for exponent `e`.
fn scaled_mantissa(a: f64, e: i32) -> u64 {
    let shift = 7 - e;
    let m = if shift >= 0 {
        if shift <= 22 {
            a * POW10[shift as usize]
        } else {
            a * 1e22 * 10f64.powi(shift - 22)
        }
    } else if -shift <= 22 {
        a / POW10[(-shift) as usize]
    } else {
        a / 1e22 / 10f64.powi(-shift - 22)
    };
    m.round() as u64
}

fn push_es15_7e2(out: &mut String, value: f64) {
    if !value.is_finite() {
        let text = if value.is_nan() {
            "NaN"
        } else if value > 0.0 {
            "Infinity"
        } else {
            "-Infinity"
        };
        let _ = write!(out, "{text:>15}");
        return;
    }
    // Eight significant digits by integer arithmetic: `{:.7E}` (exact decimal expansion) cost
    // most of a run's output time. The scaled mantissa carries a relative error of a few ulp, far
    // below the half unit of the eighth digit, so the rounding agrees with exact rounding except
    // for values within ~1e-16 of a tie.
    let start = out.len();
    if value < 0.0 || (value == 0.0 && value.is_sign_negative()) {
        out.push('-');
    }
    let a = value.abs();
    let (digits, exponent) = if a == 0.0 {
        (0u64, 0i32)
    } else {
        // The decimal exponent from the binary one (at most one below floor(log10 a); a
        // `log10` per value was a third of the formatting), then the one exponent with
        // 1e7 <= n < 1e8, which is what exact rounding gives.
        let mut e = if a >= f64::MIN_POSITIVE {
            let binary = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
            (f64::from(binary) * std::f64::consts::LOG10_2).floor() as i32
        } else {
            a.log10().floor() as i32
        };
        let mut n = scaled_mantissa(a, e);
        while n >= 100_000_000 {
            e += 1;
            n = scaled_mantissa(a, e);
        }
        while n < 10_000_000 {
            e -= 1;
            n = scaled_mantissa(a, e);
        }
        (n, e)
    };
    let lead = (digits / 10_000_000) as u8;
    out.push((b'0' + lead) as char);
    out.push('.');
    let mut rest = digits % 10_000_000;
    let mut frac = [b'0'; 7];
    for k in (0..7).rev() {
        frac[k] = b'0' + (rest % 10) as u8;
        rest /= 10;
    }
    out.push_str(std::str::from_utf8(&frac).expect("ASCII digits"));
    out.push('E');
    out.push(if exponent < 0 { '-' } else { '+' });
    let _ = write!(out, "{:02}", exponent.unsigned_abs());
    let width = out.len() - start;
    if width < 15 {
        out.insert_str(start, &"               "[..15 - width]);
    }
}

/// Formats a time like Fortran `F10.4` (`    0.0500`), OpenFAST's default time format.
pub fn format_time_f10_4(time: f64) -> String {
    format!("{time:10.4}")
}

/// Writes an OpenFAST text output, flushing to the operating system after every row (or every
/// [`OpenFastOutWriter::with_flush_interval`] rows), so a run that stops early keeps its rows.
pub struct OpenFastOutWriter {
    header: OutHeader,
    out: TextRowFile,
}

impl OpenFastOutWriter {
    /// Creates (truncates) the file. Its parent folder must exist.
    pub fn create(path: impl AsRef<Path>, header: OutHeader) -> Result<Self, OutputError> {
        Ok(Self {
            header,
            out: TextRowFile::create(path.as_ref())?,
        })
    }

    /// Flushes only every `rows` rows (at least 1). A crash then loses up to `rows - 1` rows and
    /// may leave a partial last line (the 8 KiB buffer also empties itself when full), which
    /// [`read_openfast_out`](super::read_openfast_out) reports as an error at that line.
    pub fn with_flush_interval(mut self, rows: usize) -> Self {
        self.out.set_flush_interval(rows);
        self
    }

    pub fn path(&self) -> &Path {
        self.out.path()
    }
}

impl OutputSink for OpenFastOutWriter {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError> {
        self.out.check_begin()?;
        for c in channels {
            if c.name.is_empty() || c.name.contains(char::is_whitespace) {
                return Err(OutputError::Channels {
                    path: self.out.path().to_owned(),
                    message: format!("channel name {:?} is empty or contains white space", c.name),
                });
            }
            if c.unit.contains(['\t', '\n', '(', ')']) {
                return Err(OutputError::Channels {
                    path: self.out.path().to_owned(),
                    message: format!(
                        "unit {:?} of {} contains a tab, newline or parenthesis",
                        c.unit, c.name
                    ),
                });
            }
        }
        let [generator, linked, description] = header_lines(&self.header, channels);
        self.out.line = format!("\n{generator}\n{linked}\n\n{description}\n");
        self.out.end_line()?;

        self.out.line.push_str("Time");
        for c in channels {
            self.out.line.push('\t');
            self.out.line.push_str(&c.name);
        }
        self.out.end_line()?;
        self.out.line.push_str("(s)");
        for c in channels {
            let _ = write!(self.out.line, "\t({})", c.unit);
        }
        self.out.end_line()?;
        self.out.end_header(channels.len())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        self.out.check_row(values)?;
        let line = &mut self.out.line;
        let _ = write!(line, "{time:10.4}");
        for &v in values {
            line.push('\t');
            push_es15_7e2(line, v);
        }
        self.out.end_row()
    }

    fn finish(&mut self) -> Result<(), OutputError> {
        self.out.finish()
    }
}

/// The three free-text header lines OpenFAST writes (generator, "linked with" and description),
/// shared with the binary writer, whose one-line description joins them as OpenFAST does.
pub(super) fn header_lines(header: &OutHeader, channels: &[ChannelInfo]) -> [String; 3] {
    let generator = header
        .generator_line
        .clone()
        .unwrap_or_else(default_generator_line);
    let mut groups: Vec<&str> = Vec::new();
    for c in channels {
        if !groups.contains(&c.group.as_str()) {
            groups.push(&c.group);
        }
    }
    [
        generator,
        format!(" linked with  {}", groups.join("; ")),
        format!(
            "Description from the case file: {}",
            header.description.replace('\n', " ")
        ),
    ]
}

fn default_generator_line() -> String {
    let (date, time) = utc_now_openfast_style();
    format!(
        "Predictions were generated on {date} at {time} UTC using fwt-sim {}",
        env!("CARGO_PKG_VERSION")
    )
}

/// Today's date as `14-Dec-2026` and the time as `07:16:46`, in UTC (no time-zone database).
fn utc_now_openfast_style() -> (String, String) {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let days = secs.div_euclid(86_400);
    let sod = secs.rem_euclid(86_400);
    let (y, m, d) = civil_from_days(days);
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    (
        format!("{d:02}-{}-{y}", MONTHS[(m - 1) as usize]),
        format!("{:02}:{:02}:{:02}", sod / 3600, (sod % 3600) / 60, sod % 60),
    )
}

/// Proleptic Gregorian (year, month, day) of a day count since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::read_openfast_out;
    use crate::output::test_support::scratch_dir;

    #[test]
    fn es15_7e2_matches_fields_of_the_openfast_reference_file() {
        // Fields copied from free_decay_pitch4.out (OpenFAST, gfortran ES15.7E2).
        assert_eq!(format_es15_7e2(1.0), "  1.0000000E+00");
        assert_eq!(format_es15_7e2(-0.127), " -1.2700000E-01");
        assert_eq!(format_es15_7e2(62_225_768.0), "  6.2225768E+07");
        assert_eq!(format_es15_7e2(2.3047113e-13), "  2.3047113E-13");
        assert_eq!(format_es15_7e2(-0.0), " -0.0000000E+00");
        assert_eq!(format_es15_7e2(0.0), "  0.0000000E+00");
        assert_eq!(format_time_f10_4(0.05), "    0.0500");
        assert_eq!(format_time_f10_4(199.95), "  199.9500");
    }

    #[test]
    fn es15_7e2_rounds_to_eight_significant_digits_and_keeps_extreme_exponents() {
        assert_eq!(format_es15_7e2(9.99999999), "  1.0000000E+01");
        assert_eq!(format_es15_7e2(1.234567849e5), "  1.2345678E+05");
        assert_eq!(format_es15_7e2(-1.5e-120), "-1.5000000E-120");
        assert_eq!(format_es15_7e2(f64::NAN), "            NaN");
        assert_eq!(format_es15_7e2(f64::NEG_INFINITY), "      -Infinity");
    }

    #[test]
    fn es15_7e2_agrees_with_exact_decimal_rounding_over_all_magnitudes() {
        // Rust's `{:.7E}` rounds the exact binary value (round half to even); the integer
        // formatter may differ only within ~1e-16 of a tie, which random values never hit.
        let exact = |v: f64| {
            let t = format!("{v:.7E}");
            let (m, e) = t.split_once('E').unwrap();
            let e: i32 = e.parse().unwrap();
            let sign = if e < 0 { '-' } else { '+' };
            let s = format!("{m}E{sign}{:02}", e.unsigned_abs());
            format!("{s:>15}")
        };
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..200_000 {
            let mantissa = (next() >> 11) as f64 / (1u64 << 53) as f64 + 0.5;
            let exponent = (next() % 600) as i32 - 300;
            let sign = if next() % 2 == 0 { 1.0 } else { -1.0 };
            let v = sign * mantissa * 10f64.powi(exponent);
            assert_eq!(format_es15_7e2(v), exact(v), "{v:e}");
        }
        // powers of ten and their neighbours, where the exponent estimate is off by one, and
        // values that round up to the next power (not ties: within ~1e-16 of a tie the scaled
        // mantissa's few ulp of error may round the other way, as documented above)
        for k in -300..300 {
            let p = 10f64.powi(k);
            for v in [
                p,
                p.next_up(),
                p.next_down(),
                9.999999951 * p,
                9.999999949 * p,
            ] {
                assert_eq!(format_es15_7e2(v), exact(v), "{v:e}");
            }
        }
    }

    #[test]
    fn rewriting_the_openfast_reference_reproduces_its_lines_byte_for_byte() {
        let Some(reference) =
            fwt_core::testdata::reference_file("openfast/free_decay_pitch4/free_decay_pitch4.out")
        else {
            return;
        };
        let original = std::fs::read_to_string(&reference).unwrap();
        let parsed = read_openfast_out(&reference).unwrap();
        let channels: Vec<ChannelInfo> = parsed.names[1..]
            .iter()
            .zip(&parsed.units[1..])
            .map(|(n, u)| ChannelInfo::new(n.as_str(), u.as_str(), "openfast"))
            .collect();
        let dir = scratch_dir("out-rewrite");
        let path = dir.join("rewrite.out");
        let mut w = OpenFastOutWriter::create(&path, OutHeader::new("rewrite")).unwrap();
        w.begin(&channels).unwrap();
        let mut row = vec![0.0; channels.len()];
        for i in 0..parsed.n_rows() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = parsed.columns[j + 1][i];
            }
            w.row(parsed.columns[0][i], &row).unwrap();
        }
        w.finish().unwrap();
        let rewritten = std::fs::read_to_string(&path).unwrap();
        // Everything from the channel-name line on: names, units and 4001 data rows.
        let body = |text: &str| {
            text.lines()
                .skip_while(|l| !l.starts_with("Time"))
                .map(str::to_owned)
                .collect::<Vec<_>>()
        };
        let (expected, got) = (body(&original), body(&rewritten));
        assert_eq!(expected.len(), 4003);
        for (k, (e, g)) in expected.iter().zip(&got).enumerate() {
            assert_eq!(e, g, "line {k} after the header");
        }
        assert_eq!(expected.len(), got.len());
    }

    #[test]
    fn civil_dates_of_known_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        // 2000-02-29 is day 11 016 (leap day of a century divisible by 400).
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }

    #[test]
    fn header_layout_is_that_of_openfast() {
        let dir = scratch_dir("out-header");
        let path = dir.join("case.out");
        let header = OutHeader {
            description: "test case".into(),
            generator_line: Some("Predictions by test".into()),
        };
        let mut w = OpenFastOutWriter::create(&path, header).unwrap();
        w.begin(&[
            ChannelInfo::new("PtfmSurge", "m", "platform"),
            ChannelInfo::new("B1HdSMyi", "N-m", "hydro"),
        ])
        .unwrap();
        w.row(0.05, &[1.0, -0.127]).unwrap();
        w.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = "\nPredictions by test\n linked with  platform; hydro\n\nDescription from the case file: test case\n\n\
                        Time\tPtfmSurge\tB1HdSMyi\n(s)\t(m)\t(N-m)\n    0.0500\t  1.0000000E+00\t -1.2700000E-01\n";
        assert_eq!(text, expected);
    }

    #[test]
    fn rows_written_before_a_crash_survive_without_finish() {
        let dir = scratch_dir("out-crash");
        let path = dir.join("crash.out");
        let mut w = OpenFastOutWriter::create(&path, OutHeader::new("crash")).unwrap();
        w.begin(&[ChannelInfo::new("PtfmPitch", "deg", "platform")])
            .unwrap();
        for k in 0..37 {
            w.row(0.05 * k as f64, &[k as f64]).unwrap();
        }
        // A crash runs no destructor: forgetting the writer leaves exactly what was flushed.
        std::mem::forget(w);
        let out = read_openfast_out(&path).unwrap();
        assert_eq!(out.n_rows(), 37);
        assert_eq!(out.channel("PtfmPitch").unwrap()[36], 36.0);
    }

    #[test]
    fn wrong_row_length_and_row_after_finish_are_refused() {
        let dir = scratch_dir("out-sequence");
        let path = dir.join("seq.out");
        let mut w = OpenFastOutWriter::create(&path, OutHeader::new("seq")).unwrap();
        assert!(matches!(w.row(0.0, &[]), Err(OutputError::Sequence { .. })));
        w.begin(&[ChannelInfo::new("A", "-", "g")]).unwrap();
        let err = w.row(0.0, &[1.0, 2.0]).unwrap_err();
        assert!(err.to_string().contains("seq.out"), "{err}");
        w.finish().unwrap();
        assert!(matches!(
            w.row(0.0, &[1.0]),
            Err(OutputError::Sequence { .. })
        ));
    }
}
