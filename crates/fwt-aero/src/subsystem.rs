//! The rotor aerodynamics as a [`fwt_core::Subsystem`].
//!
//! Inputs: 0 `hub_motion` (Motion(1): rotor apex; orientation x axis = shaft axis, downwind),
//! 1 `section_motion` (Motion(B n): sections blade by blade, root to tip; orientation columns =
//! the section axes of [`SectionKinematics`]), 2 `blade_pitch` (Vector(B), rad).
//! Outputs: 0 `section_loads` (Loads(B n): lumped force and moment at each section, earth
//! components), 1 `hub_loads` (Loads(1): total about the rotor apex), 2 `rotor` (Vector(3):
//! thrust N, torque N m, power W), 3 `hub_wind_speed` (Scalar: horizontal undisturbed wind speed
//! at the hub, m/s; what a controller is given as its measured wind). States: [`STATES_PER_NODE`]
//! per section. No coordinates.

use fwt_core::rigid::{LOADS_LEN, Loads, MOTION_LEN, RigidMotion};
use fwt_core::{
    ChannelSpec, DynamicsOut, PortKind, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};
use nalgebra::Vector3;

use crate::rotor::{RotorKinematics, RotorModel, RotorResult, STATES_PER_NODE, SectionKinematics};
use crate::wind::WindField;

/// Rotor aerodynamics with its own wind field.
pub struct AeroSubsystem {
    name: String,
    pub model: RotorModel,
    pub wind: WindField,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    states: Vec<VariableSpec>,
    channels: Vec<ChannelSpec>,
    output_stations: Vec<usize>,
    initial_x: Option<Vec<f64>>,
    /// `(t, x)` of the evaluation held in `cache` (valid when `cached`; its inputs are
    /// `kin_key`: reloading the kinematics invalidates the cache).
    cache_key: Vec<f64>,
    cache: RotorResult,
    cached: bool,
    /// Kinematics and wind of the last evaluation (buffers reused between evaluations).
    kin: RotorKinematics,
    wind_buf: Vec<Vector3<f64>>,
    /// Inputs and time that `kin` and `wind_buf` were computed from (valid when `kin_loaded`;
    /// the time counts only for a wind field that changes with time).
    kin_key: Vec<f64>,
    kin_time: f64,
    kin_loaded: bool,
    /// The evaluation the last step converged on, with its `(t, x, inputs)` (valid when
    /// `converged_valid`): the loads the structure integrated over that step, which the channels
    /// at that time report (after the step the held induction is updated, and a re-evaluation
    /// at the same point would differ in the skewed-wake factor).
    converged: RotorResult,
    /// `(t, x)` and the inputs of `converged`, as `cache_key` and `kin_key` of `cache`.
    converged_key: Vec<f64>,
    converged_inputs: Vec<f64>,
    converged_valid: bool,
    /// Number of rotor evaluations so far (cache misses), for diagnostics.
    pub evaluations: usize,
}

impl AeroSubsystem {
    /// `output_stations`: 1-based station numbers of blade 1 written as `B1N<k>...` channels
    /// (AeroDyn's `BlOutNd`).
    pub fn new(
        name: impl Into<String>,
        model: RotorModel,
        wind: WindField,
        output_stations: Vec<usize>,
    ) -> Result<Self, SubsystemError> {
        let nb = model.def.n_blades;
        let n = model.n_nodes();
        if let Some(&bad) = output_stations
            .iter()
            .find(|&&k| k == 0 || k > model.stations())
        {
            return Err(SubsystemError::Failed(format!(
                "output station {bad} out of 1..={}",
                model.stations()
            )));
        }
        let inputs = vec![
            PortSpec::motion("hub_motion", 1)
                .at("rotor apex")
                .describe("hub centre; orientation x axis = shaft axis, downwind")
                .nominal(10.0),
            PortSpec::motion("section_motion", n)
                .at("blade sections")
                .describe("x: towards trailing edge, y: upwind normal, z: span")
                .nominal(10.0),
            PortSpec::new("blade_pitch", PortKind::Vector(nb), "rad")
                .nominal(0.1)
                .describe("pitch per blade, positive to feather"),
        ];
        let outputs = vec![
            PortSpec::loads("section_loads", n)
                .at("blade sections")
                .nominal(1e4)
                .describe("lumped aerodynamic loads"),
            PortSpec::loads("hub_loads", 1)
                .at("rotor apex")
                .nominal(1e6)
                .describe("total aerodynamic loads about the apex"),
            PortSpec::new("rotor", PortKind::Vector(3), "-")
                .nominal(1e6)
                .describe("thrust (N), torque (N m), power (W)"),
            PortSpec::new("hub_wind_speed", PortKind::Scalar, "m/s")
                .nominal(10.0)
                .describe("horizontal undisturbed wind speed at the hub"),
        ];
        let mut states = Vec::with_capacity(model.n_states());
        let ns = model.stations();
        for i in 0..n {
            let (b, k) = (i / ns + 1, i % ns + 1);
            for (s, unit, nom, rn) in [
                ("DynInflowZu", "m/s", 3.0, 0.3),
                ("DynInflowWu", "m/s", 3.0, 0.3),
                ("DynInflowZv", "m/s", 0.3, 0.03),
                ("DynInflowWv", "m/s", 0.3, 0.03),
                ("UA_f", "-", 1.0, 10.0),
            ] {
                states.push(VariableSpec::new(format!("B{b}N{k:03}{s}"), unit, nom, rn));
            }
        }
        let mut channels: Vec<ChannelSpec> = [
            ("RtAeroFxh", "N"),
            ("RtAeroMxh", "N-m"),
            ("RtAeroPwr", "W"),
            ("RtAeroCp", "-"),
            ("RtAeroCt", "-"),
            ("RtTSR", "-"),
            ("RtVAvgxh", "m/s"),
            ("RtSkew", "deg"),
            ("Wind1VelX", "m/s"),
            ("Wind1VelY", "m/s"),
            ("Wind1VelZ", "m/s"),
        ]
        .iter()
        .map(|(a, b)| ChannelSpec::new(*a, *b))
        .collect();
        for (j, &k) in output_stations.iter().enumerate() {
            for (s, u) in [
                ("AxInd", "-"),
                ("TnInd", "-"),
                ("Alpha", "deg"),
                ("Phi", "deg"),
                ("Theta", "deg"),
                ("Cl", "-"),
                ("Cd", "-"),
                ("Cm", "-"),
                ("Vrel", "m/s"),
                ("Fx", "N/m"),
                ("Fy", "N/m"),
            ] {
                channels.push(ChannelSpec::new(format!("B1N{}{s}", j + 1), u));
            }
            channels.push(ChannelSpec::new(format!("AB1N{k:03}UA_x4"), "-"));
        }
        Ok(AeroSubsystem {
            name: name.into(),
            model,
            wind,
            inputs,
            outputs,
            states,
            channels,
            output_stations,
            initial_x: None,
            cache_key: Vec::new(),
            cache: RotorResult::default(),
            converged: RotorResult::default(),
            converged_key: Vec::new(),
            converged_inputs: Vec::new(),
            converged_valid: false,
            cached: false,
            kin: RotorKinematics {
                hub_position: Vector3::zeros(),
                shaft_axis: Vector3::x(),
                rotor_speed: 0.0,
                sections: Vec::new(),
                pitch: Vec::new(),
            },
            wind_buf: Vec::new(),
            kin_key: Vec::new(),
            kin_time: 0.0,
            kin_loaded: false,
            evaluations: 0,
        })
    }

    /// Kinematics from the flat inputs.
    pub fn kinematics(&self, inputs: &PortValues) -> RotorKinematics {
        let mut kin = RotorKinematics {
            hub_position: Vector3::zeros(),
            shaft_axis: Vector3::x(),
            rotor_speed: 0.0,
            sections: Vec::new(),
            pitch: Vec::new(),
        };
        self.kinematics_into(inputs, &mut kin);
        kin
    }

    /// [`Self::kinematics`] into an existing value, reusing its buffers.
    fn kinematics_into(&self, inputs: &PortValues, kin: &mut RotorKinematics) {
        let hub = RigidMotion::read(inputs.port(0));
        let shaft_axis = hub.orientation * Vector3::x();
        let sm = inputs.port(1);
        kin.sections.clear();
        kin.sections.extend((0..self.model.n_nodes()).map(|i| {
            let m = RigidMotion::read(&sm[i * MOTION_LEN..(i + 1) * MOTION_LEN]);
            let r = m.orientation.to_rotation_matrix();
            let r = r.matrix();
            SectionKinematics {
                position: m.position,
                x: r.column(0).into(),
                y: r.column(1).into(),
                z: r.column(2).into(),
                velocity: m.velocity,
            }
        }));
        kin.hub_position = hub.position;
        kin.shaft_axis = shaft_axis;
        kin.rotor_speed = hub.angular_velocity.dot(&shaft_axis);
        kin.pitch.clear();
        kin.pitch.extend_from_slice(inputs.port(2));
    }

    fn wind_at(&self, t: f64, kin: &RotorKinematics) -> Vec<Vector3<f64>> {
        kin.sections
            .iter()
            .map(|s| self.wind.velocity(t, &s.position))
            .collect()
    }

    /// The kinematics of `inputs` and the wind at the sections at `t`, into the reused buffers.
    fn load_kinematics(&mut self, t: f64, inputs: &PortValues) {
        let flat = inputs.flat();
        let steady = !matches!(self.wind, WindField::Box(_));
        if self.kin_loaded
            && (steady || self.kin_time.to_bits() == t.to_bits())
            && same_bits(&self.kin_key, flat)
        {
            return;
        }
        self.kin_loaded = false;
        // The cached evaluation was made with the kinematics replaced now.
        self.cached = false;
        let mut kin = std::mem::replace(
            &mut self.kin,
            RotorKinematics {
                hub_position: Vector3::zeros(),
                shaft_axis: Vector3::x(),
                rotor_speed: 0.0,
                sections: Vec::new(),
                pitch: Vec::new(),
            },
        );
        self.kinematics_into(inputs, &mut kin);
        self.wind_buf.clear();
        self.wind_buf.extend(
            kin.sections
                .iter()
                .map(|s| self.wind.velocity(t, &s.position)),
        );
        self.kin = kin;
        self.kin_key.clear();
        self.kin_key.extend_from_slice(flat);
        self.kin_time = t;
        self.kin_loaded = true;
    }

    /// Sets the initial states to equilibrium with these inputs at time `t` (call before the
    /// coordinator asks for initial conditions; without it the states start at zero induction
    /// and attached flow).
    pub fn prime(&mut self, t: f64, inputs: &PortValues) -> Result<(), SubsystemError> {
        check_inputs(inputs)?;
        let kin = self.kinematics(inputs);
        let wind = self.wind_at(t, &kin);
        self.model.reset_history();
        let x = self
            .model
            .equilibrium_states(&kin, &wind)
            .map_err(|e| SubsystemError::Failed(e.to_string()))?;
        self.model
            .update_quasi_steady(&kin, &wind)
            .map_err(|e| SubsystemError::Failed(e.to_string()))?;
        self.cached = false;
        self.kin_loaded = false;
        self.initial_x = Some(x);
        Ok(())
    }

    /// Evaluates (or returns the cached evaluation for identical `t`, `x`, inputs).
    pub fn evaluate(
        &mut self,
        t: f64,
        x: &[f64],
        inputs: &PortValues,
    ) -> Result<&RotorResult, SubsystemError> {
        let same = self.cached && same_point(&self.cache_key, &self.kin_key, t, x, inputs.flat());
        if !same {
            check_inputs(inputs)?;
            self.cached = false;
            self.load_kinematics(t, inputs);
            self.model
                .evaluate_into(&self.kin, &self.wind_buf, x, &mut self.cache)
                .map_err(|e| SubsystemError::Failed(e.to_string()))?;
            let r = &self.cache;
            if !(r.thrust.is_finite()
                && r.torque.is_finite()
                && r.xdot.iter().all(|v| v.is_finite()))
            {
                return Err(SubsystemError::NonFinite {
                    what: "rotor loads or state derivatives".into(),
                });
            }
            self.cache_key.clear();
            self.cache_key.push(t);
            self.cache_key.extend_from_slice(x);
            self.cached = true;
            self.evaluations += 1;
        }
        Ok(&self.cache)
    }

    /// Undisturbed wind at the hub position (m/s, earth components).
    pub fn hub_wind(&self, t: f64, inputs: &PortValues) -> Vector3<f64> {
        let hub = RigidMotion::read(inputs.port(0));
        self.wind.velocity(t, &hub.position)
    }

    /// 1-based output stations.
    pub fn output_stations(&self) -> &[usize] {
        &self.output_stations
    }
}

/// `key` (`[t, x...]`) and `key_inputs` hold the point `(t, x, inputs)`. Compared bit for bit
/// (a cheaper test than `==` on floats, and never a false hit: equal bits are equal values; a
/// NaN never reaches a cache, its evaluation fails).
fn same_point(key: &[f64], key_inputs: &[f64], t: f64, x: &[f64], inputs: &[f64]) -> bool {
    key.len() == 1 + x.len()
        && key[0].to_bits() == t.to_bits()
        && same_bits(&key[1..], x)
        && same_bits(key_inputs, inputs)
}

/// `a` and `b` hold the same bits (and lengths).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.chunks(8).zip(b.chunks(8)).all(|(x, y)| {
            x.iter()
                .zip(y)
                .fold(0u64, |acc, (p, q)| acc | (p.to_bits() ^ q.to_bits()))
                == 0
        })
}

fn check_inputs(inputs: &PortValues) -> Result<(), SubsystemError> {
    // All finite, the case of every step but a failing one, by a fold without early exit
    // (vectorised); the ports are searched only to name the bad one.
    if inputs.flat().iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Ok(());
    }
    for (i, name) in ["hub_motion", "section_motion", "blade_pitch"]
        .iter()
        .enumerate()
    {
        if inputs.port(i).iter().any(|v| !v.is_finite()) {
            return Err(SubsystemError::InvalidInput {
                port: name.to_string(),
                reason: "non-finite value".into(),
            });
        }
    }
    Ok(())
}

impl Subsystem for AeroSubsystem {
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
    fn initial_conditions(&self, _q: &mut [f64], _qd: &mut [f64], x: &mut [f64]) {
        match &self.initial_x {
            Some(x0) => x.copy_from_slice(x0),
            None => {
                for i in 0..self.model.n_nodes() {
                    x[i * STATES_PER_NODE + 4] = 1.0;
                }
            }
        }
    }
    /// Every output depends directly on the section and hub motion (velocities) and the pitch;
    /// none on accelerations (no added mass in air), which the port granularity cannot express.
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        true
    }
    fn outputs(
        &mut self,
        state: &StateView,
        inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let hub_wind = self.hub_wind(state.t, &inputs);
        let r = self.evaluate(state.t, state.x, &inputs)?;
        let sl = outputs.port(0);
        for i in 0..r.nodal_force.len() {
            Loads {
                force: r.nodal_force[i],
                moment: r.nodal_moment[i],
            }
            .write(&mut sl[i * LOADS_LEN..(i + 1) * LOADS_LEN]);
        }
        Loads {
            force: r.hub_force,
            moment: r.hub_moment,
        }
        .write(outputs.port(1));
        outputs
            .port(2)
            .copy_from_slice(&[r.thrust, r.torque, r.power]);
        outputs.port(3)[0] = hub_wind.x.hypot(hub_wind.y);
        Ok(())
    }
    fn dynamics(
        &mut self,
        state: &StateView,
        inputs: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        let r = self.evaluate(state.t, state.x, &inputs)?;
        out.xdot.copy_from_slice(&r.xdot);
        Ok(())
    }
    fn end_step(&mut self, state: &StateView, inputs: PortValues) -> Result<(), SubsystemError> {
        check_inputs(&inputs)?;
        // Keep the evaluation of the converged point for the channels (see `converged`).
        self.converged_valid = self.cached
            && same_point(
                &self.cache_key,
                &self.kin_key,
                state.t,
                state.x,
                inputs.flat(),
            );
        if self.converged_valid {
            std::mem::swap(&mut self.cache, &mut self.converged);
            self.converged_key.clone_from(&self.cache_key);
            self.converged_inputs.clone_from(&self.kin_key);
        }
        // the held induction changes: evaluations at the same (t, x, u) differ from now on
        self.cached = false;
        self.load_kinematics(state.t, &inputs);
        self.model
            .update_quasi_steady(&self.kin, &self.wind_buf)
            .map_err(|e| SubsystemError::Failed(e.to_string()))?;
        Ok(())
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    /// The rotor's memory between steps; the kinematics and evaluation caches are keyed by their
    /// inputs (a hit equals a recomputation), so they are not part of the state.
    fn save_state(&self) -> Result<Vec<u8>, SubsystemError> {
        self.model.save_memory()
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), SubsystemError> {
        self.model.restore_memory(bytes)?;
        self.cached = false;
        self.converged_valid = false;
        self.kin_loaded = false;
        Ok(())
    }
    fn write_channels(&mut self, state: &StateView, inputs: PortValues, values: &mut [f64]) {
        let hub_wind = self.hub_wind(state.t, &inputs);
        let converged = self.converged_valid
            && same_point(
                &self.converged_key,
                &self.converged_inputs,
                state.t,
                state.x,
                inputs.flat(),
            );
        if !converged && self.evaluate(state.t, state.x, &inputs).is_err() {
            values.iter_mut().for_each(|v| *v = f64::NAN);
            return;
        }
        let r = if converged {
            &self.converged
        } else {
            &self.cache
        };
        let stations = &self.output_stations;
        let mut v = vec![
            r.thrust,
            r.torque,
            r.power,
            r.cp,
            r.ct,
            r.tsr,
            r.disk_speed,
            r.skew.to_degrees(),
            hub_wind.x,
            hub_wind.y,
            hub_wind.z,
        ];
        for &k in stations {
            let s = &r.sections[k - 1];
            v.extend_from_slice(&[
                s.axial_induction,
                s.tangential_induction,
                s.alpha.to_degrees(),
                s.phi.to_degrees(),
                s.theta.to_degrees(),
                s.cl,
                s.cd,
                s.cm,
                s.vrel,
                s.fn_,
                s.ft,
                s.f,
            ]);
        }
        values[..v.len()].copy_from_slice(&v);
    }
}
