//! The freely rolling section (thesis Eq. 4.42-4.44) with the model variants of thesis Table 4.2,
//! a fixed-step simulator for studies, and the [`RollingBody`] subsystem for `fwt-sim`.
//!
//! ```text
//! (Iv + λ∞(θ)) θ̈ = Fb(θ) − Fr + M(t)
//! Fr = ∫₀ᵗ k(t − τ; θ(t)) θ̇(τ) dτ                  (convolution variants, Eq. 4.43)
//! ẋ = A(θ) x + B(θ) θ̇,  Fr = C(θ) x               (state-space variants, Eq. 4.44)
//! ```
//!
//! | variant | λ∞, Fb | radiation |
//! |---|---|---|
//! | `linear_conv` | λ∞(0), −K55(0) θ | k(t; 0) |
//! | `linear_ss` | λ∞(0), −K55(0) θ | `[A, B, C](0)` |
//! | `partly_nonlinear_conv` | λ∞(θ), Fb(θ) | k(t; 0) |
//! | `nonlinear_conv` | λ∞(θ), Fb(θ) | k(t; θ) interpolated (basis-free benchmark) |
//! | `lpv_balanced` | λ∞(θ), Fb(θ) | `[A, B, C](θ)` on coherent balanced bases |
//! | `lpv_raw` | λ∞(θ), Fb(θ) | `[A, B, C](θ)` on the raw identified bases |
//! | `lpv_raw_jordan` | λ∞(θ), Fb(θ) | `[A, B, C](θ)` on the raw models in real Jordan form ([`GridModels::raw_real_jordan`]): incoherent, thesis 4.2.2.1 / Fig. 4.26 |
//! | `lpv_balanced_uncorrected` | λ∞(θ), Fb(θ) | `[A, B, C](θ)` balanced, without basis correction |
//! | `lpv_physical` | λ∞(θ), Fb(θ) | gray box: `[A_opt, B_opt, C_opt](θ)` of [`crate::physical`], one T for all poses |
//!
//! λ∞, Fb, k and [A, B, C] are interpolated linearly in θ between grid nodes ([`crate::grid`]);
//! λ∞ and Fb on the wider grid of [`crate::models::GridModels::statics_wide`] when the file has
//! one (they need no basis coherence), k and [A, B, C] on the grid of the kept models.

use crate::error::{LpvError, Result};
use crate::grid::{Grid, Interpolator, OutOfGrid};
use crate::local::MatrixTriple;
use crate::models::GridModels;
use fwt_core::{
    ChannelSpec, DynamicsOut, PortKind, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Model variants of thesis Table 4.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    LinearConv,
    LinearSs,
    PartlyNonlinearConv,
    NonlinearConv,
    LpvBalanced,
    LpvRaw,
    /// The raw identified models in the real Jordan form of `fwt_ident::modal::real_jordan`
    /// (the basis the identification's post-processing hands out), transformed when the model
    /// is built ([`GridModels::raw_real_jordan`]): the incoherent bases of thesis 4.2.2.1,
    /// Fig. 4.26 (a complex pair's 2x2 block turns by the arbitrary eigenvector phase from node
    /// to node), kept to show the pitfall.
    LpvRawJordan,
    /// Beyond Table 4.2: the balanced realisations without the basis correction.
    LpvBalancedUncorrected,
    /// The gray box (thesis 4.3.2.3): physical-basis models in their optimised form, built
    /// by [`RollModel::physical`] from a [`crate::physical::PhysicalFamily`]. Not in
    /// [`Variant::ALL`] (those build from the black-box grid models alone).
    LpvPhysical,
}

impl Variant {
    pub const ALL: [Variant; 8] = [
        Variant::LinearConv,
        Variant::LinearSs,
        Variant::PartlyNonlinearConv,
        Variant::NonlinearConv,
        Variant::LpvBalanced,
        Variant::LpvRaw,
        Variant::LpvRawJordan,
        Variant::LpvBalancedUncorrected,
    ];
    /// The case-file name.
    pub fn name(self) -> &'static str {
        match self {
            Variant::LinearConv => "linear_conv",
            Variant::LinearSs => "linear_ss",
            Variant::PartlyNonlinearConv => "partly_nonlinear_conv",
            Variant::NonlinearConv => "nonlinear_conv",
            Variant::LpvBalanced => "lpv_balanced",
            Variant::LpvRaw => "lpv_raw",
            Variant::LpvRawJordan => "lpv_raw_jordan",
            Variant::LpvBalancedUncorrected => "lpv_balanced_uncorrected",
            Variant::LpvPhysical => "lpv_physical",
        }
    }
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .chain([Variant::LpvPhysical])
            .find(|v| v.name() == s)
    }
    fn pose_dependent_statics(self) -> bool {
        !matches!(self, Variant::LinearConv | Variant::LinearSs)
    }
    fn is_state_space(self) -> bool {
        matches!(
            self,
            Variant::LinearSs
                | Variant::LpvBalanced
                | Variant::LpvRaw
                | Variant::LpvRawJordan
                | Variant::LpvBalancedUncorrected
                | Variant::LpvPhysical
        )
    }
}

/// The equations of one variant, ready to evaluate.
#[derive(Clone, Debug)]
pub struct RollModel {
    pub variant: Variant,
    pub inertia: f64,
    /// Convolution step (s): the history must be sampled at this step.
    pub dt: f64,
    interp: Interpolator,
    /// λ∞, Fb, K55 may live on a wider grid than the radiation models.
    statics_interp: Interpolator,
    statics_weights: Vec<(usize, f64)>,
    statics_theta: f64,
    /// [λ∞, Fb, K55] at θ = 0 for the linear variants.
    linear_statics: [f64; 3],
    /// Per node [λ∞, Fb, K55].
    statics: Vec<Vec<f64>>,
    /// Per node flat [A (row-major), B, C] (empty for convolution variants).
    ss: Vec<Vec<f64>>,
    /// Per node k(j dt), j = 0..kernel_len.
    kernels: Vec<Vec<f64>>,
    reference: usize,
    n: usize,
    buf_ss: Vec<f64>,
    buf_kernel: Vec<f64>,
    /// Interpolation weights of the last θ evaluated (θ repeats within a step).
    weights: Vec<(usize, f64)>,
    weights_theta: f64,
}

impl RollModel {
    /// Builds a variant from grid models; `dt` is the convolution step and `kernel_duration`
    /// the memory (s).
    pub fn new(
        models: &GridModels,
        variant: Variant,
        policy: OutOfGrid,
        dt: f64,
        kernel_duration: f64,
    ) -> Result<Self> {
        if !(dt > 0.0) || !(kernel_duration > dt) {
            return Err(LpvError::InvalidInput(format!(
                "need 0 < dt ({dt}) < kernel duration ({kernel_duration})"
            )));
        }
        let grid = Grid::new(vec![models.pitches.clone()])?;
        let reference = models.reference();
        let (statics_grid, statics): (Vec<f64>, Vec<Vec<f64>>) = match &models.statics_wide {
            Some(w) if w.pitches.len() == w.values.len() => (
                w.pitches.clone(),
                w.values.iter().map(|v| v.to_vec()).collect(),
            ),
            Some(_) => {
                return Err(LpvError::InvalidInput(
                    "wide statics: pitches and values differ in number".into(),
                ));
            }
            None => (
                models.pitches.clone(),
                models
                    .locals
                    .iter()
                    .map(|l| vec![l.lambda_inf, l.buoyancy_moment, l.stiffness])
                    .collect(),
            ),
        };
        let r = &models.locals[reference];
        let linear_statics = [r.lambda_inf, r.buoyancy_moment, r.stiffness];
        let ss: Vec<Vec<f64>> = match variant {
            Variant::LpvBalanced => models.balanced.iter().map(|m| m.flat()).collect(),
            Variant::LpvRaw => models.locals.iter().map(|l| l.raw.flat()).collect(),
            Variant::LpvRawJordan => models
                .raw_real_jordan()?
                .iter()
                .map(|(m, _)| MatrixTriple::from_model(m).flat())
                .collect(),
            Variant::LpvBalancedUncorrected => {
                if models.balanced_uncorrected.len() != models.locals.len() {
                    return Err(LpvError::InvalidInput(
                        "the model file has no uncorrected balanced models".into(),
                    ));
                }
                models
                    .balanced_uncorrected
                    .iter()
                    .map(|m| m.flat())
                    .collect()
            }
            Variant::LpvPhysical => {
                return Err(LpvError::InvalidInput(
                    "lpv_physical needs the gray-box models: use RollModel::physical".into(),
                ));
            }
            // The linear model needs no basis coherence: the model at θ = 0 as identified.
            Variant::LinearSs => models
                .locals
                .iter()
                .map(|_| models.locals[reference].raw.flat())
                .collect(),
            _ => Vec::new(),
        };
        let n = models.locals[reference].raw.b.len();
        // A hand-edited or truncated file must not be blended with mismatched lengths.
        if let Some(bad) = ss.iter().position(|v| v.len() != n * n + 2 * n) {
            return Err(LpvError::Dimension(format!(
                "state-space model at pitch {:.2} deg has {} numbers, {} expected for {n} states",
                models.pitches[bad].to_degrees(),
                ss[bad].len(),
                n * n + 2 * n
            )));
        }
        if let Some(bad) = models.locals.iter().position(|l| {
            l.omegas.is_empty()
                || l.omegas.len() != l.damping.len()
                || l.omegas.len() != l.added_mass.len()
        }) {
            return Err(LpvError::Dimension(format!(
                "frequency data at pitch {:.2} deg: {} frequencies, {} damping and {} added-mass values",
                models.pitches[bad].to_degrees(),
                models.locals[bad].omegas.len(),
                models.locals[bad].damping.len(),
                models.locals[bad].added_mass.len()
            )));
        }
        let count = (kernel_duration / dt).round() as usize + 1;
        let kernels = match variant {
            Variant::NonlinearConv => models
                .locals
                .iter()
                .map(|l| l.impulse_response(dt, count))
                .collect(),
            Variant::LinearConv | Variant::PartlyNonlinearConv => {
                vec![models.locals[reference].impulse_response(dt, count)]
            }
            _ => Vec::new(),
        };
        Ok(Self {
            variant,
            inertia: models.spec.inertia,
            dt,
            interp: Interpolator::new(grid, policy),
            statics_interp: Interpolator::new(Grid::new(vec![statics_grid])?, policy),
            statics_weights: Vec::with_capacity(2),
            statics_theta: f64::NAN,
            linear_statics,
            statics,
            ss,
            kernels,
            reference,
            n: if variant.is_state_space() { n } else { 0 },
            buf_ss: vec![0.0; n * n + 2 * n],
            buf_kernel: vec![0.0; count],
            weights: Vec::with_capacity(2),
            weights_theta: f64::NAN,
        })
    }

    /// The gray-box variant [`Variant::LpvPhysical`]: λ∞ and Fb from the black-box grid
    /// `models` (as every pose-dependent variant), the radiation `[A_opt, B_opt, C_opt](θ)`
    /// interpolated on the kept nodes of `family` (clamped or refused outside them, `policy`).
    pub fn physical(
        models: &GridModels,
        family: &crate::physical::PhysicalFamily,
        policy: OutOfGrid,
        dt: f64,
        kernel_duration: f64,
    ) -> Result<Self> {
        let mut m = Self::new(models, Variant::LpvBalanced, policy, dt, kernel_duration)?;
        let n = family.n_states();
        let ss: Vec<Vec<f64>> = family.optimised.iter().map(|t| t.flat()).collect();
        if family.pitches.len() != ss.len() || ss.iter().any(|v| v.len() != n * n + 2 * n) {
            return Err(LpvError::Dimension(format!(
                "gray-box family of {n} states: {} pitches, {} models of the wrong size",
                family.pitches.len(),
                ss.iter().filter(|v| v.len() != n * n + 2 * n).count()
            )));
        }
        m.variant = Variant::LpvPhysical;
        m.interp = Interpolator::new(Grid::new(vec![family.pitches.clone()])?, policy);
        m.ss = ss;
        m.n = n;
        m.buf_ss = vec![0.0; n * n + 2 * n];
        m.weights.clear();
        m.weights_theta = f64::NAN;
        Ok(m)
    }

    /// Number of radiation states (0 for convolution variants).
    pub fn n_states(&self) -> usize {
        self.n
    }
    /// Samples of convolution history needed (0 for state-space variants).
    pub fn memory_len(&self) -> usize {
        if self.variant.is_state_space() {
            0
        } else {
            self.buf_kernel.len()
        }
    }
    /// How many evaluations were clamped at the grid boundary.
    pub fn clamped_count(&self) -> usize {
        self.interp.clamped_count() + self.statics_interp.clamped_count()
    }

    fn update_weights(&mut self, theta: f64) -> Result<()> {
        if theta != self.weights_theta {
            self.interp.weights_into(&[theta], &mut self.weights)?;
            self.weights_theta = theta;
        }
        Ok(())
    }

    /// (Iv + λ∞, Fb) at θ.
    pub fn inertia_and_buoyancy(&mut self, theta: f64) -> Result<(f64, f64)> {
        if self.variant.pose_dependent_statics() {
            let mut v = [0.0; 3];
            if theta != self.statics_theta {
                self.statics_interp
                    .weights_into(&[theta], &mut self.statics_weights)?;
                self.statics_theta = theta;
            }
            Interpolator::blend_weighted(&self.statics_weights, &self.statics, &mut v);
            Ok((self.inertia + v[0], v[1]))
        } else {
            let s = &self.linear_statics;
            Ok((self.inertia + s[0], s[1] - s[2] * theta))
        }
    }

    /// Radiation moment Fr and, for state-space variants, ẋ. `history` holds past θ̇ at steps
    /// of `dt`, newest first, without the current value `theta_dot`.
    pub fn radiation(
        &mut self,
        theta: f64,
        theta_dot: f64,
        x: &[f64],
        history: &VecDeque<f64>,
        xdot: &mut [f64],
    ) -> Result<f64> {
        if self.variant.is_state_space() {
            let n = self.n;
            if self.variant == Variant::LinearSs {
                self.buf_ss.copy_from_slice(&self.ss[self.reference]);
            } else {
                self.update_weights(theta)?;
                Interpolator::blend_weighted(&self.weights, &self.ss, &mut self.buf_ss);
            }
            let (a, rest) = self.buf_ss.split_at(n * n);
            let (b, c) = rest.split_at(n);
            let mut fr = 0.0;
            for i in 0..n {
                xdot[i] = b[i] * theta_dot + (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>();
                fr += c[i] * x[i];
            }
            Ok(fr)
        } else {
            let kernel: &[f64] = if self.variant == Variant::NonlinearConv {
                self.update_weights(theta)?;
                Interpolator::blend_weighted(&self.weights, &self.kernels, &mut self.buf_kernel);
                &self.buf_kernel
            } else {
                &self.kernels[0]
            };
            // Trapezoid over [0, t]: the current sample and the oldest one weigh half.
            let m = kernel.len().min(history.len() + 1);
            let mut sum = 0.5 * kernel[0] * theta_dot;
            for (j, v) in history.iter().take(m - 1).enumerate() {
                let w = if j + 2 == m && m == history.len() + 1 {
                    0.5
                } else {
                    1.0
                };
                sum += w * kernel[j + 1] * v;
            }
            Ok(sum * self.dt)
        }
    }
}

/// A simulated time history.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    pub time: Vec<f64>,
    /// θ (rad).
    pub pitch: Vec<f64>,
}

/// A running fixed-step simulation (Heun's method, second order, at the model's step) that can
/// be continued with a different external moment, as the frequency sweep needs.
pub struct Simulator {
    pub model: RollModel,
    /// Time (s), θ (rad), θ̇ (rad/s).
    pub t: f64,
    pub theta: f64,
    pub theta_dot: f64,
    x: Vec<f64>,
    history: VecDeque<f64>,
    buf: [Vec<f64>; 3],
}

impl Simulator {
    /// At rest at `theta0` (rad), t = 0.
    pub fn new(model: RollModel, theta0: f64) -> Self {
        let n = model.n_states();
        Self {
            history: VecDeque::with_capacity(model.memory_len() + 1),
            model,
            t: 0.0,
            theta: theta0,
            theta_dot: 0.0,
            x: vec![0.0; n],
            buf: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        }
    }

    fn accel(
        &mut self,
        t: f64,
        th: f64,
        om: f64,
        which: usize,
        moment: &dyn Fn(f64) -> f64,
    ) -> Result<f64> {
        let mut xd = std::mem::take(&mut self.buf[which]);
        let x = if which == 0 { &self.x } else { &self.buf[2] };
        let fr = self.model.radiation(th, om, x, &self.history, &mut xd);
        self.buf[which] = xd;
        let (mass, fb) = self.model.inertia_and_buoyancy(th)?;
        Ok((fb - fr? + moment(t)) / mass)
    }

    /// One step of `model.dt` under the moment `moment(t)` (N m/m).
    pub fn step(&mut self, moment: &dyn Fn(f64) -> f64) -> Result<()> {
        let dt = self.model.dt;
        let (t, th, om) = (self.t, self.theta, self.theta_dot);
        let a0 = self.accel(t, th, om, 0, moment)?;
        let (thp, omp) = (th + dt * om, om + dt * a0);
        for i in 0..self.x.len() {
            self.buf[2][i] = self.x[i] + dt * self.buf[0][i];
        }
        let a1 = self.accel(t + dt, thp, omp, 1, moment)?;
        self.theta = th + 0.5 * dt * (om + omp);
        self.theta_dot = om + 0.5 * dt * (a0 + a1);
        for i in 0..self.x.len() {
            self.x[i] += 0.5 * dt * (self.buf[0][i] + self.buf[1][i]);
        }
        if self.model.memory_len() > 0 {
            self.history.push_front(om);
            self.history.truncate(self.model.memory_len());
        }
        self.t = t + dt;
        if !self.theta.is_finite() {
            return Err(LpvError::Numerical(format!(
                "{} diverged at t = {:.2} s",
                self.model.variant.name(),
                t
            )));
        }
        Ok(())
    }

    /// The radiation moment Fr (N m/m) at the current time and state, as the next step
    /// evaluates it first (convolution over the stored θ̇ history, or C(θ) x).
    pub fn radiation_moment(&mut self) -> Result<f64> {
        let mut xd = std::mem::take(&mut self.buf[1]);
        let fr = self
            .model
            .radiation(self.theta, self.theta_dot, &self.x, &self.history, &mut xd);
        self.buf[1] = xd;
        fr
    }
}

/// Integrates the variant from rest at `theta0` (rad) for `duration` s under the external
/// moment `moment(t)` (N m/m); see [`Simulator`].
pub fn simulate(
    model: RollModel,
    theta0: f64,
    duration: f64,
    moment: &dyn Fn(f64) -> f64,
) -> Result<Trajectory> {
    let steps = (duration / model.dt).round() as usize;
    let mut sim = Simulator::new(model, theta0);
    let mut out = Trajectory {
        time: vec![0.0],
        pitch: vec![theta0],
    };
    for _ in 0..steps {
        sim.step(moment)?;
        out.time.push(sim.t);
        out.pitch.push(sim.theta);
    }
    Ok(out)
}

/// The rolling section as a `fwt_core::Subsystem`: coordinate `PtfmPitch` (rad), the radiation
/// states of state-space variants, output port `pitch` (rad), channel `PtfmPitch` (deg).
/// Self-contained (no inputs): the convolution memory is committed in `end_step`.
pub struct RollingBody {
    model: RollModel,
    theta0: f64,
    history: VecDeque<f64>,
    step: f64,
    coords: Vec<VariableSpec>,
    states: Vec<VariableSpec>,
    outputs: Vec<PortSpec>,
    channels: Vec<ChannelSpec>,
}

impl RollingBody {
    /// Released from rest at `theta0` (rad).
    pub fn new(model: RollModel, theta0: f64) -> Self {
        let n = model.n_states();
        let states = (0..n)
            .map(|i| VariableSpec::new(format!("radiation_x{i}"), "-", 1e-2, 1e-1))
            .collect();
        Self {
            step: model.dt,
            history: VecDeque::with_capacity(model.memory_len() + 1),
            coords: vec![VariableSpec::new("PtfmPitch", "rad", 0.1, 1e3)],
            states,
            outputs: vec![
                PortSpec::new("pitch", PortKind::Scalar, "rad")
                    .nominal(0.1)
                    .describe("roll/pitch angle of the section"),
            ],
            channels: vec![ChannelSpec::new("PtfmPitch", "deg")],
            model,
            theta0,
        }
    }
    fn fail(e: LpvError) -> SubsystemError {
        SubsystemError::Failed(e.to_string())
    }
}

impl Subsystem for RollingBody {
    fn name(&self) -> &str {
        "body2d"
    }
    fn input_ports(&self) -> &[PortSpec] {
        &[]
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn coordinates(&self) -> &[VariableSpec] {
        &self.coords
    }
    fn states(&self) -> &[VariableSpec] {
        &self.states
    }
    fn initial_conditions(&self, q: &mut [f64], qd: &mut [f64], _x: &mut [f64]) {
        q[0] = self.theta0;
        qd[0] = 0.0;
    }
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        false
    }
    /// The convolution memory is sampled at the nominal step.
    fn allows_shorter_steps(&self) -> bool {
        self.model.memory_len() == 0
    }
    fn begin_step(&mut self, _t_next: f64, h: f64) -> std::result::Result<(), SubsystemError> {
        if self.model.memory_len() > 0 && (h - self.step).abs() > 1e-9 * self.step {
            return Err(SubsystemError::Failed(format!(
                "convolution memory sampled at {} s but the step is {h} s",
                self.step
            )));
        }
        Ok(())
    }
    fn outputs(
        &mut self,
        s: &StateView,
        _u: PortValues,
        mut y: PortValuesMut,
    ) -> std::result::Result<(), SubsystemError> {
        y.port(0)[0] = s.q[0];
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        _u: PortValues,
        out: DynamicsOut,
    ) -> std::result::Result<(), SubsystemError> {
        let fr = self
            .model
            .radiation(s.q[0], s.qd[0], s.x, &self.history, out.xdot)
            .map_err(Self::fail)?;
        let (mass, fb) = self
            .model
            .inertia_and_buoyancy(s.q[0])
            .map_err(Self::fail)?;
        out.residual[0] = mass * s.qdd[0] - fb + fr;
        Ok(())
    }
    /// The velocity history of the convolution (the interpolation caches are keyed by θ).
    fn save_state(&self) -> std::result::Result<Vec<u8>, SubsystemError> {
        fwt_core::checkpoint::encode(&self.history)
    }
    fn restore_state(&mut self, bytes: &[u8]) -> std::result::Result<(), SubsystemError> {
        let history: VecDeque<f64> = fwt_core::checkpoint::decode(bytes, "body2d")?;
        if history.len() > self.model.memory_len().max(1) {
            return Err(SubsystemError::Failed(format!(
                "body2d: the checkpointed history has {} samples, this model keeps {}",
                history.len(),
                self.model.memory_len()
            )));
        }
        self.history = history;
        Ok(())
    }
    fn end_step(
        &mut self,
        s: &StateView,
        _u: PortValues,
    ) -> std::result::Result<(), SubsystemError> {
        if self.model.memory_len() > 0 {
            // The coordinator calls this after each converged step; the rest state at t = 0
            // contributes θ̇ = 0, so it needs no entry.
            if self.history.is_empty() {
                self.history.push_front(0.0);
            }
            self.history.push_front(s.qd[0]);
            self.history.truncate(self.model.memory_len());
        }
        Ok(())
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, s: &StateView, _u: PortValues, v: &mut [f64]) {
        v[0] = s.q[0].to_degrees();
    }
}
