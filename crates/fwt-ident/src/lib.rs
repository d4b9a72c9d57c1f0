//! fwt-ident: (shell) — see docs/thesis-map for what this crate will hold.
