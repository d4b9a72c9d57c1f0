//! Coordinator capabilities that coupling needs: discrete updates with zero-order hold in a loop
//! with a known answer, acceptance of a Newton step only when the residual fell, retry of a failed
//! step with shorter substeps.

use fwt_coordinator::{AssemblyBuilder, FirstOrderScheme, IntegratorSettings, StepError};
use fwt_core::{
    DynamicsOut, Jacobians, PortKind, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};

/// A sampled proportional controller `u_k = -K y(t_k)`, held between samples.
struct SampledGain {
    gain: f64,
    period: f64,
    held: f64,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
}

impl Subsystem for SampledGain {
    fn name(&self) -> &str {
        "controller"
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn feedthrough(&self, _o: usize, _i: usize) -> bool {
        false
    }
    fn sample_period(&self) -> Option<f64> {
        Some(self.period)
    }
    fn outputs(
        &mut self,
        _s: &StateView,
        _u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        y.port(0)[0] = self.held;
        Ok(())
    }
    fn update_discrete(&mut self, _t: f64, u: PortValues) -> Result<(), SubsystemError> {
        self.held = -self.gain * u.port(0)[0];
        Ok(())
    }
}

fn sampled_loop(dt: f64, period: f64) -> fwt_coordinator::Coordinator {
    let mut b = AssemblyBuilder::new();
    // x' = -a x + b u, y = x
    b.add(Box::new(fwt_coordinator::testkit::LinearFirstOrder::new(
        "plant",
        nalgebra::DMatrix::from_element(1, 1, -0.7),
        nalgebra::DMatrix::from_element(1, 1, 2.0),
        nalgebra::DMatrix::from_element(1, 1, 1.0),
        nalgebra::DMatrix::zeros(1, 1),
        vec![1.0],
        "-",
        "-",
    )));
    b.add(Box::new(SampledGain {
        gain: 0.4,
        period,
        held: 0.0,
        inputs: vec![PortSpec::new("y", PortKind::Vector(1), "-")],
        outputs: vec![PortSpec::new("u", PortKind::Vector(1), "-")],
    }));
    b.connect("plant.y", "controller.y");
    b.connect("controller.u", "plant.u");
    b.build(
        IntegratorSettings {
            dt,
            tolerance: 1e-12,
            first_order: FirstOrderScheme::Bdf2,
            ..Default::default()
        },
        0.0,
    )
    .unwrap()
}

#[test]
fn sampled_controller_with_zero_order_hold_follows_the_exact_discrete_recursion() {
    // Between samples u is constant, so x(t_{k+1}) = e^{-aT} x_k + (b/a)(1 - e^{-aT}) u_k with
    // u_k = -K x_k: x_k = rho^k x_0, rho = e^{-aT} - (b K / a)(1 - e^{-aT}). The integrator's error
    // must vanish at second order in dt (BDF2 with a backward-Euler start, restarted at no sample).
    let (a, b, k, period): (f64, f64, f64, f64) = (0.7, 2.0, 0.4, 0.5);
    let decay = (-a * period).exp();
    let rho = decay - b * k / a * (1.0 - decay);
    let samples: i32 = 8;
    let mut errors = Vec::new();
    for steps_per_sample in [10usize, 20, 40, 80] {
        let dt = period / steps_per_sample as f64;
        let mut c = sampled_loop(dt, period);
        c.initialize().unwrap();
        let mut worst: f64 = 0.0;
        for s in 1..=samples {
            for _ in 0..steps_per_sample {
                c.step().unwrap();
            }
            let x = c.states()[0];
            worst = worst.max((x - rho.powi(s)).abs());
        }
        errors.push(worst);
    }
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("ZOH loop: errors {errors:?}, observed orders {orders:?}");
    for o in &orders {
        assert!((o - 2.0).abs() < 0.15, "order {o}");
    }
    // Measured 1.84e-5 at 80 steps per sample (and order 2.00-2.02). Before the restart at
    // sample instants (Coordinator::restart_after_jump) the same loop converged at order 1.00.
    assert!(errors[3] < 5e-5);
}

/// `x' = -k x^3`: stiff and nonlinear for large `k x^2 h`, so Newton needs more iterations than
/// allowed on long steps, fewer on short ones.
struct Cubic {
    k: f64,
    states: Vec<VariableSpec>,
    outputs: Vec<PortSpec>,
    /// Scale of the analytic Jacobian it reports (1 = correct).
    jacobian_scale: f64,
}

impl Subsystem for Cubic {
    fn name(&self) -> &str {
        "cubic"
    }
    fn input_ports(&self) -> &[PortSpec] {
        &[]
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn states(&self) -> &[VariableSpec] {
        &self.states
    }
    fn initial_conditions(&self, _q: &mut [f64], _qd: &mut [f64], x: &mut [f64]) {
        x[0] = 1.0;
    }
    fn outputs(
        &mut self,
        s: &StateView,
        _u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        y.port(0)[0] = s.x[0];
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        _u: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        out.xdot[0] = -self.k * s.x[0].powi(3);
        Ok(())
    }
    fn jacobians(
        &mut self,
        s: &StateView,
        _u: PortValues,
        jac: &mut Jacobians,
    ) -> Result<bool, SubsystemError> {
        jac.g_x[(0, 0)] = -3.0 * self.k * s.x[0].powi(2) * self.jacobian_scale;
        jac.y_x[(0, 0)] = 1.0;
        Ok(true)
    }
}

fn cubic(
    k: f64,
    jacobian_scale: f64,
    settings: IntegratorSettings,
) -> fwt_coordinator::Coordinator {
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(Cubic {
        k,
        states: vec![VariableSpec::new("x", "-", 1.0, 1.0)],
        outputs: vec![PortSpec::new("y", PortKind::Scalar, "-")],
        jacobian_scale,
    }));
    b.build(settings, 0.0).unwrap()
}

#[test]
fn a_failed_step_is_retried_with_shorter_substeps_and_the_run_goes_on() {
    let settings = |halvings| IntegratorSettings {
        dt: 0.1,
        tolerance: 1e-10,
        max_iterations: 6,
        max_step_halvings: halvings,
        ..Default::default()
    };
    // Without retries the first step fails, naming the time and the state.
    let mut c = cubic(200.0, 1.0, settings(0));
    let e = c.step().unwrap_err();
    assert!(matches!(e, StepError::NotConverged { .. }), "{e}");
    assert!(
        e.to_string().contains("t = 0.1000 s") && e.to_string().contains("cubic.x"),
        "{e}"
    );
    // With retries the run reaches 2 s; the early steps needed substeps, the late ones not.
    let mut c = cubic(200.0, 1.0, settings(8));
    for _ in 0..20 {
        c.step().unwrap();
    }
    let retried = c.retries().to_vec();
    println!("retried steps: {retried:?}; {:?}", c.stats());
    assert!(!retried.is_empty() && retried[0].0 == 0.0 && retried[0].1 > 2);
    assert!(retried.iter().all(|r| r.0 < 1.0), "{retried:?}");
    assert!((c.time() - 2.0).abs() < 1e-12);
    // x(t) = 1 / sqrt(1 + 2 k t); backward-Euler substeps and long BDF2 steps on a stiff decay:
    // measured 1.1 % at t = 2 s.
    let exact = 1.0 / (1.0 + 2.0 * 200.0 * 2.0f64).sqrt();
    let x = c.states()[0];
    println!("x(2) = {x:.6e}, exact {exact:.6e}");
    assert!((x / exact - 1.0).abs() < 0.03, "{x} vs {exact}");
}

#[test]
fn a_tiny_update_with_a_growing_residual_is_not_accepted_as_convergence() {
    // A Jacobian reported 1e8 times too large and of the wrong sign makes every update tiny and
    // wrong-way: the residual grows. The step must fail (naming the state), not pass silently.
    let settings = IntegratorSettings {
        dt: 0.01,
        tolerance: 1e-6,
        max_iterations: 10,
        max_step_halvings: 0,
        ..Default::default()
    };
    let mut c = cubic(1.0, -1e8, settings.clone());
    let e = c.step().unwrap_err();
    assert!(matches!(e, StepError::NotConverged { .. }), "{e}");
    // With the correct Jacobian the same step converges.
    let mut c = cubic(1.0, 1.0, settings);
    c.step().unwrap();
    assert!((c.states()[0] - 1.0).abs() < 0.02);
}
