//! `--set KEY=VALUE` works on every subcommand that reads a case file (`run`, `check`, `modes`,
//! `campbell`, `sweep` had it; `bvp2d`, `aero`, `ident`, `control-replay` use the same rule),
//! and a bad override or a misspelt key is an error naming it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fwt_sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
}

fn case(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases")
        .join(relative)
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fwt_set_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn bvp2d_takes_overrides() {
    let out = out_dir("bvp2d");
    let status = fwt_sim()
        .arg("bvp2d")
        .arg(case("bvp2d/barge_upright.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--set", "omega={start=0.5,stop=0.6,step=0.1}"])
        .args(["--set", "methods=[\"analytical\"]"])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let csv = std::fs::read_to_string(out.join("barge_upright.csv")).unwrap();
    // header + one row per frequency (0.5, 0.6 rad/s) of the one pose and method
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(!csv.contains(",bem,"), "{csv}");
}

#[test]
fn aero_takes_overrides() {
    let out = out_dir("aero");
    let status = fwt_sim()
        .arg("aero")
        .arg(case("nrel5mw/aero_pitching_platform.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--set", "time.t_max=1"])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let f = fwt_sim::output::read_openfast_out(out.join("aero_pitching_platform.out")).unwrap();
    let t = f.channel("Time").unwrap();
    assert!(
        (t[t.len() - 1] - 1.0).abs() < 1e-9,
        "last time {}",
        t[t.len() - 1]
    );
}

#[test]
fn a_bad_override_or_unknown_key_is_named() {
    for (sub, file, set, expected) in [
        ("bvp2d", "bvp2d/barge_upright.toml", "omeg", "--set omeg"),
        (
            "bvp2d",
            "bvp2d/barge_upright.toml",
            "colour=3",
            "unknown field `colour`",
        ),
        (
            "aero",
            "nrel5mw/aero_pitching_platform.toml",
            "time.tmax=1",
            "tmax",
        ),
        (
            "ident",
            "nrel5mw_itibarge/ident_radiation.toml",
            "colour=3",
            "colour",
        ),
        (
            "control-replay",
            "nrel5mw/control_replay_native.toml",
            "colour=3",
            "colour",
        ),
    ] {
        let o = fwt_sim()
            .arg(sub)
            .arg(case(file))
            .arg("--out")
            .arg(out_dir("bad"))
            .args(["--set", set])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{sub} --set {set} succeeded");
        assert!(err.contains(expected), "{sub} --set {set}: {err}");
    }
}
