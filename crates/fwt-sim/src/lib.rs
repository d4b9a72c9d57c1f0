//! # fwt-sim: the coupled simulation
//!
//! This crate assembles [`fwt_core::Subsystem`]s into one coupled system and integrates it
//! implicitly ([`coordinator`]), reads case files ([`case`], [`quantity`]) and OpenFAST decks as
//! cases ([`deck`]), builds the models of a
//! case and runs them ([`runner`]), writes results in OpenFAST text, CSV and MCAP ([`output`]),
//! and provides the `fwt-sim` command-line tool.
//!
//! ## The integrator (equations in [`coordinator`])
//! All equations are balanced at `t_{n+1}`: second-order coordinates by generalized-alpha in the
//! Arnold-Bruls form (second order for every `rho_inf`), first-order states by BDF2 (or the
//! trapezoidal rule); the unknowns of a step are `q''_{n+1}` and `x_{n+1}`, solved by Newton with
//! subsystem outputs evaluated inside the residual in feedthrough order, so hydrodynamic added mass
//! enters the system mass matrix. The Newton matrix comes from the chain rule through the port
//! connections (thesis 2.3.5 uses Simulink's ode15s on the same coupled system; OpenFAST v5's glue
//! code solves its tightly coupled modules in the same spirit).
//!
//! ## Platform model of the ITI-barge free decay (thesis Eq. 2.1, 2.28-2.29)
//! `M(q) q'' + (gyroscopic terms) = F_gravity(q) + F_b0 - C_hs xi - A_inf xi'' - F_r + F_moor`, with
//! the rigid body of `fwt_struct::RigidBody6`, the hydrodynamics of `fwt_hydro::platform` (Cummins
//! convolution Eq. 2.2-2.4 or state space Eq. 2.6-2.7 for `F_r`) and the linear mooring
//! `F_moor = F0 - K_moor xi - C_moor xi'`.
//!
//! ## Example
//! ```
//! use fwt_sim::testkit::LinearSecondOrder;
//! use fwt_sim::{AssemblyBuilder, IntegratorSettings};
//! use nalgebra::DMatrix;
//! let osc = LinearSecondOrder::new("osc", DMatrix::from_element(1, 1, 1.0), DMatrix::zeros(1, 1),
//!     DMatrix::from_element(1, 1, 4.0), vec![1.0], vec![0.0], false);
//! let mut b = AssemblyBuilder::new();
//! b.add(Box::new(osc));
//! let mut c = b.build(IntegratorSettings { dt: 0.01, ..Default::default() }, 0.0).unwrap();
//! for _ in 0..157 { c.step().unwrap(); }            // about half a period (pi / 2 s)
//! assert!((c.coordinates().0[0] - (2.0 * c.time()).cos()).abs() < 1e-3);
//! ```
//!
//! Case files: `docs/case-format.md`; conventions: `docs/conventions.md`; sweeps, statistics
//! and damage-equivalent loads: [`sweep`], [`output::stats`], `docs/sweeps.md`.
// `!(x > 0.0)` is how the input checks reject NaN along with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod blades;
pub mod case;
pub mod coordinator;
pub mod deck;
pub mod linearize;
pub mod mbc;
pub mod nonlinear_hydro;
pub mod output;
pub mod quantity;
pub mod runner;
pub mod sea;
pub mod sweep;
pub mod testkit;
pub mod turbine;

pub use coordinator::{
    AssemblyBuilder, AssemblyError, Coordinator, FirstOrderScheme, IntegratorSettings, StepError,
    SystemJacobians,
};
