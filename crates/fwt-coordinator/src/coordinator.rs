//! The coordinator: wires subsystems port to port and integrates the coupled system implicitly.
//!
//! # Equations (all balanced at `t_{n+1}`)
//!
//! Unknowns of a step: the accelerations `q''_{n+1}` of all second-order coordinates and the
//! first-order states `x_{n+1}`. Given them, the coordinates follow from the generalized-alpha
//! scheme in the form of Arnold & Bruls (2007), where `a` is an acceleration-like variable:
//!
//! ```text
//!   (1 - am) a_{n+1} + am a_n = (1 - af) q''_{n+1} + af q''_n,          a_0 = q''_0
//!   q_{n+1}  = q_n + h q'_n + h^2 [ (1/2 - beta) a_n + beta a_{n+1} ]
//!   q'_{n+1} = q'_n + h [ (1 - gamma) a_n + gamma a_{n+1} ]
//!   am = (2 rho - 1)/(rho + 1), af = rho/(rho + 1), gamma = 1/2 + af - am, beta = (gamma + 1/2)^2 / 4
//! ```
//!
//! and the state rates from BDF2 (the first step uses backward Euler, L-stable, whose single
//! O(h^2) local error keeps the global order two), or the trapezoidal rule throughout:
//!
//! ```text
//!   BDF2:         x'_{n+1} = (3 x_{n+1} - 4 x_n + x_{n-1}) / (2h)
//!   trapezoidal:  x'_{n+1} = 2 (x_{n+1} - x_n)/h - x'_n
//! ```
//!
//! The residual of a step is every subsystem's equation at `t_{n+1}`: `r_i(q, q', q'', x, u) = 0`
//! for the coordinates and `x'_{n+1} - g(x, q, q', u) = 0` for the states, where the inputs `u`
//! are the outputs of the driving subsystems, evaluated in feedthrough order *inside* the
//! residual. An output that depends on an input acceleration (hydrodynamic added mass) therefore
//! enters the Newton Jacobian, i.e. the system mass matrix: nothing is lagged by a step.
//!
//! Newton: the Jacobian of the scaled residual with respect to the scaled unknowns is assembled by
//! the chain rule through the port connections, from each subsystem's partial derivatives
//! (`dr/dq''` is its mass contribution, `dr/dq'` damping, `dr/dq` stiffness, `dy/du` its
//! feedthrough): analytic where [`Subsystem::jacobians`] provides them, finite differences of that
//! subsystem alone otherwise: along each coordinate's Newton direction `(dq/dq'', dq'/dq'', 1)`
//! for a subsystem without states (one evaluation per coordinate instead of three), and by
//! column colouring for a subsystem that declares independent groups
//! ([`Subsystem::difference_groups`]). It is factored once and reused across steps while the
//! iteration converges, and refreshed when an iteration contracts poorly. With a turning rotor
//! the stale matrix is carried along in multi-blade coordinates: factored at azimuth `psi_0`, it
//! solves at `psi` as `S(d) J(psi_0) S(d)^T`, `d = psi - psi_0`, `S` mixing each per-blade
//! unknown triplet between the blades ([`crate::mbc::blade_mixing`],
//! [`IntegratorSettings::rotate_stale_matrix`]): exact for an isotropic rotor, ten times fewer
//! refreshes for the flexible one. The predictor
//! extrapolates the accelerations linearly and the states by the Adams-Bashforth formula of
//! order two (constant acceleration and explicit Euler after a start or a restart). After at least one update a
//! step has converged when the scaled residual is below the tolerance, or the last scaled
//! update `|dz|` is, or the error estimate `theta / (1 - theta) |dz|` is, with `theta` the
//! residual contraction of that update (`theta < 1/2`; Hairer and Wanner's stopping rule for
//! simplified Newton). It fails with [`StepError::NotConverged`] naming the time and the worst
//! residual.
//!
//! Discrete subsystems are updated every `k` steps (`k` an integer, the sample period divided by
//! the step) from converged inputs, counted in integer ticks; their outputs are held in between
//! (zero-order hold). After an update with `k > 1` the multistep history is restarted from the
//! post-jump derivatives (`restart_after_jump`), which keeps the sampled loop second order. A
//! failed step is retried as halves (`IntegratorSettings::max_step_halvings`).
//!
//! Linearisation: [`Coordinator::system_jacobians`] differentiates every equation with respect
//! to all coordinates, rates, accelerations and states at the converged state, by the same chain
//! rule through the port connections with the `q`, `q'`, `q''` columns kept apart (central
//! differences where a subsystem has no analytic Jacobians); `crate::linearize` builds the
//! state matrix and the modes from it.
//!
//! Rotations: the rigid-body coordinates are X-Y'-Z'' angles, so the Newton update and the
//! finite differences act on the angles (the tangent parameterisation), never on matrix entries.

use std::collections::HashMap;
use std::ops::Range;

use faer::Mat;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::sparse::{SparseColMat, Triplet};
mod checkpoint;

use fwt_core::{
    ChannelSpec, DynamicsOut, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError,
};

/// Newton iterations with a stale (reused) Newton matrix before it is refreshed within a step.
const STALE_ITERATIONS: usize = 10;

/// A stale Newton matrix is refreshed from the second iteration on when the residual contracts by
/// less than this factor per iteration (40 s of full_14mps_steady: 0.5 / 6 iterations 254
/// refreshes and 7968 iterations, 0.8 / 10: 198 and 9368, about 15 % less work).
const STALE_CONTRACTION: f64 = 0.8;

/// From the first iteration on, a stale matrix is refreshed when the residual grows by more
/// than this factor. A first iteration starts from the predictor, whose error in strongly
/// nonlinear states (dynamic stall) makes the residual of some rows grow once while the matrix
/// is still good: refreshing on any growth cost the flexible-tower turbine 300 refreshes in 20 s
/// instead of 3, for 11 % fewer iterations.
const STALE_GROWTH: f64 = 10.0;

/// A stale matrix is refreshed at the start of a step once the iterations it needed beyond
/// those of the first step after its refresh exceed this many per unknown. A refresh costs
/// about 0.2-1.5 residual evaluations per unknown (measured: full flexible turbine 75 ms / 0.6
/// ms for 632 unknowns, rigid turbine 10-18 ms / 40 us for 292), and a fresh matrix removes the
/// excess only for a while (turbulent inflow moves the operating point), so the count is kept
/// in iterations, not measured times: the run stays deterministic (bit-identical on any machine
/// load, which sweeps rely on). Rigid turbine in 14 m/s turbulence: 96 588 -> about 56 000
/// iterations for about 25 refreshes.
const REFRESH_PAYBACK_PER_UNKNOWN: f64 = 4.0;

/// Which scheme integrates first-order states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FirstOrderScheme {
    /// Second-order backward differentiation (L-stable), backward-Euler first step.
    Bdf2,
    /// Trapezoidal rule (A-stable, no numerical damping).
    Trapezoidal,
}

/// Integrator settings.
#[derive(Clone, Debug, PartialEq)]
pub struct IntegratorSettings {
    /// Fixed step (s).
    pub dt: f64,
    /// Spectral radius at infinite frequency of the generalized-alpha scheme, 0..=1 (1: no
    /// numerical damping, energy-conserving for linear undamped systems).
    pub rho_inf: f64,
    /// Scheme for first-order states.
    pub first_order: FirstOrderScheme,
    /// Tolerance on the scaled increment and scaled residual.
    pub tolerance: f64,
    /// Newton iterations before a step is declared failed.
    pub max_iterations: usize,
    /// A failed step is retried as two halves, each half again if it fails, down to
    /// `dt / 2^max_step_halvings`; 0 disables retries. Only when every subsystem allows shorter
    /// steps ([`Subsystem::allows_shorter_steps`]).
    pub max_step_halvings: usize,
    /// A step whose update meets the tolerance by the predicted error `theta / (1 - theta) |dz|`
    /// (`theta`: the step's contraction, or after its first update the one measured at the last
    /// confirmed step) is accepted without the residual evaluation that would confirm it,
    /// except every `verify_every`-th step, which confirms and re-measures `theta`. 1 confirms
    /// every step. The accepted state differs from the confirmed one by less than the
    /// tolerance; the subsystems commit the inputs of the step's last evaluation.
    pub verify_every: usize,
    /// A Newton matrix factored at rotor azimuth `psi_0` is used at azimuth `psi` as the
    /// matrix of a rotor turned by `psi - psi_0` (multi-blade coordinates, see
    /// [`Coordinator`]'s "stale matrix of a turning rotor"): the per-blade unknowns of the
    /// right-hand side and of the update are rotated between the blades. Exact for an isotropic
    /// rotor in axisymmetric surroundings; without blade triplets or an `Azimuth` coordinate it
    /// does nothing.
    pub rotate_stale_matrix: bool,
    /// A dense Newton matrix of at least [`SINGLE_PRECISION_MIN_UNKNOWNS`] unknowns is factored
    /// and solved in single precision (the residual, the unknowns and the convergence test stay
    /// in double precision, so only the iteration's contraction can change; falls back to double
    /// precision when an entry is out of `f32` range or a pivot vanishes). The triangular solves
    /// of the flexible turbine's 633 x 633 matrix are memory-bound: half the bytes, a quarter
    /// less wall time.
    pub single_precision_factors: bool,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings {
            dt: 0.0125,
            rho_inf: 0.9,
            first_order: FirstOrderScheme::Bdf2,
            tolerance: 1e-6,
            max_iterations: 20,
            max_step_halvings: 4,
            verify_every: 4,
            rotate_stale_matrix: true,
            single_precision_factors: true,
        }
    }
}

/// An error detected when wiring subsystems.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AssemblyError {
    #[error("two subsystems are named `{0}`")]
    DuplicateName(String),
    #[error("connection `{connection}`: {reason}")]
    BadEndpoint { connection: String, reason: String },
    #[error("input `{input}` is driven twice: by `{first}` and by `{second}`")]
    DrivenTwice {
        input: String,
        first: String,
        second: String,
    },
    #[error(
        "input `{input}` is not driven by any output (connect it, e.g. `connect(\"<subsystem>.<output>\", \"{input}\")`)"
    )]
    NotDriven { input: String },
    #[error("`{from}` ({from_kind}) cannot drive `{to}` ({to_kind}): kinds differ")]
    KindMismatch {
        from: String,
        to: String,
        from_kind: String,
        to_kind: String,
    },
    #[error("`{from}` [{from_unit}] cannot drive `{to}` [{to_unit}]: units differ")]
    UnitMismatch {
        from: String,
        to: String,
        from_unit: String,
        to_unit: String,
    },
    #[error("algebraic loop through direct feedthrough between subsystems {0:?}")]
    AlgebraicLoop(Vec<String>),
    #[error(
        "subsystem `{name}`: sample period {period} s is not a positive integer multiple of the step {dt} s"
    )]
    SamplePeriod { name: String, period: f64, dt: f64 },
    #[error("integrator settings: {0}")]
    Settings(String),
}

/// An error while stepping.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error(
        "t = {t:.4} s: Newton did not converge in {iterations} iterations; worst scaled residual {value:.3e} in `{worst}`; largest scaled residual by iteration ('*' after a Newton matrix refresh): {history}"
    )]
    NotConverged {
        t: f64,
        iterations: usize,
        worst: String,
        value: f64,
        /// The largest scaled residual of every iteration.
        history: String,
    },
    #[error("t = {t:.4} s: subsystem `{subsystem}` failed: {cause}")]
    Subsystem {
        t: f64,
        subsystem: String,
        cause: SubsystemError,
    },
    #[error("t = {t:.4} s: the Newton matrix is singular (check that every coordinate has mass)")]
    Singular { t: f64 },
    #[error(
        "{first}; retried with the step halved up to {halvings} times, the last attempt failed too: {last}"
    )]
    RetriesFailed {
        first: Box<StepError>,
        last: Box<StepError>,
        halvings: usize,
    },
    /// A checkpoint could not be written or does not fit this assembly.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
}

/// Counters of solver work, for tests and benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SolverStats {
    pub steps: u64,
    pub residual_evaluations: u64,
    pub newton_iterations: u64,
    pub jacobians: u64,
    /// Nominal steps that needed shorter substeps.
    pub retried_steps: u64,
    /// Wall time spent assembling and factoring Newton matrices (ns).
    pub jacobian_nanos: u64,
}

/// A channel of the assembled system.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub name: String,
    pub unit: String,
    /// Name of the subsystem that writes it.
    pub group: String,
}

/// Collects subsystems and connections.
#[derive(Default)]
pub struct AssemblyBuilder {
    subsystems: Vec<Box<dyn Subsystem>>,
    connections: Vec<(String, String)>,
}

impl AssemblyBuilder {
    pub fn new() -> Self {
        Self::default()
    }
    /// Adds a subsystem.
    pub fn add(&mut self, s: Box<dyn Subsystem>) -> &mut Self {
        self.subsystems.push(s);
        self
    }
    /// Connects output `from` = `"subsystem.port"` to input `to` = `"subsystem.port"`.
    pub fn connect(&mut self, from: &str, to: &str) -> &mut Self {
        self.connections.push((from.to_string(), to.to_string()));
        self
    }
    /// Checks the wiring and builds the coordinator at `t0`.
    pub fn build(
        self,
        settings: IntegratorSettings,
        t0: f64,
    ) -> Result<Coordinator, AssemblyError> {
        Coordinator::assemble(self.subsystems, &self.connections, settings, t0)
    }
}

struct Node {
    sub: Box<dyn Subsystem>,
    q: Range<usize>,
    x: Range<usize>,
    u: Range<usize>,
    y: Range<usize>,
    u_offsets: Vec<usize>,
    y_offsets: Vec<usize>,
    /// (source start in y_all, destination start in u_all, length)
    copies: Vec<(usize, usize, usize)>,
    /// The copies whose source is evaluated at or after this node in the evaluation order: the
    /// only inputs that change between its outputs and its dynamics within one evaluation.
    late_copies: Vec<(usize, usize, usize)>,
    channels: Range<usize>,
    period_ticks: Option<u64>,
    /// Groups for coloured finite differences, when the subsystem declares them.
    colouring: Option<Colouring>,
    /// Which output entries feed some input (the others never enter a Newton matrix).
    outputs_used: Vec<bool>,
    /// Per input port: whether some output depends on it directly ([`Subsystem::feedthrough`]).
    input_feeds_outputs: Vec<bool>,
    /// `Some(false)` once [`Subsystem::jacobians`] has declined: the full-size blocks it would
    /// be offered (the flexible rotor's 3 MB of `dy/du`) are then not allocated and zeroed again
    /// at every Newton matrix, only for it to decline. Finite differences are valid either way.
    analytic_jacobians: Option<bool>,
}

impl Node {
    /// This node's slice of the assembly's coordinates, rates, accelerations and states (`x`
    /// holds only the first-order states, indexed by `self.x`) at time `t`.
    fn state_view<'a>(
        &self,
        t: f64,
        q: &'a [f64],
        qd: &'a [f64],
        qdd: &'a [f64],
        x: &'a [f64],
    ) -> StateView<'a> {
        StateView {
            t,
            q: &q[self.q.clone()],
            qd: &qd[self.q.clone()],
            qdd: &qdd[self.q.clone()],
            x: &x[self.x.clone()],
        }
    }
}

/// Generalized-alpha coefficients.
#[derive(Clone, Copy, Debug)]
struct Alpha {
    am: f64,
    af: f64,
    beta: f64,
    gamma: f64,
}

impl Alpha {
    fn new(rho: f64) -> Self {
        let am = (2.0 * rho - 1.0) / (rho + 1.0);
        let af = rho / (rho + 1.0);
        let gamma = 0.5 + af - am;
        Alpha {
            am,
            af,
            beta: 0.25 * (gamma + 0.5).powi(2),
            gamma,
        }
    }
}

/// How a subsystem without analytic Jacobians is differentiated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Differences {
    /// Forward differences, step `1e-7` of the variable's scale: the Newton matrix (only its
    /// convergence rate depends on the accuracy).
    Forward,
    /// Central differences, step `6e-6` of the scale (about the cube root of the machine epsilon,
    /// truncation and round-off errors both near 1e-11): linearisations, whose eigenvalues are
    /// results.
    Central,
}

impl Differences {
    fn relative_step(self) -> f64 {
        match self {
            Differences::Forward => 1e-7,
            Differences::Central => 6e-6,
        }
    }
}

/// The partial derivatives of every equation of an assembly with respect to every coordinate,
/// rate, acceleration and first-order state, at one converged state, the port connections
/// eliminated (each input is the output driving it, differentiated by the chain rule through
/// the port graph in feedthrough order, as for the Newton matrix). Row and column order: the
/// coordinates and states as [`Coordinator::unknown_names`] lists them.
///
/// The equations linearise to
///
/// ```text
///   r_qdd dq'' + r_qd dq' + r_q dq + r_x dx = 0           (second-order coordinates)
///   dx' = g_q dq + g_qd dq' + g_qdd dq'' + g_x dx        (first-order states)
/// ```
///
/// Discrete subsystems are frozen (their held outputs do not depend on the present state), and a
/// convolution memory contributes only what depends on the present velocity (see
/// `docs/linearisation.md`).
#[derive(Clone, Debug)]
pub struct SystemJacobians {
    /// Time of the operating point (s).
    pub t: f64,
    /// Operating point: coordinates, rates, accelerations, states.
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub x: Vec<f64>,
    /// The coordinates' declarations, in order, each with the name of its subsystem.
    pub coordinates: Vec<(String, fwt_core::VariableSpec)>,
    /// The first-order states' declarations, in order, each with the name of its subsystem.
    pub states: Vec<(String, fwt_core::VariableSpec)>,
    /// Subsystems with a memory sampled at the step (a convolution: those that refuse shorter
    /// steps, [`Subsystem::allows_shorter_steps`]): their history is not a state, so the linear
    /// model holds only the weight of the present sample (none before the first step).
    pub step_sampled_memory: Vec<String>,
    /// d r / d q'' (`n_q x n_q`): the system mass matrix, added mass included.
    pub r_qdd: Mat<f64>,
    /// d r / d q' (`n_q x n_q`): damping (and gyroscopic) matrix.
    pub r_qd: Mat<f64>,
    /// d r / d q (`n_q x n_q`): stiffness matrix.
    pub r_q: Mat<f64>,
    /// d r / d x (`n_q x n_x`).
    pub r_x: Mat<f64>,
    /// d x' / d q (`n_x x n_q`).
    pub g_q: Mat<f64>,
    /// d x' / d q' (`n_x x n_q`).
    pub g_qd: Mat<f64>,
    /// d x' / d q'' (`n_x x n_q`): states driven by an output that depends on accelerations.
    pub g_qdd: Mat<f64>,
    /// d x' / d x (`n_x x n_x`).
    pub g_x: Mat<f64>,
}

/// The assembled, integrable system.
pub struct Coordinator {
    nodes: Vec<Node>,
    order: Vec<usize>,
    settings: IntegratorSettings,
    alpha: Alpha,
    n_q: usize,
    n_x: usize,
    t0: f64,
    tick: u64,
    /// Length of the step being taken (the nominal `dt`, or a substep of a retried step).
    h: f64,
    /// Time reached within the current nominal step by its converged substeps.
    sub_offset: f64,
    /// Newton iterations and substeps of the last nominal step (diagnostic channels).
    last_iterations: usize,
    /// Bookkeeping of the refresh policy: the iterations of the first step after the last
    /// refresh, and the iterations beyond that baseline since then.
    baseline_iterations: Option<usize>,
    excess_iterations: usize,
    last_substeps: usize,
    /// (start time, substeps) of every nominal step that was retried.
    retries: Vec<(f64, usize)>,
    // converged state at t_n
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    acc_like: Vec<f64>,
    x: Vec<f64>,
    x_prev: Vec<f64>,
    xdot: Vec<f64>,
    // trial state at t_{n+1}
    q_new: Vec<f64>,
    qd_new: Vec<f64>,
    a_new: Vec<f64>,
    xdot_target: Vec<f64>,
    u_all: Vec<f64>,
    y_all: Vec<f64>,
    r_q: Vec<f64>,
    g_x: Vec<f64>,
    // Newton
    z: Vec<f64>,
    z_scale: Vec<f64>,
    r_scale: Vec<f64>,
    /// `1 / r_scale` (the residual is scaled at every evaluation: multiplications).
    r_scale_inv: Vec<f64>,
    r: Vec<f64>,
    /// Residual contraction of the last Newton iteration of a step.
    last_contraction: f64,
    lu: Option<Factored>,
    /// Factored matrix of the consistent-acceleration problem (restarts after held jumps).
    lu_accelerations: Option<Factored>,
    /// The rotor's `Azimuth` coordinate and the unknowns (indices into `z`) that are the same
    /// variable on blades 1, 2, 3 with equal scales ([`IntegratorSettings::rotate_stale_matrix`]).
    rotor_azimuth: Option<usize>,
    blade_triplets: Vec<[usize; 3]>,
    rhs: Mat<f64>,
    first_step: bool,
    /// Accelerations and state rates of the step before the last, for the predictor; valid when
    /// `predictor_history` (a step of the same size since the last restart).
    qdd_prev: Vec<f64>,
    xdot_prev: Vec<f64>,
    predictor_history: bool,
    initialized: bool,
    names: Vec<String>,
    channels: Vec<Channel>,
    stats: SolverStats,
}

fn split(s: &str) -> Option<(&str, &str)> {
    s.split_once('.')
}

impl Coordinator {
    fn assemble(
        subsystems: Vec<Box<dyn Subsystem>>,
        connections: &[(String, String)],
        settings: IntegratorSettings,
        t0: f64,
    ) -> Result<Self, AssemblyError> {
        if !(settings.dt.is_finite() && settings.dt > 0.0) {
            return Err(AssemblyError::Settings(format!(
                "step dt = {} s must be positive",
                settings.dt
            )));
        }
        if !(0.0..=1.0).contains(&settings.rho_inf) {
            return Err(AssemblyError::Settings(format!(
                "rho_inf = {} must be in [0, 1]",
                settings.rho_inf
            )));
        }
        if !(settings.tolerance > 0.0) || settings.max_iterations == 0 {
            return Err(AssemblyError::Settings(
                "tolerance must be positive and max_iterations at least 1".into(),
            ));
        }
        let mut index = HashMap::new();
        for (i, s) in subsystems.iter().enumerate() {
            if index.insert(s.name().to_string(), i).is_some() {
                return Err(AssemblyError::DuplicateName(s.name().to_string()));
            }
        }
        // Resolve connections: (dst node, dst port) -> (src node, src port).
        let mut driver: HashMap<(usize, usize), (usize, usize, String)> = HashMap::new();
        for (from, to) in connections {
            let conn = format!("{from} -> {to}");
            let endpoint = |s: &str, outputs: bool| -> Result<(usize, usize), AssemblyError> {
                let (sub, port) = split(s).ok_or_else(|| AssemblyError::BadEndpoint {
                    connection: conn.clone(),
                    reason: format!("`{s}` is not of the form subsystem.port"),
                })?;
                let &i = index.get(sub).ok_or_else(|| AssemblyError::BadEndpoint {
                    connection: conn.clone(),
                    reason: format!(
                        "no subsystem `{sub}` (have: {})",
                        subsystems
                            .iter()
                            .map(|s| s.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })?;
                let ports = if outputs {
                    subsystems[i].output_ports()
                } else {
                    subsystems[i].input_ports()
                };
                let p = ports.iter().position(|p| p.name == port).ok_or_else(|| {
                    AssemblyError::BadEndpoint {
                        connection: conn.clone(),
                        reason: format!(
                            "`{sub}` has no {} `{port}` (has: {})",
                            if outputs { "output" } else { "input" },
                            ports
                                .iter()
                                .map(|p| p.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    }
                })?;
                Ok((i, p))
            };
            let (si, sp) = endpoint(from, true)?;
            let (di, dp) = endpoint(to, false)?;
            let (a, b): (&PortSpec, &PortSpec) = (
                &subsystems[si].output_ports()[sp],
                &subsystems[di].input_ports()[dp],
            );
            if a.kind != b.kind {
                return Err(AssemblyError::KindMismatch {
                    from: from.clone(),
                    to: to.clone(),
                    from_kind: a.kind.to_string(),
                    to_kind: b.kind.to_string(),
                });
            }
            if a.unit != b.unit {
                return Err(AssemblyError::UnitMismatch {
                    from: from.clone(),
                    to: to.clone(),
                    from_unit: a.unit.clone(),
                    to_unit: b.unit.clone(),
                });
            }
            if let Some((_, _, first)) = driver.get(&(di, dp)) {
                return Err(AssemblyError::DrivenTwice {
                    input: to.clone(),
                    first: first.clone(),
                    second: from.clone(),
                });
            }
            driver.insert((di, dp), (si, sp, from.clone()));
        }
        for (i, s) in subsystems.iter().enumerate() {
            for (p, spec) in s.input_ports().iter().enumerate() {
                if !driver.contains_key(&(i, p)) {
                    return Err(AssemblyError::NotDriven {
                        input: format!("{}.{}", s.name(), spec.name),
                    });
                }
            }
        }
        // Evaluation order: j before i when an input of i fed through to an output of i comes from j.
        let n = subsystems.len();
        let mut deps: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (&(di, dp), &(si, _, _)) in &driver {
            let s = &subsystems[di];
            if (0..s.output_ports().len()).any(|o| s.feedthrough(o, dp)) && !deps[di].contains(&si)
            {
                deps[di].push(si);
            }
        }
        let mut order = Vec::with_capacity(n);
        let mut done = vec![false; n];
        while order.len() < n {
            let ready: Vec<usize> = (0..n)
                .filter(|&i| !done[i] && deps[i].iter().all(|&j| done[j]))
                .collect();
            if ready.is_empty() {
                let cycle = (0..n)
                    .filter(|&i| !done[i])
                    .map(|i| subsystems[i].name().to_string())
                    .collect();
                return Err(AssemblyError::AlgebraicLoop(cycle));
            }
            for i in ready {
                done[i] = true;
                order.push(i);
            }
        }
        // Layout.
        let (mut nq, mut nx, mut nu, mut ny, mut nc) = (0, 0, 0, 0, 0);
        let mut nodes = Vec::with_capacity(n);
        let mut y_start = Vec::with_capacity(n);
        for s in &subsystems {
            y_start.push(ny);
            ny += s.output_ports().iter().map(|p| p.kind.len()).sum::<usize>();
        }
        let mut channels = Vec::new();
        let mut names = Vec::new();
        for (i, s) in subsystems.into_iter().enumerate() {
            let u_offsets = fwt_core::port_offsets(s.input_ports());
            let y_offsets = fwt_core::port_offsets(s.output_ports());
            let u = nu..nu + u_offsets[u_offsets.len() - 1];
            let y = y_start[i]..y_start[i] + y_offsets[y_offsets.len() - 1];
            let copies = (0..s.input_ports().len())
                .map(|p| {
                    let (si, sp, _) = &driver[&(i, p)];
                    let src_offsets = &y_start[*si];
                    (
                        0,
                        *si,
                        *sp,
                        *src_offsets,
                        u.start + u_offsets[p],
                        u_offsets[p + 1] - u_offsets[p],
                    )
                })
                .collect::<Vec<_>>();
            let q = nq..nq + s.coordinates().len();
            let x = nx..nx + s.states().len();
            let period_ticks = match s.sample_period() {
                None => None,
                Some(p) => {
                    let k = (p / settings.dt).round();
                    if !(p > 0.0) || k < 1.0 || (k * settings.dt - p).abs() > 1e-9 * p {
                        return Err(AssemblyError::SamplePeriod {
                            name: s.name().to_string(),
                            period: p,
                            dt: settings.dt,
                        });
                    }
                    Some(k as u64)
                }
            };
            for v in s.coordinates() {
                names.push(format!("{}.{}", s.name(), v.name));
            }
            let ch = nc..nc + s.channels().len();
            nc += s.channels().len();
            channels.extend(s.channels().iter().map(|c: &ChannelSpec| Channel {
                name: c.name.clone(),
                unit: c.unit.clone(),
                group: s.name().to_string(),
            }));
            nq = q.end;
            nx = x.end;
            nu = u.end;
            nodes.push((
                s,
                q,
                x,
                u,
                y,
                u_offsets,
                y_offsets,
                copies,
                ch,
                period_ticks,
            ));
        }
        // Source output offsets need the source's y_offsets, known only now.
        let y_offsets_all: Vec<Vec<usize>> = nodes.iter().map(|n| n.6.clone()).collect();
        let mut position = vec![0; n];
        for (k, &i) in order.iter().enumerate() {
            position[i] = k;
        }
        let nodes: Vec<Node> = nodes
            .into_iter()
            .enumerate()
            .map(
                |(i, (sub, q, x, u, y, u_offsets, y_offsets, copies, channels, period_ticks))| {
                    Node {
                        late_copies: copies
                            .iter()
                            .filter(|c| position[c.1] >= position[i])
                            .map(|&(_, si, sp, ystart, dst, len)| {
                                (ystart + y_offsets_all[si][sp], dst, len)
                            })
                            .collect(),
                        copies: copies
                            .into_iter()
                            .map(|(_, si, sp, ystart, dst, len)| {
                                (ystart + y_offsets_all[si][sp], dst, len)
                            })
                            .collect(),
                        sub,
                        q,
                        x,
                        u,
                        y,
                        u_offsets,
                        y_offsets,
                        channels,
                        period_ticks,
                        colouring: None,
                        outputs_used: Vec::new(),
                        input_feeds_outputs: Vec::new(),
                        analytic_jacobians: None,
                    }
                },
            )
            .collect();
        // Output entries that feed some input: the rows finite differences must resolve.
        let mut output_used = vec![false; ny];
        for node in &nodes {
            for &(src, _, len) in &node.copies {
                output_used[src..src + len].fill(true);
            }
        }
        let mut nodes = nodes;
        for node in &mut nodes {
            node.outputs_used = output_used[node.y.clone()].to_vec();
            let n_out = node.sub.output_ports().len();
            node.input_feeds_outputs = (0..node.sub.input_ports().len())
                .map(|p| (0..n_out).any(|o| node.sub.feedthrough(o, p)))
                .collect();
            node.colouring = Colouring::of(
                node.sub.difference_groups(),
                node.q.len(),
                node.x.len(),
                node.u.len(),
                &output_used[node.y.clone()],
            )
            .map_err(|e| {
                AssemblyError::Settings(format!("subsystem `{}`: {e}", node.sub.name()))
            })?;
        }
        for node in &nodes {
            for v in node.sub.states() {
                names.push(format!("{}.{}", node.sub.name(), v.name));
            }
        }
        // Names are ordered: all coordinates, then all states, matching z.
        let mut ordered_names = Vec::with_capacity(nq + nx);
        let mut k = 0;
        for node in &nodes {
            ordered_names.extend(names[k..k + node.q.len()].iter().cloned());
            k += node.q.len();
        }
        ordered_names.extend(names[k..].iter().cloned());
        // Solver diagnostics as OpenFAST v5 writes them (ConvIter), and the substeps of a retried step.
        channels.push(Channel {
            name: "ConvIter".into(),
            unit: "-".into(),
            group: "coordinator".into(),
        });
        channels.push(Channel {
            name: "NumSubSteps".into(),
            unit: "-".into(),
            group: "coordinator".into(),
        });
        let nz = nq + nx;
        let mut z_scale = vec![1.0; nz];
        let mut r_scale = vec![1.0; nz];
        let h = settings.dt;
        let alpha = Alpha::new(settings.rho_inf);
        let dq_dqdd = h * h * alpha.beta * (1.0 - alpha.af) / (1.0 - alpha.am);
        for node in &nodes {
            for (k, v) in node.sub.coordinates().iter().enumerate() {
                z_scale[node.q.start + k] = v.nominal.abs().max(f64::MIN_POSITIVE) / dq_dqdd;
                r_scale[node.q.start + k] = v.residual_nominal.abs().max(f64::MIN_POSITIVE);
            }
            for (k, v) in node.sub.states().iter().enumerate() {
                z_scale[nq + node.x.start + k] = v.nominal.abs().max(f64::MIN_POSITIVE);
                r_scale[nq + node.x.start + k] = v.residual_nominal.abs().max(f64::MIN_POSITIVE);
            }
        }
        let mut c = Coordinator {
            nodes,
            order,
            alpha,
            n_q: nq,
            n_x: nx,
            t0,
            tick: 0,
            h: settings.dt,
            sub_offset: 0.0,
            last_iterations: 0,
            baseline_iterations: None,
            excess_iterations: 0,
            last_substeps: 1,
            retries: Vec::new(),
            q: vec![0.0; nq],
            qd: vec![0.0; nq],
            qdd: vec![0.0; nq],
            acc_like: vec![0.0; nq],
            x: vec![0.0; nx],
            x_prev: vec![0.0; nx],
            xdot: vec![0.0; nx],
            q_new: vec![0.0; nq],
            qd_new: vec![0.0; nq],
            a_new: vec![0.0; nq],
            xdot_target: vec![0.0; nx],
            u_all: vec![0.0; nu],
            y_all: vec![0.0; ny],
            r_q: vec![0.0; nq],
            g_x: vec![0.0; nx],
            z: vec![0.0; nz],
            z_scale,
            r_scale_inv: r_scale.iter().map(|s| 1.0 / s).collect(),
            r_scale,
            r: vec![0.0; nz],
            last_contraction: 1.0,
            lu: None,
            lu_accelerations: None,
            rotor_azimuth: None,
            blade_triplets: Vec::new(),
            rhs: Mat::zeros(nz, 1),
            first_step: true,
            qdd_prev: vec![0.0; nq],
            xdot_prev: vec![0.0; nx],
            predictor_history: false,
            initialized: false,
            names: ordered_names,
            channels,
            stats: SolverStats::default(),
            settings,
        };
        c.find_blade_triplets();
        for node in &c.nodes {
            node.sub.initial_conditions(
                &mut c.q[node.q.clone()],
                &mut c.qd[node.q.clone()],
                &mut c.x[node.x.clone()],
            );
        }
        c.x_prev.clone_from(&c.x);
        Ok(c)
    }

    /// Nominal steps taken since the start (also across a resume from a checkpoint).
    pub fn steps_taken(&self) -> u64 {
        self.tick
    }
    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t0 + self.tick as f64 * self.settings.dt + self.sub_offset
    }
    /// `(start time, substeps)` of every nominal step that had to be retried in shorter substeps.
    pub fn retries(&self) -> &[(f64, usize)] {
        &self.retries
    }
    /// Integrator settings.
    pub fn settings(&self) -> &IntegratorSettings {
        &self.settings
    }
    /// Solver work so far.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }
    /// All channels, in the order [`Coordinator::write_channels`] fills them.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }
    /// Converged coordinates, rates and accelerations at the current time.
    pub fn coordinates(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.q, &self.qd, &self.qdd)
    }
    /// Converged first-order states at the current time.
    pub fn states(&self) -> &[f64] {
        &self.x
    }
    /// Names `subsystem.variable` of the unknowns (coordinates first, then states).
    pub fn unknown_names(&self) -> &[String] {
        &self.names
    }
    /// Values of the flat outputs of subsystem `name`, port `port`, at the last evaluation.
    pub fn output(&self, name: &str, port: &str) -> Option<&[f64]> {
        let node = self.nodes.iter().find(|n| n.sub.name() == name)?;
        let p = node
            .sub
            .output_ports()
            .iter()
            .position(|p| p.name == port)?;
        Some(&self.y_all[node.y.start + node.y_offsets[p]..node.y.start + node.y_offsets[p + 1]])
    }

    fn sub_err(&self, i: usize, t: f64, e: SubsystemError) -> StepError {
        StepError::Subsystem {
            t,
            subsystem: self.nodes[i].sub.name().to_string(),
            cause: e,
        }
    }

    /// Evaluates all outputs and equations at the trial state held in q_new, qd_new, z.
    /// Fills `r` with the scaled residual.
    fn evaluate(&mut self, t: f64) -> Result<(), StepError> {
        self.stats.residual_evaluations += 1;
        let nq = self.n_q;
        for &i in &self.order {
            let node = &mut self.nodes[i];
            for &(s, d, l) in &node.copies {
                self.u_all[d..d + l].copy_from_slice(&self.y_all[s..s + l]);
            }
            let state = node.state_view(t, &self.q_new, &self.qd_new, &self.z, &self.z[nq..]);
            let u = PortValues::new(&self.u_all[node.u.clone()], &node.u_offsets);
            let y = PortValuesMut::new(&mut self.y_all[node.y.clone()], &node.y_offsets);
            if let Err(e) = node.sub.outputs(&state, u, y) {
                return Err(self.sub_err(i, t, e));
            }
        }
        for i in 0..self.nodes.len() {
            let node = &mut self.nodes[i];
            // Inputs from nodes evaluated before this one were copied above and have not
            // changed since; the others are brought up to date.
            for &(s, d, l) in &node.late_copies {
                self.u_all[d..d + l].copy_from_slice(&self.y_all[s..s + l]);
            }
            if node.q.is_empty() && node.x.is_empty() {
                continue;
            }
            let state = node.state_view(t, &self.q_new, &self.qd_new, &self.z, &self.z[nq..]);
            let u = PortValues::new(&self.u_all[node.u.clone()], &node.u_offsets);
            let out = DynamicsOut {
                residual: &mut self.r_q[node.q.clone()],
                xdot: &mut self.g_x[node.x.clone()],
            };
            if let Err(e) = node.sub.dynamics(&state, u, out) {
                return Err(self.sub_err(i, t, e));
            }
        }
        for k in 0..nq {
            self.r[k] = self.r_q[k] * self.r_scale_inv[k];
        }
        for k in 0..self.n_x {
            self.r[nq + k] = (self.xdot_target[k] - self.g_x[k]) * self.r_scale_inv[nq + k];
        }
        if let Some(k) = self.r.iter().position(|v| !v.is_finite()) {
            return Err(StepError::Subsystem {
                t,
                subsystem: self.names[k].split('.').next().unwrap_or("").to_string(),
                cause: SubsystemError::NonFinite {
                    what: format!("equation of `{}`", self.names[k]),
                },
            });
        }
        Ok(())
    }

    /// Maps the unknowns z to the trial coordinates and state rates at t_{n+1}.
    fn kinematics_from_unknowns(&mut self, initial: bool) {
        let h = self.h;
        let Alpha {
            am,
            af,
            beta,
            gamma,
        } = self.alpha;
        if initial {
            self.q_new.clone_from(&self.q);
            self.qd_new.clone_from(&self.qd);
            return;
        }
        let inv_1_am = 1.0 / (1.0 - am);
        for k in 0..self.n_q {
            let a = ((1.0 - af) * self.z[k] + af * self.qdd[k] - am * self.acc_like[k]) * inv_1_am;
            self.a_new[k] = a;
            self.q_new[k] =
                self.q[k] + h * self.qd[k] + h * h * ((0.5 - beta) * self.acc_like[k] + beta * a);
            self.qd_new[k] = self.qd[k] + h * ((1.0 - gamma) * self.acc_like[k] + gamma * a);
        }
        let nq = self.n_q;
        let (z, x, target) = (&self.z[nq..], &self.x, &mut self.xdot_target);
        match (self.settings.first_order, self.first_step) {
            (FirstOrderScheme::Bdf2, false) => {
                let inv_2h = 1.0 / (2.0 * h);
                for (k, t) in target.iter_mut().enumerate() {
                    *t = (3.0 * z[k] - 4.0 * x[k] + self.x_prev[k]) * inv_2h;
                }
            }
            // Backward Euler starts BDF2: L-stable, and its one O(h^2) local error keeps the global order two.
            (FirstOrderScheme::Bdf2, true) => {
                for (k, t) in target.iter_mut().enumerate() {
                    *t = (z[k] - x[k]) / h;
                }
            }
            (FirstOrderScheme::Trapezoidal, _) => {
                for (k, t) in target.iter_mut().enumerate() {
                    *t = 2.0 * (z[k] - x[k]) / h - self.xdot[k];
                }
            }
        }
    }

    /// Derivatives of the trial coordinates, rates and state rates with respect to the unknowns:
    /// `(dq/dq'', dq'/dq'', dx'/dx)`.
    fn unknown_sensitivities(&self, initial: bool) -> (f64, f64, f64) {
        let h = self.h;
        let Alpha {
            am,
            af,
            beta,
            gamma,
        } = self.alpha;
        let da = (1.0 - af) / (1.0 - am);
        let cx = match (self.settings.first_order, self.first_step) {
            (FirstOrderScheme::Bdf2, false) => 1.5 / h,
            (FirstOrderScheme::Bdf2, true) => 1.0 / h,
            (FirstOrderScheme::Trapezoidal, _) => 2.0 / h,
        };
        if initial {
            (0.0, 0.0, cx)
        } else {
            (h * h * beta * da, h * gamma * da, cx)
        }
    }

    /// Partial derivatives of node `i` at the current trial point: analytic when the subsystem
    /// provides them, otherwise finite differences of that subsystem alone (forward for the
    /// Newton matrix, central for a linearisation).
    fn node_jacobians(
        &mut self,
        i: usize,
        t: f64,
        differences: Differences,
    ) -> Result<fwt_core::Jacobians, StepError> {
        Ok(self.node_partials(i, t, differences, None, None)?.jac)
    }

    /// [`Self::node_jacobians`], and for the Newton matrix (`along` given) cheaper when that is
    /// possible: a finite-difference node whose inputs depend on fewer unknowns than it has
    /// inputs gets, instead of its full `d/du` blocks (one evaluation per input), only the
    /// products of those blocks with the input sensitivities `along` that the chain rule needs
    /// (one evaluation along each used column: a rotor's 1 105 section-motion inputs depend on
    /// the turbine's few coordinates only). With `newton = (dq/dq'', dq'/dq'')` given, a node
    /// without first-order states is differentiated along each coordinate's Newton direction
    /// `(dq, dq', dq'') = (cq, cqd, 1) d` in one evaluation instead of three, and the total
    /// derivative is returned in the `q''` blocks (the `q` and `q'` blocks zero): the chain rule
    /// `r_q cq + r_qd cqd + r_qdd` then gives the same Newton column.
    fn node_partials(
        &mut self,
        i: usize,
        t: f64,
        differences: Differences,
        along: Option<&InputSensitivity>,
        newton: Option<(f64, f64)>,
    ) -> Result<NodeLinearization, StepError> {
        let nq = self.n_q;
        let node = &mut self.nodes[i];
        let (n_q, n_x, n_u, n_y) = (node.q.len(), node.x.len(), node.u.len(), node.y.len());
        let mut point = FdPoint {
            q: self.q_new[node.q.clone()].to_vec(),
            qd: self.qd_new[node.q.clone()].to_vec(),
            qdd: self.z[node.q.clone()].to_vec(),
            x: self.z[nq + node.x.start..nq + node.x.end].to_vec(),
            u: self.u_all[node.u.clone()].to_vec(),
            y0: vec![0.0; n_y],
            r0: vec![0.0; n_q],
            g0: vec![0.0; n_x],
            input_nominal: Vec::new(),
        };
        if node.analytic_jacobians != Some(false) {
            let mut jac = fwt_core::Jacobians::zeros(n_q, n_x, n_u, n_y);
            let state = StateView {
                t,
                q: &point.q,
                qd: &point.qd,
                qdd: &point.qdd,
                x: &point.x,
            };
            match node
                .sub
                .jacobians(&state, PortValues::new(&point.u, &node.u_offsets), &mut jac)
            {
                Ok(true) => {
                    node.analytic_jacobians = Some(true);
                    return Ok(NodeLinearization {
                        jac,
                        inputs: InputPartials::Full,
                    });
                }
                Ok(false) => node.analytic_jacobians = Some(false),
                Err(e) => {
                    return Err(StepError::Subsystem {
                        t,
                        subsystem: node.sub.name().to_string(),
                        cause: e,
                    });
                }
            }
        }
        let colouring = node.colouring.clone();
        let input_colours = colours(colouring.as_ref().map(|c| &c.inputs[..]), n_u);
        let directional = along.filter(|du| {
            differences == Differences::Forward && du.columns.len() < input_colours.len()
        });
        let n_u_full = if directional.is_some() { 0 } else { n_u };
        let mut jac = fwt_core::Jacobians::zeros(n_q, n_x, n_u_full, n_y);
        let (mut y1, mut r1, mut g1) = (vec![0.0; n_y], vec![0.0; n_q], vec![0.0; n_x]);
        let (mut y2, mut r2, mut g2) = (vec![0.0; n_y], vec![0.0; n_q], vec![0.0; n_x]);
        {
            let args = FdArgs {
                q: &point.q,
                qd: &point.qd,
                qdd: &point.qdd,
                x: &point.x,
                u: &point.u,
            };
            fd_eval(node, t, &args, &mut point.y0, &mut point.r0, &mut point.g0)
                .map_err(|e| fd_fail(node, t, e))?;
        }
        let coord_nominal: Vec<f64> = node
            .sub
            .coordinates()
            .iter()
            .map(|v| v.nominal.abs().max(1e-12))
            .collect();
        let state_nominal: Vec<f64> = node
            .sub
            .states()
            .iter()
            .map(|v| v.nominal.abs().max(1e-12))
            .collect();
        let mut input_nominal = vec![1.0; n_u];
        for (p, spec) in node.sub.input_ports().iter().enumerate() {
            input_nominal[node.u_offsets[p]..node.u_offsets[p + 1]]
                .fill(spec.nominal.abs().max(1e-12));
        }
        point.input_nominal = input_nominal;
        // which: 0 q, 1 qd, 2 qdd, 3 x, 4 u (the last only for the full blocks); each entry is
        // perturbed in a copy of the point and restored to the same value afterwards.
        let mut trial = point.clone_inputs();
        let newton = newton.filter(|_| differences == Differences::Forward && n_x == 0);
        // Blocks: 0 q, 1 q', 2 q'', 3 x, 4 u, 5 the coordinates along their Newton direction.
        let mut blocks: Vec<usize> = if newton.is_some() {
            vec![5, 3]
        } else {
            vec![0, 1, 2, 3]
        };
        if directional.is_none() {
            blocks.push(4);
        }
        let (cq, cqd) = newton.unwrap_or((0.0, 0.0));
        let rel = differences.relative_step();
        let n_groups = colouring.as_ref().map_or(0, |c| c.n_groups);
        let mut member_of_group: Vec<Option<usize>> = vec![None; n_groups];
        // (entry, step, span) of the members of one colour.
        let mut members: Vec<(usize, f64, f64)> = Vec::new();
        for &block in &blocks {
            let (count, groups) = match block {
                3 => (n_x, colouring.as_ref().map(|c| &c.states[..])),
                4 => (n_u, colouring.as_ref().map(|c| &c.inputs[..])),
                _ => (n_q, colouring.as_ref().map(|c| &c.coordinates[..])),
            };
            let block_colours = if block == 4 {
                input_colours.clone()
            } else {
                colours(groups, count)
            };
            for colour in &block_colours {
                members.clear();
                for &k in colour {
                    let d = match block {
                        5 => {
                            // The largest step that moves none of q, q', q'' by more than `rel`
                            // of its size.
                            let nominal = coord_nominal[k];
                            let mut d = rel * nominal.max(point.qdd[k].abs());
                            if cqd > 0.0 {
                                d = d.min(rel * nominal.max(point.qd[k].abs()) / cqd);
                            }
                            if cq > 0.0 {
                                d = d.min(rel * nominal.max(point.q[k].abs()) / cq);
                            }
                            d
                        }
                        0 => rel * coord_nominal[k].max(point.q[k].abs()),
                        1 => rel * coord_nominal[k].max(point.qd[k].abs()),
                        2 => rel * coord_nominal[k].max(point.qdd[k].abs()),
                        3 => rel * state_nominal[k].max(point.x[k].abs()),
                        _ => rel * point.input_nominal[k].max(point.u[k].abs()),
                    };
                    members.push((k, d, 0.0));
                }
                // Forward: (f(p + d) - f(p)) / d; central: (f(p + d) - f(p - d)) / 2d, over the
                // representable span (exact steps keep linear models exact).
                for m in members.iter_mut() {
                    m.2 = trial.perturb(&point, block, m.0, m.1, cq, cqd);
                }
                // Inputs of ports without feedthrough leave every output as it was: only the
                // residuals and rates are evaluated (the section loads on a flexible rotor).
                let outputs_move = block != 4
                    || members.iter().any(|m| {
                        let port = node.u_offsets.partition_point(|&o| o <= m.0) - 1;
                        node.input_feeds_outputs[port]
                    });
                let mut evaluate = |args: &FdArgs, y: &mut [f64], r: &mut [f64], g: &mut [f64]| {
                    if outputs_move {
                        fd_eval(node, t, args, y, r, g)
                    } else {
                        y.copy_from_slice(&point.y0);
                        fd_eval_dynamics(node, t, args, r, g)
                    }
                };
                let high = evaluate(&trial.as_view(), &mut y1, &mut r1, &mut g1);
                let low = match (&high, differences) {
                    (Err(_), _) | (Ok(()), Differences::Forward) => None,
                    (Ok(()), Differences::Central) => {
                        for m in members.iter_mut() {
                            m.2 -= trial.perturb(&point, block, m.0, -m.1, cq, cqd);
                        }
                        Some(evaluate(&trial.as_view(), &mut y2, &mut r2, &mut g2))
                    }
                };
                for m in &members {
                    trial.perturb(&point, block, m.0, 0.0, cq, cqd);
                }
                high.map_err(|e| fd_fail(node, t, e))?;
                if let Some(low) = low {
                    low.map_err(|e| fd_fail(node, t, e))?;
                }
                let (lo_y, lo_r, lo_g) = match differences {
                    Differences::Forward => (&point.y0, &point.r0, &point.g0),
                    Differences::Central => (&y2, &r2, &g2),
                };
                let (ry, rr, rg) = match block {
                    0 => (&mut jac.y_q, &mut jac.r_q, Some(&mut jac.g_q)),
                    1 => (&mut jac.y_qd, &mut jac.r_qd, Some(&mut jac.g_qd)),
                    2 | 5 => (&mut jac.y_qdd, &mut jac.r_qdd, None),
                    3 => (&mut jac.y_x, &mut jac.r_x, Some(&mut jac.g_x)),
                    _ => (&mut jac.y_u, &mut jac.r_u, Some(&mut jac.g_u)),
                };
                if let [(k, _, span)] = members[..] {
                    for a in 0..n_y {
                        ry[(a, k)] = (y1[a] - lo_y[a]) / span;
                    }
                    for a in 0..n_q {
                        rr[(a, k)] = (r1[a] - lo_r[a]) / span;
                    }
                    if let Some(rg) = rg {
                        for a in 0..n_x {
                            rg[(a, k)] = (g1[a] - lo_g[a]) / span;
                        }
                    }
                    continue;
                }
                // Several groups at once: a row of group g changed only through its member.
                let c = colouring
                    .as_ref()
                    .expect("colours of several entries need groups");
                for (j, m) in members.iter().enumerate() {
                    let g = groups
                        .and_then(|g| g[m.0])
                        .expect("coloured entries are grouped");
                    member_of_group[g] = Some(j);
                }
                let column = |row_group: Option<usize>| {
                    row_group
                        .and_then(|g| member_of_group[g])
                        .map(|j| (members[j].0, members[j].2))
                };
                for a in 0..n_y {
                    if let Some((k, span)) = column(c.outputs[a]) {
                        ry[(a, k)] = (y1[a] - lo_y[a]) / span;
                    }
                }
                for a in 0..n_q {
                    if let Some((k, span)) = column(c.coordinates[a]) {
                        rr[(a, k)] = (r1[a] - lo_r[a]) / span;
                    }
                }
                if let Some(rg) = rg {
                    for a in 0..n_x {
                        if let Some((k, span)) = column(c.states[a]) {
                            rg[(a, k)] = (g1[a] - lo_g[a]) / span;
                        }
                    }
                }
                member_of_group.fill(None);
            }
        }
        let inputs = match directional {
            Some(du) => InputPartials::Directional(Box::new(Directional {
                products: directional_products(node, t, &point, du, true)?,
                point,
            })),
            None => InputPartials::Full,
        };
        // Leave the node's outputs as they were at the trial point.
        reset_node(node, t, &self.u_all, &self.q_new, &self.qd_new, &self.z, nq)?;
        Ok(NodeLinearization { jac, inputs })
    }

    /// Newton matrix of the scaled residual with respect to the scaled unknowns (only the first
    /// `n_active` unknowns vary), assembled by the chain rule through the port connections from
    /// each subsystem's partial derivatives, and factored.
    fn refresh_jacobian(
        &mut self,
        t: f64,
        n_active: usize,
        initial: bool,
    ) -> Result<(), StepError> {
        let started = std::time::Instant::now();
        let result = self.assemble_and_factor(t, n_active, initial);
        self.stats.jacobians += 1;
        let elapsed = started.elapsed();
        self.stats.jacobian_nanos += elapsed.as_nanos() as u64;
        self.baseline_iterations = None;
        self.excess_iterations = 0;
        result
    }

    fn assemble_and_factor(
        &mut self,
        t: f64,
        n_active: usize,
        initial: bool,
    ) -> Result<(), StepError> {
        let n = n_active;
        let nq = self.n_q;
        let (cq, cqd, cx) = self.unknown_sensitivities(initial);
        let ny = self.y_all.len();
        let mut dy = Mat::<f64>::zeros(ny, n);
        let column = |g: usize| (g < n).then_some(g);
        let gather = |node: &Node, dy: &Mat<f64>| {
            let mut du = Mat::<f64>::zeros(node.u.len(), n);
            let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); node.u.len()];
            let mut used = vec![false; n];
            for &(s, d, l) in &node.copies {
                for c in 0..n {
                    for r in 0..l {
                        let v = dy[(s + r, c)];
                        if v != 0.0 {
                            du[(d - node.u.start + r, c)] = v;
                            rows[d - node.u.start + r].push((c, v));
                            used[c] = true;
                        }
                    }
                }
            }
            // Inputs usually depend on a few unknowns (the section motions of a rotor on the
            // turbine's coordinates only): the chain rule visits only those columns.
            let columns = (0..n).filter(|&c| used[c]).collect();
            InputSensitivity { du, rows, columns }
        };
        let mut chain = ChainRule {
            n,
            nq,
            cq,
            cqd,
            row: vec![0.0; n],
        };
        let mut blocks: Vec<Option<NodeLinearization>> =
            (0..self.nodes.len()).map(|_| None).collect();
        for &i in &self.order.clone() {
            let du = gather(&self.nodes[i], &dy);
            let lin = self.node_partials(i, t, Differences::Forward, Some(&du), Some((cq, cqd)))?;
            let node = &self.nodes[i];
            let jb = &lin.jac;
            let y_products = dense_products(lin.input_rows(Rows::Outputs, &jb.y_u), &du);
            let partials = RowPartials {
                q: &jb.y_q,
                qd: &jb.y_qd,
                qdd: Some(&jb.y_qdd),
                x: &jb.y_x,
                u: y_products.as_ref().map_or_else(
                    || lin.input_rows(Rows::Outputs, &jb.y_u),
                    InputRows::Products,
                ),
            };
            // Only the outputs that feed an input enter the chain rule.
            for a in 0..node.y.len() {
                if node.outputs_used[a] {
                    chain.accumulate(&mut dy, node.y.start + a, 1.0, a, &partials, node, &du);
                }
            }
            blocks[i] = Some(lin);
        }
        let mut jac = Mat::<f64>::zeros(n, n);
        for (i, block) in blocks.iter_mut().enumerate() {
            let du = gather(&self.nodes[i], &dy);
            let mut lin = block.take().expect("every node is linearized above");
            // A node whose inputs also come from nodes evaluated after it (no feedthrough from
            // them to its outputs) sees more of the unknowns in its residual than in its outputs:
            // its products along the input sensitivities are recomputed with all of them.
            let node = &mut self.nodes[i];
            if let InputPartials::Directional(d) = &mut lin.inputs
                && node.q.len() + node.x.len() > 0
                && (d.products.du != du.du || d.products.columns != du.columns)
            {
                d.products = directional_products(node, t, &d.point, &du, false)?;
                reset_node(node, t, &self.u_all, &self.q_new, &self.qd_new, &self.z, nq)?;
            }
            let node = &self.nodes[i];
            let jb = &lin.jac;
            let r_products = dense_products(lin.input_rows(Rows::Residuals, &jb.r_u), &du);
            let residual = RowPartials {
                q: &jb.r_q,
                qd: &jb.r_qd,
                qdd: Some(&jb.r_qdd),
                x: &jb.r_x,
                u: r_products.as_ref().map_or_else(
                    || lin.input_rows(Rows::Residuals, &jb.r_u),
                    InputRows::Products,
                ),
            };
            for a in 0..node.q.len() {
                if let Some(row) = column(node.q.start + a) {
                    chain.accumulate(&mut jac, row, 1.0, a, &residual, node, &du);
                }
            }
            // State equations x'(x) - g = 0: the scheme's dx'/dx on the diagonal, minus dg.
            let g_products = dense_products(lin.input_rows(Rows::Rates, &jb.g_u), &du);
            let rates = RowPartials {
                q: &jb.g_q,
                qd: &jb.g_qd,
                qdd: None,
                x: &jb.g_x,
                u: g_products
                    .as_ref()
                    .map_or_else(|| lin.input_rows(Rows::Rates, &jb.g_u), InputRows::Products),
            };
            for a in 0..node.x.len() {
                if let Some(row) = column(nq + node.x.start + a) {
                    jac[(row, row)] += cx;
                    chain.accumulate(&mut jac, row, -1.0, a, &rates, node, &du);
                }
            }
        }
        for r in 0..n {
            for c in 0..n {
                jac[(r, c)] *= self.z_scale[c] / self.r_scale[r];
            }
        }
        self.factor(jac, t)
    }

    fn factor(&mut self, jac: Mat<f64>, t: f64) -> Result<(), StepError> {
        let mut lu = Factored::new(jac, self.settings.single_precision_factors)
            .ok_or(StepError::Singular { t })?;
        lu.azimuth = self.rotor_azimuth.map_or(0.0, |k| self.q_new[k]);
        self.lu = Some(lu);
        Ok(())
    }

    /// Every coordinate's and state's `(subsystem name, spec)`, in the unknowns' order.
    #[allow(clippy::type_complexity)]
    fn variable_specs(
        &self,
    ) -> (
        Vec<(String, fwt_core::VariableSpec)>,
        Vec<(String, fwt_core::VariableSpec)>,
    ) {
        let (mut coordinates, mut states) = (Vec::new(), Vec::new());
        for node in &self.nodes {
            let name = node.sub.name().to_string();
            coordinates.extend(
                node.sub
                    .coordinates()
                    .iter()
                    .map(|v| (name.clone(), v.clone())),
            );
            states.extend(node.sub.states().iter().map(|v| (name.clone(), v.clone())));
        }
        (coordinates, states)
    }

    /// Finds the rotor's azimuth coordinate and the per-blade unknown triplets (see
    /// [`IntegratorSettings::rotate_stale_matrix`]).
    fn find_blade_triplets(&mut self) {
        let (coordinates, states) = self.variable_specs();
        self.rotor_azimuth = coordinates.iter().position(|(_, v)| v.name == "Azimuth");
        let nq = self.n_q;
        let mut triplets = crate::mbc::blade_triplets(&coordinates);
        triplets.extend(
            crate::mbc::blade_triplets(&states)
                .into_iter()
                .map(|t| t.map(|i| nq + i)),
        );
        // Rotating the unknowns between blades keeps the scaled matrix's form only when the
        // three copies are scaled alike.
        let same = |a: &[f64], t: &[usize; 3]| a[t[0]] == a[t[1]] && a[t[0]] == a[t[2]];
        triplets.retain(|t| same(&self.z_scale, t) && same(&self.r_scale, t));
        self.blade_triplets = triplets;
    }

    /// The blade-mixing matrix ([`crate::mbc::blade_mixing`]) of the rotor turned since its
    /// Newton matrix was factored, when the stale matrix is rotated.
    fn stale_rotation(&self, lu: &Factored) -> Option<[[f64; 3]; 3]> {
        let k = self.rotor_azimuth?;
        if !self.settings.rotate_stale_matrix || self.blade_triplets.is_empty() {
            return None;
        }
        let d = self.q_new[k] - lu.azimuth;
        (d != 0.0).then(|| crate::mbc::blade_mixing(d))
    }

    /// The unknowns (indices into the Newton unknowns: coordinates, then states) that are the
    /// same variable on blades 1, 2, 3, as [`IntegratorSettings::rotate_stale_matrix`] mixes
    /// them.
    pub fn blade_triplets(&self) -> &[[usize; 3]] {
        &self.blade_triplets
    }

    /// The scaled Newton matrix by finite differences of the whole residual (one evaluation per
    /// unknown), at the start of the next step from the current state: a check of the
    /// chain-rule assembly used by the integrator. Returns `(chain_rule, finite_difference)`.
    pub fn newton_matrix_check(&mut self) -> Result<(Mat<f64>, Mat<f64>), StepError> {
        if !self.initialized {
            self.initialize()?;
        }
        let h = self.settings.dt;
        let t = self.time() + h;
        let nq = self.n_q;
        self.z[..nq].clone_from_slice(&self.qdd);
        for k in 0..self.n_x {
            self.z[nq + k] = self.x[k] + h * self.xdot[k];
        }
        let n = self.z.len();
        self.kinematics_from_unknowns(false);
        self.evaluate(t)?;
        self.refresh_jacobian(t, n, false)?;
        let chain = match &self.lu {
            Some(lu) => lu.matrix.clone(),
            None => return Err(StepError::Singular { t }),
        };
        let base = self.r.clone();
        let mut fd = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            let z0 = self.z[j];
            let dz = 1e-6 * self.z_scale[j].max(z0.abs());
            self.z[j] = z0 + dz;
            self.kinematics_from_unknowns(false);
            let res = self.evaluate(t);
            self.z[j] = z0;
            res?;
            for i in 0..n {
                fd[(i, j)] = (self.r[i] - base[i]) / dz * self.z_scale[j];
            }
        }
        self.kinematics_from_unknowns(false);
        self.evaluate(t)?;
        self.lu = None;
        Ok((chain, fd))
    }

    /// The partial derivatives of all equations at the current converged state (at `t0` after
    /// [`Coordinator::initialize`], which this calls if needed), with the port couplings
    /// eliminated: see [`SystemJacobians`]. Subsystems without analytic Jacobians are
    /// differentiated by central differences. The state is not changed: stepping may continue.
    pub fn system_jacobians(&mut self) -> Result<SystemJacobians, StepError> {
        if !self.initialized {
            self.initialize()?;
        }
        let t = self.time();
        let (nq, nx) = (self.n_q, self.n_x);
        // Trial point = converged point, so every input holds its converged value.
        self.q_new.clone_from(&self.q);
        self.qd_new.clone_from(&self.qd);
        self.z[..nq].copy_from_slice(&self.qdd);
        self.z[nq..].copy_from_slice(&self.x);
        self.evaluate(t)?;
        let blocks: Vec<fwt_core::Jacobians> = (0..self.nodes.len())
            .map(|i| self.node_jacobians(i, t, Differences::Central))
            .collect::<Result<_, _>>()?;
        // Columns: q, q', q'', x.
        let nw = 3 * nq + nx;
        let ny = self.y_all.len();
        let mut dy = Mat::<f64>::zeros(ny, nw);
        // Derivatives of node rows (partials `p`, local row `a`) with respect to the columns.
        let total = |node: &Node, p: &RowPartials, du: &Mat<f64>, rows: usize| -> Mat<f64> {
            let mut out = Mat::<f64>::zeros(rows, nw);
            for a in 0..rows {
                for k in 0..node.q.len() {
                    let c = node.q.start + k;
                    out[(a, c)] += p.q[(a, k)];
                    out[(a, nq + c)] += p.qd[(a, k)];
                    if let Some(m) = p.qdd {
                        out[(a, 2 * nq + c)] += m[(a, k)];
                    }
                }
                for k in 0..node.x.len() {
                    out[(a, 3 * nq + node.x.start + k)] += p.x[(a, k)];
                }
            }
            if let InputRows::Full(m) = p.u
                && !node.u.is_empty()
                && rows > 0
            {
                out += m * du;
            }
            out
        };
        let gather = |node: &Node, dy: &Mat<f64>| -> Mat<f64> {
            let mut du = Mat::<f64>::zeros(node.u.len(), nw);
            for &(s, d, l) in &node.copies {
                for r in 0..l {
                    for c in 0..nw {
                        du[(d - node.u.start + r, c)] = dy[(s + r, c)];
                    }
                }
            }
            du
        };
        // Outputs in feedthrough order: an output's inputs are differentiated before it (an
        // input not fed through has no partial, so its driver's order does not matter).
        for &i in &self.order {
            let node = &self.nodes[i];
            let jb = &blocks[i];
            let du = gather(node, &dy);
            let partials = RowPartials {
                q: &jb.y_q,
                qd: &jb.y_qd,
                qdd: Some(&jb.y_qdd),
                x: &jb.y_x,
                u: InputRows::Full(&jb.y_u),
            };
            let rows = total(node, &partials, &du, node.y.len());
            for a in 0..node.y.len() {
                for c in 0..nw {
                    dy[(node.y.start + a, c)] = rows[(a, c)];
                }
            }
        }
        let mut r_all = Mat::<f64>::zeros(nq, nw);
        let mut g_all = Mat::<f64>::zeros(nx, nw);
        for (i, node) in self.nodes.iter().enumerate() {
            if node.q.is_empty() && node.x.is_empty() {
                continue;
            }
            let jb = &blocks[i];
            let du = gather(node, &dy);
            let residual = RowPartials {
                q: &jb.r_q,
                qd: &jb.r_qd,
                qdd: Some(&jb.r_qdd),
                x: &jb.r_x,
                u: InputRows::Full(&jb.r_u),
            };
            let rows = total(node, &residual, &du, node.q.len());
            for a in 0..node.q.len() {
                for c in 0..nw {
                    r_all[(node.q.start + a, c)] = rows[(a, c)];
                }
            }
            let rates = RowPartials {
                q: &jb.g_q,
                qd: &jb.g_qd,
                qdd: None,
                x: &jb.g_x,
                u: InputRows::Full(&jb.g_u),
            };
            let rows = total(node, &rates, &du, node.x.len());
            for a in 0..node.x.len() {
                for c in 0..nw {
                    g_all[(node.x.start + a, c)] = rows[(a, c)];
                }
            }
        }
        if let Some((k, _)) = r_all
            .col_iter()
            .chain(g_all.col_iter())
            .enumerate()
            .find(|(_, c)| c.iter().any(|v| !v.is_finite()))
        {
            let col = k % nw.max(1);
            let name = if col < 3 * nq {
                &self.names[col % nq.max(1)]
            } else {
                &self.names[nq + col - 3 * nq]
            };
            return Err(StepError::Subsystem {
                t,
                subsystem: name.split('.').next().unwrap_or("").to_string(),
                cause: SubsystemError::NonFinite {
                    what: format!("Jacobian column of `{name}`"),
                },
            });
        }
        let block = |m: &Mat<f64>, c0: usize, n: usize| m.subcols(c0, n).to_owned();
        let (coordinates, states) = self.variable_specs();
        let step_sampled_memory = self
            .nodes
            .iter()
            .filter(|n| !n.sub.allows_shorter_steps())
            .map(|n| n.sub.name().to_string())
            .collect();
        Ok(SystemJacobians {
            t,
            step_sampled_memory,
            q: self.q.clone(),
            qd: self.qd.clone(),
            qdd: self.qdd.clone(),
            x: self.x.clone(),
            coordinates,
            states,
            r_q: block(&r_all, 0, nq),
            r_qd: block(&r_all, nq, nq),
            r_qdd: block(&r_all, 2 * nq, nq),
            r_x: block(&r_all, 3 * nq, nx),
            g_q: block(&g_all, 0, nq),
            g_qd: block(&g_all, nq, nq),
            g_qdd: block(&g_all, 2 * nq, nq),
            g_x: block(&g_all, 3 * nq, nx),
        })
    }

    /// Newton iteration on the first `n_active` unknowns. Returns the iterations used. On
    /// return the last evaluation was made at the converged unknowns, so outputs are consistent.
    fn newton(&mut self, t: f64, n_active: usize, initial: bool) -> Result<usize, StepError> {
        let tol = self.settings.tolerance;
        let mut fresh = false;
        let mut last_norm = f64::INFINITY;
        let mut last_increment = f64::INFINITY;
        let mut iterations = 0;
        let mut history: Vec<(f64, bool)> = Vec::new();
        let mut refreshed_at: Option<usize> = None;
        // Accept a step on its predicted error without the residual evaluation that would
        // confirm it, except at every `verify_every`-th nominal step (which re-measures the
        // contraction the prediction uses), in substeps and in the consistent-acceleration
        // problems.
        let verify_every = self.settings.verify_every.max(1) as u64;
        let skip_final = !initial
            && verify_every > 1
            && !(self.tick + 1).is_multiple_of(verify_every)
            && (self.h - self.settings.dt).abs() <= 1e-15 * self.settings.dt;
        if self.lu.as_ref().is_some_and(|lu| lu.dim() != n_active) {
            self.lu = None;
        }
        loop {
            self.kinematics_from_unknowns(initial);
            self.evaluate(t)?;
            let r_norm = self.r[..n_active]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            // Converged when the residual is small, when the last update was, or when the
            // update times the contraction just observed, theta / (1 - theta) |dz| (Hairer and
            // Wanner's estimate of the error left in the unknowns), is. The last test ends the
            // iteration after one update when first-order states change a lot within a step
            // (so |dz| is large) but the frozen Jacobian still contracts by orders of magnitude.
            // A small update is accepted only when the residual fell with it: an update that is
            // small because the Newton matrix is wrong (stale, or a wrong analytic Jacobian) while
            // the residual grows is not convergence.
            history.push((r_norm, fresh));
            if iterations > 0 {
                let theta = r_norm / last_norm;
                if !initial {
                    self.last_contraction = theta;
                }
                if r_norm <= tol
                    || (theta < 1.0
                        && (last_increment <= tol
                            || (theta < 0.5 && theta / (1.0 - theta) * last_increment <= tol)))
                {
                    self.last_iterations = iterations;
                    self.account_iterations(iterations, refreshed_at, initial, n_active);
                    return Ok(iterations);
                }
            }
            if iterations >= self.settings.max_iterations {
                let (k, v) =
                    self.r[..n_active]
                        .iter()
                        .enumerate()
                        .fold((0, 0.0f64), |(bk, bv), (k, v)| {
                            if v.abs() > bv { (k, v.abs()) } else { (bk, bv) }
                        });
                let history = history
                    .iter()
                    .map(|(r, refreshed)| format!("{r:.2e}{}", if *refreshed { "*" } else { "" }))
                    .collect::<Vec<_>>()
                    .join(" ");
                return Err(StepError::NotConverged {
                    t,
                    iterations,
                    worst: self.names[k].clone(),
                    value: v,
                    history,
                });
            }
            // A stale Jacobian that contracts poorly is refreshed once per step. An iteration
            // with the stale matrix costs one residual evaluation, a refresh hundreds: a stale
            // matrix is kept while it contracts by `STALE_CONTRACTION` or better per iteration,
            // up to `STALE_ITERATIONS`. The first update is judged only by whether the residual fell:
            // it starts from the predictor, whose error in strongly nonlinear states (dynamic
            // stall) a stale and a fresh matrix resolve alike, and contracts fully after it.
            let contraction = r_norm / last_norm;
            if self.lu.is_none()
                || (!fresh
                    && iterations > 0
                    && (contraction > STALE_GROWTH
                        || (iterations >= 2 && contraction > STALE_CONTRACTION)
                        || iterations >= STALE_ITERATIONS))
            {
                self.refresh_jacobian(t, n_active, initial)?;
                fresh = true;
                refreshed_at = Some(iterations);
            }
            let previous_norm = last_norm;
            let r_norm_now = r_norm;
            last_norm = r_norm;
            for i in 0..n_active {
                self.rhs[(i, 0)] = -self.r[i];
            }
            let lu = self.lu.as_ref().expect("factored above");
            // A turning rotor's stale matrix: J(psi) = S J(psi_0) S^T, so
            // dz = S J(psi_0)^-1 S^T rhs.
            let rotation = self.stale_rotation(lu);
            if let Some(s) = &rotation {
                mix_blades(&self.blade_triplets, s, true, &mut self.rhs, n_active);
            }
            lu.solve_in_place(self.rhs.as_mut().subrows_mut(0, n_active));
            if let Some(s) = &rotation {
                mix_blades(&self.blade_triplets, s, false, &mut self.rhs, n_active);
            }
            let dz = &self.rhs;
            let mut dz_norm = 0.0f64;
            for j in 0..n_active {
                let d = dz[(j, 0)];
                self.z[j] += d * self.z_scale[j];
                dz_norm = dz_norm.max(d.abs());
            }
            if !dz_norm.is_finite() {
                return Err(StepError::Singular { t });
            }
            let previous_increment = last_increment;
            last_increment = dz_norm;
            iterations += 1;
            self.stats.newton_iterations += 1;
            if skip_final {
                // The error left after this update, theta / (1 - theta) |dz|, with theta the
                // contraction of this step's increments, or after its first update the residual
                // contraction measured at the last confirmed step.
                let theta = if iterations >= 2 {
                    dz_norm / previous_increment
                } else {
                    self.last_contraction
                };
                let residual_fell = iterations < 2 || r_norm_now < previous_norm;
                if residual_fell && theta < 0.5 && theta / (1.0 - theta) * dz_norm <= tol {
                    self.kinematics_from_unknowns(initial);
                    self.last_iterations = iterations;
                    self.account_iterations(iterations, refreshed_at, initial, n_active);
                    return Ok(iterations);
                }
            }
        }
    }

    /// The refresh policy's bookkeeping after a converged Newton iteration: a matrix that needs
    /// more iterations than just after its refresh is refreshed at the next step once those
    /// extra iterations exceed [`REFRESH_PAYBACK_PER_UNKNOWN`] per unknown (a rigid turbine whose
    /// first matrix is mediocre for the whole run; a rotating flexible rotor refreshes on
    /// contraction long before).
    fn account_iterations(
        &mut self,
        iterations: usize,
        refreshed_at: Option<usize>,
        initial: bool,
        n_active: usize,
    ) {
        if initial {
            return;
        }
        let since_refresh = iterations - refreshed_at.unwrap_or(0);
        match self.baseline_iterations {
            None => self.baseline_iterations = Some(since_refresh),
            Some(b) => {
                self.excess_iterations += iterations.saturating_sub(b);
                if self.excess_iterations as f64 > REFRESH_PAYBACK_PER_UNKNOWN * n_active as f64 {
                    self.lu = None;
                }
            }
        }
    }

    /// Computes consistent initial accelerations and state rates; runs the discrete updates at t0.
    pub fn initialize(&mut self) -> Result<(), StepError> {
        let t = self.time();
        let nq = self.n_q;
        self.z[nq..].clone_from_slice(&self.x);
        self.z[..nq].fill(0.0);
        self.kinematics_from_unknowns(true);
        self.evaluate(t)?;
        self.discrete_updates(t, true)?;
        if nq > 0 {
            self.lu = None;
            self.newton(t, nq, true)?;
            self.lu = None;
        } else {
            self.evaluate(t)?;
        }
        self.qdd.copy_from_slice(&self.z[..nq]);
        self.acc_like.clone_from(&self.qdd);
        self.xdot.clone_from(&self.g_x);
        self.initialized = true;
        Ok(())
    }

    fn discrete_updates(&mut self, t: f64, at_start: bool) -> Result<(), StepError> {
        let mut coarse = false;
        for i in 0..self.nodes.len() {
            let node = &mut self.nodes[i];
            let Some(k) = node.period_ticks else { continue };
            if at_start || self.tick.is_multiple_of(k) {
                let u = PortValues::new(&self.u_all[node.u.clone()], &node.u_offsets);
                if let Err(e) = node.sub.update_discrete(t, u) {
                    return Err(self.sub_err(i, t, e));
                }
                coarse |= k > 1;
            }
        }
        if coarse && !at_start {
            self.restart_after_jump(t)?;
        }
        Ok(())
    }

    /// After held outputs jumped at a sample instant `t`, the right-hand sides jump too: the BDF2
    /// history and the generalized-alpha acceleration variable would carry the pre-jump
    /// derivatives into the next step (an O(h) error per jump, so first order overall). Restart
    /// both from the post-jump state: consistent accelerations are re-solved and the BDF2 history
    /// is replaced by the one consistent with the new derivatives (`x_{n-1} = x_n - h x'_n+`).
    /// Done for samples coarser than the step only: when a controller samples every step, its
    /// zero-order hold is itself first order in the step and a restart would double the cost.
    fn restart_after_jump(&mut self, t: f64) -> Result<(), StepError> {
        let nq = self.n_q;
        self.predictor_history = false;
        self.z[nq..].clone_from_slice(&self.x);
        self.z[..nq].clone_from_slice(&self.qdd);
        if nq > 0 {
            std::mem::swap(&mut self.lu, &mut self.lu_accelerations);
            let solved = self.newton(t, nq, true);
            std::mem::swap(&mut self.lu, &mut self.lu_accelerations);
            solved?;
            self.qdd.copy_from_slice(&self.z[..nq]);
            self.acc_like.clone_from(&self.qdd);
        } else {
            self.kinematics_from_unknowns(true);
            self.evaluate(t)?;
        }
        let h = self.settings.dt;
        for k in 0..self.n_x {
            self.xdot[k] = self.g_x[k];
            self.x_prev[k] = self.x[k] - h * self.g_x[k];
        }
        Ok(())
    }

    /// Advances one nominal step `dt`. A step whose Newton iteration fails is retried as two
    /// halves (each half again, down to `dt / 2^max_step_halvings`) when every subsystem allows
    /// shorter steps; discrete subsystems are updated at the end of the nominal step either way.
    /// The retries are counted in [`SolverStats::retried_steps`], listed by
    /// [`Coordinator::retries`] and written in the `NumSubSteps` channel.
    pub fn step(&mut self) -> Result<(), StepError> {
        if !self.initialized {
            self.initialize()?;
        }
        let dt = self.settings.dt;
        let start = self.time();
        self.last_substeps = 1;
        if let Err(first) = self.advance(dt) {
            let allowed = self.settings.max_step_halvings > 0
                && self.nodes.iter().all(|n| n.sub.allows_shorter_steps());
            if !allowed {
                return Err(first);
            }
            self.last_substeps = 0;
            if let Err(last) = self.substeps(dt, 1) {
                // The state stays at the last converged substep; `time()` says where.
                return Err(StepError::RetriesFailed {
                    first: Box::new(first),
                    last: Box::new(last),
                    halvings: self.settings.max_step_halvings,
                });
            }
            self.stats.retried_steps += 1;
            self.retries.push((start, self.last_substeps));
            // BDF2's history has unequal steps now: restart it with backward Euler.
            self.first_step = true;
            self.lu = None;
            self.h = dt;
        }
        self.sub_offset = 0.0;
        self.tick += 1;
        self.stats.steps += 1;
        let t = self.time();
        self.discrete_updates(t, false)
    }

    /// Covers a failed interval `h` by two steps of `h/2`, halving again where one fails.
    fn substeps(&mut self, h: f64, depth: usize) -> Result<(), StepError> {
        let half = 0.5 * h;
        for _ in 0..2 {
            self.first_step = true;
            self.lu = None;
            match self.advance(half) {
                Ok(()) => self.last_substeps += 1,
                Err(e) if depth >= self.settings.max_step_halvings => return Err(e),
                Err(_) => self.substeps(half, depth + 1)?,
            }
        }
        Ok(())
    }

    /// One step of length `h` from the converged state; commits it only when Newton converged.
    fn advance(&mut self, h: f64) -> Result<(), StepError> {
        if (h - self.h).abs() > 1e-15 * h {
            self.h = h;
            self.lu = None;
            self.predictor_history = false;
        }
        let t = self.time() + h;
        let nq = self.n_q;
        for i in 0..self.nodes.len() {
            if let Err(e) = self.nodes[i].sub.begin_step(t, h) {
                return Err(self.sub_err(i, t, e));
            }
        }
        // Predictor: accelerations extrapolated linearly and states by the second-order
        // Adams-Bashforth formula from the last two steps (constant acceleration and explicit
        // Euler after a start or restart). A closer start saves Newton iterations, and with a
        // stale Newton matrix the error left after each iteration is proportional to it.
        if self.predictor_history {
            for k in 0..nq {
                self.z[k] = 2.0 * self.qdd[k] - self.qdd_prev[k];
            }
            for k in 0..self.n_x {
                self.z[nq + k] = self.x[k] + h * (1.5 * self.xdot[k] - 0.5 * self.xdot_prev[k]);
            }
        } else {
            self.z[..nq].clone_from_slice(&self.qdd);
            for k in 0..self.n_x {
                self.z[nq + k] = self.x[k] + h * self.xdot[k];
            }
        }
        let n = self.z.len();
        self.newton(t, n, false)?;
        // Commit.
        std::mem::swap(&mut self.qdd_prev, &mut self.qdd);
        std::mem::swap(&mut self.xdot_prev, &mut self.xdot);
        self.predictor_history = true;
        self.qdd.copy_from_slice(&self.z[..nq]);
        self.acc_like.clone_from(&self.a_new);
        self.q.clone_from(&self.q_new);
        self.qd.clone_from(&self.qd_new);
        std::mem::swap(&mut self.x_prev, &mut self.x);
        self.x.copy_from_slice(&self.z[nq..]);
        self.xdot.clone_from(&self.xdot_target);
        if self.first_step && self.n_x > 0 {
            // The BDF2 start changes dx'/dx: the factored Newton matrix is stale.
            self.lu = None;
        }
        self.first_step = false;
        self.sub_offset += h;
        for i in 0..self.nodes.len() {
            let node = &mut self.nodes[i];
            let state = node.state_view(t, &self.q, &self.qd, &self.qdd, &self.x);
            let u = PortValues::new(&self.u_all[node.u.clone()], &node.u_offsets);
            if let Err(e) = node.sub.end_step(&state, u) {
                return Err(self.sub_err(i, t, e));
            }
        }
        Ok(())
    }

    /// The energy reports ([`Subsystem::energy`]) of the subsystems that give one, at the
    /// current converged state with its converged inputs, as `(subsystem name, report)`.
    pub fn energy(&mut self) -> Result<Vec<(String, fwt_core::EnergyReport)>, StepError> {
        let t = self.time();
        let mut reports = Vec::new();
        for i in 0..self.nodes.len() {
            let node = &mut self.nodes[i];
            let state = node.state_view(t, &self.q, &self.qd, &self.qdd, &self.x);
            let u = PortValues::new(&self.u_all[node.u.clone()], &node.u_offsets);
            match node.sub.energy(&state, u) {
                Ok(Some(r)) => reports.push((node.sub.name().to_string(), r)),
                Ok(None) => {}
                Err(e) => return Err(self.sub_err(i, t, e)),
            }
        }
        Ok(reports)
    }

    /// Writes every channel's value at the current converged state.
    pub fn write_channels(&mut self, values: &mut [f64]) {
        let t = self.time();
        for node in &mut self.nodes {
            let state = node.state_view(t, &self.q, &self.qd, &self.qdd, &self.x);
            let u = PortValues::new(&self.u_all[node.u.clone()], &node.u_offsets);
            node.sub
                .write_channels(&state, u, &mut values[node.channels.clone()]);
        }
        let n = values.len();
        values[n - 2] = self.last_iterations as f64;
        values[n - 1] = self.last_substeps as f64;
    }
}

/// `v <- S v` (or `S^T v`) on every blade triplet inside the first `n` unknowns.
fn mix_blades(
    triplets: &[[usize; 3]],
    s: &[[f64; 3]; 3],
    transpose: bool,
    v: &mut Mat<f64>,
    n: usize,
) {
    for t in triplets {
        if t.iter().any(|&i| i >= n) {
            continue;
        }
        let old = [v[(t[0], 0)], v[(t[1], 0)], v[(t[2], 0)]];
        for b in 0..3 {
            v[(t[b], 0)] = (0..3)
                .map(|c| if transpose { s[c][b] } else { s[b][c] } * old[c])
                .sum();
        }
    }
}

/// The factored Newton matrix: dense partial-pivoting LU, or a sparse LU (faer, COLAMD ordering,
/// sequential) when the matrix is large and mostly zero — an assembly with a rotor's aerodynamic
/// states is block-diagonal in them apart from a few coupling rows and columns (rotor speed,
/// torque): 870 non-zeros of 85 264 for the start-up case, so a sparse solve costs a small
/// fraction of the dense one. Sequential on purpose: rayon's dispatch costs more than such a
/// solve (measured: 4.9 s per 300 s run with the default parallelism, 3.6 s sequential, 4.35 s
/// dense).
struct Factored {
    kind: FactoredKind,
    /// The matrix factored (kept for checkpoints, which refactor it on resume, and for checks).
    matrix: Mat<f64>,
    /// The rotor azimuth (rad) it was assembled at (0 without a rotor).
    azimuth: f64,
}

enum FactoredKind {
    Dense(PartialPivLu<f64>),
    /// Single-precision factors and the solve's right-hand side buffer.
    DenseSingle(PartialPivLu<f32>, std::cell::RefCell<Mat<f32>>),
    Sparse(Box<SparseLu>),
}

struct SparseLu {
    symbolic: faer::sparse::linalg::lu::SymbolicLu<usize>,
    numeric: faer::sparse::linalg::lu::NumericLu<usize, f64>,
    /// Scratch of the solves, allocated once.
    scratch: std::cell::RefCell<faer::dyn_stack::MemBuffer>,
    n: usize,
}

/// Dense Newton matrices from this many unknowns are factored in single precision when
/// [`IntegratorSettings::single_precision_factors`] is set.
pub const SINGLE_PRECISION_MIN_UNKNOWNS: usize = 128;

/// Sparse factorisation from this many unknowns, when at most this fraction is non-zero.
const SPARSE_MIN_UNKNOWNS: usize = 96;
const SPARSE_MAX_DENSITY: f64 = 0.15;

impl SparseLu {
    fn new(jac: &Mat<f64>) -> Option<Self> {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::linalg::lu::{NumericLu, factorize_symbolic_lu};
        let n = jac.nrows();
        let mut entries = Vec::new();
        for c in 0..n {
            for r in 0..n {
                let v = jac[(r, c)];
                if v != 0.0 {
                    entries.push(Triplet::new(r, c, v));
                }
            }
        }
        if (entries.len() as f64) > SPARSE_MAX_DENSITY * (n * n) as f64 {
            return None;
        }
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &entries).ok()?;
        let symbolic = factorize_symbolic_lu(m.symbolic(), Default::default()).ok()?;
        let mut numeric = NumericLu::new();
        let mut work = MemBuffer::try_new(
            symbolic.factorize_numeric_lu_scratch::<f64>(faer::Par::Seq, Default::default()),
        )
        .ok()?;
        symbolic
            .factorize_numeric_lu(
                &mut numeric,
                m.as_ref(),
                faer::Par::Seq,
                MemStack::new(&mut work),
                Default::default(),
            )
            .ok()?;
        let scratch =
            MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, faer::Par::Seq)).ok()?;
        Some(SparseLu {
            symbolic,
            numeric,
            scratch: std::cell::RefCell::new(scratch),
            n,
        })
    }

    fn solve_in_place(&self, x: faer::MatMut<'_, f64>) {
        use faer::sparse::linalg::lu::LuRef;
        let mut scratch = self.scratch.borrow_mut();
        LuRef::new_unchecked(&self.symbolic, &self.numeric).solve_in_place_with_conj(
            faer::Conj::No,
            x,
            faer::Par::Seq,
            faer::dyn_stack::MemStack::new(&mut scratch),
        );
    }
}

impl Factored {
    /// `None` when the matrix is singular (a zero or non-finite pivot). `single`: dense factors
    /// of a large matrix in single precision ([`IntegratorSettings::single_precision_factors`]).
    fn new(jac: Mat<f64>, single: bool) -> Option<Self> {
        let n = jac.nrows();
        // A structurally or numerically singular sparse factorisation fails; the dense LU decides.
        if n >= SPARSE_MIN_UNKNOWNS
            && let Some(lu) = SparseLu::new(&jac)
        {
            return Some(Factored {
                kind: FactoredKind::Sparse(Box::new(lu)),
                matrix: jac,
                azimuth: 0.0,
            });
        }
        if single && n >= SINGLE_PRECISION_MIN_UNKNOWNS {
            let in_range = (0..n).all(|c| (0..n).all(|r| jac[(r, c)].abs() < 1e30));
            if in_range {
                let lu = Mat::<f32>::from_fn(n, n, |r, c| jac[(r, c)] as f32).partial_piv_lu();
                let ok = (0..n).all(|i| {
                    let d = lu.U()[(i, i)];
                    d.is_finite() && d.abs() > 1e-30
                });
                if ok {
                    return Some(Factored {
                        kind: FactoredKind::DenseSingle(
                            lu,
                            std::cell::RefCell::new(Mat::zeros(n, 1)),
                        ),
                        matrix: jac,
                        azimuth: 0.0,
                    });
                }
            }
        }
        let lu = jac.partial_piv_lu();
        let ok = (0..n).all(|i| {
            let d = lu.U()[(i, i)];
            d.is_finite() && d.abs() > 1e-300
        });
        ok.then_some(Factored {
            kind: FactoredKind::Dense(lu),
            matrix: jac,
            azimuth: 0.0,
        })
    }

    fn dim(&self) -> usize {
        match &self.kind {
            FactoredKind::Dense(lu) => lu.U().nrows(),
            FactoredKind::DenseSingle(lu, _) => lu.U().nrows(),
            FactoredKind::Sparse(lu) => lu.n,
        }
    }

    /// Overwrites `rhs` with the solution (no allocation: once per Newton iteration).
    fn solve_in_place(&self, rhs: faer::MatMut<'_, f64>) {
        match &self.kind {
            FactoredKind::Dense(lu) => lu.solve_in_place(rhs),
            FactoredKind::DenseSingle(lu, buffer) => {
                let mut rhs = rhs;
                let mut b = buffer.borrow_mut();
                for i in 0..rhs.nrows() {
                    b[(i, 0)] = rhs[(i, 0)] as f32;
                }
                lu.solve_in_place(b.as_mut());
                for i in 0..rhs.nrows() {
                    rhs[(i, 0)] = f64::from(b[(i, 0)]);
                }
            }
            FactoredKind::Sparse(lu) => lu.solve_in_place(rhs),
        }
    }
}

/// Partial derivatives of one block of rows (outputs, residuals or state rates) of a subsystem.
struct RowPartials<'a> {
    q: &'a Mat<f64>,
    qd: &'a Mat<f64>,
    qdd: Option<&'a Mat<f64>>,
    x: &'a Mat<f64>,
    u: InputRows<'a>,
}

/// The input part of [`RowPartials`]: `d/du` (rows x inputs), or its products with the input
/// sensitivities (rows x unknowns).
#[derive(Clone, Copy)]
enum InputRows<'a> {
    Full(&'a Mat<f64>),
    Products(&'a Mat<f64>),
}

/// Which rows of a node.
#[derive(Clone, Copy)]
enum Rows {
    Outputs,
    Residuals,
    Rates,
}

/// A node's partial derivatives for the chain rule.
struct NodeLinearization {
    /// With the input blocks empty when the inputs are [`InputPartials::Directional`].
    jac: fwt_core::Jacobians,
    inputs: InputPartials,
}

enum InputPartials {
    /// `y_u`, `r_u`, `g_u` of `jac`.
    Full,
    /// Finite differences along the columns of the input sensitivities.
    Directional(Box<Directional>),
}

/// The products of a node's input partials with its input sensitivities, and the point they
/// were differentiated at (kept to redo them with more columns).
struct Directional {
    products: DirectionalProducts,
    point: FdPoint,
}

/// `d(y, r, g)/du du` for the columns `columns` of `du` (other columns zero).
struct DirectionalProducts {
    y: Mat<f64>,
    r: Mat<f64>,
    g: Mat<f64>,
    du: Mat<f64>,
    columns: Vec<usize>,
}

impl NodeLinearization {
    fn input_rows<'a>(&'a self, rows: Rows, full: &'a Mat<f64>) -> InputRows<'a> {
        match &self.inputs {
            InputPartials::Full => InputRows::Full(full),
            InputPartials::Directional(d) => InputRows::Products(match rows {
                Rows::Outputs => &d.products.y,
                Rows::Residuals => &d.products.r,
                Rows::Rates => &d.products.g,
            }),
        }
    }
}

/// The point a node is differentiated at, with its outputs, residuals and rates there.
struct FdPoint {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    y0: Vec<f64>,
    r0: Vec<f64>,
    g0: Vec<f64>,
    /// Nominal size of each input (the finite-difference step is `1e-7` of it or of the value).
    input_nominal: Vec<f64>,
}

/// Arguments of one evaluation of a node.
struct FdArgs<'a> {
    q: &'a [f64],
    qd: &'a [f64],
    qdd: &'a [f64],
    x: &'a [f64],
    u: &'a [f64],
}

/// A mutable copy of a point's arguments, perturbed one entry or one direction at a time.
struct FdTrial {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
}

impl FdTrial {
    /// Entry `k` of block `which` (0 `q`, 1 `q'`, 2 `q''`, 3 `x`, 4 `u`).
    fn entry(&mut self, which: usize, k: usize) -> &mut f64 {
        match which {
            0 => &mut self.q[k],
            1 => &mut self.qd[k],
            2 => &mut self.qdd[k],
            3 => &mut self.x[k],
            _ => &mut self.u[k],
        }
    }
    /// Sets entry `k` of block `block` (0 `q`, 1 `q'`, 2 `q''`, 3 `x`, 4 `u`; 5 coordinate `k`
    /// along its Newton direction `(cq, cqd, 1) d`) to its value at `point` plus `d`; returns the
    /// representable change of the entry (of `q''` for block 5). `d = 0` restores it.
    fn perturb(
        &mut self,
        point: &FdPoint,
        block: usize,
        k: usize,
        d: f64,
        cq: f64,
        cqd: f64,
    ) -> f64 {
        if block == 5 {
            self.q[k] = point.q[k] + cq * d;
            self.qd[k] = point.qd[k] + cqd * d;
            self.qdd[k] = point.qdd[k] + d;
            return self.qdd[k] - point.qdd[k];
        }
        let base = match block {
            0 => point.q[k],
            1 => point.qd[k],
            2 => point.qdd[k],
            3 => point.x[k],
            _ => point.u[k],
        };
        let entry = self.entry(block, k);
        *entry = base + d;
        *entry - base
    }

    fn as_view(&self) -> FdArgs<'_> {
        FdArgs {
            q: &self.q,
            qd: &self.qd,
            qdd: &self.qdd,
            x: &self.x,
            u: &self.u,
        }
    }
}

impl FdPoint {
    fn clone_inputs(&self) -> FdTrial {
        FdTrial {
            q: self.q.clone(),
            qd: self.qd.clone(),
            qdd: self.qdd.clone(),
            x: self.x.clone(),
            u: self.u.clone(),
        }
    }
}

/// A subsystem's [`fwt_core::DifferenceGroups`] with dense group numbers, kept only when no row
/// the coordinator needs is shared (see [`Colouring::of`]).
#[derive(Clone, Debug)]
struct Colouring {
    n_groups: usize,
    coordinates: Vec<Option<usize>>,
    states: Vec<Option<usize>>,
    inputs: Vec<Option<usize>>,
    outputs: Vec<Option<usize>>,
}

impl Colouring {
    /// The colouring of a subsystem whose declared groups have the right sizes and leave no
    /// needed row shared: every coordinate and state grouped, and every output entry that feeds
    /// an input (`output_used`). `Err` names a size mismatch (a subsystem bug).
    fn of(
        groups: Option<fwt_core::DifferenceGroups>,
        n_q: usize,
        n_x: usize,
        n_u: usize,
        output_used: &[bool],
    ) -> Result<Option<Colouring>, String> {
        let Some(g) = groups else { return Ok(None) };
        let sizes = [
            (g.coordinates.len(), n_q, "coordinates"),
            (g.states.len(), n_x, "states"),
            (g.inputs.len(), n_u, "input entries"),
            (g.outputs.len(), output_used.len(), "output entries"),
        ];
        for (got, want, what) in sizes {
            if got != want {
                return Err(format!(
                    "difference groups for {got} {what}, expected {want}"
                ));
            }
        }
        let needed_shared = g.coordinates.iter().any(Option::is_none)
            || g.states.iter().any(Option::is_none)
            || g.outputs
                .iter()
                .zip(output_used)
                .any(|(o, &used)| used && o.is_none());
        if needed_shared {
            return Ok(None);
        }
        let mut dense: HashMap<u32, usize> = HashMap::new();
        let mut map = |v: &[Option<u32>]| -> Vec<Option<usize>> {
            v.iter()
                .map(|o| {
                    o.map(|id| {
                        let next = dense.len();
                        *dense.entry(id).or_insert(next)
                    })
                })
                .collect()
        };
        let coordinates = map(&g.coordinates);
        let states = map(&g.states);
        let inputs = map(&g.inputs);
        let outputs = map(&g.outputs);
        Ok(Some(Colouring {
            n_groups: dense.len(),
            coordinates,
            states,
            inputs,
            outputs,
        }))
    }
}

/// Entries perturbed together by finite differences: every shared (or ungrouped) entry alone,
/// and the `i`-th entry of every group together.
fn colours(groups: Option<&[Option<usize>]>, count: usize) -> Vec<Vec<usize>> {
    let Some(groups) = groups else {
        return (0..count).map(|k| vec![k]).collect();
    };
    let mut result: Vec<Vec<usize>> = Vec::new();
    let mut rank: HashMap<usize, usize> = HashMap::new();
    let mut grouped: Vec<Vec<usize>> = Vec::new();
    for (k, g) in groups.iter().enumerate().take(count) {
        match g {
            None => result.push(vec![k]),
            Some(g) => {
                let r = rank.entry(*g).or_insert(0);
                if grouped.len() <= *r {
                    grouped.push(Vec::new());
                }
                grouped[*r].push(k);
                *r += 1;
            }
        }
    }
    result.extend(grouped);
    result
}

/// Residuals and rates of `node` alone (for a node with coordinates or states), its outputs
/// not evaluated.
fn fd_eval_dynamics(
    node: &mut Node,
    t: f64,
    a: &FdArgs,
    r: &mut [f64],
    g: &mut [f64],
) -> Result<(), SubsystemError> {
    if node.q.len() + node.x.len() > 0 {
        let state = StateView {
            t,
            q: a.q,
            qd: a.qd,
            qdd: a.qdd,
            x: a.x,
        };
        node.sub.dynamics(
            &state,
            PortValues::new(a.u, &node.u_offsets),
            DynamicsOut {
                residual: r,
                xdot: g,
            },
        )?;
    }
    Ok(())
}

/// Outputs, then (for a node with coordinates or states) residuals and rates of `node` alone.
fn fd_eval(
    node: &mut Node,
    t: f64,
    a: &FdArgs,
    y: &mut [f64],
    r: &mut [f64],
    g: &mut [f64],
) -> Result<(), SubsystemError> {
    let state = StateView {
        t,
        q: a.q,
        qd: a.qd,
        qdd: a.qdd,
        x: a.x,
    };
    node.sub.outputs(
        &state,
        PortValues::new(a.u, &node.u_offsets),
        PortValuesMut::new(y, &node.y_offsets),
    )?;
    fd_eval_dynamics(node, t, a, r, g)
}

fn fd_fail(node: &Node, t: f64, e: SubsystemError) -> StepError {
    StepError::Subsystem {
        t,
        subsystem: node.sub.name().to_string(),
        cause: e,
    }
}

/// Forward differences of a node's outputs (when `outputs`), residuals and rates along each
/// used column of `du`: the step `eps` makes the largest component of `eps du` relative to its
/// input's finite-difference step (`1e-7` of the nominal size or of the value) equal to one.
fn directional_products(
    node: &mut Node,
    t: f64,
    point: &FdPoint,
    du: &InputSensitivity,
    outputs: bool,
) -> Result<DirectionalProducts, StepError> {
    let (n_q, n_x, n_y) = (node.q.len(), node.x.len(), node.y.len());
    let n = du.du.ncols();
    let mut products = DirectionalProducts {
        y: Mat::zeros(if outputs { n_y } else { 0 }, n),
        r: Mat::zeros(n_q, n),
        g: Mat::zeros(n_x, n),
        du: du.du.clone(),
        columns: du.columns.clone(),
    };
    let (mut y1, mut r1, mut g1) = (vec![0.0; n_y], vec![0.0; n_q], vec![0.0; n_x]);
    let mut trial = point.clone_inputs();
    for &c in &du.columns {
        let mut ratio = 0.0f64;
        for b in 0..point.u.len() {
            let v = du.du[(b, c)];
            if v != 0.0 {
                let step = 1e-7 * point.input_nominal[b].max(point.u[b].abs());
                ratio = ratio.max(v.abs() / step);
            }
        }
        if !(ratio > 0.0 && ratio.is_finite()) {
            continue;
        }
        let eps = 1.0 / ratio;
        for b in 0..point.u.len() {
            trial.u[b] = point.u[b] + eps * du.du[(b, c)];
        }
        fd_eval(node, t, &trial.as_view(), &mut y1, &mut r1, &mut g1)
            .map_err(|e| fd_fail(node, t, e))?;
        let difference = |m: &mut Mat<f64>, high: &[f64], low: &[f64]| {
            for (a, (h, l)) in high.iter().zip(low).enumerate() {
                m[(a, c)] = (h - l) / eps;
            }
        };
        if outputs {
            difference(&mut products.y, &y1, &point.y0);
        }
        difference(&mut products.r, &r1, &point.r0);
        difference(&mut products.g, &g1, &point.g0);
    }
    Ok(products)
}

/// Evaluates a finite-difference node once more at its trial point, so that whatever it keeps
/// from its last evaluation is what the coordinator's own evaluation left there.
fn reset_node(
    node: &mut Node,
    t: f64,
    u_all: &[f64],
    q_new: &[f64],
    qd_new: &[f64],
    z: &[f64],
    nq: usize,
) -> Result<(), StepError> {
    let (n_q, n_x, n_y) = (node.q.len(), node.x.len(), node.y.len());
    let (mut y, mut r, mut g) = (vec![0.0; n_y], vec![0.0; n_q], vec![0.0; n_x]);
    let args = FdArgs {
        q: &q_new[node.q.clone()],
        qd: &qd_new[node.q.clone()],
        qdd: &z[node.q.clone()],
        x: &z[nq + node.x.start..nq + node.x.end],
        u: &u_all[node.u.clone()],
    };
    fd_eval(node, t, &args, &mut y, &mut r, &mut g).map_err(|e| fd_fail(node, t, e))
}

/// The chain rule from a subsystem's partial derivatives to derivatives with respect to the
/// step's unknowns (`n` active; `dq/dq'' = cq`, `dq'/dq'' = cqd`).
struct ChainRule {
    n: usize,
    nq: usize,
    cq: f64,
    cqd: f64,
    /// One row of the target, accumulated before it is added (the targets are column-major).
    row: Vec<f64>,
}

impl ChainRule {
    /// Adds `sign` times the total derivative of local row `a` to `target[row, ..]`; `du` holds
    /// the derivatives of the subsystem's inputs with respect to the unknowns.
    #[allow(clippy::too_many_arguments)]
    fn accumulate(
        &mut self,
        target: &mut Mat<f64>,
        row: usize,
        sign: f64,
        a: usize,
        p: &RowPartials,
        node: &Node,
        du: &InputSensitivity,
    ) {
        let n = self.n;
        let acc = &mut self.row;
        for k in 0..node.q.len() {
            let c = node.q.start + k;
            if c < n {
                let qdd = p.qdd.map_or(0.0, |m| m[(a, k)]);
                acc[c] += sign * (p.q[(a, k)] * self.cq + p.qd[(a, k)] * self.cqd + qdd);
            }
        }
        for k in 0..node.x.len() {
            let c = self.nq + node.x.start + k;
            if c < n {
                acc[c] += sign * p.x[(a, k)];
            }
        }
        match p.u {
            InputRows::Full(m) => {
                for (b, nonzeros) in du.rows.iter().enumerate() {
                    let w = sign * m[(a, b)];
                    if w != 0.0 {
                        for &(c, v) in nonzeros {
                            acc[c] += w * v;
                        }
                    }
                }
            }
            InputRows::Products(m) => {
                for &c in &du.columns {
                    acc[c] += sign * m[(a, c)];
                }
            }
        }
        for (c, v) in acc.iter_mut().enumerate() {
            if *v != 0.0 {
                target[(row, c)] += *v;
                *v = 0.0;
            }
        }
    }
}

/// The products `m du` of a node's full input partials with its input sensitivities as one
/// matrix product, when that is cheaper than visiting the nonzeros row by row (dense input
/// sensitivities: a rotor's section loads depend on nearly every unknown through the rotor-
/// averaged inflow). `None`: keep the row-by-row sums.
fn dense_products(rows: InputRows, du: &InputSensitivity) -> Option<Mat<f64>> {
    let InputRows::Full(m) = rows else {
        return None;
    };
    if m.nrows() == 0 || m.ncols() == 0 {
        return None;
    }
    let mut sparse_cost = 0usize;
    for (b, nonzeros) in du.rows.iter().enumerate() {
        let used = (0..m.nrows()).filter(|&a| m[(a, b)] != 0.0).count();
        sparse_cost += used * nonzeros.len();
    }
    // A matrix product runs about ten times the scattered sums' rate per multiply-add.
    let dense_cost = m.nrows() * m.ncols() * du.du.ncols() / 10;
    (dense_cost < sparse_cost).then(|| m * &du.du)
}

/// Derivatives of a subsystem's inputs with respect to the unknowns, and the unknowns they
/// depend on at all.
struct InputSensitivity {
    du: Mat<f64>,
    /// The nonzeros `(unknown, value)` of each row of `du`.
    rows: Vec<Vec<(usize, f64)>>,
    columns: Vec<usize>,
}
