//! fwt-sim
pub mod case;
pub mod coordinator;
pub mod output;
pub mod quantity;
pub mod runner;
pub mod testkit;

pub use coordinator::{AssemblyBuilder, AssemblyError, Coordinator, FirstOrderScheme, IntegratorSettings, StepError};
