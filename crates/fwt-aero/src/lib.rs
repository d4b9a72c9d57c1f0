//! # fwt-aero: blade-element momentum rotor aerodynamics with Oye dynamic inflow and dynamic stall
//!
//! Unsteady aerodynamics of a rotor whose sections move arbitrarily (platform, tower, blade
//! motion), after thesis sections 2.2.3, 2.3.2 and 2.4.2 (Fig. 2.6-2.7), checked against
//! AeroDyn (OpenFAST).
//!
//! ## Equations, per blade section
//!
//! Velocities are resolved in the section frame (x towards the trailing edge, y upwind, z along
//! the span, thesis Fig. 2.1/2.6): with the wind `V_w` and the section velocity `V_b`,
//! `Vx = -(V_w - V_b)·y` (through the rotor) and `Vy = (V_w - V_b)·x` (in plane).
//!
//! 1. **Quasi-steady induction** ([`bem`]): the one-variable residual in the inflow angle
//!    `R(phi) = sin(phi)/(Vx - u) - cos(phi)/(Vy + v)` of Ning (2014) (thesis ref. 98), with
//!    Prandtl tip and hub losses, Buhl's Glauert correction for `k > 2/3`, tangential
//!    induction; the root is bracketed by a quadrant scan (guaranteed convergence when a root
//!    exists) and refined by Brent's method. When the previous angle still satisfies the residual
//!    within a tolerance the solve is skipped (thesis 2.2.3). Where the loss factor is zero (the
//!    tip node) the section carries no load by default; `AeroOptions::end_nodes = AeroDyn` gives
//!    it AeroDyn's `a = 1`, `a' = 0` inflow and the loads at `alpha = -(twist + pitch)`, with
//!    which the steady NREL 5-MW points equal AeroDyn's within 0.03 % (docs/aero.md).
//! 2. **Skewed wake** (not in the thesis; AeroDyn's default): Pitt/Peters,
//!    `u <- u [1 + 15 pi/32 (r/R) tan(chi/2) cos(psi)]`, `chi = (1 + 0.6 a) chi_0`, `chi_0` the
//!    angle between the rotor-averaged relative wind and the shaft, `psi` the section azimuth from
//!    the downwind side of the skewed wake. It is applied to the (filtered) induction the section
//!    sees, not to the input of the dynamic-inflow filter: a geometric, azimuth-dependent
//!    redistribution must not be lagged by the wake time constants.
//! 3. **Oye dynamic inflow** (thesis Fig. 2.7, "Dynamic inflow model"), per component of the
//!    induced velocity `W = (u, v)`:
//!    `W_int + tau1 dW_int/dt = W_qs + k tau1 dW_qs/dt`, `W + tau2 dW/dt = W_int`, `k = 0.6`,
//!    `tau1 = 1.1 / (1 - 1.3 min(a_bar, 0.5)) R / U0`, `tau2 = (0.39 - 0.26 (r/R)^2) tau1`;
//!    as continuous states `z = W_int - k W_qs`: `tau1 z' = (1 - k) W_qs - z`, so no derivative
//!    of the input is needed. `a_bar` is the area-weighted mean quasi-steady axial induction,
//!    `U0` the rotor-averaged relative wind along the shaft (AeroDyn `DBEMT_Mod = 2`). By default
//!    `W_qs` is solved once per step at the converged state and held over the next step
//!    ([`rotor::AeroOptions::hold_quasi_steady`]), as AeroDyn's DBEMT does. Each solve starts
//!    from the last three committed inflow angles extrapolated quadratically in time (a root in
//!    about two residual evaluations in steady operation; the scan decides the root's region,
//!    so the history never picks another root, see [`bem::solve_tracked`]).
//! 4. **Oye one-state dynamic stall** (thesis Fig. 2.7, "Dynamic stall model"):
//!    `df/dt = (f_st(alpha) - f) / T_f`, `T_f = T_f0 c / (2 V_rel)` (AeroDyn `UA_Mod = 6`),
//!    `Cl_dyn = f Cl_att + (1 - f) Cl_fs` with `Cl_att = Cl_alpha (alpha - alpha0)` and the steady
//!    separation function and fully separated lift from the Kirchhoff relation ([`polar`]); in
//!    steady flow this is the static polar wherever `0 <= f_st < 1` and `Cl_att` in the attached
//!    range (`f_st = 1`), as in AeroDyn. Blended out between 40 and 45 deg angle of attack
//!    (AeroDyn's `UACutout`).
//! 5. **Loads**: `Fn = q (Cl cos phi + Cd sin phi)`, `Ft = q (Cl sin phi - Cd cos phi)`,
//!    `q = rho V_rel^2 c / 2`, moment `q c Cm`; linearly varying along each element and
//!    integrated exactly (consistent lumping to the nodes), summed to hub loads, thrust, torque,
//!    power.
//!
//! ## Assumptions
//! Blade sections are 2-D strips: no spanwise flow, no tower influence, no aerodynamic centre
//! offsets (AeroDyn's `BlCrvAC`, `BlSwpAC` are read but not used), angle of attack at the section
//! reference point (AeroDyn samples at 3/4 chord), the first table of each airfoil file only.
//!
//! ## Modules
//! [`polar`] (airfoil polars, AeroDyn and project formats), [`blade`] (blade and rotor
//! definitions), [`bem`] (quasi-steady solve), [`rotor`] (the rotor model), [`subsystem`] (the
//! [`fwt_core::Subsystem`] implementation), [`wind`] and [`bts`] (inflow; [`kaimal`] generates
//! IEC Kaimal turbulence), [`driver`] (prescribed rigid-rotor motion, like AeroDyn's driver).
//!
//! ## Example
//! ```
//! use fwt_aero::bem::{solve, BemOptions, SectionSpec};
//! use fwt_aero::polar::Polar;
//! // a thin airfoil: Cl = 2 pi alpha, Cd = 0.01
//! let alpha: Vec<f64> = (-180..=180).map(|d| (d as f64).to_radians()).collect();
//! let cl = alpha.iter().map(|a| 2.0 * std::f64::consts::PI * a.sin() * a.cos()).collect();
//! let n = alpha.len();
//! let polar = Polar::new("thin", alpha, cl, vec![0.01; n], vec![0.0; n], None, None, None).unwrap();
//! let sec = SectionSpec { r: 40.0, chord: 3.0, n_blades: 3.0, hub_radius: 1.5, tip_radius: 63.0 };
//! let q = solve(10.0, 50.0, 0.02, &sec, &polar, &BemOptions::default(), None);
//! assert!(q.converged && q.a > 0.0 && q.a < 0.5);
//! ```
// `!(x > 0.0)` is used on purpose in input checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops over parallel tables read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

pub mod bem;
pub mod blade;
pub mod bts;
pub mod case;
pub mod driver;
pub mod error;
pub mod kaimal;
pub mod polar;
pub mod rotor;
pub mod subsystem;
pub mod wind;

pub use error::AeroError;
