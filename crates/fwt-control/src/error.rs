//! Errors of the control crate.

use std::path::PathBuf;

/// Everything that can go wrong reading controller inputs, loading a controller library or
/// stepping a controller.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A parameter the controller needs is absent from the file.
    #[error("{path}: parameter `{name}` not found (expected a line `<value(s)> ! {name} - ...`)")]
    MissingParameter { path: PathBuf, name: String },
    /// A parameter line could not be read as what was expected.
    #[error("{path}, line {line}: parameter `{name}`: expected {expected}, found `{found}`")]
    MalformedParameter {
        path: PathBuf,
        line: usize,
        name: String,
        expected: String,
        found: String,
    },
    /// A table file (rotor performance) is malformed.
    #[error("{path}, line {line}: {what}")]
    MalformedTable {
        path: PathBuf,
        line: usize,
        what: String,
    },
    /// The parameter file switches on a ROSCO feature the native controller does not implement.
    #[error(
        "{path}, line {line}: `{name} = {value}` is not implemented by the native ROSCO ({supported}); use the ROSCO library (controller = \"library\") for it"
    )]
    Unsupported {
        path: PathBuf,
        line: usize,
        name: String,
        value: String,
        supported: String,
    },
    /// A parameter value is out of its valid range.
    #[error("{path}, line {line}: parameter `{name}`: {reason}")]
    InvalidParameter {
        path: PathBuf,
        line: usize,
        name: String,
        reason: String,
    },
    /// The controller shared library could not be loaded.
    #[error("cannot load controller library {path}: {reason}")]
    LibraryLoad { path: PathBuf, reason: String },
    /// The controller library does not export the requested procedure.
    #[error("controller library {path} has no symbol `{symbol}`: {reason}")]
    MissingSymbol {
        path: PathBuf,
        symbol: String,
        reason: String,
    },
    /// The same library file is already driving another controller instance in this process.
    #[error(
        "controller library {path} is already in use by another controller in this process (Bladed-style libraries keep their state in static memory; copy the file to run two instances)"
    )]
    LibraryInUse { path: PathBuf },
    /// The controller reported a failure (`aviFAIL < 0`).
    #[error("controller {path} failed at t = {time} s (aviFAIL = {status}): {message}")]
    ControllerFailed {
        path: PathBuf,
        time: f64,
        status: i32,
        message: String,
    },
    /// An input signal is not usable.
    #[error("controller input `{signal}` is invalid: {reason}")]
    InvalidInput { signal: String, reason: String },
}
