//! Mutation fuzzing of the aerodynamic input readers: AeroDyn airfoil polars (`.dat`, from the
//! reference deck), the project's `.polar` files (shipped in `cases/nrel5mw/airfoils`), the
//! AeroDyn blade file and TurbSim `.bts` boxes (`fwt_core::fuzz`; budget per parser
//! `FWT_FUZZ_SECONDS`, default 2 s; docs/validation.md). Asserts no panic, no hang and no single
//! allocation above 256 MiB; an accepted input is also evaluated (a polar at several angles, the
//! box at several points), since a parser that accepts garbage would move the panic there.

use fwt_aero::blade::BladeDef;
use fwt_aero::bts::TurbulenceBox;
use fwt_aero::polar::Polar;
use fwt_core::fuzz::{Budget, CappedAllocator, fuzz};
use fwt_core::testdata::reference_file;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

fn exercise_polar(p: &Polar) {
    for a in [-3.2, -1.0, -0.1, 0.0, 0.05, 0.3, 1.0, 3.2, f64::NAN] {
        std::hint::black_box(p.at(a));
    }
}

#[test]
fn project_polar_reader_survives_mutations() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw/airfoils");
    let seeds: Vec<Vec<u8>> = ["DU25_A17.polar", "Cylinder1.polar", "NACA64_A17.polar"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    let r = fuzz(
        "polar_project",
        "polar",
        &seeds,
        &Budget::default(),
        |b, p| {
            let text = String::from_utf8_lossy(b);
            Polar::parse_project(&text, p)
                .map(|x| exercise_polar(&x))
                .is_ok()
        },
    );
    assert!(r.accepted >= 3, "the unchanged seeds parse: {r}");
}

#[test]
fn aerodyn_polar_reader_survives_mutations() {
    let mut seeds = Vec::new();
    for f in ["DU25_A17.dat", "DU40_A17.dat", "Cylinder1.dat"] {
        let Some(p) = reference_file(&format!("openfast/deck/Airfoils/{f}")) else {
            return;
        };
        seeds.push(std::fs::read(p).unwrap());
    }
    let r = fuzz(
        "polar_aerodyn",
        "dat",
        &seeds,
        &Budget::default(),
        |b, p| {
            let text = String::from_utf8_lossy(b);
            Polar::parse_aerodyn(&text, p)
                .map(|x| exercise_polar(&x))
                .is_ok()
        },
    );
    assert!(r.accepted >= 3, "the unchanged seeds parse: {r}");
}

#[test]
fn aerodyn_blade_reader_survives_mutations() {
    let Some(p) = reference_file("openfast/deck/NRELOffshrBsline5MW_AeroDyn_blade.dat") else {
        return;
    };
    let seeds = vec![std::fs::read(p).unwrap()];
    let r = fuzz(
        "blade_aerodyn",
        "dat",
        &seeds,
        &Budget::default(),
        |b, p| BladeDef::parse_aerodyn(&String::from_utf8_lossy(b), p).is_ok(),
    );
    assert!(r.accepted >= 1, "the unchanged seed parses: {r}");
}

fn small_box(ny: usize, nz: usize, nt: usize, periodic: bool) -> TurbulenceBox {
    let mut data = Vec::with_capacity(nt * nz * ny * 3);
    for it in 0..nt {
        for iz in 0..nz {
            for iy in 0..ny {
                let x = (it * 7 + iz * 3 + iy) as f32;
                data.extend([10.0 + 0.3 * x.sin(), 0.5 * x.cos(), -0.2 * x.sin()]);
            }
        }
    }
    TurbulenceBox {
        ny,
        nz,
        nt,
        dy: 5.0,
        dz: 5.0,
        dt: 0.05,
        z_bottom: 60.0,
        z_hub: 90.0,
        mean_speed: 10.0,
        periodic,
        data,
        description: "fuzz seed".into(),
    }
}

#[test]
fn bts_reader_survives_mutations() {
    let seeds = vec![
        small_box(3, 4, 5, true).to_bts_bytes(),
        small_box(7, 7, 20, false).to_bts_bytes(),
    ];
    let r = fuzz("bts", "bts", &seeds, &Budget::default(), |b, _| {
        TurbulenceBox::parse(b, Path::new("fuzz.bts"))
            .map(|x| {
                for (t, y, z) in [(0.0, 0.0, 90.0), (1e9, -1e9, 1e9), (-3.0, 2.0, 61.0)] {
                    std::hint::black_box(x.velocity(t, &Vector3::new(3.0, y, z)));
                }
            })
            .is_ok()
    });
    assert!(r.accepted >= 2, "the unchanged seeds parse: {r}");
}
