//! # fwt-struct: structural dynamics
//!
//! What this crate implements now (thesis 2.2.2, 2.3.1):
//! - [`RigidBody6`]: one rigid body with six degrees of freedom and large rotations — the
//!   platform carrying a rigid turbine — as a [`fwt_core::Subsystem`] (equations in
//!   [`rigid_body`]);
//! - [`mass`]: mass properties (mass, centre of mass, inertia) of point, rigid and distributed
//!   components, combined by the parallel-axis theorem;
//! - [`RigidTurbine`]: the rigid turbine as a multibody chain on the platform (thesis 2.2.2, the
//!   7-DoF model): platform free, fixed or prescribed, rotor azimuth through an ideal gearbox,
//!   prescribed blade pitch; hub and blade-section motions out, aerodynamic hub loads and
//!   generator torque in (equations in [`rigid_turbine`]);
//! - [`turbine`]: the mass properties of platform, tower, nacelle, hub and blades assembled at
//!   their locations from ElastoDyn-style figures.
//!
//! - [`beam`]: flexible members (blades, tower) as 3D Euler-Bernoulli / Saint-Venant beam finite
//!   elements with section offsets, principal-axis angles, pre-twist and stiffness-proportional
//!   damping (thesis Eq. 2.12-2.21), reduced per substructure by Craig-Bampton (Eq. 2.22-2.27)
//!   into the reduced mass, stiffness and damping, boundary-node positions, recovery matrix and
//!   load mapping the multibody chain needs (see [`beam`] for the API, `docs/structure.md` for
//!   equations and validation);
//! - [`readers`]: section properties from ElastoDyn blade and tower files and BeamDyn blade
//!   files, with errors naming file, line and field.
//!
//! - [`flexible_chain`]: a flexible member as a multibody chain of floating-frame Craig-Bampton
//!   substructures (thesis 2.2.2, Fig. 2.5): exact large rotations between substructure frames,
//!   linear deformation inside, the elements' Gauss-point mass points (exactly the consistent
//!   mass), Lagrange's equations by a recursive Newton-Euler pass; static deflection, section
//!   points on the deformed member, point loads through their kinematics;
//! - [`FlexibleBlade`], [`FlexibleRotor`]: flexible blades on the hub as subsystems (BeamDyn and
//!   ElastoDyn channels; aerodynamic sections on the deformed blades), their root loads acting on
//!   the [`RigidTurbine`] (`rotor_loads`);
//! - [`FlexibleTower`]: the tower as a chain inside [`RigidTurbine`] (setting `tower`): everything
//!   above the tower top rides on its top frame.
//!
//! Not here: nacelle yaw DOF, pitch-rate inertia of flexible blades, an ElastoDyn-like modal
//! member option (see `docs/structure.md`).
//!
//! Gravity acts along -Z with magnitude `g`; the weight and its moment are computed at the
//! displaced pose (no small-angle approximation).
//!
//! ## Example
//! ```
//! use fwt_struct::{MassProperties, RigidBody6};
//! use nalgebra::{Matrix3, Vector3};
//! let mass = MassProperties { mass: 1.0e6, center_of_mass: Vector3::new(0.0, 0.0, -1.0),
//!     inertia_about_cm: Matrix3::from_diagonal(&Vector3::new(1e8, 1e8, 2e8)) };
//! let body = RigidBody6::new("platform", mass, 9.80665, &["hydro_loads"], [0.0; 6], [0.0; 6]);
//! let mut r = [0.0; 6];
//! body.residual(&[0.0; 6], &[0.0; 6], &[0.0; 6], &Default::default(), &mut r);
//! assert!((r[2] - 1.0e6 * 9.80665).abs() < 1e-6); // the unsupported weight
//! ```
pub mod beam;
pub mod flexible_blade;
pub mod flexible_chain;
pub mod flexible_tower;
pub mod mass;
pub mod readers;
pub mod rigid_body;
pub mod rigid_turbine;
pub mod turbine;

pub use flexible_blade::{BladeMounting, FlexibleBlade, FlexibleRotor};
pub use flexible_chain::{FlexibleChain, NodeLoad};
pub use flexible_tower::FlexibleTower;
pub use mass::{LineMass, MassProperties};
pub use rigid_body::RigidBody6;
pub use rigid_turbine::{
    BaseMotion, DrivetrainTorsion, GeneratorTorqueSource, PitchSource, RigidTurbine,
    RigidTurbineSettings, RotorSpeed, Signal, YawBearing,
};
pub use turbine::{TurbineMass, TurbineMassInput};

/// Invalid structural input, naming the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct StructError {
    pub field: String,
    pub reason: String,
}

impl StructError {
    pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> Self {
        StructError {
            field: field.to_string(),
            reason: reason.into(),
        }
    }
}
