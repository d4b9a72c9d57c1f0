//! # fwt-sim: the coupled simulation
//!
//! This crate builds coupled simulations from case files: it reads case files ([`case`],
//! [`quantity`]) and OpenFAST decks as cases ([`deck`]), builds the models of a case and runs
//! them ([`runner`]) in the one implicit coordinator of the `fwt-coordinator` crate (re-exported
//! here as [`coordinator`], with [`linearize`], [`mbc`] and [`testkit`]), writes results in
//! OpenFAST text and binary, CSV and MCAP ([`output`]), runs design-load-case sweeps ([`sweep`])
//! and provides the `fwt-sim` command-line tool.
//!
//! ## The integrator
//! Equations, assumptions and an example of an assembly without case files: the
//! `fwt-coordinator` crate. All equations are balanced at `t_{n+1}`: generalized-alpha for the
//! second-order coordinates, BDF2 for the first-order states, Newton with added mass inside the
//! system mass matrix.
//!
//! ## Platform model of the ITI-barge free decay (thesis Eq. 2.1, 2.28-2.29)
//! `M(q) q'' + (gyroscopic terms) = F_gravity(q) + F_b0 - C_hs xi - A_inf xi'' - F_r + F_moor`, with
//! the rigid body of `fwt_struct::RigidBody6`, the hydrodynamics of `fwt_hydro::platform` (Cummins
//! convolution Eq. 2.2-2.4 or state space Eq. 2.6-2.7 for `F_r`) and the linear mooring
//! `F_moor = F0 - K_moor xi - C_moor xi'`.
//!
//! ## Example
//! A shipped case, with a `--set` override as on the command line, built into the coordinator
//! and stepped for 0.5 s (the platform released from 4 deg pitch has barely moved):
//! ```
//! use std::path::Path;
//! use fwt_sim::case::Case;
//! let case = Case::load(Path::new("../../cases/nrel5mw_itibarge/free_decay_pitch4.toml"),
//!     &["simulation.duration=1.0".to_string()]).unwrap();
//! let mut co = fwt_sim::runner::build(&case).unwrap();
//! co.initialize().unwrap();
//! for _ in 0..40 { co.step().unwrap(); }
//! assert!((co.time() - 40.0 * case.dt).abs() < 1e-9);
//! let pitch = co.coordinates().0[4];
//! assert!((pitch.to_degrees() - 4.0).abs() < 0.5, "pitch {} deg", pitch.to_degrees());
//! ```
//!
//! Case files: `docs/case-format.md`; conventions: `docs/conventions.md`; sweeps, statistics
//! and damage-equivalent loads: [`sweep`], [`output::stats`], `docs/sweeps.md`.
// `!(x > 0.0)` is how the input checks reject NaN along with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod blades;
pub mod case;
pub mod deck;
pub mod energy;
pub mod linearize;
pub mod mbc;
pub mod nonlinear_hydro;
pub mod output;
pub mod quantity;
pub mod runner;
pub mod sea;
pub mod sweep;
pub mod turbine;

pub use fwt_coordinator::{
    AssemblyBuilder, AssemblyError, Coordinator, FirstOrderScheme, IntegratorSettings, StepError,
    SystemJacobians, coordinator, testkit,
};
