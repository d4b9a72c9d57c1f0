//! fwt-hydro: (shell) — see docs/thesis-map for what this crate will hold.
