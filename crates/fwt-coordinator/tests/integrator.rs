//! Order of accuracy, energy conservation, stiff behaviour and wiring checks of the coordinator,
//! on canonical linear problems whose exact solutions come from the matrix exponential.
//! Observed orders are printed (run with `--nocapture`) and asserted.

use fwt_coordinator::testkit::{Constant, LinearFirstOrder, LinearSecondOrder};
use fwt_coordinator::{
    AssemblyBuilder, AssemblyError, Coordinator, FirstOrderScheme, IntegratorSettings,
};
use nalgebra::{DMatrix, DVector};

fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, v)
}

fn settings(dt: f64, rho: f64, scheme: FirstOrderScheme) -> IntegratorSettings {
    IntegratorSettings {
        dt,
        rho_inf: rho,
        first_order: scheme,
        tolerance: 1e-10,
        max_iterations: 20,
        max_step_halvings: 0,
        verify_every: 1,
        rotate_stale_matrix: true,
        single_precision_factors: true,
    }
}

fn run_to(c: &mut Coordinator, t_end: f64) {
    let n = ((t_end - c.time()) / c.settings().dt).round() as usize;
    for _ in 0..n {
        c.step().unwrap();
    }
}

/// Exact state of x' = A x at time t.
fn exact(a: &DMatrix<f64>, x0: &DVector<f64>, t: f64) -> DVector<f64> {
    (a * t).exp() * x0
}

fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn damped_oscillator_error(dt: f64, rho: f64) -> f64 {
    let (mass, c, k) = (2.0, 0.4, 8.0);
    let osc = LinearSecondOrder::new(
        "osc",
        m(1, 1, &[mass]),
        m(1, 1, &[c]),
        m(1, 1, &[k]),
        vec![1.0],
        vec![0.5],
        false,
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc));
    let mut co = b
        .build(settings(dt, rho, FirstOrderScheme::Bdf2), 0.0)
        .unwrap();
    run_to(&mut co, 4.0);
    let a = m(2, 2, &[0.0, 1.0, -k / mass, -c / mass]);
    let ex = exact(&a, &DVector::from_vec(vec![1.0, 0.5]), 4.0);
    let (q, qd, _) = co.coordinates();
    ((q[0] - ex[0]).powi(2) + (qd[0] - ex[1]).powi(2)).sqrt()
}

#[test]
fn damped_oscillator_is_second_order_for_every_rho() {
    for rho in [1.0, 0.9, 0.5, 0.0] {
        let errors: Vec<f64> = [0.04, 0.02, 0.01, 0.005]
            .iter()
            .map(|&h| damped_oscillator_error(h, rho))
            .collect();
        let orders = observed_orders(&errors);
        println!(
            "damped oscillator, rho_inf = {rho}: errors {errors:?}, observed orders {orders:.3?}"
        );
        for p in &orders {
            assert!(
                (1.9..2.2).contains(p),
                "rho_inf = {rho}: observed order {p}"
            );
        }
    }
}

fn first_order_error(
    a: &DMatrix<f64>,
    x0: &[f64],
    dt: f64,
    t_end: f64,
    scheme: FirstOrderScheme,
) -> f64 {
    let n = x0.len();
    let sys = LinearFirstOrder::new(
        "sys",
        a.clone(),
        DMatrix::zeros(n, 0),
        DMatrix::identity(n, n),
        DMatrix::zeros(n, 0),
        x0.to_vec(),
        "-",
        "-",
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(sys));
    let mut co = b.build(settings(dt, 0.9, scheme), 0.0).unwrap();
    run_to(&mut co, t_end);
    let ex = exact(a, &DVector::from_column_slice(x0), t_end);
    (DVector::from_column_slice(co.states()) - ex).norm()
}

#[test]
fn stiff_linear_system_bdf2_is_second_order_at_steps_beyond_the_stiff_time_scale() {
    // Eigenvalues -1 and -1000: with h*1000 between 2 and 16 the fast mode is far outside the
    // step resolution; BDF2 damps it and keeps order two on the slow solution.
    let a = m(2, 2, &[-1.0, 0.0, 999.0, -1000.0]);
    let x0 = [1.0, 3.0];
    let errors: Vec<f64> = [0.016, 0.008, 0.004, 0.002]
        .iter()
        .map(|&h| first_order_error(&a, &x0, h, 2.0, FirstOrderScheme::Bdf2))
        .collect();
    let orders = observed_orders(&errors);
    println!("stiff system, BDF2: errors {errors:?}, observed orders {orders:.3?}");
    for p in &orders {
        assert!((1.8..2.3).contains(p), "observed order {p}");
    }
}

#[test]
fn stiff_problem_at_large_steps_bdf2_damps_the_fast_mode_where_trapezoidal_rings() {
    // h * 1000 = 50: the trapezoidal amplification of the fast mode is (1 - 25)/(1 + 25) = -0.92,
    // so its initial error rings for many steps; BDF2 is L-stable and removes it.
    let a = m(2, 2, &[-1.0, 0.0, 999.0, -1000.0]);
    let x0 = [1.0, 3.0];
    let bdf = first_order_error(&a, &x0, 0.05, 1.0, FirstOrderScheme::Bdf2);
    let trap = first_order_error(&a, &x0, 0.05, 1.0, FirstOrderScheme::Trapezoidal);
    println!(
        "stiff system at h = 0.05 s, t = 1 s: BDF2 error {bdf:.3e}, trapezoidal error {trap:.3e}"
    );
    assert!(bdf < 5e-3, "BDF2 error {bdf}");
    assert!(trap > 20.0 * bdf, "trapezoidal {trap} vs BDF2 {bdf}");
    assert!(
        trap < 3.0,
        "trapezoidal must stay bounded (A-stable): {trap}"
    );
}

#[test]
fn stiff_oscillator_at_large_steps_is_damped_by_generalized_alpha_and_bounded_without_damping() {
    // Two uncoupled oscillators, 1 rad/s and 1e4 rad/s, stepped at h = 0.01 s (h * omega = 100).
    let osc = |rho: f64| {
        let s = LinearSecondOrder::new(
            "osc",
            m(2, 2, &[1.0, 0.0, 0.0, 1.0]),
            DMatrix::zeros(2, 2),
            m(2, 2, &[1.0, 0.0, 0.0, 1e8]),
            vec![1.0, 1e-3],
            vec![0.0, 0.0],
            false,
        );
        let mut b = AssemblyBuilder::new();
        b.add(Box::new(s));
        let mut c = b
            .build(settings(0.01, rho, FirstOrderScheme::Bdf2), 0.0)
            .unwrap();
        run_to(&mut c, 2.0);
        let (q, _, _) = c.coordinates();
        (q[0], q[1])
    };
    let (slow_damped, fast_damped) = osc(0.5);
    let (slow_undamped, fast_undamped) = osc(1.0);
    println!(
        "stiff oscillator at h*omega = 100 after 2 s: fast mode {fast_damped:.3e} (rho 0.5), {fast_undamped:.3e} (rho 1)"
    );
    assert!(
        fast_damped.abs() < 1e-3 * 1e-3,
        "fast mode not damped: {fast_damped}"
    );
    assert!(
        fast_undamped.abs() <= 1.0001e-3,
        "fast mode grew: {fast_undamped}"
    );
    for slow in [slow_damped, slow_undamped] {
        assert!(
            (slow - 2.0f64.cos()).abs() < 1e-3,
            "slow mode {slow} vs {}",
            2.0f64.cos()
        );
    }
}

fn chain_error(dt: f64, scheme: FirstOrderScheme) -> f64 {
    // Four identical first-order lags in series driven by a constant input of 1.
    let tau = 0.5;
    let n = 4;
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n {
        a[(i, i)] = -1.0 / tau;
        if i > 0 {
            a[(i, i - 1)] = 1.0 / tau;
        }
    }
    let mut bm = DMatrix::zeros(n, 1);
    bm[(0, 0)] = 1.0 / tau;
    let chain = LinearFirstOrder::new(
        "chain",
        a.clone(),
        bm.clone(),
        DMatrix::identity(n, n),
        DMatrix::zeros(n, 1),
        vec![0.0; n],
        "-",
        "-",
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(Constant::new("input", vec![1.0], "-")));
    b.add(Box::new(chain));
    b.connect("input.value", "chain.u");
    let mut co = b.build(settings(dt, 0.9, scheme), 0.0).unwrap();
    run_to(&mut co, 3.0);
    // Exact: the last lag follows the Erlang distribution, 1 - e^{-s} sum_{k<4} s^k/k!, s = t/tau.
    let s = 3.0 / tau;
    let mut sum = 0.0;
    let mut term = 1.0;
    for k in 0..n {
        if k > 0 {
            term *= s / k as f64;
        }
        sum += term;
    }
    (co.states()[n - 1] - (1.0 - (-s).exp() * sum)).abs()
}

#[test]
fn first_order_filter_chain_is_second_order_with_both_schemes() {
    for scheme in [FirstOrderScheme::Bdf2, FirstOrderScheme::Trapezoidal] {
        let errors: Vec<f64> = [0.04, 0.02, 0.01, 0.005]
            .iter()
            .map(|&h| chain_error(h, scheme))
            .collect();
        let orders = observed_orders(&errors);
        println!("filter chain, {scheme:?}: errors {errors:?}, observed orders {orders:.3?}");
        for p in &orders {
            assert!((1.85..2.3).contains(p), "{scheme:?}: observed order {p}");
        }
    }
}

fn coupled_error(dt: f64, scheme: FirstOrderScheme) -> f64 {
    // m q'' + k q = -kc xf,  xf' = (q - xf)/tau: a second-order coordinate and a first-order
    // state coupled both ways through ports.
    let (mass, k, kc, tau) = (1.0, 4.0, 1.5, 0.3);
    let osc = LinearSecondOrder::new(
        "osc",
        m(1, 1, &[mass]),
        m(1, 1, &[0.0]),
        m(1, 1, &[k]),
        vec![1.0],
        vec![0.0],
        true,
    );
    let filt = LinearFirstOrder::new(
        "filter",
        m(1, 1, &[-1.0 / tau]),
        m(1, 1, &[1.0 / tau]),
        m(1, 1, &[-kc]),
        m(1, 1, &[0.0]),
        vec![0.0],
        "m",
        "N",
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc));
    b.add(Box::new(filt));
    b.connect("osc.position", "filter.u");
    b.connect("filter.y", "osc.force");
    let mut co = b.build(settings(dt, 0.8, scheme), 0.0).unwrap();
    run_to(&mut co, 3.0);
    let a = m(
        3,
        3,
        &[
            0.0,
            1.0,
            0.0,
            -k / mass,
            0.0,
            -kc / mass,
            1.0 / tau,
            0.0,
            -1.0 / tau,
        ],
    );
    let ex = exact(&a, &DVector::from_vec(vec![1.0, 0.0, 0.0]), 3.0);
    let (q, qd, _) = co.coordinates();
    DVector::from_vec(vec![q[0] - ex[0], qd[0] - ex[1], co.states()[0] - ex[2]]).norm()
}

#[test]
fn coupled_second_and_first_order_system_is_second_order() {
    for scheme in [FirstOrderScheme::Bdf2, FirstOrderScheme::Trapezoidal] {
        let errors: Vec<f64> = [0.04, 0.02, 0.01, 0.005]
            .iter()
            .map(|&h| coupled_error(h, scheme))
            .collect();
        let orders = observed_orders(&errors);
        println!(
            "coupled 2nd/1st-order system, {scheme:?}: errors {errors:?}, observed orders {orders:.3?}"
        );
        for p in &orders {
            assert!((1.85..2.3).contains(p), "{scheme:?}: observed order {p}");
        }
    }
}

#[test]
fn undamped_scheme_conserves_energy_of_a_linear_system() {
    let mass = m(2, 2, &[2.0, 0.3, 0.3, 1.0]);
    let stiff = m(2, 2, &[50.0, -10.0, -10.0, 30.0]);
    let osc = LinearSecondOrder::new(
        "osc",
        mass.clone(),
        DMatrix::zeros(2, 2),
        stiff.clone(),
        vec![0.3, -0.1],
        vec![0.0, 1.0],
        false,
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc));
    // A tight Newton tolerance, so that what is measured is the scheme, not the iteration error.
    let mut tight = settings(0.05, 1.0, FirstOrderScheme::Bdf2);
    tight.tolerance = 1e-14;
    let mut c = b.build(tight, 0.0).unwrap();
    let energy = |c: &Coordinator| {
        let (q, qd, _) = c.coordinates();
        let q = DVector::from_column_slice(q);
        let qd = DVector::from_column_slice(qd);
        0.5 * qd.dot(&(&mass * &qd)) + 0.5 * q.dot(&(&stiff * &q))
    };
    let e0 = energy(&c);
    let mut worst = 0.0f64;
    for _ in 0..20_000 {
        c.step().unwrap();
        worst = worst.max((energy(&c) - e0).abs() / e0);
    }
    println!(
        "undamped 2-DoF system, rho_inf = 1, 20000 steps: max relative energy drift {worst:.2e}"
    );
    assert!(worst < 1e-9, "energy drift {worst}");
    // With rho_inf < 1 the scheme dissipates.
    let osc = LinearSecondOrder::new(
        "osc",
        mass.clone(),
        DMatrix::zeros(2, 2),
        stiff.clone(),
        vec![0.3, -0.1],
        vec![0.0, 1.0],
        false,
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc));
    let mut c = b
        .build(settings(0.05, 0.6, FirstOrderScheme::Bdf2), 0.0)
        .unwrap();
    for _ in 0..2000 {
        c.step().unwrap();
    }
    assert!(energy(&c) < 0.999 * e0);
}

/// The oscillator `q'' + c q' + 4 q = -kc xf` driven back by the filter `xf' = (q - xf)/tau`
/// through ports (a second-order coordinate and a first-order state coupled both ways).
fn oscillator_filter_loop(damping: f64, tau: f64, kc: f64) -> AssemblyBuilder {
    let osc = LinearSecondOrder::new(
        "osc",
        m(1, 1, &[1.0]),
        m(1, 1, &[damping]),
        m(1, 1, &[4.0]),
        vec![1.0],
        vec![0.0],
        true,
    );
    let filt = LinearFirstOrder::new(
        "filter",
        m(1, 1, &[-1.0 / tau]),
        m(1, 1, &[1.0 / tau]),
        m(1, 1, &[-kc]),
        m(1, 1, &[0.0]),
        vec![0.0],
        "m",
        "N",
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc));
    b.add(Box::new(filt));
    b.connect("osc.position", "filter.u");
    b.connect("filter.y", "osc.force");
    b
}

#[test]
fn linear_problems_converge_in_one_newton_iteration_per_step() {
    let mut c = oscillator_filter_loop(0.1, 1.0 / 3.0, 1.0)
        .build(settings(0.01, 0.9, FirstOrderScheme::Bdf2), 0.0)
        .unwrap();
    run_to(&mut c, 1.0);
    let s = c.stats();
    println!("solver work for 100 linear steps: {s:?}");
    assert_eq!(s.steps, 100);
    assert!(s.newton_iterations <= 101 + 2, "{s:?}");
    assert!(s.jacobians <= 3, "{s:?}");
}

/// Steps accepted on the predicted error (`verify_every` > 1) stay within the tolerance of the
/// confirmed ones and save the confirming residual evaluation: the oscillator-filter loop of
/// `coupled_error` at a tolerance of 1e-8.
#[test]
fn unconfirmed_steps_stay_within_the_tolerance_and_save_evaluations() {
    let run = |verify_every: usize| {
        let b = oscillator_filter_loop(0.05, 0.3, 1.5);
        let s = IntegratorSettings {
            tolerance: 1e-8,
            verify_every,
            ..settings(0.01, 0.9, FirstOrderScheme::Bdf2)
        };
        let mut c = b.build(s, 0.0).unwrap();
        let mut trajectory = Vec::new();
        for _ in 0..300 {
            c.step().unwrap();
            let (q, qd, _) = c.coordinates();
            trajectory.push([q[0], qd[0], c.states()[0]]);
        }
        (trajectory, c.stats())
    };
    let (confirmed, s1) = run(1);
    let (predicted, s4) = run(4);
    let worst = confirmed
        .iter()
        .zip(&predicted)
        .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0f64, f64::max);
    eprintln!(
        "verify_every 1: {} evaluations, 4: {}; largest state difference {worst:.1e}",
        s1.residual_evaluations, s4.residual_evaluations
    );
    // Measured: 603 -> 379 evaluations and identical states (one update solves a linear step
    // exactly, so confirming it changes nothing; on the nonlinear floating turbine the two differ
    // by 3e-7 of a channel's range, docs/architecture.md). Guard: within the tolerance.
    assert!(worst < 1e-8, "{worst}");
    assert!(
        (s4.residual_evaluations as f64) < 0.7 * s1.residual_evaluations as f64,
        "{s1:?} {s4:?}"
    );
}

fn two_oscillators() -> AssemblyBuilder {
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(LinearSecondOrder::new(
        "a",
        m(1, 1, &[1.0]),
        m(1, 1, &[0.0]),
        m(1, 1, &[1.0]),
        vec![0.0],
        vec![0.0],
        true,
    )));
    b.add(Box::new(LinearSecondOrder::new(
        "b",
        m(1, 1, &[1.0]),
        m(1, 1, &[0.0]),
        m(1, 1, &[1.0]),
        vec![0.0],
        vec![0.0],
        true,
    )));
    b.add(Box::new(Constant::new("f", vec![1.0], "N")));
    b
}

#[test]
fn assembly_refuses_bad_wiring_with_both_ends_named() {
    let mut b = two_oscillators();
    b.add(Box::new(Constant::new("f2", vec![2.0], "N")));
    b.connect("f.value", "a.force")
        .connect("f.value", "b.force")
        .connect("f2.value", "b.force");
    let e = b.build(IntegratorSettings::default(), 0.0).err().unwrap();
    assert!(
        matches!(&e, AssemblyError::DrivenTwice { input, first, second } if input == "b.force" && first == "f.value" && second == "f2.value"),
        "{e}"
    );
    println!("{e}");

    let mut b = two_oscillators();
    b.connect("f.value", "a.force");
    let e = b.build(IntegratorSettings::default(), 0.0).err().unwrap();
    assert!(e.to_string().contains("b.force"), "{e}");

    let mut b = two_oscillators();
    b.connect("a.position", "b.force")
        .connect("f.value", "a.force");
    let e = b.build(IntegratorSettings::default(), 0.0).err().unwrap();
    assert!(
        matches!(&e, AssemblyError::UnitMismatch { from, to, .. } if from == "a.position" && to == "b.force"),
        "{e}"
    );

    let mut b = two_oscillators();
    b.add(Box::new(Constant::new("g", vec![1.0, 2.0], "N")));
    b.connect("g.value", "a.force")
        .connect("f.value", "b.force");
    let e = b.build(IntegratorSettings::default(), 0.0).err().unwrap();
    assert!(matches!(&e, AssemblyError::KindMismatch { .. }), "{e}");
    assert!(e.to_string().contains("g.value") && e.to_string().contains("a.force"));

    let mut b = two_oscillators();
    b.connect("f.nothing", "a.force");
    let e = b.build(IntegratorSettings::default(), 0.0).err().unwrap();
    assert!(
        e.to_string().contains("no output `nothing`") && e.to_string().contains("value"),
        "{e}"
    );
}

#[test]
fn assembly_refuses_an_algebraic_loop() {
    let ff = |name: &str| {
        LinearFirstOrder::new(
            name,
            m(1, 1, &[-1.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[0.5]),
            vec![0.0],
            "-",
            "-",
        )
    };
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(ff("p")));
    b.add(Box::new(ff("q")));
    b.connect("p.y", "q.u").connect("q.y", "p.u");
    let e = b.build(IntegratorSettings::default(), 0.0).err().unwrap();
    assert!(
        matches!(&e, AssemblyError::AlgebraicLoop(names) if names.len() == 2),
        "{e}"
    );
}

/// A damped two-DoF oscillator (`position` out, `force` in) and a two-state filter with
/// feedthrough (`u` in with unit `filter_input_unit`, `y` out in N).
fn oscillator_and_filter(filter_input_unit: &str) -> (LinearSecondOrder, LinearFirstOrder) {
    let osc = LinearSecondOrder::new(
        "osc",
        m(2, 2, &[2.0, 0.1, 0.1, 1.0]),
        m(2, 2, &[0.3, 0.0, 0.0, 0.1]),
        m(2, 2, &[5.0, -1.0, -1.0, 3.0]),
        vec![0.4, -0.2],
        vec![0.1, 0.3],
        true,
    );
    let filt = LinearFirstOrder::new(
        "filter",
        m(2, 2, &[-2.0, 0.5, 0.0, -4.0]),
        m(2, 2, &[1.0, 0.0, 0.3, 2.0]),
        m(2, 2, &[-1.0, 0.2, 0.0, -0.7]),
        m(2, 2, &[-0.5, 0.0, 0.1, -0.2]),
        vec![0.2, -0.1],
        filter_input_unit,
        "N",
    );
    (osc, filt)
}

#[test]
fn chain_rule_newton_matrix_equals_global_finite_differences() {
    // Oscillator and filter coupled both ways, the filter with feedthrough (D != 0), so the
    // chain rule runs through an output that depends on an input.
    let (osc, filt) = oscillator_and_filter("m");
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc)).add(Box::new(filt));
    b.connect("osc.position", "filter.u")
        .connect("filter.y", "osc.force");
    let mut c = b
        .build(settings(0.01, 0.8, FirstOrderScheme::Bdf2), 0.0)
        .unwrap();
    for _ in 0..3 {
        c.step().unwrap();
    }
    let (chain, fd) = c.newton_matrix_check().unwrap();
    let scale = fd.norm_max();
    let diff = (&chain - &fd).norm_max();
    println!(
        "Newton matrix: chain rule vs global finite differences, max difference {:.2e} of {scale:.2e}",
        diff
    );
    assert!(diff < 1e-5 * scale, "difference {diff} of {scale}");
}

/// Two nonlinear oscillators in one subsystem that interact only through a shared input: with
/// `grouped` they declare it ([`fwt_core::DifferenceGroups`]), so the coordinator perturbs both
/// at once (column colouring).
struct OscillatorPair {
    grouped: bool,
    /// Couples the two oscillators directly (then declaring groups is a lie the test catches).
    coupled: bool,
    coordinates: Vec<fwt_core::VariableSpec>,
    inputs: Vec<fwt_core::PortSpec>,
    outputs: Vec<fwt_core::PortSpec>,
}

impl OscillatorPair {
    fn new(grouped: bool, coupled: bool) -> Self {
        use fwt_core::{PortKind, PortSpec, VariableSpec};
        OscillatorPair {
            grouped,
            coupled,
            coordinates: (0..2)
                .map(|k| VariableSpec::new(format!("q{k}"), "m", 1.0, 1.0))
                .collect(),
            inputs: vec![
                PortSpec::new("own", PortKind::Vector(2), "m"),
                PortSpec::new("shared", PortKind::Vector(2), "N"),
            ],
            outputs: vec![PortSpec::new("y", PortKind::Vector(2), "N")],
        }
    }
}

impl fwt_core::Subsystem for OscillatorPair {
    fn name(&self) -> &str {
        "pair"
    }
    fn input_ports(&self) -> &[fwt_core::PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[fwt_core::PortSpec] {
        &self.outputs
    }
    fn coordinates(&self) -> &[fwt_core::VariableSpec] {
        &self.coordinates
    }
    fn initial_conditions(&self, q: &mut [f64], qd: &mut [f64], _x: &mut [f64]) {
        q.copy_from_slice(&[0.3, -0.2]);
        qd.copy_from_slice(&[0.1, 0.4]);
    }
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        false
    }
    #[allow(clippy::needless_range_loop)] // k indexes state and output together
    fn outputs(
        &mut self,
        s: &fwt_core::StateView,
        _inputs: fwt_core::PortValues,
        mut out: fwt_core::PortValuesMut,
    ) -> Result<(), fwt_core::SubsystemError> {
        let y = out.port(0);
        for k in 0..2 {
            y[k] = s.q[k] + 0.1 * s.qd[k] + 0.05 * s.q[k].powi(2);
        }
        Ok(())
    }
    #[allow(clippy::needless_range_loop)] // k indexes state, inputs and residual together
    fn dynamics(
        &mut self,
        s: &fwt_core::StateView,
        inputs: fwt_core::PortValues,
        out: fwt_core::DynamicsOut,
    ) -> Result<(), fwt_core::SubsystemError> {
        let (own, shared) = (inputs.port(0), inputs.port(1));
        for k in 0..2 {
            let (q, qd, qdd) = (s.q[k], s.qd[k], s.qdd[k]);
            let mass = 1.0 + 0.5 * k as f64 + 0.2 * q * q;
            out.residual[k] = mass * qdd + 0.3 * qd * qd.abs() + (2.0 + k as f64) * q + q.powi(3)
                - own[k] * (1.0 + 0.1 * q)
                - 0.5 * shared[0]
                - 0.2 * shared[1] * q;
            if self.coupled {
                out.residual[k] += 0.7 * s.qdd[1 - k];
            }
        }
        Ok(())
    }
    fn difference_groups(&self) -> Option<fwt_core::DifferenceGroups> {
        self.grouped.then(|| fwt_core::DifferenceGroups {
            coordinates: vec![Some(10), Some(20)],
            states: vec![],
            inputs: vec![Some(10), Some(20), None, None],
            outputs: vec![Some(10), Some(20)],
        })
    }
}

/// The pair, a linear oscillator driven by it and feeding its `own` inputs, and a filter with
/// feedthrough feeding its shared inputs; `steps` steps taken.
fn coloured_assembly(grouped: bool, coupled: bool, steps: usize) -> Coordinator {
    let (osc, filt) = oscillator_and_filter("N");
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc))
        .add(Box::new(filt))
        .add(Box::new(OscillatorPair::new(grouped, coupled)));
    b.connect("osc.position", "pair.own")
        .connect("pair.y", "osc.force")
        .connect("pair.y", "filter.u")
        .connect("filter.y", "pair.shared");
    let mut c = b
        .build(settings(0.01, 0.8, FirstOrderScheme::Bdf2), 0.0)
        .unwrap();
    for _ in 0..steps {
        c.step().unwrap();
    }
    c
}

#[test]
fn coloured_finite_differences_give_the_same_newton_matrix() {
    // Reference: the whole residual differentiated unknown by unknown. The coloured node is
    // perturbed two coordinates (and two inputs) per evaluation, along the Newton direction.
    let mut coloured = coloured_assembly(true, false, 3);
    let (chain, fd) = coloured.newton_matrix_check().unwrap();
    let scale = fd.norm_max();
    let diff = (&chain - &fd).norm_max();
    let mut plain = coloured_assembly(false, false, 3);
    let (plain_chain, _) = plain.newton_matrix_check().unwrap();
    let to_plain = (&chain - &plain_chain).norm_max();
    println!(
        "coloured Newton matrix vs global finite differences {:.2e}, vs uncoloured {:.2e} (of {scale:.2e})",
        diff, to_plain
    );
    // Measured 2.8e-7 of the scale (forward differences, step 1e-7 relative) and exactly 0: a
    // row of one group is computed from the same numbers whether the other group moved or not.
    assert!(diff < 1e-6 * scale, "difference {diff} of {scale}");
    assert!(
        to_plain < 1e-12 * scale,
        "coloured vs uncoloured {to_plain} of {scale}"
    );
    // The colouring is really used: a subsystem that declares groups but couples them (through
    // the mass matrix) gets a Newton matrix without the coupling, so wrong that already the
    // initial accelerations do not converge with it.
    let mut lying = coloured_assembly(true, true, 0);
    match lying.newton_matrix_check() {
        Err(e) => println!("declared groups that are coupled: {e}"),
        Ok((lie_chain, lie_fd)) => {
            let missed = (&lie_chain - &lie_fd).norm_max();
            assert!(
                missed > 0.1 * scale,
                "coupling resolved ({missed}): colouring not used"
            );
        }
    }
    // The steps taken agree too (the Newton matrix only changes the iterates, not the solution).
    let (qc, _, _) = coloured.coordinates();
    let (qp, _, _) = plain.coordinates();
    for (a, b) in qc.iter().zip(qp) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}
