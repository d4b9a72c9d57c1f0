//! The plan of a sweep (`DIR/plan.json`): every run's overrides and the content hash of its
//! resolved case, written before any run starts; tasks read their run from it.
//!
//! The hash (SHA-256) covers the fwt-sim version, the case's stem, the resolved case (the base
//! case's TOML table after `unset` and the overrides, as canonical TOML text) and the content of
//! every file the resolved case names directly (a string value that is, relative to the case's
//! folder, a file, or a WAMIT root with `.1`/`.3`/`.hst` files). Files named in turn by those
//! files (a rotor file's airfoil tables) and the simulator's code are not covered; `--force`
//! redoes every run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::sha256::Sha256;
use super::spec::SweepSpec;
use super::{SweepError, io_err, read_json, write_json};
use crate::case::{Case, apply_override};

/// Version of the plan file layout.
pub const PLAN_FORMAT: u32 = 1;

/// One run of a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    pub index: usize,
    /// `r0000`, `r0001`, ...: the run's folder under `runs/`.
    pub id: String,
    /// `(key, value)` per axis key, for the manifest.
    pub axis_values: Vec<(String, String)>,
    /// The `--set` overrides, in the order applied.
    pub overrides: Vec<String>,
    /// Content hash of the resolved case.
    pub hash: String,
    /// Why the resolved case is invalid (then the run is recorded failed without being run).
    pub invalid: Option<String>,
}

/// A planned sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub format: u32,
    pub sweep_file: PathBuf,
    pub description: String,
    pub case: PathBuf,
    pub stem: String,
    pub unset: Vec<String>,
    pub wohler: Vec<String>,
    pub axis_keys: Vec<String>,
    pub runs: Vec<PlannedRun>,
}

/// The id of run `index`.
pub fn run_id(index: usize) -> String {
    format!("r{index:04}")
}

/// Removes a dotted key from a TOML table; `false` if it was not there.
pub fn remove_key(table: &mut toml::Table, dotted: &str) -> bool {
    let parts: Vec<&str> = dotted.split('.').collect();
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        match t.get_mut(*p).and_then(toml::Value::as_table_mut) {
            Some(next) => t = next,
            None => return false,
        }
    }
    t.remove(parts[parts.len() - 1]).is_some()
}

/// The base case's table with `unset` removed and the overrides applied.
pub fn resolved_table(
    case: &Path,
    unset: &[String],
    overrides: &[String],
) -> Result<toml::Table, String> {
    let mut table = Case::read_table(case).map_err(|e| e.to_string())?;
    for k in unset {
        if !remove_key(&mut table, k) {
            return Err(format!(
                "{}: unset: no key `{k}` in the case",
                case.display()
            ));
        }
    }
    for o in overrides {
        apply_override(&mut table, o).map_err(|m| format!("{}: --set {m}", case.display()))?;
    }
    Ok(table)
}

/// Loads (checks) the resolved case of a run.
pub fn resolved_case(plan: &Plan, run: &PlannedRun) -> Result<Case, String> {
    let table = resolved_table(&plan.case, &plan.unset, &run.overrides)?;
    Case::from_table(&plan.case, table).map_err(|e| e.to_string())
}

fn collect_strings<'a>(v: &'a toml::Value, out: &mut Vec<&'a str>) {
    match v {
        toml::Value::String(s) => out.push(s),
        toml::Value::Array(a) => a.iter().for_each(|x| collect_strings(x, out)),
        toml::Value::Table(t) => t.values().for_each(|x| collect_strings(x, out)),
        _ => {}
    }
}

/// Hashes file contents once per path.
#[derive(Default)]
pub struct FileHashes(BTreeMap<PathBuf, Option<String>>);

impl FileHashes {
    fn get(&mut self, p: &Path) -> Option<String> {
        self.0
            .entry(p.to_path_buf())
            .or_insert_with(|| {
                if !p.is_file() {
                    return None;
                }
                let bytes = std::fs::read(p).ok()?;
                Some(super::sha256::sha256_hex(&bytes))
            })
            .clone()
    }
}

/// Content hash of a resolved case (see the module documentation).
pub fn case_hash(case: &Path, stem: &str, table: &toml::Table, files: &mut FileHashes) -> String {
    let mut h = Sha256::new();
    h.update(format!("fwt-sim {}\nstem {stem}\n", env!("CARGO_PKG_VERSION")).as_bytes());
    let text = toml::to_string(table).unwrap_or_else(|e| format!("(unserialisable: {e})"));
    h.update(text.as_bytes());
    let dir = case.parent().unwrap_or(Path::new("."));
    let mut strings = Vec::new();
    for v in table.values() {
        collect_strings(v, &mut strings);
    }
    for s in strings {
        for suffix in ["", ".1", ".3", ".hst"] {
            let p = dir.join(format!("{s}{suffix}"));
            if let Some(d) = files.get(&p) {
                h.update(format!("\nfile {s}{suffix} {d}").as_bytes());
            }
        }
    }
    h.finish_hex()
}

impl Plan {
    /// Expands a sweep into a plan; `extra_set` overrides (`fwt-sim sweep --set`) apply to
    /// every run, last. Each run's case is checked now: an invalid one is
    /// marked (and recorded failed by the caller), the others are unaffected.
    pub fn build(spec: &SweepSpec, extra_set: &[String]) -> Plan {
        let stem = spec
            .case
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "case".into());
        let mut files = FileHashes::default();
        let runs = spec
            .expand(extra_set)
            .into_iter()
            .enumerate()
            .map(|(index, r)| {
                let (hash, invalid) = match resolved_table(&spec.case, &spec.unset, &r.overrides) {
                    Ok(table) => {
                        let hash = case_hash(&spec.case, &stem, &table, &mut files);
                        let invalid = Case::from_table(&spec.case, table)
                            .err()
                            .map(|e| e.to_string());
                        (hash, invalid)
                    }
                    Err(e) => (
                        super::sha256::sha256_hex(r.overrides.join("\n").as_bytes()),
                        Some(e),
                    ),
                };
                PlannedRun {
                    index,
                    id: run_id(index),
                    axis_values: r.axis_values,
                    overrides: r.overrides,
                    hash,
                    invalid,
                }
            })
            .collect();
        Plan {
            format: PLAN_FORMAT,
            sweep_file: spec.path.clone(),
            description: spec.description.clone(),
            case: spec.case.clone(),
            stem,
            unset: spec.unset.clone(),
            wohler: spec.wohler.clone(),
            axis_keys: spec.axes.iter().flat_map(|a| a.keys.clone()).collect(),
            runs,
        }
    }

    pub fn path(dir: &Path) -> PathBuf {
        dir.join("plan.json")
    }

    pub fn run_dir(dir: &Path, run: &PlannedRun) -> PathBuf {
        dir.join("runs").join(&run.id)
    }

    /// Writes `DIR/plan.json` and creates every run folder.
    pub fn write(&self, dir: &Path) -> Result<(), SweepError> {
        std::fs::create_dir_all(dir.join("runs")).map_err(io_err(dir))?;
        for r in &self.runs {
            let d = Self::run_dir(dir, r);
            std::fs::create_dir_all(&d).map_err(io_err(&d))?;
        }
        write_json(&Self::path(dir), self)
    }

    /// Reads `DIR/plan.json`.
    pub fn read(dir: &Path) -> Result<Plan, SweepError> {
        let path = Self::path(dir);
        if !path.is_file() {
            return Err(SweepError::Other(format!(
                "{}: no plan.json here: not a sweep folder (start with `fwt-sim sweep SWEEP.toml --out {}`)",
                dir.display(),
                dir.display()
            )));
        }
        let plan: Plan = read_json(&path)?;
        if plan.format != PLAN_FORMAT {
            return Err(SweepError::Json {
                file: path,
                message: format!(
                    "plan format {} (this fwt-sim reads {PLAN_FORMAT})",
                    plan.format
                ),
            });
        }
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remove_dotted_keys() {
        let mut t: toml::Table = toml::from_str("[waves]\ncomponents = 'x'\nseed = 1\n").unwrap();
        assert!(remove_key(&mut t, "waves.components"));
        assert!(!remove_key(&mut t, "waves.components"));
        assert!(!remove_key(&mut t, "wind.speed"));
        assert_eq!(t["waves"].as_table().unwrap().len(), 1);
    }

    #[test]
    fn the_hash_follows_the_resolved_case_and_its_files() {
        let dir = std::env::temp_dir().join(format!("fwt-plan-hash-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let case = dir.join("c.toml");
        std::fs::write(&case, "[structure]\nfile = 'data.txt'\n[a]\nb = 1\n").unwrap();
        std::fs::write(dir.join("data.txt"), "one").unwrap();
        let hash = |overrides: &[&str]| {
            let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
            let t = resolved_table(&case, &[], &o).unwrap();
            case_hash(&case, "c", &t, &mut FileHashes::default())
        };
        let h0 = hash(&[]);
        assert_eq!(h0, hash(&[]));
        assert_eq!(h0, hash(&["a.b=1"]));
        assert_ne!(h0, hash(&["a.b=2"]));
        std::fs::write(dir.join("data.txt"), "two").unwrap();
        assert_ne!(h0, hash(&[]));
        std::fs::remove_dir_all(&dir).ok();
    }
}
