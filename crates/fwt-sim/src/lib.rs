//! fwt-sim
pub mod coordinator;
pub mod output;
pub mod testkit;

pub use coordinator::{AssemblyBuilder, AssemblyError, Coordinator, FirstOrderScheme, IntegratorSettings, StepError};
