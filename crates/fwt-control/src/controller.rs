//! What every controller (native ROSCO or an external Bladed-style library) takes and returns.

use crate::ControlError;

/// Measurements given to the controller at one sample instant. SI units, radians.
/// The Bladed `avrSWAP` record each one travels in is given in brackets.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerInputs {
    /// Simulation time, s [2].
    pub time: f64,
    /// Generator (high-speed shaft) speed, rad/s [20].
    pub generator_speed: f64,
    /// Rotor (low-speed shaft) speed, rad/s [21].
    pub rotor_speed: f64,
    /// Measured generator torque, N m [23].
    pub generator_torque: f64,
    /// Measured electrical power, W [15].
    pub electrical_power: f64,
    /// Measured blade pitch angles, rad [4, 33, 34].
    pub blade_pitch: [f64; 3],
    /// Hub-height horizontal wind speed, m/s [27] (ROSCO's wind-speed-estimator start value and
    /// fallback).
    pub hub_wind_speed: f64,
    /// Nacelle wind-vane angle (wind direction relative to the nacelle), rad [24].
    pub nacelle_vane: f64,
    /// Nacelle heading (yaw) angle, rad [37].
    pub nacelle_heading: f64,
    /// Tower-top fore-aft translational acceleration, m/s^2 [53].
    pub tower_top_fa_acceleration: f64,
    /// Tower-top side-side translational acceleration, m/s^2 [54].
    pub tower_top_ss_acceleration: f64,
    /// Nacelle fore-aft (pitch) rotational acceleration, rad/s^2 [83] (ROSCO `NacIMU_FA_RAcc`).
    pub nacelle_fa_angular_acceleration: f64,
    /// Platform pitch rate, rad/s [1011, extended interface].
    pub platform_pitch_rate: f64,
    /// Rotor azimuth, rad [60].
    pub azimuth: f64,
}

impl ControllerInputs {
    /// Every measurement rounded to single precision, as a Bladed-style library receives it in
    /// the `f32` swap array: what the native controller must see to be compared with one.
    pub fn rounded_to_f32(&self) -> ControllerInputs {
        let r = |x: f64| f64::from(x as f32);
        ControllerInputs {
            time: r(self.time),
            generator_speed: r(self.generator_speed),
            rotor_speed: r(self.rotor_speed),
            generator_torque: r(self.generator_torque),
            electrical_power: r(self.electrical_power),
            blade_pitch: self.blade_pitch.map(r),
            hub_wind_speed: r(self.hub_wind_speed),
            nacelle_vane: r(self.nacelle_vane),
            nacelle_heading: r(self.nacelle_heading),
            tower_top_fa_acceleration: r(self.tower_top_fa_acceleration),
            tower_top_ss_acceleration: r(self.tower_top_ss_acceleration),
            nacelle_fa_angular_acceleration: r(self.nacelle_fa_angular_acceleration),
            platform_pitch_rate: r(self.platform_pitch_rate),
            azimuth: r(self.azimuth),
        }
    }
}

/// Commands returned by the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerCommands {
    /// Demanded generator torque, N m [47].
    pub generator_torque: f64,
    /// Demanded blade pitch angles, rad [42, 43, 44].
    pub blade_pitch: [f64; 3],
}

/// A named controller output besides the commands, for result files.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostic {
    /// ROSCO/OpenFAST channel name, e.g. `"GenSpeedF"`.
    pub name: &'static str,
    /// Unit in the channel convention (`"rad/s"`, `"rad"`, `"-"` ...).
    pub unit: &'static str,
    /// Value in that unit.
    pub value: f64,
}

/// A discrete-time wind-turbine controller called every `sample_period` seconds.
///
/// The first [`Controller::step`] is the initialisation call (Bladed status 0), every later one a
/// regular call (status 1); [`Controller::finish`] is the last call (status -1).
pub trait Controller: Send {
    /// Controller sample period, s.
    fn sample_period(&self) -> f64;
    /// One controller call.
    fn step(&mut self, inputs: &ControllerInputs) -> Result<ControllerCommands, ControlError>;
    /// The final call; a controller may flush files or report a failure.
    fn finish(&mut self) -> Result<(), ControlError> {
        Ok(())
    }
    /// Internal signals after the last step (filtered speeds, states, contributions).
    fn diagnostics(&self) -> Vec<Diagnostic> {
        Vec::new()
    }
    /// A short description (for logs and result headers).
    fn describe(&self) -> String;
    /// The controller's memory between calls, as checkpoint bytes (`fwt_core::checkpoint`).
    /// The default refuses, naming the controller: a controller whose memory is not known
    /// cannot be resumed bit for bit.
    fn save_state(&self) -> Result<Vec<u8>, fwt_core::SubsystemError> {
        Err(fwt_core::checkpoint::unsupported(
            &self.describe(),
            "the controller does not implement `Controller::save_state`",
        ))
    }
    /// Restores what [`Controller::save_state`] wrote, on a controller built from the same
    /// parameters.
    fn restore_state(&mut self, _bytes: &[u8]) -> Result<(), fwt_core::SubsystemError> {
        Err(fwt_core::checkpoint::unsupported(
            &self.describe(),
            "the controller does not implement `Controller::restore_state`",
        ))
    }
}
