//! OpenFAST decks as cases: `fwt-sim run MODEL.fst` and `fwt-sim import MODEL.fst --out CASE.toml`.
//!
//! [`import`] reads an OpenFAST v5 glue-code file (`.fst`) and the module files it names —
//! ElastoDyn (+ its blade and tower files), InflowWind, AeroDyn (+ blade file and airfoil
//! polars, read by `fwt-aero` in their own format), ServoDyn (the DISCON input file), SeaState,
//! HydroDyn (WAMIT root and drag members) and MAP++ (the file itself is read by `fwt-hydro`) —
//! into the TOML table of the equivalent case (`docs/case-format.md`), which then goes through
//! the same [`crate::case::Case::from_table`] checks as a hand-written case. Nothing of the
//! physics is decided here: every value lands in a case key a user could have written.
//!
//! Every option is in one of four classes, and a deck is never run with an option silently
//! dropped:
//! - **mapped** to a case key (DOF switches, masses, geometry, initial conditions, files, ...);
//! - **refused** when the simulator does not model it (the file, the line, the option, the value
//!   and what is supported: e.g. `CompElast = 2` BeamDyn blades, `WaveMod = 6`, `TwrPotent`,
//!   `PitchDOF`, a non-zero `HubCM`);
//! - **approximated** where the option is modelled differently, each named with its file and
//!   line in [`DeckImport::approximations`] and printed by the CLI (ElastoDyn's modal blades and
//!   tower become Craig-Bampton beam chains; the yaw spring becomes a rigid yaw bearing;
//!   SeaState's RANLUX phases cannot be reproduced, so the sea state is synthesised with the
//!   same spectrum and band by `fwt-hydro`, with `--set waves=...` to give OpenFAST's very
//!   record; the Bladed-DLL controller runs as the native ROSCO on the same DISCON.IN);
//! - **ignored** when it does not change the physics here (echo, summary and output options,
//!   OpenFAST's glue-code solver settings, integrator choices of the modules), listed in
//!   [`DeckImport::ignored`] and printed as one summary line.
//!
//! Format versions: the keyword reader ([`fwt_core::openfast_file`]) finds entries by name, so
//! files of older or newer versions read wherever the entries this import needs exist; an entry
//! that is absent is an error naming it. The v5 layout of `../shared/reference/openfast/deck` is
//! the tested one.
//!
//! ```no_run
//! let deck = fwt_sim::deck::import(std::path::Path::new("model.fst"), None).unwrap();
//! println!("{}", deck.summary());
//! let case = fwt_sim::case::Case::from_table(std::path::Path::new("model.fst"), deck.table).unwrap();
//! ```

use std::f64::consts::PI;
use std::path::{Component, Path, PathBuf};

use fwt_core::openfast_file::{ReadError, TextFile, leading_string};
use fwt_struct::readers::elastodyn::{
    ElastoDynBlade, ElastoDynTower, read_elastodyn_blade, read_elastodyn_tower,
};
use fwt_struct::readers::interpolate;
use toml::{Table, Value};

/// The equivalent case of a deck, and what the import did with the options it did not map.
#[derive(Clone, Debug)]
pub struct DeckImport {
    /// The case table (paths relative to the directory given to [`import`]).
    pub table: Table,
    /// Options modelled differently: `file:line: Name: what is done instead`.
    pub approximations: Vec<Approximation>,
    /// Options without effect on the physics here, `Module: Name` each.
    pub ignored: Vec<String>,
    /// The module files read.
    pub files: Vec<PathBuf>,
}

/// One option modelled differently from OpenFAST.
#[derive(Clone, Debug)]
pub struct Approximation {
    /// The case key (a section or a dotted key) whose value carries the approximation; empty
    /// when none does (e.g. the rigid yaw bearing).
    pub key: &'static str,
    /// `file:line: Option: what is done instead`.
    pub text: String,
}

impl DeckImport {
    /// The lines the CLI prints: each approximation, then one line of ignored options.
    pub fn summary(&self) -> String {
        self.notes_after(&[]).join("\n") + "\n"
    }

    /// The summary lines once the `--set` overrides are applied: an approximation whose case
    /// key an override replaces (e.g. `waves=...` with OpenFAST's wave record) is dropped.
    pub fn notes_after(&self, overrides: &[String]) -> Vec<String> {
        let replaced = |key: &str| {
            !key.is_empty()
                && overrides.iter().any(|o| {
                    let k = o.split_once('=').map_or(o.as_str(), |(k, _)| k).trim();
                    k == key
                        || k.starts_with(&format!("{key}."))
                        || key.starts_with(&format!("{k}."))
                })
        };
        let mut lines: Vec<String> = self
            .approximations
            .iter()
            .filter(|a| !replaced(a.key))
            .map(|a| format!("approximated: {}", a.text))
            .collect();
        let mut s = String::new();
        if !self.ignored.is_empty() {
            let mut groups: Vec<(String, Vec<&str>)> = Vec::new();
            for entry in &self.ignored {
                let (module, name) = entry.split_once(' ').unwrap_or(("", entry));
                match groups.iter_mut().find(|(m, _)| m == module) {
                    Some((_, names)) => names.push(name),
                    None => groups.push((module.to_string(), vec![name])),
                }
            }
            let parts: Vec<String> = groups
                .iter()
                .map(|(m, names)| format!("{m}: {}", names.join(" ")))
                .collect();
            s.push_str(&format!(
                "ignored (no effect on the physics here, {} options): {}",
                self.ignored.len(),
                parts.join("; ")
            ));
            lines.push(s);
        }
        lines
    }
}

/// Whether `path` names an OpenFAST glue-code file (by its extension, case-insensitive).
pub fn is_deck(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fst"))
}

/// Reads the deck `fst` into a case table whose relative paths are relative to `base_dir`
/// (default: the `.fst`'s directory, as for `fwt-sim run X.fst`; `fwt-sim import` passes the
/// directory of the case file it writes).
pub fn import(fst: &Path, base_dir: Option<&Path>) -> Result<DeckImport, ReadError> {
    let deck_dir = fst.parent().unwrap_or(Path::new(".")).to_path_buf();
    let base = base_dir.map(Path::to_path_buf).unwrap_or(deck_dir);
    let mut d = Importer {
        base,
        approximations: Vec::new(),
        ignored: Vec::new(),
        files: vec![fst.to_path_buf()],
        table: Table::new(),
        yaw_dof: false,
    };
    d.glue(fst)?;
    Ok(DeckImport {
        table: d.table,
        approximations: d.approximations,
        ignored: d.ignored,
        files: d.files,
    })
}

struct Importer {
    base: PathBuf,
    approximations: Vec<Approximation>,
    ignored: Vec<String>,
    files: Vec<PathBuf>,
    table: Table,
    /// ElastoDyn's YawDOF is modelled (flexible tower and ServoDyn): ServoDyn's spring is read.
    yaw_dof: bool,
}

/// What the turbine's configuration switches say, gathered while reading the glue code.
struct Switches {
    inflow: bool,
    aero: bool,
    servo: bool,
    sea_state: bool,
    hydro: bool,
    mooring: bool,
}

fn unsupported(f: &TextFile, name: &str, value: &str, supported: &str) -> ReadError {
    let line = f.try_find_entry(name).map_or(0, |i| i + 1);
    f.error(
        line,
        name,
        format!("{value} is not supported; supported: {supported}"),
    )
}

fn int(v: i64) -> Value {
    Value::Integer(v)
}
fn float(v: f64) -> Value {
    Value::Float(v)
}
fn text(s: impl Into<String>) -> Value {
    Value::String(s.into())
}
fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| float(*x)).collect())
}

fn section<'a>(table: &'a mut Table, key: &str) -> &'a mut Table {
    table
        .entry(key.to_string())
        .or_insert_with(|| Value::Table(Table::new()))
        .as_table_mut()
        .expect("deck import builds its sections as tables")
}

/// `to` relative to `from` (both made absolute against the current directory), or absolute when
/// they share no root.
fn relative_path(to: &Path, from: &Path) -> PathBuf {
    let abs = |p: &Path| -> PathBuf {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        // Lexical normalisation: `a/./b/../c` -> `a/c` (no symlink resolution, so a path into
        // ../shared stays as the user wrote it).
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir => {
                    out.pop();
                }
                other => out.push(other),
            }
        }
        out
    };
    let (to, from) = (abs(to), abs(from));
    let tc: Vec<_> = to.components().collect();
    let fc: Vec<_> = from.components().collect();
    let common = tc.iter().zip(&fc).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return to;
    }
    let mut rel = PathBuf::new();
    for _ in common..fc.len() {
        rel.push("..");
    }
    for c in &tc[common..] {
        rel.push(c);
    }
    if rel.as_os_str().is_empty() {
        rel.push(".");
    }
    rel
}

impl Importer {
    fn path_value(&self, p: &Path) -> Value {
        text(relative_path(p, &self.base).to_string_lossy().into_owned())
    }

    /// A file named by entry `name` of `f`, relative to `f`'s directory; it must exist.
    fn named_file(&self, f: &TextFile, name: &str) -> Result<PathBuf, ReadError> {
        let i = f.find_entry(name)?;
        let named = leading_string(&f.lines[i]);
        self.file_at(f, i, name, &named)
    }

    fn file_at(
        &self,
        f: &TextFile,
        i: usize,
        name: &str,
        named: &str,
    ) -> Result<PathBuf, ReadError> {
        if named.is_empty() || named.eq_ignore_ascii_case("unused") {
            return Err(f.error(i + 1, name, "a file is required here, got \"unused\""));
        }
        let p = Path::new(named);
        let path = if p.is_absolute() {
            p.to_path_buf()
        } else {
            f.path.parent().unwrap_or(Path::new(".")).join(p)
        };
        if !path.is_file() {
            return Err(f.error(i + 1, name, format!("file {} not found", path.display())));
        }
        Ok(path)
    }

    fn read(&mut self, path: &Path) -> Result<TextFile, ReadError> {
        let f = TextFile::read(path)?;
        if f.lines.len() < 3 {
            return Err(f.error(
                0,
                "file",
                "too short for an OpenFAST input file (truncated?)",
            ));
        }
        self.files.push(path.to_path_buf());
        Ok(f)
    }

    fn ignore(&mut self, module: &str, names: &[&str]) {
        for n in names {
            self.ignored.push(format!("{module} {n}"));
        }
    }

    /// Records an approximation of option `name` of `f`; `key` is the case key it shapes (an
    /// override of that key makes the note moot, see [`DeckImport::notes_after`]).
    fn approximate(
        &mut self,
        f: &TextFile,
        name: &str,
        key: &'static str,
        what: impl Into<String>,
    ) {
        let line = f.try_find_entry(name).map_or(0, |i| i + 1);
        self.approximations.push(Approximation {
            key,
            text: format!("{}:{line}: {name}: {}", f.path.display(), what.into()),
        });
    }

    fn require_switch(
        &self,
        f: &TextFile,
        name: &str,
        allowed: &[i64],
        supported: &str,
    ) -> Result<i64, ReadError> {
        let v = f.switch(name)?;
        if allowed.contains(&v) {
            Ok(v)
        } else {
            Err(unsupported(f, name, &format!("{name} = {v}"), supported))
        }
    }

    fn require_zero(&self, f: &TextFile, name: &str, supported: &str) -> Result<(), ReadError> {
        let v = f.number(name)?;
        if v == 0.0 {
            Ok(())
        } else {
            Err(unsupported(f, name, &format!("{name} = {v}"), supported))
        }
    }

    fn require_flag(
        &self,
        f: &TextFile,
        name: &str,
        expected: bool,
        supported: &str,
    ) -> Result<(), ReadError> {
        let v = f.flag(name)?;
        if v == expected {
            Ok(())
        } else {
            Err(unsupported(f, name, &format!("{name} = {v}"), supported))
        }
    }

    /// Entries `Name(1)`, `Name(2)`, `Name(3)` that must be equal (one value for all blades).
    fn per_blade(&self, f: &TextFile, name: &str, blades: usize) -> Result<f64, ReadError> {
        let first = f.number(&format!("{name}(1)"))?;
        for k in 2..=blades {
            let v = f.number(&format!("{name}({k})"))?;
            if v != first {
                return Err(unsupported(
                    f,
                    &format!("{name}({k})"),
                    &format!("{name}({k}) = {v} != {name}(1) = {first}"),
                    "the same value for every blade",
                ));
            }
        }
        Ok(first)
    }

    // ---- glue code ------------------------------------------------------------------------

    fn glue(&mut self, fst: &Path) -> Result<(), ReadError> {
        let f = TextFile::read(fst)?;
        if f.lines.len() < 3 {
            return Err(f.error(0, "file", "too short for an OpenFAST .fst (truncated?)"));
        }
        if f.try_find_entry("TMax").is_none() {
            return Err(f.error(
                0,
                "TMax",
                "entry not found: not an OpenFAST glue-code (.fst) file",
            ));
        }
        self.table
            .insert("description".into(), text(f.lines[1].trim().to_string()));
        let duration = f.number("TMax")?;
        let dt = f.number("DT")?;
        let sim = section(&mut self.table, "simulation");
        sim.insert("duration".into(), float(duration));
        sim.insert("dt".into(), float(dt));
        let out_dt = f.number_or_default("DT_Out")?.unwrap_or(dt);
        section(&mut self.table, "simulation").insert("output_dt".into(), float(out_dt));
        let outputs = match self.require_switch(
            &f,
            "OutFileFmt",
            &[1, 2, 3],
            "1 (text .out), 2 (binary .outb), 3 (both)",
        )? {
            1 => vec!["out"],
            2 => vec!["outb"],
            _ => vec!["out", "outb"],
        };
        section(&mut self.table, "simulation").insert(
            "outputs".into(),
            Value::Array(outputs.into_iter().map(text).collect()),
        );
        self.require_zero(&f, "TStart", "TStart = 0 (outputs from the start)")?;
        if f.try_find_entry("NRotors").is_some() {
            self.require_switch(&f, "NRotors", &[1], "one rotor")?;
        }
        if f.try_find_entry("MirrorRotor").is_some() {
            self.require_flag(
                &f,
                "MirrorRotor",
                false,
                "False (clockwise rotor seen from upwind)",
            )?;
        }
        self.require_switch(&f, "CompElast", &[1], "1 (ElastoDyn; the flexible blades and tower are built from the ElastoDyn blade and tower files — BeamDyn blades (2) and SED (3) are not read from a deck)")?;
        let sw = Switches {
            inflow: self.require_switch(
                &f,
                "CompInflow",
                &[0, 1],
                "0 (still air), 1 (InflowWind)",
            )? == 1,
            aero: self.require_switch(&f, "CompAero", &[0, 2], "0 (none), 2 (AeroDyn)")? == 2,
            servo: self.require_switch(&f, "CompServo", &[0, 1], "0 (none), 1 (ServoDyn)")? == 1,
            sea_state: f.try_find_entry("CompSeaSt").is_some()
                && self.require_switch(&f, "CompSeaSt", &[0, 1], "0 (none), 1 (SeaState)")? == 1,
            hydro: self.require_switch(&f, "CompHydro", &[0, 1], "0 (none), 1 (HydroDyn)")? == 1,
            mooring: self.require_switch(&f, "CompMooring", &[0, 1], "0 (none), 1 (MAP++)")? == 1,
        };
        self.require_switch(&f, "CompSub", &[0], "0 (no substructure module)")?;
        self.require_switch(&f, "CompIce", &[0], "0 (no ice)")?;
        if f.try_find_entry("CompSoil").is_some() {
            self.require_switch(&f, "CompSoil", &[0], "0 (no soil)")?;
        }
        if f.try_find_entry("MHK").is_some() {
            self.require_switch(&f, "MHK", &[0], "0 (a wind turbine)")?;
        }
        if sw.aero && !sw.inflow {
            return Err(unsupported(
                &f,
                "CompInflow",
                "AeroDyn without InflowWind",
                "CompInflow = 1 with CompAero = 2",
            ));
        }
        if sw.hydro && !sw.sea_state && f.try_find_entry("CompSeaSt").is_some() {
            return Err(unsupported(
                &f,
                "CompSeaSt",
                "HydroDyn without SeaState",
                "CompSeaSt = 1 with CompHydro = 1",
            ));
        }
        let env = section(&mut self.table, "environment");
        env.insert("gravity".into(), float(f.number("Gravity")?));
        if sw.hydro {
            env.insert("water_density".into(), float(f.number("WtrDens")?));
            env.insert("water_depth".into(), float(f.number("WtrDpth")?));
        }
        if f.try_find_entry("MSL2SWL").is_some() {
            self.require_zero(&f, "MSL2SWL", "MSL2SWL = 0")?;
        }
        let air_density = f.number("AirDens")?;
        if f.try_find_entry("Linearize").is_some() {
            self.require_flag(
                &f,
                "Linearize",
                false,
                "False (linearise with `fwt-sim modes`)",
            )?;
        }
        self.ignore(
            "fst",
            &[
                "Echo",
                "AbortLevel",
                "ModCoupling",
                "InterpOrder",
                "NumCrctn",
                "RhoInf",
                "ConvTol",
                "MaxConvIter",
                "DT_UJac",
                "UJacSclFact",
                "KinVisc",
                "SpdSound",
                "Patm",
                "Pvap",
                "SumPrint",
                "SttsTime",
                "ChkptTime",
                "TabDelim",
                "OutFmt",
                "WrVTK",
            ],
        );

        let ed_path = self.named_file(&f, "EDFile")?;
        let ed = self.read(&ed_path)?;
        let (blades, hub_radius) = self.elastodyn(&ed, sw.servo, sw.hydro || sw.mooring)?;
        if sw.aero {
            let p = self.named_file(&f, "InflowFile")?;
            let ifw = self.read(&p)?;
            self.inflow(&ifw)?;
            let p = self.named_file(&f, "AeroFile")?;
            let ad = self.read(&p)?;
            self.aerodyn(&ad, blades, hub_radius, air_density)?;
        }
        if sw.servo {
            let p = self.named_file(&f, "ServoFile")?;
            let srv = self.read(&p)?;
            self.servodyn(&srv, duration, dt, sw.aero)?;
        }
        if sw.hydro {
            if sw.sea_state {
                let p = self.named_file(&f, "SeaStFile")?;
                let ss = self.read(&p)?;
                self.sea_state(&ss)?;
            }
            let p = self.named_file(&f, "HydroFile")?;
            let hd = self.read(&p)?;
            self.hydrodyn(&hd, dt)?;
        }
        if sw.mooring {
            let p = self.named_file(&f, "MooringFile")?;
            self.files.push(p.clone());
            let v = self.path_value(&p);
            section(&mut self.table, "mooring").insert("map_file".into(), v);
        }
        Ok(())
    }

    // ---- ElastoDyn ------------------------------------------------------------------------

    /// Structure, initial conditions, `[rotor]`, `[tower]`, `[blades]`, `[base_motion]`;
    /// returns the number of blades.
    fn elastodyn(
        &mut self,
        ed: &TextFile,
        servo: bool,
        floating: bool,
    ) -> Result<(usize, f64), ReadError> {
        let blades = ed.count("NumBl")?;
        if blades != 3 {
            return Err(unsupported(
                ed,
                "NumBl",
                &format!("NumBl = {blades}"),
                "3 blades",
            ));
        }
        // Degrees of freedom (PitchDOF is new in v5: absent means off).
        if ed.try_find_entry("PitchDOF").is_some() {
            self.require_flag(
                ed,
                "PitchDOF",
                false,
                "False (the pitch is prescribed by the controller)",
            )?;
        }
        let platform = [
            "PtfmSgDOF",
            "PtfmSwDOF",
            "PtfmHvDOF",
            "PtfmRDOF",
            "PtfmPDOF",
            "PtfmYDOF",
        ]
        .iter()
        .map(|n| ed.flag(n))
        .collect::<Result<Vec<_>, _>>()?;
        let base_mode = if platform.iter().all(|b| *b) {
            "free"
        } else if platform.iter().all(|b| !*b) {
            "fixed"
        } else {
            return Err(unsupported(
                ed,
                "PtfmSgDOF",
                "a subset of the platform DOFs",
                "all six platform DOFs on (floating) or all off (fixed base)",
            ));
        };
        if base_mode == "fixed" {
            section(&mut self.table, "base_motion").insert("mode".into(), text("fixed"));
        } else if !floating {
            return Err(unsupported(
                ed,
                "PtfmSgDOF",
                "free platform DOFs without HydroDyn or a mooring",
                "platform DOFs off, or HydroDyn/MAP++ on",
            ));
        }
        let gen_dof = ed.flag("GenDOF")?;
        let drivetrain = ed.flag("DrTrDOF")?;
        if drivetrain && !gen_dof {
            return Err(unsupported(
                ed,
                "DrTrDOF",
                "DrTrDOF = True with GenDOF = False",
                "DrTrDOF only with GenDOF",
            ));
        }
        let flap = [
            ed.flag("FlapDOF1")?,
            ed.flag("FlapDOF2")?,
            ed.flag("EdgeDOF")?,
        ];
        let tower_dofs = [
            ed.flag("TwFADOF1")?,
            ed.flag("TwFADOF2")?,
            ed.flag("TwSSDOF1")?,
            ed.flag("TwSSDOF2")?,
        ];
        // The yaw DOF rides on the flexible tower's top, with ServoDyn's spring and damper
        // (read there: `[tower] yaw_stiffness`, `yaw_damping`, `yaw_neutral`).
        let yaw_dof = ed.flag("YawDOF")?;
        self.yaw_dof = yaw_dof && servo && tower_dofs.iter().any(|b| *b);
        if yaw_dof && !self.yaw_dof {
            self.approximate(
                ed,
                "YawDOF", "",
                "YawDOF = True: the yaw bearing is held rigid (its DOF needs a flexible tower, TwFADOF/TwSSDOF, and ServoDyn's yaw spring; with a stiff YawSpr the yaw-bearing rotation stays tiny)",
            );
        }
        // Initial conditions.
        for n in ["OoPDefl", "IPDefl", "TTDspFA", "TTDspSS", "NacYaw"] {
            self.require_zero(
                ed,
                n,
                &format!("{n} = 0 (the flexible members start undeflected)"),
            )?;
        }
        let pitch = self.per_blade(ed, "BlPitch", blades)?;
        let azimuth = ed.number("Azimuth")?;
        let rot_speed = ed.number("RotSpeed")?;
        let initial = section(&mut self.table, "initial");
        for (key, name) in [
            ("surge", "PtfmSurge"),
            ("sway", "PtfmSway"),
            ("heave", "PtfmHeave"),
            ("roll", "PtfmRoll"),
            ("pitch", "PtfmPitch"),
            ("yaw", "PtfmYaw"),
        ] {
            let v = ed.number(name)?;
            if v != 0.0 {
                initial.insert(key.into(), float(v));
            }
        }
        // Turbine configuration that has no key: must be at the values the model assumes.
        for (n, why) in [
            ("HubCM", "HubCM = 0 (the hub mass at the rotor apex)"),
            ("AzimB1Up", "AzimB1Up = 0"),
            ("PtfmCMxt", "PtfmCMxt = 0"),
            ("PtfmCMyt", "PtfmCMyt = 0"),
            (
                "PtfmRefzt",
                "PtfmRefzt = 0 (the platform reference point on the still-water level)",
            ),
            ("NacCMyn", "NacCMyn = 0"),
            ("TipMass(1)", "no tip-brake masses"),
            ("TipMass(2)", "no tip-brake masses"),
            ("TipMass(3)", "no tip-brake masses"),
            (
                "PtfmXYIner",
                "PtfmXYIner = 0 (principal axes along the platform axes)",
            ),
            ("PtfmYZIner", "PtfmYZIner = 0"),
            ("PtfmXZIner", "PtfmXZIner = 0"),
        ] {
            if ed.try_find_entry(n).is_some() {
                self.require_zero(ed, n, why)?;
            }
        }
        for n in ["PtfmRefxt", "PtfmRefyt"] {
            if ed.try_find_entry(n).is_some() {
                self.require_zero(ed, n, &format!("{n} = 0"))?;
            }
        }
        if ed.try_find_entry("YawFrctMod").is_some() {
            self.require_switch(ed, "YawFrctMod", &[0], "0 (no yaw friction)")?;
        }
        if ed.try_find_entry("GBoxEff").is_some() && ed.number("GBoxEff")? != 100.0 {
            return Err(unsupported(
                ed,
                "GBoxEff",
                &format!("GBoxEff = {}", ed.number("GBoxEff")?),
                "100 % (losses in ServoDyn's GenEff)",
            ));
        }
        if ed.try_find_entry("Furling").is_some() {
            self.require_flag(ed, "Furling", false, "False")?;
        }
        let precone = self.per_blade(ed, "PreCone", blades)?;
        let tower_height = ed.number("TowerHt")?;
        let tower_base = ed.number("TowerBsHt")?;

        // Blade and tower files (distributed mass for the structure; the flexible members).
        let ed_blade_path = self.named_file(ed, "BldFile(1)")?;
        for k in 2..=blades {
            let p = self.named_file(ed, &format!("BldFile({k})"))?;
            if p != ed_blade_path {
                return Err(unsupported(
                    ed,
                    &format!("BldFile({k})"),
                    "different blade files",
                    "the same file for every blade",
                ));
            }
        }
        let blade = read_elastodyn_blade(&ed_blade_path)?;
        self.files.push(ed_blade_path.clone());
        let tower_path = self.named_file(ed, "TwrFile")?;
        let tower = read_elastodyn_tower(&tower_path)?;
        self.files.push(tower_path.clone());

        let mut st = Table::new();
        let mut p = Table::new();
        p.insert("mass".into(), float(ed.number("PtfmMass")?));
        p.insert(
            "center_of_mass".into(),
            floats(&[0.0, 0.0, ed.number("PtfmCMzt")?]),
        );
        p.insert(
            "inertia".into(),
            floats(&[
                ed.number("PtfmRIner")?,
                ed.number("PtfmPIner")?,
                ed.number("PtfmYIner")?,
            ]),
        );
        st.insert("platform".into(), Value::Table(p));
        let mut t = Table::new();
        t.insert("base_height".into(), float(tower_base));
        t.insert("top_height".into(), float(tower_height));
        let dist = distributed_mass(
            ed.count("TwrNodes")?,
            tower.mass_factor,
            tower
                .stations
                .iter()
                .map(|s| (s.height_fraction, s.mass_density)),
        );
        t.insert("distribution".into(), Value::Table(dist));
        st.insert("tower".into(), Value::Table(t));
        let mut n = Table::new();
        n.insert("mass".into(), float(ed.number("NacMass")?));
        n.insert(
            "center_of_mass".into(),
            floats(&[ed.number("NacCMxn")?, 0.0, ed.number("NacCMzn")?]),
        );
        n.insert("yaw_inertia".into(), float(ed.number("NacYIner")?));
        n.insert("yaw_bearing_mass".into(), float(ed.number("YawBrMass")?));
        st.insert("nacelle".into(), Value::Table(n));
        let mut r = Table::new();
        r.insert("blades".into(), int(blades as i64));
        r.insert("tip_radius".into(), float(ed.number("TipRad")?));
        r.insert("hub_radius".into(), float(ed.number("HubRad")?));
        r.insert("precone_deg".into(), float(precone));
        r.insert("shaft_tilt_deg".into(), float(ed.number("ShftTilt")?));
        r.insert("overhang".into(), float(ed.number("OverHang")?));
        r.insert("twr2shft".into(), float(ed.number("Twr2Shft")?));
        r.insert("azimuth_deg".into(), float(0.0));
        r.insert("hub_mass".into(), float(ed.number("HubMass")?));
        r.insert("hub_inertia".into(), float(ed.number("HubIner")?));
        let bd = distributed_mass(
            ed.count("BldNodes")?,
            blade.mass_factor,
            blade
                .stations
                .iter()
                .map(|s| (s.span_fraction, s.mass_density)),
        );
        r.insert("blade".into(), Value::Table(bd));
        st.insert("rotor".into(), Value::Table(r));
        self.table.insert("structure".into(), Value::Table(st));

        // [rotor]: the drivetrain and the rotor's initial state.
        let rotor = section(&mut self.table, "rotor");
        rotor.insert("gearbox_ratio".into(), float(ed.number("GBRatio")?));
        rotor.insert("generator_inertia".into(), float(ed.number("GenIner")?));
        rotor.insert("speed".into(), text(if gen_dof { "free" } else { "held" }));
        rotor.insert("initial_speed".into(), text(format!("{rot_speed} rpm")));
        if azimuth != 0.0 {
            rotor.insert("initial_azimuth".into(), text(format!("{azimuth} deg")));
        }
        rotor.insert("pitch".into(), text(format!("{pitch} deg")));
        rotor.insert(
            "imu_offset".into(),
            floats(&[
                ed.number("NcIMUxn")?,
                ed.number("NcIMUyn")?,
                ed.number("NcIMUzn")?,
            ]),
        );
        if drivetrain {
            rotor.insert("drivetrain_stiffness".into(), float(ed.number("DTTorSpr")?));
            rotor.insert("drivetrain_damping".into(), float(ed.number("DTTorDmp")?));
        }
        if !servo {
            rotor.insert("generator_efficiency".into(), float(1.0));
        }

        // The flexible members.
        let top_mass = ed.number("NacMass")?
            + ed.number("HubMass")?
            + ed.number("YawBrMass")?
            + blades as f64 * blade_mass(&blade, ed.number("TipRad")? - ed.number("HubRad")?);
        if tower_dofs.iter().any(|b| *b) {
            let f1 = tower_first_frequency(&tower, tower_height - tower_base, top_mass)
                .ok_or_else(|| tower_mode_error(ed, &tower_path))?;
            let zeta = 0.5 * (tower.damping_percent[0] + tower.damping_percent[2]) / 100.0;
            let beta = zeta / (PI * f1);
            let mut tw = Table::new();
            tw.insert("model".into(), text("flexible"));
            tw.insert("elastodyn_tower".into(), self.path_value(&tower_path));
            tw.insert("elements_per_interval".into(), int(2));
            tw.insert("substructures".into(), int(11));
            tw.insert("modes".into(), float(0.125));
            tw.insert("damping".into(), floats(&[0.0, beta, beta, 0.0]));
            tw.insert("torsional_stiffness_scale".into(), float(1000.0));
            self.table.insert("tower".into(), Value::Table(tw));
            let on: Vec<&str> = ["TwFADOF1", "TwFADOF2", "TwSSDOF1", "TwSSDOF2"]
                .iter()
                .zip(tower_dofs)
                .filter(|(_, b)| *b)
                .map(|(n, _)| *n)
                .collect();
            self.approximate(
                ed,
                on[0], "tower",
                format!(
                    "{} = True: the tower is a flexible Craig-Bampton beam chain from {} (all bending modes, torsion stiffened x1000 as ElastoDyn has none), damping stiffness-proportional beta = zeta / (pi f1) = {beta:.3e} s from TwrFADmp/TwrSSDmp {:.2} % at the Rayleigh estimate f1 = {f1:.3} Hz of its first fore-aft mode",
                    on.join("/"),
                    tower_path.display(),
                    zeta * 100.0
                ),
            );
        }
        if flap.iter().any(|b| *b) {
            let length = ed.number("TipRad")? - ed.number("HubRad")?;
            let f1 = blade_first_flap_frequency(&blade, length)
                .ok_or_else(|| blade_mode_error(ed, &ed_blade_path))?;
            let zeta = blade.damping_percent[0] / 100.0;
            let beta = zeta / (PI * f1);
            let mut bl = Table::new();
            bl.insert("model".into(), text("flexible"));
            bl.insert("elastodyn_blade".into(), self.path_value(&ed_blade_path));
            bl.insert("substructures".into(), int(10));
            bl.insert("modes".into(), float(0.125));
            bl.insert("shear_deformation".into(), Value::Boolean(false));
            bl.insert("torsional_stiffness_scale".into(), float(1000.0));
            // ElastoDyn's blade file has no EA, GJ or section inertias: stated ratios (the
            // NREL 5-MW BeamDyn blade's mid-span values) and the blade's damping as above.
            bl.insert("axial_per_bending".into(), float(AXIAL_PER_BENDING));
            bl.insert("torsion_per_bending".into(), float(TORSION_PER_BENDING));
            bl.insert(
                "polar_gyration_squared".into(),
                float(POLAR_GYRATION_SQUARED),
            );
            bl.insert("damping".into(), floats(&[0.0, beta, beta, 0.0]));
            self.table.insert("blades".into(), Value::Table(bl));
            self.approximate(
                ed,
                "FlapDOF1", "blades",
                format!(
                    "FlapDOF1/FlapDOF2/EdgeDOF: the blades are flexible Craig-Bampton beam chains from {} (all bending modes; EA = {AXIAL_PER_BENDING} x max EI, GJ = {TORSION_PER_BENDING} x min EI then x1000, i_z = {POLAR_GYRATION_SQUARED} m^2 x rho, as ElastoDyn's file has none), damping stiffness-proportional beta = {beta:.3e} s from BldFlDmp(1) {:.3} % at the Rayleigh estimate f1 = {f1:.3} Hz of the first flap mode",
                    ed_blade_path.display(),
                    zeta * 100.0
                ),
            );
        }
        self.ignore(
            "ElastoDyn",
            &[
                "Echo",
                "Method",
                "DT",
                "TeetDOF",
                "TeetDefl",
                "UndSling",
                "Delta3",
                "ShftGagL",
                "PBrIner",
                "BlPIner",
                "HubIner_Teeter",
                "TeetMod",
                "SumPrint",
                "OutFile",
                "TabDelim",
                "OutFmt",
                "TStart",
                "DecFact",
                "NTwGages",
                "NBlGages",
                "OutList",
            ],
        );
        Ok((blades, ed.number("HubRad")?))
    }

    // ---- InflowWind -----------------------------------------------------------------------

    fn inflow(&mut self, ifw: &TextFile) -> Result<(), ReadError> {
        let kind =
            self.require_switch(ifw, "WindType", &[1, 3], "1 (steady) or 3 (TurbSim .bts)")?;
        self.require_zero(ifw, "PropagationDir", "PropagationDir = 0 (wind along +x)")?;
        self.require_zero(ifw, "VFlowAng", "VFlowAng = 0")?;
        let wind = section(&mut self.table, "wind");
        if kind == 1 {
            let speed = ifw.number("HWindSpeed")?;
            let exponent = ifw.number("PLexp")?;
            if exponent == 0.0 {
                wind.insert("type".into(), text("uniform"));
                wind.insert("speed".into(), float(speed));
            } else {
                wind.insert("type".into(), text("power_law"));
                wind.insert("speed".into(), float(speed));
                wind.insert("ref_height".into(), float(ifw.number("RefHt")?));
                wind.insert("exponent".into(), float(exponent));
            }
        } else {
            let p = self.named_file(ifw, "FileName_BTS")?;
            self.files.push(p.clone());
            let v = self.path_value(&p);
            let wind = section(&mut self.table, "wind");
            wind.insert("type".into(), text("bts"));
            wind.insert("file".into(), v);
        }
        if ifw.try_find_entry("VelInterpCubic").is_some() {
            self.require_flag(ifw, "VelInterpCubic", false, "False (linear in time)")?;
        }
        self.ignore(
            "InflowWind",
            &[
                "Echo",
                "NWindVel",
                "WindVxiList",
                "WindVyiList",
                "WindVziList",
                "SumPrint",
                "OutList",
            ],
        );
        Ok(())
    }

    // ---- AeroDyn --------------------------------------------------------------------------

    fn aerodyn(
        &mut self,
        ad: &TextFile,
        blades: usize,
        hub_radius: f64,
        air_density_fst: f64,
    ) -> Result<(), ReadError> {
        // AeroDyn v5 names; older files (WakeMod, AFAeroMod) are refused by name below.
        if ad.try_find_entry("Wake_Mod").is_none() {
            return Err(ad.error(0, "Wake_Mod", "entry not found: an AeroDyn file of OpenFAST v4/v5 is expected (WakeMod/AFAeroMod of older versions are not read)"));
        }
        self.require_switch(ad, "Wake_Mod", &[1], "1 (BEMT)")?;
        self.require_switch(ad, "TwrPotent", &[0], "0 (no tower influence on the rotor)")?;
        self.require_switch(ad, "TwrShadow", &[0], "0 (no tower shadow)")?;
        self.require_flag(ad, "TwrAero", false, "False (no tower aerodynamic loads)")?;
        for n in [
            "CavitCheck",
            "NacelleDrag",
            "CompAA",
            "TFinAero",
            "Buoyancy",
            "FrozenWake",
        ] {
            if ad.try_find_entry(n).is_some() {
                self.require_flag(ad, n, false, "False")?;
            }
        }
        self.require_switch(ad, "BEM_Mod", &[1], "1 (legacy NoSweepPitchTwist)")?;
        let skew = self.require_switch(
            ad,
            "Skew_Mod",
            &[0, 1],
            "0 (none) or 1 (Pitt/Peters skewed-wake correction)",
        )?;
        if ad.try_find_entry("SkewMomCorr").is_some() {
            self.require_flag(ad, "SkewMomCorr", false, "False")?;
        }
        if ad.try_find_entry("SectAvg").is_some() {
            self.require_flag(ad, "SectAvg", false, "False (no sector averaging)")?;
        }
        let dbemt = self.require_switch(
            ad,
            "DBEMT_Mod",
            &[0, 2],
            "0 (no dynamic inflow) or 2 (Oye, time-dependent tau1)",
        )?;
        let ua = self.require_switch(
            ad,
            "UA_Mod",
            &[0, 6],
            "0 (quasi-steady) or 6 (Oye dynamic stall)",
        )?;
        self.require_switch(ad, "AFTabMod", &[1], "1 (one table per airfoil)")?;
        for (n, col) in [
            ("InCol_Alfa", 1),
            ("InCol_Cl", 2),
            ("InCol_Cd", 3),
            ("InCol_Cm", 4),
        ] {
            self.require_switch(
                ad,
                n,
                &[col],
                &format!("{n} = {col} (alpha, Cl, Cd, Cm in columns 1-4)"),
            )?;
        }
        if ad.try_find_entry("UAStartRad").is_some() {
            self.require_zero(ad, "UAStartRad", "UAStartRad = 0")?;
        }
        if ad.try_find_entry("UAEndRad").is_some() && ad.number("UAEndRad")? != 1.0 {
            return Err(unsupported(ad, "UAEndRad", "UAEndRad != 1", "UAEndRad = 1"));
        }
        for n in ["VolHub", "VolNac"] {
            if ad.try_find_entry(n).is_some() {
                self.require_zero(ad, n, &format!("{n} = 0 (no buoyancy in air)"))?;
            }
        }
        let ad_density = ad.number("AirDens")?;
        if ad_density != air_density_fst {
            self.approximate(ad, "AirDens", "aero.air_density", format!("AeroDyn AirDens = {ad_density} differs from the .fst's {air_density_fst}: the .fst's is used (as OpenFAST v5)"));
        }
        // Airfoils and blade file: read by fwt-aero from the rotor table below.
        let n_af = ad.count("NumAFfiles")?;
        let first = ad.find_entry("AFNames")?;
        let mut airfoils = Vec::with_capacity(n_af);
        for k in 0..n_af {
            let i = first + k;
            let line = ad
                .lines
                .get(i)
                .ok_or_else(|| ad.error(i + 1, "AFNames", "file ends here"))?;
            let named = leading_string(line);
            let p = self.file_at(ad, i, "AFNames", &named)?;
            self.files.push(p.clone());
            airfoils.push(self.path_value(&p));
        }
        let blade_file = self.named_file(ad, "ADBlFile(1)")?;
        for k in 2..=blades {
            let p = self.named_file(ad, &format!("ADBlFile({k})"))?;
            if p != blade_file {
                return Err(unsupported(
                    ad,
                    &format!("ADBlFile({k})"),
                    "different blade files",
                    "the same file for every blade",
                ));
            }
        }
        self.files.push(blade_file.clone());
        let mut rotor = Table::new();
        rotor.insert("n_blades".into(), int(blades as i64));
        rotor.insert("hub_radius".into(), float(hub_radius));
        rotor.insert("airfoils".into(), Value::Array(airfoils));
        rotor.insert("aerodyn_blade_file".into(), self.path_value(&blade_file));
        let mut model = Table::new();
        model.insert("dynamic_inflow".into(), Value::Boolean(dbemt == 2));
        model.insert("dynamic_stall".into(), Value::Boolean(ua == 6));
        model.insert("skewed_wake".into(), Value::Boolean(skew == 1));
        model.insert("tip_loss".into(), Value::Boolean(ad.flag("TipLoss")?));
        model.insert("hub_loss".into(), Value::Boolean(ad.flag("HubLoss")?));
        model.insert(
            "tangential_induction".into(),
            Value::Boolean(ad.flag("TanInd")?),
        );
        model.insert("axial_drag".into(), Value::Boolean(ad.flag("AIDrag")?));
        model.insert("tangential_drag".into(), Value::Boolean(ad.flag("TIDrag")?));
        model.insert("use_cm".into(), Value::Boolean(ad.flag("UseBlCm")?));
        let aero = section(&mut self.table, "aero");
        aero.insert("rotor".into(), Value::Table(rotor));
        aero.insert("air_density".into(), float(air_density_fst));
        aero.insert("model".into(), Value::Table(model));
        self.ignore(
            "AeroDyn",
            &[
                "Echo",
                "DTAero",
                "KinVisc",
                "SpdSound",
                "Patm",
                "Pvap",
                "SkewRedistr_Mod",
                "SkewRedistrFactor",
                "IndToler",
                "MaxIter",
                "tau1_const",
                "AoA34",
                "FLookup",
                "IntegrationMethod",
                "InCol_Cpmin",
                "NumTwrNds (tower table)",
                "SumPrint",
                "NBlOuts",
                "NTwOuts",
                "OutList",
            ],
        );
        Ok(())
    }

    // ---- ServoDyn -------------------------------------------------------------------------

    fn servodyn(
        &mut self,
        srv: &TextFile,
        duration: f64,
        dt: f64,
        aero: bool,
    ) -> Result<(), ReadError> {
        let pc = self.require_switch(
            srv,
            "PCMode",
            &[0, 5],
            "0 (fixed pitch) or 5 (Bladed DLL: ROSCO)",
        )?;
        let vs = self.require_switch(
            srv,
            "VSContrl",
            &[0, 5],
            "0 (no torque control) or 5 (Bladed DLL: ROSCO)",
        )?;
        if pc != vs {
            return Err(unsupported(
                srv,
                "VSContrl",
                &format!("PCMode = {pc} with VSContrl = {vs}"),
                "both 5 (ROSCO) or both 0",
            ));
        }
        // Percent to fraction by shifting the decimal exponent of the written number, so that
        // "94.4" gives the f64 nearest 0.944 (94.4 / 100 is one ulp above it).
        let (token, line) = srv.token("GenEff")?;
        let percent = srv.number("GenEff")?;
        let eff = if token.chars().all(|c| c.is_ascii_digit() || c == '.') {
            format!("{token}e-2").parse().unwrap_or(percent / 100.0)
        } else {
            percent / 100.0
        };
        if !(eff > 0.0 && eff <= 1.0) {
            return Err(srv.error(
                line + 1,
                "GenEff",
                format!("must be in (0, 100] %, got {}", eff * 100.0),
            ));
        }
        section(&mut self.table, "rotor").insert("generator_efficiency".into(), float(eff));
        if pc == 5 {
            if !aero {
                return Err(unsupported(
                    srv,
                    "PCMode",
                    "a controller without AeroDyn",
                    "CompAero = 2 with a controller",
                ));
            }
            self.require_zero(srv, "TPCOn", "TPCOn = 0 (the controller on from the start)")?;
            if srv.flag("GenTiStr")? {
                self.require_zero(
                    srv,
                    "TimGenOn",
                    "TimGenOn = 0 (the generator on from the start)",
                )?;
            } else {
                return Err(unsupported(
                    srv,
                    "GenTiStr",
                    "GenTiStr = False",
                    "True with TimGenOn = 0",
                ));
            }
            if srv.flag("GenTiStp")? && srv.number("TimGenOf")? < duration {
                return Err(unsupported(
                    srv,
                    "TimGenOf",
                    "a generator shut-down within TMax",
                    "TimGenOf >= TMax",
                ));
            }
            for k in 1..=3 {
                let n = format!("TPitManS({k})");
                if srv.number(&n)? < duration {
                    return Err(unsupported(
                        srv,
                        &n,
                        "a pitch manoeuvre within TMax",
                        "TPitManS >= TMax",
                    ));
                }
            }
            if let Some(v) = srv.number_or_default("DLL_DT")?
                && (v - dt).abs() > 1e-12 * dt
            {
                return Err(unsupported(
                    srv,
                    "DLL_DT",
                    &format!("DLL_DT = {v}"),
                    "\"default\" or DT (the controller runs every step)",
                ));
            }
            if let Some(v) = srv.number_or_default("DT")?
                && (v - dt).abs() > 1e-12 * dt
            {
                return Err(unsupported(
                    srv,
                    "DT",
                    &format!("DT = {v}"),
                    "\"default\" or the .fst's DT",
                ));
            }
            if srv.try_find_entry("DLL_Ramp").is_some() {
                self.require_flag(srv, "DLL_Ramp", false, "False")?;
            }
            if srv.number("BPCutoff")? < 1.0e3 {
                return Err(unsupported(
                    srv,
                    "BPCutoff",
                    &format!("BPCutoff = {}", srv.number("BPCutoff")?),
                    "no blade-pitch filter (>= 1000 Hz)",
                ));
            }
            self.require_switch(srv, "Ptch_Cntrl", &[0], "0 (collective pitch)")?;
            let params = self.named_file(srv, "DLL_InFile")?;
            self.files.push(params.clone());
            let library = srv.string("DLL_FileName")?;
            let library_path = srv.path.parent().unwrap_or(Path::new(".")).join(&library);
            let v = self.path_value(&params);
            let procedure = srv
                .string("DLL_ProcName")
                .unwrap_or_else(|_| "DISCON".into());
            let control = section(&mut self.table, "control");
            control.insert("parameters".into(), v);
            if library_path.is_file() {
                // The deck's own controller library, called through the DISCON interface.
                let lib = self.path_value(&library_path);
                let control = section(&mut self.table, "control");
                control.insert("controller".into(), text("library"));
                control.insert("library".into(), lib);
                control.insert("procedure".into(), text(procedure));
                self.files.push(library_path);
            } else {
                section(&mut self.table, "control").insert("controller".into(), text("native"));
                self.ignore("ServoDyn", &["DLL_ProcName (no library)"]);
                self.approximate(
                    srv,
                    "DLL_FileName",
                    "control",
                    format!("the Bladed-DLL controller \"{library}\" is not at {}: the native ROSCO (fwt-control, validated against the ROSCO library) runs on DLL_InFile; place the library there, or `--set control.controller=library --set control.library=PATH`", library_path.display()),
                );
            }
        }
        self.require_switch(srv, "HSSBrMode", &[0], "0 (no HSS brake)")?;
        self.require_switch(srv, "YCMode", &[0], "0 (no yaw control)")?;
        if self.yaw_dof {
            let stiffness = srv.number("YawSpr")?;
            if !(stiffness > 0.0) {
                return Err(unsupported(
                    srv,
                    "YawSpr",
                    &format!("YawSpr = {stiffness} with YawDOF = True (a free yaw bearing)"),
                    "YawSpr > 0",
                ));
            }
            let tw = section(&mut self.table, "tower");
            tw.insert("yaw_stiffness".into(), float(stiffness));
            tw.insert("yaw_damping".into(), float(srv.number("YawDamp")?));
            tw.insert("yaw_neutral".into(), float(srv.number("YawNeut")?));
        } else {
            self.ignore("ServoDyn", &["YawNeut/YawSpr/YawDamp (no yaw DOF)"]);
        }
        if srv.try_find_entry("AfCmode").is_some() {
            self.require_switch(srv, "AfCmode", &[0], "0")?;
        }
        if srv.try_find_entry("CCmode").is_some() {
            self.require_switch(srv, "CCmode", &[0], "0")?;
        }
        for n in ["NumBStC", "NumNStC", "NumTStC", "NumSStC"] {
            if srv.try_find_entry(n).is_some() {
                self.require_zero(srv, n, "no structural control")?;
            }
        }
        self.ignore(
            "ServoDyn",
            &[
                "Echo",
                "PitNeut/PitSpr/PitDamp (PitchDOF off)",
                "PitManRat",
                "BlPitchF",
                "GenModel",
                "SpdGenOn",
                "VS_*",
                "SIG_*",
                "TEC_*",
                "THSSBrDp",
                "HSSBrDT",
                "HSSBrTqF",
                "TYCOn",
                "TYawManS",
                "YawManRat",
                "NacYawF",
                "NacYaw_North",
                "Ptch_SetPnt..Ptch_Max/Gain_OM/... (ROSCO reads DISCON.IN)",
                "SumPrint",
                "OutFile",
                "TabDelim",
                "OutFmt",
                "TStart",
                "OutList",
            ],
        );
        Ok(())
    }

    // ---- SeaState -------------------------------------------------------------------------

    fn sea_state(&mut self, ss: &TextFile) -> Result<(), ReadError> {
        let mode = self.require_switch(
            ss,
            "WaveMod",
            &[0, 2],
            "0 (still water) or 2 (JONSWAP/Pierson-Moskowitz)",
        )?;
        self.require_switch(ss, "WaveStMod", &[0], "0 (no stretching)")?;
        if ss.try_find_entry("WvCrntMod").is_some() {
            self.require_switch(ss, "WvCrntMod", &[0], "0")?;
        }
        self.require_switch(ss, "WaveDirMod", &[0], "0 (long-crested, no spreading)")?;
        self.require_flag(ss, "WvDiffQTF", false, "False (first-order waves)")?;
        self.require_flag(ss, "WvSumQTF", false, "False (first-order waves)")?;
        if ss.try_find_entry("ConstWaveMod").is_some() {
            self.require_switch(ss, "ConstWaveMod", &[0], "0")?;
        }
        self.require_switch(ss, "CurrMod", &[0], "0 (no current)")?;
        if ss.try_find_entry("MCFD").is_some() {
            self.require_zero(ss, "MCFD", "MCFD = 0 (no MacCamy-Fuchs correction)")?;
        }
        for n in ["WtrDens", "WtrDpth", "MSL2SWL"] {
            if ss.number_or_default(n)?.is_some() {
                self.approximate(
                    ss,
                    n,
                    "environment",
                    format!("SeaState {n} given: the .fst's value is used"),
                );
            }
        }
        if mode == 2 {
            let t_max = ss.number("WaveTMax")?;
            let lo = ss.number("WvLowCOff")?;
            let hi = ss.number("WvHiCOff")?;
            let step = 2.0 * PI / t_max;
            let count = ((hi - lo) / step).round().max(1.0) as i64;
            let seed = ss.number("WaveSeed(1)")?;
            let waves = section(&mut self.table, "waves");
            waves.insert("hs".into(), float(ss.number("WaveHs")?));
            waves.insert("tp".into(), float(ss.number("WaveTp")?));
            if let Some(g) = ss.number_or_default("WavePkShp")? {
                waves.insert("gamma".into(), float(g));
            }
            waves.insert("omega_min".into(), float(lo));
            waves.insert("omega_max".into(), float(hi));
            waves.insert("count".into(), int(count));
            waves.insert("seed".into(), int(seed.abs() as i64));
            waves.insert("heading".into(), float(ss.number("WaveDir")?));
            self.approximate(
                ss,
                "WaveSeed(1)", "waves",
                format!(
                    "OpenFAST's random phases (WaveSeed {}, RANLUX{}) cannot be reproduced: the sea state is synthesised by fwt-hydro with the same spectrum, band and frequency step (2 pi / WaveTMax, {count} components), seed {}, deterministic amplitudes; give OpenFAST's very record with `--set 'waves={{components=\"<run>_wave_components.csv\"}}'`",
                    seed,
                    if ss.flag("WaveNDAmp").unwrap_or(false) { ", normally distributed amplitudes" } else { "" },
                    seed.abs() as i64
                ),
            );
        }
        self.ignore(
            "SeaState",
            &[
                "Echo",
                "X_HalfWidth",
                "Y_HalfWidth",
                "Z_Depth",
                "NX",
                "NY",
                "NZ",
                "WaveDT",
                "WaveDirSpread",
                "WaveNDir",
                "WaveDirRange",
                "WvKinFile",
                "SeaStSum",
                "OutList",
            ],
        );
        Ok(())
    }

    // ---- HydroDyn -------------------------------------------------------------------------

    fn hydrodyn(&mut self, hd: &TextFile, dt: f64) -> Result<(), ReadError> {
        self.require_switch(hd, "PotMod", &[1], "1 (WAMIT potential flow)")?;
        let exctn = self.require_switch(
            hd,
            "ExctnMod",
            &[0, 1, 2],
            "0 (none), 1 (frequency synthesis) or 2 (state space .ssexctn)",
        )?;
        if hd.try_find_entry("ExctnDisp").is_some() {
            self.require_switch(
                hd,
                "ExctnDisp",
                &[0],
                "0 (excitation at the undisplaced position)",
            )?;
        }
        if hd.try_find_entry("PtfmYMod").is_some() {
            self.require_switch(hd, "PtfmYMod", &[0], "0 (static reference yaw)")?;
        }
        if hd.try_find_entry("PtfmRefY").is_some() {
            self.require_zero(hd, "PtfmRefY", "PtfmRefY = 0")?;
        }
        let rdtn = self.require_switch(
            hd,
            "RdtnMod",
            &[0, 1, 2],
            "0 (none), 1 (convolution) or 2 (state space .ss)",
        )?;
        self.require_switch(hd, "NBody", &[1], "one WAMIT body")?;
        for n in [
            "PtfmRefxt",
            "PtfmRefyt",
            "PtfmRefzt",
            "PtfmRefztRot",
            "NAddDOF",
        ] {
            if hd.try_find_entry(n).is_some() {
                self.require_zero(hd, n, &format!("{n} = 0"))?;
            }
        }
        for n in ["MnDrift", "NewmanApp", "DiffQTF", "SumQTF"] {
            self.require_switch(hd, n, &[0], "0 (no second-order forces)")?;
        }
        // AddF0, AddCLin, AddBLin, AddBQuad: all zero.
        for n in ["AddF0", "AddCLin", "AddBLin", "AddBQuad"] {
            let i = hd.find_entry(n)?;
            for r in 0..6 {
                let count = if n == "AddF0" { 1 } else { 6 };
                let v = hd.leading_numbers(i + r, count, n)?;
                if v.iter().any(|x| *x != 0.0) {
                    return Err(hd.error(i + r + 1, n, format!("non-zero additional {n} is not supported; supported: zeros (add a linear law with [mooring] stiffness/damping)")));
                }
            }
        }
        self.require_switch(hd, "WaveDisp", &[0], "0 (undisplaced members)")?;
        self.require_switch(hd, "AMMod", &[0], "0")?;
        self.require_switch(hd, "HstMod", &[0], "0")?;
        let pot = self.named_file_root(hd, "PotFile")?;
        let mut h = Table::new();
        h.insert("potential_file".into(), self.path_value(&pot));
        h.insert("wamit_ulen".into(), float(hd.number("WAMITULEN")?));
        h.insert("displaced_volume".into(), float(hd.number("PtfmVol0")?));
        h.insert(
            "centre_of_buoyancy_xy".into(),
            floats(&[hd.number("PtfmCOBxt")?, hd.number("PtfmCOByt")?]),
        );
        match rdtn {
            0 => {
                h.insert("radiation".into(), text("none"));
            }
            1 => {
                h.insert("radiation".into(), text("convolution"));
                h.insert("kernel_t_max".into(), float(hd.number("RdtnTMax")?));
                h.insert(
                    "kernel_dt".into(),
                    float(hd.number_or_default("RdtnDT")?.unwrap_or(dt)),
                );
            }
            _ => {
                h.insert("radiation".into(), text("state-space"));
                let ss = PathBuf::from(format!("{}.ss", pot.display()));
                if !ss.is_file() {
                    return Err(hd.error(
                        hd.find_entry("RdtnMod")? + 1,
                        "RdtnMod",
                        format!("RdtnMod = 2 needs {}", ss.display()),
                    ));
                }
                h.insert("state_space_file".into(), self.path_value(&ss));
            }
        }
        // Strip-theory members: drag only (PropPot = TRUE).
        let members = self.drag_members(hd)?;
        if !members.is_empty() {
            h.insert("drag_members".into(), Value::Array(members));
        }
        self.table.insert("hydro".into(), Value::Table(h));
        if exctn == 0 {
            self.table.remove("waves");
        } else if exctn == 2 {
            let p = PathBuf::from(format!("{}.ssexctn", pot.display()));
            if !p.is_file() {
                return Err(hd.error(
                    hd.find_entry("ExctnMod")? + 1,
                    "ExctnMod",
                    format!("ExctnMod = 2 needs {}", p.display()),
                ));
            }
            let v = self.path_value(&p);
            if let Some(Value::Table(w)) = self.table.get_mut("waves") {
                w.insert("excitation".into(), text("state_space"));
                w.insert("excitation_file".into(), v);
            }
        } else if let Some(Value::Table(w)) = self.table.get_mut("waves") {
            w.insert("excitation".into(), text("frequency"));
        }
        self.ignore(
            "HydroDyn",
            &[
                "Echo",
                "ExctnCutOff",
                "PtfmYCutOff",
                "NExctnHdg",
                "NBodyMod",
                "HDSum",
                "OutAll",
                "OutSwtch",
                "OutFmt",
                "OutSFmt",
                "OutList",
                "NMOutputs",
                "NJOutputs",
            ],
        );
        Ok(())
    }

    /// The WAMIT root of `PotFile`: `<root>.1`, `.3`, `.hst` must exist.
    fn named_file_root(&self, hd: &TextFile, name: &str) -> Result<PathBuf, ReadError> {
        let i = hd.find_entry(name)?;
        let named = leading_string(&hd.lines[i]);
        let root = hd.path.parent().unwrap_or(Path::new(".")).join(&named);
        for ext in ["1", "3", "hst"] {
            let p = PathBuf::from(format!("{}.{ext}", root.display()));
            if !p.is_file() {
                return Err(hd.error(i + 1, name, format!("WAMIT file {} not found", p.display())));
            }
        }
        Ok(root)
    }

    fn drag_members(&mut self, hd: &TextFile) -> Result<Vec<Value>, ReadError> {
        let table_after = |name: &str| -> Result<(usize, usize), ReadError> {
            let i = hd.find_entry(name)?;
            Ok((i, hd.count(name)?))
        };
        let (ia, n_ax) = table_after("NAxCoef")?;
        let mut ax = Vec::new(); // (id, AxCd, AxCa, AxCp, AxFDMod)
        for k in 0..n_ax {
            let v = hd.leading_numbers(ia + 3 + k, 5, "axial coefficients")?;
            ax.push(v);
        }
        let (ij, n_j) = table_after("NJoints")?;
        let mut joints = Vec::new();
        for k in 0..n_j {
            let v = hd.leading_numbers(ij + 3 + k, 6, "member joints")?;
            if v[5] != 0.0 {
                return Err(hd.error(
                    ij + 4 + k,
                    "JointOvrlp",
                    "joint overlap is not supported; supported: 0",
                ));
            }
            joints.push(v);
        }
        let (ip, n_p) = table_after("NPropSetsCyl")?;
        let mut props = Vec::new();
        for k in 0..n_p {
            props.push(hd.leading_numbers(ip + 3 + k, 3, "cylindrical member properties")?);
        }
        // Rectangular property sets matter only to members with MSecGeom = 2, refused below.
        let simple = hd.find_line(0, "SIMPLE CYLINDRICAL-MEMBER", "SimplCd")?;
        let sc = hd.leading_numbers(simple + 3, 12, "SimplCd")?;
        let (simpl_cd, simpl_cdmg) = (sc[0], sc[1]);
        let (im, n_m) = table_after("NMembers")?;
        let mut out = Vec::new();
        for k in 0..n_m {
            let line_no = im + 3 + k;
            let line = hd
                .lines
                .get(line_no)
                .ok_or_else(|| hd.error(line_no + 1, "members", "file ends here"))?;
            let tokens: Vec<&str> = line.split_whitespace().collect();
            if tokens.len() < 11 {
                return Err(hd.error(
                    line_no + 1,
                    "members",
                    format!(
                        "expected 11 columns (MemberID .. PropPot), found {}",
                        tokens.len()
                    ),
                ));
            }
            let num = |t: &str, what: &str| {
                fwt_core::openfast_file::parse_number(t)
                    .ok_or_else(|| hd.error(line_no + 1, what, format!("not a number: \"{t}\"")))
            };
            let (j1, j2) = (num(tokens[1], "MJointID1")?, num(tokens[2], "MJointID2")?);
            let (p1, p2) = (
                num(tokens[3], "MPropSetID1")?,
                num(tokens[4], "MPropSetID2")?,
            );
            let geom = num(tokens[5], "MSecGeom")?;
            let div = num(tokens[7], "MDivSize")?;
            let coef_mod = num(tokens[8], "MCoefMod")?;
            let prop_pot = matches!(tokens[10].to_ascii_lowercase().as_str(), "true" | "t");
            if !prop_pot {
                return Err(hd.error(line_no + 1, "PropPot", "members with Morison inertia (PropPot = FALSE) are not supported; supported: PropPot = TRUE (potential flow for the body, drag on the member)"));
            }
            if geom != 1.0 {
                return Err(hd.error(
                    line_no + 1,
                    "MSecGeom",
                    "rectangular members are not supported; supported: 1 (cylinder)",
                ));
            }
            if coef_mod != 1.0 {
                return Err(hd.error(line_no + 1, "MCoefMod", "depth- or member-based coefficients are not supported; supported: 1 (simple table)"));
            }
            if p1 != p2 {
                return Err(hd.error(
                    line_no + 1,
                    "MPropSetID2",
                    "tapered members are not supported; supported: MPropSetID1 = MPropSetID2",
                ));
            }
            let find = |rows: &Vec<Vec<f64>>, id: f64, what: &str| -> Result<Vec<f64>, ReadError> {
                rows.iter()
                    .find(|r| r[0] == id)
                    .cloned()
                    .ok_or_else(|| hd.error(line_no + 1, what, format!("no entry with ID {id}")))
            };
            let a = find(&joints, j1, "MJointID1")?;
            let b = find(&joints, j2, "MJointID2")?;
            let prop = find(&props, p1, "MPropSetID1")?;
            let axa = find(&ax, a[4], "JointAxID")?;
            let axb = find(&ax, b[4], "JointAxID")?;
            if axa[1] != axb[1] || axa[4] != 0.0 || axb[4] != 0.0 {
                return Err(hd.error(
                    line_no + 1,
                    "JointAxID",
                    "the two joints must share AxCd with AxFDMod = 0",
                ));
            }
            if simpl_cdmg != simpl_cd && self.has_marine_growth(hd)? {
                return Err(hd.error(simple + 4, "SimplCdMG", "marine growth is not supported"));
            }
            let length =
                ((b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2) + (b[3] - a[3]).powi(2)).sqrt();
            let strips = (length / div).ceil().max(1.0) as i64;
            let mut m = Table::new();
            m.insert("start".into(), floats(&a[1..4]));
            m.insert("end".into(), floats(&b[1..4]));
            m.insert("diameter".into(), float(prop[1]));
            m.insert("cd_transverse".into(), float(simpl_cd));
            m.insert("cd_axial".into(), float(axa[1]));
            m.insert("strips".into(), int(strips));
            out.push(Value::Table(m));
        }
        if hd.try_find_entry("NFillGroups").is_some() {
            self.require_zero(hd, "NFillGroups", "no filled members")?;
        }
        Ok(out)
    }

    fn has_marine_growth(&self, hd: &TextFile) -> Result<bool, ReadError> {
        Ok(hd.try_find_entry("NMGDepths").is_some() && hd.count("NMGDepths")? > 0)
    }
}

/// ElastoDyn's blade file lacks EA, GJ and section inertias; a flexible blade from it uses these
/// ratios (`MissingBladeProperties::Ratios`): EA = 0.5 x max(EI) (1/m^2), GJ = 0.3 x min(EI),
/// i_z = 2 m^2 x rho — the NREL 5-MW BeamDyn blade's order of magnitude at mid span. With
/// torsion stiffened x1000 and the axial modes above the kept Craig-Bampton modes, their exact
/// values matter little for ElastoDyn-like bending (stated in the import's approximation line).
pub const AXIAL_PER_BENDING: f64 = 0.5;
pub const TORSION_PER_BENDING: f64 = 0.3;
pub const POLAR_GYRATION_SQUARED: f64 = 2.0;

/// A `DistributedMass` table of the structure (`fwt_struct::turbine`): the file's stations
/// (fraction, kg/m) as written, its adjustment factor and the node count of the integration.
fn distributed_mass(nodes: usize, scale: f64, stations: impl Iterator<Item = (f64, f64)>) -> Table {
    let (fraction, density): (Vec<f64>, Vec<f64>) = stations.unzip();
    let mut t = Table::new();
    t.insert("nodes".into(), int(nodes as i64));
    t.insert("density_scale".into(), float(scale));
    t.insert("station_fraction".into(), floats(&fraction));
    t.insert("mass_density".into(), floats(&density));
    t
}

/// Mass of one blade (kg): BMassDen x AdjBlMs integrated over `length` (trapezoid on the file's
/// stations), for the tower-top mass of the Rayleigh estimate.
fn blade_mass(blade: &ElastoDynBlade, length: f64) -> f64 {
    let s = &blade.stations;
    (1..s.len())
        .map(|k| {
            0.5 * (s[k].mass_density + s[k - 1].mass_density)
                * (s[k].span_fraction - s[k - 1].span_fraction)
        })
        .sum::<f64>()
        * length
        * blade.mass_factor
}

/// Rayleigh estimate of a cantilever's first bending frequency (Hz) with the mode shape
/// `phi(x) = sum c_k x^k` (k = 2..6, ElastoDyn's polynomial of the first mode), stiffness
/// `ei(x)`, mass `m(x)` (x in 0..1 of `length`) and a tip mass: omega^2 = int EI phi''^2 dz /
/// (int m phi^2 dz + M_tip phi(1)^2), Simpson on 200 intervals.
fn rayleigh_frequency(
    coeffs: &[f64; 5],
    length: f64,
    tip_mass: f64,
    ei: impl Fn(f64) -> f64,
    mass: impl Fn(f64) -> f64,
) -> Option<f64> {
    let phi = |x: f64| {
        (0..5)
            .map(|k| coeffs[k] * x.powi(k as i32 + 2))
            .sum::<f64>()
    };
    let phi2 = |x: f64| {
        (0..5)
            .map(|k| {
                let p = k as f64 + 2.0;
                coeffs[k] * p * (p - 1.0) * x.powi(k as i32)
            })
            .sum::<f64>()
            / (length * length)
    };
    let n = 200;
    let h = 1.0 / n as f64;
    let (mut top, mut bottom) = (0.0, 0.0);
    for i in 0..=n {
        let x = i as f64 * h;
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        top += w * ei(x) * phi2(x).powi(2);
        bottom += w * mass(x) * phi(x).powi(2);
    }
    let top = top * h / 3.0 * length;
    let bottom = bottom * h / 3.0 * length + tip_mass * phi(1.0).powi(2);
    let omega2 = top / bottom;
    (omega2.is_finite() && omega2 > 0.0).then(|| omega2.sqrt() / (2.0 * PI))
}

fn tower_first_frequency(tower: &ElastoDynTower, height: f64, top_mass: f64) -> Option<f64> {
    let c = tower.fore_aft_mode_1?;
    let xs: Vec<f64> = tower.stations.iter().map(|s| s.height_fraction).collect();
    let ei: Vec<f64> = tower
        .stations
        .iter()
        .map(|s| s.fore_aft_stiffness * tower.fore_aft_stiffness_factor)
        .collect();
    let m: Vec<f64> = tower
        .stations
        .iter()
        .map(|s| s.mass_density * tower.mass_factor)
        .collect();
    rayleigh_frequency(
        &c,
        height,
        top_mass,
        |x| interpolate(&xs, &ei, x),
        |x| interpolate(&xs, &m, x),
    )
}

fn blade_first_flap_frequency(blade: &ElastoDynBlade, length: f64) -> Option<f64> {
    let c = blade.flap_mode_1?;
    let xs: Vec<f64> = blade.stations.iter().map(|s| s.span_fraction).collect();
    let ei: Vec<f64> = blade
        .stations
        .iter()
        .map(|s| s.flap_stiffness * blade.flap_stiffness_factor)
        .collect();
    let m: Vec<f64> = blade
        .stations
        .iter()
        .map(|s| s.mass_density * blade.mass_factor)
        .collect();
    rayleigh_frequency(
        &c,
        length,
        0.0,
        |x| interpolate(&xs, &ei, x),
        |x| interpolate(&xs, &m, x),
    )
}

fn tower_mode_error(ed: &TextFile, tower: &Path) -> ReadError {
    ed.error(
        ed.try_find_entry("TwFADOF1").map_or(0, |i| i + 1),
        "TwFADOF1",
        format!("the tower file {} has no usable first fore-aft mode shape (TwFAM1Sh), needed for the damping of the flexible tower", tower.display()),
    )
}

fn blade_mode_error(ed: &TextFile, blade: &Path) -> ReadError {
    ed.error(
        ed.try_find_entry("FlapDOF1").map_or(0, |i| i + 1),
        "FlapDOF1",
        format!("the blade file {} has no usable first flap mode shape (BldFl1Sh), needed for the damping of the flexible blades", blade.display()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths() {
        assert_eq!(
            relative_path(Path::new("/a/b/c.dat"), Path::new("/a/d")),
            PathBuf::from("../b/c.dat")
        );
        assert_eq!(
            relative_path(Path::new("/a/b/c.dat"), Path::new("/a/b")),
            PathBuf::from("c.dat")
        );
        assert_eq!(
            relative_path(Path::new("/a/./b/../c.dat"), Path::new("/a")),
            PathBuf::from("c.dat")
        );
    }

    #[test]
    fn rayleigh_of_a_uniform_cantilever() {
        // Uniform cantilever, exact first frequency 1.8751^2 sqrt(EI / (m L^4)) / 2 pi. The
        // static-deflection-like shape x^2 (3 - x)... use the polynomial of the uniform beam's
        // load-free shape phi = (6 x^2 - 4 x^3 + x^4) / 3 (uniform load): Rayleigh is then within
        // 0.5 % of the exact value (an upper bound).
        let c = [2.0, -4.0 / 3.0, 1.0 / 3.0, 0.0, 0.0];
        let (ei, m, l) = (1.0e10, 500.0, 60.0);
        let f = rayleigh_frequency(&c, l, 0.0, |_| ei, |_| m).unwrap();
        let exact = 1.875_104_068_7f64.powi(2) * (ei / (m * l.powi(4))).sqrt() / (2.0 * PI);
        assert!(f >= exact && f / exact - 1.0 < 5e-3, "{f} vs {exact}");
    }
}
