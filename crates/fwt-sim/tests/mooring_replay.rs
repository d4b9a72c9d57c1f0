//! `fwt-sim mooring`: the platform motion of the OpenFAST runs `controller_platform_14mps`
//! (FlOff, FlOn; MAP++ moorings of the ITI barge) replayed through the catenary model, every
//! fairlead tension compared with MAP++'s `T[1]..T[8]` of the same run (issue 11).
//!
//! Environment of the runs (their `.fst` and the deck README): gravity 9.80665 m/s^2, water
//! density 1025 kg/m^3, depth 150 m.

use std::path::{Path, PathBuf};
use std::process::Command;

use fwt_core::testdata::reference_file;
use fwt_hydro::catenary_mooring::{CatenarySystem, MooringEnvironment};
use fwt_sim::output::metrics::{Window, nrmse};
use fwt_sim::output::read_openfast_out;
use nalgebra::Vector6;

const MAP_FILE: &str = "openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat";

fn replay(map: &Path, run: &Path, out: &Path) -> PathBuf {
    let status = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("mooring")
        .arg(map)
        .arg("--motion")
        .arg(run)
        .arg("--out")
        .arg(out)
        .args(["--depth", "150", "--rho", "1025", "--gravity", "9.80665"])
        .status()
        .expect("running fwt-sim");
    assert!(status.success(), "fwt-sim mooring failed");
    let name = run.file_name().unwrap().to_string_lossy();
    out.join(format!(
        "{}.out",
        name.trim_end_matches(".gz").trim_end_matches(".out")
    ))
}

/// The `V [N]` row of the per-line table of a MAP++ summary file.
fn map_summary_vertical(path: &Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| l.trim_start().starts_with("V ") && l.contains("[N]"))
        .map(|l| l.rsplit('|').next().unwrap().trim().parse().unwrap())
        .collect()
}

fn check_run(case: &str) {
    let dir = format!("openfast/controller_platform_14mps/{case}");
    let Some(map) = reference_file(MAP_FILE) else {
        return;
    };
    let Some(run) = reference_file(&format!("{dir}/controller_platform_14mps_{case}.out.gz"))
    else {
        return;
    };
    let Some(sum) = reference_file(&format!("{dir}/controller_platform_14mps_{case}.MAP.sum"))
    else {
        return;
    };

    // initial vertical fairlead force: 257.3 kN per line in the MAP++ summary
    let env = MooringEnvironment {
        gravity: 9.80665,
        water_density: 1025.0,
        water_depth: Some(150.0),
    };
    let sys = CatenarySystem::from_map_file(&map, &env).unwrap();
    let st = sys.solve_pose(&Vector6::zeros()).unwrap();
    let v_map = map_summary_vertical(&sum);
    assert_eq!(v_map.len(), 8);
    for (k, ls) in st.lines.iter().enumerate() {
        let v = ls.solution.vertical;
        println!(
            "{case} line {}: VF {v:.3} N, MAP++ {:.3} N",
            k + 1,
            v_map[k]
        );
        // MAP++ prints 3 decimals; measured gap < 0.01 N
        assert!((v - v_map[k]).abs() < 0.05, "line {}", k + 1);
        assert!((v - 257.3e3).abs() < 0.1e3);
    }

    let out =
        std::env::temp_dir().join(format!("fwt_mooring_replay_{case}_{}", std::process::id()));
    let started = std::time::Instant::now();
    let written = replay(&map, &run, &out);
    println!(
        "{case}: replay of 6001 rows took {:.2} s (process)",
        started.elapsed().as_secs_f64()
    );
    let ours = read_openfast_out(&written).unwrap();
    let reference = read_openfast_out(&run).unwrap();
    let mut worst: f64 = 0.0;
    for i in 1..=8 {
        let name = format!("T[{i}]");
        let e = nrmse(
            ours.time(),
            ours.channel(&name).unwrap(),
            reference.time(),
            reference.channel(&name).unwrap(),
            Window::new(0.0, 300.0),
        )
        .unwrap();
        let r = reference.channel(&name).unwrap();
        let (lo, hi) = r
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        println!(
            "{case} {name}: NRMSE {:.4} % (MAP++ range {:.1} .. {:.1} kN)",
            100.0 * e,
            lo / 1e3,
            hi / 1e3
        );
        worst = worst.max(e);
    }
    std::fs::remove_dir_all(&out).ok();
    // target (issue 11): NRMSE <= 1 % for every line over 0-300 s. Measured with ElastoDyn's
    // orientation convention (the default for an OpenFAST file): worst line 0.089 % (FlOff),
    // 0.034 % (FlOn); asserted at about three times the worst.
    assert!(worst <= 0.003, "{case}: worst NRMSE {worst}");
}

#[test]
fn replay_floff_matches_map_tensions() {
    check_run("FlOff");
}

#[test]
fn replay_flon_matches_map_tensions() {
    check_run("FlOn");
}

#[test]
fn missing_depth_is_a_clear_error() {
    let Some(map) =
        fwt_core::testdata::reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat")
    else {
        return;
    };
    let out = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("mooring")
        .arg(&map)
        .args(["--motion", "no_such_run.out", "--out"])
        .arg(std::env::temp_dir().join("fwt_mooring_replay_nodepth"))
        .output()
        .expect("running fwt-sim");
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("NRELOffshrBsline5MW_ITIBarge4_MAP.dat:8") && e.contains("depth"),
        "{e}"
    );
}
