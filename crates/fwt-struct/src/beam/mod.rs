//! # Beam finite elements and Craig-Bampton substructures (thesis 2.2.2, Eq. 2.12-2.27)
//!
//! Flexible blades and towers are straight members along their local z axis, built from
//! cross-section stations ([`BeamStation`], [`BeamSection`]) into 2-node, 12-DoF
//! Euler-Bernoulli / Saint-Venant elements ([`element`]): bending in two planes with cubic
//! Hermite functions, axial extension and torsion with linear ones, offsets of the tension,
//! shear and mass centres and principal-axis angles (Eq. 2.13-2.19), stiffness-proportional
//! damping (Eq. 2.20), pre-twist applied when the element matrices are assembled in the member
//! frame. A member is reduced by splitting it into substructures, each reduced by Craig-Bampton
//! (Eq. 2.22-2.27, [`craig_bampton`]).
//!
//! ## Frames and DoFs
//! Member frame: origin at the root (blade) or base (tower) on the reference axis, z along the
//! member. For blades the readers use OpenFAST's blade frame (x flapwise / downwind at zero
//! twist, y edgewise towards the trailing edge, z root to tip); for towers x fore-aft (downwind),
//! y side-to-side, z up. Every node has (u, v, w, theta_x, theta_y, theta_z): translations of
//! the reference axis and small rotations, in the member frame, SI units.
//!
//! ## What the multibody model uses
//! ```text
//! let member = BeamMember::from_stations(&stations, refine)?.with_damping(mu);
//! let reduced = ReducedMember::split_evenly(&member, n_substructures, ModeSelection::THESIS)?;
//! for sub in &reduced.substructures {
//!     sub.mass, sub.stiffness, sub.damping   // (12 + p) square, reduced coordinates
//!                                            // [u_b1 (6), u_b2 (6), q (p)]
//!     sub.boundary_positions()               // [first, last] boundary node, member frame
//!     sub.node_positions                     // all its nodes, member frame
//!     sub.recovery                           // T: nodal DoFs = T x (section motions)
//!     sub.generalized_forces(&nodal_loads)   // T^T f, f = 6 per node of the substructure
//! }
//! member.nodal_loads_from_distributed(&per_length)  // consistent nodal loads (Eq. 2.14)
//! ```
//! In a floating-frame chain, substructure k's frame sits at its first boundary node (the
//! previous substructure's tip); its first-boundary DoFs are then zero in that frame (clamped
//! in the floating frame) and its elastic coordinates are [u_b2, q]:
//! [`CraigBamptonSubstructure::floating_frame_matrices`] (rows/columns 6..12+p), and
//! [`CraigBamptonSubstructure::rigid_body_modes`] for the frame-motion coupling. [`ReducedMember::assemble_linear`] couples the
//! substructures linearly (shared boundary nodes, no floating frames); at zero speed the chain
//! must reproduce its modes.
//!
//! ## Example
//! ```
//! use fwt_struct::beam::{BeamMember, BeamSection, ModeSelection, ReducedMember, Supports};
//! // A uniform steel-like cantilever, 40 elements, reduced into 4 substructures x 1/8 modes.
//! let section = BeamSection { inertia_polar: 1.0,
//!     ..BeamSection::centred(100.0, 0.0, 0.0, 2.0e9, 5.0e7, 5.0e7, 4.0e7) };
//! let member = BeamMember::uniform(20.0, section, 40)?;
//! let full = member.modes(Supports::CANTILEVER, 1)?;
//! let exact = 1.875_104_f64.powi(2) * (5.0e7 / (100.0 * 20.0f64.powi(4))).sqrt()
//!     / (2.0 * std::f64::consts::PI);
//! assert!((full.frequencies_hz[0] / exact - 1.0).abs() < 1e-6);
//! let reduced = ReducedMember::split_evenly(&member, 4, ModeSelection::THESIS)?;
//! let sub = &reduced.substructures[0];
//! assert_eq!(sub.n_reduced(), 12 + sub.n_modes());  // [u_b1, u_b2, q]
//! let f = reduced.modes(Supports::CANTILEVER, 1)?.frequencies_hz[0];
//! assert!((f / full.frequencies_hz[0] - 1.0).abs() < 1e-4);
//! # Ok::<(), fwt_struct::beam::BeamError>(())
//! ```
//!
//! Rigid bodies attached to a node ([`BeamMember::attach_rigid_body`],
//! [`rigid_body_mass_matrix`]) enter only the member's full model (for checks such as the tower
//! with its top mass); substructures never include them.

pub mod craig_bampton;
pub mod element;
pub mod member;
pub mod section;

pub use craig_bampton::{CraigBamptonSubstructure, ModeSelection, ReducedMember, reduce};
pub use member::{
    BeamMember, EndCondition, FeMatrices, Modes, NODE_DOFS, Supports, generalized_eigen,
    rigid_body_mass_matrix,
};
pub use section::{BeamSection, BeamStation, StiffnessDamping};

/// Errors of the beam model, naming the offending input or step.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BeamError {
    #[error("{field}: {reason}")]
    InvalidInput { field: String, reason: String },
    #[error("{step}: {reason}")]
    Numerical { step: String, reason: String },
}

impl BeamError {
    pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> Self {
        BeamError::InvalidInput {
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    pub(crate) fn numerical(step: &str, reason: impl Into<String>) -> Self {
        BeamError::Numerical {
            step: step.to_string(),
            reason: reason.into(),
        }
    }
}
