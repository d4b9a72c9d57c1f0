//! # fwt-coordinator: the one implicit integrator of coupled subsystems
//!
//! Assembles [`fwt_core::Subsystem`]s port to port into one coupled system and integrates it
//! implicitly ([`coordinator`]); linearises any assembly about a converged state and computes its
//! modes ([`linearize`]); transforms linear models of a three-bladed rotor to multi-blade
//! coordinates and averages them over azimuth ([`mbc`]); ships canonical linear subsystems with
//! exact solutions for tests ([`testkit`]). It depends on the port interface (`fwt-core`) only,
//! so a downstream crate that couples hydro + structure (or its own subsystems) does not pull in
//! the case files, the 2D BEM, the identification or the CLI of `fwt-sim`.
//!
//! ## The integrator (equations in [`coordinator`])
//! All equations are balanced at `t_{n+1}`: second-order coordinates by generalized-alpha in the
//! Arnold-Bruls form (second order for every `rho_inf`), first-order states by BDF2 (backward
//! Euler on the first step) or the trapezoidal rule; the unknowns of a step are `q''_{n+1}` and
//! `x_{n+1}`, solved by Newton with subsystem outputs evaluated inside the residual in
//! feedthrough order, so hydrodynamic added mass enters the system mass matrix. The Newton matrix
//! comes from the chain rule through the port connections and is reused across steps while the
//! iteration contracts (thesis 2.3.5 uses Simulink's ode15s on the same coupled system; OpenFAST
//! v5's glue code solves its tightly coupled modules in the same spirit). Discrete subsystems
//! (controllers) are updated at their sample period with zero-order-held outputs.
//!
//! Assumptions: every sample period is an integer multiple of the step; every coordinate has
//! mass (the system mass matrix `dr/dq''` is regular); subsystems evaluate their outputs and
//! residuals as pure functions of the state and inputs between `begin_step` and `end_step`.
//!
//! ## Example
//! ```
//! use fwt_coordinator::testkit::LinearSecondOrder;
//! use fwt_coordinator::{AssemblyBuilder, IntegratorSettings};
//! use nalgebra::DMatrix;
//! let osc = LinearSecondOrder::new("osc", DMatrix::from_element(1, 1, 1.0), DMatrix::zeros(1, 1),
//!     DMatrix::from_element(1, 1, 4.0), vec![1.0], vec![0.0], false);
//! let mut b = AssemblyBuilder::new();
//! b.add(Box::new(osc));
//! let mut c = b.build(IntegratorSettings { dt: 0.01, ..Default::default() }, 0.0).unwrap();
//! for _ in 0..157 { c.step().unwrap(); }            // about half a period (pi / 2 s)
//! assert!((c.coordinates().0[0] - (2.0 * c.time()).cos()).abs() < 1e-3);
//! ```

// `!(x > 0.0)` is how the input checks reject NaN along with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod coordinator;
pub mod linearize;
pub mod mbc;
pub mod testkit;

pub use coordinator::{
    AssemblyBuilder, AssemblyError, Coordinator, FirstOrderScheme, IntegratorSettings, SolverStats,
    StepError, SystemJacobians,
};
