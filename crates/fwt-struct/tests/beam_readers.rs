//! Readers of the ElastoDyn blade/tower and BeamDyn blade files of the shared OpenFAST deck:
//! values against the files, masses against the OpenFAST summaries, and typed errors that name
//! file, line and field for corrupted copies.

use std::path::{Path, PathBuf};

use fwt_core::testdata::reference_file;
use fwt_struct::beam::BeamMember;
use fwt_struct::readers::ReadError;
use fwt_struct::readers::beamdyn::{
    beamdyn_blade_stations, read_beamdyn_blade, read_beamdyn_primary,
};
use fwt_struct::readers::elastodyn::{
    MissingBladeProperties, TowerMaterial, elastodyn_blade_stations, elastodyn_tower_stations,
    read_elastodyn_blade, read_elastodyn_tower,
};

const ED_BLADE: &str = "openfast/deck/NRELOffshrBsline5MW_Blade.dat";
const ED_TOWER: &str = "openfast/deck/NRELOffshrBsline5MW_ElastoDyn_Tower.dat";
const BD_PRIMARY: &str = "openfast/rotating_blade_gravity/inputs/BeamDyn_blades/BD.dat";
const BD_BLADE: &str =
    "openfast/rotating_blade_gravity/inputs/BeamDyn_blades/NRELOffshrBsline5MW_BeamDyn_Blade.dat";

/// A copy of `original` with `from` replaced by `to` (exactly once) in a scratch folder.
fn corrupted(original: &Path, name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(original).unwrap();
    assert_eq!(
        text.matches(from).count(),
        1,
        "pattern {from:?} must be unique"
    );
    let dir = std::env::temp_dir().join(format!("fwt_beam_readers_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

#[test]
fn elastodyn_blade_file_values_and_mass() {
    let Some(path) = reference_file(ED_BLADE) else {
        return;
    };
    let blade = read_elastodyn_blade(&path).unwrap();
    assert_eq!(blade.stations.len(), 49);
    let s = blade.stations[2]; // line 19 of the file
    assert_eq!(
        (
            s.span_fraction,
            s.structural_twist_deg,
            s.mass_density,
            s.flap_stiffness,
            s.edge_stiffness
        ),
        (0.01951, 13.308, 773.363, 1.94249e10, 1.95586e10)
    );
    assert_eq!(s.pitch_axis, None); // v5 layout without the PitchAxis column
    assert_eq!(blade.mass_factor, 1.04536);
    assert_eq!(blade.damping_percent, [0.477465; 3]);
    assert_eq!(
        blade.flap_mode_1,
        Some([0.0622, 1.7254, -3.2452, 4.7131, -2.2555])
    );
    assert_eq!(
        blade.edge_mode_1,
        Some([0.3627, 2.5337, -3.5772, 2.376, -0.6952])
    );

    let ratios = MissingBladeProperties::Ratios {
        axial_per_bending: 0.5,
        torsion_per_bending: 0.3,
        polar_gyration_squared: 2.0,
    };
    let stations = elastodyn_blade_stations(&blade, 61.5, ratios).unwrap();
    let member = BeamMember::from_stations(&stations, 1).unwrap();
    // ElastoDyn summary (rotating_blade_gravity_ED.ED.sum): 17 536.614 kg, from BMassDen x
    // AdjBlMs interpolated at the centres of 17 equal blade elements (its midpoint rule).
    let nodes = 17;
    let midpoint: f64 = (0..nodes)
        .map(|k| {
            let z = (k as f64 + 0.5) * 61.5 / nodes as f64;
            let i = stations.partition_point(|s| s.z < z);
            let (a, b) = (&stations[i - 1], &stations[i]);
            let t = (z - a.z) / (b.z - a.z);
            a.section.mass_per_length + t * (b.section.mass_per_length - a.section.mass_per_length)
        })
        .sum::<f64>()
        * 61.5
        / nodes as f64;
    println!("ElastoDyn blade mass by its 17-node rule {midpoint:.3} kg vs summary 17536.614 kg");
    assert!((midpoint - 17_536.614).abs() < 0.05, "{midpoint}");
    // The member integrates the stations exactly (trapezoid): 0.4 % more than ElastoDyn's rule.
    let mass = member.beam_mass();
    println!("ElastoDyn blade mass over the 49 stations {mass:.1} kg");
    assert!((mass / midpoint - 1.0).abs() < 1e-2, "{mass}");
    // Twist sign: OpenFAST's StrcTwst is positive to feather, the section frame turns by -StrcTwst.
    assert!((stations[0].section.twist + 13.308f64.to_radians()).abs() < 1e-15);
    // Flap stiffness resists deflection along x (bending about y).
    assert_eq!(stations[2].section.bending_stiffness_y, 1.94249e10);
    assert_eq!(stations[2].section.bending_stiffness_x, 1.95586e10);
}

#[test]
fn elastodyn_tower_file_values_and_mass() {
    let Some(path) = reference_file(ED_TOWER) else {
        return;
    };
    let tower = read_elastodyn_tower(&path).unwrap();
    assert_eq!(tower.stations.len(), 11);
    let top = tower.stations[10];
    assert_eq!(
        (
            top.height_fraction,
            top.mass_density,
            top.fore_aft_stiffness,
            top.side_side_stiffness
        ),
        (1.0, 2536.27, 1.1582e11, 1.1582e11)
    );
    assert_eq!(tower.damping_percent, [1.0; 4]);
    assert_eq!(
        tower.fore_aft_mode_1,
        Some([0.7004, 2.1963, -5.6202, 6.2275, -2.504])
    );
    let stations = elastodyn_tower_stations(&tower, 87.6, &TowerMaterial::NREL_5MW_STEEL).unwrap();
    let member = BeamMember::from_stations(&stations, 1).unwrap();
    // ElastoDyn summary: tower mass 347 460.232 kg (20-node midpoint rule; exact for the
    // nearly linear density). Measured difference 2e-7.
    let mass = member.beam_mass();
    println!("tower mass {mass:.1} kg vs ElastoDyn summary 347460.2 kg");
    assert!((mass / 347_460.232 - 1.0).abs() < 1e-5, "{mass}");
    // The stated steel gives the documented 6 m base diameter: r^2 = 2 I / A for a thin tube.
    let base = stations[0].section;
    let area = base.axial_stiffness / 210.0e9;
    let inertia = base.bending_stiffness_y / 210.0e9;
    let diameter = 2.0 * (2.0 * inertia / area).sqrt();
    println!("tower base diameter from the stated steel: {diameter:.3} m (documented 6 m)");
    // Measured 5.965 m.
    assert!((diameter - 6.0).abs() < 0.1, "{diameter}");
}

#[test]
fn beamdyn_files_values_and_mass() {
    let (Some(primary_path), Some(blade_path)) =
        (reference_file(BD_PRIMARY), reference_file(BD_BLADE))
    else {
        return;
    };
    let primary = read_beamdyn_primary(&primary_path).unwrap();
    assert_eq!(primary.key_points.len(), 49);
    assert_eq!(primary.key_points[48], [0.0, 0.0, 61.5, 0.0]);
    assert_eq!(primary.key_points[0][3], 13.308);
    assert_eq!(primary.blade_file, "NRELOffshrBsline5MW_BeamDyn_Blade.dat");
    let blade = read_beamdyn_blade(&blade_path).unwrap();
    assert_eq!(blade.stations.len(), 49);
    assert_eq!(blade.damping_mu, [1e-3, 1e-3, 1e-3, 0.0014, 0.0022, 0.0022]);
    let root = &blade.stations[0];
    assert_eq!(
        (root.stiffness[(2, 2)], root.stiffness[(5, 5)]),
        (9.72948e9, 5.5644e9)
    );
    assert_eq!((root.mass[(2, 2)], root.mass[(5, 5)]), (678.935, 1945.9));
    let stations = beamdyn_blade_stations(&primary, &blade).unwrap();
    let s = stations[2].section;
    // K44 = 1.95586e10 is EI about x (the ElastoDyn EdgStff), K55 = 1.94249e10 about y (FlpStff).
    assert_eq!(
        (s.bending_stiffness_x, s.bending_stiffness_y),
        (1.95586e10, 1.94249e10)
    );
    assert_eq!(
        (s.inertia_x, s.inertia_y, s.inertia_polar),
        (1066.38, 1091.52, 2157.9)
    );
    let member = BeamMember::from_stations(&stations, 1).unwrap();
    // BeamDyn summary (trapezoidal quadrature over the same 49 stations): 16 844.752 kg.
    let mass = member.beam_mass();
    println!("BeamDyn blade mass {mass:.3} kg vs BeamDyn summary 16844.752 kg");
    assert!((mass - 16_844.752).abs() < 0.01, "{mass}");
}

fn expect_error(
    result: Result<impl std::fmt::Debug, ReadError>,
    line: usize,
    field: &str,
) -> ReadError {
    let e = result.expect_err("corrupted file must be refused");
    println!("{e}");
    assert_eq!(e.line, line, "{e}");
    assert!(e.field.contains(field), "{e}");
    assert!(e.to_string().contains(&format!(":{line}:")), "{e}");
    e
}

#[test]
fn errors_name_file_line_and_field() {
    let (Some(blade), Some(tower), Some(bd)) = (
        reference_file(ED_BLADE),
        reference_file(ED_TOWER),
        reference_file(BD_BLADE),
    ) else {
        return;
    };
    // A garbled number in the third table row (line 19).
    let p = corrupted(&blade, "bad_number.dat", "7.7336300E+02", "7.73x6300E+02");
    let e = expect_error(read_elastodyn_blade(&p), 19, "row 3");
    assert_eq!(e.file, p);
    // A missing column: named by the header line (15).
    let p = corrupted(&blade, "no_flap.dat", "FlpStff  ", "FlpStiff ");
    expect_error(read_elastodyn_blade(&p), 15, "FlpStff");
    // A negative stiffness in the tower's last row (line 30).
    let p = corrupted(
        &tower,
        "negative.dat",
        "2.5362700E+03  1.1582000E+11",
        "2.5362700E+03 -1.1582000E+11",
    );
    expect_error(read_elastodyn_tower(&p), 30, "TwFAStif");
    // More stations announced than rows present: the first non-number line after the table.
    let p = corrupted(&tower, "count.dat", "11   NTwInpSt", "12   NTwInpSt");
    expect_error(read_elastodyn_tower(&p), 31, "row 12");
    // An unsymmetric BeamDyn stiffness matrix (root station, row 1 col 2 vs row 2 col 1).
    let p = corrupted(
        &bd,
        "unsym.dat",
        "  0.000000\r\n   9.729480E+08    0.000000E+00",
        "  0.000000\r\n   9.729480E+08    1.000000E+05",
    );
    expect_error(read_beamdyn_blade(&p), 15, "stiffness");
    // A missing file.
    let e = read_elastodyn_blade("/nonexistent/blade.dat").unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (0, "file"));
    if let Some(dir) = p.parent() {
        let _ = std::fs::remove_dir_all(dir);
    }
}
