//! Per-channel statistics of a result file: mean, standard deviation, minimum, maximum and the
//! short-term damage-equivalent load (`fwt-sim stats`, and every run of `fwt-sim sweep`).
//!
//! * `std` is the population standard deviation (divided by the number of samples `n`, as numpy's
//!   default and pCrunch), computed in two passes about the mean.
//! * `del` is [`super::rainflow::damage_equivalent_load`] over the whole record at 1 Hz:
//!   `N_eq = t_last - t_first` (s), with the channel's Wöhler exponent `m`
//!   ([`super::rainflow::default_wohler_exponent`] unless overridden).
//! * A channel with a non-finite sample has NaN statistics (the other channels are unaffected).
//!
//! The table is CSV, one row per channel (all channels but `Time`, in file order), columns
//! `channel,unit,mean,std,min,max,del,m`; numbers are the shortest text that reads back to the
//! same `f64`, so two tables are equal exactly when their bytes are.

use std::path::Path;

use super::OutFile;
use super::csv_writer::{push_csv_field, push_lossless};
use super::rainflow::{damage_equivalent_load, default_wohler_exponent};

/// The statistics of one channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelStats {
    pub channel: String,
    pub unit: String,
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Short-term damage-equivalent load at 1 Hz over the record.
    pub del: f64,
    /// The Wöhler exponent used for `del`.
    pub m: f64,
}

/// Columns of the statistics table, in order.
pub const STATS_COLUMNS: [&str; 8] = ["channel", "unit", "mean", "std", "min", "max", "del", "m"];

/// Problems with the input of [`channel_statistics`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("{file}: needs a Time channel and at least two rows")]
    NoRecord { file: String },
    #[error("{file}: the record has zero length (Time from {start} s to {end} s)")]
    ZeroLength { file: String, start: f64, end: f64 },
    #[error(
        "--wohler {spec}: expected CHANNEL=m with m a positive number (CHANNEL may end in `*`)"
    )]
    BadWohler { spec: String },
    #[error("--wohler {spec}: {file} has no channel matching `{pattern}`")]
    UnknownChannel {
        spec: String,
        pattern: String,
        file: String,
    },
}

/// A Wöhler exponent for the channels matching `pattern` (an exact name, or a prefix followed
/// by `*`).
#[derive(Clone, Debug, PartialEq)]
pub struct WohlerOverride {
    pub pattern: String,
    pub m: f64,
    /// The text it was parsed from, for error messages.
    pub spec: String,
}

impl WohlerOverride {
    /// Parses `CHANNEL=m` (`RootMyb1=10`, `TwrBsM*=4`).
    pub fn parse(spec: &str) -> Result<Self, StatsError> {
        let bad = || StatsError::BadWohler {
            spec: spec.to_string(),
        };
        let (name, m) = spec.split_once('=').ok_or_else(bad)?;
        let m: f64 = m.trim().parse().map_err(|_| bad())?;
        let name = name.trim();
        if name.is_empty() || !(m.is_finite() && m > 0.0) {
            return Err(bad());
        }
        Ok(WohlerOverride {
            pattern: name.to_string(),
            m,
            spec: spec.to_string(),
        })
    }

    pub fn matches(&self, channel: &str) -> bool {
        match self.pattern.strip_suffix('*') {
            Some(prefix) => channel.starts_with(prefix),
            None => channel == self.pattern,
        }
    }
}

/// The Wöhler exponent of `channel`: the last matching override, else the default.
pub fn wohler_exponent(channel: &str, overrides: &[WohlerOverride]) -> f64 {
    overrides
        .iter()
        .rev()
        .find(|o| o.matches(channel))
        .map_or_else(|| default_wohler_exponent(channel), |o| o.m)
}

/// Statistics of every channel of `out` but `Time`. An override that matches no channel is an
/// error (a misspelt name would otherwise silently use the default exponent).
pub fn channel_statistics(
    out: &OutFile,
    overrides: &[WohlerOverride],
) -> Result<Vec<ChannelStats>, StatsError> {
    let file = out.path.display().to_string();
    let time = out.time();
    if time.len() < 2 {
        return Err(StatsError::NoRecord { file });
    }
    let (start, end) = (time[0], time[time.len() - 1]);
    let duration = end - start;
    if !(duration > 0.0) {
        return Err(StatsError::ZeroLength { file, start, end });
    }
    for o in overrides {
        if !out.names.iter().any(|n| n != "Time" && o.matches(n)) {
            return Err(StatsError::UnknownChannel {
                spec: o.spec.clone(),
                pattern: o.pattern.clone(),
                file,
            });
        }
    }
    let mut rows = Vec::with_capacity(out.names.len());
    for (j, name) in out.names.iter().enumerate() {
        if name == "Time" {
            continue;
        }
        let y = &out.columns[j];
        let m = wohler_exponent(name, overrides);
        rows.push(series_statistics(name, &out.units[j], y, duration, m));
    }
    Ok(rows)
}

/// Statistics of one series of `duration` seconds.
pub fn series_statistics(name: &str, unit: &str, y: &[f64], duration: f64, m: f64) -> ChannelStats {
    let nan = ChannelStats {
        channel: name.to_string(),
        unit: unit.to_string(),
        mean: f64::NAN,
        std: f64::NAN,
        min: f64::NAN,
        max: f64::NAN,
        del: f64::NAN,
        m,
    };
    if y.is_empty() || y.iter().any(|v| !v.is_finite()) {
        return nan;
    }
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let var = y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    let min = y.iter().copied().fold(f64::INFINITY, f64::min);
    let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let del = damage_equivalent_load(y, duration, m, 1.0).unwrap_or(f64::NAN);
    ChannelStats {
        mean,
        std: var.sqrt(),
        min,
        max,
        del,
        ..nan
    }
}

/// The CSV text of a statistics table (header `channel,unit,mean,std,min,max,del,m`).
/// `prefix` columns (name, value) are put in front of every row, e.g. a sweep's run id and
/// overrides.
pub fn stats_csv(rows: &[ChannelStats], prefix: &[(String, String)], header: bool) -> String {
    let mut s = String::new();
    if header {
        for (k, _) in prefix {
            push_csv_field(&mut s, k);
            s.push(',');
        }
        s.push_str(&STATS_COLUMNS.join(","));
        s.push('\n');
    }
    for r in rows {
        for (_, v) in prefix {
            push_csv_field(&mut s, v);
            s.push(',');
        }
        push_csv_field(&mut s, &r.channel);
        s.push(',');
        push_csv_field(&mut s, &r.unit);
        for v in [r.mean, r.std, r.min, r.max, r.del, r.m] {
            s.push(',');
            push_lossless(&mut s, v);
        }
        s.push('\n');
    }
    s
}

/// Writes `dir/<stem>.stats.csv` of `out` and returns its path.
pub fn write_stats_file(
    out: &OutFile,
    overrides: &[WohlerOverride],
    dir: &Path,
) -> Result<std::path::PathBuf, StatsFileError> {
    let rows = channel_statistics(out, overrides)?;
    let name = out
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run.out".into());
    let stem = name
        .strip_suffix(".gz")
        .unwrap_or(&name)
        .rsplit_once('.')
        .map_or(name.as_str(), |(s, _)| s)
        .to_string();
    std::fs::create_dir_all(dir).map_err(|e| StatsFileError::Io {
        path: dir.to_path_buf(),
        error: e,
    })?;
    let path = dir.join(format!("{stem}.stats.csv"));
    std::fs::write(&path, stats_csv(&rows, &[], true)).map_err(|e| StatsFileError::Io {
        path: path.clone(),
        error: e,
    })?;
    Ok(path)
}

/// Errors of [`write_stats_file`].
#[derive(Debug, thiserror::Error)]
pub enum StatsFileError {
    #[error(transparent)]
    Stats(#[from] StatsError),
    #[error("{}: {error}", path.display())]
    Io {
        path: std::path::PathBuf,
        error: std::io::Error,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(names: &[&str], columns: Vec<Vec<f64>>) -> OutFile {
        OutFile {
            path: "x.out".into(),
            header: vec![],
            names: names.iter().map(|s| s.to_string()).collect(),
            units: names.iter().map(|_| "-".to_string()).collect(),
            columns,
        }
    }

    #[test]
    fn statistics_of_a_small_record() {
        let out = file(
            &["Time", "A", "RootMyb1"],
            vec![
                vec![0.0, 1.0, 2.0, 3.0],
                vec![1.0, 3.0, 1.0, 3.0],
                vec![0.0, 2.0, 0.0, 0.0],
            ],
        );
        let rows = channel_statistics(&out, &[]).unwrap();
        assert_eq!(rows.len(), 2);
        let a = &rows[0];
        assert_eq!((a.mean, a.std, a.min, a.max), (2.0, 1.0, 1.0, 3.0));
        // half cycles 2, 2, 2 over 3 s: (1.5 * 2^3 / 3)^(1/3) = 4^(1/3)
        assert!((a.del - 4f64.powf(1.0 / 3.0)).abs() < 1e-14);
        assert_eq!(rows[1].m, 10.0);
        // half cycles 2, 2 over 3 s with m = 10: (2^10 / 3)^(1/10)
        assert!((rows[1].del - (1024.0f64 / 3.0).powf(0.1)).abs() < 1e-13);
        let w = [WohlerOverride::parse("A=5").unwrap()];
        assert_eq!(channel_statistics(&out, &w).unwrap()[0].m, 5.0);
        let csv = stats_csv(&rows[..1], &[], true);
        assert!(csv.starts_with("channel,unit,mean,std,min,max,del,m\nA,-,2.0,1.0,1.0,3.0,"));
    }

    #[test]
    fn bad_overrides_are_refused_by_name() {
        assert!(WohlerOverride::parse("RootMyb1").is_err());
        assert!(WohlerOverride::parse("RootMyb1=-3").is_err());
        assert!(WohlerOverride::parse("=3").is_err());
        let out = file(&["Time", "A"], vec![vec![0.0, 1.0], vec![0.0, 1.0]]);
        let w = [WohlerOverride::parse("B*=4").unwrap()];
        let e = channel_statistics(&out, &w).unwrap_err().to_string();
        assert!(e.contains("no channel matching `B*`"), "{e}");
        let one = file(&["Time", "A"], vec![vec![0.0], vec![0.0]]);
        assert!(channel_statistics(&one, &[]).is_err());
    }

    #[test]
    fn non_finite_channels_get_nan_statistics() {
        let out = file(
            &["Time", "A", "B"],
            vec![vec![0.0, 1.0], vec![0.0, f64::NAN], vec![1.0, 2.0]],
        );
        let rows = channel_statistics(&out, &[]).unwrap();
        assert!(rows[0].mean.is_nan() && rows[0].del.is_nan());
        assert_eq!(rows[1].max, 2.0);
        assert!(stats_csv(&rows, &[], false).starts_with("A,-,NaN,NaN"));
    }
}
