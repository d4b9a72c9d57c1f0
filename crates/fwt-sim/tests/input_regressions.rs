//! Regression tests of issue 19 for inputs that reach `fwt-sim check`: a bad number in a file the
//! case names is refused with the file and line, never accepted or turned into a panic.

use std::path::{Path, PathBuf};
use std::process::Command;

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge")
}

/// A scratch copy of the free-decay case with a JONSWAP sea, so that `check` builds the wave
/// excitation from `hydro/Barge.3`; `edit_3` changes the copied `.3` file.
fn wave_case(test: &str, edit_3: impl Fn(String) -> String) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fwt-input-regr-{}-{test}", std::process::id()));
    std::fs::create_dir_all(dir.join("hydro")).unwrap();
    for f in ["Barge.1", "Barge.hst"] {
        std::fs::copy(cases_dir().join("hydro").join(f), dir.join("hydro").join(f)).unwrap();
    }
    let three = std::fs::read_to_string(cases_dir().join("hydro/Barge.3")).unwrap();
    std::fs::write(dir.join("hydro/Barge.3"), edit_3(three)).unwrap();
    std::fs::copy(
        cases_dir().join("structure.toml"),
        dir.join("structure.toml"),
    )
    .unwrap();
    let case = std::fs::read_to_string(cases_dir().join("free_decay_pitch4.toml")).unwrap();
    assert!(
        !case.contains("[waves]"),
        "the free-decay case has no sea of its own"
    );
    let case = case + "\n[waves]\nhs = 2.0\ntp = 10.0\n";
    std::fs::write(dir.join("case.toml"), case).unwrap();
    dir.join("case.toml")
}

fn check(case: &Path) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("check")
        .arg(case)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (out.status.success(), stderr)
}

#[test]
fn a_nan_in_the_excitation_file_is_refused_with_file_and_line() {
    let good = wave_case("good", |s| s);
    let (ok, err) = check(&good);
    assert!(ok, "the unedited sea case must pass: {err}");
    // third data line, the real part of the heave excitation
    let bad = wave_case("nan", |s| {
        s.lines()
            .enumerate()
            .map(|(k, l)| {
                if k == 2 {
                    let mut f: Vec<&str> = l.split_whitespace().collect();
                    f[5] = "NaN";
                    f.join(" ")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    });
    let (ok, err) = check(&bad);
    assert!(!ok, "a NaN in Barge.3 must be refused");
    assert!(err.contains("Barge.3:3"), "{err}");
    // without [waves] the run does not use the .3, but `check` reads the whole database
    let text = std::fs::read_to_string(&bad).unwrap();
    let no_sea = bad.with_file_name("no_sea.toml");
    std::fs::write(&no_sea, text.split("\n[waves]").next().unwrap()).unwrap();
    let (ok, err) = check(&no_sea);
    assert!(!ok, "check reads every file of hydro.potential_file");
    assert!(err.contains("Barge.3:3"), "{err}");
    std::fs::remove_dir_all(good.parent().unwrap()).ok();
    std::fs::remove_dir_all(bad.parent().unwrap()).ok();
}

// Issue 19: `fwt-sim ident` sorted magnitudes with `partial_cmp(..).unwrap()`; a NaN in the
// database must stop it at the reader with the file and line, not reach the identification.
#[test]
fn a_nan_in_the_radiation_database_stops_ident_with_file_and_line() {
    let dir = std::env::temp_dir().join(format!("fwt-input-regr-{}-ident", std::process::id()));
    std::fs::create_dir_all(dir.join("hydro")).unwrap();
    let one = std::fs::read_to_string(cases_dir().join("hydro/Barge.1")).unwrap();
    let one: Vec<String> = one
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 40 {
                // an added-mass entry (every row has one; the PER <= 0 rows have no damping)
                let mut f: Vec<&str> = l.split_whitespace().collect();
                f[3] = "NaN";
                f.join(" ")
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(dir.join("hydro/Barge.1"), one.join("\n")).unwrap();
    let case = std::fs::read_to_string(cases_dir().join("ident_radiation.toml")).unwrap();
    assert!(
        case.contains("wamit_root = \"hydro/Barge\""),
        "the shipped case reads hydro/Barge"
    );
    std::fs::write(dir.join("ident_radiation.toml"), case).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("ident")
        .arg(dir.join("ident_radiation.toml"))
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a NaN in Barge.1 must be refused");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("Barge.1:41"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
