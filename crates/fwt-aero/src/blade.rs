//! Blade aerodynamic definition: stations along the span with chord, twist and airfoil.
//!
//! Read from AeroDyn blade files ([`BladeDef::parse_aerodyn`]) or from the project's rotor
//! TOML ([`RotorDef::read_toml`]).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::AeroError;
use crate::polar::Polar;

/// One blade station (an AeroDyn node).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Station {
    /// Distance from the blade root along the pitch axis (m) (AeroDyn `BlSpn`).
    pub span: f64,
    /// Chord (m).
    pub chord: f64,
    /// Aerodynamic twist (rad), positive towards feather (AeroDyn `BlTwist`).
    pub twist: f64,
    /// Index into the rotor's airfoil list (0-based).
    pub airfoil: usize,
}

/// A blade: stations ordered from root to tip.
#[derive(Clone, Debug, PartialEq)]
pub struct BladeDef {
    pub stations: Vec<Station>,
}

impl BladeDef {
    /// Checks ordering and values; `n_airfoils` bounds the airfoil indices.
    pub fn validate(&self, n_airfoils: usize) -> Result<(), AeroError> {
        if self.stations.len() < 2 {
            return Err(AeroError::Invalid(
                "a blade needs at least 2 stations".into(),
            ));
        }
        for (k, s) in self.stations.iter().enumerate() {
            if !(s.span.is_finite() && s.chord.is_finite() && s.twist.is_finite()) || s.chord <= 0.0
            {
                return Err(AeroError::Invalid(format!(
                    "blade station {}: span, chord, twist must be finite and chord > 0",
                    k + 1
                )));
            }
            if k > 0 && s.span <= self.stations[k - 1].span {
                return Err(AeroError::Invalid(format!(
                    "blade station {}: span must increase from root to tip",
                    k + 1
                )));
            }
            if s.airfoil >= n_airfoils {
                return Err(AeroError::Invalid(format!(
                    "blade station {}: airfoil index {} but only {n_airfoils} airfoils are defined",
                    k + 1,
                    s.airfoil + 1
                )));
            }
        }
        Ok(())
    }

    /// Reads an AeroDyn blade file (`NumBlNds` then two header lines, then rows
    /// `BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChord BlAFID ...`). AFID is 1-based in the file.
    pub fn read_aerodyn(path: &Path) -> Result<Self, AeroError> {
        let text = std::fs::read_to_string(path).map_err(AeroError::io(path))?;
        Self::parse_aerodyn(&text, path)
    }

    /// See [`BladeDef::read_aerodyn`].
    pub fn parse_aerodyn(text: &str, path: &Path) -> Result<Self, AeroError> {
        let lines: Vec<&str> = text.lines().collect();
        let Some(at) = lines.iter().position(|l| {
            l.split_whitespace()
                .nth(1)
                .is_some_and(|k| k.eq_ignore_ascii_case("NumBlNds"))
        }) else {
            return Err(AeroError::parse(
                path,
                lines.len(),
                "no `NumBlNds` line found (is this an AeroDyn blade file?)",
            ));
        };
        let n: usize = lines[at]
            .split_whitespace()
            .next()
            .and_then(|v| v.parse().ok())
            .filter(|&n| n >= 2)
            .ok_or_else(|| AeroError::parse(path, at + 1, "NumBlNds must be an integer >= 2"))?;
        // `n` comes from the file: reserve no more than the rows that can follow (a huge NumBlNds
        // is then the "only k rows follow" error below, not an allocation of n stations).
        let mut stations = Vec::with_capacity(n.min(lines.len().saturating_sub(at)));
        for k in 0..n {
            let ln = at + 3 + k;
            let Some(line) = lines.get(ln) else {
                return Err(AeroError::parse(
                    path,
                    ln,
                    format!("NumBlNds = {n} but only {k} rows follow"),
                ));
            };
            let v: Result<Vec<f64>, ()> = line
                .split_whitespace()
                .take(7)
                .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or(()))
                .collect();
            let v = v.map_err(|_| AeroError::parse(path, ln + 1, format!("expected `BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChord BlAFID`, found `{}`", line.trim())))?;
            if v.len() < 7 || v[6] < 1.0 || v[6].fract() != 0.0 {
                return Err(AeroError::parse(
                    path,
                    ln + 1,
                    "need 7 columns with an integer BlAFID >= 1",
                ));
            }
            stations.push(Station {
                span: v[0],
                chord: v[5],
                twist: v[4].to_radians(),
                airfoil: v[6] as usize - 1,
            });
        }
        Ok(BladeDef { stations })
    }
}

/// Rotor definition: blade count, hub and tip radius, blade stations and airfoils.
#[derive(Clone, Debug)]
pub struct RotorDef {
    pub n_blades: usize,
    /// Hub radius (m): the blade root is this far from the rotor axis.
    pub hub_radius: f64,
    pub blade: BladeDef,
    pub airfoils: Vec<Polar>,
}

/// The rotor TOML (the project's own format, see `cases/nrel5mw/nrel5mw_rotor.toml`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorFile {
    /// Number of blades (-).
    pub n_blades: usize,
    /// Hub radius (m).
    pub hub_radius: f64,
    /// Airfoil files, relative to the rotor file: `.dat` = AeroDyn format, other = project polar format.
    pub airfoils: Vec<PathBuf>,
    /// Optional AeroDyn blade file (relative path) instead of the station arrays below.
    pub aerodyn_blade_file: Option<PathBuf>,
    /// Station span from the blade root (m).
    #[serde(default)]
    pub span: Vec<f64>,
    /// Station chord (m).
    #[serde(default)]
    pub chord: Vec<f64>,
    /// Station twist (deg).
    #[serde(default)]
    pub twist_deg: Vec<f64>,
    /// Station airfoil, 1-based index into `airfoils`.
    #[serde(default)]
    pub airfoil_id: Vec<usize>,
}

impl RotorDef {
    /// Tip radius (m): hub radius plus the span of the last station.
    pub fn tip_radius(&self) -> f64 {
        self.hub_radius + self.blade.stations.last().map_or(0.0, |s| s.span)
    }

    /// Reads the project rotor TOML.
    pub fn read_toml(path: &Path) -> Result<Self, AeroError> {
        let text = std::fs::read_to_string(path).map_err(AeroError::io(path))?;
        let file: RotorFile = toml::from_str(&text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start].lines().count().max(1))
                .unwrap_or(0);
            AeroError::parse(path, line, e.message().to_string())
        })?;
        Self::from_file(file, path.parent().unwrap_or(Path::new(".")), path)
    }

    /// The rotor TOML's keys given as a table inside another file (a case's inline
    /// `aero.rotor`): relative paths from `base`, errors naming `path`.
    pub fn from_table(table: &toml::Table, base: &Path, path: &Path) -> Result<Self, AeroError> {
        let file: RotorFile = table.clone().try_into().map_err(|e: toml::de::Error| {
            AeroError::parse(path, 0, format!("aero.rotor: {}", e.message()))
        })?;
        Self::from_file(file, base, path)
    }

    fn from_file(file: RotorFile, base: &Path, path: &Path) -> Result<Self, AeroError> {
        let airfoils = file
            .airfoils
            .iter()
            .map(|p| Polar::read(&base.join(p)))
            .collect::<Result<Vec<_>, _>>()?;
        let blade = if let Some(bf) = &file.aerodyn_blade_file {
            BladeDef::read_aerodyn(&base.join(bf))?
        } else {
            let n = file.span.len();
            if file.chord.len() != n || file.twist_deg.len() != n || file.airfoil_id.len() != n {
                return Err(AeroError::parse(
                    path,
                    0,
                    "span, chord, twist_deg and airfoil_id must have the same length",
                ));
            }
            if file.airfoil_id.contains(&0) {
                return Err(AeroError::parse(
                    path,
                    0,
                    "airfoil_id is 1-based: 0 is not allowed",
                ));
            }
            BladeDef {
                stations: (0..n)
                    .map(|k| Station {
                        span: file.span[k],
                        chord: file.chord[k],
                        twist: file.twist_deg[k].to_radians(),
                        airfoil: file.airfoil_id[k] - 1,
                    })
                    .collect(),
            }
        };
        let rotor = RotorDef {
            n_blades: file.n_blades,
            hub_radius: file.hub_radius,
            blade,
            airfoils,
        };
        rotor
            .validate()
            .map_err(|e| AeroError::parse(path, 0, e.to_string()))?;
        Ok(rotor)
    }

    /// Checks the definition.
    pub fn validate(&self) -> Result<(), AeroError> {
        if self.n_blades == 0 {
            return Err(AeroError::Invalid("n_blades must be at least 1".into()));
        }
        if !(self.hub_radius >= 0.0) {
            return Err(AeroError::Invalid("hub_radius must be >= 0".into()));
        }
        self.blade.validate(self.airfoils.len())
    }

    /// Writes the project rotor TOML with the stations inline.
    pub fn to_toml(&self, airfoil_files: &[String], provenance: &str) -> String {
        let mut s = String::new();
        for l in provenance.lines() {
            s.push_str(&format!("# {l}\n"));
        }
        s.push_str(&format!(
            "n_blades = {}\nhub_radius = {}\n",
            self.n_blades, self.hub_radius
        ));
        s.push_str("airfoils = [\n");
        for f in airfoil_files {
            s.push_str(&format!("  \"{f}\",\n"));
        }
        s.push_str("]\n");
        let st = &self.blade.stations;
        let join = |v: Vec<String>| v.join(", ");
        s.push_str(&format!(
            "span = [{}]\n",
            join(st.iter().map(|x| format!("{}", x.span)).collect())
        ));
        s.push_str(&format!(
            "chord = [{}]\n",
            join(st.iter().map(|x| format!("{}", x.chord)).collect())
        ));
        s.push_str(&format!(
            "twist_deg = [{}]\n",
            join(
                st.iter()
                    .map(|x| format!("{}", (x.twist.to_degrees() * 1e9).round() / 1e9))
                    .collect()
            )
        ));
        s.push_str(&format!(
            "airfoil_id = [{}]\n",
            join(st.iter().map(|x| format!("{}", x.airfoil + 1)).collect())
        ));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Found by tests/fuzz_parsers.rs (issue 19): NumBlNds = 4294967295 reserved 64 GiB before
    // the rows were read (the process aborted); a NaN chord was accepted.
    #[test]
    fn a_huge_node_count_or_nan_is_an_error() {
        let huge = "=== Blade\n  4294967295 NumBlNds - n\nBlSpn ...\n(m) ...\n0 0 0 0 13.3 3.5 1\n10 0 0 0 10 4 2\n";
        let e = BladeDef::parse_aerodyn(huge, Path::new("b.dat"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("only 2 rows follow"), "{e}");
        let nan = "=== Blade\n  2 NumBlNds - n\nBlSpn ...\n(m) ...\n0 0 0 0 13.3 NaN 1\n10 0 0 0 10 4 2\n";
        let e = BladeDef::parse_aerodyn(nan, Path::new("b.dat"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.dat:5") || e.contains("line 5"), "{e}");
    }

    #[test]
    fn aerodyn_blade_rows_are_read_and_bad_rows_named() {
        let text = "---\ntitle\n=== Blade\n  3 NumBlNds - n\nBlSpn ...\n(m) ...\n0 0 0 0 13.3 3.5 1\n10 0 0 0 10 4 2\n20 0 0 0 5 3 2\n";
        let b = BladeDef::parse_aerodyn(text, Path::new("b.dat")).unwrap();
        assert_eq!(b.stations.len(), 3);
        assert!((b.stations[0].twist - 13.3f64.to_radians()).abs() < 1e-15);
        assert_eq!(b.stations[2].airfoil, 1);
        let bad = text.replace("10 0 0 0 10 4 2", "10 0 x 0 10 4 2");
        let err = BladeDef::parse_aerodyn(&bad, Path::new("b.dat"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("b.dat:8"), "{err}");
        assert!(b.validate(1).is_err());
        assert!(b.validate(2).is_ok());
    }
}
