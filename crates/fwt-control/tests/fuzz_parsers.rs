//! Mutation fuzzing of the controller inputs: `DISCON.IN` (through `Rosco::from_file`, which also
//! reads the Cp table it names, then three controller steps), the rotor-performance table and
//! the replay sequences (`fwt_core::fuzz`; budget per parser `FWT_FUZZ_SECONDS`, default 2 s;
//! docs/validation.md). Asserts no panic, no hang and no single allocation above 256 MiB.

use fwt_control::replay::{read_sequence, sequence_step};
use fwt_control::{Controller, ControllerInputs, Rosco, RotorPerformance};
use fwt_core::fuzz::{Budget, CappedAllocator, fuzz, head_lines};
use fwt_core::testdata::reference_file;
use std::path::PathBuf;

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

fn scratch(name: &str) -> PathBuf {
    let d = fwt_core::fuzz::scratch_root()
        .join(format!("fwt_control_fuzz_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn discon_in_reader_survives_mutations() {
    let (Some(off), Some(on), Some(cp)) = (
        reference_file("openfast/deck/DISCON.IN"),
        reference_file("openfast/deck/DISCON_FlOn.IN"),
        reference_file("openfast/deck/Cp_Ct_Cq.NREL5MW.txt"),
    ) else {
        return;
    };
    let dir = scratch("discon");
    std::fs::copy(&cp, dir.join("Cp_Ct_Cq.NREL5MW.txt")).unwrap();
    let file = dir.join("DISCON.IN");
    let seeds = vec![std::fs::read(off).unwrap(), std::fs::read(on).unwrap()];
    let r = fuzz("discon_in", "IN", &seeds, &Budget::default(), |b, _| {
        fwt_core::fuzz::write_fresh(&file, b).unwrap();
        let Ok(mut c) = Rosco::from_file(&file, 0.0125) else {
            return false;
        };
        let mut u = ControllerInputs {
            generator_speed: 120.0,
            rotor_speed: 1.26,
            hub_wind_speed: 14.0,
            generator_torque: 4.0e4,
            ..ControllerInputs::default()
        };
        for k in 0..3 {
            u.time = k as f64 * 0.0125;
            if c.step(&u).is_err() {
                break;
            }
        }
        true
    });
    assert!(r.accepted >= 2, "the unchanged seeds parse: {r}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rotor_performance_reader_survives_mutations() {
    let Some(cp) = reference_file("openfast/deck/Cp_Ct_Cq.NREL5MW.txt") else {
        return;
    };
    let seeds = vec![std::fs::read(cp).unwrap()];
    let r = fuzz("cp_table", "txt", &seeds, &Budget::default(), |b, p| {
        RotorPerformance::parse(p, &String::from_utf8_lossy(b), 36, 26).is_ok()
    });
    assert!(r.accepted >= 1, "the unchanged seed parses: {r}");
}

#[test]
fn replay_sequence_reader_survives_mutations() {
    let full = std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/nrel5mw/control_replay_sequence.csv"),
    )
    .unwrap();
    // the header and 40 rows, and 1000 rows (the shipped file has 11 400)
    let seeds = vec![head_lines(&full, 45), head_lines(&full, 1005)];
    let r = fuzz(
        "replay_sequence",
        "csv",
        &seeds,
        &Budget::default(),
        |_, p| read_sequence(p).and_then(|s| sequence_step(p, &s)).is_ok(),
    );
    assert!(r.accepted >= 2, "the unchanged seeds parse: {r}");
}

// The crash of the 20 s fuzz run (issue 19): `PerfTableSize = 36 0` built a controller whose first
// step indexed the empty Cp table. Now `Rosco::from_file` refuses it naming the Cp file.
#[test]
fn an_empty_performance_table_size_is_refused() {
    let (Some(off), Some(cp)) = (
        reference_file("openfast/deck/DISCON.IN"),
        reference_file("openfast/deck/Cp_Ct_Cq.NREL5MW.txt"),
    ) else {
        return;
    };
    let dir = scratch("perf_size");
    std::fs::copy(&cp, dir.join("Cp_Ct_Cq.NREL5MW.txt")).unwrap();
    let text = std::fs::read_to_string(off).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("PerfTableSize"))
        .expect("PerfTableSize line");
    let bad = text.replace(line, &line.replacen("26", "0", 1));
    assert_ne!(bad, text);
    std::fs::write(dir.join("DISCON.IN"), bad).unwrap();
    let e = match Rosco::from_file(&dir.join("DISCON.IN"), 0.0125) {
        Ok(_) => panic!("an empty table must be refused"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("at least 1 x 1") && e.contains("Cp_Ct_Cq"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
