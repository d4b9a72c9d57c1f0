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
    cache_key: Vec<f64>,
    cache: Option<RotorResult>,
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
            cache: None,
            evaluations: 0,
        })
    }

    /// Kinematics from the flat inputs.
    pub fn kinematics(&self, inputs: &PortValues) -> RotorKinematics {
        let hub = RigidMotion::read(inputs.port(0));
        let shaft_axis = hub.orientation * Vector3::x();
        let sm = inputs.port(1);
        let sections = (0..self.model.n_nodes())
            .map(|i| {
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
            })
            .collect();
        RotorKinematics {
            hub_position: hub.position,
            shaft_axis,
            rotor_speed: hub.angular_velocity.dot(&shaft_axis),
            sections,
            pitch: inputs.port(2).to_vec(),
        }
    }

    fn wind_at(&self, t: f64, kin: &RotorKinematics) -> Vec<Vector3<f64>> {
        kin.sections
            .iter()
            .map(|s| self.wind.velocity(t, &s.position))
            .collect()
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
        self.cache = None;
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
        let flat = inputs.flat();
        let same = self.cache.is_some()
            && self.cache_key.len() == 1 + x.len() + flat.len()
            && self.cache_key[0] == t
            && self.cache_key[1..1 + x.len()] == *x
            && self.cache_key[1 + x.len()..] == *flat;
        if !same {
            check_inputs(inputs)?;
            let kin = self.kinematics(inputs);
            let wind = self.wind_at(t, &kin);
            let r = self
                .model
                .evaluate(&kin, &wind, x)
                .map_err(|e| SubsystemError::Failed(e.to_string()))?;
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
            self.cache_key.extend_from_slice(flat);
            self.cache = Some(r);
            self.evaluations += 1;
        }
        Ok(self.cache.as_ref().expect("cache filled above"))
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

fn check_inputs(inputs: &PortValues) -> Result<(), SubsystemError> {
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
        let kin = self.kinematics(&inputs);
        let wind = self.wind_at(state.t, &kin);
        self.model
            .update_quasi_steady(&kin, &wind)
            .map_err(|e| SubsystemError::Failed(e.to_string()))?;
        // the held induction changed: evaluations at the same (t, x, u) differ now
        self.cache = None;
        Ok(())
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, state: &StateView, inputs: PortValues, values: &mut [f64]) {
        let stations = self.output_stations.clone();
        let hub_wind = self.hub_wind(state.t, &inputs);
        let Ok(r) = self.evaluate(state.t, state.x, &inputs) else {
            values.iter_mut().for_each(|v| *v = f64::NAN);
            return;
        };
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
        for &k in &stations {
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
