//! Converts the NREL 5-MW AeroDyn blade and airfoil files of the shared OpenFAST deck into the
//! project's own case format under `cases/nrel5mw/` (figures carried over, with provenance).
//!
//! `cargo run --release -p fwt-aero --example convert_nrel5mw_deck [DECK_DIR] [OUT_DIR]`

use std::path::PathBuf;

use fwt_aero::blade::{BladeDef, RotorDef};
use fwt_aero::polar::Polar;

const AIRFOILS: [&str; 8] = [
    "Cylinder1",
    "Cylinder2",
    "DU40_A17",
    "DU35_A17",
    "DU30_A17",
    "DU25_A17",
    "DU21_A17",
    "NACA64_A17",
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut args = std::env::args().skip(1);
    let deck = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("../shared/reference/openfast/deck"));
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("cases/nrel5mw"));
    std::fs::create_dir_all(out.join("airfoils"))?;
    let mut files = Vec::new();
    let mut airfoils = Vec::new();
    for name in AIRFOILS {
        let src = deck.join(format!("Airfoils/{name}.dat"));
        let p = Polar::read(&src)?;
        let provenance = format!(
            "NREL 5-MW airfoil {name}: Cl, Cd, Cm table and AeroDyn UA inputs alpha0, T_f0 carried over from\n\
             the OpenFAST deck file Airfoils/{name}.dat (ROSCO example NREL-5MW, values of Jonkman et al. 2009,\n\
             NREL/TP-500-38060; DOWEC data corrected for rotational stall delay by J. Jonkman).\n\
             Converted by `cargo run -p fwt-aero --example convert_nrel5mw_deck`. The lift slope is derived\n\
             from the table by fwt-aero (as AeroDyn does when C_lalpha is not given)."
        );
        let text = p.to_project_text(
            &provenance,
            p.stall.map(|s| (s.alpha0.to_degrees() * 1e9).round() / 1e9),
        );
        let file = format!("airfoils/{name}.polar");
        std::fs::write(out.join(&file), text)?;
        files.push(file);
        airfoils.push(p);
    }
    let blade = BladeDef::read_aerodyn(&deck.join("NRELOffshrBsline5MW_AeroDyn_blade.dat"))?;
    let rotor = RotorDef {
        n_blades: 3,
        hub_radius: 1.5,
        blade,
        airfoils,
    };
    let provenance = "NREL 5-MW rotor, aerodynamic definition (Jonkman et al. 2009, NREL/TP-500-38060).\n\
        Stations (BlSpn, BlTwist, BlChord, BlAFID) carried over from the OpenFAST deck file\n\
        NRELOffshrBsline5MW_AeroDyn_blade.dat (r-test 5MW_Baseline); the aerodynamic-centre offsets\n\
        BlCrvAC/BlSwpAC are not used by fwt-aero. Hub radius 1.5 m, tip radius 63 m.\n\
        Converted by `cargo run -p fwt-aero --example convert_nrel5mw_deck`.\n\
        Fields: n_blades (-), hub_radius (m), airfoils (files relative to this one), span (m from the\n\
        blade root), chord (m), twist_deg (deg, positive to feather), airfoil_id (1-based).";
    std::fs::write(
        out.join("nrel5mw_rotor.toml"),
        rotor.to_toml(&files, provenance),
    )?;
    println!(
        "wrote {} airfoils and nrel5mw_rotor.toml to {}",
        files.len(),
        out.display()
    );
    Ok(())
}
