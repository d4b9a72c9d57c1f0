//! Irregular waves in `fwt-sim run` (issue 13, case 3b): the held ITI barge in OpenFAST's very
//! wave record (SeaState's components), first-order excitation by frequency synthesis from
//! `Barge.3` and the deck's viscous-drag member, against OpenFAST; and the JONSWAP synthesis path
//! of `[waves]` checked on its physics. Every run goes through `fwt-sim`'s runner.

use std::path::PathBuf;

use fwt_integration_tests::{case_path, channel, have_reference, run_case};
use fwt_sim::case::Case;
use fwt_sim::output::metrics::{Window, nrmse};
use fwt_sim::output::read_openfast_out;
use fwt_sim::runner::{MemorySink, run_with_sink};

/// Measured figures of one sea state (for the assertions' messages and the report).
struct Tolerances {
    /// Max |Wave1Elev - reference| (m): the 6-digit print precision of the components.
    elevation: f64,
    /// NRMSE of B1WvsFxi, B1WvsFzi, B1WvsMyi (issue target 1 %).
    excitation: f64,
    /// NRMSE of the drag member's surge force and pitch moment against HydroDyn's
    /// `HydroF* - B1Wvs* - B1HdS*` (no issue target).
    drag_force: f64,
    drag_moment: f64,
}

fn compare_with_openfast(hs: u32, tol: Tolerances) {
    let dir = format!("openfast/wave_excitation_irregular/Hs{hs}");
    let (Some(reference), Some(_components)) = (
        have_reference(&format!("{dir}/wave_excitation_irregular_Hs{hs}.out.gz")),
        have_reference(&format!(
            "{dir}/wave_excitation_irregular_Hs{hs}_wave_components.csv"
        )),
    ) else {
        return;
    };
    let (sink, summary) = run_case(
        &format!("nrel5mw_itibarge/wave_excitation_hs{hs}.toml"),
        &[],
    );
    println!("Hs {hs} m: {}", summary.line());
    let r = read_openfast_out(&reference).unwrap();
    let window = Window::new(0.0, 300.0);
    let t = &sink.time;
    assert!((t.last().unwrap() - 300.0).abs() < 1e-9 && t.len() == r.n_rows());
    let reference_channel = |name: &str| r.channel(name).unwrap_or_else(|| panic!("{name}"));
    // Units as HydroDyn writes them.
    for name in [
        "Wave1Elev",
        "B1WvsFxi",
        "B1WvsFyi",
        "B1WvsFzi",
        "B1WvsMxi",
        "B1WvsMyi",
        "B1WvsMzi",
    ] {
        let ours = sink.channels.iter().find(|c| c.name == name).unwrap();
        assert_eq!(Some(ours.unit.as_str()), r.unit(name), "{name}");
    }
    // The platform is held: no motion, hence no radiation load.
    for name in [
        "PtfmSurge",
        "PtfmHeave",
        "PtfmPitch",
        "PtfmTVxi",
        "PtfmRVyi",
        "B1RdtFxi",
    ] {
        assert!(
            channel(&sink, name).iter().all(|v| *v == 0.0),
            "{name} moves"
        );
    }

    // Wave elevation: the same record, to the print precision of the components.
    let eta = channel(&sink, "Wave1Elev");
    let eta_ref = reference_channel("Wave1Elev");
    let worst = eta
        .iter()
        .zip(eta_ref)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("Hs {hs} m: Wave1Elev max |error| {worst:.3e} m");
    assert!(worst < tol.elevation, "Wave1Elev off by {worst} m");

    // Excitation by frequency synthesis (issue target: NRMSE <= 1 %).
    for name in ["B1WvsFxi", "B1WvsFzi", "B1WvsMyi"] {
        let e = nrmse(
            t,
            &channel(&sink, name),
            r.time(),
            reference_channel(name),
            window,
        )
        .unwrap();
        println!("Hs {hs} m: {name} NRMSE {:.4} %", 100.0 * e);
        assert!(e < tol.excitation, "{name}: NRMSE {e}");
    }
    // Head seas on a symmetric barge: sway, roll and yaw excitation at round-off, as HydroDyn's.
    let peak_fx = reference_channel("B1WvsFxi")
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for name in ["B1WvsFyi", "B1WvsMxi", "B1WvsMzi"] {
        let worst = channel(&sink, name)
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(worst < 1e-9 * peak_fx, "{name}: {worst}");
    }

    // The drag member, against HydroDyn's total minus its potential-flow parts (the platform is
    // held, so HydroF* = B1Wvs* + B1HdS* + Morison drag there).
    let residual = |total: &str, wvs: &str, hds: &str| -> Vec<f64> {
        reference_channel(total)
            .iter()
            .zip(reference_channel(wvs))
            .zip(reference_channel(hds))
            .map(|((a, b), c)| a - b - c)
            .collect()
    };
    for (ours, parts, tolerance) in [
        (
            "MrsnFDxi",
            ["HydroFxi", "B1WvsFxi", "B1HdSFxi"],
            tol.drag_force,
        ),
        (
            "MrsnMDyi",
            ["HydroMyi", "B1WvsMyi", "B1HdSMyi"],
            tol.drag_moment,
        ),
    ] {
        let reference_drag = residual(parts[0], parts[1], parts[2]);
        let e = nrmse(t, &channel(&sink, ours), r.time(), &reference_drag, window).unwrap();
        println!(
            "Hs {hs} m: {ours} NRMSE {:.4} % (vs HydroDyn's Morison part)",
            100.0 * e
        );
        assert!(e < tolerance, "{ours}: NRMSE {e}");
        // ... and so the totals agree: HydroDyn's HydroF* = our HydroF* + Mrsn*.
        let total: Vec<f64> = channel(&sink, parts[0])
            .iter()
            .zip(channel(&sink, ours))
            .map(|(a, b)| a + b)
            .collect();
        let e = nrmse(t, &total, r.time(), reference_channel(parts[0]), window).unwrap();
        assert!(e < tol.excitation, "{} + {ours}: NRMSE {e}", parts[0]);
    }
    // No vertical drag: the deck's end plates have AxCd = 0 (axial-coefficient set 1) and the
    // member's SimplAxCd acts on tapered members only; HydroDyn's vertical residual is at its
    // print precision (8 digits of a 6e7 N total).
    assert!(channel(&sink, "MrsnFDzi").iter().all(|v| *v == 0.0));
    let fz = residual("HydroFzi", "B1WvsFzi", "B1HdSFzi");
    assert!(
        fz.iter().all(|v| v.abs() < 20.0),
        "HydroDyn vertical drag found"
    );
}

#[test]
fn wave_excitation_hs2_matches_openfast() {
    // Measured: Wave1Elev 1.13e-3 m; NRMSE Fx 0.0072 %, Fz 0.0027 %, My 0.0035 %; drag Fx
    // 0.036 %, My 0.12 %.
    compare_with_openfast(
        2,
        Tolerances {
            elevation: 3e-3,
            excitation: 3e-4,
            drag_force: 1.5e-3,
            drag_moment: 4e-3,
        },
    );
}

#[test]
fn wave_excitation_hs5_matches_openfast() {
    // Measured: Wave1Elev 2.58e-3 m; NRMSE Fx 0.0067 %, Fz 0.0026 %, My 0.0033 %; drag Fx
    // 0.034 %, My 0.11 %.
    compare_with_openfast(
        5,
        Tolerances {
            elevation: 7e-3,
            excitation: 3e-4,
            drag_force: 1.5e-3,
            drag_moment: 4e-3,
        },
    );
}

#[test]
fn state_space_excitation_matches_openfast_within_the_identification_error() {
    // The identified 14-state model of Barge.3 (hydro/Barge.ssexctn, tc = 12 s) in place of the
    // frequency synthesis, both sea states (cases wave_excitation_hs{2,5}_ss.toml). Measured NRMSE (Hs 2 / 5 m): Fx 3.31 / 3.08 %,
    // Fz 0.84 / 0.78 %, My 1.05 / 0.97 % (the model's fit errors X1 0.104, X3 0.023, X5 0.050 of
    // docs/ident.md); issue target 5 %.
    for (hs, tolerances) in [(2, [0.05, 0.025, 0.03]), (5, [0.05, 0.025, 0.03])] {
        let Some(reference) = have_reference(&format!(
            "openfast/wave_excitation_irregular/Hs{hs}/wave_excitation_irregular_Hs{hs}.out.gz"
        )) else {
            return;
        };
        let (sink, summary) = run_case(
            &format!("nrel5mw_itibarge/wave_excitation_hs{hs}_ss.toml"),
            &[],
        );
        println!("Hs {hs} m, state space: {}", summary.line());
        let r = read_openfast_out(&reference).unwrap();
        for (name, tolerance) in ["B1WvsFxi", "B1WvsFzi", "B1WvsMyi"].iter().zip(tolerances) {
            let e = nrmse(
                &sink.time,
                &channel(&sink, name),
                r.time(),
                r.channel(name).unwrap(),
                Window::new(0.0, 300.0),
            )
            .unwrap();
            println!("Hs {hs} m, state space: {name} NRMSE {:.3} %", 100.0 * e);
            assert!(e < tolerance, "{name}: NRMSE {e}");
        }
        // The states start on the periodic solution: no start-up transient in the first 20 s.
        let early = nrmse(
            &sink.time,
            &channel(&sink, "B1WvsFxi"),
            r.time(),
            r.channel("B1WvsFxi").unwrap(),
            Window::new(0.0, 20.0),
        )
        .unwrap();
        assert!(early < 0.05, "first 20 s: {early}");
    }
}

/// The Hs 2 m case turned into a JONSWAP synthesis (absolute paths, scratch folder).
fn synthesis_case(test: &str, waves: &str) -> PathBuf {
    let dir = case_path("nrel5mw_itibarge");
    let text = std::fs::read_to_string(dir.join("wave_excitation_hs2.toml")).unwrap();
    let (head, _) = text.split_once("[waves]").unwrap();
    let head = head
        .replace(
            "file = \"structure.toml\"",
            &format!("file = {:?}", dir.join("structure.toml")),
        )
        .replace(
            "potential_file = \"hydro/Barge\"",
            &format!("potential_file = {:?}", dir.join("hydro/Barge")),
        );
    let scratch = std::env::temp_dir().join(format!("fwt-waves-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let path = scratch.join("synthesis.toml");
    std::fs::write(&path, format!("{head}[waves]\n{waves}\n")).unwrap();
    path
}

fn run(path: &std::path::Path, overrides: &[&str]) -> MemorySink {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let case = Case::load(path, &overrides).unwrap_or_else(|e| panic!("{e}"));
    let mut sink = MemorySink::default();
    run_with_sink(&case, &mut sink, false).unwrap_or_else(|e| panic!("{e:#}"));
    sink
}

#[test]
fn jonswap_synthesis_has_the_spectrum_hs_and_turns_with_its_heading() {
    // The barge database ships in the repository: its absence is a failure, not a skip.
    assert!(
        case_path("nrel5mw_itibarge/hydro/Barge.3").is_file(),
        "the barge database is missing from cases/nrel5mw_itibarge/hydro"
    );
    // Pierson-Moskowitz (gamma = 1: int S = Hs^2/16 exactly), 200 components on
    // [0.1, 0.1 + 200 dw] with dw = 2 pi / 320 s: the record repeats after 320 s, so the mean of
    // eta^2 over 6400 samples of one period is sum |A_k|^2 / 2, a Riemann sum of m0.
    let dw = 2.0 * std::f64::consts::PI / 320.0;
    let waves = format!(
        "hs = 2.0\ntp = 10.0\ngamma = 1.0\nomega_min = 0.1\nomega_max = {}\ncount = 200\nseed = 7\n",
        0.1 + 200.0 * dw
    );
    let path = synthesis_case("jonswap", &waves);
    let common = [
        "simulation.duration=320",
        "simulation.dt=0.05",
        "simulation.output_dt=0.05",
        "hydro.radiation=none",
    ];
    let head = run(&path, &common);
    let mut turned_overrides = common.to_vec();
    turned_overrides.push("waves.heading=90");
    let turned = run(&path, &turned_overrides);
    let eta = channel(&head, "Wave1Elev");
    let period: Vec<f64> = eta[..eta.len() - 1].to_vec(); // [0, 320) s
    let var = period.iter().map(|v| v * v).sum::<f64>() / period.len() as f64;
    let hs = 4.0 * var.sqrt();
    println!("synthesised record: Hs {hs:.4} m over one period (spectrum 2 m)");
    // The band [0.1, 4.03] rad/s holds 99.9 % of the PM variance for Tp = 10 s.
    assert!((hs / 2.0 - 1.0).abs() < 0.01, "Hs {hs}");
    // Periodic with the record length.
    assert!((eta[0] - eta[eta.len() - 1]).abs() < 1e-9);
    // The elevation at the origin does not depend on the heading; the seed fixes the phases.
    assert_eq!(eta, channel(&turned, "Wave1Elev"));
    // The square barge in beam seas from 90 deg sees the head-sea loads turned by 90 deg:
    // Fy(90) = Fx(0), Mx(90) = -My(0), Fz equal; the vertical drag member exactly so.
    let rel = |a: &[f64], b: &[f64], sign: f64| {
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - sign * y).abs())
            .fold(0.0, f64::max)
            / scale
    };
    let fy = rel(
        &channel(&turned, "B1WvsFyi"),
        &channel(&head, "B1WvsFxi"),
        1.0,
    );
    let mx = rel(
        &channel(&turned, "B1WvsMxi"),
        &channel(&head, "B1WvsMyi"),
        -1.0,
    );
    let fz = rel(
        &channel(&turned, "B1WvsFzi"),
        &channel(&head, "B1WvsFzi"),
        1.0,
    );
    println!("heading 90 vs 0 deg: Fy/Fx {fy:.2e}, Mx/My {mx:.2e}, Fz {fz:.2e} of peak");
    // Barge.3 holds X(90 deg) equal to the turned X(0 deg) to all its digits (measured 0).
    assert!(fy < 1e-9 && mx < 1e-9 && fz < 1e-9, "{fy} {mx} {fz}");
    let drag = rel(
        &channel(&turned, "MrsnFDyi"),
        &channel(&head, "MrsnFDxi"),
        1.0,
    );
    assert!(drag < 1e-9, "drag {drag}");
    assert!(channel(&turned, "MrsnFDxi").iter().all(|v| v.abs() < 1e-6));
    // Another seed, another record.
    let other = run(
        &path,
        &[
            "simulation.duration=5",
            "hydro.radiation=none",
            "waves.seed=8",
        ],
    );
    let same = run(&path, &["simulation.duration=5", "hydro.radiation=none"]);
    assert_ne!(channel(&other, "Wave1Elev"), channel(&same, "Wave1Elev"));
}
