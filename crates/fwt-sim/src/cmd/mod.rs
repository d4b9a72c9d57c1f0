//! One module per `fwt-sim` subcommand.
pub mod aero;
pub mod bvp2d;
pub mod campbell;
pub mod control_replay;
pub mod ident;
pub mod modes;
pub mod mooring;
pub mod plot;
pub mod recover_outb;
pub mod run;
pub mod stats;
pub mod sweep;
