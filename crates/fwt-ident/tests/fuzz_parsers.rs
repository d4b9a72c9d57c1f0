//! Mutation fuzzing of the HydroDyn state-space readers (`.ss`, `.ssexctn`) on files written by
//! this crate's writers (`fwt_core::fuzz`; budget per parser `FWT_FUZZ_SECONDS`, default 2 s;
//! docs/validation.md). Asserts no panic, no hang and no single allocation above 256 MiB.

use faer::Mat;
use fwt_core::fuzz::{Budget, CappedAllocator, fuzz};
use fwt_ident::StateSpace;
use fwt_ident::hydrodyn::{read_ss, read_ssexctn, write_ss, write_ssexctn};

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

fn model(n: usize, nin: usize, nout: usize) -> StateSpace {
    let a = Mat::<f64>::from_fn(n, n, |i, j| {
        if i == j {
            -0.2 - 0.1 * i as f64
        } else {
            0.03 * (i as f64 - j as f64)
        }
    });
    let b = Mat::<f64>::from_fn(n, nin, |i, j| ((i + 2 * j) as f64).sin() * 1e3);
    let c = Mat::<f64>::from_fn(nout, n, |i, j| ((3 * i + j) as f64).cos() * 1e-2);
    StateSpace::strictly_proper(a, b, c).unwrap()
}

fn written(name: &str, write: impl Fn(&std::path::Path)) -> Vec<u8> {
    let p = std::env::temp_dir().join(format!("fwt_ident_fuzz_seed_{}_{name}", std::process::id()));
    write(&p);
    let b = std::fs::read(&p).unwrap();
    std::fs::remove_file(&p).ok();
    b
}

#[test]
fn ss_reader_survives_mutations() {
    let seeds: Vec<Vec<u8>> = [2, 8]
        .iter()
        .map(|&n| {
            written(&format!("{n}.ss"), |p| {
                write_ss(p, &model(n, 6, 6), "fuzz seed").unwrap()
            })
        })
        .collect();
    let r = fuzz("hydrodyn_ss", "ss", &seeds, &Budget::default(), |_, p| {
        read_ss(p).is_ok()
    });
    assert!(r.accepted >= 2, "the unchanged seeds parse: {r}");
}

#[test]
fn ssexctn_reader_survives_mutations() {
    let seeds: Vec<Vec<u8>> = [2, 6]
        .iter()
        .map(|&n| {
            written(&format!("{n}.ssexctn"), |p| {
                let m = model(n, 1, 6).with_time_advance(12.0);
                write_ssexctn(p, &m, 0.3, "fuzz seed").unwrap()
            })
        })
        .collect();
    let r = fuzz(
        "hydrodyn_ssexctn",
        "ssexctn",
        &seeds,
        &Budget::default(),
        |_, p| read_ssexctn(p).is_ok(),
    );
    assert!(r.accepted >= 2, "the unchanged seeds parse: {r}");
}
