//! The van Daalen cylinder (thesis 4.3): local models from the 2D BEM on a coarse grid, the
//! grid-model pipeline, the model variants and the `[body2d]` case hook.

use fwt_core::metrics::nrmse;
use fwt_core::metrics::series::{Window, analyse_free_decay};
use fwt_core::{DynamicsOut, PortValues, PortValuesMut, StateView, Subsystem};
use fwt_lpv::body::{RollModel, RollingBody, Variant, simulate};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::local::{CylinderSpec, LocalSettings, impulse_response, lambda_inf_ogilvie};
use fwt_lpv::models::GridModels;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn shipped_models_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/van_daalen/models.json")
}

fn shipped() -> &'static GridModels {
    static M: OnceLock<GridModels> = OnceLock::new();
    M.get_or_init(|| {
        GridModels::load(&shipped_models_path()).expect("cases/van_daalen/models.json")
    })
}

/// A coarse grid (-10..10 deg every 2.5 deg, coarser BEM, 30 frequencies) built from geometry.
fn coarse() -> &'static GridModels {
    static M: OnceLock<GridModels> = OnceLock::new();
    M.get_or_init(|| {
        let spec = CylinderSpec::default();
        let mut s = LocalSettings::van_daalen(spec.rho, spec.g);
        s.omegas = (1..=30).map(|k| 0.4 * k as f64).collect();
        let pitches: Vec<f64> = (0..9)
            .map(|i| (-10.0 + 2.5 * i as f64).to_radians())
            .collect();
        GridModels::build(&spec, &s, &pitches).expect("coarse grid")
    })
}

#[test]
fn cosine_transform_matches_a_closed_form() {
    // ∫₀^∞ e^{-ω} cos(ωt) dω = 1 / (1 + t²)
    let omegas: Vec<f64> = (1..=4000).map(|k| 0.01 * k as f64).collect();
    let mu: Vec<f64> = omegas.iter().map(|w| (-w).exp()).collect();
    // μ(0) = 1 here, not 0: add the missing first segment [0, 0.01] by hand.
    let k = impulse_response(&omegas, &mu, 0.25, 20);
    for (i, v) in k.iter().enumerate() {
        let t = 0.25 * i as f64;
        let first_segment_gap = 2.0 / std::f64::consts::PI * 0.5 * 0.01 * 1.0;
        let exact = 2.0 / std::f64::consts::PI / (1.0 + t * t);
        assert!(
            (v + first_segment_gap - exact).abs() < 2e-4,
            "t = {t}: {v} vs {exact}"
        );
    }
}

#[test]
fn ogilvie_recovers_the_infinite_frequency_added_mass_of_a_known_model() {
    // Kr(iω) = c / (iω + a) + its conjugate pole partner: a damped resonance, λ∞ = 1234.
    let (lam_inf, p, r) = (
        1234.0,
        fwt_ident::C64::new(-0.6, 1.8),
        fwt_ident::C64::new(900.0, 200.0),
    );
    let omegas: Vec<f64> = (1..=600).map(|k| 0.02 * k as f64).collect();
    let (mut am, mut damp) = (Vec::new(), Vec::new());
    for &w in &omegas {
        let s = fwt_ident::C64::new(0.0, w);
        let k = r / (s - p) + r.conj() / (s - p.conj());
        damp.push(k.re);
        am.push(lam_inf + k.im / w);
    }
    let est = lambda_inf_ogilvie(&omegas, &am, &damp, 40.0, 1.0);
    assert!((est - lam_inf).abs() < 0.01 * lam_inf, "{est}");
}

#[test]
fn bem_local_models_are_symmetric_consistent_and_give_the_thesis_natural_frequency() {
    let m = coarse();
    let n = m.pitches.len();
    for i in 0..n / 2 {
        let (a, b) = (&m.locals[i], &m.locals[n - 1 - i]);
        assert!((a.buoyancy_moment + b.buoyancy_moment).abs() < 1e-6 * a.buoyancy_moment.abs());
        assert!((a.lambda_inf - b.lambda_inf).abs() < 1e-3 * a.lambda_inf);
    }
    // The buoyancy moment and the hydrostatic stiffness are computed separately by fwt-bvp2d:
    // the slope of one is the other.
    let c = m.reference();
    let slope = (m.locals[c + 1].buoyancy_moment - m.locals[c - 1].buoyancy_moment)
        / (m.pitches[c + 1] - m.pitches[c - 1]);
    assert!(
        (slope + m.locals[c].stiffness).abs() < 0.01 * m.locals[c].stiffness,
        "{slope}"
    );
    // Linear natural frequency: thesis 0.293 Hz.
    let l = &m.locals[c];
    let wn = (l.stiffness / (m.spec.inertia + l.lambda_inf)).sqrt();
    let fn_hz = wn / (2.0 * std::f64::consts::PI);
    assert!((fn_hz - 0.293).abs() < 0.01 * 0.293, "{fn_hz}");
    for l in &m.locals {
        assert!(
            l.fit_error < 0.1,
            "fit error {} at {}",
            l.fit_error,
            l.pitch
        );
        assert!(l.raw.to_model().unwrap().is_stable().unwrap());
    }
    // Bases aligned without ambiguity, MAC near 1 within +-10 deg.
    assert!(m.corrections.iter().all(|c| !c.ambiguous));
    assert!(m.mac.iter().all(|&v| v > 0.9), "{:?}", m.mac);
}

#[test]
fn coarse_grid_lpv_follows_the_nonlinear_convolution() {
    let m = coarse();
    let run = |v| {
        simulate(
            RollModel::new(m, v, OutOfGrid::Error, 0.01, 30.0).unwrap(),
            8f64.to_radians(),
            30.0,
            &|_| 0.0,
        )
        .unwrap()
    };
    let reference = run(Variant::NonlinearConv);
    let lpv = run(Variant::LpvBalanced);
    let e = nrmse(&lpv.pitch, &reference.pitch);
    assert!(e < 0.05, "LPV balanced NRMSE {e}");
}

#[test]
fn linear_state_space_and_linear_convolution_agree() {
    // Two representations of the same linear radiation (fit error about 5%).
    let m = shipped();
    let run = |v| {
        simulate(
            RollModel::new(m, v, OutOfGrid::Error, 0.01, 30.0).unwrap(),
            0.05,
            60.0,
            &|_| 0.0,
        )
        .unwrap()
    };
    let (conv, ss) = (run(Variant::LinearConv), run(Variant::LinearSs));
    let e = nrmse(&ss.pitch, &conv.pitch);
    assert!(e < 0.03, "NRMSE {e}");
}

#[test]
fn free_oscillation_period_falls_and_damping_grows_with_amplitude() {
    // Thesis Fig. 4.7 (van Daalen's body-nonlinear reference): the trends, for the LPV model and
    // the basis-free benchmark.
    let m = shipped();
    for v in [Variant::NonlinearConv, Variant::LpvBalanced] {
        let decays: Vec<_> = [0.15, 0.25, 0.33]
            .iter()
            .map(|&a0| {
                let tr = simulate(
                    RollModel::new(m, v, OutOfGrid::Error, 0.01, 30.0).unwrap(),
                    a0,
                    30.0,
                    &|_| 0.0,
                )
                .unwrap();
                analyse_free_decay(&tr.time, &tr.pitch, Window::new(0.0, 30.0), 0.05).unwrap()
            })
            .collect();
        for w in decays.windows(2) {
            assert!(
                w[1].damped_period < w[0].damped_period,
                "{}: {decays:?}",
                v.name()
            );
            assert!(
                w[1].log_decrement > w[0].log_decrement,
                "{}: {decays:?}",
                v.name()
            );
        }
    }
}

#[test]
fn leaving_the_grid_stops_with_a_clear_error_or_is_clamped_and_counted() {
    let m = shipped();
    let beyond = 25f64.to_radians();
    let strict = RollModel::new(m, Variant::LpvBalanced, OutOfGrid::Error, 0.01, 30.0).unwrap();
    let e = simulate(strict, beyond, 1.0, &|_| 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside the grid"), "{e}");
    let clamped = RollModel::new(m, Variant::LpvBalanced, OutOfGrid::Clamp, 0.01, 30.0).unwrap();
    let mut sim = fwt_lpv::body::Simulator::new(clamped, beyond);
    sim.step(&|_| 0.0).unwrap();
    assert!(sim.model.clamped_count() > 0);
}

fn eval(body: &mut RollingBody, q: f64, qd: f64, qdd: f64, x: &[f64]) -> (f64, Vec<f64>, f64) {
    let offsets = [0usize];
    let out_offsets = [0usize, 1];
    let mut y = [0.0];
    let state = StateView {
        t: 0.0,
        q: &[q],
        qd: &[qd],
        qdd: &[qdd],
        x,
    };
    body.outputs(
        &state,
        PortValues::new(&[], &offsets),
        PortValuesMut::new(&mut y, &out_offsets),
    )
    .unwrap();
    let (mut r, mut xd) = ([0.0], vec![0.0; x.len()]);
    body.dynamics(
        &state,
        PortValues::new(&[], &offsets),
        DynamicsOut {
            residual: &mut r,
            xdot: &mut xd,
        },
    )
    .unwrap();
    (r[0], xd, y[0])
}

#[test]
fn subsystem_residual_is_the_equation_of_motion() {
    let m = shipped();
    let theta = 0.2;
    let model = RollModel::new(m, Variant::LpvBalanced, OutOfGrid::Error, 0.01, 30.0).unwrap();
    let mut probe = model.clone();
    let (mass, fb) = probe.inertia_and_buoyancy(theta).unwrap();
    let mut body = RollingBody::new(model, theta);
    let n = body.states().len();
    assert_eq!(n, 4);
    assert_eq!(body.channels()[0].name, "PtfmPitch");
    assert_eq!(body.channels()[0].unit, "deg");
    let x = [0.0; 4];
    // At rest with zero radiation states the residual vanishes at qdd = Fb / (Iv + λ∞).
    let (r, xd, y) = eval(&mut body, theta, 0.0, fb / mass, &x);
    assert!(r.abs() < 1e-9 * fb.abs(), "{r}");
    assert!(xd.iter().all(|v| v.abs() < 1e-12));
    assert_eq!(y, theta);
    // The residual is linear in qdd with slope Iv + λ∞(θ) (the added mass term).
    let (r2, _, _) = eval(&mut body, theta, 0.0, fb / mass + 1.0, &x);
    assert!((r2 - r - mass).abs() < 1e-6 * mass);
    let mut v = [0.0];
    body.write_channels(
        &StateView {
            t: 0.0,
            q: &[theta],
            qd: &[0.0],
            qdd: &[0.0],
            x: &x,
        },
        PortValues::new(&[], &[0]),
        &mut v,
    );
    assert!((v[0] - theta.to_degrees()).abs() < 1e-12);
}

#[test]
fn convolution_subsystem_refuses_a_step_other_than_its_memory_step() {
    let model = RollModel::new(
        shipped(),
        Variant::NonlinearConv,
        OutOfGrid::Error,
        0.01,
        30.0,
    )
    .unwrap();
    let mut body = RollingBody::new(model, 0.1);
    assert!(body.begin_step(0.01, 0.01).is_ok());
    assert!(body.begin_step(0.02, 0.02).is_err());
}

fn table(text: &str) -> toml::Table {
    text.parse().unwrap()
}

#[test]
fn case_hook_builds_every_shipped_variant_and_rejects_bad_tables() {
    use fwt_lpv::case::{Environment, assemble};
    let env = Environment {
        gravity: 9.81,
        water_density: 1000.0,
        water_depth: 10.0,
    };
    let dir = shipped_models_path().parent().unwrap().to_path_buf();
    let q0 = [0.0, 0.0, 0.0, 0.0, 20f64.to_radians(), 0.0];
    for v in Variant::ALL {
        let case = std::fs::read_to_string(dir.join(format!("{}.toml", v.name())));
        if let Ok(text) = case {
            let t = table(&text);
            let body = t["body2d"].as_table().unwrap();
            let a = assemble(body, &dir, q0, &env, 0.01).unwrap();
            assert_eq!(a.subsystems.len(), 1);
            let mut q = [0.0];
            a.subsystems[0].initial_conditions(
                &mut q,
                &mut [0.0],
                &mut [0.0; 4][..a.subsystems[0].states().len()],
            );
            assert!((q[0] - 20f64.to_radians()).abs() < 1e-15);
        } else {
            assert_eq!(
                v,
                Variant::LpvBalancedUncorrected,
                "missing case file for {}",
                v.name()
            );
        }
    }
    let bad = [
        ("variant = \"lpv_magic\"", "not a variant"),
        ("variant = \"lpv_raw\"\ncolour = 3", "unknown key"),
        ("variant = \"lpv_raw\"\nmodels = \"nope.json\"", "nope.json"),
        (
            "variant = \"lpv_raw\"\nout_of_grid = \"extrapolate\"",
            "clamp",
        ),
        ("models = \"models.json\"", "missing"),
    ];
    for (text, expect) in bad {
        let e = assemble(&table(text), &dir, q0, &env, 0.01)
            .err()
            .expect(text)
            .to_string();
        assert!(e.contains(expect), "{text}: {e}");
    }
    let wrong_env = Environment {
        water_density: 1025.0,
        ..env
    };
    let e = assemble(&table("variant = \"lpv_raw\""), &dir, q0, &wrong_env, 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("water density"), "{e}");
}

#[test]
fn sweep_amplitude_of_the_linear_model_is_its_transfer_function() {
    // θ/M = 1 / (K55 − ω² (Iv + λ∞) + iω Kr(iω)), with Kr the identified model at 0 deg.
    let m = shipped();
    let l = &m.locals[m.reference()];
    let kr = l.raw.to_model().unwrap();
    for f in [0.15, 0.25, 0.4] {
        let w = 2.0 * std::f64::consts::PI * f;
        let den = fwt_ident::C64::new(l.stiffness - w * w * (m.spec.inertia + l.lambda_inf), 0.0)
            + fwt_ident::C64::new(0.0, w) * kr.freq_response(w)[(0, 0)];
        let expected = 500.0 / den.norm();
        // Settle for 400 s: the free transient decays with a time constant of about 30 s.
        let settle = (400.0 * f) as usize;
        let model = RollModel::new(m, Variant::LinearSs, OutOfGrid::Error, 0.01, 30.0).unwrap();
        let got = fwt_lpv::analysis::frequency_sweep(model, &[f], 2000.0, 500.0, settle, 3)
            .unwrap()[0]
            .amplitude;
        assert!(
            (got - expected).abs() < 0.01 * expected,
            "{f} Hz: {got} vs {expected}"
        );
    }
}

#[test]
fn inconsistent_model_files_are_refused() {
    let mut m = shipped().clone();
    m.balanced[3].c.pop();
    let e = RollModel::new(&m, Variant::LpvBalanced, OutOfGrid::Error, 0.01, 30.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("numbers"), "{e}");
    let mut m = shipped().clone();
    m.locals[2].damping.pop();
    let e = RollModel::new(&m, Variant::NonlinearConv, OutOfGrid::Error, 0.01, 30.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("frequency data"), "{e}");
    let dir = std::env::temp_dir().join("fwt_lpv_bad_models.json");
    std::fs::write(&dir, "{\"not\": 1}").unwrap();
    let e = GridModels::load(&dir).unwrap_err().to_string();
    assert!(e.contains("not a grid-model file"), "{e}");
}

#[test]
fn a_node_whose_real_jordan_form_fails_is_a_typed_error_naming_it() {
    use fwt_lpv::error::LpvError;
    // A read from a hand-edited file: non-finite entries.
    let mut m = shipped().clone();
    m.locals[5].raw.a[0][0] = f64::NAN;
    let e = RollModel::new(&m, Variant::LpvRawJordan, OutOfGrid::Clamp, 0.01, 30.0).unwrap_err();
    assert!(
        matches!(e, LpvError::Ident { pitch_deg, .. } if pitch_deg == m.pitches[5].to_degrees()),
        "{e:?}"
    );
    // Finite but overflowing: the eigenvector matrix is not invertible in floating point.
    // (A nearly defective A, e.g. a Jordan block of a double pole, is not caught: fwt-ident
    // returns a finite, badly conditioned transform.)
    let mut m = shipped().clone();
    m.locals[6].raw.a = vec![vec![f64::MAX; 4]; 4];
    let at = format!("{:.2} deg", m.pitches[6].to_degrees());
    let e = RollModel::new(&m, Variant::LpvRawJordan, OutOfGrid::Clamp, 0.01, 30.0).unwrap_err();
    assert!(matches!(e, LpvError::Numerical(_)), "{e:?}");
    let s = e.to_string();
    assert!(s.contains(&at) && s.contains("real Jordan"), "{s}");
    let mut m = shipped().clone();
    m.locals[7].raw.c.pop();
    let at = format!("{:.2} deg", m.pitches[7].to_degrees());
    let e = RollModel::new(&m, Variant::LpvRawJordan, OutOfGrid::Clamp, 0.01, 30.0).unwrap_err();
    assert!(matches!(e, LpvError::Dimension(_)), "{e:?}");
    assert!(e.to_string().contains(&at), "{e}");
}

/// θ (rad) and Fr (N m/m) every step of the shipped case `cases/van_daalen/<stem>.toml`: the
/// model built from its `[body2d]` table by `fwt_lpv::case::roll_model` (what `assemble` hands
/// the coordinator as `RollingBody`), with the case's dt, duration and initial pitch, integrated
/// by the fixed-step `Simulator` (fwt-lpv cannot reach the coordinator, which lives in fwt-sim).
fn run_shipped_case(stem: &str) -> (Vec<f64>, Vec<f64>) {
    use fwt_lpv::body::Simulator;
    use fwt_lpv::case::{Environment, roll_model};
    let dir = shipped_models_path().parent().unwrap().to_path_buf();
    let t = table(&std::fs::read_to_string(dir.join(format!("{stem}.toml"))).unwrap());
    let num = |sec: &str, key: &str| t[sec][key].as_float().unwrap();
    let env = Environment {
        gravity: num("environment", "gravity"),
        water_density: num("environment", "water_density"),
        water_depth: num("environment", "water_depth"),
    };
    let dt = num("simulation", "dt");
    let model = roll_model(t["body2d"].as_table().unwrap(), &dir, &env, dt).unwrap();
    let mut sim = Simulator::new(model, num("initial", "pitch").to_radians());
    let (mut th, mut fr) = (vec![sim.theta], vec![sim.radiation_moment().unwrap()]);
    for _ in 0..(num("simulation", "duration") / dt).round() as usize {
        sim.step(&|_| 0.0).unwrap();
        th.push(sim.theta);
        fr.push(sim.radiation_moment().unwrap());
    }
    (th, fr)
}

#[test]
fn shipped_real_jordan_case_is_visibly_wrong_and_the_balanced_case_is_not() {
    // The shipped cases as they stand (20 deg, 60 s, dt 0.01 s), NRMSE against nonlinear_conv.
    // Measured (docs/lpv.md, "Raw bases"): lpv_raw_jordan θ 0.2262, Fr 0.1477; lpv_raw θ 0.0115,
    // Fr 0.0387; lpv_balanced θ 0.0108, Fr 0.0281. Guards: the Jordan error within [0.5x, 2x]
    // of its measured value (visibly wrong, and not silently worse), the coherent ones below
    // about 3x their measured values and far below the Jordan one.
    let (rt, rf) = run_shipped_case("nonlinear_conv");
    let e = |stem: &str| {
        let (t, f) = run_shipped_case(stem);
        assert_eq!(t.len(), rt.len(), "{stem}");
        (nrmse(&t, &rt), nrmse(&f, &rf))
    };
    let (jt, jf) = e("lpv_raw_jordan");
    let (bt, bf) = e("lpv_balanced");
    let (rwt, rwf) = e("lpv_raw");
    eprintln!(
        "NRMSE θ, Fr: lpv_raw_jordan {jt:.4} {jf:.4}, lpv_raw {rwt:.4} {rwf:.4}, lpv_balanced {bt:.4} {bf:.4}"
    );
    assert!(
        (0.113..0.452).contains(&jt),
        "lpv_raw_jordan θ {jt} (0.2262)"
    );
    assert!(
        (0.074..0.295).contains(&jf),
        "lpv_raw_jordan Fr {jf} (0.1477)"
    );
    assert!(
        bt < 0.03 && bf < 0.08,
        "lpv_balanced θ {bt} (0.0108), Fr {bf} (0.0281)"
    );
    assert!(
        rwt < 0.035 && rwf < 0.12,
        "lpv_raw θ {rwt} (0.0115), Fr {rwf} (0.0387)"
    );
    // θ: balanced 0.048x of the Jordan error; Fr: 0.19x (Fr is also off near the grid end,
    // where the balanced LPV and the frozen-kernel convolution differ, docs/lpv.md).
    assert!(bt < 0.1 * jt, "θ: balanced {bt} vs real Jordan {jt}");
    assert!(bf < 0.3 * jf, "Fr: balanced {bf} vs real Jordan {jf}");
}
