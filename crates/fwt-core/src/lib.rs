//! # fwt-core: the `Subsystem` port interface
//!
//! Every physical model of the simulator (platform rigid body, hydrodynamics, mooring, rotor
//! aerodynamics, controller, ...) is a [`Subsystem`]: it declares named, typed input and output
//! ports ([`PortSpec`], [`PortKind`]: scalars, vectors, rigid-body motion and loads at a frame),
//! its second-order generalized coordinates and first-order states ([`VariableSpec`]), whether it
//! has a discrete update at its own sample time, which outputs depend directly on which inputs
//! (feedthrough), and optionally analytic Jacobians ([`Jacobians`]). The coordinator in `fwt-sim`
//! wires subsystems port to port and integrates all of them together implicitly.
//!
//! The equations a subsystem contributes (all at one time `t`):
//!
//! ```text
//!   r(q, q', q'', x, u, t) = 0          second-order coordinates (e.g. M(q) q'' - f = 0)
//!   x' = g(x, q, q', u, t)              first-order continuous states
//!   y  = h(q, q', q'', x, u, t)         outputs (depend on u only where declared)
//! ```
//!
//! Added mass is the case this design exists for: a hydrodynamic subsystem's load output depends
//! linearly on the platform acceleration it receives (`F = -A_inf a + ...`), and because the
//! coordinator solves for `q''` with the outputs evaluated *inside* the Newton residual, that
//! dependence lands in the system mass matrix instead of being lagged by a step.
//!
//! Rigid-body conventions (the flat layouts of motion and loads, the X-Y'-Z'' rotation sequence)
//! are in [`rigid`]; see `docs/conventions.md` and `docs/architecture.md` in the repository.
//!
//! ## Example: a linear spring-damper on one coordinate
//! ```
//! use fwt_core::*;
//! struct Spring { k: f64, c: f64, m: f64, ports: Vec<PortSpec>, coords: Vec<VariableSpec> }
//! impl Subsystem for Spring {
//!     fn name(&self) -> &str { "spring" }
//!     fn input_ports(&self) -> &[PortSpec] { &[] }
//!     fn output_ports(&self) -> &[PortSpec] { &self.ports }
//!     fn coordinates(&self) -> &[VariableSpec] { &self.coords }
//!     fn outputs(&mut self, s: &StateView, _u: PortValues, mut y: PortValuesMut) -> Result<(), SubsystemError> {
//!         y.port(0)[0] = s.q[0];
//!         Ok(())
//!     }
//!     fn dynamics(&mut self, s: &StateView, _u: PortValues, out: DynamicsOut) -> Result<(), SubsystemError> {
//!         out.residual[0] = self.m * s.qdd[0] + self.c * s.qd[0] + self.k * s.q[0];
//!         Ok(())
//!     }
//! }
//! let s = Spring { k: 4.0, c: 0.1, m: 1.0,
//!     ports: vec![PortSpec::new("position", PortKind::Scalar, "m")],
//!     coords: vec![VariableSpec::new("x", "m", 1.0, 4.0)] };
//! assert_eq!(s.output_ports()[0].kind.len(), 1);
//! ```
pub mod checkpoint;
pub mod fuzz;
pub mod metrics;
pub mod openfast_file;
pub mod openfast_out;
pub mod port;
pub mod rigid;
pub mod simd;
pub mod subsystem;
pub mod testdata;

pub use port::{PortKind, PortSpec, PortValues, PortValuesMut, SI_LAYOUT, port_offsets};
pub use subsystem::{
    ChannelSpec, DifferenceGroups, DynamicsOut, EnergyReport, Jacobians, PowerKind, PowerTerm,
    PrescribedInput, StateView, Subsystem, SubsystemError, VariableSpec,
};
