//! # fwt-control: ROSCO in Rust and the Bladed DISCON controller interface
//!
//! The wind-turbine controller of the simulator (thesis 2.2.4 "Controls", 2.3.4 "Controls
//! implementation", Fig. 2.8): the NREL ROSCO strategy implemented natively ([`Rosco`]), and the
//! Bladed-style external-controller interface ([`DisconLibrary`]) through which any compiled
//! controller, the real ROSCO `libdiscon.so` among them, is run exactly as OpenFAST's ServoDyn
//! and Bladed run it. Both implement [`Controller`] and plug into the coordinator the same way,
//! as a discrete [`fwt_core::Subsystem`] ([`ControllerSubsystem`]) sampled at the controller
//! period.
//!
//! ## What is implemented
//! - [`filters`]: ROSCO's discrete filters, the bilinear maps of (thesis Table 2.2)
//!   `wc/(s + wc)` (generator-speed LPF, 1.5708 rad/s; set-point-smoother LPF, 0.6283 rad/s),
//!   `wc^2/(s^2 + 2 zeta wc s + wc^2)` (floating-feedback LPF, 0.55 rad/s, zeta 1),
//!   `s/(s + wc)` (floating-feedback HPF, 0.0104 rad/s) and the notch
//!   `(s^2 + 2 b_n wn s + wn^2)/(s^2 + 2 b_d wn s + wn^2)` (3.355 rad/s, zeta 0.25); the PI
//!   controller with integrator clamping (anti-windup) and the rate limiter.
//! - [`params`]: the `DISCON.IN` reader (parameters by name; errors name file, line and the
//!   expected value) and [`performance`]: the Cp/Ct/Cq table reader with ROSCO's look-ups.
//! - [`rosco`]: the control logic. Generator torque: TSR tracking
//!   `Omega_ref = lambda_opt V_est / R N` saturated to `[Omega_min, Omega_rated]` with a PI on
//!   the filtered generator-speed error (`VS_ControlMode` 2, the NREL 5-MW file), or the
//!   `K Omega^2` law of region 2 with PI loops in regions 1.5 and 2.5 (`VS_ControlMode` 1); in
//!   region 3 constant power `T_g = P_rated/(eta Omega_g)` or constant torque; torque-rate
//!   limit. Blade pitch: gain-scheduled PI `beta = kp(beta) e + I`, `I += T ki(beta) e`,
//!   `e = Omega_ref,PC - Omega_g,f`, `I` clamped to `[beta_min, beta_max]`; the set-point
//!   smoother `dOmega = ((beta - beta_min)/0.524 k_VS - (P_r - P)/P_r k_PC) Omega_rated`
//!   (low-passed) that raises the pitch reference below rated and lowers the torque reference
//!   above rated; the extended-Kalman-filter wind-speed estimator; peak shaving (minimum pitch
//!   from the estimated wind); floating feedback `beta_float = -Kp_float(V) theta_dot_FA`, the
//!   fore-aft rotation rate integrated (forward Euler) from the band-passed nacelle rotational
//!   acceleration (`Fl_Mode` 2) or the tower-top translational acceleration (`Fl_Mode` 1), or
//!   the platform pitch rate directly ([`FloatingFeedbackSignal::PlatformPitchRate`]); pitch and
//!   pitch-rate limits. Features of `DISCON.IN` that are not implemented are refused by name.
//! - [`discon`]: loading a library (`libloading`), filling and reading the single-precision
//!   `avrSWAP` array by the Bladed record numbers, the input-file and output-root strings, the
//!   `aviFAIL`/message returns; clear errors for a missing library, a missing symbol or a
//!   controller that reports failure.
//! - [`continuous_pi`]: ROSCO's speed loops (speed low-pass, gain-scheduled pitch PI, region-2
//!   `K Omega^2` / region-3 constant-power torque) as continuous states, a subsystem with the
//!   discrete controller's ports (`controller = "continuous_pi"`): the closed loop of a
//!   linearisation (docs/linearisation.md, "The closed loop").
//! - [`replay`]: open-loop replay of a recorded sequence (`fwt-sim control-replay`), NRMSE
//!   comparison, and the NREL 5-MW region sweep; [`drivetrain`]: a 1-DoF drivetrain driven by
//!   the tabulated steady aerodynamic torque `1/2 rho pi R^2 V^3 Cp(lambda, beta)/Omega`, the
//!   closed-loop plant of the checks.
//!
//! ## Assumptions
//! - Native and library agree to single-precision rounding (NRMSE ~2e-8 over the sweep) because
//!   the native follows ROSCO 2.10's call order, reset conventions, constants (its truncated
//!   `pi`, `R2D`, `D2R`) and expression order: ROSCO's logic has discrete switches triggered by
//!   rounding residuals (the estimator's operating flag when the pitch lands a residual below
//!   fine pitch), so agreeing to 1e-12 is not enough. Feed the native the inputs and sample
//!   period rounded to `f32` (what a Bladed library receives) to compare the two.
//! - After the first call ROSCO uses its own previous pitch command, not the measured pitch
//!   (as the library does).
//! - SI units and radians everywhere; channels use OpenFAST units (`kN-m`, `deg`, `rpm`).
//!
//! ## Example
//! ```
//! use fwt_control::{Controller, ControllerInputs, Rosco};
//! // ROSCO's NREL 5-MW parameter file of the reference deck (third-party; read from ../shared).
//! let Some(discon) = fwt_core::testdata::reference_file("openfast/deck/DISCON.IN") else { return };
//! let mut rosco = Rosco::from_file(&discon, 0.0125).unwrap();
//! let u = ControllerInputs { generator_speed: 122.9, rotor_speed: 1.267, hub_wind_speed: 14.0, ..Default::default() };
//! let cmd = rosco.step(&u).unwrap(); // the first call initialises
//! assert!(cmd.generator_torque > 40e3 && cmd.generator_torque < 47.5e3);
//! ```
pub mod config;
pub mod continuous_pi;
pub mod controller;
pub mod discon;
pub mod drivetrain;
pub mod error;
pub mod filters;
pub mod params;
pub mod performance;
pub mod replay;
pub mod rosco;
pub mod subsystem;

pub use config::{ControllerConfig, ControllerKind};
pub use continuous_pi::{ContinuousPi, ContinuousPiParameters};
pub use controller::{Controller, ControllerCommands, ControllerInputs, Diagnostic};
pub use discon::{DisconConfig, DisconLibrary, find_rosco_library};
pub use error::ControlError;
pub use params::{ParameterFile, RoscoParameters};
pub use performance::RotorPerformance;
pub use rosco::{FloatingFeedbackSignal, Rosco, TorqueRegion};
pub use subsystem::ControllerSubsystem;
