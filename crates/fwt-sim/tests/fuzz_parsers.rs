//! Mutation fuzzing of the OpenFAST `.out` reader (`fwt_sim::output::read_openfast_out`, on the
//! reference free-decay output), of the `.outb` reader (`read_openfast_outb`, on files of our
//! writer in FileFmtID 4 and 3) and of case files (`Case::load` on mutated shipped cases, in a
//! scratch copy of `cases/` so that relative paths resolve) (`fwt_core::fuzz`; budget per parser
//! `FWT_FUZZ_SECONDS`, default 2 s; docs/validation.md). Asserts no panic, no hang and no single
//! allocation above 256 MiB.

use fwt_core::fuzz::{Budget, CappedAllocator, fuzz, head_lines};
use fwt_core::testdata::reference_file;
use fwt_sim::case::Case;
use std::path::{Path, PathBuf};

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

#[test]
fn openfast_out_reader_survives_mutations() {
    let Some(p) = reference_file("openfast/free_decay_pitch4/free_decay_pitch4.out") else {
        return;
    };
    let full = std::fs::read(p).unwrap();
    // header (6 lines), names, units and 10 / 300 rows
    let seeds = vec![head_lines(&full, 18), head_lines(&full, 308)];
    let r = fuzz("openfast_out", "out", &seeds, &Budget::default(), |_, p| {
        read_openfast_out_and_use(p)
    });
    assert!(r.accepted >= 2, "the unchanged seeds parse: {r}");
}

#[test]
fn openfast_outb_reader_survives_mutations() {
    use fwt_sim::output::{ChannelInfo, OpenFastOutbWriter, OutHeader, OutbFileFmt, OutputSink};
    let dir = fwt_core::fuzz::scratch_root().join(format!("fwt_fuzz_outb_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut seeds = Vec::new();
    for fmt in [OutbFileFmt::ChanLenIn, OutbFileFmt::NoCompressWithoutTime] {
        let path = dir.join(format!("seed{}.outb", fmt.id()));
        let mut w = OpenFastOutbWriter::create(&path, OutHeader::new("fuzz seed"))
            .unwrap()
            .with_format(fmt);
        w.begin(&[
            ChannelInfo::new("PtfmPitch", "deg", "platform"),
            ChannelInfo::new("PtfmHeave", "m", "platform"),
        ])
        .unwrap();
        for k in 0..30 {
            let t = 0.05 * k as f64;
            w.row(t, &[4.0 * (0.55 * t).cos(), -0.127 * t]).unwrap();
        }
        w.finish().unwrap();
        seeds.push(std::fs::read(&path).unwrap());
    }
    let r = fuzz(
        "openfast_outb",
        "outb",
        &seeds,
        &Budget::default(),
        |_, p| match fwt_sim::output::read_openfast_outb(p) {
            Ok(f) => {
                std::hint::black_box((f.time().len(), f.n_rows(), f.channel("PtfmPitch")));
                true
            }
            Err(_) => false,
        },
    );
    assert!(r.accepted >= 2, "the unchanged seeds parse: {r}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn read_openfast_out_and_use(p: &Path) -> bool {
    match fwt_sim::output::read_openfast_out(p) {
        Ok(f) => {
            std::hint::black_box((f.time().len(), f.n_rows(), f.channel("PtfmPitch")));
            true
        }
        Err(_) => false,
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// Fuzzes `Case::load` with mutations of the named cases of `cases/<folder>`, written into a
/// scratch copy of that folder (and of its sibling `nrel5mw_itibarge`, which others refer to),
/// with the cases' `../../../shared/` paths made absolute.
fn fuzz_cases(folder: &str, names: &[&str]) {
    let cases = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cases");
    let root = fwt_core::fuzz::scratch_root().join(format!(
        "fwt_sim_fuzz_cases_{}_{folder}",
        std::process::id()
    ));
    for f in [folder, "nrel5mw_itibarge"] {
        copy_dir(&cases.join(f), &root.join(f));
    }
    let target = root.join(folder).join("fuzz_case.toml");
    // the cases refer to ../shared relative to the repository: make those paths absolute
    let Some(shared) = fwt_core::testdata::shared_dir() else {
        return;
    };
    let seeds: Vec<Vec<u8>> = names
        .iter()
        .map(|n| {
            std::fs::read_to_string(cases.join(folder).join(n))
                .unwrap()
                .replace("\"../../../shared/", &format!("\"{}/", shared.display()))
                .into_bytes()
        })
        .collect();
    let r = fuzz(
        &format!("case_{folder}"),
        "toml",
        &seeds,
        &Budget::default(),
        |b, _| {
            fwt_core::fuzz::write_fresh(&target, b).unwrap();
            Case::load(&target, &[]).is_ok()
        },
    );
    assert!(r.accepted >= names.len(), "the unchanged seeds load: {r}");
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn case_files_of_the_barge_survive_mutations() {
    fuzz_cases(
        "nrel5mw_itibarge",
        &[
            "free_decay_pitch4.toml",
            "free_decay_pitch4_catenary.toml",
            "controller_14mps_floff.toml",
        ],
    );
}

#[test]
fn case_files_of_the_turbine_and_the_2d_section_survive_mutations() {
    fuzz_cases(
        "nrel5mw",
        &["startup_14mps_fixed.toml", "aero_pitching_platform.toml"],
    );
    fuzz_cases("van_daalen", &["lpv_balanced.toml", "lpv_physical.toml"]);
}

/// Fuzzes the deck import (`fwt_sim::deck::import` and the case checks of its table) with
/// mutations of each module file of the reference deck in turn, the others left intact.
#[test]
fn openfast_decks_survive_mutations() {
    let Some(fst) = reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge.fst") else {
        return;
    };
    let deck_dir = fst.parent().unwrap();
    let root =
        fwt_core::fuzz::scratch_root().join(format!("fwt_sim_fuzz_deck_{}", std::process::id()));
    std::fs::create_dir_all(&root).unwrap();
    for e in std::fs::read_dir(deck_dir).unwrap() {
        let p = e.unwrap().path();
        let dst = root.join(p.file_name().unwrap());
        let _ = std::fs::remove_file(&dst);
        std::os::unix::fs::symlink(&p, &dst).unwrap();
    }
    let target = root.join(fst.file_name().unwrap());
    for (label, file) in [
        ("fst", "NRELOffshrBsline5MW_ITIBarge.fst"),
        ("elastodyn", "NRELOffshrBsline5MW_ITIBarge_ElastoDyn.dat"),
        ("elastodyn_tower", "NRELOffshrBsline5MW_ElastoDyn_Tower.dat"),
        ("aerodyn", "NRELOffshrBsline5MW_AeroDyn.dat"),
        ("servodyn", "NRELOffshrBsline5MW_ITIBarge_ServoDyn.dat"),
        (
            "inflowwind",
            "NRELOffshrBsline5MW_InflowWind_Steady14mps.dat",
        ),
        ("seastate", "NRELOffshrBsline5MW_ITIBarge_SeaState.dat"),
        ("hydrodyn", "NRELOffshrBsline5MW_ITIBarge_HydroDyn.dat"),
    ] {
        let original = std::fs::read(deck_dir.join(file)).unwrap();
        let path = root.join(file);
        let r = fuzz(
            &format!("deck_{label}"),
            "dat",
            std::slice::from_ref(&original),
            &Budget::default(),
            |b, _| {
                fwt_core::fuzz::write_fresh(&path, b).unwrap();
                match fwt_sim::deck::import(&target, None) {
                    Ok(d) => Case::from_table(&target, d.table).is_ok(),
                    Err(e) => {
                        std::hint::black_box(e.to_string());
                        false
                    }
                }
            },
        );
        println!("{r}");
        assert!(r.accepted >= 1, "the unchanged {file} imports: {r}");
        std::fs::remove_file(&path).unwrap();
        std::os::unix::fs::symlink(deck_dir.join(file), &path).unwrap();
    }
    std::fs::remove_dir_all(&root).ok();
}

/// Checkpoint files (`fwt-sim run --resume FILE`): mutations of a checkpoint of the floating
/// turbine after 40 steps (every subsystem with state: aero induction memory, ROSCO, radiation
/// convolution and wave phasors, catenary, drag), restored into the same assembly. Nearly every
/// mutation is refused by the checksum; truncations and the random inputs exercise the header.
#[test]
fn checkpoints_survive_mutations() {
    if reference_file("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    let case_path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/controller_14mps_flon.toml");
    let case = Case::load(&case_path, &[]).unwrap();
    let mut co = fwt_sim::runner::build(&case).unwrap();
    co.initialize().unwrap();
    for _ in 0..40 {
        co.step().unwrap();
    }
    let seed = co.checkpoint().unwrap();
    let target = std::cell::RefCell::new(fwt_sim::runner::build(&case).unwrap());
    let r = fuzz(
        "checkpoint",
        "chk",
        std::slice::from_ref(&seed),
        &Budget::default(),
        |b, _| target.borrow_mut().restore(b).is_ok(),
    );
    println!("{r}");
    assert!(r.accepted >= 1, "the unchanged checkpoint restores: {r}");

    // Behind the checksum: the same mutations of the state, re-sealed with a matching checksum
    // (FNV-1a 64, written out here as an independent check of the format), so that the decoders
    // of the coordinator and of every subsystem see them.
    let fnv1a = |bytes: &[u8]| {
        bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    };
    assert_eq!(&seed[..8], b"FWTCHK04");
    assert_eq!(seed[8..16], fnv1a(&seed[16..]).to_le_bytes());
    let body = seed[16..].to_vec();
    let r = fuzz(
        "checkpoint_state",
        "chk",
        std::slice::from_ref(&body),
        &Budget::default(),
        |b, _| {
            let mut sealed = b"FWTCHK04".to_vec();
            sealed.extend(fnv1a(b).to_le_bytes());
            sealed.extend_from_slice(b);
            target.borrow_mut().restore(&sealed).is_ok()
        },
    );
    println!("{r}");
    assert!(r.accepted >= 1, "the unchanged state restores: {r}");
}
