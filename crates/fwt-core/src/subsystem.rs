//! The [`Subsystem`] trait: the one port interface every physical model implements.

use crate::port::{PortSpec, PortValues, PortValuesMut};

/// A second-order generalized coordinate or a first-order continuous state.
#[derive(Clone, Debug, PartialEq)]
pub struct VariableSpec {
    /// Name, e.g. `"PtfmPitch"`.
    pub name: String,
    /// SI unit of the variable (`"m"`, `"rad"`, ...).
    pub unit: String,
    /// Typical magnitude of the variable: scales Newton increments and finite differences.
    pub nominal: f64,
    /// Typical magnitude of the equation belonging to it (a force for a coordinate, a rate for a
    /// state): scales the residual in the convergence check.
    pub residual_nominal: f64,
}

impl VariableSpec {
    /// A variable with the given name, unit and scales.
    pub fn new(
        name: impl Into<String>,
        unit: impl Into<String>,
        nominal: f64,
        residual_nominal: f64,
    ) -> Self {
        VariableSpec {
            name: name.into(),
            unit: unit.into(),
            nominal,
            residual_nominal,
        }
    }
}

/// An output channel as written to `.out` files: OpenFAST name and OpenFAST unit (`"deg"`, `"kN-m"`).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelSpec {
    pub name: String,
    pub unit: String,
}

impl ChannelSpec {
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        ChannelSpec {
            name: name.into(),
            unit: unit.into(),
        }
    }
}

/// The state a subsystem is evaluated at: time, its own coordinates with their rates and
/// accelerations, and its own first-order states.
#[derive(Clone, Copy, Debug)]
pub struct StateView<'a> {
    /// Time (s).
    pub t: f64,
    /// Generalized coordinates.
    pub q: &'a [f64],
    /// Their rates.
    pub qd: &'a [f64],
    /// Their accelerations.
    pub qdd: &'a [f64],
    /// First-order continuous states.
    pub x: &'a [f64],
}

/// What [`Subsystem::dynamics`] fills in.
#[derive(Debug)]
pub struct DynamicsOut<'a> {
    /// Residual of the second-order equations, `r(q, qd, qdd, u, t)`, one per coordinate; zero
    /// when the equations of motion hold (typically `M(q) qdd - f(q, qd, u, t)`).
    pub residual: &'a mut [f64],
    /// Time derivatives of the first-order states, `g(x, q, qd, u, t)`.
    pub xdot: &'a mut [f64],
}

/// Analytic partial derivatives of a subsystem, all dense, shapes as named
/// (`n_q` coordinates, `n_x` states, `n_u` flat inputs, `n_y` flat outputs). Each block is
/// zero-initialised by the caller; fill the non-zero ones.
#[derive(Clone, Debug)]
pub struct Jacobians {
    /// d residual / d qdd (`n_q x n_q`): the mass-matrix contribution.
    pub r_qdd: faer::Mat<f64>,
    /// d residual / d qd (`n_q x n_q`): the damping contribution.
    pub r_qd: faer::Mat<f64>,
    /// d residual / d q (`n_q x n_q`): the stiffness contribution.
    pub r_q: faer::Mat<f64>,
    /// d residual / d x (`n_q x n_x`).
    pub r_x: faer::Mat<f64>,
    /// d residual / d u (`n_q x n_u`).
    pub r_u: faer::Mat<f64>,
    /// d xdot / d x (`n_x x n_x`).
    pub g_x: faer::Mat<f64>,
    /// d xdot / d q, d qd, d qdd are rare; d xdot / d u (`n_x x n_u`).
    pub g_u: faer::Mat<f64>,
    /// d xdot / d q (`n_x x n_q`).
    pub g_q: faer::Mat<f64>,
    /// d xdot / d qd (`n_x x n_q`).
    pub g_qd: faer::Mat<f64>,
    /// d y / d q (`n_y x n_q`).
    pub y_q: faer::Mat<f64>,
    /// d y / d qd (`n_y x n_q`).
    pub y_qd: faer::Mat<f64>,
    /// d y / d qdd (`n_y x n_q`).
    pub y_qdd: faer::Mat<f64>,
    /// d y / d x (`n_y x n_x`).
    pub y_x: faer::Mat<f64>,
    /// d y / d u (`n_y x n_u`): direct feedthrough.
    pub y_u: faer::Mat<f64>,
}

/// Independent groups of a subsystem's entries (e.g. the blades of a rotor, the sections of a
/// blade-element model), so that finite differences can perturb one entry of every group in a
/// single evaluation (Curtis, Powell and Reid's column colouring).
///
/// The promise: a residual row (the equation of coordinate `k`, in `coordinates[k]`'s group), a
/// state rate (in its state's group) or an output entry of group `g` depends only on the
/// coordinates, states and inputs of group `g` and on the shared ones (`None`). A shared row may
/// depend on anything; the coordinator colours a subsystem only when none of its shared rows is
/// needed (shared outputs that are not connected are fine).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DifferenceGroups {
    /// Group of each coordinate (and of its residual row).
    pub coordinates: Vec<Option<u32>>,
    /// Group of each first-order state (and of its rate).
    pub states: Vec<Option<u32>>,
    /// Group of each input entry (all ports, in order).
    pub inputs: Vec<Option<u32>>,
    /// Group of each output entry (all ports, in order).
    pub outputs: Vec<Option<u32>>,
}

impl Jacobians {
    /// All blocks zero, sized for the given counts.
    pub fn zeros(n_q: usize, n_x: usize, n_u: usize, n_y: usize) -> Self {
        use faer::Mat;
        Jacobians {
            r_qdd: Mat::zeros(n_q, n_q),
            r_qd: Mat::zeros(n_q, n_q),
            r_q: Mat::zeros(n_q, n_q),
            r_x: Mat::zeros(n_q, n_x),
            r_u: Mat::zeros(n_q, n_u),
            g_x: Mat::zeros(n_x, n_x),
            g_u: Mat::zeros(n_x, n_u),
            g_q: Mat::zeros(n_x, n_q),
            g_qd: Mat::zeros(n_x, n_q),
            y_q: Mat::zeros(n_y, n_q),
            y_qd: Mat::zeros(n_y, n_q),
            y_qdd: Mat::zeros(n_y, n_q),
            y_x: Mat::zeros(n_y, n_x),
            y_u: Mat::zeros(n_y, n_u),
        }
    }
}

/// Why a subsystem could not evaluate.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SubsystemError {
    /// An input value the model cannot use (NaN, out of its table, ...).
    #[error("input `{port}` is invalid: {reason}")]
    InvalidInput { port: String, reason: String },
    /// The model produced a non-finite number.
    #[error("non-finite value in {what}")]
    NonFinite { what: String },
    /// Any other failure, described.
    #[error("{0}")]
    Failed(String),
}

/// What a power term is, for the energy audit ([`Subsystem::energy`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowerKind {
    /// The power of the loads at an input port on the motion of the points they act at
    /// (`F . v + M . omega`), or of a torque on its shaft: energy entering (positive) or leaving
    /// (negative) through the port. Both sides of a connection between two energy-reporting
    /// subsystems report their share, so such interface terms cancel in the sum.
    Port,
    /// Internal dissipation (dampers, structural damping): never positive.
    Dissipation,
}

/// One power term of [`EnergyReport`] (W, positive into the subsystem's stored energy).
#[derive(Clone, Debug, PartialEq)]
pub struct PowerTerm {
    /// The input port's name for [`PowerKind::Port`], or the dissipating element's.
    pub name: String,
    pub kind: PowerKind,
    /// W.
    pub watts: f64,
}

/// The energy a subsystem stores and the power flowing into it, computed from the subsystem's
/// own energy expressions (not from its residual, which would make a balance tautological). With
/// exact dynamics `d/dt sum(stored) = sum(power)`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnergyReport {
    /// Named stored energies (J), e.g. kinetic, gravitational and elastic.
    pub stored: Vec<(String, f64)>,
    /// Power terms (W).
    pub power: Vec<PowerTerm>,
    /// Prescribed kinematic inputs that move mass without their rate entering the equations
    /// (e.g. an ideal blade pitch whose rate is taken as zero): at fixed coordinates the stored
    /// energy changes with them by `sensitivity` (J per unit of the input). The audit integrates
    /// `sensitivity d(value)` step by step: the work the model's ideal actuator does.
    pub prescribed: Vec<PrescribedInput>,
}

/// One prescribed kinematic input of [`EnergyReport::prescribed`].
#[derive(Clone, Debug, PartialEq)]
pub struct PrescribedInput {
    pub name: String,
    /// Its value (in the input's unit).
    pub value: f64,
    /// `d(total stored energy) / d(value)` at fixed coordinates and rates (J per unit).
    pub sensitivity: f64,
}

impl EnergyReport {
    /// The sum of the stored energies (J).
    pub fn total_stored(&self) -> f64 {
        self.stored.iter().map(|(_, e)| e).sum()
    }
    /// The sum of the power terms (W).
    pub fn total_power(&self) -> f64 {
        self.power.iter().map(|p| p.watts).sum()
    }
    /// Adds a port power term.
    pub fn port(&mut self, name: impl Into<String>, watts: f64) {
        self.power.push(PowerTerm {
            name: name.into(),
            kind: PowerKind::Port,
            watts,
        });
    }
    /// Adds a dissipation term (`watts` <= 0).
    pub fn dissipation(&mut self, name: impl Into<String>, watts: f64) {
        self.power.push(PowerTerm {
            name: name.into(),
            kind: PowerKind::Dissipation,
            watts,
        });
    }
}

/// A physical model seen through its ports.
///
/// Equations (all evaluated at the same time `t`, see `fwt-sim` for the integrator):
/// - second-order coordinates `q`: `r(q, qd, qdd, x, u, t) = 0` ([`Subsystem::dynamics`]`.residual`),
/// - first-order states `x`: `dx/dt = g(x, q, qd, u, t)` ([`Subsystem::dynamics`]`.xdot`),
/// - outputs `y = h(q, qd, qdd, x, u, t)` ([`Subsystem::outputs`]); an output may depend on an
///   input only where [`Subsystem::feedthrough`] says so,
/// - discrete state updated by [`Subsystem::update_discrete`] every [`Subsystem::sample_period`]
///   seconds from converged inputs; outputs depending on it are held in between.
///
/// Everything but the port declarations has a default, so a subsystem implements only what it has.
pub trait Subsystem: Send {
    /// Instance name, unique in an assembly (e.g. `"platform"`, `"hydro"`).
    fn name(&self) -> &str;
    /// Input ports, in the order used by [`PortValues::port`].
    fn input_ports(&self) -> &[PortSpec];
    /// Output ports, in the order used by [`PortValuesMut::port`].
    fn output_ports(&self) -> &[PortSpec];

    /// Second-order generalized coordinates.
    fn coordinates(&self) -> &[VariableSpec] {
        &[]
    }
    /// First-order continuous states.
    fn states(&self) -> &[VariableSpec] {
        &[]
    }
    /// Initial `q`, `qd` and `x` (zero-filled on entry).
    fn initial_conditions(&self, _q: &mut [f64], _qd: &mut [f64], _x: &mut [f64]) {}

    /// Does output port `output` depend directly on input port `input`? Default: yes (safe).
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        true
    }

    /// Period (s) of the discrete update, if the subsystem has discrete states. Must be an integer
    /// multiple of the coordinator's step.
    fn sample_period(&self) -> Option<f64> {
        None
    }

    /// Can this subsystem take a step shorter than the coordinator's nominal one (the coordinator
    /// retries a failed step as two halves)? Default: yes. A convolution sampled at the nominal
    /// step says no.
    fn allows_shorter_steps(&self) -> bool {
        true
    }

    /// Called once at the start of each step towards `t_next`, before any evaluation, e.g. to
    /// evaluate the part of a convolution that depends only on the past.
    fn begin_step(&mut self, _t_next: f64, _h: f64) -> Result<(), SubsystemError> {
        Ok(())
    }

    /// Computes the outputs.
    fn outputs(
        &mut self,
        state: &StateView,
        inputs: PortValues,
        outputs: PortValuesMut,
    ) -> Result<(), SubsystemError>;

    /// Computes the residual of the second-order equations and the state derivatives.
    fn dynamics(
        &mut self,
        _state: &StateView,
        _inputs: PortValues,
        _out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        Ok(())
    }

    /// Analytic Jacobians; return `Ok(false)` (the default) to let the coordinator use finite
    /// differences.
    fn jacobians(
        &mut self,
        _state: &StateView,
        _inputs: PortValues,
        _jac: &mut Jacobians,
    ) -> Result<bool, SubsystemError> {
        Ok(false)
    }

    /// Which of this subsystem's entries interact, for finite differences by groups (column
    /// colouring); `None` (the default) when everything may depend on everything. Called once
    /// when the system is assembled.
    fn difference_groups(&self) -> Option<DifferenceGroups> {
        None
    }

    /// Called once when the step to `state.t` has converged, with the converged inputs: commit
    /// history (convolution memory, previous BEM solution, ...).
    fn end_step(&mut self, _state: &StateView, _inputs: PortValues) -> Result<(), SubsystemError> {
        Ok(())
    }

    /// Discrete update at a sample instant `t`, from converged inputs.
    fn update_discrete(&mut self, _t: f64, _inputs: PortValues) -> Result<(), SubsystemError> {
        Ok(())
    }

    /// Output channels this subsystem writes to result files.
    fn channels(&self) -> &[crate::ChannelSpec] {
        &[]
    }
    /// Writes the channel values (in the channels' units) at a converged state.
    fn write_channels(&mut self, _state: &StateView, _inputs: PortValues, _values: &mut [f64]) {}

    /// The energy audit: stored energy and the power at each input port and of each internal
    /// dissipation, at a converged state with its converged inputs. `Ok(None)` (the default): the
    /// subsystem stores no mechanical energy of the audit (aerodynamics, hydrodynamics, control
    /// are sources and sinks seen at the structure's ports). An error says why a subsystem that
    /// stores energy cannot account for it in this configuration (e.g. a prescribed motion whose
    /// support power is not modelled).
    fn energy(
        &mut self,
        _state: &StateView,
        _inputs: PortValues,
    ) -> Result<Option<EnergyReport>, SubsystemError> {
        Ok(None)
    }

    /// The state this subsystem keeps between steps beyond its coordinates and first-order
    /// states (which the coordinator saves): histories, committed solutions, discrete state, and
    /// every cache whose content can change the bits of a later evaluation. Called after a
    /// converged step (after `end_step` and the discrete updates). Encode with
    /// [`crate::checkpoint::encode`]; a subsystem without such state returns an empty vector.
    ///
    /// The default refuses: a subsystem that has not said what its state is cannot be resumed
    /// bit for bit, so a checkpoint of it is an error, never a silently different run.
    fn save_state(&self) -> Result<Vec<u8>, SubsystemError> {
        Err(crate::checkpoint::unsupported(
            self.name(),
            "it does not implement `Subsystem::save_state`",
        ))
    }

    /// Restores what [`Subsystem::save_state`] wrote, on a subsystem built from the same model
    /// (the coordinator restores coordinates and states itself).
    fn restore_state(&mut self, _bytes: &[u8]) -> Result<(), SubsystemError> {
        Err(crate::checkpoint::unsupported(
            self.name(),
            "it does not implement `Subsystem::restore_state`",
        ))
    }
}
