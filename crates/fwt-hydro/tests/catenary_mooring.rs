//! The ITI-barge catenary mooring read from its MAP++ file: MAP++'s initial state, an independent
//! MoorPy cross-check, the thesis' linear matrix, analytic Jacobians, bad input, a slack/taut sweep.
mod common;

use std::path::{Path, PathBuf};

use common::{analytic_jacobians, channel, channels, motion, outputs, view};
use fwt_core::testdata::reference_file;
use fwt_core::{PortValues, Subsystem};
use fwt_hydro::catenary::Regime;
use fwt_hydro::catenary_mooring::{CatenaryMooring, CatenarySystem, MooringEnvironment};
use fwt_hydro::mooring::LinearMooringParams;
use nalgebra::{Matrix6, Vector6};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The deck's MAP++ file (third-party, read from ../shared, not copied into the repository).
fn map_file() -> Option<PathBuf> {
    reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat")
}

fn map_path() -> PathBuf {
    map_file().expect("checked by the test")
}

fn env() -> MooringEnvironment {
    MooringEnvironment {
        gravity: 9.80665,
        water_density: 1025.0,
        water_depth: Some(150.0),
    }
}

fn iti_system() -> CatenarySystem {
    CatenarySystem::from_map_file(map_path(), &env()).unwrap()
}

/// The same system with another seabed friction coefficient (MoorPy's System uses CB = 0).
fn iti_system_cb(cb: f64) -> CatenarySystem {
    let text = std::fs::read_to_string(map_path()).unwrap();
    let text = text.replace("589.0E6   1.0", &format!("589.0E6   {cb}"));
    let path = scratch("cb").join("map.dat");
    std::fs::write(&path, text).unwrap();
    CatenarySystem::from_map_file(&path, &env()).unwrap()
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fwt_catenary_mooring_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn initial_state_matches_the_map_summary() {
    if map_file().is_none() {
        return;
    }
    let sys = iti_system();
    let st = sys.solve_pose(&Vector6::zeros()).unwrap();
    // controller_platform_14mps/FlOff/*.MAP.sum: odd lines H 95259.486 N, V 257299.002 N, Lb 263.640 m,
    // even lines H 95363.202 N, V 257371.155 N, Lb 263.581 m; HAnch = 0 (friction takes it all)
    let expect = [
        (95259.486, 257299.002, 263.640),
        (95363.202, 257371.155, 263.581),
    ];
    let mut total_v = 0.0;
    for (k, ls) in st.lines.iter().enumerate() {
        let (h, v, lb) = expect[k % 2];
        let s = &ls.solution;
        println!(
            "line {}: HF {:.3} N, VF {:.3} N, LB {:.3} m, regime {:?}",
            k + 1,
            s.horizontal,
            s.vertical,
            s.grounded_length,
            s.regime
        );
        // MAP++ prints 3 decimals; its own solver stops at ~1e-8 relative: measured gap < 0.01 N
        assert!(
            (s.horizontal - h).abs() < 0.05,
            "line {}: HF {}",
            k + 1,
            s.horizontal
        );
        assert!(
            (s.vertical - v).abs() < 0.05,
            "line {}: VF {}",
            k + 1,
            s.vertical
        );
        assert!((s.grounded_length - lb).abs() < 2e-3);
        assert_eq!(s.regime, Regime::TouchdownNoAnchorTension);
        assert_eq!(s.anchor_tension(), 0.0);
        total_v += s.vertical;
    }
    // "vertical fairlead force 257.3 kN per line, 2.06 MN in total" (README of the reference run)
    println!("total vertical fairlead force {:.1} kN", total_v / 1e3);
    assert!((total_v / 8.0 - 257.3e3).abs() < 0.1e3);
    assert!((st.loads[2] + total_v).abs() < 1e-6 * total_v);
}

/// Reads `moorpy_itibarge.csv` into (surge, kind, i, j, value) rows.
fn moorpy_rows() -> Vec<(f64, String, usize, usize, f64)> {
    let text = std::fs::read_to_string(data("moorpy_itibarge.csv")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("surge_m"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].to_string(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn moorpy_cross_check_of_tensions_loads_and_stiffness() {
    if map_file().is_none() {
        return;
    }
    let rows = moorpy_rows();
    let with_friction = iti_system();
    let no_friction = iti_system_cb(0.0);
    let mut worst_t: f64 = 0.0;
    let mut worst_f: f64 = 0.0;
    let mut worst_k: f64 = 0.0;
    println!("surge   worst |dT|/T   worst |dF|/|F|   worst |dK_ij|/sqrt(K_ii K_jj)");
    for surge in [0.0, 10.0, -10.0, 30.0, -30.0] {
        let pose = Vector6::new(surge, 0.0, 0.0, 0.0, 0.0, 0.0);
        let st = with_friction.solve_pose(&pose).unwrap();
        let st0 = no_friction.solve_pose(&pose).unwrap();
        let k0 = no_friction.stiffness_6x6(&pose).unwrap();
        let mut mp_k = Matrix6::zeros();
        let mut mp_f = Vector6::zeros();
        let (mut wt, mut wf, mut wk): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for (s, kind, i, j, v) in rows.iter().filter(|r| r.0 == surge) {
            let _ = s;
            match kind.as_str() {
                "T" => {
                    let t = st.lines[i - 1].solution.fairlead_tension();
                    wt = wt.max((t - v).abs() / v);
                }
                "HF" => {
                    let h = st.lines[i - 1].solution.horizontal;
                    wt = wt.max((h - v).abs() / v);
                }
                "VF" => {
                    let x = st.lines[i - 1].solution.vertical;
                    wt = wt.max((x - v).abs() / v);
                }
                "F" => mp_f[i - 1] = *v,
                "K" => mp_k[(i - 1, j - 1)] = *v,
                other => panic!("unknown kind {other}"),
            }
        }
        let fscale = mp_f.norm();
        wf = wf.max((st0.loads - mp_f).abs().max() / fscale);
        for i in 0..6 {
            for j in 0..6 {
                let scale = (mp_k[(i, i)] * mp_k[(j, j)]).sqrt();
                wk = wk.max((k0[(i, j)] - mp_k[(i, j)]).abs() / scale);
            }
        }
        println!("{surge:5.1}   {wt:.2e}       {wf:.2e}         {wk:.2e}");
        worst_t = worst_t.max(wt);
        worst_f = worst_f.max(wf);
        worst_k = worst_k.max(wk);
    }
    // target 0.5 % (issue 11). Measured: tensions 1.6e-10, loads 1.2e-6 and stiffness 4e-6 (both set
    // by MoorPy's System solve tolerance, largest at +-10 m); asserted at a few times these.
    assert!(worst_t < 1e-9, "tensions {worst_t}");
    assert!(worst_f < 5e-6, "loads {worst_f}");
    assert!(worst_k < 2e-5, "stiffness {worst_k}");
}

#[test]
fn stiffness_at_the_undisplaced_pose_vs_the_thesis_linear_matrix() {
    if map_file().is_none() {
        return;
    }
    let k = iti_system().stiffness_6x6(&Vector6::zeros()).unwrap();
    let k0 = iti_system_cb(0.0).stiffness_6x6(&Vector6::zeros()).unwrap();
    let thesis = LinearMooringParams::thesis_iti_barge().stiffness;
    let names = ["surge", "sway", "heave", "roll", "pitch", "yaw"];
    println!("DoF     catenary K_ii   (CB=0)          thesis Eq. 2.28   gap");
    let mut gaps = [0.0; 6];
    for i in 0..6 {
        gaps[i] = (k[(i, i)] - thesis[(i, i)]) / thesis[(i, i)];
        println!(
            "{:6}  {:14.6e}  {:14.6e}  {:14.6e}  {:+.3} %",
            names[i],
            k[(i, i)],
            k0[(i, i)],
            thesis[(i, i)],
            100.0 * gaps[i]
        );
    }
    println!(
        "coupling K15 {:.4e} (thesis {:.4e}), K51 {:.4e} (thesis {:.4e})",
        k[(0, 4)],
        thesis[(0, 4)],
        k[(4, 0)],
        thesis[(4, 0)]
    );
    // target (issue 11): every diagonal term within 5 %. Measured: surge/sway +0.18 %, heave +0.20 %
    // (the thesis gives 3 digits: 15.9e3 and 24.9e3 N/m), roll/pitch -0.72 %, yaw +0.35 %; asserted
    // at about three times these. See docs/mooring.md for what was ruled out as the cause.
    // the layout is symmetric about x, y and the diagonals: roll-yaw and surge-heave couplings
    // vanish (the thesis has K64 = -6.66e5, K46 = -3.1e3)
    for (i, j) in [(3, 5), (5, 3), (0, 2), (2, 0), (0, 1)] {
        let scale = (k[(i, i)] * k[(j, j)]).sqrt();
        assert!(k[(i, j)].abs() < 1e-9 * scale, "K[{i},{j}] = {}", k[(i, j)]);
    }
    for i in 0..6 {
        let allowed = if i == 3 || i == 4 { 0.02 } else { 0.01 };
        assert!(gaps[i].abs() < allowed, "{}: gap {:.4}", names[i], gaps[i]);
    }
}

/// Central differences of the loads over the pose.
fn fd_stiffness(sys: &CatenarySystem, pose: &Vector6<f64>) -> Matrix6<f64> {
    let mut k = Matrix6::zeros();
    for c in 0..6 {
        let d = if c < 3 { 1e-4 } else { 1e-6 };
        let (mut p, mut m) = (*pose, *pose);
        p[c] += d;
        m[c] -= d;
        let fp = sys.solve_pose(&p).unwrap().loads;
        let fm = sys.solve_pose(&m).unwrap().loads;
        k.set_column(c, &(-(fp - fm) / (2.0 * d)));
    }
    k
}

#[test]
fn stiffness_matches_finite_differences_at_displaced_poses() {
    if map_file().is_none() {
        return;
    }
    let sys = iti_system();
    for pose in [
        Vector6::zeros(),
        Vector6::new(25.0, -6.0, -0.4, 0.05, 0.1, -0.08),
        Vector6::new(-30.0, 8.0, 1.0, -0.08, -0.12, 0.3),
    ] {
        let k = sys.stiffness_6x6(&pose).unwrap();
        let fd = fd_stiffness(&sys, &pose);
        for i in 0..6 {
            for j in 0..6 {
                let scale = (k[(i, i)].abs() * k[(j, j)].abs()).sqrt();
                // central differences, steps 1e-4 m / 1e-6 rad: truncation + round-off ~1e-7
                assert!(
                    (k[(i, j)] - fd[(i, j)]).abs() < 1e-5 * scale,
                    "pose {pose:?} K[{i},{j}] {} vs fd {}",
                    k[(i, j)],
                    fd[(i, j)]
                );
            }
        }
    }
}

#[test]
fn subsystem_jacobian_matches_finite_differences_of_the_port_inputs() {
    if map_file().is_none() {
        return;
    }
    let mut m = CatenaryMooring::new("mooring", iti_system()).unwrap();
    let u = motion([12.0, -3.0, 0.5, 0.04, 0.09, -0.2], [0.0; 6], [0.0; 6]);
    let j = analytic_jacobians(&mut m, 0.0, &[], &u);
    let mut worst: f64 = 0.0;
    for c in 0..7 {
        let d = if c < 3 { 1e-4 } else { 1e-7 };
        let (mut up, mut um) = (u.clone(), u.clone());
        up[c] += d;
        um[c] -= d;
        let fp = outputs(&mut m, 0.0, &[], &up);
        let fm = outputs(&mut m, 0.0, &[], &um);
        for r in 0..6 {
            let fd = (fp[r] - fm[r]) / (2.0 * d);
            let scale = if r < 3 { 1e5 } else { 1e7 } / if c < 3 { 1.0 } else { 1e-2 };
            let e = (j.y_u[(r, c)] - fd).abs() / scale;
            worst = worst.max(e);
            assert!(e < 1e-4, "y_u[{r},{c}] {} vs fd {fd}", j.y_u[(r, c)]);
        }
    }
    // velocities and accelerations do not enter a quasi-static model
    for c in 7..19 {
        for r in 0..6 {
            assert_eq!(j.y_u[(r, c)], 0.0);
        }
    }
    println!("worst scaled Jacobian error {worst:.2e}");
}

#[test]
fn channels_are_named_as_map_and_warm_start_commits_in_end_step() {
    if map_file().is_none() {
        return;
    }
    let mut m = CatenaryMooring::new("mooring", iti_system()).unwrap();
    let names: Vec<&str> = m.channels().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names[0], "T[1]");
    assert_eq!(names[7], "T[8]");
    assert_eq!(names[8], "TAnch[1]");
    assert_eq!(names[16], "MoorFxi");
    let u = motion([20.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 6], [0.0; 6]);
    let y = outputs(&mut m, 0.0, &[], &u);
    let c = channels(&mut m, 0.0, &[], &u);
    // surge +20 m: the mooring pulls back
    assert!(y[0] < -1e5, "{y:?}");
    assert_eq!(c[16], y[0]);
    // windward lines (anchors at +x) slacken, leeward ones tighten
    assert!(channel(&m, &c, "T[1]") < 274_366.8 && channel(&m, &c, "T[5]") > 274_366.8);
    let offsets = fwt_core::port_offsets(m.input_ports());
    m.end_step(&view(0.0, &[]), PortValues::new(&u, &offsets))
        .unwrap();
    let again = outputs(&mut m, 0.0, &[], &u);
    assert!((again[0] - y[0]).abs() < 1e-6 * y[0].abs());
    // a non-finite input is an error, not a panic
    let mut bad = u.clone();
    bad[0] = f64::NAN;
    let uo = fwt_core::port_offsets(m.input_ports());
    let yo = fwt_core::port_offsets(m.output_ports());
    let mut out = vec![0.0; 6];
    assert!(
        m.outputs(
            &view(0.0, &[]),
            PortValues::new(&bad, &uo),
            fwt_core::PortValuesMut::new(&mut out, &yo)
        )
        .is_err()
    );
}

#[test]
fn surge_sweep_through_slack_and_taut_lines_is_smooth_and_never_fails() {
    if map_file().is_none() {
        return;
    }
    let mut m = CatenaryMooring::new("mooring", iti_system()).unwrap();
    let offsets = fwt_core::port_offsets(m.input_ports());
    let ds = 0.05;
    let mut prev: Option<(f64, f64)> = None; // (Fx, dFx/dx)
    let mut worst: f64 = 0.0;
    let mut seen = Vec::new();
    let mut x = -85.0;
    while x <= 85.0 {
        let u = motion([x, 0.0, 0.0, 0.0, 0.02, 0.0], [0.0; 6], [0.0; 6]);
        let y = outputs(&mut m, 0.0, &[], &u);
        let j = analytic_jacobians(&mut m, 0.0, &[], &u);
        let st = m
            .system()
            .solve_pose(&Vector6::new(x, 0.0, 0.0, 0.0, 0.02, 0.0))
            .unwrap();
        for l in &st.lines {
            if !seen.contains(&l.solution.regime) {
                seen.push(l.solution.regime);
            }
        }
        if let Some((fx, kx)) = prev {
            let pred = 0.5 * (kx + j.y_u[(0, 0)]) * ds;
            // trapezoidal increment with the analytic slopes; error O(ds^3 F''')
            let e = ((y[0] - fx) - pred).abs() / (j.y_u[(0, 0)].abs() * ds);
            worst = worst.max(e);
        }
        prev = Some((y[0], j.y_u[(0, 0)]));
        m.end_step(&view(0.0, &[]), PortValues::new(&u, &offsets))
            .unwrap();
        x += ds;
    }
    println!("regimes met: {seen:?}; worst relative increment mismatch {worst:.3e}");
    for r in [
        Regime::Slack,
        Regime::Touchdown,
        Regime::TouchdownNoAnchorTension,
        Regime::Suspended,
    ] {
        assert!(seen.contains(&r), "{r:?} not met");
    }
    // a jump of force or stiffness at a regime change would give O(1); measured 3.1e-4
    assert!(worst < 2e-3, "{worst}");
}

fn write_variant(tag: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(map_path()).unwrap();
    assert!(text.contains(from), "{from}");
    let p = scratch(tag).join("bad.dat");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

fn error_of(path: &Path) -> String {
    CatenarySystem::from_map_file(path, &env())
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_map_input_gives_one_clear_error_each() {
    if map_file().is_none() {
        return;
    }
    // line too short to reach its anchor (chord 422.6 m)
    let p = write_variant(
        "short",
        "1       Material  473.312",
        "1       Material  400.0",
    );
    let e = error_of(&p);
    println!("{e}");
    assert!(
        e.contains("bad.dat:15") && e.contains("line 1") && e.contains("too short"),
        "{e}"
    );
    let p = write_variant("ea", "589.0E6", "-589.0E6");
    let e = error_of(&p);
    println!("{e}");
    assert!(e.contains("bad.dat:4") && e.contains("`EA`"), "{e}");
    let p = write_variant(
        "node",
        "473.312       3         4",
        "473.312       3         7",
    );
    let e = error_of(&p);
    println!("{e}");
    assert!(
        e.contains("bad.dat:16") && e.contains("node 7 does not exist"),
        "{e}"
    );
    let text = std::fs::read_to_string(map_path()).unwrap();
    let p = scratch("trunc").join("bad.dat");
    std::fs::write(&p, &text[..text.find("2    Vessel").unwrap()]).unwrap();
    let e = error_of(&p);
    println!("{e}");
    assert!(
        e.contains("bad.dat") && e.contains("LINE PROPERTIES missing"),
        "{e}"
    );
    let e = CatenarySystem::from_map_file(map_path(), &MooringEnvironment::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("depth"), "{e}");
}

#[test]
fn timing_of_one_warm_evaluation_with_jacobian() {
    if map_file().is_none() {
        return;
    }
    let mut m = CatenaryMooring::new("mooring", iti_system()).unwrap();
    let n = 20_000;
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        // a new pose every call (no cache hit), a small step from the committed solution
        let x = 1e-3 * (k % 100) as f64;
        let u = motion([x, 0.0, 0.0, 0.0, 0.01, 0.0], [0.0; 6], [0.0; 6]);
        let y = outputs(&mut m, 0.0, &[], &u);
        let j = analytic_jacobians(&mut m, 0.0, &[], &u);
        acc += y[0] + j.y_u[(0, 0)];
    }
    let us = t0.elapsed().as_secs_f64() / n as f64 * 1e6;
    println!("8 lines, warm start, loads + Jacobian: {us:.2} us per evaluation ({acc:.1})");
    assert!(acc.is_finite());
}

#[test]
fn random_large_poses_solve_cold_and_from_the_committed_start() {
    if map_file().is_none() {
        return;
    }
    let mut m = CatenaryMooring::new("mooring", iti_system()).unwrap();
    let offsets = fwt_core::port_offsets(m.input_ports());
    let halton = |mut k: usize, b: usize| {
        let (mut f, mut r) = (1.0, 0.0);
        while k > 0 {
            f /= b as f64;
            r += f * (k % b) as f64;
            k /= b;
        }
        r
    };
    let mut max_t: f64 = 0.0;
    for k in 1..=3000 {
        let c = |b: usize, a: f64| a * (2.0 * halton(k, b) - 1.0);
        let xi = [
            c(2, 60.0),
            c(3, 60.0),
            c(5, 5.0),
            c(7, 0.2),
            c(11, 0.2),
            c(13, 0.6),
        ];
        let u = motion(xi, [0.0; 6], [0.0; 6]);
        // from the previous pose's committed solution (a jump of up to ~100 m): warm start or its fallback
        let y = outputs(&mut m, 0.0, &[], &u);
        let ch = channels(&mut m, 0.0, &[], &u);
        assert!(y.iter().chain(&ch).all(|v| v.is_finite()), "pose {xi:?}");
        max_t = ch[..8].iter().copied().fold(max_t, f64::max);
        m.end_step(&view(0.0, &[]), PortValues::new(&u, &offsets))
            .unwrap();
    }
    println!(
        "largest fairlead tension over the random poses: {:.1} kN",
        max_t / 1e3
    );
}
