//! Checkpoints: the exact bytes of a state, for stopping a run and resuming it bit for bit.
//!
//! A subsystem saves what it keeps between steps beyond the coordinator's coordinates and states
//! ([`crate::Subsystem::save_state`]): convolution histories, the previous BEM solution, wave
//! phasors advanced by recurrence, controller filters and integrators, warm starts whose value
//! changes the last bits of the next solve. [`encode`] and [`decode`] turn any `serde` value into
//! bytes and back with every `f64` kept exactly (its 8 bytes; NaN and infinities included), so a
//! resumed run repeats the uninterrupted one bit for bit. The one format lives here; subsystems
//! only derive `Serialize`/`Deserialize` on their state.
//!
//! ```
//! use fwt_core::checkpoint::{decode, encode};
//! let state = (vec![0.1_f64, f64::NAN, -0.0], Some(3u64), [true, false]);
//! let bytes = encode(&state).unwrap();
//! let back: (Vec<f64>, Option<u64>, [bool; 2]) = decode(&bytes, "example").unwrap();
//! assert_eq!(back.0[0].to_bits(), 0.1_f64.to_bits());
//! assert!(back.0[1].is_nan() && back.0[2].is_sign_negative());
//! ```

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::SubsystemError;

/// The bytes of `value`.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, SubsystemError> {
    postcard::to_stdvec(value)
        .map_err(|e| SubsystemError::Failed(format!("encoding the checkpoint state: {e}")))
}

/// The value `encode` wrote; `what` names it in the error when the bytes do not hold one (a
/// checkpoint of another model or version). Trailing bytes are an error too.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T, SubsystemError> {
    let (value, rest) = postcard::take_from_bytes(bytes).map_err(|e| {
        SubsystemError::Failed(format!(
            "the checkpoint state of `{what}` cannot be read ({e}): it was written by another model or version"
        ))
    })?;
    if !rest.is_empty() {
        return Err(SubsystemError::Failed(format!(
            "the checkpoint state of `{what}` has {} bytes too many: it was written by another model or version",
            rest.len()
        )));
    }
    Ok(value)
}

/// The error of a subsystem that cannot be checkpointed, with the reason.
pub fn unsupported(name: &str, reason: &str) -> SubsystemError {
    SubsystemError::Failed(format!("`{name}` cannot be checkpointed: {reason}"))
}

/// The restore of a subsystem that keeps no state between steps: the bytes must be empty (else
/// the checkpoint was taken of another model).
pub fn expect_empty(bytes: &[u8], name: &str) -> Result<(), SubsystemError> {
    if bytes.is_empty() {
        Ok(())
    } else {
        Err(SubsystemError::Failed(format!(
            "the checkpoint holds {} bytes of state for `{name}`, which keeps none: it was taken of another model",
            bytes.len()
        )))
    }
}

/// Inside `impl Subsystem for X`: [`crate::Subsystem::save_state`] and `restore_state` of a
/// subsystem that keeps no state between steps (everything is a function of its coordinates,
/// states, inputs and time; caches keyed by their inputs). Saying so is a decision about the
/// model, which is why it is not the trait's default.
///
/// ```
/// use fwt_core::*;
/// struct Gain { ports: Vec<PortSpec> }
/// impl Subsystem for Gain {
///     fn name(&self) -> &str { "gain" }
///     fn input_ports(&self) -> &[PortSpec] { &self.ports }
///     fn output_ports(&self) -> &[PortSpec] { &self.ports }
///     fn outputs(&mut self, _s: &StateView, u: PortValues, mut y: PortValuesMut)
///         -> Result<(), SubsystemError> { y.port(0)[0] = 2.0 * u.port(0)[0]; Ok(()) }
///     fwt_core::stateless_checkpoint!();
/// }
/// let g = Gain { ports: vec![PortSpec::new("v", PortKind::Scalar, "-")] };
/// assert!(g.save_state().unwrap().is_empty());
/// ```
#[macro_export]
macro_rules! stateless_checkpoint {
    () => {
        /// No state between steps: everything is a function of the coordinates, inputs and
        /// time (caches are keyed by their inputs).
        fn save_state(&self) -> Result<Vec<u8>, $crate::SubsystemError> {
            Ok(Vec::new())
        }
        fn restore_state(&mut self, bytes: &[u8]) -> Result<(), $crate::SubsystemError> {
            $crate::checkpoint::expect_empty(bytes, $crate::Subsystem::name(self))
        }
    };
}
