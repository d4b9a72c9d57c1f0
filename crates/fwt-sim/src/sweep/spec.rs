//! The sweep file (`fwt-sim sweep SWEEP.toml`) and its expansion into runs.
//!
//! ```toml
//! description = "4 wind speeds x 3 seeds x 2 sea states"
//! case = "../nrel5mw_itibarge/controller_14mps_floff.toml"   # relative to this file
//! unset = ["waves.components"]            # keys removed from the case first
//! set = ["simulation.duration=60"]        # --set overrides of every run
//!
//! [[axes]]                                # one axis: its keys are zipped (equal lengths)
//! "wind.speed" = [8.0, 11.0, 14.0, 18.0]
//! "wind.sigma_u" = [1.46, 1.78, 2.10, 2.52]
//!
//! [[axes]]                                # axes are crossed, the first varying slowest
//! "wind.seed" = { range = [1, 3] }        # from, to (inclusive)[, step]; or linspace = [a, b, n]
//! "waves.seed" = [101, 102, 103]
//!
//! [[runs]]                                # extra single runs after the crossed ones
//! set = ["wind.speed=25.0"]
//!
//! [stats]
//! wohler = ["RootMyb*=10"]                # as `fwt-sim stats --wohler`
//! ```

use std::path::{Path, PathBuf};

use super::SweepError;

/// One axis: keys with their values, zipped.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub keys: Vec<String>,
    /// `values[i][k]` is the value of `keys[k]` at position `i` of the axis.
    pub values: Vec<Vec<toml::Value>>,
}

/// A sweep file, read and checked.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// The sweep file.
    pub path: PathBuf,
    pub description: String,
    /// The base case, absolute.
    pub case: PathBuf,
    pub unset: Vec<String>,
    pub set: Vec<String>,
    pub axes: Vec<Axis>,
    /// Overrides of the extra `[[runs]]`.
    pub extra_runs: Vec<Vec<String>>,
    /// `CHANNEL=m` Wöhler exponents of the statistics.
    pub wohler: Vec<String>,
}

/// One run of the expanded sweep: its overrides (in order: `set`, the axes, the run's own).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// `(key, value)` of each axis, for the manifest columns.
    pub axis_values: Vec<(String, String)>,
    pub overrides: Vec<String>,
}

fn bad(path: &Path, key: &str, message: impl Into<String>) -> SweepError {
    SweepError::Spec {
        file: path.to_path_buf(),
        key: key.to_string(),
        message: message.into(),
    }
}

/// The TOML text of a value, as `--set` reads it back.
pub fn value_text(v: &toml::Value) -> String {
    v.to_string()
}

fn string_list(path: &Path, key: &str, v: Option<&toml::Value>) -> Result<Vec<String>, SweepError> {
    match v {
        None => Ok(Vec::new()),
        Some(toml::Value::Array(a)) => a
            .iter()
            .map(|x| {
                x.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| bad(path, key, format!("expected strings, got {x}")))
            })
            .collect(),
        Some(other) => Err(bad(
            path,
            key,
            format!("expected a list of strings, got {other}"),
        )),
    }
}

/// The values of a range table `{ range = [from, to, step?] }` or `{ linspace = [a, b, n] }`.
fn range_values(path: &Path, key: &str, t: &toml::Table) -> Result<Vec<toml::Value>, SweepError> {
    let k = key.to_string();
    let nums = |a: &toml::Value| -> Result<Vec<toml::Value>, SweepError> {
        match a {
            toml::Value::Array(a) => Ok(a.clone()),
            other => Err(bad(path, &k, format!("expected a list, got {other}"))),
        }
    };
    let num = |v: &toml::Value| -> Result<f64, SweepError> {
        match v {
            toml::Value::Integer(i) => Ok(*i as f64),
            toml::Value::Float(f) if f.is_finite() => Ok(*f),
            other => Err(bad(path, &k, format!("expected a number, got {other}"))),
        }
    };
    if let Some(r) = t.get("range") {
        let a = nums(r)?;
        if !(a.len() == 2 || a.len() == 3) {
            return Err(bad(path, &k, "range = [from, to] or [from, to, step]"));
        }
        let all_int = a.iter().all(|v| v.is_integer());
        if all_int {
            let from = a[0].as_integer().unwrap_or(0);
            let to = a[1].as_integer().unwrap_or(0);
            let step = a.get(2).and_then(toml::Value::as_integer).unwrap_or(1);
            if step == 0 || (to - from).signum() * step.signum() < 0 {
                return Err(bad(
                    path,
                    &k,
                    "range: the step must go from `from` towards `to`",
                ));
            }
            let n = (to - from) / step + 1;
            if n > 100_000 {
                return Err(bad(path, &k, format!("range has {n} values")));
            }
            return Ok((0..n)
                .map(|i| toml::Value::Integer(from + i * step))
                .collect());
        }
        let from = num(&a[0])?;
        let to = num(&a[1])?;
        let step = a.get(2).map(num).transpose()?.unwrap_or(1.0);
        if step == 0.0 || (to - from) * step < 0.0 {
            return Err(bad(
                path,
                &k,
                "range: the step must go from `from` towards `to`",
            ));
        }
        // the last value is included when within 1e-9 steps of `to`
        let n = ((to - from) / step + 1e-9).floor() as i64 + 1;
        if n > 100_000 {
            return Err(bad(path, &k, format!("range has {n} values")));
        }
        return Ok((0..n)
            .map(|i| toml::Value::Float(from + i as f64 * step))
            .collect());
    }
    if let Some(r) = t.get("linspace") {
        let a = nums(r)?;
        let n = a.get(2).and_then(toml::Value::as_integer);
        match (a.len(), n) {
            (3, Some(n)) if (1..=100_000).contains(&n) => {
                let (from, to) = (num(&a[0])?, num(&a[1])?);
                Ok((0..n)
                    .map(|i| {
                        let x = if n == 1 {
                            from
                        } else {
                            from + (to - from) * i as f64 / (n - 1) as f64
                        };
                        toml::Value::Float(x)
                    })
                    .collect())
            }
            _ => Err(bad(
                path,
                &k,
                "linspace = [from, to, count] with count >= 1",
            )),
        }
    } else {
        Err(bad(
            path,
            &k,
            "unknown range form (expected `range` or `linspace`)",
        ))
    }
}

/// Where a (dotted) key is first written in the sweep file: as `"a.b"` or as `a.b =`; for
/// keys written as nested tables, where their last part is.
fn text_position(text: &str, key: &str) -> usize {
    let quoted = text.find(&format!("\"{key}\""));
    let bare = text.match_indices(key).find_map(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + key.len()..]
            .trim_start_matches([' ', '\t'])
            .chars()
            .next();
        (before.is_none_or(|c| c.is_whitespace() || c == '{' || c == ',') && after == Some('='))
            .then_some(i)
    });
    let last = key.rsplit('.').next().unwrap_or(key);
    let part = text.find(&format!("{last} ="));
    quoted.or(bare).or(part).unwrap_or(usize::MAX)
}

fn is_range_table(t: &toml::Table) -> bool {
    t.len() == 1 && (t.contains_key("range") || t.contains_key("linspace"))
}

/// Flattens an axis table into dotted keys (`wind.speed = [..]` written unquoted is a nested
/// table in TOML).
fn flatten(
    path: &Path,
    prefix: &str,
    t: &toml::Table,
    out: &mut Vec<(String, Vec<toml::Value>)>,
) -> Result<(), SweepError> {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Array(a) => {
                if a.is_empty() {
                    return Err(bad(path, &key, "an axis needs at least one value"));
                }
                out.push((key, a.clone()));
            }
            toml::Value::Table(t) if is_range_table(t) => {
                out.push((key.clone(), range_values(path, &key, t)?));
            }
            toml::Value::Table(t) => flatten(path, &key, t, out)?,
            other => {
                return Err(bad(
                    path,
                    &key,
                    format!(
                        "expected a list of values or {{ range = [..] }}, got {other} (a single value belongs in `set`)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

impl SweepSpec {
    /// Reads and checks a sweep file.
    pub fn load(path: &Path) -> Result<SweepSpec, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::Io {
            path: path.to_path_buf(),
            error: e,
        })?;
        let table: toml::Table = toml::from_str(&text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            SweepError::Syntax {
                file: path.to_path_buf(),
                line: line.unwrap_or(0),
                message: e.message().to_string(),
            }
        })?;
        let known = [
            "description",
            "case",
            "unset",
            "set",
            "axes",
            "runs",
            "stats",
        ];
        for k in table.keys() {
            if !known.contains(&k.as_str()) {
                return Err(bad(
                    path,
                    k,
                    format!("unknown key (known: {})", known.join(", ")),
                ));
            }
        }
        let description = match table.get("description") {
            None => String::new(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => {
                return Err(bad(
                    path,
                    "description",
                    format!("expected a string, got {v}"),
                ));
            }
        };
        let case_rel = table
            .get("case")
            .and_then(toml::Value::as_str)
            .ok_or_else(|| bad(path, "case", "required: the base case file (a string)"))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let case = dir.join(case_rel);
        let case = std::fs::canonicalize(&case)
            .map_err(|e| bad(path, "case", format!("{}: {e}", case.display())))?;
        let unset = string_list(path, "unset", table.get("unset"))?;
        if !unset.is_empty() {
            let mut base = crate::case::Case::read_table(&case)
                .map_err(|e| bad(path, "case", e.to_string()))?;
            for k in &unset {
                if !super::plan::remove_key(&mut base, k) {
                    return Err(bad(
                        path,
                        "unset",
                        format!("no key `{k}` in {}", case.display()),
                    ));
                }
            }
        }
        let set = string_list(path, "set", table.get("set"))?;
        for s in &set {
            if !s.contains('=') {
                return Err(bad(
                    path,
                    "set",
                    format!("`{s}` is not of the form dotted.key=value"),
                ));
            }
        }
        let mut axes = Vec::new();
        match table.get("axes") {
            None => {}
            Some(toml::Value::Array(list)) => {
                for (i, a) in list.iter().enumerate() {
                    let key = format!("axes[{i}]");
                    let t = a
                        .as_table()
                        .ok_or_else(|| bad(path, &key, "expected a table ([[axes]])"))?;
                    let mut flat = Vec::new();
                    flatten(path, "", t, &mut flat)?;
                    // TOML tables come back sorted: keep the order written in the file
                    flat.sort_by_key(|(k, _)| text_position(&text, k));
                    for (k, _) in &flat {
                        if set
                            .iter()
                            .any(|o| o.split_once('=').is_some_and(|(a, _)| a.trim() == k))
                            || axes.iter().any(|a: &Axis| a.keys.contains(k))
                        {
                            return Err(bad(
                                path,
                                &key,
                                format!("`{k}` is already set by `set` or an earlier axis"),
                            ));
                        }
                    }
                    if flat.is_empty() {
                        return Err(bad(path, &key, "an axis needs at least one key"));
                    }
                    let len = flat[0].1.len();
                    if let Some((k, v)) = flat.iter().find(|(_, v)| v.len() != len) {
                        return Err(bad(
                            path,
                            &key,
                            format!(
                                "the keys of one axis are zipped and need equal lengths: `{}` has {len} values, `{k}` has {}",
                                flat[0].0,
                                v.len()
                            ),
                        ));
                    }
                    axes.push(Axis {
                        keys: flat.iter().map(|(k, _)| k.clone()).collect(),
                        values: (0..len)
                            .map(|j| flat.iter().map(|(_, v)| v[j].clone()).collect())
                            .collect(),
                    });
                }
            }
            Some(_) => return Err(bad(path, "axes", "expected [[axes]] tables")),
        }
        let mut extra_runs = Vec::new();
        match table.get("runs") {
            None => {}
            Some(toml::Value::Array(list)) => {
                for (i, r) in list.iter().enumerate() {
                    let key = format!("runs[{i}]");
                    let t = r
                        .as_table()
                        .ok_or_else(|| bad(path, &key, "expected a table ([[runs]])"))?;
                    if let Some(k) = t.keys().find(|k| k.as_str() != "set") {
                        return Err(bad(path, &format!("{key}.{k}"), "unknown key (known: set)"));
                    }
                    extra_runs.push(string_list(path, &format!("{key}.set"), t.get("set"))?);
                }
            }
            Some(_) => return Err(bad(path, "runs", "expected [[runs]] tables")),
        }
        let wohler = match table.get("stats") {
            None => Vec::new(),
            Some(toml::Value::Table(t)) => {
                if let Some(k) = t.keys().find(|k| k.as_str() != "wohler") {
                    return Err(bad(
                        path,
                        &format!("stats.{k}"),
                        "unknown key (known: wohler)",
                    ));
                }
                let w = string_list(path, "stats.wohler", t.get("wohler"))?;
                for s in &w {
                    crate::output::stats::WohlerOverride::parse(s)
                        .map_err(|e| bad(path, "stats.wohler", e.to_string()))?;
                }
                w
            }
            Some(_) => return Err(bad(path, "stats", "expected a table")),
        };
        let spec = SweepSpec {
            path: std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
            description,
            case,
            unset,
            set,
            axes,
            extra_runs,
            wohler,
        };
        if spec.run_count() == 0 {
            return Err(bad(path, "axes", "the sweep has no runs"));
        }
        Ok(spec)
    }

    /// Number of runs: the product of the axis lengths (1 without axes, unless there are only
    /// `[[runs]]`), plus the extra runs.
    pub fn run_count(&self) -> usize {
        let crossed = if self.axes.is_empty() && !self.extra_runs.is_empty() {
            0
        } else {
            self.axes.iter().map(|a| a.values.len()).product()
        };
        crossed + self.extra_runs.len()
    }

    /// The runs, crossed axes first (the first axis varying slowest), then `[[runs]]`; each
    /// run's overrides are `set`, its axis values (or its `[[runs]]` set), then `extra_set`.
    pub fn expand(&self, extra_set: &[String]) -> Vec<RunSpec> {
        let mut runs = Vec::with_capacity(self.run_count());
        let axis_keys: Vec<String> = self.axes.iter().flat_map(|a| a.keys.clone()).collect();
        let crossed = self.run_count() - self.extra_runs.len();
        for mut index in 0..crossed {
            // mixed-radix digits, the last axis fastest
            let mut pos = vec![0; self.axes.len()];
            for (d, a) in self.axes.iter().enumerate().rev() {
                pos[d] = index % a.values.len();
                index /= a.values.len();
            }
            let mut overrides: Vec<String> = self.set.clone();
            let mut axis_values = Vec::new();
            for (a, &p) in self.axes.iter().zip(&pos) {
                for (k, v) in a.keys.iter().zip(&a.values[p]) {
                    let text = value_text(v);
                    overrides.push(format!("{k}={text}"));
                    axis_values.push((k.clone(), text));
                }
            }
            overrides.extend(extra_set.iter().cloned());
            runs.push(RunSpec {
                axis_values,
                overrides,
            });
        }
        for extra in &self.extra_runs {
            let mut overrides: Vec<String> = self.set.clone();
            overrides.extend(extra.iter().cloned());
            overrides.extend(extra_set.iter().cloned());
            // the manifest shows an extra run's value of each axis key it sets
            let axis_values = axis_keys
                .iter()
                .map(|k| {
                    let v = extra
                        .iter()
                        .rev()
                        .find_map(|o| o.split_once('=').filter(|(kk, _)| kk.trim() == k))
                        .map(|(_, v)| v.trim().to_string())
                        .unwrap_or_default();
                    (k.clone(), v)
                })
                .collect();
            runs.push(RunSpec {
                axis_values,
                overrides,
            });
        }
        runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("fwt-sweep-spec-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("base.toml"), "x = 1\n").unwrap();
        let p = dir.join("s.toml");
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn axes_are_crossed_and_keys_zipped() {
        let p = write(
            "cross",
            r#"
case = "base.toml"
set = ["simulation.duration=60"]
[[axes]]
"wind.speed" = [8.0, 14.0]
wind.sigma_u = [1.0, 2.0]
[[axes]]
"wind.seed" = { range = [1, 3] }
[[runs]]
set = ["wind.speed=\"fast\""]
"#,
        );
        let s = SweepSpec::load(&p).unwrap();
        assert_eq!(s.run_count(), 7);
        let runs = s.expand(&[]);
        assert_eq!(runs.len(), 7);
        assert_eq!(
            runs[0].overrides,
            vec![
                "simulation.duration=60",
                "wind.speed=8.0",
                "wind.sigma_u=1.0",
                "wind.seed=1"
            ]
        );
        assert_eq!(runs[2].overrides[3], "wind.seed=3");
        assert_eq!(
            runs[3].overrides[1..],
            ["wind.speed=14.0", "wind.sigma_u=2.0", "wind.seed=1"]
        );
        assert_eq!(
            runs[6].overrides,
            vec!["simulation.duration=60", "wind.speed=\"fast\""]
        );
        assert_eq!(
            runs[6].axis_values[0],
            ("wind.speed".into(), "\"fast\"".into())
        );
    }

    #[test]
    fn ranges() {
        let p = write(
            "ranges",
            r#"
case = "base.toml"
[[axes]]
a = { range = [4.0, 5.0, 0.25] }
b = { linspace = [0, 1, 5] }
c = { range = [10, 2, -2] }
"#,
        );
        let s = SweepSpec::load(&p).unwrap();
        let v: Vec<String> = s.axes[0].values.iter().map(|r| value_text(&r[0])).collect();
        assert_eq!(v, ["4.0", "4.25", "4.5", "4.75", "5.0"]);
        assert_eq!(value_text(&s.axes[0].values[4][1]), "1.0");
        let c: Vec<String> = s.axes[0].values.iter().map(|r| value_text(&r[2])).collect();
        assert_eq!(c, ["10", "8", "6", "4", "2"]);
    }

    #[test]
    fn bad_files_name_the_key() {
        let cases = [
            ("case = \"missing.toml\"\n", "case"),
            (
                "case = \"base.toml\"\n[[axes]]\na = [1, 2]\nb = [1]\n",
                "equal lengths",
            ),
            (
                "case = \"base.toml\"\n[[axes]]\na = 3\n",
                "belongs in `set`",
            ),
            ("case = \"base.toml\"\nbogus = 1\n", "unknown key"),
            (
                "case = \"base.toml\"\n[[axes]]\na = { range = [1, 3, -1] }\n",
                "step",
            ),
            (
                "case = \"base.toml\"\n[stats]\nwohler = [\"X=0\"]\n",
                "stats.wohler",
            ),
            ("case = \"base.toml\"\n[[axes\n", "s.toml:2:"),
            (
                "case = \"base.toml\"\nunset = [\"waves.components\"]\n",
                "unset: no key `waves.components`",
            ),
            (
                "case = \"base.toml\"\nset = [\"a=1\"]\n[[axes]]\na = [1, 2]\n",
                "already set",
            ),
        ];
        for (i, (text, needle)) in cases.iter().enumerate() {
            let p = write(&format!("bad{i}"), text);
            let e = SweepSpec::load(&p).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
            assert!(e.contains("s.toml"), "{e}");
        }
    }
}
