//! ROSCO in Rust: the NREL ROSCO controller logic (v2.10), one call per controller sample.
//!
//! The call sequence, the order of the filters, the reset conventions and the constants follow
//! ROSCO's `DISCON` entry point, so that fed the same measurements the native controller and the
//! compiled library command the same torque and pitch. The blocks (thesis 2.2.4, Fig. 2.8):
//!
//! 1. **Measurement filters**: generator and rotor speed low-pass (1st or 2nd order at
//!    `F_LPFCornerFreq`) and notches; tower-top fore-aft accelerations through a 2nd-order
//!    low pass (`F_FlCornerFreq`) and a 1st-order high pass (`F_FlHighPassFreq`); the previous
//!    torque and pitch commands through 2nd-order low passes (inputs of the estimator and of the
//!    gain schedule).
//! 2. **Wind-speed estimator** (`WE_Mode`): 0 filtered hub wind, 1 immersion and invariance,
//!    2 extended Kalman filter on the states (rotor speed, turbulent and mean wind) with the Cp
//!    table.
//! 3. **Set points**: TSR-tracking generator-speed reference `TSR_opt V / R N` (`VS_ControlMode`
//!    2) or the power/torque-based ones (3, 4), filtered and saturated to
//!    `[VS_MinOMSpd, VS_RefSpd]`; the **set-point smoother** shifts the torque and pitch
//!    references apart: `dOmega = ((beta - beta_min)/0.524 k_VS - (P_rated - P)/P_rated k_PC) Omega_ref`,
//!    low-passed at `F_SSCornerFreq`; a positive shift lowers the torque reference, a negative one
//!    raises the pitch reference.
//! 4. **Generator torque**: PI on the speed error (TSR tracking), or the K omega^2 law of region
//!    2 with PI loops in regions 1.5 and 2.5 and constant torque/power in region 3
//!    (`VS_ControlMode` 1); limited by `VS_MaxTq`, the constant-power torque `P/(eta Omega_g)`
//!    and the rate `VS_MaxRat`.
//! 5. **Blade pitch**: PI on the generator-speed error with gains scheduled on the filtered
//!    pitch, anti-windup by clamping the integrator to `[beta_min, beta_max]`; minimum pitch from
//!    the peak-shaving table of the estimated wind speed (`PS_Mode`); plus the **floating
//!    feedback** `beta_float = -Kp_float(V) theta_dot_FA` with the fore-aft rotation rate integrated
//!    from the filtered acceleration (`Fl_Mode` 2; 1 uses the translational acceleration), or,
//!    as an option outside ROSCO, the platform pitch rate; then the pitch limits and rate limits.
//!
//! Features that `DISCON.IN` can switch on but that are not implemented here (IPC, yaw,
//! start-up/shut-down, power reference tracking, fixed-pitch mode, tower damper, open loop,
//! flaps, wake control, cable/structural control, ZeroMQ, external DLL) are refused with an error
//! naming the switch and its line, rather than silently ignored.

use crate::ControlError;
use crate::controller::{Controller, ControllerCommands, ControllerInputs, Diagnostic};
use crate::filters::{PiController, RateLimiter, SecondOrderSection, saturate};
use crate::params::{ParameterFile, RoscoParameters};
use crate::performance::{RotorPerformance, interp1d, interp2d};
use std::path::Path;

/// ROSCO's own (truncated) constants, kept so that the native and the library agree to rounding.
const R2D: f64 = 57.2957795130;
const D2R: f64 = 0.01745329251;
#[allow(clippy::approx_constant)]
const PI: f64 = 3.14159265359;

/// Where the floating feedback takes its rotation rate from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FloatingFeedbackSignal {
    /// As `DISCON.IN` says (`Fl_Mode` 1: translational, 2: rotational tower-top acceleration,
    /// filtered and integrated).
    FromParameterFile,
    /// The measured platform pitch rate, through the same band-pass filters (an IMU on the
    /// platform; thesis 2.2.4). Not a ROSCO mode.
    PlatformPitchRate,
}

/// Torque-controller state, ROSCO's `VS_State` numbering.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum TorqueRegion {
    Error = 0,
    Region1_5 = 1,
    Region2 = 2,
    Region2_5 = 3,
    Region3ConstantTorque = 4,
    Region3ConstantPower = 5,
}

#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
struct EkfState {
    om_r: f64,
    v_t: f64,
    v_m: f64,
    v_h: f64,
    xh: [f64; 3],
    p: [[f64; 3]; 3],
    k: [f64; 3],
}

/// All the filters and integrators, one per use (ROSCO's instance counters made explicit).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Blocks {
    gen_speed: SecondOrderSection,
    rot_speed: SecondOrderSection,
    gen_speed_notches: Vec<SecondOrderSection>,
    nac_acc_lpf: SecondOrderSection,
    fa_acc_lpf: SecondOrderSection,
    nac_acc_hpf: SecondOrderSection,
    fa_acc_hpf: SecondOrderSection,
    nac_acc_notches: Vec<SecondOrderSection>,
    fa_acc_notches: Vec<SecondOrderSection>,
    wind_estimate: SecondOrderSection,
    torque_command: SecondOrderSection,
    pitch_command: SecondOrderSection,
    vane_cos: SecondOrderSection,
    vane_sin: SecondOrderSection,
    hub_wind: SecondOrderSection,
    vs_ref_speed: SecondOrderSection,
    setpoint_smoother: SecondOrderSection,
    pitch_actuator: Vec<SecondOrderSection>,
    torque_pi: PiController,
    above_rated_torque_pi: PiController,
    below_rated_torque_pi: PiController,
    pitch_pi: PiController,
    fa_integrator: PiController,
    nac_integrator: PiController,
    torque_rate: RateLimiter,
    collective_pitch_rate: RateLimiter,
    blade_pitch_rate: [RateLimiter; 3],
    actuator_pitch_rate: [RateLimiter; 3],
}

/// The native ROSCO controller.
#[derive(Clone, Debug)]
pub struct Rosco {
    p: RoscoParameters,
    perf: Option<RotorPerformance>,
    dt: f64,
    floating_signal: FloatingFeedbackSignal,
    source: String,
    /// Everything that changes from call to call (a checkpoint saves it whole).
    s: RoscoState,
}

/// The controller's memory: filters, integrators, estimator and LocalVar values.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct RoscoState {
    b: Blocks,
    initialised: bool,
    // ROSCO LocalVar, same names where it helps reading against the Fortran
    bl_pitch: [f64; 3],
    pit_com: [f64; 3],
    pit_com_act: [f64; 3],
    bl_pitch_c_meas: f64,
    bl_pitch_c_meas_f: f64,
    gen_speed_f: f64,
    rot_speed_f: f64,
    nac_fa_acc_f: f64,
    fa_acc_f: f64,
    we_vw: f64,
    we_vw_f: f64,
    we_vw_i: f64,
    we_op: i32,
    we_op_last: i32,
    ekf: EkfState,
    we_cp: f64,
    hor_wind_v_f: f64,
    nac_vane_f_deg: f64,
    vs_last_gen_trq: f64,
    vs_last_gen_trq_f: f64,
    vs_last_gen_pwr: f64,
    vs_max_tq: f64,
    gen_tq: f64,
    gen_ar_tq: f64,
    gen_br_tq: f64,
    vs_ref_spd: f64,
    pc_ref_spd: f64,
    pc_spd_err: f64,
    vs_spd_err: f64,
    vs_spd_err_ar: f64,
    vs_spd_err_br: f64,
    vs_rgn3_pitch: f64,
    ss_del_omega_f: f64,
    pc_min_pit: f64,
    pc_max_pit: f64,
    pc_pi_command: f64,
    pc_pit_com_t: f64,
    fl_pit_com: f64,
    pc_kp: f64,
    pc_ki: f64,
    vs_state: TorqueRegion,
    pc_state: i32,
}

impl Rosco {
    /// Builds the controller from a `DISCON.IN` file at controller sample period `dt` (s). The
    /// rotor-performance file is read when the wind-speed estimator needs it.
    pub fn from_file(path: &Path, dt: f64) -> Result<Self, ControlError> {
        let (p, file) = RoscoParameters::read(path)?;
        check_supported(&p, &file)?;
        let perf = if p.WE_Mode > 0 {
            let [n_pitch, n_tsr] = p.PerfTableSize;
            Some(RotorPerformance::read(
                &p.performance_file(path),
                n_pitch,
                n_tsr,
            )?)
        } else {
            None
        };
        Self::new(p, &file, perf, dt)
    }

    /// Builds the controller from parameters already read (`file` for error messages).
    pub fn new(
        p: RoscoParameters,
        file: &ParameterFile,
        perf: Option<RotorPerformance>,
        dt: f64,
    ) -> Result<Self, ControlError> {
        if !dt.is_finite() || dt <= 0.0 {
            return Err(ControlError::InvalidInput {
                signal: "sample period".into(),
                reason: format!("must be > 0, found {dt}"),
            });
        }
        check_supported(&p, file)?;
        if p.WE_Mode > 0 && perf.is_none() {
            return Err(ControlError::InvalidParameter {
                path: file.path().to_path_buf(),
                line: file.line_of("WE_Mode"),
                name: "WE_Mode".into(),
                reason: "the wind-speed estimator needs the rotor-performance table (PerfFileName)"
                    .into(),
            });
        }
        let lpf = |w: f64| SecondOrderSection::low_pass_1(w, dt);
        let notch = |i: usize| {
            SecondOrderSection::notch(
                p.F_NotchFreqs[i - 1],
                p.F_NotchBetaNum[i - 1],
                p.F_NotchBetaDen[i - 1],
                dt,
            )
        };
        let speed_filter = || {
            if p.F_LPFType == 2 {
                SecondOrderSection::low_pass_2(p.F_LPFCornerFreq, p.F_LPFDamping, dt)
            } else {
                lpf(p.F_LPFCornerFreq)
            }
        };
        let [fl_w, fl_z] = p.F_FlCornerFreq;
        let b = Blocks {
            gen_speed: speed_filter(),
            rot_speed: speed_filter(),
            gen_speed_notches: p.F_GenSpdNotch_Ind.iter().map(|&i| notch(i)).collect(),
            nac_acc_lpf: SecondOrderSection::low_pass_2(fl_w, fl_z, dt),
            fa_acc_lpf: SecondOrderSection::low_pass_2(fl_w, fl_z, dt),
            nac_acc_hpf: SecondOrderSection::high_pass_1(p.F_FlHighPassFreq, dt),
            fa_acc_hpf: SecondOrderSection::high_pass_1(p.F_FlHighPassFreq, dt),
            nac_acc_notches: p.F_TwrTopNotch_Ind.iter().map(|&i| notch(i)).collect(),
            fa_acc_notches: p.F_TwrTopNotch_Ind.iter().map(|&i| notch(i)).collect(),
            wind_estimate: lpf(p.F_WECornerFreq),
            torque_command: SecondOrderSection::low_pass_2(p.F_LPFCornerFreq, 0.7, dt),
            pitch_command: SecondOrderSection::low_pass_2(p.F_LPFCornerFreq * 0.25, 0.7, dt),
            vane_cos: lpf(p.F_YawErr),
            vane_sin: lpf(p.F_YawErr),
            hub_wind: lpf(p.F_WECornerFreq / 10.0),
            vs_ref_speed: lpf(p.F_VSRefSpdCornerFreq),
            setpoint_smoother: lpf(p.F_SSCornerFreq),
            pitch_actuator: (0..3)
                .map(|_| {
                    if p.PA_Mode == 2 {
                        SecondOrderSection::low_pass_2(p.PA_CornerFreq, p.PA_Damping, dt)
                    } else {
                        lpf(p.PA_CornerFreq)
                    }
                })
                .collect(),
            torque_pi: PiController::default(),
            above_rated_torque_pi: PiController::default(),
            below_rated_torque_pi: PiController::default(),
            pitch_pi: PiController::default(),
            fa_integrator: PiController::default(),
            nac_integrator: PiController::default(),
            torque_rate: RateLimiter::default(),
            collective_pitch_rate: RateLimiter::default(),
            blade_pitch_rate: Default::default(),
            actuator_pitch_rate: Default::default(),
        };
        let s = RoscoState {
            vs_max_tq: p.VS_MaxTq,
            b,
            initialised: false,
            bl_pitch: [0.0; 3],
            pit_com: [0.0; 3],
            pit_com_act: [0.0; 3],
            bl_pitch_c_meas: 0.0,
            bl_pitch_c_meas_f: 0.0,
            gen_speed_f: 0.0,
            rot_speed_f: 0.0,
            nac_fa_acc_f: 0.0,
            fa_acc_f: 0.0,
            we_vw: 0.0,
            we_vw_f: 0.0,
            we_vw_i: 0.0,
            we_op: 1,
            we_op_last: 1,
            ekf: EkfState::default(),
            we_cp: 0.0,
            hor_wind_v_f: 0.0,
            nac_vane_f_deg: 0.0,
            vs_last_gen_trq: 0.0,
            vs_last_gen_trq_f: 0.0,
            vs_last_gen_pwr: 0.0,
            gen_tq: 0.0,
            gen_ar_tq: 0.0,
            gen_br_tq: 0.0,
            vs_ref_spd: 0.0,
            pc_ref_spd: 0.0,
            pc_spd_err: 0.0,
            vs_spd_err: 0.0,
            vs_spd_err_ar: 0.0,
            vs_spd_err_br: 0.0,
            vs_rgn3_pitch: 0.0,
            ss_del_omega_f: 0.0,
            pc_min_pit: 0.0,
            pc_max_pit: 0.0,
            pc_pi_command: 0.0,
            pc_pit_com_t: 0.0,
            fl_pit_com: 0.0,
            pc_kp: 0.0,
            pc_ki: 0.0,
            vs_state: TorqueRegion::Region2,
            pc_state: 0,
        };
        Ok(Rosco {
            source: file.path().display().to_string(),
            p,
            perf,
            dt,
            floating_signal: FloatingFeedbackSignal::FromParameterFile,
            s,
        })
    }

    /// Chooses the floating-feedback signal (default: as the parameter file says).
    pub fn with_floating_feedback_signal(mut self, signal: FloatingFeedbackSignal) -> Self {
        self.floating_signal = signal;
        self
    }

    /// The parameters.
    pub fn parameters(&self) -> &RoscoParameters {
        &self.p
    }

    /// Torque-controller region of the last step.
    pub fn torque_region(&self) -> TorqueRegion {
        self.s.vs_state
    }

    /// Estimated wind speed (unfiltered), m/s.
    pub fn wind_speed_estimate(&self) -> f64 {
        self.s.we_vw
    }

    /// Floating-feedback pitch contribution of the last step, rad.
    pub fn floating_feedback_pitch(&self) -> f64 {
        self.s.fl_pit_com
    }

    /// Set-point-smoother shift of the last step, rad/s (generator side).
    pub fn setpoint_shift(&self) -> f64 {
        self.s.ss_del_omega_f
    }

    /// Torque and pitch speed references of the last step, rad/s (generator side).
    pub fn speed_references(&self) -> (f64, f64) {
        (self.s.vs_ref_spd, self.s.pc_ref_spd)
    }

    /// Minimum pitch (peak shaving) of the last step, rad.
    pub fn minimum_pitch(&self) -> f64 {
        self.s.pc_min_pit
    }

    /// The unsaturated PI pitch command of the last step, rad.
    pub fn pitch_pi_command(&self) -> f64 {
        self.s.pc_pi_command
    }

    fn step_inner(&mut self, u: &ControllerInputs) -> Result<ControllerCommands, ControlError> {
        for (name, v) in [
            ("generator_speed", u.generator_speed),
            ("rotor_speed", u.rotor_speed),
            ("hub_wind_speed", u.hub_wind_speed),
            (
                "blade_pitch",
                u.blade_pitch[0] + u.blade_pitch[1] + u.blade_pitch[2],
            ),
            ("tower_top_fa_acceleration", u.tower_top_fa_acceleration),
            (
                "nacelle_fa_angular_acceleration",
                u.nacelle_fa_angular_acceleration,
            ),
            ("electrical_power", u.electrical_power),
            ("nacelle_vane", u.nacelle_vane),
        ] {
            if !v.is_finite() {
                return Err(ControlError::InvalidInput {
                    signal: name.into(),
                    reason: format!("non-finite value {v} at t = {} s", u.time),
                });
            }
        }
        let p = &self.p;
        let dt = self.dt;
        let first = !self.s.initialised;
        self.s.initialised = true;

        // ---- ReadAvrSWAP: the controller sees its own previous pitch command after the first call
        self.s.bl_pitch = if first {
            u.blade_pitch
        } else {
            self.s.pit_com_act
        };
        self.s.bl_pitch_c_meas =
            (self.s.bl_pitch[0] + self.s.bl_pitch[1] + self.s.bl_pitch[2]) / 3.0;
        let heading_deg = u.nacelle_heading * R2D;
        let mut fa_acc_nac = u.tower_top_fa_acceleration * (heading_deg * D2R).cos()
            + u.tower_top_ss_acceleration * (heading_deg * D2R).sin();
        let mut nac_fa_racc = u.nacelle_fa_angular_acceleration;
        let vs_gen_pwr_meas = u.electrical_power;

        // ---- SetParameters: initial values
        if first {
            self.s.pit_com = self.s.bl_pitch;
            self.s.we_vw = u.hub_wind_speed;
            self.s.we_vw_i = self.s.we_vw - p.WE_Gamma * u.rotor_speed;
            self.s.we_op = 1;
            self.s.we_op_last = 1;
            self.s.ss_del_omega_f = 0.0;
            self.s.gen_tq = if u.generator_speed > 0.98 * p.PC_RefSpd {
                p.VS_RtTq
            } else {
                p.VS_RtTq
                    .min(p.VS_Rgn2K * u.generator_speed * u.generator_speed)
            };
            self.s.vs_last_gen_trq = self.s.gen_tq;
            self.s.vs_max_tq = p.VS_MaxTq;
        }
        let vs_gen_pwr = if first {
            self.s.gen_tq * u.generator_speed * p.VS_GenEff / 100.0
        } else {
            vs_gen_pwr_meas
        };

        // ---- PreFilterMeasuredSignals
        let reset = first;
        self.s.gen_speed_f =
            self.s
                .b
                .gen_speed
                .step_or_reset(u.generator_speed, reset, u.generator_speed);
        self.s.rot_speed_f = self
            .s
            .b
            .rot_speed
            .step_or_reset(u.rotor_speed, reset, u.rotor_speed);
        for n in &mut self.s.b.gen_speed_notches {
            let x = self.s.gen_speed_f;
            self.s.gen_speed_f = n.step_or_reset(x, reset, x);
        }
        if first && u.time == 0.0 {
            nac_fa_racc = 0.0;
            fa_acc_nac = 0.0;
        }
        let rate_signal = match self.floating_signal {
            FloatingFeedbackSignal::FromParameterFile => nac_fa_racc,
            // The platform pitch rate is already a rate: it goes through the same band pass and
            // the integrator is bypassed below.
            FloatingFeedbackSignal::PlatformPitchRate => u.platform_pitch_rate,
        };
        let x = self
            .s
            .b
            .nac_acc_lpf
            .step_or_reset(rate_signal, reset, rate_signal);
        self.s.nac_fa_acc_f = self.s.b.nac_acc_hpf.step_or_reset(x, reset, x);
        let x = self
            .s
            .b
            .fa_acc_lpf
            .step_or_reset(fa_acc_nac, reset, fa_acc_nac);
        self.s.fa_acc_f = self.s.b.fa_acc_hpf.step_or_reset(x, reset, x);
        for (na, fa) in self
            .s
            .b
            .nac_acc_notches
            .iter_mut()
            .zip(self.s.b.fa_acc_notches.iter_mut())
        {
            let x = self.s.nac_fa_acc_f;
            self.s.nac_fa_acc_f = na.step_or_reset(x, reset, x);
            let x = self.s.fa_acc_f;
            self.s.fa_acc_f = fa.step_or_reset(x, reset, x);
        }
        self.s.we_vw_f = self
            .s
            .b
            .wind_estimate
            .step_or_reset(self.s.we_vw, reset, self.s.we_vw);
        self.s.vs_last_gen_trq_f = self.s.b.torque_command.step_or_reset(
            self.s.vs_last_gen_trq,
            reset,
            self.s.vs_last_gen_trq,
        );
        self.s.bl_pitch_c_meas_f = self.s.b.pitch_command.step_or_reset(
            self.s.bl_pitch_c_meas,
            reset,
            self.s.bl_pitch_c_meas,
        );
        let vane_deg = u.nacelle_vane * R2D;
        let (vc, vs) = ((vane_deg * D2R).cos(), (vane_deg * D2R).sin());
        let cf = self.s.b.vane_cos.step_or_reset(vc, reset, vc);
        let sf = self.s.b.vane_sin.step_or_reset(vs, reset, vs);
        self.s.nac_vane_f_deg = wrap_180(sf.atan2(cf) * R2D);

        // ---- WindSpeedEstimator
        self.wind_speed_estimator(u, first);

        // ---- PowerControlSetpoints (PRC_Mode 0): ratings 1, minimum pitch = fine pitch
        let p = &self.p;
        let prc_min_pitch = p.PC_FinePit;

        // ---- ComputeVariablesSetpoints
        let pc_ref_spd_prc = p.PC_RefSpd;
        let pc_ref_spd_ss = if self.s.ss_del_omega_f < 0.0 {
            pc_ref_spd_prc - self.s.ss_del_omega_f
        } else {
            pc_ref_spd_prc
        };
        self.s.pc_ref_spd = pc_ref_spd_ss;
        self.s.pc_spd_err = self.s.pc_ref_spd - self.s.gen_speed_f;
        let vs_ref_spd_tsr = match p.VS_ControlMode {
            2 => (p.VS_TSRopt * self.s.we_vw / p.WE_BladeRadius) * p.WE_GearboxRatio,
            3 => (vs_gen_pwr.max(0.0) / (p.VS_GenEff / 100.0) / p.VS_Rgn2K).powf(1.0 / 3.0),
            4 => (self.s.gen_tq.max(0.0) / p.VS_Rgn2K).powf(0.5),
            _ => p.VS_RefSpd,
        };
        let mut vs_ref = self
            .s
            .b
            .vs_ref_speed
            .step_or_reset(vs_ref_spd_tsr, reset, vs_ref_spd_tsr);
        vs_ref = saturate(vs_ref, p.VS_MinOMSpd, p.VS_RefSpd);
        if self.s.ss_del_omega_f > 0.0 {
            vs_ref -= self.s.ss_del_omega_f;
        }
        vs_ref = vs_ref.max(p.VS_MinOMSpd);
        self.s.vs_ref_spd = vs_ref;
        self.s.vs_spd_err = vs_ref - self.s.gen_speed_f;
        self.s.vs_spd_err_ar = vs_ref - self.s.gen_speed_f;
        self.s.vs_spd_err_br = p.VS_MinOMSpd - self.s.gen_speed_f;
        self.s.vs_rgn3_pitch = self.s.pc_min_pit + p.PC_Switch;

        // ---- StateMachine
        let vs_min_om_tq = p.VS_Rgn2K * p.VS_MinOMSpd * p.VS_MinOMSpd;
        let vs_max_om_tq = p.VS_Rgn2K * p.VS_RefSpd * p.VS_RefSpd;
        let region3 = if p.VS_ConstPower == 1 {
            TorqueRegion::Region3ConstantPower
        } else {
            TorqueRegion::Region3ConstantTorque
        };
        if first {
            if self.s.pit_com[0] >= self.s.vs_rgn3_pitch {
                self.s.pc_state = 1;
                self.s.vs_state = region3;
            } else {
                self.s.vs_state = TorqueRegion::Region2;
                self.s.pc_state = 0;
            }
        } else {
            self.s.pc_state = i32::from(p.PC_ControlMode == 1);
            self.s.vs_state = if self.s.bl_pitch_c_meas >= self.s.vs_rgn3_pitch {
                region3
            } else if self.s.gen_ar_tq >= vs_max_om_tq * 1.01 {
                TorqueRegion::Region2_5
            } else if self.s.gen_speed_f < p.VS_RefSpd && self.s.gen_br_tq >= vs_min_om_tq {
                TorqueRegion::Region2
            } else if self.s.gen_br_tq < vs_min_om_tq {
                TorqueRegion::Region1_5
            } else {
                TorqueRegion::Error
            };
        }

        // ---- SetpointSmoother
        if p.SS_Mode == 1 {
            let del_omega = (((self.s.bl_pitch_c_meas - self.s.pc_min_pit) / 0.524) * p.SS_VSGain
                - (p.VS_RtPwr - self.s.vs_last_gen_pwr) / p.VS_RtPwr * p.SS_PCGain)
                * p.PC_RefSpd;
            self.s.ss_del_omega_f = self
                .s
                .b
                .setpoint_smoother
                .step_or_reset(del_omega, reset, del_omega);
        } else {
            self.s.ss_del_omega_f = 0.0;
        }

        // ---- VariableSpeedControl
        let komega2 = p.VS_Rgn2K * self.s.gen_speed_f * self.s.gen_speed_f;
        let const_pwr = (p.VS_RtPwr / (p.VS_GenEff / 100.0)) / self.s.gen_speed_f;
        self.s.vs_max_tq = if p.VS_ConstPower == 1 {
            const_pwr.min(p.VS_MaxTq)
        } else {
            p.VS_RtTq
        };
        match p.VS_ControlMode {
            2..=4 => {
                self.s.gen_tq = self.s.b.torque_pi.step(
                    self.s.vs_spd_err,
                    p.VS_KP[0],
                    p.VS_KI[0],
                    p.VS_MinTq,
                    self.s.vs_max_tq,
                    dt,
                    self.s.vs_last_gen_trq,
                    reset,
                );
            }
            1 => {
                self.s.gen_ar_tq = self.s.b.above_rated_torque_pi.step(
                    self.s.vs_spd_err_ar,
                    p.VS_KP[0],
                    p.VS_KI[0],
                    vs_max_om_tq,
                    p.VS_ArSatTq,
                    dt,
                    vs_max_om_tq,
                    reset,
                );
                self.s.gen_br_tq = self.s.b.below_rated_torque_pi.step(
                    self.s.vs_spd_err_br,
                    p.VS_KP[0],
                    p.VS_KI[0],
                    p.VS_MinTq,
                    vs_min_om_tq,
                    dt,
                    vs_min_om_tq,
                    reset,
                );
                match self.s.vs_state {
                    TorqueRegion::Region1_5 => self.s.gen_tq = self.s.gen_br_tq,
                    TorqueRegion::Region2 => self.s.gen_tq = komega2,
                    TorqueRegion::Region2_5 => self.s.gen_tq = self.s.gen_ar_tq,
                    TorqueRegion::Region3ConstantTorque => self.s.gen_tq = p.VS_RtTq,
                    TorqueRegion::Region3ConstantPower => self.s.gen_tq = const_pwr,
                    TorqueRegion::Error => {}
                }
            }
            _ => self.s.gen_tq = 0.0,
        }
        self.s.gen_tq = saturate(self.s.gen_tq, p.VS_MinTq, p.VS_MaxTq.min(self.s.vs_max_tq));
        self.s.gen_tq = self.s.b.torque_rate.step(
            self.s.gen_tq,
            -p.VS_MaxRat,
            p.VS_MaxRat,
            dt,
            reset,
            self.s.gen_tq,
        );
        self.s.vs_last_gen_trq = self.s.gen_tq;
        self.s.vs_last_gen_pwr = vs_gen_pwr;
        let torque_command = self.s.vs_last_gen_trq.max(0.0);

        // ---- PitchControl
        if p.PC_ControlMode > 0 {
            self.s.pc_max_pit = if self.s.pc_state == 1 {
                p.PC_MaxPit
            } else {
                p.PC_FinePit
            };
            self.s.pc_kp = interp1d(&p.PC_GS_angles, &p.PC_GS_KP, self.s.bl_pitch_c_meas_f);
            self.s.pc_ki = interp1d(&p.PC_GS_angles, &p.PC_GS_KI, self.s.bl_pitch_c_meas_f);
            self.s.pc_pit_com_t = self.s.b.pitch_pi.step(
                self.s.pc_spd_err,
                self.s.pc_kp,
                self.s.pc_ki,
                self.s.pc_min_pit,
                self.s.pc_max_pit,
                dt,
                self.s.bl_pitch[0],
                reset,
            );
            self.s.pc_pi_command = self.s.pc_pit_com_t;
            self.s.pc_min_pit = if p.PS_Mode > 0 {
                interp1d(&p.PS_WindSpeeds, &p.PS_BldPitchMin, self.s.we_vw_f)
                    .max(prc_min_pitch)
                    .max(p.PC_FinePit)
            } else {
                p.PC_FinePit
            };
            if p.Fl_Mode > 0 {
                let kp_float = interp1d(&p.Fl_U, &p.Fl_Kp, self.s.we_vw_f);
                let fa_vel = self.s.b.fa_integrator.step(
                    self.s.fa_acc_f,
                    0.0,
                    1.0,
                    -100.0,
                    100.0,
                    dt,
                    0.0,
                    reset,
                );
                let nac_vel = match self.floating_signal {
                    FloatingFeedbackSignal::FromParameterFile => self.s.b.nac_integrator.step(
                        self.s.nac_fa_acc_f,
                        0.0,
                        1.0,
                        -100.0,
                        100.0,
                        dt,
                        0.0,
                        reset,
                    ),
                    FloatingFeedbackSignal::PlatformPitchRate => self.s.nac_fa_acc_f,
                };
                self.s.fl_pit_com = match (p.Fl_Mode, self.floating_signal) {
                    (_, FloatingFeedbackSignal::PlatformPitchRate) | (2, _) => -nac_vel * kp_float,
                    _ => -fa_vel * kp_float,
                };
                self.s.pc_pit_com_t += self.s.fl_pit_com;
            }
            self.s.pc_pit_com_t = saturate(self.s.pc_pit_com_t, self.s.pc_min_pit, p.PC_MaxPit);
            self.s.pc_pit_com_t = self.s.b.collective_pitch_rate.step(
                self.s.pc_pit_com_t,
                p.PC_MinRat,
                p.PC_MaxRat,
                dt,
                reset,
                self.s.bl_pitch_c_meas,
            );
            for k in 0..3 {
                let mut c = saturate(self.s.pc_pit_com_t, self.s.pc_min_pit, p.PC_MaxPit);
                c = self.s.b.blade_pitch_rate[k].step(
                    c,
                    p.PC_MinRat,
                    p.PC_MaxRat,
                    dt,
                    reset,
                    self.s.bl_pitch[k],
                );
                self.s.pit_com[k] = c;
            }
            for k in 0..3 {
                let mut a = match p.PA_Mode {
                    1 | 2 => self.s.b.pitch_actuator[k].step_or_reset(
                        self.s.pit_com[k],
                        reset,
                        self.s.pit_com[k],
                    ),
                    _ => self.s.pit_com[k],
                };
                a = saturate(a, p.PC_MinPit, p.PC_MaxPit);
                a = self.s.b.actuator_pitch_rate[k].step(
                    a,
                    p.PC_MinRat,
                    p.PC_MaxRat,
                    dt,
                    reset,
                    self.s.bl_pitch[k],
                );
                self.s.pit_com_act[k] = a;
            }
        } else {
            // No pitch control: hold fine pitch.
            self.s.pit_com = [p.PC_FinePit; 3];
            self.s.pit_com_act = self.s.pit_com;
        }
        let cmd = ControllerCommands {
            generator_torque: torque_command,
            blade_pitch: self.s.pit_com_act,
        };
        if !cmd.generator_torque.is_finite() || cmd.blade_pitch.iter().any(|b| !b.is_finite()) {
            return Err(ControlError::InvalidInput {
                signal: "controller state".into(),
                reason: format!("non-finite command at t = {} s", u.time),
            });
        }
        Ok(cmd)
    }

    #[allow(clippy::needless_range_loop)] // 3x3 matrix algebra reads best with indices
    fn wind_speed_estimator(&mut self, u: &ControllerInputs, first: bool) {
        let p = &self.p;
        let eps = f64::EPSILON;
        let speed_floor = 0.25 * p.VS_MinOMSpd / p.WE_GearboxRatio;
        let we_inp_speed = if self.s.rot_speed_f < speed_floor {
            speed_floor + eps
        } else {
            self.s.rot_speed_f
        };
        let max_op_pitch = self
            .perf
            .as_ref()
            .map_or(0.0, |perf| perf.pitch_deg[perf.pitch_deg.len() - 1] * D2R);
        let we_inp_pitch = saturate(self.s.bl_pitch_c_meas, p.PC_MinPit, max_op_pitch);
        let we_inp_torque = if self.s.vs_last_gen_trq_f < 0.0001 * p.VS_RtTq {
            0.0001 * p.VS_RtTq
        } else {
            self.s.vs_last_gen_trq_f
        };
        self.s.we_op_last = self.s.we_op;
        self.s.we_op = if (we_inp_pitch - self.s.bl_pitch_c_meas).abs() > 0.0
            || (we_inp_torque - self.s.vs_last_gen_trq_f).abs() > 0.0
            || (we_inp_speed - self.s.rot_speed_f).abs() > 0.0
        {
            0
        } else {
            1
        };
        let mut restart_wse = !first;
        if p.WE_Mode > 0 && self.s.we_op != self.s.we_op_last {
            restart_wse = false;
        }
        // restart_wse == false means "re-initialise" (ROSCO's RestartWSE = 0)
        let reinit = !restart_wse;
        let hub = self
            .s
            .b
            .hub_wind
            .step_or_reset(u.hub_wind_speed, reinit || first, self.s.we_vw);
        self.s.hor_wind_v_f = (self.s.nac_vane_f_deg * D2R).cos() * hub;

        let Some(perf) = self.perf.as_ref() else {
            self.s.we_vw = self.s.hor_wind_v_f;
            return;
        };
        let aero_torque = |rot_speed: f64, pitch: f64, we_vw: f64| -> f64 {
            let area = PI * (p.WE_BladeRadius * p.WE_BladeRadius);
            let lambda = rot_speed * p.WE_BladeRadius / we_vw.max(eps);
            let cp = interp2d(&perf.pitch_deg, &perf.tsr, &perf.cp, pitch * R2D, lambda);
            (0.5 * (p.WE_RhoAir * area) * ((we_vw * we_vw * we_vw) / rot_speed) * cp).max(0.0)
        };
        if p.WE_Mode == 1 && self.s.we_op > 0 {
            let tau_r = aero_torque(self.s.rot_speed_f, self.s.bl_pitch_c_meas, self.s.we_vw);
            let vw_i_dot =
                p.WE_Gamma / p.WE_Jtot * (self.s.vs_last_gen_trq * p.WE_GearboxRatio - tau_r);
            self.s.we_vw_i += vw_i_dot * self.dt;
            self.s.we_vw = self.s.we_vw_i + p.WE_Gamma * self.s.rot_speed_f;
        } else if p.WE_Mode == 2 && self.s.we_op > 0 {
            let l = 6.0 * p.WE_BladeRadius;
            let ti = 0.18;
            let r_m = 0.02;
            let e = &mut self.s.ekf;
            if reinit {
                e.om_r = we_inp_speed;
                e.v_t = 0.0;
                e.v_m = self.s.hor_wind_v_f.max(3.0);
                e.v_h = self.s.hor_wind_v_f.max(3.0);
                self.s.we_vw = e.v_m + e.v_t;
                e.xh = [e.om_r, e.v_t, e.v_m];
                e.p = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 1.0]];
                e.k = [0.0; 3];
                self.s.we_cp = 0.25;
            } else {
                let a_op = interp1d(&p.WE_FOPoles_v, &p.WE_FOPoles, e.v_h);
                let lambda = we_inp_speed.max(eps) * p.WE_BladeRadius / e.v_h;
                let cp_op = interp2d(
                    &perf.pitch_deg,
                    &perf.tsr,
                    &perf.cp,
                    we_inp_pitch * R2D,
                    lambda,
                )
                .max(0.0);
                self.s.we_cp = cp_op;
                let mut f = [[0.0; 3]; 3];
                let dfdv =
                    1.0 / (2.0 * p.WE_Jtot) * p.WE_RhoAir * PI * p.WE_BladeRadius.powf(2.0) * 1.0
                        / e.om_r
                        * 3.0
                        * cp_op
                        * e.v_h.powf(2.0);
                f[0][0] = a_op;
                f[0][1] = dfdv;
                f[0][2] = dfdv;
                f[1][1] = -PI * e.v_m / (2.0 * l);
                f[1][2] = -PI * e.v_t / (2.0 * l);
                let mut q = [[0.0; 3]; 3];
                q[0][0] = 0.00001;
                q[1][1] = (PI * e.v_m.powf(3.0) * (ti * ti)) / l;
                q[2][2] = 4.0 / 600.0;
                let tau_r = aero_torque(we_inp_speed, we_inp_pitch, self.s.we_vw);
                let a = PI * e.v_m / (2.0 * l);
                let dxh = [
                    1.0 / p.WE_Jtot * (tau_r - p.WE_GearboxRatio * we_inp_torque),
                    -a * e.v_t,
                    0.0,
                ];
                for i in 0..3 {
                    e.xh[i] += self.dt * dxh[i];
                }
                let pm = e.p;
                let mut np = pm;
                for i in 0..3 {
                    for j in 0..3 {
                        let mut fp = 0.0;
                        let mut pf = 0.0;
                        for k in 0..3 {
                            fp += f[i][k] * pm[k][j];
                            pf += pm[i][k] * f[j][k];
                        }
                        np[i][j] = pm[i][j] + self.dt * (fp + pf + q[i][j] - e.k[i] * r_m * e.k[j]);
                    }
                }
                let s = np[0][0] + r_m;
                e.k = [np[0][0] / s, np[1][0] / s, np[2][0] / s];
                let innovation = we_inp_speed - e.om_r;
                for i in 0..3 {
                    e.xh[i] += e.k[i] * innovation;
                }
                // (I - K H) P with H = [1 0 0], summed as MATMUL does
                let mut m = [[0.0; 3]; 3];
                for i in 0..3 {
                    for kk in 0..3 {
                        let h = if kk == 0 { 1.0 } else { 0.0 };
                        m[i][kk] = f64::from(u8::from(i == kk)) - e.k[i] * h;
                    }
                }
                let mut pp = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        let mut acc = 0.0;
                        for kk in 0..3 {
                            acc += m[i][kk] * np[kk][j];
                        }
                        pp[i][j] = acc;
                    }
                }
                e.p = pp;
                e.om_r = e.xh[0].max(eps);
                e.v_t = e.xh[1];
                e.v_m = e.xh[2];
                e.v_h = e.v_t + e.v_m;
                self.s.we_vw = e.v_m + e.v_t;
                if e.v_h.is_nan() {
                    e.om_r = we_inp_speed;
                    e.v_t = 0.0;
                    e.v_m = u.hub_wind_speed;
                    e.v_h = u.hub_wind_speed;
                    self.s.we_vw = e.v_m + e.v_t;
                }
            }
        } else {
            self.s.we_vw = self.s.hor_wind_v_f;
        }
    }
}

fn wrap_180(x: f64) -> f64 {
    if x <= -180.0 {
        x + 360.0
    } else if x > 180.0 {
        x - 360.0
    } else {
        x
    }
}

/// Refuses the switches the native controller does not implement, naming the line.
fn check_supported(p: &RoscoParameters, f: &ParameterFile) -> Result<(), ControlError> {
    let checks: [(&str, i64, &[i64], &str); 24] = [
        ("F_LPFType", p.F_LPFType, &[1, 2], "1 or 2"),
        ("IPC_ControlMode", p.IPC_ControlMode, &[0], "0 only"),
        ("VS_ControlMode", p.VS_ControlMode, &[0, 1, 2, 3, 4], "0-4"),
        ("VS_ConstPower", p.VS_ConstPower, &[0, 1], "0 or 1"),
        ("VS_FBP", p.VS_FBP, &[0], "0 only"),
        ("PC_ControlMode", p.PC_ControlMode, &[0, 1], "0 or 1"),
        ("Y_ControlMode", p.Y_ControlMode, &[0], "0 only"),
        ("SS_Mode", p.SS_Mode, &[0, 1], "0 or 1"),
        ("PRC_Mode", p.PRC_Mode, &[0], "0 only"),
        ("WE_Mode", p.WE_Mode, &[0, 1, 2], "0-2"),
        ("PS_Mode", p.PS_Mode, &[0, 1], "0 or 1"),
        ("SU_Mode", p.SU_Mode, &[0], "0 only"),
        ("SD_Mode", p.SD_Mode, &[0], "0 only"),
        ("Fl_Mode", p.Fl_Mode, &[0, 1, 2], "0-2"),
        ("TD_Mode", p.TD_Mode, &[0], "0 only"),
        ("TRA_Mode", p.TRA_Mode, &[0], "0 only"),
        ("Flp_Mode", p.Flp_Mode, &[0], "0 only"),
        ("OL_Mode", p.OL_Mode, &[0], "0 only"),
        ("PA_Mode", p.PA_Mode, &[0, 1, 2], "0-2"),
        ("PF_Mode", p.PF_Mode, &[0], "0 only"),
        ("AWC_Mode", p.AWC_Mode, &[0], "0 only"),
        ("Ext_Mode", p.Ext_Mode, &[0], "0 only"),
        ("ZMQ_Mode", p.ZMQ_Mode, &[0], "0 only"),
        ("CC_Mode", p.CC_Mode, &[0], "0 only"),
    ];
    for (name, value, ok, supported) in checks {
        if !ok.contains(&value) {
            return Err(ControlError::Unsupported {
                path: f.path().to_path_buf(),
                line: f.line_of(name),
                name: name.into(),
                value: value.to_string(),
                supported: format!("supported: {supported}"),
            });
        }
    }
    if p.StC_Mode != 0 {
        return Err(ControlError::Unsupported {
            path: f.path().to_path_buf(),
            line: f.line_of("StC_Mode"),
            name: "StC_Mode".into(),
            value: p.StC_Mode.to_string(),
            supported: "supported: 0 only".into(),
        });
    }
    Ok(())
}

impl Controller for Rosco {
    fn sample_period(&self) -> f64 {
        self.dt
    }

    fn step(&mut self, inputs: &ControllerInputs) -> Result<ControllerCommands, ControlError> {
        self.step_inner(inputs)
    }

    fn save_state(&self) -> Result<Vec<u8>, fwt_core::SubsystemError> {
        fwt_core::checkpoint::encode(&self.s)
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), fwt_core::SubsystemError> {
        let s: RoscoState = fwt_core::checkpoint::decode(bytes, "ROSCO")?;
        // Filters are saved with their coefficients: a checkpoint of another DISCON.IN would
        // carry other filters, so the sizes of the per-use filter banks are checked.
        if s.b.gen_speed_notches.len() != self.s.b.gen_speed_notches.len()
            || s.b.nac_acc_notches.len() != self.s.b.nac_acc_notches.len()
            || s.b.fa_acc_notches.len() != self.s.b.fa_acc_notches.len()
        {
            return Err(fwt_core::SubsystemError::Failed(
                "the checkpointed ROSCO state has other notch filters than this DISCON.IN".into(),
            ));
        }
        self.s = s;
        Ok(())
    }
    fn diagnostics(&self) -> Vec<Diagnostic> {
        vec![
            Diagnostic {
                name: "GenSpeedF",
                unit: "rad/s",
                value: self.s.gen_speed_f,
            },
            Diagnostic {
                name: "RotSpeedF",
                unit: "rad/s",
                value: self.s.rot_speed_f,
            },
            Diagnostic {
                name: "WE_Vw",
                unit: "m/s",
                value: self.s.we_vw,
            },
            Diagnostic {
                name: "WE_Vw_F",
                unit: "m/s",
                value: self.s.we_vw_f,
            },
            Diagnostic {
                name: "VS_RefSpd",
                unit: "rad/s",
                value: self.s.vs_ref_spd,
            },
            Diagnostic {
                name: "PC_RefSpd",
                unit: "rad/s",
                value: self.s.pc_ref_spd,
            },
            Diagnostic {
                name: "SS_DelOmegaF",
                unit: "rad/s",
                value: self.s.ss_del_omega_f,
            },
            Diagnostic {
                name: "PC_PICommand",
                unit: "rad",
                value: self.s.pc_pi_command,
            },
            Diagnostic {
                name: "PC_MinPit",
                unit: "rad",
                value: self.s.pc_min_pit,
            },
            Diagnostic {
                name: "Fl_PitCom",
                unit: "rad",
                value: self.s.fl_pit_com,
            },
            Diagnostic {
                name: "NacIMU_FA_AccF",
                unit: "rad/s^2",
                value: self.s.nac_fa_acc_f,
            },
            Diagnostic {
                name: "VS_State",
                unit: "-",
                value: self.s.vs_state as i32 as f64,
            },
            Diagnostic {
                name: "PC_State",
                unit: "-",
                value: self.s.pc_state as f64,
            },
        ]
    }

    fn describe(&self) -> String {
        format!("native ROSCO ({})", self.source)
    }
}
