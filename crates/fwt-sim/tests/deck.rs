//! OpenFAST decks as cases (`fwt_sim::deck`): the reference deck of case 3d runs and gives the
//! numbers of the hand-written case of the same test, `import` round-trips, the full flexible
//! deck runs, and bad decks are refused with the file, the line and the option.

use std::path::{Path, PathBuf};

use fwt_core::testdata::reference_file;
use fwt_sim::case::Case;
use fwt_sim::runner::{MemorySink, run_with_sink};

/// A scratch folder holding the deck's module files and `extra` (each linked by name, so a test
/// can replace one file with an edited copy).
fn deck_folder(test: &str, extra: &[PathBuf]) -> Option<PathBuf> {
    let deck = reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge.fst")?;
    let deck_dir = deck.parent().unwrap();
    let dir = std::env::temp_dir().join(format!("fwt-deck-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut sources: Vec<PathBuf> = std::fs::read_dir(deck_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    sources.extend(extra.iter().cloned());
    for src in sources {
        let dst = dir.join(src.file_name().unwrap());
        let _ = std::fs::remove_file(&dst);
        std::os::unix::fs::symlink(&src, &dst).unwrap();
    }
    Some(dir)
}

/// Case 3d FlOn's primary file placed beside the deck (its module files too).
fn flon_folder(test: &str) -> Option<(PathBuf, PathBuf)> {
    let inputs = reference_file("openfast/controller_platform_14mps/FlOn/inputs")?;
    let extra: Vec<PathBuf> = std::fs::read_dir(&inputs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    let dir = deck_folder(test, &extra)?;
    let fst = dir.join("controller_platform_14mps_FlOn.fst");
    Some((dir, fst))
}

fn run(case: &Case) -> MemorySink {
    let mut sink = MemorySink::default();
    run_with_sink(case, &mut sink, false).unwrap();
    sink
}

/// Largest relative difference over every channel and row, `|a - b| / max(|b|, 1e-6 max|b|)`.
fn max_relative_difference(a: &MemorySink, b: &MemorySink) -> f64 {
    assert_eq!(a.rows.len(), b.rows.len());
    let names_a: Vec<&str> = a.channels.iter().map(|c| c.name.as_str()).collect();
    let names_b: Vec<&str> = b.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names_a, names_b, "the same channels");
    let mut worst: f64 = 0.0;
    for k in 0..a.channels.len() {
        let scale = b.rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
        for (ra, rb) in a.rows.iter().zip(&b.rows) {
            let d = (ra[k] - rb[k]).abs();
            if d > 0.0 {
                worst = worst.max(d / rb[k].abs().max(1e-6 * scale).max(1e-300));
            }
        }
    }
    worst
}

fn hs2_components() -> Option<PathBuf> {
    reference_file(
        "openfast/wave_excitation_irregular/Hs2/wave_excitation_irregular_Hs2_wave_components.csv",
    )
}

#[test]
fn the_case_3d_deck_gives_the_numbers_of_the_hand_written_case() {
    let Some((_dir, fst)) = flon_folder("equal") else {
        return;
    };
    let Some(components) = hs2_components() else {
        return;
    };
    let duration = "simulation.duration=20".to_string();
    // The deck's JONSWAP record is OpenFAST's RANLUX stream; the hand-written case replays
    // the reference's very components, and so does the deck with this override.
    let waves = format!(
        "waves={{components={:?}}}",
        components.display().to_string()
    );
    let synthesised = Case::load(&fst, &[]).unwrap();
    assert!(
        synthesised.notes.iter().any(|n| n.contains("WaveSeed")),
        "the deck's sea state is reported as approximated: {:?}",
        synthesised.notes
    );
    let deck = Case::load(&fst, &[duration.clone(), waves]).unwrap();
    assert!(
        !deck.notes.iter().any(|n| n.contains("WaveSeed")),
        "OpenFAST's record replaces the synthesis: no approximation left to report"
    );
    let hand = Case::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/nrel5mw_itibarge/controller_14mps_flon.toml"),
        &[duration],
    )
    .unwrap();
    let (a, b) = (run(&deck), run(&hand));
    assert_eq!(a.rows.len(), 401);
    let worst = max_relative_difference(&a, &b);
    println!(
        "deck vs hand-written case 3d FlOn, 20 s, {} channels: max relative difference {worst:e}",
        a.channels.len()
    );
    // Issue target 1e-9 relative; measured 0 (bit for bit: the same values reach the same code).
    assert!(worst <= 1e-9, "{worst}");
}

#[test]
fn import_round_trips() {
    let Some((dir, fst)) = flon_folder("import") else {
        return;
    };
    let out = dir.join("imported").join("case.toml");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .args([
            "import",
            fst.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        stdout.contains("approximated: ") && stdout.contains("ignored ("),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    // Paths relative to the written file, so the case can move with the deck.
    assert!(
        text.contains("potential_file = \"../HydroData/Barge\""),
        "{text}"
    );
    let set = ["simulation.duration=10".to_string()];
    let imported = run(&Case::load(&out, &set).unwrap());
    let direct = run(&Case::load(&fst, &set).unwrap());
    let worst = max_relative_difference(&imported, &direct);
    println!("import -> run vs run of the .fst, 10 s: max relative difference {worst:e}");
    assert_eq!(worst, 0.0);
}

#[test]
fn the_full_flexible_deck_runs() {
    let Some(fst) = reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge.fst") else {
        return;
    };
    let case = Case::load(&fst, &["simulation.duration=1".to_string()]).unwrap();
    let f = &case.file;
    assert_eq!(f.tower.as_ref().unwrap().model, "flexible");
    assert_eq!(f.blades.as_ref().unwrap().model, "flexible");
    assert!(f.rotor.as_ref().unwrap().drivetrain_stiffness.is_some());
    // YawDOF on the flexible tower's top with ServoDyn's YawSpr / YawDamp
    assert_eq!(f.tower.as_ref().unwrap().yaw_stiffness, Some(9.02832e9));
    assert_eq!(f.tower.as_ref().unwrap().yaw_damping, Some(1.916e7));
    for what in ["TwFADOF1", "FlapDOF1", "DLL_FileName", "WaveSeed"] {
        assert!(
            case.notes.iter().any(|n| n.contains(what)),
            "{what} reported as approximated: {:?}",
            case.notes
        );
    }
    let sink = run(&case);
    let oop = sink.channel("OoPDefl1").expect("flexible-blade channel");
    let pitch = sink.channel("PtfmPitch").unwrap();
    println!(
        "full deck 1 s: OoPDefl1 {:.4} m, PtfmPitch {:.4} deg at t = 1 s",
        oop.last().unwrap(),
        pitch.last().unwrap()
    );
    assert!(oop.iter().all(|v| v.is_finite()) && pitch.iter().all(|v| v.is_finite()));
}

/// Edits one module file of a deck copy: the line containing `from` becomes `to`.
fn edited(dir: &Path, file: &str, from: &str, to: &str) {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{file} has no `{from}`");
    std::fs::remove_file(&path).unwrap();
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
}

fn load_error(fst: &Path) -> String {
    match Case::load(fst, &[]) {
        Ok(_) => panic!("{} was accepted", fst.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_decks_are_refused_with_the_file_line_and_option() {
    let fst_name = "NRELOffshrBsline5MW_ITIBarge.fst";
    let ed_name = "NRELOffshrBsline5MW_ITIBarge_ElastoDyn.dat";
    // A missing module file.
    let Some(dir) = deck_folder("missing", &[]) else {
        return;
    };
    edited(
        &dir,
        fst_name,
        "\"NRELOffshrBsline5MW_ITIBarge_ElastoDyn.dat\"",
        "\"NoSuchED.dat\"",
    );
    let e = load_error(&dir.join(fst_name));
    println!("{e}");
    assert!(
        e.contains(&format!("{fst_name}:41: EDFile: file")) && e.contains("NoSuchED.dat not found"),
        "{e}"
    );
    // BeamDyn blades.
    let dir = deck_folder("beamdyn", &[]).unwrap();
    edited(
        &dir,
        fst_name,
        "          1   CompElast",
        "          2   CompElast",
    );
    let e = load_error(&dir.join(fst_name));
    println!("{e}");
    assert!(
        e.contains(&format!("{fst_name}:"))
            && e.contains("CompElast: CompElast = 2 is not supported")
            && e.contains("BeamDyn"),
        "{e}"
    );
    // WaveMod = 6 (externally generated full wave kinematics).
    let dir = deck_folder("wavemod", &[]).unwrap();
    let ss = "NRELOffshrBsline5MW_ITIBarge_SeaState.dat";
    edited(
        &dir,
        ss,
        "             2   WaveMod",
        "             6   WaveMod",
    );
    let e = load_error(&dir.join(fst_name));
    println!("{e}");
    assert!(
        e.contains(&format!("{ss}:"))
            && e.contains("WaveMod: WaveMod = 6 is not supported; supported: 0"),
        "{e}"
    );
    // A truncated ElastoDyn file: the first entry it lacks is named.
    let dir = deck_folder("truncated", &[]).unwrap();
    let text = std::fs::read_to_string(dir.join(ed_name)).unwrap();
    let half: String = text.lines().take(60).map(|l| format!("{l}\n")).collect();
    std::fs::remove_file(dir.join(ed_name)).unwrap();
    std::fs::write(dir.join(ed_name), half).unwrap();
    let e = load_error(&dir.join(fst_name));
    println!("{e}");
    assert!(e.contains(ed_name) && e.contains("entry not found"), "{e}");
    // An option the simulator does not model, with its value: tower shadow.
    let dir = deck_folder("twrshadow", &[]).unwrap();
    let ad = "NRELOffshrBsline5MW_AeroDyn.dat";
    edited(
        &dir,
        ad,
        "          0   TwrShadow",
        "          1   TwrShadow",
    );
    let e = load_error(&dir.join(fst_name));
    println!("{e}");
    assert!(
        e.contains(&format!(
            "{ad}:8: TwrShadow: TwrShadow = 1 is not supported"
        )),
        "{e}"
    );
    // Not a glue-code file at all.
    let dir = deck_folder("notfst", &[]).unwrap();
    std::fs::remove_file(dir.join(fst_name)).unwrap();
    std::fs::write(dir.join(fst_name), "just\nsome\ntext\n").unwrap();
    let e = load_error(&dir.join(fst_name));
    assert!(
        e.contains("TMax: entry not found: not an OpenFAST glue-code"),
        "{e}"
    );
}

#[test]
fn out_file_fmt_chooses_the_result_formats() {
    let fst_name = "NRELOffshrBsline5MW_ITIBarge.fst";
    for (fmt, expected) in [("2", vec!["outb"]), ("3", vec!["out", "outb"])] {
        let Some(dir) = deck_folder(&format!("outfmt{fmt}"), &[]) else {
            return;
        };
        edited(
            &dir,
            fst_name,
            "          1   OutFileFmt",
            &format!("          {fmt}   OutFileFmt"),
        );
        let case = Case::load(&dir.join(fst_name), &[]).unwrap();
        assert_eq!(case.outputs, expected, "OutFileFmt = {fmt}");
    }
    let dir = deck_folder("outfmt4", &[]).unwrap();
    edited(
        &dir,
        fst_name,
        "          1   OutFileFmt",
        "          4   OutFileFmt",
    );
    let e = load_error(&dir.join(fst_name));
    assert!(
        e.contains("OutFileFmt: OutFileFmt = 4 is not supported"),
        "{e}"
    );
}

/// With the deck's DISCON library in place, the deck runs it (ServoDyn DLL_FileName); without,
/// the native ROSCO on DLL_InFile, reported as approximated.
#[test]
fn the_servodyn_library_is_called_when_present() {
    let Some(lib) = fwt_core::testdata::or_skip(
        fwt_control::find_rosco_library(),
        "the ROSCO library (rosco wheel)",
    ) else {
        return;
    };
    let Some((dir, fst)) = flon_folder("library") else {
        return;
    };
    let native = Case::load(&fst, &[]).unwrap();
    let c = native.file.control.as_ref().unwrap();
    assert_eq!(c.controller, fwt_control::ControllerKind::Native);
    assert!(
        native.notes.iter().any(|n| n.contains("DLL_FileName")),
        "{:?}",
        native.notes
    );
    std::os::unix::fs::symlink(&lib, dir.join("libdiscon.so")).unwrap();
    let library = Case::load(&fst, &["simulation.duration=2".to_string()]).unwrap();
    let c = library.file.control.as_ref().unwrap();
    assert_eq!(c.controller, fwt_control::ControllerKind::Library);
    assert_eq!(c.library.as_deref(), Some("libdiscon.so"));
    assert!(!library.notes.iter().any(|n| n.contains("DLL_FileName")));
    // It runs: ROSCO's library takes the deck's DISCON_FlOn.IN.
    let out = std::env::temp_dir().join(format!("fwt-deck-{}-library-out", std::process::id()));
    let summary = fwt_sim::runner::run(&library, &out, false).unwrap();
    assert!(summary.simulated_time > 1.99);
}

/// InflowWind: a power law (WindType 1 with PLexp) and a TurbSim file (WindType 3) become the
/// case's `power_law` and `bts` wind; the reference deck's full-field file is read and built.
#[test]
fn inflow_wind_types_map_to_the_case_wind() {
    let fst_name = "NRELOffshrBsline5MW_ITIBarge.fst";
    let ifw = "NRELOffshrBsline5MW_InflowWind_Steady14mps.dat";
    let Some(bts) = reference_file("wind/turb_14mps.bts") else {
        return;
    };
    let Some(dir) = deck_folder("powerlaw", &[]) else {
        return;
    };
    edited(&dir, ifw, "        0.0   PLexp", "        0.2   PLexp");
    let case = Case::load(&dir.join(fst_name), &[]).unwrap();
    let w = case.file.wind.as_ref().unwrap();
    assert_eq!(
        (w.kind.as_str(), w.speed, w.ref_height, w.exponent),
        ("power_law", 14.0, 90.0, 0.2)
    );
    let dir = deck_folder("bts", &[]).unwrap();
    edited(
        &dir,
        ifw,
        "          1   WindType",
        "          3   WindType",
    );
    let text = std::fs::read_to_string(dir.join(ifw)).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("FileName_BTS"))
        .unwrap()
        .to_string();
    edited(
        &dir,
        ifw,
        &line,
        &format!("\"{}\"    FileName_BTS   - TurbSim file", bts.display()),
    );
    let case = Case::load(
        &dir.join(fst_name),
        &["simulation.duration=0.1".to_string()],
    )
    .unwrap();
    let w = case.file.wind.as_ref().unwrap();
    assert_eq!(w.kind, "bts");
    assert_eq!(
        case.resolve(w.file.as_ref().unwrap())
            .canonicalize()
            .unwrap(),
        bts.canonicalize().unwrap()
    );
    // The TurbSim box is read and the turbine built on it.
    fwt_sim::runner::build(&case).unwrap();
}
