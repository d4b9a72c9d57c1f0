//! Shared helpers of the integration tests.
#![allow(dead_code)]
use fwt_control::drivetrain::{ClosedLoopSample, Drivetrain};
use fwt_control::{Controller, RoscoParameters, RotorPerformance};
use std::path::PathBuf;

pub fn cases() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw")
}

/// The ROSCO NREL 5-MW parameter file of the reference deck (`DISCON.IN`, floating feedback off,
/// or `DISCON_FlOn.IN`). These are third-party files: read from `../shared`, never copied into
/// the repository. The path may not exist: tests call [`discon_available`] first.
pub fn discon(floating: bool) -> PathBuf {
    let name = if floating {
        "DISCON_FlOn.IN"
    } else {
        "DISCON.IN"
    };
    fwt_core::testdata::reference_dir()
        .map(|d| d.join("openfast/deck").join(name))
        .unwrap_or_else(|| PathBuf::from("../shared/reference/openfast/deck").join(name))
}

/// True when both deck parameter files (and their Cp table) are present; prints SKIPPED otherwise.
pub fn discon_available() -> bool {
    fwt_core::testdata::reference_file("openfast/deck/DISCON.IN").is_some()
        && fwt_core::testdata::reference_file("openfast/deck/DISCON_FlOn.IN").is_some()
        && fwt_core::testdata::reference_file("openfast/deck/Cp_Ct_Cq.NREL5MW.txt").is_some()
}

pub fn plant(discon_in: &std::path::Path) -> (Drivetrain, RoscoParameters) {
    let (p, _) = RoscoParameters::read(discon_in).expect("DISCON.IN");
    let perf = RotorPerformance::read(
        &p.performance_file(discon_in),
        p.PerfTableSize[0],
        p.PerfTableSize[1],
    )
    .expect("Cp table");
    (Drivetrain::from_rosco(&p, perf), p)
}

/// Closed loop at constant wind from rotor speed `omega0`.
pub fn steady_run(
    c: &mut dyn Controller,
    plant: &Drivetrain,
    wind: f64,
    omega0: f64,
    duration: f64,
) -> Vec<ClosedLoopSample> {
    plant
        .run(c, omega0, 0.0, duration, 2, &|_| wind, &|_, _| {})
        .expect("closed loop")
}

pub fn mean<F: Fn(&ClosedLoopSample) -> f64>(
    log: &[ClosedLoopSample],
    from_time: f64,
    f: F,
) -> f64 {
    let sel: Vec<f64> = log
        .iter()
        .filter(|s| s.inputs.time >= from_time)
        .map(f)
        .collect();
    sel.iter().sum::<f64>() / sel.len() as f64
}

pub fn pitch(s: &ClosedLoopSample) -> f64 {
    s.commands.blade_pitch[0]
}

pub fn electrical_power(s: &ClosedLoopSample) -> f64 {
    s.inputs.electrical_power
}

pub const RPM: f64 = std::f64::consts::PI / 30.0;

/// A copy of a shipped DISCON file in `dir` with some switches changed (`(name, value)`), its Cp
/// file referenced by absolute path.
pub fn modified_discon(floating: bool, dir: &std::path::Path, changes: &[(&str, &str)]) -> PathBuf {
    let text = std::fs::read_to_string(discon(floating)).unwrap();
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            for (name, value) in changes {
                if l.contains(&format!("! {name} ")) || l.contains(&format!("! {name}\t")) {
                    return format!("{value}   ! {name} - changed for a test");
                }
            }
            l.replace(
                "\"Cp_Ct_Cq",
                &format!(
                    "\"{}/Cp_Ct_Cq",
                    discon(floating).parent().unwrap().display()
                ),
            )
        })
        .collect();
    std::fs::create_dir_all(dir).unwrap();
    let tag: String = changes.iter().map(|(n, v)| format!("{n}{v}")).collect();
    let path = dir.join(format!("DISCON_{tag}.IN"));
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}
