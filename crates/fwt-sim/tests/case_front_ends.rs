//! The case-file front ends other than `run`: `--set KEY=VALUE` works on every subcommand that
//! reads a case file (`run`, `check`, `modes`, `campbell`, `sweep` had it; `bvp2d`, `aero`,
//! `ident`, `control-replay` use the same rule), a bad override or a misspelt key is an error
//! naming it, and the shipped bvp2d case gives the accuracy its documentation claims.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `fwt-sim <sub> cases/<file> --out <out> --set <s>...`.
fn fwt_sim(sub: &str, file: &str, out: &Path, sets: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fwt-sim"));
    c.arg(sub).arg(case(file)).arg("--out").arg(out);
    for s in sets {
        c.args(["--set", s]);
    }
    c.output().unwrap()
}

/// [`fwt_sim`], which must succeed.
fn fwt_sim_ok(sub: &str, file: &str, out: &Path, sets: &[&str]) {
    let o = fwt_sim(sub, file, out, sets);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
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
    fwt_sim_ok(
        "bvp2d",
        "bvp2d/barge_upright.toml",
        &out,
        &[
            "omega={start=0.5,stop=0.6,step=0.1}",
            "methods=[\"analytical\"]",
        ],
    );
    let csv = std::fs::read_to_string(out.join("barge_upright.csv")).unwrap();
    // header + one row per frequency (0.5, 0.6 rad/s) of the one pose and method
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(!csv.contains(",bem,"), "{csv}");
}

#[test]
fn aero_takes_overrides() {
    let out = out_dir("aero");
    fwt_sim_ok(
        "aero",
        "nrel5mw/aero_pitching_platform.toml",
        &out,
        &["time.t_max=1"],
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
        let o = fwt_sim(sub, file, &out_dir("bad"), &[set]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{sub} --set {set} succeeded");
        assert!(err.contains(expected), "{sub} --set {set}: {err}");
    }
}

/// The shipped upright-barge case runs at the validated settings of docs/bvp2d.md, so a user who
/// runs it gets the documented agreement of the two solvers (measured 0.71 % pointwise, lambda11
/// at 2 rad/s; the docs claim every quantity within 2 %). About 26 s in release.
#[test]
fn shipped_upright_barge_case_meets_the_validated_accuracy() {
    let out = out_dir("upright");
    fwt_sim_ok("bvp2d", "bvp2d/barge_upright.toml", &out, &[]);
    let text = std::fs::read_to_string(out.join("barge_upright.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let value = |r: &Vec<&str>, name: &str| r[col(name)].parse::<f64>().unwrap();
    let mut worst: f64 = 0.0;
    for bem in rows.iter().filter(|r| r[0] == "bem") {
        let omega = value(bem, "omega");
        let an = rows
            .iter()
            .find(|r| r[0] == "analytical" && value(r, "omega") == omega)
            .unwrap();
        for k in ["A11", "A33", "A55", "A15", "B11", "B33", "B55", "B15"] {
            let (a, b) = (value(an, k), value(bem, k));
            worst = worst.max((a - b).abs() / a.abs());
        }
        for x in ["X1", "X3", "X5"] {
            let mag =
                |r: &Vec<&str>| value(r, &format!("Re{x}")).hypot(value(r, &format!("Im{x}")));
            worst = worst.max((mag(an) - mag(bem)).abs() / mag(an));
        }
    }
    // measured 0.71 % (docs/bvp2d.md); claimed within 2 %
    assert!(
        worst < 0.015,
        "BEM vs analytical {:.2} % apart",
        100.0 * worst
    );
}
