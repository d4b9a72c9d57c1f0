//! `fwt-sim stats` against third-party post-processors on the same `.out` files: mean, std,
//! min and max against pCrunch (its own OpenFAST reader and statistics), the damage-equivalent
//! loads against the `rainflow` package's ASTM E1049 cycle counts; all within 0.1 %.
//! pCrunch's own DEL is a different estimate (fatpack: the signal classified into 256 levels,
//! the residue counted by the repeated-residue method instead of as ASTM half cycles, the ranges
//! binned into 100 bins): its deviation is printed, not asserted.
//!
//! `welch_psd_matches_scipy` checks the PSD of `fwt-sim plot` against `scipy.signal.welch`.
//!
//! Needs Python with `python3 -m pip install pcrunch==2.1.5 rainflow==3.3.0` (test-only);
//! without them the test says SKIPPED (`FWT_REQUIRE_PYTHON_REFERENCE=1` makes that a failure).
//! The files: two OpenFAST outputs of `../shared/reference` and one floating-turbine run of
//! ours in turbulent wind and irregular waves (60 s). Run it alone, with its figures:
//!
//!     cargo test --release -p fwt-sim --test stats_reference -- --nocapture

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use fwt_core::testdata::{reference_file, require_or_skip, shared_dir};
use fwt_sim::output::read_openfast_out;
use fwt_sim::output::stats::channel_statistics;

fn python_ready() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import pCrunch, rainflow"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        let msg = "SKIPPED: python3 with pCrunch and rainflow is needed \
                   (python3 -m pip install pcrunch==2.1.5 rainflow==3.3.0)";
        if std::env::var("FWT_REQUIRE_PYTHON_REFERENCE").is_ok_and(|v| v.trim() == "1") {
            panic!("{msg} (FWT_REQUIRE_PYTHON_REFERENCE=1)");
        }
        eprintln!("{msg}");
    }
    ok
}

/// Relative difference, against the reference's magnitude (or the channel's, for values near 0).
fn rel(ours: f64, reference: f64, scale: f64) -> f64 {
    let d = (ours - reference).abs();
    let denom = reference.abs().max(1e-9 * scale);
    if denom == 0.0 { d } else { d / denom }
}

struct Worst {
    what: &'static str,
    value: f64,
    at: String,
}

fn compare(path: &Path, scratch: &Path, worst: &mut [Worst; 5], pcrunch: &mut Vec<(String, f64)>) {
    let out = read_openfast_out(path).unwrap();
    let ours = channel_statistics(&out, &[]).unwrap();
    let m_file = scratch.join("exponents.csv");
    let mut m_text = String::from("channel,m\n");
    for r in &ours {
        m_text.push_str(&format!("{},{}\n", r.channel, r.m));
    }
    std::fs::write(&m_file, m_text).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/stats_reference.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(path)
        .arg(&m_file)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}: {}",
        script.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout).unwrap();
    let mut reference: HashMap<String, Vec<f64>> = HashMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        reference.insert(
            f[0].to_string(),
            f[1..].iter().map(|v| v.parse::<f64>().unwrap()).collect(),
        );
    }
    let mut compared = 0;
    for r in &ours {
        if r.mean.is_nan() {
            continue;
        }
        let re = reference
            .get(&r.channel)
            .unwrap_or_else(|| panic!("{}: pCrunch has no channel {}", path.display(), r.channel));
        let scale = r.min.abs().max(r.max.abs());
        let pairs = [
            (r.mean, re[0], scale),
            (r.std, re[1], scale),
            (r.min, re[2], scale),
            (r.max, re[3], scale),
            (r.del, re[4], r.max - r.min),
        ];
        if r.del > 0.0 {
            pcrunch.push((
                format!(
                    "{} {} (m = {})",
                    path.file_name().unwrap().to_string_lossy(),
                    r.channel,
                    r.m
                ),
                (re[5] - r.del) / r.del,
            ));
        }
        for (k, (a, b, s)) in pairs.into_iter().enumerate() {
            let e = rel(a, b, s);
            if e > worst[k].value {
                worst[k].value = e;
                worst[k].at = format!(
                    "{} {} (m = {}): ours {a}, reference {b}",
                    path.file_name().unwrap().to_string_lossy(),
                    r.channel,
                    r.m
                );
            }
        }
        compared += 1;
    }
    eprintln!("{}: {compared} channels compared", path.display());
    assert!(compared > 20);
}

fn our_run(scratch: &Path) -> Option<PathBuf> {
    let case = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/controller_14mps_floff.toml");
    let shared = shared_dir()?;
    if !shared.join("reference/openfast/deck/DISCON.IN").is_file() {
        require_or_skip("../shared/reference/openfast/deck (ROSCO parameters, MAP++ file)");
        return None;
    }
    let sets = [
        "simulation.duration=60.0",
        "wind.type=\"kaimal\"",
        "wind.speed=14.0",
        "wind.sigma_u=2.254",
        "wind.exponent=0.2",
        "wind.grid_ny=11",
        "wind.grid_nz=11",
        "wind.grid_spacing=15.0",
        "wind.grid_dt=0.1",
        "wind.duration=70.0",
        "wind.seed=2",
    ];
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fwt-sim"));
    cmd.arg("run")
        .arg(&case)
        .arg("--out")
        .arg(scratch)
        .arg("--quiet");
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    Some(scratch.join("controller_14mps_floff.out"))
}

#[test]
fn statistics_and_dels_match_pcrunch_and_rainflow() {
    if !python_ready() {
        return;
    }
    let scratch = std::env::temp_dir().join(format!("fwt-stats-ref-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let mut files = Vec::new();
    for f in [
        "openfast/full_14mps_steady/full_14mps_steady.out.gz",
        "openfast/controller_platform_14mps/FlOff/controller_platform_14mps_FlOff.out.gz",
    ] {
        let Some(p) = reference_file(f) else { return };
        files.push(p);
    }
    if let Some(p) = our_run(&scratch) {
        files.push(p);
    }
    let names = ["mean", "std", "min", "max", "del vs rainflow"];
    let mut worst = names.map(|what| Worst {
        what,
        value: 0.0,
        at: String::new(),
    });
    let mut pcrunch = Vec::new();
    for f in &files {
        compare(f, &scratch, &mut worst, &mut pcrunch);
    }
    for w in &worst {
        eprintln!(
            "largest relative difference, {}: {:.3e} at {}",
            w.what, w.value, w.at
        );
    }
    // pCrunch's binned DEL, for information: its median deviation and the main load channels
    let mut devs: Vec<f64> = pcrunch.iter().map(|(_, d)| d.abs()).collect();
    devs.sort_by(f64::total_cmp);
    eprintln!(
        "pCrunch's own (binned) DEL vs ours over {} channels: median |difference| {:.2} %",
        devs.len(),
        100.0 * devs[devs.len() / 2]
    );
    for (name, d) in &pcrunch {
        let main = [
            "RootMxc1 ",
            "RootMyc1 ",
            "TwrBsMxt ",
            "TwrBsMyt ",
            "YawBrMyp ",
            "PtfmPitch ",
            "T[1] ",
            "RotThrust ",
        ];
        if main.iter().any(|c| name.contains(&format!(" {c}"))) {
            eprintln!("  pCrunch DEL - ours: {:+.2} % at {name}", 100.0 * d);
        }
    }
    for w in &worst {
        assert!(w.value < 1e-3, "{}: {:.3e} at {}", w.what, w.value, w.at);
    }
    std::fs::remove_dir_all(&scratch).ok();
}

/// The PSD of `fwt-sim plot` against `scipy.signal.welch` with its defaults, on a sampled
/// signal of three sines and deterministic noise (needs scipy, as pCrunch does).
#[test]
fn welch_psd_matches_scipy() {
    if !python_ready() {
        return;
    }
    let dt = 0.05;
    let mut state = 12345u64;
    let y: Vec<f64> = (0..3001)
        .map(|i| {
            let t = i as f64 * dt;
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            2.0 * (0.6 * t).sin()
                + 0.5 * (7.1 * t + 0.3).cos()
                + 0.1 * (20.0 * t).sin()
                + noise
                + 3.0
        })
        .collect();
    let scratch = std::env::temp_dir().join(format!("fwt-psd-ref-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let signal = scratch.join("signal.txt");
    let text: String = y.iter().map(|v| format!("{v:?}\n")).collect();
    std::fs::write(&signal, text).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/psd_reference.py");
    for segment in [256usize, 750] {
        let o = Command::new("python3")
            .arg(&script)
            .arg(&signal)
            .arg(dt.to_string())
            .arg(segment.to_string())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let reference: Vec<(f64, f64)> = String::from_utf8(o.stdout)
            .unwrap()
            .lines()
            .map(|l| {
                let (a, b) = l.split_once(',').unwrap();
                (a.parse().unwrap(), b.parse().unwrap())
            })
            .collect();
        let ours = fwt_sim::output::spectrum::welch_psd(&y, dt, segment).unwrap();
        assert_eq!(ours.frequency.len(), reference.len());
        let peak = reference.iter().fold(0.0f64, |a, r| a.max(r.1));
        let mut worst = 0.0f64;
        for (k, (f, p)) in reference.iter().enumerate() {
            assert!((ours.frequency[k] - f).abs() < 1e-12 * f.max(1.0));
            worst = worst.max((ours.density[k] - p).abs() / peak);
        }
        eprintln!(
            "Welch PSD, {segment}-sample segments: largest difference from scipy {worst:.2e} of the peak"
        );
        assert!(worst < 1e-10);
    }
    std::fs::remove_dir_all(&scratch).ok();
}
