//! placeholder, rewritten below
pub mod analysis;
pub mod balance;
pub mod body;
pub mod case;
pub mod coherence;
pub mod error;
pub mod grid;
pub mod local;
pub mod models;
