//! Reader for ROSCO's `DISCON.IN` parameter file.
//!
//! The file is a list of lines `<value(s)>  ! <Name> - <description>`; lines starting with `!`
//! are section titles. Like ROSCO, parameters are looked up by name, so their order does not
//! matter. Errors name the file, the line and what was expected.

use crate::ControlError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One parameter line: its 1-based line number and its value tokens.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterLine {
    pub line: usize,
    pub tokens: Vec<String>,
}

/// A `DISCON.IN`-style file read into name -> value tokens.
#[derive(Clone, Debug)]
pub struct ParameterFile {
    path: PathBuf,
    entries: HashMap<String, ParameterLine>,
}

impl ParameterFile {
    /// Reads and tokenises a file.
    pub fn read(path: &Path) -> Result<Self, ControlError> {
        let text = std::fs::read_to_string(path).map_err(|source| ControlError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self::parse(path, &text))
    }

    /// Tokenises text (`path` is only used in error messages).
    pub fn parse(path: &Path, text: &str) -> Self {
        let mut entries = HashMap::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('!') || line.starts_with('#') {
                continue;
            }
            let Some(bang) = find_comment(line) else {
                continue;
            };
            let values = &line[..bang];
            let Some(name) = line[bang + 1..].split_whitespace().next() else {
                continue;
            };
            let tokens = tokenize(values);
            if tokens.is_empty() {
                continue;
            }
            // The first occurrence wins, as in ROSCO's search from the top.
            entries.entry(name.to_string()).or_insert(ParameterLine {
                line: i + 1,
                tokens,
            });
        }
        ParameterFile {
            path: path.to_path_buf(),
            entries,
        }
    }

    /// The file path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The raw entry of a parameter.
    pub fn entry(&self, name: &str) -> Result<&ParameterLine, ControlError> {
        self.entries
            .get(name)
            .ok_or_else(|| ControlError::MissingParameter {
                path: self.path.clone(),
                name: name.to_string(),
            })
    }

    /// Line number of a parameter (0 when absent).
    pub fn line_of(&self, name: &str) -> usize {
        self.entries.get(name).map_or(0, |e| e.line)
    }

    fn malformed(&self, e: &ParameterLine, name: &str, expected: &str) -> ControlError {
        ControlError::MalformedParameter {
            path: self.path.clone(),
            line: e.line,
            name: name.to_string(),
            expected: expected.to_string(),
            found: e.tokens.join(" "),
        }
    }

    /// An integer parameter (first token).
    pub fn int(&self, name: &str) -> Result<i64, ControlError> {
        let e = self.entry(name)?;
        e.tokens[0]
            .parse::<i64>()
            .map_err(|_| self.malformed(e, name, "an integer"))
    }

    /// An integer parameter, or `default` when the file does not have it.
    pub fn int_or(&self, name: &str, default: i64) -> Result<i64, ControlError> {
        if self.entries.contains_key(name) {
            self.int(name)
        } else {
            Ok(default)
        }
    }

    /// A real parameter (first token).
    pub fn real(&self, name: &str) -> Result<f64, ControlError> {
        let e = self.entry(name)?;
        parse_real(&e.tokens[0]).ok_or_else(|| self.malformed(e, name, "a real number"))
    }

    /// `n` reals.
    pub fn reals(&self, name: &str, n: usize) -> Result<Vec<f64>, ControlError> {
        let e = self.entry(name)?;
        if e.tokens.len() < n {
            return Err(self.malformed(e, name, &format!("{n} real numbers")));
        }
        e.tokens[..n]
            .iter()
            .map(|t| {
                parse_real(t).ok_or_else(|| self.malformed(e, name, &format!("{n} real numbers")))
            })
            .collect()
    }

    /// `n` integers.
    pub fn ints(&self, name: &str, n: usize) -> Result<Vec<i64>, ControlError> {
        let e = self.entry(name)?;
        if e.tokens.len() < n {
            return Err(self.malformed(e, name, &format!("{n} integers")));
        }
        e.tokens[..n]
            .iter()
            .map(|t| {
                t.parse::<i64>()
                    .map_err(|_| self.malformed(e, name, &format!("{n} integers")))
            })
            .collect()
    }

    /// A string parameter (quotes removed).
    pub fn string(&self, name: &str) -> Result<String, ControlError> {
        Ok(self.entry(name)?.tokens[0].clone())
    }
}

/// Position of the `!` that starts the name/comment, ignoring any inside quotes.
fn find_comment(line: &str) -> Option<usize> {
    let mut in_quotes = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' | '\'' => in_quotes = !in_quotes,
            '!' if !in_quotes => return Some(i),
            _ => {}
        }
    }
    None
}

/// Whitespace/comma separated tokens; a quoted string is one token without its quotes.
fn tokenize(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut chars = s.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() || c == ',' {
            chars.next();
        } else if c == '"' || c == '\'' {
            chars.next();
            let tok: String = chars.by_ref().take_while(|&d| d != c).collect();
            out.push(tok);
        } else {
            let mut tok = String::new();
            while let Some(&d) = chars.peek() {
                if d.is_whitespace() || d == ',' {
                    break;
                }
                tok.push(d);
                chars.next();
            }
            out.push(tok);
        }
    }
    out
}

/// Fortran-style real: also accepts `d`/`D` exponents.
fn parse_real(t: &str) -> Option<f64> {
    t.parse::<f64>()
        .ok()
        .or_else(|| t.replace(['d', 'D'], "e").parse::<f64>().ok())
        .filter(|v| v.is_finite())
}

/// The ROSCO parameters the native controller uses, in SI units and radians (as in the file).
/// Field names are ROSCO's.
#[allow(non_snake_case)]
#[derive(Clone, Debug, PartialEq)]
pub struct RoscoParameters {
    pub LoggingLevel: i64,
    pub Ext_Interface: i64,
    pub F_LPFType: i64,
    pub IPC_ControlMode: i64,
    pub VS_ControlMode: i64,
    pub VS_ConstPower: i64,
    pub VS_FBP: i64,
    pub PC_ControlMode: i64,
    pub Y_ControlMode: i64,
    pub SS_Mode: i64,
    pub PRC_Mode: i64,
    pub WE_Mode: i64,
    pub PS_Mode: i64,
    pub SU_Mode: i64,
    pub SD_Mode: i64,
    pub Fl_Mode: i64,
    pub TD_Mode: i64,
    pub TRA_Mode: i64,
    pub Flp_Mode: i64,
    pub OL_Mode: i64,
    pub PA_Mode: i64,
    pub PF_Mode: i64,
    pub AWC_Mode: i64,
    pub Ext_Mode: i64,
    pub ZMQ_Mode: i64,
    pub CC_Mode: i64,
    pub StC_Mode: i64,
    /// rad/s
    pub F_LPFCornerFreq: f64,
    pub F_LPFDamping: f64,
    /// rad/s
    pub F_NotchFreqs: Vec<f64>,
    pub F_NotchBetaNum: Vec<f64>,
    pub F_NotchBetaDen: Vec<f64>,
    /// 1-based indices into the notch arrays.
    pub F_GenSpdNotch_Ind: Vec<usize>,
    pub F_TwrTopNotch_Ind: Vec<usize>,
    pub F_SSCornerFreq: f64,
    pub F_WECornerFreq: f64,
    pub F_YawErr: f64,
    /// [rad/s, -]
    pub F_FlCornerFreq: [f64; 2],
    pub F_FlHighPassFreq: f64,
    pub F_VSRefSpdCornerFreq: f64,
    /// rad
    pub PC_GS_angles: Vec<f64>,
    /// s
    pub PC_GS_KP: Vec<f64>,
    pub PC_GS_KI: Vec<f64>,
    pub PC_GS_KD: Vec<f64>,
    pub PC_GS_TF: Vec<f64>,
    pub PC_MaxPit: f64,
    pub PC_MinPit: f64,
    pub PC_MaxRat: f64,
    pub PC_MinRat: f64,
    /// Generator speed, rad/s.
    pub PC_RefSpd: f64,
    pub PC_FinePit: f64,
    pub PC_Switch: f64,
    /// %
    pub VS_GenEff: f64,
    pub VS_ArSatTq: f64,
    pub VS_MaxRat: f64,
    pub VS_MaxTq: f64,
    pub VS_MinTq: f64,
    pub VS_MinOMSpd: f64,
    pub VS_Rgn2K: f64,
    pub VS_RtPwr: f64,
    pub VS_RtTq: f64,
    pub VS_RefSpd: f64,
    pub VS_KP: Vec<f64>,
    pub VS_KI: Vec<f64>,
    pub VS_TSRopt: f64,
    pub SS_VSGain: f64,
    pub SS_PCGain: f64,
    pub WE_BladeRadius: f64,
    pub WE_Gamma: f64,
    pub WE_GearboxRatio: f64,
    pub WE_Jtot: f64,
    pub WE_RhoAir: f64,
    /// As written in the file (relative to the file's folder unless absolute).
    pub PerfFileName: String,
    /// [number of pitch angles, number of tip-speed ratios]
    pub PerfTableSize: [usize; 2],
    pub WE_FOPoles_v: Vec<f64>,
    pub WE_FOPoles: Vec<f64>,
    pub PS_WindSpeeds: Vec<f64>,
    pub PS_BldPitchMin: Vec<f64>,
    pub Fl_Kp: Vec<f64>,
    pub Fl_U: Vec<f64>,
    pub PA_CornerFreq: f64,
    pub PA_Damping: f64,
}

impl RoscoParameters {
    /// Reads a `DISCON.IN` file.
    pub fn read(path: &Path) -> Result<(Self, ParameterFile), ControlError> {
        let file = ParameterFile::read(path)?;
        let p = Self::from_file(&file)?;
        Ok((p, file))
    }

    /// Extracts the parameters from a tokenised file.
    pub fn from_file(f: &ParameterFile) -> Result<Self, ControlError> {
        let count = |name: &str| -> Result<usize, ControlError> {
            let n = f.int(name)?;
            usize::try_from(n).map_err(|_| ControlError::InvalidParameter {
                path: f.path().to_path_buf(),
                line: f.line_of(name),
                name: name.into(),
                reason: format!("a count must be >= 0, found {n}"),
            })
        };
        let indices = |name: &str, n: usize| -> Result<Vec<usize>, ControlError> {
            if n == 0 {
                return Ok(Vec::new());
            }
            f.ints(name, n)?
                .into_iter()
                .map(|i| {
                    usize::try_from(i).ok().filter(|&i| i >= 1).ok_or_else(|| {
                        ControlError::InvalidParameter {
                            path: f.path().to_path_buf(),
                            line: f.line_of(name),
                            name: name.into(),
                            reason: format!("notch indices are 1-based, found {i}"),
                        }
                    })
                })
                .collect()
        };
        let n_notch = count("F_NumNotchFilts")?;
        let n_gs = count("PC_GS_n")?;
        let vs_n = count("VS_n")?.max(1);
        let n_poles = count("WE_FOPoles_N")?;
        let n_ps = count("PS_BldPitchMin_N")?;
        let fl_n = usize::try_from(f.int_or("Fl_n", 1)?).unwrap_or(1).max(1);
        let fl = f.reals("F_FlCornerFreq", 2)?;
        let table = f.ints("PerfTableSize", 2)?;
        let notch_reals = |name: &str| {
            if n_notch == 0 {
                Ok(Vec::new())
            } else {
                f.reals(name, n_notch)
            }
        };
        let p = RoscoParameters {
            LoggingLevel: f.int("LoggingLevel")?,
            Ext_Interface: f.int_or("Ext_Interface", 0)?,
            F_LPFType: f.int("F_LPFType")?,
            IPC_ControlMode: f.int("IPC_ControlMode")?,
            VS_ControlMode: f.int("VS_ControlMode")?,
            VS_ConstPower: f.int_or("VS_ConstPower", 0)?,
            VS_FBP: f.int_or("VS_FBP", 0)?,
            PC_ControlMode: f.int("PC_ControlMode")?,
            Y_ControlMode: f.int("Y_ControlMode")?,
            SS_Mode: f.int("SS_Mode")?,
            PRC_Mode: f.int_or("PRC_Mode", 0)?,
            WE_Mode: f.int("WE_Mode")?,
            PS_Mode: f.int("PS_Mode")?,
            SU_Mode: f.int_or("SU_Mode", 0)?,
            SD_Mode: f.int_or("SD_Mode", 0)?,
            Fl_Mode: f.int("Fl_Mode")?,
            TD_Mode: f.int_or("TD_Mode", 0)?,
            TRA_Mode: f.int_or("TRA_Mode", 0)?,
            Flp_Mode: f.int_or("Flp_Mode", 0)?,
            OL_Mode: f.int_or("OL_Mode", 0)?,
            PA_Mode: f.int_or("PA_Mode", 0)?,
            PF_Mode: f.int_or("PF_Mode", 0)?,
            AWC_Mode: f.int_or("AWC_Mode", 0)?,
            Ext_Mode: f.int_or("Ext_Mode", 0)?,
            ZMQ_Mode: f.int_or("ZMQ_Mode", 0)?,
            CC_Mode: f.int_or("CC_Mode", 0)?,
            StC_Mode: f.int_or("StC_Mode", 0)?,
            F_LPFCornerFreq: f.real("F_LPFCornerFreq")?,
            F_LPFDamping: f.real("F_LPFDamping")?,
            F_NotchFreqs: notch_reals("F_NotchFreqs")?,
            F_NotchBetaNum: notch_reals("F_NotchBetaNum")?,
            F_NotchBetaDen: notch_reals("F_NotchBetaDen")?,
            F_GenSpdNotch_Ind: indices("F_GenSpdNotch_Ind", count("F_GenSpdNotch_N")?)?,
            F_TwrTopNotch_Ind: indices("F_TwrTopNotch_Ind", count("F_TwrTopNotch_N")?)?,
            F_SSCornerFreq: f.real("F_SSCornerFreq")?,
            F_WECornerFreq: f.real("F_WECornerFreq")?,
            F_YawErr: f.real("F_YawErr")?,
            F_FlCornerFreq: [fl[0], fl[1]],
            F_FlHighPassFreq: f.real("F_FlHighPassFreq")?,
            F_VSRefSpdCornerFreq: f.real("F_VSRefSpdCornerFreq")?,
            PC_GS_angles: f.reals("PC_GS_angles", n_gs)?,
            PC_GS_KP: f.reals("PC_GS_KP", n_gs)?,
            PC_GS_KI: f.reals("PC_GS_KI", n_gs)?,
            PC_GS_KD: f.reals("PC_GS_KD", n_gs)?,
            PC_GS_TF: f.reals("PC_GS_TF", n_gs)?,
            PC_MaxPit: f.real("PC_MaxPit")?,
            PC_MinPit: f.real("PC_MinPit")?,
            PC_MaxRat: f.real("PC_MaxRat")?,
            PC_MinRat: f.real("PC_MinRat")?,
            PC_RefSpd: f.real("PC_RefSpd")?,
            PC_FinePit: f.real("PC_FinePit")?,
            PC_Switch: f.real("PC_Switch")?,
            VS_GenEff: f.real("VS_GenEff")?,
            VS_ArSatTq: f.real("VS_ArSatTq")?,
            VS_MaxRat: f.real("VS_MaxRat")?,
            VS_MaxTq: f.real("VS_MaxTq")?,
            VS_MinTq: f.real("VS_MinTq")?,
            VS_MinOMSpd: f.real("VS_MinOMSpd")?,
            VS_Rgn2K: f.real("VS_Rgn2K")?,
            VS_RtPwr: f.real("VS_RtPwr")?,
            VS_RtTq: f.real("VS_RtTq")?,
            VS_RefSpd: f.real("VS_RefSpd")?,
            VS_KP: f.reals("VS_KP", vs_n)?,
            VS_KI: f.reals("VS_KI", vs_n)?,
            VS_TSRopt: f.real("VS_TSRopt")?,
            SS_VSGain: f.real("SS_VSGain")?,
            SS_PCGain: f.real("SS_PCGain")?,
            WE_BladeRadius: f.real("WE_BladeRadius")?,
            WE_Gamma: f.real("WE_Gamma")?,
            WE_GearboxRatio: f.real("WE_GearboxRatio")?,
            WE_Jtot: f.real("WE_Jtot")?,
            WE_RhoAir: f.real("WE_RhoAir")?,
            PerfFileName: f.string("PerfFileName")?,
            PerfTableSize: [table[0].max(0) as usize, table[1].max(0) as usize],
            WE_FOPoles_v: f.reals("WE_FOPoles_v", n_poles)?,
            WE_FOPoles: f.reals("WE_FOPoles", n_poles)?,
            PS_WindSpeeds: f.reals("PS_WindSpeeds", n_ps)?,
            PS_BldPitchMin: f.reals("PS_BldPitchMin", n_ps)?,
            Fl_Kp: f.reals("Fl_Kp", fl_n)?,
            Fl_U: f.reals("Fl_U", fl_n)?,
            PA_CornerFreq: f.real("PA_CornerFreq")?,
            PA_Damping: f.real("PA_Damping")?,
        };
        p.validate(f)?;
        Ok(p)
    }

    fn validate(&self, f: &ParameterFile) -> Result<(), ControlError> {
        let bad = |name: &str, reason: String| ControlError::InvalidParameter {
            path: f.path().to_path_buf(),
            line: f.line_of(name),
            name: name.into(),
            reason,
        };
        for (name, x) in [
            ("PC_GS_angles", &self.PC_GS_angles),
            ("WE_FOPoles_v", &self.WE_FOPoles_v),
            ("PS_WindSpeeds", &self.PS_WindSpeeds),
        ] {
            if x.windows(2).any(|w| w[1] <= w[0]) {
                return Err(bad(
                    name,
                    "the table breakpoints must be strictly increasing".into(),
                ));
            }
        }
        if self.Fl_U.len() > 1 && self.Fl_U.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad(
                "Fl_U",
                "the table breakpoints must be strictly increasing".into(),
            ));
        }
        for &i in self.F_GenSpdNotch_Ind.iter().chain(&self.F_TwrTopNotch_Ind) {
            if i > self.F_NotchFreqs.len() {
                return Err(bad(
                    "F_NumNotchFilts",
                    format!(
                        "a notch index ({i}) exceeds the number of notch filters ({})",
                        self.F_NotchFreqs.len()
                    ),
                ));
            }
        }
        for (name, v) in [
            ("F_LPFCornerFreq", self.F_LPFCornerFreq),
            ("VS_GenEff", self.VS_GenEff),
            ("WE_GearboxRatio", self.WE_GearboxRatio),
            ("PC_RefSpd", self.PC_RefSpd),
        ] {
            if v <= 0.0 {
                return Err(bad(name, format!("must be > 0, found {v}")));
            }
        }
        Ok(())
    }

    /// The rotor-performance file, resolved against the parameter file's folder.
    pub fn performance_file(&self, parameter_file: &Path) -> PathBuf {
        let p = Path::new(&self.PerfFileName);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            parameter_file.parent().unwrap_or(Path::new(".")).join(p)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_quotes_and_comments() {
        let f = ParameterFile::parse(
            Path::new("x.IN"),
            "! title\n1  ! A - a\n0.5 1.5 ! B - two\n\"a b!c\"  ! C - quoted\n! D not a parameter\n2 ! A - duplicate\n",
        );
        assert_eq!(f.int("A").unwrap(), 1);
        assert_eq!(f.reals("B", 2).unwrap(), vec![0.5, 1.5]);
        assert_eq!(f.string("C").unwrap(), "a b!c");
        assert!(matches!(
            f.int("D"),
            Err(ControlError::MissingParameter { .. })
        ));
    }

    #[test]
    fn malformed_lines_name_line_and_expectation() {
        let f = ParameterFile::parse(
            Path::new("bad.IN"),
            "\n\nabc ! VS_RtPwr - rated power\n1 2 ! PC_GS_KP - gains\n",
        );
        let e = f.real("VS_RtPwr").unwrap_err().to_string();
        assert!(
            e.contains("bad.IN")
                && e.contains("line 3")
                && e.contains("VS_RtPwr")
                && e.contains("a real number")
                && e.contains("abc"),
            "{e}"
        );
        let e = f.reals("PC_GS_KP", 3).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("3 real numbers"), "{e}");
    }
}
