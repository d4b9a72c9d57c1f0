//! Bad case files give one clear error naming the file and the key, from the library and from
//! the `fwt-sim check` binary (which must exit non-zero without panicking).

use std::path::{Path, PathBuf};
use std::process::Command;

use fwt_sim::case::Case;

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge")
}

/// A scratch folder with the free-decay case, its structure file and hydro data, edited by `edit`.
fn scratch(
    test: &str,
    edit_case: impl Fn(String) -> String,
    edit_structure: impl Fn(String) -> String,
) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fwt-case-errors-{}-{test}", std::process::id()));
    std::fs::create_dir_all(dir.join("hydro")).unwrap();
    for f in ["Barge.1", "Barge.3", "Barge.hst"] {
        let src = cases_dir().join("hydro").join(f);
        if src.exists() {
            std::fs::copy(src, dir.join("hydro").join(f)).unwrap();
        }
    }
    let case = std::fs::read_to_string(cases_dir().join("free_decay_pitch4.toml")).unwrap();
    let structure = std::fs::read_to_string(cases_dir().join("structure.toml")).unwrap();
    std::fs::write(dir.join("case.toml"), edit_case(case)).unwrap();
    std::fs::write(dir.join("structure.toml"), edit_structure(structure)).unwrap();
    dir.join("case.toml")
}

fn check_cli(case: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("check")
        .arg(case)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "check accepted a bad case");
    assert!(
        !stderr.contains("panicked"),
        "the binary panicked: {stderr}"
    );
    stderr
}

fn expect_error(case: &Path, file: &str, key: &str, words: &str) {
    let e = Case::load(case, &[])
        .expect_err("the case must be refused")
        .to_string();
    println!("{e}");
    assert!(e.contains(file), "error does not name the file {file}: {e}");
    assert!(e.contains(key), "error does not name the key {key}: {e}");
    assert!(e.contains(words), "error does not say `{words}`: {e}");
    let cli = check_cli(case);
    assert!(
        cli.contains(key) && cli.contains(file),
        "CLI message: {cli}"
    );
    assert_eq!(
        cli.lines().filter(|l| l.starts_with("error")).count(),
        1,
        "one error line: {cli}"
    );
}

#[test]
fn missing_file_is_named() {
    let c = scratch(
        "missing",
        |s| s.replace("file = \"structure.toml\"", "file = \"nowhere.toml\""),
        |s| s,
    );
    expect_error(&c, "case.toml", "structure.file", "nowhere.toml");
}

#[test]
fn unknown_key_is_named() {
    let c = scratch(
        "unknown",
        |s| s.replace("output_dt = 0.05", "output_dt = 0.05\ndurration = 3.0"),
        |s| s,
    );
    expect_error(&c, "case.toml", "simulation", "unknown field `durration`");
}

#[test]
fn wrong_unit_is_named() {
    let c = scratch(
        "unit",
        |s| s.replace("pitch = 4.0              # deg", "pitch = \"4 m\""),
        |s| s,
    );
    expect_error(&c, "case.toml", "initial.pitch", "not an angle");
}

#[test]
fn nan_is_named() {
    let c = scratch("nan", |s| s.replace("heave = -0.127", "heave = nan"), |s| s);
    expect_error(&c, "case.toml", "initial.heave", "not a finite number");
}

#[test]
fn negative_mass_is_named() {
    let c = scratch(
        "mass",
        |s| s,
        |s| s.replace("mass = 5452000.0", "mass = -5452000.0"),
    );
    expect_error(&c, "structure.toml", "platform.mass", "non-negative");
}

#[test]
fn override_is_validated_like_the_file() {
    let c = scratch("override", |s| s, |s| s);
    let e = Case::load(&c, &["initial.pitch=\"4 s\"".into()])
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("initial.pitch") && e.contains("not an angle"),
        "{e}"
    );
    let ok = Case::load(&c, &["initial.pitch=8.59".into()]).unwrap();
    assert!((ok.initial_q[4] - 8.59f64.to_radians()).abs() < 1e-15);
}

#[test]
fn turbine_sections_that_do_not_apply_to_each_other_are_refused_naming_both() {
    let add = |extra: &'static str| move |c: String| format!("{c}\n{extra}\n");
    let same = |s: String| s;
    // [wind] without [aero]
    let p = scratch(
        "wind_no_aero",
        add("[wind]\ntype = \"uniform\"\nspeed = 10.0"),
        same,
    );
    expect_error(&p, "case.toml", "wind", "[aero]");
    // [aero] without [rotor]
    let p = scratch(
        "aero_no_rotor",
        add("[aero]\nrotor = \"r.toml\"\n[wind]\ntype = \"uniform\"\nspeed = 10.0"),
        same,
    );
    expect_error(&p, "case.toml", "aero", "[rotor]");
    // [body2d] with [hydro] (the free-decay case has [hydro])
    let p = scratch("body2d_hydro", add("[body2d]\nx = 1"), same);
    expect_error(&p, "case.toml", "structure", "[body2d]");
    // [control] with a held rotor
    let p = scratch(
        "control_held",
        add(
            "[rotor]\ngearbox_ratio = 97.0\ngenerator_inertia = 534.0\nspeed = \"held\"\n[control]\ncontroller = \"native\"\nparameters = \"x.in\"\n[aero]\nrotor = \"r.toml\"\n[wind]\ntype = \"uniform\"\nspeed = 10.0",
        ),
        same,
    );
    expect_error(&p, "case.toml", "rotor.speed", "held");
    // a generator efficiency given in percent
    let p = scratch(
        "efficiency",
        add(
            "[rotor]\ngearbox_ratio = 97.0\ngenerator_inertia = 534.0\ngenerator_efficiency = 94.4",
        ),
        same,
    );
    expect_error(&p, "case.toml", "rotor.generator_efficiency", "fraction");
    // an unknown base-motion mode
    let p = scratch("base_mode", add("[base_motion]\nmode = \"floating\""), same);
    expect_error(&p, "case.toml", "base_motion.mode", "floating");
}
