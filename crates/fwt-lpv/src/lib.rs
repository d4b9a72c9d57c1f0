//! placeholder, rewritten below
pub mod balance;
pub mod case;
pub mod coherence;
pub mod error;
pub mod grid;
