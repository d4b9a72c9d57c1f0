//! # fwt-lpv: pose-dependent radiation as LPV systems with coherent state bases
//!
//! Thesis chapter 4: geometrically nonlinear radiation forces under large motions at nearly
//! the cost of a linear model, by interpolating local state-space models identified at many
//! poses, with the state bases made coherent first.
//!
//! ## What is implemented (thesis equation numbers)
//! - [`balance`]: Gramians `A Wc + Wc Aᵀ + B Bᵀ = 0`, `Aᵀ Wo + Wo A + Cᵀ C = 0` (Eq. 4.13-4.14)
//!   by the matrix sign-function iteration; balanced realisation by Cholesky factors and the
//!   SVD `Loᵀ Lc = U Σ Vᵀ`, `T = Lc V Σ^(-1/2)` (Eq. 4.15-4.19).
//! - [`coherence`]: least-squares pseudo-similarity between neighbouring grid models
//!   (Eq. 4.20-4.21), rounded to a signed permutation with an ambiguity report, applied
//!   breadth-first from a reference node over a 1D or 2D grid; MAC of the mode shapes against
//!   the reference pose for outlier detection (Eq. 4.45).
//! - [`grid`]: multilinear interpolation over a rectilinear grid of scheduling parameters, with
//!   out-of-grid policy [`grid::OutOfGrid`] (clamp and count, or error; never extrapolate).
//! - [`local`]: local models of a 2D section per pitch from `fwt-bvp2d` (added mass λ55(ω),
//!   damping μ55(ω), buoyancy moment, K55), the impulse response `k(t) = (2/π)∫ μ cos ωt dω`,
//!   λ∞ by Ogilvie's relation, `Kr(iω) = μ + iω(λ − λ∞)` (Eq. 2.4) identified by N4SID from
//!   `fwt-ident` (Eq. 4.1-4.11); [`models::GridModels`] chains BEM → identification →
//!   balancing → correction → MAC and stores the result as JSON.
//! - [`body`]: the rolling section `(Iv + λ∞(θ)) θ̈ = Fb(θ) − Fr` (Eq. 4.42) with the radiation
//!   as convolution (Eq. 4.43) or state space (Eq. 4.44), in the variants of thesis Table 4.2
//!   and the gray box ([`body::Variant`]); a fixed-step simulator and the `fwt_core::Subsystem`
//!   [`body::RollingBody`] (channel `PtfmPitch`, deg).
//! - [`physical`]: the gray box on the physical basis `x_p = (φ1, φ̇1, φ2)` of free-surface and
//!   far-field radiation potentials (Eq. 4.22-4.34): potential sensors in the `fwt-bvp2d` BEM
//!   give the augmented frequency response `K(iω) = (Kε, KΓ, Kr)`; N4SID at `θ_ref` and
//!   `T = [C1; C1 Â; C2]` (Eq. 4.35-4.39); per pose the fit of Eq. 4.40 in the physical
//!   coordinates (A21..A33, B2, B3, C3 free; far-field feedthrough for the infinite-frequency
//!   potential) by trust-region Gauss-Newton with clarabel second-order-cone steps, unstable
//!   steps rejected, continuation from `θ_ref` outward with a smoothness penalty; the
//!   optimised form `T⁻¹(A_p, B_p, C_p)T` interpolated as [`body::Variant::LpvPhysical`]
//!   (thesis 4.3.2.3, Table 4.1 sensor layouts for 8, 12 and 16 states).
//! - [`analysis`]: periods and log decrements of free oscillations, the up/down frequency
//!   sweep driver for pseudo frequency responses.
//! - [`case`]: the `[body2d]` section of `fwt-sim run` case files (`cases/van_daalen/`).
//! - [`barge`]: the floating platform section over a (heave ξ3, pitch ξ5) grid (thesis
//!   4.4.1.1-4.4.1.2): BEM per pose cached on disk under a content hash of geometry and BEM
//!   settings, buoyancy `Fb(ξ3, ξ5)`, λ∞ (Ogilvie), the 3x3 surge/heave/pitch
//!   `Kr(iω) = μ + iω(λ − λ∞)` (Eq. 2.4) identified by N4SID on `S Kr S`, `S = diag(1, 1, 0.1)`
//!   (Eq. 4.1-4.11), a tracked family refined by continuation over the grid (one pole structure
//!   everywhere), balanced realisations (Eq. 4.15-4.19) with the basis correction (Eq. 4.20-4.21);
//!   [`barge::BargeModels`] is the model file of `cases/nrel5mw_itibarge/hydro/barge_lpv.json`.
//! - [`barge_physical`]: the gray box of [`physical`] with three inputs (surge, heave, pitch)
//!   for the platform section over the (ξ3, ξ5) grid (thesis 4.4.1.3): 4 free-surface and 8
//!   far-field potential sensors (16 states), the augmented 15 x 3 response with the thesis'
//!   residual weights, N4SID reference at (0 m, 3 deg), the per-node fits with continuation
//!   along ξ5 and then ξ3, the kept rectangle of the grid;
//!   [`barge_physical::BargePhysicalModels`] is `cases/nrel5mw_itibarge/hydro/barge_lpv_physical.json`
//!   (`[hydro] nonlinear = "lpv_physical"`).
//! - [`platform`]: the pose-dependent correction around a linear 3D platform model by strip
//!   scaling with the body length L (thesis 4.4.1.4, Fig. 4.42):
//!   `ΔF = L[Fb(ξ) − Fb(0) + K0 ξ] − L[λ∞(ξ) − λ∞(0)] ξ̈ − L[Fr(ξ) − Fr,0]`, with Fr by the LPV
//!   state space (Eq. 4.44) or the convolution with interpolated kernels (Eq. 4.43), and the
//!   optional velocity-squared force of a pose-dependent added mass (Lagrangian of
//!   `½ ξ̇ᵀ M(ξ) ξ̇`); a `fwt_core::Subsystem` used by `[hydro] nonlinear` of `fwt-sim run`.
//!
//! ## Assumptions and limits
//! Linear potential flow about each grid pose (thesis Level 2 of Fig. 4.1), interpolated
//! linearly between poses; the van Daalen section rolls about its fixed centre of gravity (1 DoF,
//! as the benchmark); the platform correction is 2D strip theory scaled by the body length,
//! applied as the pose-dependent change around the 3D linear model (not as a replacement), with
//! the wave excitation at the undisplaced pose. λ∞ comes from Ogilvie's relation because `fwt-bvp2d` solves finite
//! frequencies only. The correction assumes neighbouring models close enough that the
//! pseudo-similarity is near a signed permutation; the report flags where it is not. The gray
//! box fits each pose only approximately (the sensor potentials carry wave delays a model of
//! 8-16 states cannot follow exactly) and its LPV interpolation is stable in time only with
//! the smoothness penalty of [`physical::FitSettings::smoothness`] (every frozen model is
//! stable by construction, the time-varying system is checked by simulation). Results:
//! `docs/lpv.md`.
//!
//! ## Example: two scrambled neighbouring models brought to one basis
//! ```
//! use faer::Mat;
//! use fwt_ident::StateSpace;
//! use fwt_lpv::balance::balanced_realisation;
//! use fwt_lpv::coherence::{SignedPermutation, pseudo_similarity, round_to_signed_permutation};
//! let model = |w: f64| {
//!     let a = Mat::from_fn(2, 2, |i, j| [[-0.3, w], [-w, -0.3]][i][j]);
//!     let b = Mat::from_fn(2, 1, |i, _| [1.0, 0.4][i]);
//!     let c = Mat::from_fn(1, 2, |_, j| [0.5, 0.9][j]);
//!     balanced_realisation(&StateSpace::strictly_proper(a, b, c).unwrap()).unwrap().model
//! };
//! let (m1, m2) = (model(2.0), model(2.05));
//! // The identification of the second pose swapped its states and flipped one sign.
//! let scrambled = SignedPermutation { column: vec![1, 0], sign: vec![-1.0, 1.0] }.apply(&m2);
//! let t = pseudo_similarity(&m1, &scrambled).unwrap();
//! let r = round_to_signed_permutation(&t, 0.5);
//! assert!(!r.ambiguous);
//! let fixed = r.permutation.apply(&scrambled);
//! // Now close to its neighbour entry by entry (and so fit for interpolation); before, not.
//! let gap = |m: &StateSpace| (&m.a - &m1.a).norm_l2() / m1.a.norm_l2();
//! assert!(gap(&fixed) < 0.05 && gap(&scrambled) > 0.2);
//! ```

// Index loops mirror the subscripts of the equations they implement.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is meant: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod balance;
pub mod barge;
pub mod barge_physical;
pub mod body;
pub mod case;
pub mod coherence;
pub mod error;
pub mod grid;
pub mod local;
pub mod models;
pub mod physical;
pub mod platform;

pub use error::{LpvError, Result};
