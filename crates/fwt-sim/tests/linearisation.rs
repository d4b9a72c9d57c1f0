//! Linearisation of assemblies (`fwt_sim::linearize`, `fwt-sim modes`) against closed forms:
//! (a) a 2-DoF spring-mass-damper of testkit's plant, (b) a port graph of bodies, a coupler with a
//! state and a load relay exchanging motions and loads, (c) the ITI barge of the shipped free-decay
//! cases against an eigen-analysis made directly from the WAMIT files and the mass properties, and
//! against free-decay periods measured in the time domain (OpenFAST's reference and this
//! simulator's). Run with `--nocapture` for the figures.

use std::path::{Path, PathBuf};
use std::process::Command;

use faer::c64 as Complex64;
use fwt_core::rigid::{LOADS_LEN, MOTION_LEN};
use fwt_core::testdata::reference_file;
use fwt_core::{
    DynamicsOut, Jacobians, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};
use fwt_sim::case::Case;
use fwt_sim::linearize::{LinearModel, Mode, ModeKind, linearize, linearize_case};
use fwt_sim::output::metrics::{Window, analyse_free_decay};
use fwt_sim::runner::{MemorySink, run_with_sink};
use fwt_sim::testkit::{LinearFirstOrder, LinearSecondOrder};
use fwt_sim::{AssemblyBuilder, IntegratorSettings};
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3};

fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge")
        .join(name)
}

/// Eigenvalues of `[0 I; -M^-1 K, -M^-1 C]` (plus first-order blocks when given), by nalgebra.
fn closed_form_eigenvalues(a: &DMatrix<f64>) -> Vec<Complex64> {
    a.complex_eigenvalues()
        .iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect()
}

/// The closed-form eigenvalue nearest to each mode's, and the largest relative distance.
fn worst_eigenvalue_mismatch(modes: &[Mode], exact: &[Complex64]) -> f64 {
    let kept: Vec<&Complex64> = exact.iter().filter(|z| z.im >= 0.0).collect();
    assert_eq!(modes.len(), kept.len(), "mode count");
    modes
        .iter()
        .map(|m| {
            let l = Complex64::new(m.eigenvalue.re, m.eigenvalue.im);
            kept.iter()
                .map(|z| (l - **z).norm() / z.norm().max(1e-300))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[allow(clippy::too_many_arguments)]
fn first_order_matrix(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    r_x: &DMatrix<f64>,
    g_q: &DMatrix<f64>,
    g_qd: &DMatrix<f64>,
    g_qdd: &DMatrix<f64>,
    g_x: &DMatrix<f64>,
) -> DMatrix<f64> {
    let (nq, nx) = (m.nrows(), g_x.nrows());
    let minv = m.clone().try_inverse().expect("regular mass");
    let n = 2 * nq + nx;
    let mut a = DMatrix::zeros(n, n);
    let mut rhs = DMatrix::zeros(nq, n);
    rhs.view_mut((0, 0), (nq, nq)).copy_from(k);
    rhs.view_mut((0, nq), (nq, nq)).copy_from(c);
    rhs.view_mut((0, 2 * nq), (nq, nx)).copy_from(r_x);
    let acc = -(&minv * rhs);
    for i in 0..nq {
        a[(i, nq + i)] = 1.0;
    }
    a.view_mut((nq, 0), (nq, n)).copy_from(&acc);
    let mut direct = DMatrix::zeros(nx, n);
    direct.view_mut((0, 0), (nx, nq)).copy_from(g_q);
    direct.view_mut((0, nq), (nx, nq)).copy_from(g_qd);
    direct.view_mut((0, 2 * nq), (nx, nx)).copy_from(g_x);
    let rows = direct + g_qdd * &acc;
    a.view_mut((2 * nq, 0), (nx, n)).copy_from(&rows);
    a
}

/// Largest entry difference relative to the largest entry of `exact` (0 for two empty matrices).
fn relative_difference(got: &faer::Mat<f64>, exact: &DMatrix<f64>) -> f64 {
    assert_eq!((got.nrows(), got.ncols()), exact.shape());
    let scale = exact.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    let mut worst = 0.0f64;
    for i in 0..exact.nrows() {
        for j in 0..exact.ncols() {
            worst = worst.max((got[(i, j)] - exact[(i, j)]).abs() / scale);
        }
    }
    worst
}

// ---------------------------------------------------------------------------------------------
// (a) 2-DoF spring-mass-damper with Rayleigh damping: closed-form frequencies and damping ratios.

#[test]
fn two_dof_spring_mass_damper_matches_its_closed_form() {
    let (m1, m2, k1, k2) = (2.0, 1.0, 3.0, 1.5);
    let (alpha, beta) = (0.04, 0.02);
    let mass = DMatrix::from_row_slice(2, 2, &[m1, 0.0, 0.0, m2]);
    let stiffness = DMatrix::from_row_slice(2, 2, &[k1 + k2, -k2, -k2, k2]);
    let damping = &mass * alpha + &stiffness * beta;
    let plant = LinearSecondOrder::new(
        "plant",
        mass.clone(),
        damping.clone(),
        stiffness.clone(),
        vec![0.3, -0.2],
        vec![0.1, 0.0],
        false,
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(plant));
    let mut co = b
        .build(
            IntegratorSettings {
                dt: 0.01,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
    let model = linearize(&mut co).unwrap();
    let modes = model.modes().unwrap();
    // det(K - w^2 M) = 0: m1 m2 w^4 - (m1 k22 + m2 k11) w^2 + (k11 k22 - k12^2) = 0.
    let (k11, k12, k22) = (k1 + k2, -k2, k2);
    let bq = m1 * k22 + m2 * k11;
    let disc = (bq * bq - 4.0 * m1 * m2 * (k11 * k22 - k12 * k12)).sqrt();
    let w2 = [(bq - disc) / (2.0 * m1 * m2), (bq + disc) / (2.0 * m1 * m2)];
    assert_eq!(modes.len(), 2);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for (mode, w2) in modes.iter().zip(w2) {
        let w = w2.sqrt();
        let f = w / std::f64::consts::TAU;
        let zeta = 0.5 * (alpha / w + beta * w);
        // The mode shape: (K - w^2 M) phi = 0, phi_2 / phi_1 = (k11 - w^2 m1) / k22... = -(k11 - w^2 m1) / k12.
        let ratio = -(k11 - w2 * m1) / k12;
        let shape_ratio = mode.shape[1] / mode.shape[0];
        println!(
            "2-DoF: f = {:.12} Hz (exact {f:.12}), zeta = {:.12} (exact {zeta:.12}), phi2/phi1 = {:.10} (exact {ratio:.10}), label {}",
            mode.natural_freq_hz, mode.damping_ratio, shape_ratio.re, mode.label
        );
        assert_eq!(mode.kind, ModeKind::Oscillatory);
        worst.0 = worst.0.max((mode.natural_freq_hz / f - 1.0).abs());
        worst.1 = worst.1.max((mode.damping_ratio - zeta).abs());
        worst.2 = worst
            .2
            .max((shape_ratio.re - ratio).abs().max(shape_ratio.im.abs()));
        // Labelled by the dominant (largest participation) coordinate.
        let dominant = if mode.coordinate_shares[0].abs() >= mode.coordinate_shares[1].abs() {
            "q0"
        } else {
            "q1"
        };
        assert_eq!(mode.label, dominant);
        let sum: f64 = mode.coordinate_shares.iter().map(|s| s.abs()).sum();
        assert!((sum - 1.0).abs() < 1e-12, "shares sum to {sum}");
    }
    println!(
        "2-DoF worst: relative frequency {:.2e}, damping ratio {:.2e}, shape {:.2e}",
        worst.0, worst.1, worst.2
    );
    // measured 1.5e-12 (frequency), 2.5e-12 (damping ratio), 1.2e-11 (shape); asserted a few
    // times that; target 1e-8
    assert!(
        worst.0 < 1e-11 && worst.1 < 1e-11 && worst.2 < 1e-10,
        "{worst:?}"
    );
    // The matrices themselves are the plant's.
    let dm = relative_difference(model.mass(), &mass);
    let dc = relative_difference(model.damping(), &damping);
    let dk = relative_difference(model.stiffness(), &stiffness);
    println!("2-DoF matrices: M {dm:.2e}, C {dc:.2e}, K {dk:.2e}");
    // measured M 0, C 9.2e-11, K 3.1e-12 (central differences of the plant); target 1e-8
    assert!(dm < 5e-10 && dc < 5e-10 && dk < 5e-10);
    // Classical modes: the participation shares are the modal kinetic-energy fractions
    // m_i phi_i^2 / sum: (2, 4)/6 in the first mode, (2, 1)/3 in the second.
    for (mode, exact) in modes
        .iter()
        .zip([[1.0 / 3.0, 2.0 / 3.0], [2.0 / 3.0, -1.0 / 3.0]])
    {
        for (got, want) in mode.coordinate_shares.iter().zip(exact) {
            assert!((got - want).abs() < 1e-10, "share {got} vs {want}");
        }
    }
    assert_eq!(
        (modes[0].label.as_str(), modes[1].label.as_str()),
        ("q1", "q0")
    );
    // Modes are sorted by frequency; the first has both masses in phase.
    assert!(modes[0].natural_freq_hz < modes[1].natural_freq_hz);
    assert!(modes[0].coordinate_shares.iter().all(|s| *s > 0.0));
    assert!(modes[1].coordinate_shares.iter().any(|s| *s < 0.0));
}

// ---------------------------------------------------------------------------------------------
// (b) A port graph: two 1-DoF bodies (motion out, loads in), a coupler with a first-order state
// that turns the two motions into two loads (nonlinear spring, damper, added-mass-like
// acceleration feedthrough), and a relay scaling one load on its way. Closed form of the
// combined linear system below.

const POS_X: usize = 0;
const VEL_X: usize = 7;
const ACC_X: usize = 13;

struct Body {
    name: String,
    m: f64,
    c: f64,
    k: f64,
    q0: f64,
    qd0: f64,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    coords: Vec<VariableSpec>,
}

impl Body {
    fn new(name: &str, m: f64, c: f64, k: f64, q0: f64, qd0: f64) -> Self {
        Body {
            name: name.into(),
            m,
            c,
            k,
            q0,
            qd0,
            inputs: vec![PortSpec::loads("loads", 1)],
            outputs: vec![PortSpec::motion("motion", 1)],
            coords: vec![VariableSpec::new("x", "m", 1.0, k.max(1.0))],
        }
    }
}

impl Subsystem for Body {
    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn coordinates(&self) -> &[VariableSpec] {
        &self.coords
    }
    fn initial_conditions(&self, q: &mut [f64], qd: &mut [f64], _x: &mut [f64]) {
        q[0] = self.q0;
        qd[0] = self.qd0;
    }
    fn feedthrough(&self, _o: usize, _i: usize) -> bool {
        false
    }
    fn outputs(
        &mut self,
        s: &StateView,
        _u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let m = y.port(0);
        m.fill(0.0);
        m[3] = 1.0; // identity quaternion
        m[POS_X] = s.q[0];
        m[VEL_X] = s.qd[0];
        m[ACC_X] = s.qdd[0];
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        u: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        out.residual[0] = self.m * s.qdd[0] + self.c * s.qd[0] + self.k * s.q[0] - u.port(0)[0];
        Ok(())
    }
}

#[derive(Clone, Copy)]
struct CouplerParams {
    kc: f64,
    k3: f64,
    cc: f64,
    ks: f64,
    mu_a: f64,
    nu: f64,
    mu_b: f64,
    tau: f64,
    eta: f64,
}

/// Loads `la = kc d + k3 d^3 + cc (vb - va) + ks s - mu_a aa + nu ab`,
/// `lb = -(kc d + k3 d^3 + cc (vb - va) + ks s) - mu_b ab` with `d = xb - xa`, state
/// `s' = -s / tau + (vb - va) + eta ab`.
struct Coupler {
    p: CouplerParams,
    analytic: bool,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    states: Vec<VariableSpec>,
}

impl Coupler {
    fn new(p: CouplerParams, analytic: bool) -> Self {
        Coupler {
            p,
            analytic,
            inputs: vec![
                PortSpec::motion("motion_a", 1),
                PortSpec::motion("motion_b", 1),
            ],
            outputs: vec![PortSpec::loads("loads_a", 1), PortSpec::loads("loads_b", 1)],
            states: vec![VariableSpec::new("s", "m", 1.0, 1.0)],
        }
    }
}

impl Subsystem for Coupler {
    fn name(&self) -> &str {
        "coupler"
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn states(&self) -> &[VariableSpec] {
        &self.states
    }
    fn initial_conditions(&self, _q: &mut [f64], _qd: &mut [f64], x: &mut [f64]) {
        x[0] = 0.05;
    }
    fn outputs(
        &mut self,
        s: &StateView,
        u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let p = self.p;
        let (a, b) = (u.port(0), u.port(1));
        let d = b[POS_X] - a[POS_X];
        let spring = p.kc * d + p.k3 * d.powi(3) + p.cc * (b[VEL_X] - a[VEL_X]) + p.ks * s.x[0];
        let la = y.port(0);
        la.fill(0.0);
        la[0] = spring - p.mu_a * a[ACC_X] + p.nu * b[ACC_X];
        let lb = y.port(1);
        lb.fill(0.0);
        lb[0] = -spring - p.mu_b * b[ACC_X];
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        u: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        let (a, b) = (u.port(0), u.port(1));
        out.xdot[0] = -s.x[0] / self.p.tau + (b[VEL_X] - a[VEL_X]) + self.p.eta * b[ACC_X];
        Ok(())
    }
    fn jacobians(
        &mut self,
        _s: &StateView,
        u: PortValues,
        jac: &mut Jacobians,
    ) -> Result<bool, SubsystemError> {
        if !self.analytic {
            return Ok(false);
        }
        let p = self.p;
        let (a, b) = (u.port(0), u.port(1));
        let d = b[POS_X] - a[POS_X];
        let kd = p.kc + 3.0 * p.k3 * d * d;
        let (ia, ib) = (0, MOTION_LEN);
        // loads_a force x = row 0, loads_b force x = row LOADS_LEN.
        for (row, sign) in [(0usize, 1.0), (LOADS_LEN, -1.0)] {
            jac.y_u[(row, ib + POS_X)] += sign * kd;
            jac.y_u[(row, ia + POS_X)] -= sign * kd;
            jac.y_u[(row, ib + VEL_X)] += sign * p.cc;
            jac.y_u[(row, ia + VEL_X)] -= sign * p.cc;
            jac.y_x[(row, 0)] += sign * p.ks;
        }
        jac.y_u[(0, ia + ACC_X)] -= p.mu_a;
        jac.y_u[(0, ib + ACC_X)] += p.nu;
        jac.y_u[(LOADS_LEN, ib + ACC_X)] -= p.mu_b;
        jac.g_x[(0, 0)] = -1.0 / p.tau;
        jac.g_u[(0, ib + VEL_X)] = 1.0;
        jac.g_u[(0, ia + VEL_X)] = -1.0;
        jac.g_u[(0, ib + ACC_X)] = p.eta;
        Ok(true)
    }
}

/// Passes loads through with a gain (direct feedthrough: one more level in the port graph).
struct Relay {
    gain: f64,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
}

impl Subsystem for Relay {
    fn name(&self) -> &str {
        "relay"
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn outputs(
        &mut self,
        _s: &StateView,
        u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        for (o, i) in y.port(0).iter_mut().zip(u.port(0)) {
            *o = self.gain * i;
        }
        Ok(())
    }
}

#[test]
fn a_coupled_port_graph_linearises_to_the_closed_form_of_the_combined_system() {
    let (m1, c1, k1) = (3.0, 0.2, 5.0);
    let (m2, c2, k2) = (1.5, 0.1, 2.0);
    let p = CouplerParams {
        kc: 4.0,
        k3: 2.5,
        cc: 0.3,
        ks: 1.2,
        mu_a: 0.4,
        nu: 0.25,
        mu_b: 0.6,
        tau: 0.8,
        eta: 0.15,
    };
    let gain = 0.8;
    let (qa0, qb0) = (0.1, 0.45);
    // A decoupled first-order lag from testkit: one real mode at -2 (rad/s).
    let lag = LinearFirstOrder::new(
        "lag",
        DMatrix::from_element(1, 1, -2.0),
        DMatrix::zeros(1, 0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 0),
        vec![1.0],
        "-",
        "-",
    );
    let build = |analytic: bool, lag: Option<LinearFirstOrder>| {
        let mut b = AssemblyBuilder::new();
        b.add(Box::new(Body::new("a", m1, c1, k1, qa0, 0.2)));
        b.add(Box::new(Body::new("b", m2, c2, k2, qb0, -0.1)));
        b.add(Box::new(Coupler::new(p, analytic)));
        b.add(Box::new(Relay {
            gain,
            inputs: vec![PortSpec::loads("in", 1)],
            outputs: vec![PortSpec::loads("out", 1)],
        }));
        if let Some(l) = lag {
            b.add(Box::new(l));
        }
        b.connect("a.motion", "coupler.motion_a")
            .connect("b.motion", "coupler.motion_b")
            .connect("coupler.loads_a", "a.loads")
            .connect("coupler.loads_b", "relay.in")
            .connect("relay.out", "b.loads");
        b.build(
            IntegratorSettings {
                dt: 0.01,
                ..Default::default()
            },
            0.0,
        )
        .unwrap()
    };
    // Closed form at the operating point d0 = qb0 - qa0 (the cubic spring's tangent stiffness).
    let d0 = qb0 - qa0;
    let kd = p.kc + 3.0 * p.k3 * d0 * d0;
    let g = gain;
    let m = DMatrix::from_row_slice(2, 2, &[m1 + p.mu_a, -p.nu, 0.0, m2 + g * p.mu_b]);
    let c = DMatrix::from_row_slice(2, 2, &[c1 + p.cc, -p.cc, -g * p.cc, c2 + g * p.cc]);
    let k = DMatrix::from_row_slice(2, 2, &[k1 + kd, -kd, -g * kd, k2 + g * kd]);
    let r_x = DMatrix::from_row_slice(2, 1, &[-p.ks, g * p.ks]);
    let g_q = DMatrix::zeros(1, 2);
    let g_qd = DMatrix::from_row_slice(1, 2, &[-1.0, 1.0]);
    let g_qdd = DMatrix::from_row_slice(1, 2, &[0.0, p.eta]);
    let g_x = DMatrix::from_element(1, 1, -1.0 / p.tau);
    let a_exact = first_order_matrix(&m, &c, &k, &r_x, &g_q, &g_qd, &g_qdd, &g_x);
    let exact = closed_form_eigenvalues(&a_exact);
    for analytic in [false, true] {
        let mut co = build(analytic, None);
        let model = linearize(&mut co).unwrap();
        let j = &model.jacobians;
        let blocks = [
            ("M", relative_difference(&j.r_qdd, &m)),
            ("C", relative_difference(&j.r_qd, &c)),
            ("K", relative_difference(&j.r_q, &k)),
            ("R_x", relative_difference(&j.r_x, &r_x)),
            ("G_qd", relative_difference(&j.g_qd, &g_qd)),
            ("G_qdd", relative_difference(&j.g_qdd, &g_qdd)),
            ("G_x", relative_difference(&j.g_x, &g_x)),
            ("A", relative_difference(&model.a, &a_exact)),
        ];
        let modes = model.modes().unwrap();
        let eig = worst_eigenvalue_mismatch(&modes, &exact);
        println!(
            "port graph ({}): block differences {blocks:?}; eigenvalues {eig:.2e}",
            if analytic {
                "analytic coupler Jacobians"
            } else {
                "finite differences"
            }
        );
        // measured 3.0e-11 at worst either way (the bodies are differentiated in both); asserted
        // 2e-10; target 1e-8
        let tol = 2e-10;
        for (name, d) in blocks {
            assert!(d < tol, "{name}: {d}");
        }
        assert!(j.g_q.col_iter().all(|c| c.iter().all(|v| v.abs() < 1e-9)));
        // measured 6.7e-12 (differences), 2.0e-12 (analytic); target 1e-8
        assert!(eig < 5e-11, "eigenvalues {eig}");
        for mode in &modes {
            println!(
                "  {:?} f = {:.10} Hz, zeta = {:.10}, label {}, state share {:.3}",
                mode.kind, mode.natural_freq_hz, mode.damping_ratio, mode.label, mode.state_share
            );
        }
        // Linearising does not disturb the integration: the run continues as without it.
        let mut reference = build(analytic, None);
        for _ in 0..50 {
            co.step().unwrap();
            reference.step().unwrap();
        }
        assert_eq!(co.coordinates().0, reference.coordinates().0);
        assert_eq!(co.states(), reference.states());
    }
    // With the decoupled lag: one real mode at -2 rad/s (0.3183 Hz, damping ratio 1), labelled by
    // the lag's state, and the coupled modes unchanged.
    let mut co = build(true, Some(lag));
    let model = linearize(&mut co).unwrap();
    let modes = model.modes().unwrap();
    let real: Vec<&Mode> = modes.iter().filter(|m| m.kind == ModeKind::Real).collect();
    let lag_mode = real
        .iter()
        .find(|m| m.label == "x0")
        .expect("the lag's mode");
    assert!((lag_mode.eigenvalue.re + 2.0).abs() < 1e-12);
    assert!((lag_mode.damping_ratio - 1.0).abs() < 1e-12);
    assert!(lag_mode.state_share > 0.999);
    let mut all = exact.clone();
    all.push(Complex64::new(-2.0, 0.0));
    assert!(worst_eigenvalue_mismatch(&modes, &all) < 5e-11);
    // Oscillatory modes come first, then real ones, each sorted by frequency.
    let kinds: Vec<ModeKind> = modes.iter().map(|m| m.kind).collect();
    let first_real = kinds.iter().position(|k| *k == ModeKind::Real).unwrap();
    assert!(kinds[first_real..].iter().all(|k| *k == ModeKind::Real));
    for w in modes.windows(2) {
        if w[0].kind == w[1].kind {
            assert!(w[0].natural_freq_hz <= w[1].natural_freq_hz);
        }
    }
}

#[test]
fn a_massless_coordinate_is_a_typed_error_not_a_panic() {
    let plant = LinearSecondOrder::new(
        "plant",
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]),
        DMatrix::zeros(2, 2),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
        vec![0.0, 0.0],
        vec![0.0, 0.0],
        false,
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(plant));
    let mut co = b.build(IntegratorSettings::default(), 0.0).unwrap();
    // The coordinator's initialisation already refuses the singular mass matrix.
    let e = linearize(&mut co).unwrap_err();
    println!("{e}");
    assert!(e.to_string().contains("singular"), "{e}");
    // And a singular mass matrix handed in directly is refused by the linear model.
    let plant = LinearSecondOrder::new(
        "plant",
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
        DMatrix::zeros(2, 2),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
        vec![0.0, 0.0],
        vec![0.0, 0.0],
        false,
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(plant));
    let mut co = b.build(IntegratorSettings::default(), 0.0).unwrap();
    let mut j = co.system_jacobians().unwrap();
    j.r_qdd[(1, 1)] = 0.0;
    let e = LinearModel::from_jacobians(j).unwrap_err();
    assert!(e.to_string().contains("plant.q1"), "{e}");
    // An assembly without coordinates or states has nothing to linearise.
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(fwt_sim::testkit::Constant::new(
        "c",
        vec![1.0],
        "-",
    )));
    let mut co = b.build(IntegratorSettings::default(), 0.0).unwrap();
    let e = linearize(&mut co).unwrap_err();
    assert!(e.to_string().contains("nothing to linearise"), "{e}");
    // A bad time is refused before anything is built.
    let case = Case::load(&case_path("free_decay_pitch4.toml"), &[]).unwrap();
    assert!(linearize_case(&case, -1.0).is_err());
    assert!(linearize_case(&case, f64::NAN).is_err());
}

// ---------------------------------------------------------------------------------------------
// (c) The floating platform of the ITI-barge free-decay cases.

/// Reads `rows i j value` of a WAMIT file whose first column (PER) is `per` (`None`: .hst, no PER
/// column), into a 6x6 matrix of nondimensional values.
fn read_wamit(path: &Path, per: Option<f64>) -> Matrix6<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut m = Matrix6::zeros();
    for line in text.lines() {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        let (i, j, value) = match per {
            Some(p) => {
                if v.len() < 4 || v[0] != p {
                    continue;
                }
                (v[1] as usize, v[2] as usize, v[3])
            }
            None => (v[0] as usize, v[1] as usize, v[2]),
        };
        m[(i - 1, j - 1)] = value;
    }
    m
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

const KMOOR: [[f64; 6]; 6] = [
    [15900.0, 0.0, 0.0, 0.0, 205100.0, 0.0],
    [0.0, 15900.0, 0.0, -205200.0, 0.0, 0.0],
    [0.0, 0.0, 24900.0, 0.0, 11400.0, 0.0],
    [0.0, -208000.0, 0.0, 26445800.0, -10800.0, -3100.0],
    [208000.0, 0.0, 0.0, 10700.0, 26443100.0, 0.0],
    [0.0, 0.0, 0.0, -666000.0, 0.0, 24657900.0],
];
const CMOOR: [[f64; 6]; 6] = [
    [33100.0, 0.0, 0.0, 0.0, 231500.0, 0.0],
    [0.0, 33100.0, 0.0, -231600.0, 0.0, 0.0],
    [0.0, 0.0, 1997900.0, 0.0, 5500.0, 0.0],
    [0.0, -232300.0, 0.0, 294004300.0, -1000.0, -94800.0],
    [232300.0, 0.0, 4700.0, 1000.0, 293586500.0, 0.0],
    [0.0, 0.0, 0.0, 11800.0, 0.0, 19846000.0],
];

fn mode_by_label<'a>(modes: &'a [Mode], label: &str) -> &'a Mode {
    modes
        .iter()
        .find(|m| m.kind == ModeKind::Oscillatory && m.label == label)
        .unwrap_or_else(|| panic!("no oscillatory mode labelled {label}"))
}

const DOFS: [&str; 6] = [
    "PtfmSurge",
    "PtfmSway",
    "PtfmHeave",
    "PtfmRoll",
    "PtfmPitch",
    "PtfmYaw",
];

#[test]
fn barge_platform_modes_match_a_direct_eigen_analysis_and_the_measured_free_decays() {
    let (Some(hst), Some(one)) = (
        reference_file("openfast/deck/HydroData/Barge.hst"),
        reference_file("openfast/deck/HydroData/Barge.1"),
    ) else {
        return;
    };
    let (rho, g) = (1025.0, 9.80665);
    let upright = ["initial.pitch=0".to_string(), "initial.heave=0".to_string()];
    // --- independent: M_rb + A_inf, C_hs + K_moor + K_gravity, C_moor ---------------------------
    let case = Case::load(&case_path("free_decay_pitch4.toml"), &upright).unwrap();
    let mass = case.structure.as_ref().unwrap().assemble().unwrap().total;
    // ElastoDyn's summary of the reference run: "Mass Incl. Platform 6148850.074 kg".
    println!("total mass {:.3} kg (ElastoDyn 6148850.074 kg)", mass.mass);
    assert!((mass.mass / 6_148_850.074 - 1.0).abs() < 1e-6);
    let r = mass.center_of_mass;
    let mut m_rb = Matrix6::zeros();
    m_rb.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * mass.mass));
    m_rb.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-skew(&r) * mass.mass));
    m_rb.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(skew(&r) * mass.mass));
    m_rb.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&mass.inertia_about(&Vector3::zeros()));
    let a_inf = read_wamit(&one, Some(0.0)) * rho; // ULEN = 1: rho L^k = rho
    let c_hs = read_wamit(&hst, None) * (rho * g);
    let weight = Vector3::new(0.0, 0.0, -mass.mass * g);
    let mut k_grav = Matrix6::zeros();
    k_grav
        .fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(-skew(&weight) * skew(&r)));
    let k_moor = Matrix6::from_fn(|i, j| KMOOR[i][j]);
    let c_moor = Matrix6::from_fn(|i, j| CMOOR[i][j]);
    let m_tot = m_rb + a_inf;
    let k_tot = c_hs + k_moor + k_grav;
    let undamped: Vec<f64> = {
        let mut w: Vec<f64> = (m_tot.try_inverse().unwrap() * k_tot)
            .complex_eigenvalues()
            .iter()
            .map(|z| z.re.sqrt() / std::f64::consts::TAU)
            .collect();
        w.sort_by(f64::total_cmp);
        w
    };
    println!("direct undamped frequencies (Hz): {undamped:.6?}");
    let to_d = |m: &Matrix6<f64>| DMatrix::from_fn(6, 6, |i, j| m[(i, j)]);
    let empty = DMatrix::zeros(6, 0);
    let a_direct = first_order_matrix(
        &to_d(&m_tot),
        &to_d(&c_moor),
        &to_d(&k_tot),
        &empty,
        &DMatrix::zeros(0, 6),
        &DMatrix::zeros(0, 6),
        &DMatrix::zeros(0, 6),
        &DMatrix::zeros(0, 0),
    );
    let direct = closed_form_eigenvalues(&a_direct);

    // --- the linearisation of the shipped case (convolution memory: none at t = 0) -----------
    // First at an equilibrium: a mooring preload balancing the static loads at the upright pose
    // (buoyancy minus weight 1.1e4 N, and the weight's moment about the reference point from
    // the centre of mass' horizontal offset), so no unbalanced load adds geometric stiffness.
    let w0 = mass.mass * g;
    let preload = [0.0, 0.0, w0 - rho * g * 6000.0, w0 * r.y, -w0 * r.x, 0.0];
    let mut balanced = upright.to_vec();
    balanced.push(format!(
        "mooring.preload=[{}]",
        preload.map(|v| format!("{v:e}")).join(",")
    ));
    let balanced_case = Case::load(&case_path("free_decay_pitch4.toml"), &balanced).unwrap();
    let model = linearize_case(&balanced_case, 0.0).unwrap();
    assert_eq!(model.n_x(), 0);
    let qdd = model
        .jacobians
        .qdd
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let blocks = [
        ("M", relative_difference(model.mass(), &to_d(&m_tot))),
        ("C", relative_difference(model.damping(), &to_d(&c_moor))),
        ("K", relative_difference(model.stiffness(), &to_d(&k_tot))),
    ];
    let modes = model.modes().unwrap();
    let eig = worst_eigenvalue_mismatch(&modes, &direct);
    println!("balanced (|qdd| {qdd:.1e}): matrices vs direct {blocks:?}; eigenvalues {eig:.2e}");
    for (name, d) in blocks {
        // measured M 1.3e-13, C 3.6e-14, K 1.2e-13; asserted 1e-12; target 1e-8
        assert!(d < 1e-12, "{name}: {d}");
    }
    // measured 1.5e-11; asserted 1e-10; target 1e-8
    assert!(eig < 1e-10, "eigenvalues differ by {eig}");
    // The shipped case at t = 0 (OpenFAST's operating point too: no settling) is not quite an
    // equilibrium: the unbalanced 1.1e4 N and 1.4e6 N m add geometric stiffness (yaw-roll
    // 1.1e6 N m/rad, heave-pitch 1.1e4 N/rad) that the direct analysis leaves out.
    let model = linearize_case(&case, 0.0).unwrap();
    let modes = model.modes().unwrap();
    let eig = worst_eigenvalue_mismatch(&modes, &direct);
    println!(
        "shipped case (not balanced): K vs direct {:.2e}; eigenvalues {eig:.2e}",
        relative_difference(model.stiffness(), &to_d(&k_tot))
    );
    // measured 7.9e-5 (the geometric stiffness, not an error); asserted 3e-4
    assert!(eig < 3e-4, "eigenvalues differ by {eig}");
    for dof in DOFS {
        let m = mode_by_label(&modes, dof);
        println!(
            "  {dof:<9} f_n = {:.6} Hz (T_n = {:.3} s), zeta = {:.4}, share {:.4}",
            m.natural_freq_hz,
            1.0 / m.natural_freq_hz,
            m.damping_ratio,
            m.dominant_share
        );
    }
    // OpenFAST's linearisation with the same mooring stiffness and no radiation memory, at the
    // same (unbalanced) operating point (modes_KLIN.csv; flexible tower and blades, no mooring
    // damping): |lambda| / 2 pi from its eigenvalue columns.
    if let Some(klin) = reference_file("openfast/parked_modes/modes_KLIN.csv") {
        let text = std::fs::read_to_string(klin).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
        let (cl, cr, ci) = (
            col("mode_label"),
            col("eig_real_1_per_s"),
            col("eig_imag_rad_per_s"),
        );
        let rows: Vec<Vec<String>> = lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        let openfast = |label: &str| {
            let r = rows
                .iter()
                .find(|r| r[cl].starts_with(label))
                .unwrap_or_else(|| panic!("{label} in modes_KLIN.csv"));
            let (re, im): (f64, f64) = (r[cr].parse().unwrap(), r[ci].parse().unwrap());
            re.hypot(im) / std::f64::consts::TAU
        };
        // measured: surge -0.01 %, yaw -0.01 %, heave +0.00 %, roll +4.39 %, pitch +4.16 %.
        // Targets: 0.1 % where the tower's flexibility does not enter, 6 % for roll and pitch
        // (ElastoDyn's flexible tower lowers them: docs/linearisation.md).
        for (dof, label, tol) in [
            ("PtfmSurge", "platform surge", 0.001),
            ("PtfmYaw", "platform yaw", 0.001),
            ("PtfmHeave", "platform heave", 0.001),
            ("PtfmRoll", "platform roll", 0.06),
            ("PtfmPitch", "platform pitch", 0.06),
        ] {
            let (f, f_of) = (mode_by_label(&modes, dof).natural_freq_hz, openfast(label));
            println!(
                "  {dof:<9} {f:.6} Hz vs OpenFAST KLIN {f_of:.6} Hz: {:+.3} %",
                100.0 * (f / f_of - 1.0)
            );
            assert!((f / f_of - 1.0).abs() < tol, "{dof}: {f} vs {f_of}");
        }
    }

    // --- with the radiation memory as state space: against measured free decays -------------
    let ss_case = Case::load(&case_path("free_decay_pitch4_ss.toml"), &upright).unwrap();
    let ss_model = linearize_case(&ss_case, 0.0).unwrap();
    let ss_modes = ss_model.modes().unwrap();
    let pitch = mode_by_label(&ss_modes, "PtfmPitch");
    let surge = mode_by_label(&ss_modes, "PtfmSurge");
    let heave = mode_by_label(&ss_modes, "PtfmHeave");
    for (dof, m) in [
        ("PtfmSurge", surge),
        ("PtfmHeave", heave),
        ("PtfmPitch", pitch),
    ] {
        println!(
            "  state space: {dof:<9} f_n = {:.6} Hz, damped period {:.3} s, zeta = {:.4}, state share {:.3}",
            m.natural_freq_hz,
            1.0 / m.damped_freq_hz,
            m.damping_ratio,
            m.state_share
        );
    }
    // Pitch: the OpenFAST free decay from 4 deg (convolution memory), measured from its output.
    if let Some(reference) = reference_file("openfast/free_decay_pitch4/free_decay_pitch4.out") {
        let r = fwt_sim::output::read_openfast_out(&reference).unwrap();
        let decay = analyse_free_decay(
            r.channel("Time").unwrap(),
            r.channel("PtfmPitch").unwrap(),
            Window::new(0.0, 200.0),
            0.05,
        )
        .unwrap();
        let period = 1.0 / pitch.damped_freq_hz;
        let e = period / decay.damped_period - 1.0;
        println!(
            "  pitch damped period: linear {period:.4} s vs OpenFAST free decay {:.4} s ({:+.3} %); zeta {:.4} vs {:.4}",
            decay.damped_period,
            100.0 * e,
            pitch.damping_ratio,
            decay.damping_ratio
        );
        // measured +0.036 % and zeta 0.0558 vs 0.0561; targets 0.15 % and 0.002
        assert!(e.abs() < 0.0015, "pitch period {e}");
        assert!((pitch.damping_ratio - decay.damping_ratio).abs() < 0.002);
    }
    // Surge: a free decay of this simulator's convolution model from 5 m (800 s).
    let surge_case = Case::load(
        &case_path("free_decay_pitch4.toml"),
        &[
            "initial.pitch=0".into(),
            "initial.heave=0".into(),
            "initial.surge=5".into(),
            "simulation.duration=800".into(),
            "simulation.output_dt=0.5".into(),
        ],
    )
    .unwrap();
    let mut sink = MemorySink::default();
    run_with_sink(&surge_case, &mut sink, false).unwrap();
    let decay = analyse_free_decay(
        &sink.time,
        &sink.channel("PtfmSurge").unwrap(),
        Window::new(0.0, 800.0),
        0.05,
    )
    .unwrap();
    let period = 1.0 / surge.damped_freq_hz;
    let e = period / decay.damped_period - 1.0;
    println!(
        "  surge damped period: linear {period:.3} s vs time-domain free decay {:.3} s ({:+.3} %); zeta {:.4} vs {:.4} ({} extrema)",
        decay.damped_period,
        100.0 * e,
        surge.damping_ratio,
        decay.damping_ratio,
        decay.extrema.len()
    );
    // measured +0.061 % and zeta 0.0452 vs 0.0468; targets 0.25 % and 0.005
    assert!(e.abs() < 0.0025, "surge period {e}");
    assert!((surge.damping_ratio - decay.damping_ratio).abs() < 0.005);
}

// ---------------------------------------------------------------------------------------------
// The command.

#[test]
fn modes_command_writes_the_csv_and_the_mode_shape_pngs() {
    let out = std::env::temp_dir().join(format!("fwt_modes_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("modes")
        .arg(case_path("free_decay_pitch4.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--set", "initial.pitch=0", "--set", "initial.heave=0"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&status.stderr));
    assert!(status.status.success());
    let csv = std::fs::read_to_string(out.join("free_decay_pitch4_modes.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for column in ["mode", "natural_freq_Hz", "damping_ratio", "mode_label"] {
        assert!(header.contains(&column), "column {column} in {header:?}");
    }
    assert!(header.contains(&"share_PtfmPitch"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    let label = header.iter().position(|c| *c == "mode_label").unwrap();
    let freq = header.iter().position(|c| *c == "natural_freq_Hz").unwrap();
    let mut labels: Vec<&str> = rows.iter().map(|r| r[label]).collect();
    labels.sort();
    let mut expected = DOFS.to_vec();
    expected.sort();
    assert_eq!(labels, expected);
    let f: Vec<f64> = rows.iter().map(|r| r[freq].parse().unwrap()).collect();
    assert!(f.windows(2).all(|w| w[0] <= w[1]));
    for k in 1..=6 {
        let png = std::fs::read(out.join(format!("free_decay_pitch4_mode_{k:02}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
    // --time: integrates first (the default case, from 4 deg), then linearises there.
    let status = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("modes")
        .arg(case_path("free_decay_pitch4.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--time", "1.0", "--plots", "0"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    println!("{stdout}");
    assert!(status.status.success());
    assert!(stdout.contains("linearised at t = 1.0000 s"), "{stdout}");
    // A bad time is an error message, not a panic.
    let status = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("modes")
        .arg(case_path("free_decay_pitch4.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--time=-3"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&status.stderr);
    assert!(!status.status.success());
    assert!(stderr.contains("linearisation time -3 s"), "{stderr}");
    let _ = std::fs::remove_dir_all(&out);
}
