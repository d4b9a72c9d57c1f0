//! The platform potential-flow subsystem (HydroDyn-like, thesis Eq. 2.1):
//!
//! ```text
//!   F = F_b0 - C_hs xi - A_inf xi_ddot - F_r [+ F0_add - K_add xi - B_add xi_dot] [+ F_e(t)]
//! ```
//!
//! with the first-order wave excitation `F_e` of [`PlatformHydro::with_excitation`] (still water
//! without it) and the elevation channel `Wave1Elev` of [`PlatformHydro::with_wave_elevation`].
//!
//! about the platform reference point, earth components; `xi = [position; roll, pitch, yaw]`
//! (X-Y'-Z''), `xi_dot = [v; omega]`, `xi_ddot = [a; alpha]` of the reference point.
//! `F_b0 = rho g V (0, 0, 1, y_b, -x_b, 0)` is the buoyancy at the undisplaced position
//! (centre of buoyancy at `(x_b, y_b)`); `C_hs` holds buoyancy terms only (WAMIT/HydroDyn VCG = 0
//! convention) — the body weight and its large-angle moment belong to the rigid body.

use fwt_core::{
    ChannelSpec, Jacobians, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};
use nalgebra::{Matrix6, Vector6};

use crate::convolution::Convolution;
use crate::error::HydroError;
use crate::excitation_ss::ExcitationStateSpace;
use crate::kernel::RadiationKernel;
use crate::kinematics::{ANG_VEL, PlatformDofs, VEL};
use crate::linear::{add_input_jacobian, linear_load};
use crate::mooring::{LinearMooringParams, load_channels, read_dofs};
use crate::statespace::{RadiationStateSpace, SparseStateSpace};
use crate::waves::{ExcitationTrain, PhasorCache, WaveRecord, WaveTrain};

/// How the radiation memory force `F_r` is computed.
#[derive(Clone, Debug)]
pub enum RadiationModel {
    /// No memory force (HydroDyn `RdtnMod = 0`); the infinite-frequency added mass stays.
    None,
    /// Cummins convolution with a sampled kernel (HydroDyn `RdtnMod = 1`).
    Convolution(RadiationKernel),
    /// Continuous state-space model; its states are the subsystem's first-order states.
    StateSpace(RadiationStateSpace),
}

/// Parameters of [`PlatformHydro`] (SI units).
#[derive(Clone, Debug)]
pub struct PlatformHydroParams {
    /// Water density (kg/m^3).
    pub rho: f64,
    /// Gravitational acceleration (m/s^2).
    pub g: f64,
    /// Displaced volume at the undisplaced position (m^3), HydroDyn `PtfmVol0`.
    pub displaced_volume: f64,
    /// Horizontal position of the centre of buoyancy `(x_b, y_b)` (m), HydroDyn `PtfmCOBxt/yt`.
    pub centre_of_buoyancy_xy: [f64; 2],
    /// Hydrostatic restoring matrix `C_hs` (from `.hst`; buoyancy terms only).
    pub hydrostatic_stiffness: Matrix6<f64>,
    /// Infinite-frequency added mass `A_inf` (from the `PER = 0` rows of `.1`).
    pub added_mass_inf: Matrix6<f64>,
    /// Radiation memory model.
    pub radiation: RadiationModel,
    /// HydroDyn's "additional" preload/stiffness/damping (`AddF0`, `AddCLin`, `AddBLin`), included in
    /// the output and written as `B1Add*`; `None` when the mooring is a separate subsystem.
    pub additional: Option<LinearMooringParams>,
}

enum Radiation {
    None,
    Convolution(Box<Convolution>),
    StateSpace(Box<(RadiationStateSpace, SparseStateSpace)>),
}

/// Load components at one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HydroLoadParts {
    /// `F_b0 - C_hs xi` (`B1HdS*`).
    pub hydrostatic: Vector6<f64>,
    /// `-A_inf xi_ddot - F_r` (`B1Rdt*`, as HydroDyn writes it).
    pub radiation: Vector6<f64>,
    /// Additional linear loads (`B1Add*`), zero if not configured.
    pub additional: Vector6<f64>,
    /// First-order wave excitation (`B1Wvs*`), zero in still water.
    pub excitation: Vector6<f64>,
}

impl HydroLoadParts {
    /// The total (`Hydro*`).
    pub fn total(&self) -> Vector6<f64> {
        self.hydrostatic + self.radiation + self.additional + self.excitation
    }
}

/// Subsystem: input `platform_motion` (`Motion(1)`), output `hydro_loads` (`Loads(1)`); states =
/// radiation state-space states when that model is chosen. Channels `B1HdS{F,M}{x,y,z}i`,
/// `B1Rdt*`, (`B1Add*` if configured), `Hydro{F,M}{x,y,z}i` in N and N-m.
pub struct PlatformHydro {
    name: String,
    buoyancy: Vector6<f64>,
    stiffness: Matrix6<f64>,
    added_mass_inf: Matrix6<f64>,
    additional: Option<LinearMooringParams>,
    radiation: Radiation,
    excitation: Option<ExcitationTrain>,
    /// The incident wave whose elevation at the origin is written as `Wave1Elev`.
    elevation: Option<WaveTrain>,
    /// State-space excitation (`ExctnMod = 2`) instead of the frequency synthesis.
    excitation_ss: Option<Box<ExcitationSs>>,
    /// Last `(t, F_e(t), eta(t))`: the excitation is a sum over many components and the
    /// coordinator evaluates the outputs several times at the same time.
    excitation_cache: Option<(f64, Vector6<f64>, f64)>,
    /// Serial number of the phasors the cached values were computed from, when they depend on
    /// the time through those phasors only (see [`PhasorCache::entry`]).
    excitation_serial: Option<u64>,
    phasors: PhasorCache,
    /// `F_e` (6 signals, with the excitation) and `eta` (last, with the elevation) precomputed
    /// on the time steps of a run (see [`PlatformHydro::with_wave_record`]).
    record: Option<WaveRecord>,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    states: Vec<VariableSpec>,
    channels: Vec<ChannelSpec>,
}

fn finite6(m: &Matrix6<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

impl PlatformHydro {
    pub fn new(name: impl Into<String>, params: PlatformHydroParams) -> Result<Self, HydroError> {
        let PlatformHydroParams {
            rho,
            g,
            displaced_volume,
            centre_of_buoyancy_xy,
            hydrostatic_stiffness,
            added_mass_inf,
            radiation,
            additional,
        } = params;
        for (n, v) in [
            ("rho", rho),
            ("g", g),
            ("displaced_volume", displaced_volume),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(HydroError::invalid(
                    n,
                    format!("must be finite and non-negative, got {v}"),
                ));
            }
        }
        if !centre_of_buoyancy_xy.iter().all(|v| v.is_finite()) {
            return Err(HydroError::invalid("centre_of_buoyancy_xy", "non-finite"));
        }
        if !finite6(&hydrostatic_stiffness) || !finite6(&added_mass_inf) {
            return Err(HydroError::invalid(
                "hydrostatic_stiffness / added_mass_inf",
                "non-finite entry",
            ));
        }
        if let Some(a) = &additional {
            a.validate()?;
        }
        let fb = rho * g * displaced_volume;
        let [xb, yb] = centre_of_buoyancy_xy;
        let buoyancy = Vector6::new(0.0, 0.0, fb, fb * yb, -fb * xb, 0.0);
        let mut states = Vec::new();
        let radiation = match radiation {
            RadiationModel::None => Radiation::None,
            RadiationModel::Convolution(k) => {
                Radiation::Convolution(Box::new(Convolution::new(k)?))
            }
            RadiationModel::StateSpace(ss) => {
                ss.validate()?;
                states = state_specs(&ss);
                let sparse = ss.sparse();
                Radiation::StateSpace(Box::new((ss, sparse)))
            }
        };
        let channels = channel_list(additional.is_some(), false, false);
        Ok(PlatformHydro {
            name: name.into(),
            buoyancy,
            stiffness: hydrostatic_stiffness,
            added_mass_inf,
            additional,
            radiation,
            excitation: None,
            elevation: None,
            excitation_ss: None,
            excitation_cache: None,
            excitation_serial: None,
            phasors: PhasorCache::default(),
            record: None,
            inputs: vec![PortSpec::motion("platform_motion", 1).at("platform reference point").describe("platform motion")],
            outputs: vec![
                PortSpec::loads("hydro_loads", 1)
                    .at("platform reference point")
                    .nominal(fb.max(1.0))
                    .describe("potential-flow hydrodynamic loads about the reference point, earth components"),
            ],
            states,
            channels,
        })
    }

    /// Adds first-order wave excitation `F_e(t)` (thesis Eq. 2.5, HydroDyn `ExctnMod = 1` with
    /// `ExctnDisp = 0`: evaluated at the undisplaced position), e.g. from
    /// [`crate::waves::WaveTrain::excitation`]; adds the channels `B1Wvs{F,M}{x,y,z}i`.
    pub fn with_excitation(mut self, excitation: ExcitationTrain) -> Self {
        self.phasors = PhasorCache::new(excitation.omega.clone());
        self.excitation = Some(excitation);
        self.record = None;
        self.excitation_cache = None;
        self.excitation_serial = None;
        self.channels = channel_list(self.additional.is_some(), true, self.elevation.is_some());
        self
    }

    /// Writes the elevation of `waves` at the origin as the channel `Wave1Elev` (m), as SeaState
    /// does for `WaveElevxi = WaveElevyi = 0` (the sea the excitation was computed from).
    pub fn with_wave_elevation(mut self, waves: WaveTrain) -> Self {
        if self.excitation.is_none() {
            self.phasors = PhasorCache::new(waves.omega.clone());
        }
        self.elevation = Some(waves);
        self.record = None;
        self.excitation_cache = None;
        self.excitation_serial = None;
        self.channels = channel_list(self.additional.is_some(), self.has_excitation(), true);
        self
    }

    /// Precomputes the excitation and the elevation at the times `n dt` up to `t_end` (a
    /// [`WaveRecord`], equal to the sums over the components to rounding); other times still
    /// use the sums. Nothing changes when the sea's frequencies are not on a grid commensurate
    /// with `dt`, or the elevation's frequencies differ from the excitation's. Call it after
    /// [`Self::with_excitation`] and [`Self::with_wave_elevation`].
    pub fn with_wave_record(mut self, dt: f64, t_end: f64) -> Self {
        self.record = None;
        let (omega, mut coefficients) = match (&self.excitation, &self.elevation) {
            (Some(e), Some(w)) if e.omega != w.omega => return self,
            (None, None) => return self,
            (Some(e), _) => (
                &e.omega,
                (0..6)
                    .map(|d| e.force.iter().map(|f| f[d]).collect())
                    .collect::<Vec<Vec<_>>>(),
            ),
            (None, Some(w)) => (&w.omega, Vec::new()),
        };
        if let Some(w) = &self.elevation {
            coefficients.push(w.amplitude.clone());
        }
        self.record = WaveRecord::build(omega, &coefficients, dt, t_end);
        self.excitation_cache = None;
        self.excitation_serial = None;
        self
    }

    /// `(F_e(t), eta(t))`, zero when not configured.
    fn waves_at(&mut self, t: f64) -> (Vector6<f64>, f64) {
        if self.excitation.is_none() && self.elevation.is_none() {
            return (Vector6::zeros(), 0.0);
        }
        if let Some(row) = self.record.as_ref().and_then(|r| r.at(t)) {
            let f = if self.excitation.is_some() {
                Vector6::from_column_slice(&row[..6])
            } else {
                Vector6::zeros()
            };
            let eta = if self.elevation.is_some() {
                row[row.len() - 1]
            } else {
                0.0
            };
            return (f, eta);
        }
        if let Some((tc, f, eta)) = self.excitation_cache
            && tc == t
        {
            return (f, eta);
        }
        // The cache runs on the excitation's frequencies, else on the elevation's.
        let (serial, p) = self.phasors.entry(t);
        let from_phasors_only = match (&self.elevation, &self.excitation) {
            (Some(w), Some(e)) => e.omega == w.omega,
            _ => true,
        };
        // A time within the phasor cache's tolerance of the cached one (the output time and the
        // step's time differ in the last bits) has the same phasors, hence the same values.
        if from_phasors_only
            && self.excitation_serial == Some(serial)
            && let Some((_, f, eta)) = self.excitation_cache
        {
            self.excitation_cache = Some((t, f, eta));
            return (f, eta);
        }
        let f = match &self.excitation {
            Some(e) => e.force_from_phasors(p),
            None => Vector6::zeros(),
        };
        let eta = match &self.elevation {
            Some(w) if self.excitation.as_ref().is_none_or(|e| e.omega == w.omega) => {
                w.elevation_from_phasors(p)
            }
            Some(w) => w.elevation(t),
            None => 0.0,
        };
        self.excitation_cache = Some((t, f, eta));
        self.excitation_serial = from_phasors_only.then_some(serial);
        (f, eta)
    }

    /// State-space excitation `x' = A x + B eta(t + tc)`, `F_e = C x` (HydroDyn `ExctnMod = 2`,
    /// thesis 2.4.1.2) driven by the elevation of `waves` at the origin, instead of the frequency
    /// synthesis of [`Self::with_excitation`]; its states follow the radiation states and start
    /// on the periodic steady state of the record at `t = 0` (no start-up transient). Adds the
    /// channels `B1Wvs{F,M}{x,y,z}i`.
    pub fn with_excitation_state_space(
        mut self,
        model: ExcitationStateSpace,
        waves: WaveTrain,
    ) -> Result<Self, HydroError> {
        model.validate()?;
        let steady = model.steady_state(&waves)?;
        let n = model.order();
        let offset = self.states.len();
        let mut initial = vec![0.0; n];
        for k in 0..n {
            initial[k] = steady.iter().map(|v| v[k].re).sum();
            // rms of the steady state: the state's scale for the coordinator.
            let rms = (steady.iter().map(|v| v[k].norm_sqr()).sum::<f64>() / 2.0).sqrt();
            let nominal = if rms.is_finite() && rms > 0.0 {
                rms
            } else {
                1.0
            };
            let rate = model.a[(k, k)].abs().max(1e-3);
            self.states.push(VariableSpec::new(
                format!("ExctnSS{}", k + 1),
                "-",
                nominal,
                nominal * rate,
            ));
        }
        self.excitation = None;
        self.record = None;
        self.excitation_cache = None;
        self.excitation_serial = None;
        self.excitation_ss = Some(Box::new(ExcitationSs {
            cache: PhasorCache::new(waves.omega.clone()),
            model,
            offset,
            initial,
            waves,
        }));
        self.channels = channel_list(self.additional.is_some(), true, self.elevation.is_some());
        Ok(self)
    }

    fn has_excitation(&self) -> bool {
        self.excitation.is_some() || self.excitation_ss.is_some()
    }

    fn excitation_at(&mut self, t: f64, x: &[f64]) -> Vector6<f64> {
        let mut f = self.waves_at(t).0;
        if let Some(e) = &self.excitation_ss {
            f += e.model.force(&x[e.offset..]);
        }
        f
    }

    /// The load components at a given state (for inspection and channel output); the
    /// excitation part is left zero (it depends on time only, see [`Self::with_excitation`]).
    pub fn load_parts(&self, x: &[f64], dofs: &PlatformDofs) -> HydroLoadParts {
        let zero = Matrix6::zeros();
        let hydrostatic = self.buoyancy - self.stiffness * dofs.displacement;
        let memory = match &self.radiation {
            Radiation::None => Vector6::zeros(),
            Radiation::Convolution(c) => c.force(&dofs.velocity),
            Radiation::StateSpace(m) => m.1.force(x),
        };
        let radiation = -(self.added_mass_inf * dofs.acceleration) - memory;
        let additional = match &self.additional {
            Some(a) => a.preload + linear_load(dofs, &a.stiffness, &a.damping, &zero),
            None => Vector6::zeros(),
        };
        HydroLoadParts {
            hydrostatic,
            radiation,
            additional,
            excitation: Vector6::zeros(),
        }
    }

    /// Number of kernel entries the convolution evaluates (0 for other models).
    pub fn convolution_pairs(&self) -> usize {
        match &self.radiation {
            Radiation::Convolution(c) => c.active_pairs(),
            _ => 0,
        }
    }
}

/// The state-space excitation and its input record.
struct ExcitationSs {
    model: ExcitationStateSpace,
    /// Index of the first excitation state among the subsystem's states.
    offset: usize,
    /// Periodic steady state at `t = 0`.
    initial: Vec<f64>,
    waves: WaveTrain,
    cache: PhasorCache,
}

fn channel_list(additional: bool, excitation: bool, elevation: bool) -> Vec<ChannelSpec> {
    let mut channels = Vec::new();
    if elevation {
        channels.push(ChannelSpec::new("Wave1Elev", "m"));
    }
    channels.extend(load_channels("B1HdS"));
    channels.extend(load_channels("B1Rdt"));
    if additional {
        channels.extend(load_channels("B1Add"));
    }
    if excitation {
        channels.extend(load_channels("B1Wvs"));
    }
    channels.extend(load_channels("Hydro"));
    channels
}

fn state_specs(ss: &RadiationStateSpace) -> Vec<VariableSpec> {
    // Scale of each state: its quasi-static response |A^-1 B| to nominal velocities
    // (0.1 m/s, 0.01 rad/s), a rough guide for the coordinator's Newton scaling.
    let n = ss.order();
    let u_nom = [0.1, 0.1, 0.1, 0.01, 0.01, 0.01];
    let lu = ss.a.partial_piv_lu();
    let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| {
        (0..6).map(|j| (ss.b[(i, j)] * u_nom[j]).abs()).sum()
    });
    let x = faer::linalg::solvers::Solve::solve(&lu, &rhs);
    (0..n)
        .map(|k| {
            let nominal = if x[(k, 0)].is_finite() && x[(k, 0)].abs() > 0.0 {
                x[(k, 0)].abs()
            } else {
                1.0
            };
            let rate = ss.a[(k, k)].abs().max(1e-3);
            VariableSpec::new(format!("RdtnSS{}", k + 1), "-", nominal, nominal * rate)
        })
        .collect()
}

impl Subsystem for PlatformHydro {
    fn name(&self) -> &str {
        &self.name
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
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        true
    }
    /// The convolution history is sampled at the nominal step.
    fn allows_shorter_steps(&self) -> bool {
        !matches!(self.radiation, Radiation::Convolution(_))
    }
    fn begin_step(&mut self, t_next: f64, h: f64) -> Result<(), SubsystemError> {
        if let Radiation::Convolution(c) = &mut self.radiation {
            c.begin_step(t_next, h).map_err(SubsystemError::Failed)?;
        }
        Ok(())
    }
    fn outputs(
        &mut self,
        state: &StateView,
        inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let dofs = read_dofs("platform_motion", inputs.port(0))?;
        let f = self.load_parts(state.x, &dofs).total() + self.excitation_at(state.t, state.x);
        if !f.iter().all(|v| v.is_finite()) {
            return Err(SubsystemError::NonFinite {
                what: format!("{} hydro_loads", self.name),
            });
        }
        outputs.port(0).copy_from_slice(f.as_slice());
        Ok(())
    }
    fn dynamics(
        &mut self,
        state: &StateView,
        inputs: PortValues,
        out: fwt_core::DynamicsOut,
    ) -> Result<(), SubsystemError> {
        if let Radiation::StateSpace(m) = &self.radiation {
            let dofs = read_dofs("platform_motion", inputs.port(0))?;
            m.1.derivative(state.x, &dofs.velocity, out.xdot);
        }
        if let Some(e) = &mut self.excitation_ss {
            let tc = e.model.time_advance;
            let eta = e.waves.elevation_from_phasors(e.cache.at(state.t + tc));
            let o = e.offset;
            e.model.derivative(&state.x[o..], eta, &mut out.xdot[o..]);
        }
        Ok(())
    }
    fn initial_conditions(&self, _q: &mut [f64], _qd: &mut [f64], x: &mut [f64]) {
        if let Some(e) = &self.excitation_ss {
            x[e.offset..e.offset + e.initial.len()].copy_from_slice(&e.initial);
        }
    }
    fn jacobians(
        &mut self,
        _state: &StateView,
        inputs: PortValues,
        jac: &mut Jacobians,
    ) -> Result<bool, SubsystemError> {
        let motion = inputs.port(0);
        let mut stiffness = self.stiffness;
        let mut damping = Matrix6::zeros();
        if let Some(a) = &self.additional {
            stiffness += a.stiffness;
            damping += a.damping;
        }
        match &self.radiation {
            Radiation::None => {}
            Radiation::Convolution(c) => damping += c.current_velocity_gain(),
            Radiation::StateSpace(m) => {
                let ss = &m.0;
                let n = ss.order();
                for i in 0..n {
                    for k in 0..n {
                        jac.g_x[(i, k)] += ss.a[(i, k)];
                    }
                    for j in 0..3 {
                        jac.g_u[(i, VEL + j)] += ss.b[(i, j)];
                        jac.g_u[(i, ANG_VEL + j)] += ss.b[(i, j + 3)];
                    }
                }
                for r in 0..6 {
                    for k in 0..n {
                        jac.y_x[(r, k)] -= ss.c[(r, k)];
                    }
                }
            }
        }
        if let Some(e) = &self.excitation_ss {
            let (o, n) = (e.offset, e.model.order());
            for i in 0..n {
                for k in 0..n {
                    jac.g_x[(o + i, o + k)] += e.model.a[(i, k)];
                }
            }
            for r in 0..6 {
                for k in 0..n {
                    jac.y_x[(r, o + k)] += e.model.c[(r, k)];
                }
            }
        }
        add_input_jacobian(
            motion,
            &stiffness,
            &damping,
            &self.added_mass_inf,
            |r, c, v| jac.y_u[(r, c)] += v,
        );
        Ok(true)
    }
    fn end_step(&mut self, _state: &StateView, inputs: PortValues) -> Result<(), SubsystemError> {
        if let Radiation::Convolution(c) = &mut self.radiation {
            let dofs = read_dofs("platform_motion", inputs.port(0))?;
            c.end_step(_state.t, &dofs.velocity);
        }
        Ok(())
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    /// The convolution memory and the wave phasors (advanced by recurrence, so their last bits
    /// depend on the times asked for before) with the excitation values cached on them.
    fn save_state(&self) -> Result<Vec<u8>, SubsystemError> {
        let convolution = match &self.radiation {
            Radiation::Convolution(c) => Some(c.save_memory()?),
            _ => None,
        };
        let excitation_phasors = self.excitation_ss.as_ref().map(|e| &e.cache);
        fwt_core::checkpoint::encode(&(
            convolution,
            &self.phasors,
            &self.excitation_cache,
            &self.excitation_serial,
            excitation_phasors,
        ))
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), SubsystemError> {
        type Saved = (
            Option<Vec<u8>>,
            PhasorCache,
            Option<(f64, Vector6<f64>, f64)>,
            Option<u64>,
            Option<PhasorCache>,
        );
        let (convolution, phasors, cache, serial, excitation_phasors): Saved =
            fwt_core::checkpoint::decode(bytes, &self.name)?;
        match (&mut self.radiation, convolution) {
            (Radiation::Convolution(c), Some(bytes)) => c.restore_memory(&bytes)?,
            (Radiation::Convolution(_), None) | (_, Some(_)) => {
                return Err(SubsystemError::Failed(format!(
                    "{}: the checkpoint was taken with another radiation model",
                    self.name
                )));
            }
            _ => {}
        }
        match (&mut self.excitation_ss, excitation_phasors) {
            (Some(e), Some(p)) => e.cache = p,
            (None, None) => {}
            _ => {
                return Err(SubsystemError::Failed(format!(
                    "{}: the checkpoint was taken with another excitation model",
                    self.name
                )));
            }
        }
        self.phasors = phasors;
        self.excitation_cache = cache;
        self.excitation_serial = serial;
        Ok(())
    }
    fn write_channels(&mut self, state: &StateView, inputs: PortValues, values: &mut [f64]) {
        let mut p = self.load_parts(state.x, &PlatformDofs::from_motion(inputs.port(0)));
        let (_, eta) = self.waves_at(state.t);
        p.excitation = self.excitation_at(state.t, state.x);
        let values = if self.elevation.is_some() {
            values[0] = eta;
            &mut values[1..]
        } else {
            values
        };
        let mut blocks = vec![p.hydrostatic, p.radiation];
        if self.additional.is_some() {
            blocks.push(p.additional);
        }
        if self.has_excitation() {
            blocks.push(p.excitation);
        }
        blocks.push(p.total());
        for (k, b) in blocks.iter().enumerate() {
            values[6 * k..6 * k + 6].copy_from_slice(b.as_slice());
        }
    }
}
