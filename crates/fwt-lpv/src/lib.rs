//! # fwt-lpv (not implemented yet)
//!
//! This crate is a placeholder: it contains no code. It will hold the linear parameter-varying
//! (LPV) models of pose-dependent radiation forces of thesis chapter 4:
//! - local state-space models over a grid of scheduling parameters (roll angle; heave and pitch),
//!   from `fwt-bvp2d` (added mass at infinite frequency, buoyancy, radiation frequency and impulse
//!   responses) and `fwt-ident` (local models);
//! - coherent state bases: balanced realisation with automatic basis correction by least-squares
//!   pseudo-similarity rounded to a signed permutation (Eq. 4.20-4.21) and MAC-based outlier
//!   detection (black box, 4.2.2.2); the physical basis of free-surface potentials with one common
//!   transformation found by constrained optimisation (gray box, Eq. 4.31-4.40);
//! - multilinear interpolation of `[A, B, C]`, `lambda_inf` and buoyancy, clamped or refused
//!   outside the grid, as a `Subsystem`;
//! - the van Daalen floating cylinder cases (thesis 4.3) and a frequency-sweep driver.

pub mod case;
