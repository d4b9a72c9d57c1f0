//! fwt-ident: frequency-domain identification of state-space models of the wave radiation and
//! wave excitation forces of a floating platform (thesis Sec. 2.2.1, 2.4.1, 4.2.1).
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
//! # Example
//! ```
//! use faer::Mat;
//! use fwt_ident::StateSpace;
//! // Mass-spring-damper x'' + 0.2 x' + x = u, output 2 x' (state [x, x']).
//! let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-1.0, -0.2]][i][j]);
//! let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
//! let c = Mat::from_fn(1, 2, |_, j| [0.0, 2.0][j]);
//! let m = StateSpace::strictly_proper(a, b, c).unwrap();
//! let k = m.freq_response(1.0);
//! // At the resonance 1 rad/s the response is real and large: 2 i / (0.2 i) = 10.
//! assert!((k[(0, 0)].re - 10.0).abs() < 1e-9 && k[(0, 0)].im.abs() < 1e-9);
//! ```

pub mod error;
pub mod hydrodyn;
pub mod model_file;
pub mod statespace;

pub use error::{IdentError, Result};
pub use statespace::StateSpace;
pub mod frequency;
pub mod lsfit;
pub mod modal;
pub mod n4sid;
pub mod passivity;

pub use frequency::FrequencyResponse;
pub use n4sid::{N4sidOptions, N4sidResult, Order, n4sid};
