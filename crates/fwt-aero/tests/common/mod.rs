//! Shared helpers for the reference comparisons: the NREL 5-MW rotor from the OpenFAST deck and
//! AeroDyn output readers. Tests skip (with a message) when the shared reference data is absent.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use fwt_aero::blade::{BladeDef, RotorDef};
use fwt_aero::polar::Polar;

pub const AIRFOILS: [&str; 8] = [
    "Cylinder1",
    "Cylinder2",
    "DU40_A17",
    "DU35_A17",
    "DU30_A17",
    "DU25_A17",
    "DU21_A17",
    "NACA64_A17",
];

/// The NREL 5-MW rotor read from the deck's AeroDyn files, if present.
pub fn deck_rotor() -> Option<RotorDef> {
    let blade =
        fwt_core::testdata::reference_file("openfast/deck/NRELOffshrBsline5MW_AeroDyn_blade.dat")?;
    let deck = blade.parent().unwrap().to_path_buf();
    let airfoils = AIRFOILS
        .iter()
        .map(|n| Polar::read(&deck.join(format!("Airfoils/{n}.dat"))).unwrap())
        .collect();
    Some(RotorDef {
        n_blades: 3,
        hub_radius: 1.5,
        blade: BladeDef::read_aerodyn(&blade).unwrap(),
        airfoils,
    })
}

/// The rotor from the project's case files (always present in the repository).
pub fn case_rotor() -> RotorDef {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw/nrel5mw_rotor.toml");
    RotorDef::read_toml(&p).unwrap()
}

/// A reference output, read by the project's one `.out` reader (`fwt_core::openfast_out`).
pub struct OutFile(pub fwt_core::openfast_out::OutFile);

impl OutFile {
    pub fn read_gz(path: &Path) -> OutFile {
        OutFile(fwt_core::openfast_out::read_openfast_out(path).unwrap())
    }
    pub fn column(&self, name: &str) -> Vec<f64> {
        self.0
            .channel(name)
            .unwrap_or_else(|| panic!("no column {name}"))
            .to_vec()
    }
}

/// Phase (rad) of the component at `freq` (Hz) of a series sampled at `dt`.
pub fn phase_at(series: &[f64], dt: f64, freq: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in series.iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * freq * i as f64 * dt;
        re += v * w.cos();
        im -= v * w.sin();
    }
    im.atan2(re)
}
