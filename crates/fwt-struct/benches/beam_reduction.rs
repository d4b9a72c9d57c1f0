//! Cost of building and Craig-Bampton-reducing the NREL 5-MW blade model (49 stations, one
//! element per interval: 48 elements, 294 DoFs), as the multibody model does once at start-up.
//! Uses the deck's ElastoDyn blade with EA, GJ and inertias from the BeamDyn file when the
//! reference data are present, else a tapered synthetic blade of the same size.
//! Run: `cargo bench -p fwt-struct --bench beam_reduction`.

use fwt_core::testdata::reference_file;
use fwt_struct::beam::{
    BeamMember, BeamSection, BeamStation, ModeSelection, ReducedMember, Supports,
};
use fwt_struct::readers::beamdyn::read_beamdyn_blade;
use fwt_struct::readers::elastodyn::{
    MissingBladeProperties, elastodyn_blade_stations, read_elastodyn_blade,
};

fn main() {
    divan::main();
}

fn stations() -> Vec<BeamStation> {
    let ed = reference_file("openfast/deck/NRELOffshrBsline5MW_Blade.dat");
    let bd = reference_file(
        "openfast/rotating_blade_gravity/inputs/BeamDyn_blades/NRELOffshrBsline5MW_BeamDyn_Blade.dat",
    );
    if let (Some(ed), Some(bd)) = (ed, bd)
        && let (Ok(ed), Ok(bd)) = (read_elastodyn_blade(ed), read_beamdyn_blade(bd))
        && let Ok(s) = elastodyn_blade_stations(&ed, 61.5, MissingBladeProperties::BeamDyn(&bd))
    {
        return s;
    }
    (0..49)
        .map(|k| {
            let x = k as f64 / 48.0;
            let taper = 1.0 - 0.9 * x;
            BeamStation {
                z: 61.5 * x,
                section: BeamSection {
                    twist: -0.23 * (1.0 - x),
                    ..BeamSection::centred(
                        700.0 * taper,
                        900.0 * taper.powi(3),
                        900.0 * taper.powi(3),
                        1.0e10 * taper,
                        1.8e10 * taper.powi(3),
                        1.8e10 * taper.powi(3),
                        5.0e9 * taper.powi(3),
                    )
                },
            }
        })
        .collect()
}

/// Meshing and assembling the full finite-element matrices.
#[divan::bench]
fn assemble_blade(bencher: divan::Bencher) {
    let s = stations();
    bencher.bench(|| {
        let member = BeamMember::from_stations(divan::black_box(&s), 1).unwrap();
        member.assemble()
    });
}

/// Full-model modes (dense generalized eigenproblem, 288 free DoFs).
#[divan::bench]
fn full_blade_modes(bencher: divan::Bencher) {
    let member = BeamMember::from_stations(&stations(), 1).unwrap();
    bencher.bench(|| member.modes(Supports::CANTILEVER, 6).unwrap());
}

/// Building and reducing N substructures with the thesis' 1/8 of the interior modes
/// (the thesis' 10 for the blade; 3 and 48 as the extremes of its Fig. 2.20).
#[divan::bench(args = [3, 10, 48])]
fn build_and_reduce_blade(bencher: divan::Bencher, substructures: usize) {
    let s = stations();
    bencher.bench(|| {
        let member = BeamMember::from_stations(divan::black_box(&s), 1).unwrap();
        ReducedMember::split_evenly(&member, substructures, ModeSelection::THESIS).unwrap()
    });
}
