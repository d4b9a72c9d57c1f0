//! One module per `fwt-sim` subcommand.
pub mod aero;
pub mod bvp2d;
pub mod campbell;
pub mod control_replay;
pub mod ident;
pub mod modes;
pub mod mooring;
pub mod run;
