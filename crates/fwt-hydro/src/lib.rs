//! # fwt-hydro: linear platform hydrodynamics
//!
//! Potential-flow loads on a floating platform in the time domain, from a frequency-domain
//! database in WAMIT format, as in the thesis (section 2.2.1) and HydroDyn (`PotMod = 1`):
//!
//! ```text
//!   F_hydro(t) = F_b0 - K_hs xi(t) - A_inf xi''(t) - F_r(t) + F_e(t)                 (2.1)
//!   F_r(t)     = int_0^t K(t - tau) xi'(tau) d tau                                   (2.2)
//!   K(t)       = (2/pi) int_0^inf B(omega) cos(omega t) d omega                      (2.3)
//!   K(i w)     = B(w) + i w [A(w) - A_inf]                                           (2.4)
//!   x' = A_r x + B_r xi',   F_r = C_r x            (state-space alternative, 2.6-2.10)
//!   F_moor     = F_0 - K_moor xi - C_moor xi'                                  (2.28-2.29)
//! ```
//!
//! `xi = [x, y, z, roll, pitch, yaw]` of the platform reference point (Euler angles X-Y'-Z'' from
//! the orientation, see `fwt_core::rigid`), `xi' = [v; omega]`, `xi'' = [a; alpha]` (earth-frame
//! velocity and angular velocity, as HydroDyn uses them); loads are about the reference point,
//! earth components. The first-order wave excitation `F_e` (Eq. 2.5) is part of the platform
//! subsystem when a sea is given (`PlatformHydro::with_excitation`, frequency synthesis from the
//! `.3` data, HydroDyn `ExctnMod = 1`, or `with_excitation_state_space`, `ExctnMod = 2`); the
//! sea comes from [`waves`] (JONSWAP synthesis) or
//! [`wave_components`] (SeaState's components, OpenFAST's very wave record). The viscous drag of
//! Morison members ([`drag`]) is a subsystem of its own.
//!
//! ## Modules
//! - [`wamit`]: readers for `.1` (added mass, damping; `PER = -1`/`0` rows), `.3` (excitation
//!   per heading), `.hst` (hydrostatics), dimensionalised to SI (`rho`, `g`, `ULEN`).
//! - [`kernel`]: Eq. (2.3) by a DCT-I, discretised exactly as HydroDyn (checked against the kernel
//!   HydroDyn prints: 3.6e-6 of the diagonal scale for the ITI barge).
//! - [`convolution`]: Eq. (2.2), trapezoidal rule; the history part once per step (a partitioned
//!   FFT convolution from 256 lags on).
//! - [`statespace`]: the state-space model and its realisation from the kernel by ERA.
//! - [`platform`]: the [`fwt_core::Subsystem`] `PlatformHydro` (`platform_motion` in,
//!   `hydro_loads` out, channels `B1HdS*`, `B1Rdt*`, `B1Add*`, `Hydro*`).
//! - [`mooring`]: the subsystem `LinearMooring` (`mooring_loads`, channels `B1Add*`).
//! - [`catenary`]: the quasi-static elastic catenary line with seabed contact and friction of
//!   MAP++/FAST (closure equations solved by Newton, analytic `d(HF, VF)/d(l, h)`).
//! - [`map_input`]: reader of MAP++ input files (line dictionary, nodes, lines, `repeat`, `depth`).
//! - [`catenary_mooring`]: the mooring system of such lines and its subsystem `CatenaryMooring`, a
//!   drop-in replacement of `LinearMooring` (same ports; channels `T[n]`, `TAnch[n]`, `Moor*`;
//!   analytic Jacobians; `stiffness_6x6` about any pose).
//! - [`mooring_table`]: catenary mooring loads tabulated over (surge, heave, pitch), trilinear or
//!   tricubic interpolation (thesis 4.4.1). Equations and measured accuracy: `docs/mooring.md`.
//! - [`waves`]: JONSWAP spectrum and seeded random-phase synthesis of elevation and excitation;
//!   finite-depth Airy kinematics at fixed points; cached phasors `exp(i w_k t)`.
//! - [`wave_components`]: reader of SeaState's complex wave components (`*_wave_components.csv`).
//! - [`excitation_ss`]: the state-space excitation model (HydroDyn `ExctnMod = 2`, driven by the
//!   elevation `tc` ahead), as states of `PlatformHydro::with_excitation_state_space`.
//! - [`drag`]: viscous drag of cylindrical members, strip-integrated as HydroDyn's Morison
//!   members with `PropPot = TRUE` (the subsystem `MorisonDrag`, `drag_loads`, channels
//!   `MrsnFD*`/`MrsnMD*`).
//!
//! ## Assumptions
//! - Linear potential flow about the undisplaced position; `K_hs` holds buoyancy terms only
//!   (WAMIT's VCG = 0 convention): the weight and its large-angle moment belong to the rigid body.
//!   `F_b0 = rho g V (0, 0, 1, y_b, -x_b, 0)`.
//! - `K_hs xi` uses the Euler angles, not a small-angle rotation vector, as HydroDyn does.
//! - The convolution needs a constant step (it resamples the kernel to the first step it sees)
//!   and the coordinator to call `end_step` once per converged step, in order.
//! - Single body, 6 DoFs (no generalised modes).
//!
//! ## Example: hydrostatic loads of the ITI barge at 4 deg pitch
//! ```
//! use fwt_hydro::platform::{PlatformHydro, PlatformHydroParams, RadiationModel};
//! use nalgebra::Matrix6;
//! let (rho, g) = (1025.0, 9.80665);
//! let mut c_hs = Matrix6::zeros();
//! c_hs[(2, 2)] = rho * g * 1500.0; // rho g A_wp
//! c_hs[(4, 4)] = rho * g * (212_500.0 + 6000.0 * -2.0); // rho g (I_wp + V z_b)
//! let hydro = PlatformHydro::new("hydro", PlatformHydroParams {
//!     rho, g, displaced_volume: 6000.0, centre_of_buoyancy_xy: [0.0, 0.0],
//!     hydrostatic_stiffness: c_hs, added_mass_inf: Matrix6::zeros(),
//!     radiation: RadiationModel::None, additional: None,
//! }).unwrap();
//! let dofs = fwt_hydro::kinematics::PlatformDofs {
//!     displacement: nalgebra::Vector6::new(0.0, 0.0, -0.127, 0.0, 4f64.to_radians(), 0.0),
//!     velocity: nalgebra::Vector6::zeros(), acceleration: nalgebra::Vector6::zeros(),
//! };
//! let f = hydro.load_parts(&[], &dofs).hydrostatic;
//! assert!((f[2] - 6.2226e7).abs() < 1e3);   // HydroDyn B1HdSFzi at t = 0 of the free decay
//! assert!((f[4] + 1.4070e8).abs() < 1e4);   // B1HdSMyi
//! ```
// Parameter checks are written `!(x > 0.0)` on purpose: NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the equations (DoF i, j; lag k) and often address several arrays.
#![allow(clippy::needless_range_loop)]

pub mod catenary;
pub mod catenary_mooring;
pub mod convolution;
pub mod drag;
pub mod error;
pub mod excitation_ss;
pub mod kernel;
pub mod kinematics;
mod linear;
pub mod map_input;
pub mod mooring;
pub mod mooring_table;
pub mod platform;
pub mod statespace;
pub mod wamit;
pub mod wave_components;
pub mod waves;

pub use error::HydroError;
