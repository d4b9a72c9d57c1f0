//! The `[body2d]` section of `fwt-sim run` case files: a 2D floating section with pose-dependent
//! hydrodynamics (thesis chapter 4). Not implemented yet: [`assemble`] refuses every case.

use std::path::Path;

use fwt_core::Subsystem;

/// Environment of the case (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    pub gravity: f64,
    pub water_density: f64,
    pub water_depth: f64,
}

/// Subsystems and connections (`"subsystem.port"` pairs) that make up a `[body2d]` case.
pub struct Assembly {
    pub subsystems: Vec<Box<dyn Subsystem>>,
    pub connections: Vec<(String, String)>,
}

/// Why a `[body2d]` section cannot be built.
#[derive(Debug, thiserror::Error)]
#[error("{key}: {message}")]
pub struct CaseError {
    pub key: String,
    pub message: String,
}

/// Builds the subsystems of a `[body2d]` table. `initial_q` is the case's initial platform pose
/// `[x, y, z, roll, pitch, yaw]` (m, rad); `dt` the integration step (s).
pub fn assemble(
    _table: &toml::Table,
    _case_dir: &Path,
    _initial_q: [f64; 6],
    _env: &Environment,
    _dt: f64,
) -> Result<Assembly, CaseError> {
    Err(CaseError {
        key: "body2d".into(),
        message: "2D pose-dependent bodies (fwt-lpv) are not implemented yet".into(),
    })
}
