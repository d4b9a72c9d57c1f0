//! fwt-ident: frequency-domain identification of state-space models of the wave radiation and
//! wave excitation forces of a floating platform (thesis Sec. 2.2.1, 2.4.1, 4.2.1), from
//! frequency-response arrays (no file reader of hydrodynamic databases here; `fwt_hydro` has them).
//!
//! # Stable interface used by other crates
//! * [`StateSpace`]: continuous-time model `dx/dt = A x + B u(t+tc)`, `y = C x + D u(t+tc)`
//!   (faer `Mat<f64>`), with the time advance `tc` of the excitation model and optional names.
//!   Radiation models map platform velocities to `+Fr` of thesis Eq. 2.2 (the force acting on
//!   the body is `−y`).
//! * [`hydrodyn::read_ss`], [`hydrodyn::write_ss`]: HydroDyn radiation `.ss` files (the sign of C
//!   is flipped on the way, HydroDyn stores the force on the body).
//! * [`hydrodyn::read_ssexctn`], [`hydrodyn::write_ssexctn`] with [`hydrodyn::SsExcitation`]:
//!   HydroDyn excitation `.ssexctn` files (tc and wave direction included).
//! * [`model_file::write_model_json`], [`model_file::read_model_json`]: the project's lossless
//!   JSON model file.
//!
//! # Equations implemented
//! * Radiation frequency response Kr(iω) = B(ω) + iω[A(ω) − A∞] (Eq. 2.4), model
//!   K̂(iω) = C (iωI − A)⁻¹ B + D (Eq. 2.6–2.7), D = 0 for strictly proper models
//!   ([`hydro_data`], [`statespace`]).
//! * Beyond the thesis: K_B(iω) = B(ω) + iω[A(ω) − A∞] with the added mass from the damping by
//!   Kramers–Kronig (closed form for piecewise-linear B), the frequency response of the Cummins
//!   kernel built from the same damping ([`hydro_data::radiation_response_from_damping`]).
//! * Excitation with the negative delay −tc: fit K_e(iω) e^{−iω tc}, drive the model with
//!   η(t + tc) (Eq. 2.11, Fig. 2.4) ([`frequency::FrequencyResponse::delayed`]).
//! * Scaling K_ij / (Kf_i Ku_j) and back (Sec. 2.2.1.1) ([`frequency`], [`StateSpace::unscaled`]).
//! * N4SID through the bilinear map ω_d = 2 atan(ω Tsp/2) (Eq. 4.2), data equation (Eq. 4.6–4.7),
//!   projection (done with an LQ factorisation instead of the explicit W⊥), SVD (Eq. 4.8), shift
//!   structure (Eq. 4.9), LS for B, D (Eq. 4.10, in continuous time), back-transform (Eq. 4.11)
//!   ([`mod@n4sid`]).
//! * Modal and real Jordan forms (Eq. 2.8–2.10), damping ratio −Re p/|p|, stability by
//!   reflection or removal, pruning, LS refits of B and C ([`modal`], [`lsfit`]).
//! * Output-error refinement ([`refine`]), passivity check/enforcement ([`passivity`], beyond the
//!   thesis), multi-SISO baseline and the full pipeline ([`pipeline`]), time-domain response
//!   ([`timedomain`]).
//!
//! # Assumptions
//! SI units and radians; frequencies positive and strictly increasing; a radiation model is
//! square (velocities → forces of the same DOFs); excitation models have one input (wave
//! elevation at the origin). Results and limitations measured on the ITI barge: `docs/ident.md`.
//!
//! # Example
//! ```
//! use faer::Mat;
//! use fwt_ident::{FrequencyResponse, N4sidOptions, StateSpace, n4sid};
//! // Mass-spring-damper x'' + 0.2 x' + x = u, output 2 x' (state [x, x']).
//! let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-1.0, -0.2]][i][j]);
//! let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
//! let c = Mat::from_fn(1, 2, |_, j| [0.0, 2.0][j]);
//! let m = StateSpace::strictly_proper(a, b, c).unwrap();
//! // At the resonance 1 rad/s the response is real: 2 i / (0.2 i) = 10.
//! let k = m.freq_response(1.0);
//! assert!((k[(0, 0)].re - 10.0).abs() < 1e-9 && k[(0, 0)].im.abs() < 1e-9);
//! // Identify it back from 50 samples.
//! let omega: Vec<f64> = (1..=50).map(|k| 0.05 * k as f64).collect();
//! let data = FrequencyResponse::from_model(&m, &omega).unwrap();
//! let id = n4sid(&data, &N4sidOptions::with_order(2)).unwrap();
//! let p = id.model.poles().unwrap();
//! assert!(p.iter().all(|p| (p.norm() - 1.0).abs() < 1e-9));
//! ```

// Index loops over matrix entries, states and frequencies read as the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod frequency;
pub mod hydro_data;
pub mod hydrodyn;
pub mod lsfit;
pub mod modal;
pub mod model_file;
pub mod n4sid;
pub mod passivity;
pub mod pipeline;
pub mod refine;
pub mod statespace;
pub mod timedomain;

pub use error::{IdentError, Result};
pub use frequency::FrequencyResponse;
pub use n4sid::{N4sidOptions, N4sidResult, Order, n4sid};
/// The complex scalar used for frequency responses (the same type as `faer::c64`).
pub use num_complex::Complex64 as C64;
pub use statespace::StateSpace;
