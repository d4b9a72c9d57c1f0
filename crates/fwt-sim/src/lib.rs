//! fwt-sim
