//! Mutation fuzzing of the WAMIT readers (`.1`, `.3`, `.hst`) on the shipped ITI-barge database
//! (`fwt_core::fuzz`; budget per parser `FWT_FUZZ_SECONDS`, default 2 s; docs/validation.md).
//! Asserts no panic, no hang and no single allocation above 256 MiB for every input.

use fwt_core::fuzz::{Budget, CappedAllocator, fuzz, head_lines};
use fwt_hydro::wamit::{Dimensions, read_hst, read_wamit1, read_wamit3};
use std::path::PathBuf;

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

const DIMS: Dimensions = Dimensions {
    rho: 1025.0,
    g: 9.80665,
    ulen: 1.0,
};

fn shipped(ext: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/hydro/Barge")
        .with_extension(ext);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{} (shipped): {e}", p.display()))
}

#[test]
fn wamit_1_reader_survives_mutations() {
    let full = shipped("1");
    // 3 periods (36 entries each) for speed, 20 periods, and the whole file
    let seeds = vec![head_lines(&full, 108), head_lines(&full, 720), full];
    let r = fuzz("wamit1", "1", &seeds, &Budget::default(), |_, p| {
        read_wamit1(p, &DIMS).is_ok()
    });
    assert!(r.accepted >= 3, "the unchanged seeds parse: {r}");
}

#[test]
fn wamit_3_reader_survives_mutations() {
    let full = shipped("3");
    let seeds = vec![head_lines(&full, 54), head_lines(&full, 540), full];
    let r = fuzz("wamit3", "3", &seeds, &Budget::default(), |_, p| {
        read_wamit3(p, &DIMS).is_ok()
    });
    assert!(r.accepted >= 3, "the unchanged seeds parse: {r}");
}

#[test]
fn hst_reader_survives_mutations() {
    let seeds = vec![shipped("hst")];
    let r = fuzz("hst", "hst", &seeds, &Budget::default(), |_, p| {
        read_hst(p, &DIMS).is_ok()
    });
    assert!(r.accepted >= 1, "the unchanged seed parses: {r}");
}

#[test]
fn map_input_reader_survives_mutations() {
    let Some(p) =
        fwt_core::testdata::reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat")
    else {
        return;
    };
    let seeds = vec![std::fs::read(p).unwrap()];
    let env = fwt_hydro::map_input::MapEnvironment {
        water_depth: Some(150.0),
    };
    let r = fuzz("map_input", "dat", &seeds, &Budget::default(), |b, p| {
        fwt_hydro::map_input::MapFile::parse(p, &String::from_utf8_lossy(b), &env).is_ok()
    });
    assert!(r.accepted >= 1, "the unchanged seed parses: {r}");
}
