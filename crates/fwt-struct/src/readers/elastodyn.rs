//! ElastoDyn blade and tower files.

use std::path::Path;

use crate::beam::{BeamError, BeamSection, BeamStation};
use crate::readers::beamdyn::BeamDynBlade;
use crate::readers::{ReadError, TextFile};

/// One row of the ElastoDyn blade table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElastoDynBladeStation {
    /// BlFract: span fraction from root (0) to tip (1).
    pub span_fraction: f64,
    /// PitchAxis: chordwise pitch-axis location (fraction of chord from the leading edge);
    /// absent in the OpenFAST v5 layout. Not used structurally.
    pub pitch_axis: Option<f64>,
    /// StrcTwst (deg), positive to feather.
    pub structural_twist_deg: f64,
    /// BMassDen (kg/m), as in the file (before AdjBlMs).
    pub mass_density: f64,
    /// FlpStff, EdgStff (N m^2), as in the file (before AdjFlSt, AdjEdSt).
    pub flap_stiffness: f64,
    pub edge_stiffness: f64,
}

/// An ElastoDyn blade file.
#[derive(Clone, Debug, PartialEq)]
pub struct ElastoDynBlade {
    /// BldFlDmp(1), BldFlDmp(2), BldEdDmp(1) (% of critical).
    pub damping_percent: [f64; 3],
    /// AdjBlMs, AdjFlSt, AdjEdSt.
    pub mass_factor: f64,
    pub flap_stiffness_factor: f64,
    pub edge_stiffness_factor: f64,
    pub stations: Vec<ElastoDynBladeStation>,
    /// Mode-shape polynomial coefficients of x^2..x^6 (BldFl1Sh, BldFl2Sh, BldEdgSh), if given.
    pub flap_mode_1: Option<[f64; 5]>,
    pub flap_mode_2: Option<[f64; 5]>,
    pub edge_mode_1: Option<[f64; 5]>,
}

/// One row of the ElastoDyn tower table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElastoDynTowerStation {
    /// HtFract: height fraction from the tower base (0) to the top (1).
    pub height_fraction: f64,
    /// TMassDen (kg/m), TwFAStif, TwSSStif (N m^2), as in the file.
    pub mass_density: f64,
    pub fore_aft_stiffness: f64,
    pub side_side_stiffness: f64,
}

/// An ElastoDyn tower file.
#[derive(Clone, Debug, PartialEq)]
pub struct ElastoDynTower {
    /// TwrFADmp(1), TwrFADmp(2), TwrSSDmp(1), TwrSSDmp(2) (% of critical).
    pub damping_percent: [f64; 4],
    /// AdjTwMa, AdjFASt, AdjSSSt.
    pub mass_factor: f64,
    pub fore_aft_stiffness_factor: f64,
    pub side_side_stiffness_factor: f64,
    pub stations: Vec<ElastoDynTowerStation>,
    /// TwFAM1Sh, TwFAM2Sh, TwSSM1Sh, TwSSM2Sh coefficients of x^2..x^6, if given.
    pub fore_aft_mode_1: Option<[f64; 5]>,
    pub fore_aft_mode_2: Option<[f64; 5]>,
    pub side_side_mode_1: Option<[f64; 5]>,
    pub side_side_mode_2: Option<[f64; 5]>,
}

/// Per requested column its values (None when optional and absent), and the 1-based line of
/// each row.
type Table = (Vec<Option<Vec<f64>>>, Vec<usize>);

/// Reads the table after the line containing `marker`: a header of column names, a units line,
/// then `rows` rows. Returns, per requested column (None when optional and absent), the values
/// and the 1-based line of each row.
fn read_table(
    f: &TextFile,
    marker: &str,
    rows: usize,
    columns: &[(&str, bool)],
) -> Result<Table, ReadError> {
    let m = f.find_line(0, marker, marker)?;
    let header_line = m + 1;
    let header: Vec<String> = f
        .lines
        .get(header_line)
        .ok_or_else(|| f.error(header_line + 1, marker, "file ends before the table header"))?
        .split_whitespace()
        .map(str::to_ascii_lowercase)
        .collect();
    let mut index = Vec::new();
    for (name, required) in columns {
        let pos = header.iter().position(|h| h == &name.to_ascii_lowercase());
        if pos.is_none() && *required {
            return Err(f.error(
                header_line + 1,
                name,
                "column missing from the table header",
            ));
        }
        index.push(pos);
    }
    let mut out: Vec<Option<Vec<f64>>> = index.iter().map(|p| p.map(|_| Vec::new())).collect();
    let mut line_numbers = Vec::new();
    for r in 0..rows {
        let i = header_line + 2 + r;
        let values = f.numbers(i, &format!("{marker} row {}", r + 1))?;
        if values.len() < header.len() {
            return Err(f.error(
                i + 1,
                &format!("{marker} row {}", r + 1),
                format!("{} values for {} columns", values.len(), header.len()),
            ));
        }
        for (k, p) in index.iter().enumerate() {
            if let (Some(p), Some(col)) = (p, out[k].as_mut()) {
                col.push(values[*p]);
            }
        }
        line_numbers.push(i + 1);
    }
    Ok((out, line_numbers))
}

fn mode_shape(f: &TextFile, name: &str) -> Result<Option<[f64; 5]>, ReadError> {
    if f.find_entry(&format!("{name}(2)")).is_err() {
        return Ok(None);
    }
    let mut c = [0.0; 5];
    for (k, v) in c.iter_mut().enumerate() {
        *v = f.number(&format!("{name}({})", k + 2))?;
    }
    Ok(Some(c))
}

/// Checks a table column: finite, positive where `positive`, strictly increasing where
/// `increasing`, and the first/last span fraction 0 and 1.
fn check_fractions(
    f: &TextFile,
    name: &str,
    values: &[f64],
    lines: &[usize],
) -> Result<(), ReadError> {
    for (k, v) in values.iter().enumerate() {
        if !(0.0..=1.0).contains(v) {
            return Err(f.error(lines[k], name, format!("must be in [0, 1], got {v}")));
        }
        if k > 0 && *v <= values[k - 1] {
            return Err(f.error(
                lines[k],
                name,
                format!("must increase ({v} after {})", values[k - 1]),
            ));
        }
    }
    if values.first() != Some(&0.0) || values.last() != Some(&1.0) {
        return Err(f.error(lines[0], name, "must run from 0 to 1"));
    }
    Ok(())
}

fn check_positive(
    f: &TextFile,
    name: &str,
    values: &[f64],
    lines: &[usize],
) -> Result<(), ReadError> {
    for (k, v) in values.iter().enumerate() {
        if *v <= 0.0 {
            return Err(f.error(lines[k], name, format!("must be positive, got {v}")));
        }
    }
    Ok(())
}

fn positive_entry(f: &TextFile, name: &str) -> Result<f64, ReadError> {
    let v = f.number(name)?;
    if v > 0.0 {
        Ok(v)
    } else {
        let i = f.find_entry(name)?;
        Err(f.error(i + 1, name, format!("must be positive, got {v}")))
    }
}

/// Reads an ElastoDyn blade file (FAST v8 / OpenFAST layouts, with or without PitchAxis).
pub fn read_elastodyn_blade(path: impl AsRef<Path>) -> Result<ElastoDynBlade, ReadError> {
    let f = TextFile::read(path.as_ref())?;
    let n = f.count("NBlInpSt")?;
    if n < 2 {
        let i = f.find_entry("NBlInpSt")?;
        return Err(f.error(i + 1, "NBlInpSt", "need at least 2 stations"));
    }
    let damping_percent = [
        f.number("BldFlDmp(1)")?,
        f.number("BldFlDmp(2)")?,
        f.number("BldEdDmp(1)")?,
    ];
    let (cols, lines) = read_table(
        &f,
        "DISTRIBUTED BLADE PROPERTIES",
        n,
        &[
            ("BlFract", true),
            ("PitchAxis", false),
            ("StrcTwst", true),
            ("BMassDen", true),
            ("FlpStff", true),
            ("EdgStff", true),
        ],
    )?;
    let col = |k: usize| cols[k].clone().unwrap_or_default();
    let (frac, twist, mass, flap, edge) = (col(0), col(2), col(3), col(4), col(5));
    check_fractions(&f, "BlFract", &frac, &lines)?;
    check_positive(&f, "BMassDen", &mass, &lines)?;
    check_positive(&f, "FlpStff", &flap, &lines)?;
    check_positive(&f, "EdgStff", &edge, &lines)?;
    let stations = (0..n)
        .map(|k| ElastoDynBladeStation {
            span_fraction: frac[k],
            pitch_axis: cols[1].as_ref().map(|c| c[k]),
            structural_twist_deg: twist[k],
            mass_density: mass[k],
            flap_stiffness: flap[k],
            edge_stiffness: edge[k],
        })
        .collect();
    Ok(ElastoDynBlade {
        damping_percent,
        mass_factor: positive_entry(&f, "AdjBlMs")?,
        flap_stiffness_factor: positive_entry(&f, "AdjFlSt")?,
        edge_stiffness_factor: positive_entry(&f, "AdjEdSt")?,
        stations,
        flap_mode_1: mode_shape(&f, "BldFl1Sh")?,
        flap_mode_2: mode_shape(&f, "BldFl2Sh")?,
        edge_mode_1: mode_shape(&f, "BldEdgSh")?,
    })
}

/// Reads an ElastoDyn tower file.
pub fn read_elastodyn_tower(path: impl AsRef<Path>) -> Result<ElastoDynTower, ReadError> {
    let f = TextFile::read(path.as_ref())?;
    let n = f.count("NTwInpSt")?;
    if n < 2 {
        let i = f.find_entry("NTwInpSt")?;
        return Err(f.error(i + 1, "NTwInpSt", "need at least 2 stations"));
    }
    let damping_percent = [
        f.number("TwrFADmp(1)")?,
        f.number("TwrFADmp(2)")?,
        f.number("TwrSSDmp(1)")?,
        f.number("TwrSSDmp(2)")?,
    ];
    let (cols, lines) = read_table(
        &f,
        "DISTRIBUTED TOWER PROPERTIES",
        n,
        &[
            ("HtFract", true),
            ("TMassDen", true),
            ("TwFAStif", true),
            ("TwSSStif", true),
        ],
    )?;
    let col = |k: usize| cols[k].clone().unwrap_or_default();
    let (frac, mass, fa, ss) = (col(0), col(1), col(2), col(3));
    check_fractions(&f, "HtFract", &frac, &lines)?;
    check_positive(&f, "TMassDen", &mass, &lines)?;
    check_positive(&f, "TwFAStif", &fa, &lines)?;
    check_positive(&f, "TwSSStif", &ss, &lines)?;
    let stations = (0..n)
        .map(|k| ElastoDynTowerStation {
            height_fraction: frac[k],
            mass_density: mass[k],
            fore_aft_stiffness: fa[k],
            side_side_stiffness: ss[k],
        })
        .collect();
    Ok(ElastoDynTower {
        damping_percent,
        mass_factor: positive_entry(&f, "AdjTwMa")?,
        fore_aft_stiffness_factor: positive_entry(&f, "AdjFASt")?,
        side_side_stiffness_factor: positive_entry(&f, "AdjSSSt")?,
        stations,
        fore_aft_mode_1: mode_shape(&f, "TwFAM1Sh")?,
        fore_aft_mode_2: mode_shape(&f, "TwFAM2Sh")?,
        side_side_mode_1: mode_shape(&f, "TwSSM1Sh")?,
        side_side_mode_2: mode_shape(&f, "TwSSM2Sh")?,
    })
}

/// Where the properties that ElastoDyn does not have (EA, GJ, section inertias) come from.
#[derive(Clone, Copy, Debug)]
pub enum MissingBladeProperties<'a> {
    /// From a BeamDyn blade file of the same blade, interpolated at the ElastoDyn span
    /// fractions: EA = K33, GJ = K66, and the section inertias M44, M55, M66 scaled by the
    /// ratio of the ElastoDyn to the BeamDyn mass density (same radii of gyration).
    BeamDyn(&'a BeamDynBlade),
    /// Stated ratios at every station: EA = `axial_per_bending` x max(EI_flap, EI_edge) (1/m^2),
    /// GJ = `torsion_per_bending` x min(EI_flap, EI_edge), i_z = `polar_gyration_squared` x rho
    /// (m^2), no bending rotary inertia (as ElastoDyn).
    Ratios {
        axial_per_bending: f64,
        torsion_per_bending: f64,
        polar_gyration_squared: f64,
    },
}

/// Beam stations of an ElastoDyn blade of `length` (TipRad - HubRad, m) in the blade frame
/// (x flapwise, y edgewise towards the trailing edge, z root to tip): mass density x AdjBlMs,
/// FlpStff x AdjFlSt about the section y axis, EdgStff x AdjEdSt about x, twist = -StrcTwst,
/// all centres on the pitch axis (ElastoDyn has no offsets).
pub fn elastodyn_blade_stations(
    blade: &ElastoDynBlade,
    length: f64,
    missing: MissingBladeProperties<'_>,
) -> Result<Vec<BeamStation>, BeamError> {
    if !(length.is_finite() && length > 0.0) {
        return Err(BeamError::invalid(
            "blade length",
            format!("must be positive, got {length}"),
        ));
    }
    blade
        .stations
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let rho = s.mass_density * blade.mass_factor;
            let ei_flap = s.flap_stiffness * blade.flap_stiffness_factor;
            let ei_edge = s.edge_stiffness * blade.edge_stiffness_factor;
            let (ea, gj, ix, iy, iz) = match missing {
                MissingBladeProperties::BeamDyn(bd) => {
                    let p = bd.properties_at(s.span_fraction);
                    let scale = rho / p.mass_per_length;
                    (
                        p.axial_stiffness,
                        p.torsional_stiffness,
                        p.inertia_x * scale,
                        p.inertia_y * scale,
                        p.inertia_polar * scale,
                    )
                }
                MissingBladeProperties::Ratios {
                    axial_per_bending,
                    torsion_per_bending,
                    polar_gyration_squared,
                } => (
                    axial_per_bending * ei_flap.max(ei_edge),
                    torsion_per_bending * ei_flap.min(ei_edge),
                    0.0,
                    0.0,
                    polar_gyration_squared * rho,
                ),
            };
            let section = BeamSection {
                mass_per_length: rho,
                inertia_x: ix,
                inertia_y: iy,
                inertia_polar: iz,
                axial_stiffness: ea,
                bending_stiffness_x: ei_edge,
                bending_stiffness_y: ei_flap,
                torsional_stiffness: gj,
                twist: -s.structural_twist_deg.to_radians(),
                ..Default::default()
            };
            section.validate(&format!("blade station {}", k + 1))?;
            Ok(BeamStation {
                z: s.span_fraction * length,
                section,
            })
        })
        .collect()
}

/// Material of a tubular steel tower, for the properties ElastoDyn lacks. The thin-walled tube
/// gives A = rho_line / density, I = EI / E, J = 2 I, i_x = density I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TowerMaterial {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Shear modulus G (Pa).
    pub shear_modulus: f64,
    /// Effective density (kg/m^3), including paint, bolts, welds and flanges.
    pub density: f64,
}

impl TowerMaterial {
    /// NREL 5-MW tower steel (Jonkman et al. 2009, NREL/TP-500-38060, section 6): E = 210 GPa,
    /// G = 80.8 GPa, effective density 8500 kg/m^3. With these the base station of the deck's
    /// tower file (5590.87 kg/m, 6.143e11 N m^2) gives a 6.0 m diameter, the documented one.
    pub const NREL_5MW_STEEL: TowerMaterial = TowerMaterial {
        youngs_modulus: 210.0e9,
        shear_modulus: 80.8e9,
        density: 8500.0,
    };
}

/// Beam stations of an ElastoDyn tower from its base (z = 0) to `height` (TowerHt - TowerBsHt,
/// m), x fore-aft, y side-to-side, z up: TwFAStif x AdjFASt about y (fore-aft deflection along
/// x), TwSSStif x AdjSSSt about x, mass x AdjTwMa; EA, GJ and inertias from `material`.
pub fn elastodyn_tower_stations(
    tower: &ElastoDynTower,
    height: f64,
    material: &TowerMaterial,
) -> Result<Vec<BeamStation>, BeamError> {
    if !(height.is_finite() && height > 0.0) {
        return Err(BeamError::invalid(
            "tower height",
            format!("must be positive, got {height}"),
        ));
    }
    for (name, v) in [
        ("youngs_modulus", material.youngs_modulus),
        ("shear_modulus", material.shear_modulus),
        ("density", material.density),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(BeamError::invalid(
                &format!("tower material.{name}"),
                "must be positive",
            ));
        }
    }
    tower
        .stations
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let rho = s.mass_density * tower.mass_factor;
            let ei_fa = s.fore_aft_stiffness * tower.fore_aft_stiffness_factor;
            let ei_ss = s.side_side_stiffness * tower.side_side_stiffness_factor;
            let area = rho / material.density;
            let (i_fa, i_ss) = (
                ei_fa / material.youngs_modulus,
                ei_ss / material.youngs_modulus,
            );
            let section = BeamSection {
                mass_per_length: rho,
                inertia_x: material.density * i_ss,
                inertia_y: material.density * i_fa,
                inertia_polar: material.density * (i_fa + i_ss),
                axial_stiffness: material.youngs_modulus * area,
                bending_stiffness_x: ei_ss,
                bending_stiffness_y: ei_fa,
                torsional_stiffness: material.shear_modulus * (i_fa + i_ss),
                ..Default::default()
            };
            section.validate(&format!("tower station {}", k + 1))?;
            Ok(BeamStation {
                z: s.height_fraction * height,
                section,
            })
        })
        .collect()
}
