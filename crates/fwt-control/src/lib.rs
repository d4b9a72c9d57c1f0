//! # fwt-control: ROSCO in Rust and the Bladed DISCON controller interface
//!
//! (crate documentation: see the end of this file's module list; written below)
pub mod controller;
pub mod discon;
pub mod drivetrain;
pub mod error;
pub mod filters;
pub mod params;
pub mod performance;
pub mod replay;
pub mod rosco;
pub mod subsystem;

pub use controller::{Controller, ControllerCommands, ControllerInputs, Diagnostic};
pub use discon::{DisconConfig, DisconLibrary, find_rosco_library};
pub use error::ControlError;
pub use params::{ParameterFile, RoscoParameters};
pub use performance::RotorPerformance;
pub use rosco::{FloatingFeedbackSignal, Rosco, TorqueRegion};
pub use subsystem::ControllerSubsystem;
