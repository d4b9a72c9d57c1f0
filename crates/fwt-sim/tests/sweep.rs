//! `fwt-sim sweep` end to end on a cheap case (the ITI-barge platform free decay, 10 s per run;
//! no `../shared` needed): crossed and zipped axes, a run refused at planning (bad override) and
//! one failing at run time recorded while the others finish, resume by content hash,
//! bit-identical results on 1 and 2 workers and run twice, a crashing task process recorded,
//! `--collect`, and the Slurm script.

use std::path::{Path, PathBuf};
use std::process::Command;

use fwt_sim::sweep::local::{LocalOptions, run_local};
use fwt_sim::sweep::{Plan, RunState, SweepSpec, collect};

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_fwt-sim")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fwt-sweep-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sweep_file(dir: &Path) -> PathBuf {
    let case = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/free_decay_pitch4.toml")
        .canonicalize()
        .unwrap();
    let text = format!(
        r#"
description = "test sweep"
case = "{}"
set = ["simulation.duration=10.0"]

[[axes]]
"initial.pitch" = [2.0, 4.0, 6.0]

[[axes]]
"initial.heave" = [-0.127, 0.0]
"initial.surge" = {{ linspace = [0.0, 1.0, 2] }}

[[runs]]   # refused when planned: not an angle
set = ["initial.pitch=\"4 furlongs\""]

[[runs]]   # fails at its first step: one Newton iteration to an unreachable tolerance
set = ["integrator.max_iterations=1", "integrator.tolerance=1e-300", "integrator.max_step_halvings=0"]

[stats]
wohler = ["PtfmPitch=4"]
"#,
        case.display()
    );
    let p = dir.join("test_sweep.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep(args: &[&str]) -> (bool, String) {
    let out = Command::new(exe())
        .arg("sweep")
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap();
    (
        out.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}

/// Every result file of every run folder (not the log and status, which hold wall times).
fn result_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    let mut runs: Vec<_> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    runs.sort();
    for r in runs {
        let mut names: Vec<_> = std::fs::read_dir(&r)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                let n = p.file_name().unwrap().to_string_lossy();
                n != "run.log" && n != "status.json"
            })
            .collect();
        names.sort();
        for p in names {
            files.push((
                p.strip_prefix(dir).unwrap().display().to_string(),
                std::fs::read(&p).unwrap(),
            ));
        }
    }
    files.push((
        "stats.csv".into(),
        std::fs::read(dir.join("stats.csv")).unwrap(),
    ));
    files
}

#[test]
fn a_sweep_records_failures_resumes_and_reproduces_bit_for_bit() {
    let dir = scratch("main");
    let s = sweep_file(&dir);
    let a = dir.join("a");
    let b = dir.join("b");
    let (ok, text) = sweep(&[s.to_str().unwrap(), "--out", a.to_str().unwrap(), "-j", "1"]);
    assert!(!ok, "two runs fail, so the sweep reports failure: {text}");
    assert!(
        text.contains("8 runs: 6 ok, 2 failed, 0 incomplete, 0 pending"),
        "{text}"
    );

    let m = collect(&a).unwrap();
    let states: Vec<RunState> = m.runs.iter().map(|r| r.status).collect();
    assert_eq!(&states[..6], &[RunState::Ok; 6]);
    assert_eq!(&states[6..], &[RunState::Failed, RunState::Failed]);
    let e6 = m.runs[6].error.as_deref().unwrap();
    assert!(
        e6.contains("initial.pitch") && e6.contains("furlongs"),
        "{e6}"
    );
    let e7 = m.runs[7].error.as_deref().unwrap();
    assert!(e7.contains("Newton did not converge"), "{e7}");
    // the run that failed at run time kept its results up to the failure
    assert!(a.join("runs/r0007/free_decay_pitch4.out").is_file());
    // the axes: pitch slowest, the zipped heave and surge fastest
    assert_eq!(
        m.runs[1].overrides,
        vec![
            "simulation.duration=10.0",
            "initial.pitch=2.0",
            "initial.heave=0.0",
            "initial.surge=1.0"
        ]
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        json["runs"][1]["axes"]["initial.pitch"],
        serde_json::json!(2.0)
    );
    assert_eq!(
        json["runs"][6]["axes"]["initial.pitch"],
        serde_json::json!("4 furlongs")
    );
    assert_eq!(
        json["runs"][7]["axes"]["initial.pitch"],
        serde_json::Value::Null
    );
    assert_eq!(json["runs"][6]["status"], serde_json::json!("failed"));
    let manifest = std::fs::read_to_string(a.join("manifest.csv")).unwrap();
    assert!(manifest.starts_with(
        "run,status,wall_time_s,initial.pitch,initial.heave,initial.surge,overrides,hash,host,error\n"
    ));
    assert_eq!(manifest.lines().count(), 9);
    let table = std::fs::read_to_string(a.join("stats.csv")).unwrap();
    let header = table.lines().next().unwrap();
    assert_eq!(
        header,
        "run,initial.pitch,initial.heave,initial.surge,channel,unit,mean,std,min,max,del,m"
    );
    let pitch_rows: Vec<&str> = table
        .lines()
        .filter(|l| l.contains(",PtfmPitch,"))
        .collect();
    assert_eq!(pitch_rows.len(), 6, "one row per finished run");
    assert!(
        pitch_rows.iter().all(|l| l.ends_with(",4.0")),
        "the sweep's Wöhler exponent"
    );
    // a larger initial pitch gives a larger maximum pitch
    let max_of = |l: &str| l.split(',').nth(9).unwrap().parse::<f64>().unwrap();
    assert!(
        max_of(pitch_rows[0]) < max_of(pitch_rows[2])
            && max_of(pitch_rows[2]) < max_of(pitch_rows[4])
    );

    // 2 workers: the same bytes
    let (_, text2) = sweep(&[s.to_str().unwrap(), "--out", b.to_str().unwrap(), "-j", "2"]);
    assert!(text2.contains("6 ok, 2 failed"), "{text2}");
    assert_eq!(result_files(&a), result_files(&b), "1 vs 2 workers");

    // resume: finished runs are skipped (their files untouched), the failed run is retried
    let mtime = |p: &Path| std::fs::metadata(p).unwrap().modified().unwrap();
    let out0 = a.join("runs/r0000/free_decay_pitch4.out");
    let before = mtime(&out0);
    let (_, text3) = sweep(&[s.to_str().unwrap(), "--out", a.to_str().unwrap(), "-j", "2"]);
    assert!(
        text3.contains("ran 1 runs") && text3.contains("6 skipped"),
        "{text3}"
    );
    assert_eq!(mtime(&out0), before);

    // the same runs redone: the same bytes again
    let (_, text4) = sweep(&[s.to_str().unwrap(), "--out", a.to_str().unwrap(), "--force"]);
    assert!(text4.contains("ran 7 runs"), "{text4}");
    assert_eq!(result_files(&a), result_files(&b), "run twice");

    // a changed case (another duration) changes every hash: nothing is skipped
    let (_, text5) = sweep(&[
        s.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
        "--set",
        "simulation.duration=5.0",
    ]);
    assert!(
        text5.contains("ran 7 runs") && text5.contains("0 skipped"),
        "{text5}"
    );

    // other Wöhler exponents: the runs are kept, their statistics recomputed
    let changed = std::fs::read_to_string(&s)
        .unwrap()
        .replace("PtfmPitch=4", "PtfmPitch=6");
    std::fs::write(&s, changed).unwrap();
    let (_, text6) = sweep(&[s.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    assert!(
        text6.contains("ran 1 runs") && text6.contains("6 skipped"),
        "{text6}"
    );
    let table = std::fs::read_to_string(b.join("stats.csv")).unwrap();
    let rows: Vec<&str> = table
        .lines()
        .filter(|l| l.contains(",PtfmPitch,"))
        .collect();
    assert_eq!(rows.len(), 6);
    assert!(rows.iter().all(|l| l.ends_with(",6.0")), "{rows:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_task_process_that_dies_is_recorded_as_failed() {
    let dir = scratch("crash");
    let spec = SweepSpec::load(&sweep_file(&dir)).unwrap();
    let plan = Plan::build(&spec, &[]);
    let out = dir.join("out");
    // a "worker" that exits without writing a status, as a crashed process would
    let report = run_local(
        &out,
        &plan,
        &LocalOptions {
            jobs: 2,
            force: false,
            progress: false,
            exe: PathBuf::from("/bin/false"),
        },
    )
    .unwrap();
    assert_eq!(report.ran, 7);
    assert_eq!(report.manifest.count(RunState::Failed), 8);
    for r in &report.manifest.runs[..6] {
        let e = r.error.as_deref().unwrap();
        assert!(e.contains("ended without a result"), "{e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_slurm_script_has_one_array_task_per_run_to_do() {
    let dir = scratch("slurm");
    let s = sweep_file(&dir);
    let out = dir.join("out");
    let (ok, text) = sweep(&[
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--slurm",
        "--time",
        "00:05:00",
        "--mem",
        "1G",
        "--max-parallel",
        "4",
    ]);
    assert!(ok, "{text}");
    assert!(
        text.contains("8 runs: 7 to do, 0 finished earlier, 1 invalid"),
        "{text}"
    );
    let script = std::fs::read_to_string(out.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-5,7%4\n"), "{script}");
    assert!(script.contains("#SBATCH --time=00:05:00\n"));
    assert!(script.contains("#SBATCH --mem=1G\n"));
    assert!(script.contains("sweep --task \"$SLURM_ARRAY_TASK_ID\" --out"));
    // run one array task by hand, as Slurm would, then collect
    let status = Command::new("bash")
        .arg(out.join("sweep.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", "3")
        .status()
        .unwrap();
    assert!(status.success());
    let m = collect(&out).unwrap();
    assert_eq!(m.count(RunState::Ok), 1);
    assert_eq!(m.runs[3].status, RunState::Ok);
    assert_eq!(m.count(RunState::Pending), 6);
    // a run being redone (its task removed the statistics, its status not yet rewritten) is
    // left out of the table and shown incomplete, not an error
    let stats3 = out.join("runs/r0003/free_decay_pitch4.stats.csv");
    let kept = std::fs::read(&stats3).unwrap();
    std::fs::remove_file(&stats3).unwrap();
    let m = collect(&out).unwrap();
    assert_eq!(m.runs[3].status, RunState::Incomplete);
    assert_eq!(
        std::fs::read_to_string(out.join("stats.csv"))
            .unwrap()
            .lines()
            .count(),
        1
    );
    std::fs::write(&stats3, kept).unwrap();
    assert_eq!(collect(&out).unwrap().runs[3].status, RunState::Ok);
    assert!(
        std::fs::read_to_string(out.join("runs/r0003/run.log"))
            .unwrap()
            .contains("simulated 10.00 s")
    );
    // bad input is refused with the file and what was expected
    let (ok, text) = sweep(&["--collect", dir.join("nowhere").to_str().unwrap()]);
    assert!(!ok && text.contains("no plan.json"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_shipped_sweeps_expand_to_their_runs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/sweeps");
    let demo = SweepSpec::load(&dir.join("dlc_demo.toml")).unwrap();
    assert_eq!(demo.run_count(), 24);
    let runs = demo.expand(&[]);
    // the last axis (sea state) fastest, the first (wind speed) slowest
    assert!(runs[1].overrides.contains(&"waves.hs=4.0".to_string()));
    assert!(runs[23].overrides.contains(&"wind.speed=18.0".to_string()));
    assert!(runs[23].overrides.contains(&"wind.seed=3".to_string()));
    assert!(runs[23].overrides.contains(&"waves.seed=103".to_string()));
    let broken = SweepSpec::load(&dir.join("dlc_demo_broken.toml")).unwrap();
    assert_eq!(broken.run_count(), 26);
    assert_eq!(broken.expand(&[])[..24], runs[..]);
}
