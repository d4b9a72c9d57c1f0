//! ROSCO's speed-regulation loops as a continuous-time subsystem, for linearisation.
//!
//! The discrete [`crate::ControllerSubsystem`] holds its commands between samples, so a
//! linearisation of the coupled turbine sees it frozen (the open-loop plant). This subsystem
//! writes the same loops as first-order states that the coordinator integrates and
//! differentiates like any other, so the linear model is the closed loop; it has the same ports
//! as the discrete controller and is selected by `[control] controller = "continuous_pi"`.
//!
//! Equations (the parameters of a ROSCO `DISCON.IN`):
//!
//! ```text
//!   omega_f' = w_c (omega_g - omega_f)              generator-speed low-pass (F_LPFCornerFreq)
//!   e        = omega_ref - omega_f                  omega_ref = PC_RefSpd
//!   beta_I'  = ki(beta_I) e s                       s fades from 1 to 0 over the last 1e-2 rad
//!                                                   before PC_MinPit / PC_MaxPit when e pushes
//!                                                   outward (anti-windup)
//!   beta     = clamp(beta_I + kp(beta_I) e)         blade-pitch command (all three blades)
//!   T_g      = (1 - w) min(VS_Rgn2K omega_f^2, VS_RtTq) + w T_3,   w = clamp((beta - PC_MinPit) / PC_Switch, 0, 1)
//!   T_3      = min(VS_RtPwr / (eta omega_f), VS_MaxTq)   (VS_ConstPower = 1; VS_RtTq otherwise)
//! ```
//!
//! `kp`, `ki` are ROSCO's gain schedules (PC_GS_KP, PC_GS_KI over PC_GS_angles), scheduled on the
//! integrator state: at the operating point (`e = 0`) the command equals the integrator, so the
//! schedule and its linearisation are ROSCO's (which schedules on its own previous command).
//!
//! Assumptions (the differences to ROSCO, all outside a linearisation above rated):
//! - continuous filters instead of ROSCO's bilinear discrete ones (identical below a tenth of
//!   the Nyquist frequency: the 1.57 rad/s LPF at 80 Hz sampling);
//! - no set-point smoother, peak shaving, pitch-rate or torque-rate limit, wind-speed estimator,
//!   floating feedback or region-2.5 PI: below rated the torque is the `K omega^2` law, which
//!   TSR tracking reproduces in steady operation; the blend `w` over the first PC_Switch of pitch
//!   keeps the torque continuous between the regions.
//!   A first-order LPF only (`F_LPFType` 1); any other filter setting is refused by name.

use crate::ControlError;
use crate::params::RoscoParameters;
use crate::performance::interp1d;
use crate::subsystem::{controller_input_ports, controller_output_ports, input, output};
use fwt_core::{
    ChannelSpec, DynamicsOut, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};

/// Pitch (rad) over which the integrator's rate towards a limit fades out (0.57 deg). It must
/// exceed what one step moves the integrator (`h |ki e|` <= 0.0125 s x 0.25 rad/s = 0.003 rad for
/// the NREL 5-MW): with 1e-3 rad a step jumped over the fade, where the rate's derivative is
/// zero, and Newton alternated between the two sides without converging.
pub const CLAMP_WIDTH: f64 = 1e-2;

/// Index of the filtered generator speed and of the pitch integrator among the states.
const SPEED_FILTER: usize = 0;
const PITCH_INTEGRAL: usize = 1;

/// The parameters of the continuous loops, from a ROSCO parameter file.
#[derive(Clone, Debug, PartialEq)]
pub struct ContinuousPiParameters {
    /// Low-pass corner frequency of the generator speed (rad/s).
    pub filter_corner: f64,
    /// Pitch-controller reference generator speed (rad/s).
    pub reference_speed: f64,
    /// Gain schedule: pitch angles (rad), proportional (s) and integral (-) gains.
    pub schedule_pitch: Vec<f64>,
    pub schedule_kp: Vec<f64>,
    pub schedule_ki: Vec<f64>,
    /// Pitch limits (rad).
    pub min_pitch: f64,
    pub max_pitch: f64,
    /// Pitch above the minimum over which the torque blends from region 2 to region 3 (rad).
    pub region_switch: f64,
    /// Region-2 torque constant (N m s^2/rad^2), rated and maximum torque (N m).
    pub region2_k: f64,
    pub rated_torque: f64,
    pub max_torque: f64,
    /// Rated electrical power (W) and generator efficiency (0-1) of constant-power region 3;
    /// `None`: constant torque.
    pub constant_power: Option<(f64, f64)>,
    /// Factor on both pitch gains (1: ROSCO's; 0: the pitch frozen at the integrator).
    pub gain_scale: f64,
    /// `(scale, until)`: the gains are scaled by `scale` instead for `t < until` (s). A run-up
    /// with a slower loop reaches the operating point where the tuned loop is unstable on the
    /// floating platform (the integral action makes it the same point), so that a
    /// linearisation at `until` sees the tuned loop at rest.
    pub run_up: Option<(f64, f64)>,
}

impl ContinuousPiParameters {
    /// From ROSCO's parameters; refuses filter settings it does not represent.
    pub fn from_rosco(p: &RoscoParameters) -> Result<Self, ControlError> {
        let refuse = |signal: &str, reason: String| ControlError::InvalidInput {
            signal: signal.into(),
            reason,
        };
        if p.F_LPFType != 1 {
            return Err(refuse(
                "F_LPFType",
                format!(
                    "the continuous PI has the first-order speed filter only (F_LPFType = 1), got {}",
                    p.F_LPFType
                ),
            ));
        }
        if !p.F_GenSpdNotch_Ind.is_empty() {
            return Err(refuse(
                "F_GenSpdNotch_Ind",
                "the continuous PI has no notch filter on the generator speed".into(),
            ));
        }
        if p.F_LPFCornerFreq.is_nan() || p.F_LPFCornerFreq <= 0.0 {
            return Err(refuse(
                "F_LPFCornerFreq",
                format!("must be positive, got {}", p.F_LPFCornerFreq),
            ));
        }
        if p.PC_GS_angles.is_empty()
            || p.PC_GS_angles.len() != p.PC_GS_KP.len()
            || p.PC_GS_angles.len() != p.PC_GS_KI.len()
        {
            return Err(refuse(
                "PC_GS_angles",
                "the gain schedule needs as many KP and KI entries as angles".into(),
            ));
        }
        Ok(ContinuousPiParameters {
            filter_corner: p.F_LPFCornerFreq,
            reference_speed: p.PC_RefSpd,
            schedule_pitch: p.PC_GS_angles.clone(),
            schedule_kp: p.PC_GS_KP.clone(),
            schedule_ki: p.PC_GS_KI.clone(),
            min_pitch: p.PC_MinPit,
            max_pitch: p.PC_MaxPit,
            region_switch: p.PC_Switch.max(1e-6),
            region2_k: p.VS_Rgn2K,
            rated_torque: p.VS_RtTq,
            max_torque: p.VS_MaxTq,
            constant_power: (p.VS_ConstPower == 1).then_some((p.VS_RtPwr, p.VS_GenEff / 100.0)),
            gain_scale: 1.0,
            run_up: None,
        })
    }

    /// Gains `(kp, ki)` at time `t` and the integrator pitch `beta_i`.
    pub fn gains(&self, t: f64, beta_i: f64) -> (f64, f64) {
        let scale = match self.run_up {
            Some((scale, until)) if t < until => scale,
            _ => self.gain_scale,
        };
        (
            scale * interp1d(&self.schedule_pitch, &self.schedule_kp, beta_i),
            scale * interp1d(&self.schedule_pitch, &self.schedule_ki, beta_i),
        )
    }

    /// Generator torque (N m) at time `t`, the filtered speed and the integrator pitch.
    pub fn torque(&self, t: f64, speed_filtered: f64, beta_i: f64) -> f64 {
        let region2 = (self.region2_k * speed_filtered * speed_filtered).min(self.rated_torque);
        let region3 = match self.constant_power {
            Some((power, efficiency)) => {
                (power / (efficiency * speed_filtered.max(1e-3))).min(self.max_torque)
            }
            None => self.rated_torque,
        };
        // The region follows the pitch command, as ROSCO's follows its pitch: a large speed
        // error that drives the command to fine pitch is region 2 even while the integrator
        // still holds a region-3 pitch.
        let beta = self.pitch(t, speed_filtered, beta_i);
        let w = ((beta - self.min_pitch) / self.region_switch).clamp(0.0, 1.0);
        (1.0 - w) * region2 + w * region3
    }

    /// Pitch command (rad) at time `t`, the filtered speed and the integrator pitch.
    pub fn pitch(&self, t: f64, speed_filtered: f64, beta_i: f64) -> f64 {
        let (kp, _) = self.gains(t, beta_i);
        let e = self.reference_speed - speed_filtered;
        (beta_i + kp * e).clamp(self.min_pitch, self.max_pitch)
    }

    /// Rate of the pitch integrator. Anti-windup: a rate pushing beyond a pitch limit fades to
    /// zero over the last [`CLAMP_WIDTH`] before it (a hard switch makes the implicit step's
    /// equation `x = x_n + h g(x)` without a solution at the limit: Newton stalls there).
    pub fn integrator_rate(&self, t: f64, speed_filtered: f64, beta_i: f64) -> f64 {
        let (_, ki) = self.gains(t, beta_i);
        let rate = ki * (self.reference_speed - speed_filtered);
        let room = if rate < 0.0 {
            beta_i - self.min_pitch
        } else {
            self.max_pitch - beta_i
        };
        rate * (room / CLAMP_WIDTH).clamp(0.0, 1.0)
    }
}

/// The continuous loops as a subsystem with the discrete controller's ports.
pub struct ContinuousPi {
    name: String,
    parameters: ContinuousPiParameters,
    initial_speed: f64,
    initial_pitch: f64,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    states: Vec<VariableSpec>,
    channels: Vec<ChannelSpec>,
}

impl ContinuousPi {
    /// Starts with the filter at `initial_generator_speed` (rad/s) and the integrator at
    /// `initial_pitch` (rad, clamped to the pitch limits).
    pub fn new(
        name: impl Into<String>,
        parameters: ContinuousPiParameters,
        initial_generator_speed: f64,
        initial_pitch: f64,
    ) -> Self {
        let initial_pitch = initial_pitch.clamp(parameters.min_pitch, parameters.max_pitch);
        ContinuousPi {
            name: name.into(),
            initial_speed: initial_generator_speed,
            initial_pitch,
            inputs: controller_input_ports(),
            outputs: controller_output_ports(),
            states: vec![
                VariableSpec::new("GenSpeedF", "rad/s", 100.0, 100.0),
                VariableSpec::new("PitchIntegral", "rad", 0.1, 0.01),
            ],
            channels: vec![
                ChannelSpec::new("GenTq", "kN-m"),
                ChannelSpec::new("BlPitchC1", "deg"),
                ChannelSpec::new("BlPitchC2", "deg"),
                ChannelSpec::new("BlPitchC3", "deg"),
                ChannelSpec::new("GenSpeedF", "rpm"),
            ],
            parameters,
        }
    }

    /// The parameters.
    pub fn parameters(&self) -> &ContinuousPiParameters {
        &self.parameters
    }
}

impl Subsystem for ContinuousPi {
    fwt_core::stateless_checkpoint!();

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
        x[SPEED_FILTER] = self.initial_speed;
        x[PITCH_INTEGRAL] = self.initial_pitch;
    }
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        // The commands are functions of the states only (the filter is the lag).
        false
    }

    fn outputs(
        &mut self,
        state: &StateView,
        _inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let (speed, beta_i) = (state.x[SPEED_FILTER], state.x[PITCH_INTEGRAL]);
        outputs.port(output::GENERATOR_TORQUE)[0] = self.parameters.torque(state.t, speed, beta_i);
        outputs
            .port(output::BLADE_PITCH)
            .fill(self.parameters.pitch(state.t, speed, beta_i));
        Ok(())
    }

    fn dynamics(
        &mut self,
        state: &StateView,
        inputs: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        let generator_speed = inputs.port(input::GENERATOR_SPEED)[0];
        if !generator_speed.is_finite() {
            return Err(SubsystemError::InvalidInput {
                port: "generator_speed".into(),
                reason: format!("{}: not finite ({generator_speed})", self.name),
            });
        }
        let (speed, beta_i) = (state.x[SPEED_FILTER], state.x[PITCH_INTEGRAL]);
        out.xdot[SPEED_FILTER] = self.parameters.filter_corner * (generator_speed - speed);
        out.xdot[PITCH_INTEGRAL] = self.parameters.integrator_rate(state.t, speed, beta_i);
        Ok(())
    }

    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    fn write_channels(&mut self, state: &StateView, _inputs: PortValues, values: &mut [f64]) {
        let (speed, beta_i) = (state.x[SPEED_FILTER], state.x[PITCH_INTEGRAL]);
        values[0] = self.parameters.torque(state.t, speed, beta_i) / 1000.0;
        values[1..4].fill(self.parameters.pitch(state.t, speed, beta_i).to_degrees());
        values[4] = speed * 60.0 / std::f64::consts::TAU;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> Option<ContinuousPiParameters> {
        let discon = fwt_core::testdata::reference_file("openfast/deck/DISCON.IN")?;
        let (p, _) = RoscoParameters::read(&discon).unwrap();
        Some(ContinuousPiParameters::from_rosco(&p).unwrap())
    }

    #[test]
    fn the_loops_are_rosco_at_the_operating_point() {
        let Some(c) = reference() else { return };
        // At the reference speed the integrator stands still and the command is the integrator.
        let beta = 0.15;
        assert_eq!(c.integrator_rate(0.0, c.reference_speed, beta), 0.0);
        assert_eq!(c.pitch(0.0, c.reference_speed, beta), beta);
        // Gains: ROSCO's schedule at that pitch (between the breakpoints 0.141 and 0.156 rad).
        let (kp, ki) = c.gains(0.0, beta);
        let t = (beta - 0.141) / (0.156 - 0.141);
        assert!((kp - (-1.308e-2 + t * (-1.187e-2 + 1.308e-2))).abs() < 1e-12);
        assert!((ki - (-5.735e-3 + t * (-5.312e-3 + 5.735e-3))).abs() < 1e-12);
        // Overspeed pitches to feather (negative gains, e = ref - speed < 0).
        assert!(c.integrator_rate(0.0, c.reference_speed + 1.0, beta) > 0.0);
        assert!(c.pitch(0.0, c.reference_speed + 1.0, beta) > beta);
        // Region 3: constant power P / (eta omega) = 5 MW / (0.944 * 122.91 rad/s) = 43.09 kN m.
        let t3 = c.torque(0.0, c.reference_speed, beta);
        assert!((t3 - 5e6 / (0.944 * 122.90967)).abs() < 1e-6 * t3, "{t3}");
        // Region 2: K omega^2 at fine pitch.
        let w = 100.0;
        assert!((c.torque(0.0, w, 0.0) - 2.31055 * w * w).abs() < 1e-9);
        // The integrator stays at the limit when the error pushes outward.
        assert_eq!(c.integrator_rate(0.0, c.reference_speed - 10.0, 0.0), 0.0);
    }

    #[test]
    fn the_torque_is_continuous_between_the_regions() {
        let Some(c) = reference() else { return };
        let w = c.reference_speed;
        let mut last = c.torque(0.0, w, c.min_pitch);
        for k in 1..=200 {
            let beta = c.min_pitch + 2.0 * c.region_switch * k as f64 / 200.0;
            let t = c.torque(0.0, w, beta);
            assert!((t - last).abs() < 0.02 * c.rated_torque, "jump at {beta}");
            last = t;
        }
        // Far below the reference speed the command is at fine pitch, whatever the integrator
        // holds: region-2 torque, not region 3's (which would stall the rotor).
        let slow = 0.8 * w;
        assert_eq!(c.pitch(0.0, slow, 0.2), c.min_pitch);
        assert_eq!(c.torque(0.0, slow, 0.2), 2.31055 * slow * slow);
    }

    #[test]
    fn the_run_up_scales_the_gains_until_its_end() {
        let Some(mut c) = reference() else { return };
        let (kp, ki) = c.gains(0.0, 0.15);
        c.run_up = Some((0.25, 100.0));
        assert_eq!(c.gains(99.9, 0.15), (0.25 * kp, 0.25 * ki));
        assert_eq!(c.gains(100.0, 0.15), (kp, ki));
        c.gain_scale = 0.0;
        assert_eq!(c.gains(150.0, 0.15), (0.0, 0.0));
    }
}
