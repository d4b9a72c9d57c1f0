//! # fwt-bvp2d: 2D linear wave-body interaction at any platform pose
//!
//! Added mass, radiation damping, wave excitation, hydrostatics and potential fields of a 2D
//! body section (per unit length) at an arbitrary pose (surge xi1, heave xi3, pitch xi5), by
//! two independent methods that check each other (thesis chapter 3):
//!
//! - [`bem`]: boundary elements with a simple (Rankine) Green function and eigenfunction
//!   expansions beyond two truncation boundaries S- and S+ (thesis 3.4); per frequency one
//!   real LU and a rank-2 Woodbury update (the propagating mode's Dirichlet-to-Neumann term is
//!   the only complex part of the matrix), checked by its backward error;
//! - [`analytical`]: step approximation of the wetted surface and eigenfunction matching
//!   (thesis 3.3), with a block-tridiagonal solve.
//!
//! ## Problem (thesis Eq. 3.3-3.8)
//! Earth frame Oxz, z up, z = 0 the still-water level, sea bed z = -h, incident wave along +x.
//! Time factor e^{i omega t}. The body section is a polygon in body coordinates measured from
//! the reference point (the centre of gravity in the thesis), placed by (Eq. 3.12)
//!
//! ```text
//! [x, z] = [x0, z0] + [[cos xi5, sin xi5], [-sin xi5, cos xi5]] [x', z'],   (x0, z0) = ref + (xi1, xi3)
//! ```
//!
//! and clipped by z = 0 into the wetted surface SB. The potentials
//! phi = [phi_R^surge, phi_R^heave, phi_R^pitch, phi_D] solve
//!
//! ```text
//! laplace(phi) = 0 in the fluid,      dphi/dz - (omega^2/g) phi = 0 on z = 0,
//! dphi/dn = n~ on SB,                 dphi/dz = 0 on z = -h,      outgoing as x -> +-inf,
//! n~ = [nx, nz, (z - z0) nx - (x - x0) nz, -dphi_I/dn],               (Eq. 3.8)
//! phi_I = (i g / omega) cosh k(z+h) / cosh kh e^{-ikx},  omega^2 = g k tanh kh   (Eq. 3.5, 3.6)
//! ```
//!
//! with n the unit normal out of the fluid. Coefficients about (x0, z0) (Eq. 3.11):
//!
//! ```text
//! lambda_ij = rho Re int_SB n~_i phi_j dS,   mu_ij = -rho omega Im int_SB n~_i phi_j dS,
//! Ke_i = -i omega rho int_SB (phi_I + phi_D) n~_i dS.
//! ```
//!
//! Hydrostatics (Eq. 3.59-3.62): submerged area A0, centre of buoyancy, waterline l0, lx, lxx,
//! Fb0 = [0, rho g A0, -rho g A0 (xB - x0)], K33 = rho g l0, K35 = K53 = -rho g lx,
//! K55 = rho g lxx + rho g A0 (zB - z0).
//!
//! Dispersion roots (Eq. 3.14, 3.25) for any free-surface layer of depth d:
//! omega^2 = -g beta tan(beta d), beta_1 = i k and (n - 3/2) pi < beta_n d < (n - 1) pi
//! ([`dispersion`]). Below a body face beta_n = (n - 1) pi / d (Eq. 3.19).
//!
//! ## Checks carried by every result
//! [`coefficients::HydroCoefficients`] also holds the far-field amplitudes of the propagating
//! wave, so the damping can be recomputed from the radiated energy,
//! mu_ij = rho omega k C_1 Re(a_i+ a_j+* + a_i- a_j-*), and the Haskind excitation
//! Ke_j = -i omega rho int_SB (phi_I n~_j - phi_j dphi_I/dn) dS from the radiation
//! potentials alone.
//!
//! ## Assumptions and limits
//! Linear potential flow about the given mean pose; one connected wetted surface with a
//! single waterline segment, not touching the sea bed. The step method needs every vertical
//! line through the body to cross it once (one lower and one upper face per strip).
//! Errors ([`error::Bvp2dError`]) say which condition failed (dry, fully submerged,
//! not representable by a method, singular system).
//!
//! ## Example
//! ```
//! use fwt_bvp2d::bem::{BemSettings, BemSolver};
//! use fwt_bvp2d::geometry::{Pose, Section};
//! // ITI-barge mid section, reference point = centre of gravity 0.28 m below the SWL.
//! let section = Section::rectangle(40.0, 10.0, -3.718232, [0.0, -0.281768]).unwrap();
//! let wetted = section.wetted(&Pose::from_degrees(0.0, -2.0, 10.0), 150.0).unwrap();
//! let settings = BemSettings { body_element: 1.0, corner_element: 0.1, free_surface_element: 1.0, ..Default::default() };
//! let solver = BemSolver::new(&wetted, &settings).unwrap(); // frequency-independent work
//! let solution = solver.solve(0.8).unwrap(); // one factorisation, four problems
//! let c = solution.coefficients();
//! assert!(c.added_mass[1][1] > 0.0 && c.damping[1][1] > 0.0);
//! let phi = solution.potential(60.0, 0.0).unwrap(); // a free-surface "sensor"
//! assert!(phi[3].norm() > 0.0);
//! ```
//!
//! For many poses use [`sweep::solve_poses`] (rayon over poses, `Par::Seq` inside).

// Index loops mirror the subscripts of the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod analytical;
pub mod bem;
pub mod coefficients;
pub mod dispersion;
pub mod error;
pub mod geometry;
pub(crate) mod linalg;
pub mod modes;
pub mod sweep;
pub mod wamit;

pub use num_complex::Complex64;
