//! Any [`Controller`] (native ROSCO or an external library) as a discrete `fwt_core::Subsystem`.
//!
//! The controller is sampled every `sample_period` seconds in
//! [`Subsystem::update_discrete`] from the converged inputs; its commands are held in between
//! (zero-order hold), so no output depends directly on an input (no feedthrough). The measured
//! generator torque and electrical power the controller is given are its own held torque
//! command and `eta T_g Omega_g` (an ideal generator with efficiency `eta`).

use crate::controller::{Controller, ControllerCommands, ControllerInputs};
use fwt_core::{
    ChannelSpec, PortKind, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError,
};

/// Input port indices.
pub mod input {
    /// Generator speed, rad/s.
    pub const GENERATOR_SPEED: usize = 0;
    /// Rotor speed, rad/s.
    pub const ROTOR_SPEED: usize = 1;
    /// Measured blade pitch (3), rad.
    pub const BLADE_PITCH: usize = 2;
    /// Hub-height wind speed, m/s.
    pub const HUB_WIND_SPEED: usize = 3;
    /// Tower-top fore-aft translational acceleration, m/s^2.
    pub const TOWER_TOP_FA_ACCELERATION: usize = 4;
    /// Nacelle fore-aft rotational acceleration, rad/s^2.
    pub const NACELLE_FA_ANGULAR_ACCELERATION: usize = 5;
    /// Platform pitch rate, rad/s.
    pub const PLATFORM_PITCH_RATE: usize = 6;
}

/// Output port indices.
pub mod output {
    /// Demanded generator torque (high-speed shaft), N m.
    pub const GENERATOR_TORQUE: usize = 0;
    /// Demanded blade pitch (3), rad.
    pub const BLADE_PITCH: usize = 1;
}

/// The input ports every controller subsystem offers (the turbine wires all of them).
pub fn controller_input_ports() -> Vec<PortSpec> {
    vec![
        PortSpec::new("generator_speed", PortKind::Scalar, "rad/s")
            .nominal(100.0)
            .describe("generator (high-speed shaft) speed"),
        PortSpec::new("rotor_speed", PortKind::Scalar, "rad/s")
            .nominal(1.0)
            .describe("rotor speed"),
        PortSpec::new("blade_pitch", PortKind::Vector(3), "rad")
            .nominal(0.1)
            .describe("measured blade pitch angles"),
        PortSpec::new("hub_wind_speed", PortKind::Scalar, "m/s")
            .nominal(10.0)
            .describe("hub-height horizontal wind speed"),
        PortSpec::new("tower_top_fa_acceleration", PortKind::Scalar, "m/s^2")
            .describe("tower-top fore-aft translational acceleration"),
        PortSpec::new(
            "nacelle_fa_angular_acceleration",
            PortKind::Scalar,
            "rad/s^2",
        )
        .nominal(0.01)
        .describe("nacelle fore-aft (pitch) rotational acceleration"),
        PortSpec::new("platform_pitch_rate", PortKind::Scalar, "rad/s")
            .nominal(0.01)
            .describe("platform pitch rate (used by FloatingFeedbackSignal::PlatformPitchRate)"),
    ]
}

/// The output ports every controller subsystem drives.
pub fn controller_output_ports() -> Vec<PortSpec> {
    vec![
        PortSpec::new("generator_torque", PortKind::Scalar, "N m")
            .nominal(4e4)
            .describe("demanded generator torque, high-speed shaft"),
        PortSpec::new("blade_pitch_command", PortKind::Vector(3), "rad")
            .nominal(0.1)
            .describe("demanded blade pitch angles"),
    ]
}

/// A controller plugged into the coordinator.
pub struct ControllerSubsystem {
    name: String,
    controller: Box<dyn Controller>,
    generator_efficiency: f64,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    channels: Vec<ChannelSpec>,
    /// (index into diagnostics, scale to channel unit)
    channel_map: Vec<(usize, f64)>,
    held: ControllerCommands,
    diagnostics: Vec<f64>,
}

impl ControllerSubsystem {
    /// Wraps `controller`; `initial` is what the outputs hold before the first sample,
    /// `generator_efficiency` (0-1) converts the torque command into the measured electrical
    /// power.
    pub fn new(
        name: impl Into<String>,
        controller: Box<dyn Controller>,
        initial: ControllerCommands,
        generator_efficiency: f64,
    ) -> Self {
        let inputs = controller_input_ports();
        let outputs = controller_output_ports();
        let mut channels = vec![
            ChannelSpec::new("GenTq", "kN-m"),
            ChannelSpec::new("BlPitchC1", "deg"),
            ChannelSpec::new("BlPitchC2", "deg"),
            ChannelSpec::new("BlPitchC3", "deg"),
        ];
        let mut channel_map = Vec::new();
        for (i, d) in controller.diagnostics().iter().enumerate() {
            let (unit, scale) = match d.unit {
                "rad/s" => ("rpm", 60.0 / (2.0 * std::f64::consts::PI)),
                "rad" => ("deg", 180.0 / std::f64::consts::PI),
                "rad/s^2" => ("deg/s^2", 180.0 / std::f64::consts::PI),
                u => (u, 1.0),
            };
            channels.push(ChannelSpec::new(d.name, unit));
            channel_map.push((i, scale));
        }
        ControllerSubsystem {
            name: name.into(),
            controller,
            generator_efficiency,
            inputs,
            outputs,
            channels,
            channel_map,
            held: initial,
            diagnostics: Vec::new(),
        }
    }

    /// The held commands.
    pub fn commands(&self) -> ControllerCommands {
        self.held
    }

    /// The wrapped controller.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }
}

impl Subsystem for ControllerSubsystem {
    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        false
    }
    fn sample_period(&self) -> Option<f64> {
        Some(self.controller.sample_period())
    }

    fn outputs(
        &mut self,
        _state: &StateView,
        _inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        outputs.port(output::GENERATOR_TORQUE)[0] = self.held.generator_torque;
        outputs
            .port(output::BLADE_PITCH)
            .copy_from_slice(&self.held.blade_pitch);
        Ok(())
    }

    fn update_discrete(&mut self, t: f64, u: PortValues) -> Result<(), SubsystemError> {
        let pitch = u.port(input::BLADE_PITCH);
        let gen_speed = u.port(input::GENERATOR_SPEED)[0];
        let inputs = ControllerInputs {
            time: t,
            generator_speed: gen_speed,
            rotor_speed: u.port(input::ROTOR_SPEED)[0],
            generator_torque: self.held.generator_torque,
            electrical_power: self.generator_efficiency * self.held.generator_torque * gen_speed,
            blade_pitch: [pitch[0], pitch[1], pitch[2]],
            hub_wind_speed: u.port(input::HUB_WIND_SPEED)[0],
            tower_top_fa_acceleration: u.port(input::TOWER_TOP_FA_ACCELERATION)[0],
            nacelle_fa_angular_acceleration: u.port(input::NACELLE_FA_ANGULAR_ACCELERATION)[0],
            platform_pitch_rate: u.port(input::PLATFORM_PITCH_RATE)[0],
            ..Default::default()
        };
        self.held = self
            .controller
            .step(&inputs)
            .map_err(|e| SubsystemError::Failed(format!("{}: {e}", self.name)))?;
        self.diagnostics = self
            .controller
            .diagnostics()
            .iter()
            .map(|d| d.value)
            .collect();
        Ok(())
    }

    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    fn save_state(&self) -> Result<Vec<u8>, SubsystemError> {
        let controller = self.controller.save_state()?;
        fwt_core::checkpoint::encode(&(&self.held, &self.diagnostics, controller))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), SubsystemError> {
        let (held, diagnostics, controller): (ControllerCommands, Vec<f64>, Vec<u8>) =
            fwt_core::checkpoint::decode(bytes, &self.name)?;
        self.controller.restore_state(&controller)?;
        self.held = held;
        self.diagnostics = diagnostics;
        Ok(())
    }

    fn write_channels(&mut self, _state: &StateView, _inputs: PortValues, values: &mut [f64]) {
        values[0] = self.held.generator_torque / 1000.0;
        for k in 0..3 {
            values[1 + k] = self.held.blade_pitch[k].to_degrees();
        }
        for (slot, &(i, scale)) in values[4..].iter_mut().zip(&self.channel_map) {
            *slot = self.diagnostics.get(i).copied().unwrap_or(0.0) * scale;
        }
    }
}
