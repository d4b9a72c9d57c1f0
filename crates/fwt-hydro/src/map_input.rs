//! Reader of MAP++ input files (the `MooringFile` of OpenFAST with `CompMooring = 1`).
//!
//! Layout: four sections, each opened by a dashed title line, two header lines (names, units),
//! then one row per entry:
//!
//! ```text
//! ---------------------- LINE DICTIONARY ---------------------------------------
//! LineType  Diam  MassDenInAir  EA  CB  CIntDamp  Ca  Cdn  Cdt
//! ---------------------- NODE PROPERTIES ---------------------------------------
//! ID  Attachment  X  Y  Z  M  B  FX  FY  FZ
//! ---------------------- LINE PROPERTIES ---------------------------------------
//! ID  LineType  UnstrLen  NodeAnch  NodeFair  Flags
//! ---------------------- SOLVER OPTIONS-----------------------------------------
//! Option
//! ```
//!
//! Supported: `fix`/`fixed` and `vessel` nodes (vessel node coordinates are in the platform
//! frame, relative to the reference point), `Z = depth` (the water depth given by the caller,
//! anchor at `z = -depth`), `#` or `#value` in FX/FY/FZ (MAP++'s "solved for", with an optional
//! initial guess, which is read and not needed), the line flags `omit_contact` (no seabed) and the
//! output flags (`tension_fair`, `h_fair`, `gx_pos`, ... : accepted, all tensions are output
//! anyway), the solver option `repeat a1 a2 ...` (each angle copies every node and line, node
//! positions rotated about z by `-a` as MAP++ does, node and line numbers continued), `ref_position 0 0 0`,
//! and MAP++'s own solver tolerances (`inner_ftol`, `outer_tol`, ...: accepted and ignored, the
//! Newton here has its own).
//!
//! Refused with a typed error naming file, line and field: `connect` nodes (multi-segment lines
//! with a free connection node need the outer node-balance loop of MAP++, not implemented),
//! point masses/buoyancy or applied forces on fix/vessel nodes, the `linear_spring`,
//! `damage_time` flags and the `lm_model` (lumped-mass) option, a non-zero `ref_position`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

/// Why a MAP++ input file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum MapInputError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A field of a row is missing or unusable.
    #[error("{path}:{line}: field `{field}`: {reason}")]
    Field {
        path: PathBuf,
        line: usize,
        field: String,
        reason: String,
    },
    /// A feature of the format that this reader does not implement.
    #[error("{path}:{line}: {what} is not supported: {reason}")]
    Unsupported {
        path: PathBuf,
        line: usize,
        what: String,
        reason: String,
    },
    /// The file as a whole is inconsistent (missing section, no line, ...).
    #[error("{path}: {reason}")]
    Content { path: PathBuf, reason: String },
}

/// Environment values MAP++ takes from the glue code.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapEnvironment {
    /// Water depth (m), used where a node says `depth`; `None` makes such a node an error.
    pub water_depth: Option<f64>,
}

/// One row of the LINE DICTIONARY.
#[derive(Clone, Debug, PartialEq)]
pub struct LineType {
    pub name: String,
    /// Diameter (m), used for the buoyancy of the line.
    pub diameter: f64,
    /// Mass per unit length in air (kg/m).
    pub mass_per_length: f64,
    /// Axial stiffness (N).
    pub ea: f64,
    /// Seabed friction coefficient (-).
    pub cb: f64,
    /// 1-based line of the file where it is defined.
    pub source_line: usize,
}

/// Node attachment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Attachment {
    /// Fixed in the earth frame (anchor).
    Fixed,
    /// Moves with the platform (fairlead).
    Vessel,
}

/// One node (after `repeat` expansion).
#[derive(Clone, Debug, PartialEq)]
pub struct MapNode {
    pub id: usize,
    pub attachment: Attachment,
    /// Earth-frame position for `Fixed`, platform-frame position for `Vessel` (m).
    pub position: Vector3<f64>,
    pub source_line: usize,
}

/// One line (after `repeat` expansion), its ends resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct MapLine {
    /// 1-based line number in MAP++'s order (output channel `T[id]`).
    pub id: usize,
    /// Index into [`MapFile::line_types`].
    pub line_type: usize,
    pub unstretched_length: f64,
    /// Anchor position, earth frame (m).
    pub anchor: Vector3<f64>,
    /// Fairlead position, platform frame relative to the reference point (m).
    pub fairlead: Vector3<f64>,
    /// MAP++ `omit_contact` flag.
    pub omit_contact: bool,
    /// Line of the file where the (original, unrepeated) line is defined.
    pub source_line: usize,
}

/// A MAP++ input file, read and expanded.
#[derive(Clone, Debug, PartialEq)]
pub struct MapFile {
    pub path: PathBuf,
    pub line_types: Vec<LineType>,
    pub nodes: Vec<MapNode>,
    pub lines: Vec<MapLine>,
    /// `repeat` angles (deg), in file order.
    pub repeat_angles: Vec<f64>,
    /// Options read and deliberately ignored (MAP++ solver tolerances), with their line.
    pub ignored_options: Vec<(usize, String)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Section {
    None,
    Dictionary,
    Nodes,
    Lines,
    Options,
}

/// A row: 1-based line number and whitespace-separated words.
struct Row<'a> {
    line: usize,
    words: Vec<&'a str>,
}

struct Ctx<'a> {
    path: &'a Path,
}

impl Ctx<'_> {
    fn field(&self, line: usize, field: &str, reason: impl Into<String>) -> MapInputError {
        MapInputError::Field {
            path: self.path.to_path_buf(),
            line,
            field: field.to_string(),
            reason: reason.into(),
        }
    }
    fn unsupported(&self, line: usize, what: &str, reason: impl Into<String>) -> MapInputError {
        MapInputError::Unsupported {
            path: self.path.to_path_buf(),
            line,
            what: what.to_string(),
            reason: reason.into(),
        }
    }
    fn content(&self, reason: impl Into<String>) -> MapInputError {
        MapInputError::Content {
            path: self.path.to_path_buf(),
            reason: reason.into(),
        }
    }
    fn word<'w>(&self, row: &Row<'w>, i: usize, field: &str) -> Result<&'w str, MapInputError> {
        row.words.get(i).copied().ok_or_else(|| {
            self.field(
                row.line,
                field,
                format!("missing (the row has {} fields)", row.words.len()),
            )
        })
    }
    fn number(&self, row: &Row, i: usize, field: &str) -> Result<f64, MapInputError> {
        let w = self.word(row, i, field)?;
        let v: f64 = w
            .parse()
            .map_err(|_| self.field(row.line, field, format!("`{w}` is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.field(row.line, field, format!("`{w}` is not finite")))
        }
    }
    fn index(&self, row: &Row, i: usize, field: &str) -> Result<usize, MapInputError> {
        let w = self.word(row, i, field)?;
        w.parse::<usize>()
            .ok()
            .filter(|&v| v > 0)
            .ok_or_else(|| self.field(row.line, field, format!("`{w}` is not a positive integer")))
    }
}

/// MAP++ output flags: they select what MAP++ prints, nothing of the model.
const OUTPUT_FLAGS: &[&str] = &[
    "GX_POS",
    "GY_POS",
    "GZ_POS",
    "GX_A_POS",
    "GY_A_POS",
    "GZ_A_POS",
    "GX_FORCE",
    "GY_FORCE",
    "GZ_FORCE",
    "H_FAIR",
    "H_ANCH",
    "V_FAIR",
    "V_ANCH",
    "TENSION_FAIR",
    "TENSION_ANCH",
    "X_EXCURSION",
    "Z_EXCURSION",
    "AZIMUTH",
    "ALTITUDE",
    "ALTITUDE_ANCH",
    "LINE_TENSION",
    "LAY_LENGTH",
    "DIAGNOSTIC",
];

/// MAP++ solver settings of its own iterations (and plotting): no effect on the solution here.
const IGNORED_OPTIONS: &[&str] = &[
    "HELP",
    "INNER_FTOL",
    "INNER_GTOL",
    "INNER_XTOL",
    "INNER_MAX_ITS",
    "OUTER_MAX_ITS",
    "OUTER_TOL",
    "OUTER_EPSILON",
    "OUTER_BD",
    "OUTER_CD",
    "OUTER_FD",
    "INTEGRATION_DT",
    "KB_DEFAULT",
    "CB_DEFAULT",
    "WAVE_KINEMATICS",
    "POWELL",
    "PG_COOKED",
    "KRYLOV_ACCELERATOR",
];

impl MapFile {
    /// Reads and expands a MAP++ input file.
    pub fn read(path: impl AsRef<Path>, env: &MapEnvironment) -> Result<Self, MapInputError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MapInputError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text, env)
    }

    /// Parses the text of a MAP++ input file; `path` is only used in messages.
    pub fn parse(path: &Path, text: &str, env: &MapEnvironment) -> Result<Self, MapInputError> {
        let ctx = Ctx { path };
        let mut rows: HashMap<&'static str, Vec<Row>> = HashMap::new();
        let mut section = Section::None;
        let mut headers_left = 0usize;
        let mut seen = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let trimmed = raw.trim();
            if trimmed.starts_with("---") {
                let up = trimmed.to_ascii_uppercase();
                section = if up.contains("LINE DICTIONARY") {
                    Section::Dictionary
                } else if up.contains("NODE PROPERTIES") {
                    Section::Nodes
                } else if up.contains("LINE PROPERTIES") {
                    Section::Lines
                } else if up.contains("SOLVER OPTIONS") {
                    Section::Options
                } else {
                    return Err(ctx.field(
                        line,
                        "section title",
                        format!("unknown section `{trimmed}`"),
                    ));
                };
                if seen.contains(&section) {
                    return Err(ctx.field(line, "section title", "section given twice"));
                }
                seen.push(section);
                headers_left = 2;
                continue;
            }
            if trimmed.is_empty() {
                continue;
            }
            if section == Section::None {
                return Err(ctx.field(line, "section title", "text before the first section"));
            }
            if headers_left > 0 {
                headers_left -= 1;
                continue;
            }
            let key = match section {
                Section::Dictionary => "dict",
                Section::Nodes => "nodes",
                Section::Lines => "lines",
                Section::Options => "options",
                Section::None => unreachable!("checked above"),
            };
            rows.entry(key).or_default().push(Row {
                line,
                words: trimmed.split_whitespace().collect(),
            });
        }
        for (s, name) in [
            (Section::Dictionary, "LINE DICTIONARY"),
            (Section::Nodes, "NODE PROPERTIES"),
            (Section::Lines, "LINE PROPERTIES"),
        ] {
            if !seen.contains(&s) {
                return Err(ctx.content(format!("section {name} missing (truncated file?)")));
            }
        }
        let empty = Vec::new();
        let dict_rows = rows.get("dict").unwrap_or(&empty);
        let node_rows = rows.get("nodes").unwrap_or(&empty);
        let line_rows = rows.get("lines").unwrap_or(&empty);
        let option_rows = rows.get("options").unwrap_or(&empty);

        // LINE DICTIONARY
        let mut line_types: Vec<LineType> = Vec::new();
        for row in dict_rows {
            let name = ctx.word(row, 0, "LineType")?.to_string();
            if line_types
                .iter()
                .any(|t| t.name.eq_ignore_ascii_case(&name))
            {
                return Err(ctx.field(row.line, "LineType", format!("`{name}` defined twice")));
            }
            let diameter = ctx.number(row, 1, "Diam")?;
            let mass_per_length = ctx.number(row, 2, "MassDenInAir")?;
            let ea = ctx.number(row, 3, "EA")?;
            let cb = ctx.number(row, 4, "CB")?;
            if !(diameter >= 0.0) {
                return Err(ctx.field(row.line, "Diam", "must not be negative"));
            }
            if !(mass_per_length > 0.0) {
                return Err(ctx.field(row.line, "MassDenInAir", "must be positive"));
            }
            if !(ea > 0.0) {
                return Err(ctx.field(row.line, "EA", format!("must be positive, found {ea}")));
            }
            if !(cb >= 0.0) {
                return Err(ctx.field(row.line, "CB", format!("must not be negative, found {cb}")));
            }
            // CIntDamp, Ca, Cdn, Cdt are the lumped-mass model's; a quasi-static line has no use for them.
            line_types.push(LineType {
                name,
                diameter,
                mass_per_length,
                ea,
                cb,
                source_line: row.line,
            });
        }
        if line_types.is_empty() {
            return Err(ctx.content("LINE DICTIONARY has no line type"));
        }

        // NODE PROPERTIES
        let mut base_nodes: Vec<MapNode> = Vec::new();
        for row in node_rows {
            let id = ctx.index(row, 0, "ID")?;
            if id != base_nodes.len() + 1 {
                return Err(ctx.field(
                    row.line,
                    "ID",
                    format!(
                        "nodes must be numbered 1, 2, ... in order; expected {}",
                        base_nodes.len() + 1
                    ),
                ));
            }
            let kind = ctx.word(row, 1, "Attachment")?;
            let attachment = match kind.to_ascii_uppercase().as_str() {
                "FIX" | "FIXED" => Attachment::Fixed,
                "VESSEL" => Attachment::Vessel,
                "CONNECT" => {
                    return Err(ctx.unsupported(
                        row.line,
                        "a `connect` node (multi-segment line)",
                        "only single-segment lines between a fix and a vessel node are implemented",
                    ));
                }
                other => {
                    return Err(ctx.field(
                        row.line,
                        "Attachment",
                        format!("`{other}` is not fix, vessel or connect"),
                    ));
                }
            };
            let x = ctx.number(row, 2, "X")?;
            let y = ctx.number(row, 3, "Y")?;
            let zw = ctx.word(row, 4, "Z")?;
            let z = if zw.eq_ignore_ascii_case("depth") {
                let d = env.water_depth.ok_or_else(|| {
                    ctx.field(
                        row.line,
                        "Z",
                        "`depth` needs the water depth (give --depth / water_depth)",
                    )
                })?;
                if !(d > 0.0) || !d.is_finite() {
                    return Err(ctx.field(
                        row.line,
                        "Z",
                        format!("water depth {d} m must be positive"),
                    ));
                }
                -d
            } else {
                ctx.number(row, 4, "Z")?
            };
            for (i, field) in [(5, "M"), (6, "B")] {
                if ctx.number(row, i, field)? != 0.0 {
                    return Err(ctx.unsupported(
                        row.line,
                        &format!("a non-zero {field} on a fix/vessel node"),
                        "point masses and buoyancy modules need connect nodes",
                    ));
                }
            }
            for (i, field) in [(7, "FX"), (8, "FY"), (9, "FZ")] {
                let w = ctx.word(row, i, field)?;
                if let Some(rest) = w.strip_prefix('#') {
                    // "#" = solved for; "#value" adds an initial guess, which Newton here does not need.
                    if !rest.is_empty() && rest.parse::<f64>().is_err() {
                        return Err(ctx.field(
                            row.line,
                            field,
                            format!("`{w}` is neither # nor #number"),
                        ));
                    }
                } else {
                    let v: f64 = w.parse().map_err(|_| {
                        ctx.field(row.line, field, format!("`{w}` is neither # nor a number"))
                    })?;
                    if v != 0.0 {
                        return Err(ctx.unsupported(
                            row.line,
                            &format!("an applied force {field} on a fix/vessel node"),
                            "external node forces are only meaningful on connect nodes",
                        ));
                    }
                }
            }
            base_nodes.push(MapNode {
                id,
                attachment,
                position: Vector3::new(x, y, z),
                source_line: row.line,
            });
        }
        if base_nodes.is_empty() {
            return Err(ctx.content("NODE PROPERTIES has no node (truncated file?)"));
        }

        // LINE PROPERTIES (resolved against the unrepeated nodes)
        struct BaseLine {
            line_type: usize,
            length: f64,
            anchor: usize,
            fairlead: usize,
            omit_contact: bool,
            source_line: usize,
        }
        let mut base_lines = Vec::new();
        for row in line_rows {
            let id = ctx.index(row, 0, "ID")?;
            if id != base_lines.len() + 1 {
                return Err(ctx.field(
                    row.line,
                    "ID",
                    format!(
                        "lines must be numbered 1, 2, ... in order; expected {}",
                        base_lines.len() + 1
                    ),
                ));
            }
            let tname = ctx.word(row, 1, "LineType")?;
            let line_type = line_types
                .iter()
                .position(|t| t.name.eq_ignore_ascii_case(tname))
                .ok_or_else(|| {
                    ctx.field(
                        row.line,
                        "LineType",
                        format!("`{tname}` is not in the LINE DICTIONARY"),
                    )
                })?;
            let length = ctx.number(row, 2, "UnstrLen")?;
            if !(length > 0.0) {
                return Err(ctx.field(
                    row.line,
                    "UnstrLen",
                    format!("must be positive, found {length}"),
                ));
            }
            let mut ends = [0usize; 2];
            for (k, field) in [(3, "NodeAnch"), (4, "NodeFair")] {
                let n = ctx.index(row, k, field)?;
                if n > base_nodes.len() {
                    return Err(ctx.field(
                        row.line,
                        field,
                        format!(
                            "node {n} does not exist (the file defines {} nodes)",
                            base_nodes.len()
                        ),
                    ));
                }
                ends[k - 3] = n - 1;
            }
            if base_nodes[ends[0]].attachment != Attachment::Fixed {
                return Err(ctx.field(
                    row.line,
                    "NodeAnch",
                    format!("node {} is not a fix node", ends[0] + 1),
                ));
            }
            if base_nodes[ends[1]].attachment != Attachment::Vessel {
                return Err(ctx.field(
                    row.line,
                    "NodeFair",
                    format!("node {} is not a vessel node", ends[1] + 1),
                ));
            }
            let mut omit_contact = false;
            for flag in row.words.iter().skip(5) {
                let up = flag.to_ascii_uppercase();
                // seg_size takes a value: "seg_size 10" or "seg_size=10"
                if up.starts_with("SEG_SIZE") || up.parse::<f64>().is_ok() {
                    continue;
                }
                if up == "OMIT_CONTACT" {
                    omit_contact = true;
                } else if up == "LINEAR_SPRING" || up.starts_with("DAMAGE_TIME") {
                    return Err(ctx.unsupported(
                        row.line,
                        &format!("the line flag `{flag}`"),
                        "only catenary lines are implemented",
                    ));
                } else if !OUTPUT_FLAGS.contains(&up.as_str()) {
                    return Err(ctx.field(row.line, "Flags", format!("unknown flag `{flag}`")));
                }
            }
            base_lines.push(BaseLine {
                line_type,
                length,
                anchor: ends[0],
                fairlead: ends[1],
                omit_contact,
                source_line: row.line,
            });
        }
        if base_lines.is_empty() {
            return Err(ctx.content("LINE PROPERTIES has no line (truncated file?)"));
        }

        // SOLVER OPTIONS
        let mut repeat_angles = Vec::new();
        let mut ignored_options = Vec::new();
        for row in option_rows {
            let name = row.words[0].to_ascii_uppercase();
            match name.as_str() {
                "REPEAT" => {
                    if row.words.len() < 2 {
                        return Err(ctx.field(
                            row.line,
                            "repeat",
                            "needs at least one angle (deg)",
                        ));
                    }
                    for i in 1..row.words.len() {
                        repeat_angles.push(ctx.number(row, i, "repeat")?);
                    }
                }
                "REF_POSITION" => {
                    for i in 1..4 {
                        if ctx.number(row, i, "ref_position")? != 0.0 {
                            return Err(ctx.unsupported(
                                row.line,
                                "a non-zero ref_position",
                                "fairleads are taken relative to the platform reference point",
                            ));
                        }
                    }
                }
                "LM_MODEL" => {
                    return Err(ctx.unsupported(
                        row.line,
                        "the option lm_model",
                        "only the quasi-static catenary model is implemented",
                    ));
                }
                n if IGNORED_OPTIONS.contains(&n) => {
                    ignored_options.push((row.line, row.words.join(" ")))
                }
                _ => {
                    return Err(ctx.field(
                        row.line,
                        "Option",
                        format!("unknown option `{}`", row.words[0]),
                    ));
                }
            }
        }

        // Expansion by `repeat`: copy k has node ids + k n_nodes, rotated by -angle about z (MAP++).
        let n_nodes = base_nodes.len();
        let mut nodes = Vec::with_capacity(n_nodes * (repeat_angles.len() + 1));
        let mut lines = Vec::with_capacity(base_lines.len() * (repeat_angles.len() + 1));
        for (k, angle) in std::iter::once(0.0)
            .chain(repeat_angles.iter().copied())
            .enumerate()
        {
            let (s, c) = angle.to_radians().sin_cos();
            for node in &base_nodes {
                let p = node.position;
                nodes.push(MapNode {
                    id: node.id + k * n_nodes,
                    attachment: node.attachment,
                    position: Vector3::new(p.x * c + p.y * s, -p.x * s + p.y * c, p.z),
                    source_line: node.source_line,
                });
            }
            for bl in &base_lines {
                let a = &nodes[bl.anchor + k * n_nodes];
                let f = &nodes[bl.fairlead + k * n_nodes];
                lines.push(MapLine {
                    id: lines.len() + 1,
                    line_type: bl.line_type,
                    unstretched_length: bl.length,
                    anchor: a.position,
                    fairlead: f.position,
                    omit_contact: bl.omit_contact,
                    source_line: bl.source_line,
                });
            }
        }
        Ok(MapFile {
            path: path.to_path_buf(),
            line_types,
            nodes,
            lines,
            repeat_angles,
            ignored_options,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ITI: &str = "\
---------------------- LINE DICTIONARY ---------------------------------------
LineType     Diam     MassDenInAir    EA        CB   CIntDamp  Ca   Cdn  Cdt
(-)          (m)      (kg/m)          (N)       (-)   (Pa-s)    (-)  (-)  (-)
Material    0.0809    130.403         589.0E6   1.0    0          0    0    0
---------------------- NODE PROPERTIES ---------------------------------------
ID Attachment       X       Y       Z     M     B     FX    FY    FZ
(-)  (-)       (m)     (m)     (m)   (kg)  (m^3)  (N)   (N)   (N)
1    fix     386.92  171.985  depth    0     0     #     #     #
2    Vessel   20.0    20.0     -4.0    0     0     #     #     #
3    fix     171.985 386.95   depth    0     0     #     #     #
4    Vessel   20.0    20.0     -4.0    0     0     #     #     #
---------------------- LINE PROPERTIES ---------------------------------------
ID    LineType  UnstrLen    NodeAnch  NodeFair  Flags
(-)      (-)       (m)         (-)       (-)       (-)
1       Material  473.312       1         2         tension_fair
2       Material  473.312       3         4         tension_fair
---------------------- SOLVER OPTIONS-----------------------------------------
Option
(-)
repeat 270 180 90
";

    fn env() -> MapEnvironment {
        MapEnvironment {
            water_depth: Some(150.0),
        }
    }

    fn parse(text: &str) -> Result<MapFile, MapInputError> {
        MapFile::parse(Path::new("test.dat"), text, &env())
    }

    #[test]
    fn iti_file_expands_to_the_nodes_of_the_map_summary() {
        let m = parse(ITI).unwrap();
        assert_eq!(m.lines.len(), 8);
        assert_eq!(m.nodes.len(), 16);
        // The MAP++ summary of the reference run lists these expanded positions.
        let expect = [
            (5, [-171.985, 386.92, -150.0]),
            (7, [-386.95, 171.985, -150.0]),
            (8, [-20.0, 20.0, -4.0]),
            (9, [-386.92, -171.985, -150.0]),
            (13, [171.985, -386.92, -150.0]),
            (16, [20.0, -20.0, -4.0]),
        ];
        for (id, p) in expect {
            let n = &m.nodes[id - 1];
            assert_eq!(n.id, id);
            assert!(
                (n.position - Vector3::from(p)).norm() < 1e-9,
                "node {id}: {:?}",
                n.position
            );
        }
        // line 3 = line 1 repeated at 270 deg: anchor node 5, fairlead node 6
        assert!((m.lines[2].anchor - Vector3::new(-171.985, 386.92, -150.0)).norm() < 1e-9);
        assert!((m.lines[2].fairlead - Vector3::new(-20.0, 20.0, -4.0)).norm() < 1e-9);
        assert_eq!(m.lines[2].source_line, 15);
    }

    #[test]
    fn errors_name_line_and_field() {
        let neg_ea = ITI.replace("589.0E6", "-589.0E6");
        let e = parse(&neg_ea).unwrap_err().to_string();
        assert!(e.contains("test.dat:4") && e.contains("`EA`"), "{e}");

        let unknown = ITI.replace("473.312       3         4", "473.312       3         9");
        let e = parse(&unknown).unwrap_err().to_string();
        assert!(
            e.contains("test.dat:16") && e.contains("NodeFair") && e.contains("node 9"),
            "{e}"
        );

        let truncated: String = ITI.lines().take(11).collect::<Vec<_>>().join("\n");
        let e = parse(&truncated).unwrap_err().to_string();
        assert!(e.contains("LINE PROPERTIES missing"), "{e}");

        let short_row: String =
            ITI.lines().take(14).collect::<Vec<_>>().join("\n") + "\n1 Material 473.312 1";
        let e = parse(&short_row).unwrap_err().to_string();
        assert!(
            e.contains("test.dat:15") && e.contains("NodeFair") && e.contains("missing"),
            "{e}"
        );

        let connect = ITI.replace("3    fix", "3    connect");
        let e = parse(&connect).unwrap_err().to_string();
        assert!(
            e.contains("test.dat:10") && e.contains("connect") && e.contains("not supported"),
            "{e}"
        );

        let e = MapFile::parse(
            Path::new("x.dat"),
            ITI,
            &MapEnvironment { water_depth: None },
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("x.dat:8") && e.contains("`Z`") && e.contains("depth"),
            "{e}"
        );

        let opt = ITI.replace("repeat 270 180 90", "speed_up 2");
        let e = parse(&opt).unwrap_err().to_string();
        assert!(e.contains("test.dat:20") && e.contains("speed_up"), "{e}");

        let e = MapFile::read("/nonexistent/map.dat", &env())
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/map.dat"), "{e}");
    }

    #[test]
    fn accepted_options_and_flags() {
        let t = ITI
            .replace(
                "repeat 270 180 90",
                "repeat 90\ninner_ftol 1e-6\nref_position 0 0 0",
            )
            .replace(
                "1       Material  473.312       1         2         tension_fair",
                "1 Material 473.312 1 2 omit_contact gx_force",
            )
            .replace(
                "2    Vessel   20.0    20.0     -4.0    0     0     #     #     #",
                "2 Vessel 20 20 -4 0 0 #1e5 # 0",
            );
        let m = parse(&t).unwrap();
        assert_eq!(m.lines.len(), 4);
        assert!(m.lines[0].omit_contact && !m.lines[1].omit_contact && m.lines[2].omit_contact);
        assert_eq!(m.ignored_options.len(), 1);
    }
}
