//! Solving many poses: one solver per pose (frequency-independent work done once), all
//! frequencies, potentials at fixed field points ("sensors"), rayon over poses with
//! `Par::Seq` inside each solver.

use crate::analytical::{StepSettings, StepSolver};
use crate::bem::{BemSettings, BemSolver};
use crate::coefficients::HydroCoefficients;
use crate::error::Result;
use crate::geometry::{Hydrostatics, Pose, Section};
use num_complex::Complex64 as C64;
use rayon::prelude::*;

/// Which method, with its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Boundary elements (thesis 3.4).
    Bem(BemSettings),
    /// Step approximation and eigenfunction matching (thesis 3.3).
    Analytical(StepSettings),
}

impl Method {
    /// `bem` or `analytical` (the CSV `method` column).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Bem(_) => "bem",
            Method::Analytical(_) => "analytical",
        }
    }
    fn rho_g(&self) -> (f64, f64) {
        match self {
            Method::Bem(s) => (s.rho, s.g),
            Method::Analytical(s) => (s.rho, s.g),
        }
    }
}

/// Everything computed for one pose.
#[derive(Debug, Clone)]
pub struct PoseResult {
    /// The pose.
    pub pose: Pose,
    /// Hydrostatics (Eq. 3.59-3.62).
    pub hydrostatics: Hydrostatics,
    /// Coefficients per frequency, in the order of the frequency list.
    pub coefficients: Vec<HydroCoefficients>,
    /// Potentials [surge, heave, pitch, phi_I + phi_D] per frequency and sensor.
    pub sensors: Vec<Vec<[C64; 4]>>,
}

/// Solve one pose at all `omegas` (rad/s) and evaluate the potentials at `sensors` (m).
pub fn solve_pose(
    section: &Section,
    pose: Pose,
    depth: f64,
    method: &Method,
    omegas: &[f64],
    sensors: &[[f64; 2]],
) -> Result<PoseResult> {
    let wetted = section.wetted(&pose, depth)?;
    let (rho, g) = method.rho_g();
    let hydrostatics = wetted.hydrostatics(rho, g);
    let mut coefficients = Vec::with_capacity(omegas.len());
    let mut values = Vec::with_capacity(omegas.len());
    match method {
        Method::Bem(s) => {
            let solver = BemSolver::new(&wetted, s)?;
            for &w in omegas {
                let sol = solver.solve(w)?;
                coefficients.push(sol.coefficients().clone());
                values.push(
                    sensors
                        .iter()
                        .map(|p| sol.potential(p[0], p[1]))
                        .collect::<Result<Vec<_>>>()?,
                );
            }
        }
        Method::Analytical(s) => {
            let solver = StepSolver::new(&wetted, s)?;
            for &w in omegas {
                let sol = solver.solve(w)?;
                coefficients.push(sol.coefficients().clone());
                values.push(
                    sensors
                        .iter()
                        .map(|p| sol.potential(p[0], p[1]))
                        .collect::<Result<Vec<_>>>()?,
                );
            }
        }
    }
    Ok(PoseResult {
        pose,
        hydrostatics,
        coefficients,
        sensors: values,
    })
}

/// `solve_pose` for every pose, in parallel on the current rayon pool; results keep the
/// order of `poses`.
pub fn solve_poses(
    section: &Section,
    poses: &[Pose],
    depth: f64,
    method: &Method,
    omegas: &[f64],
    sensors: &[[f64; 2]],
) -> Vec<Result<PoseResult>> {
    poses
        .par_iter()
        .map(|&p| solve_pose(section, p, depth, method, omegas, sensors))
        .collect()
}
