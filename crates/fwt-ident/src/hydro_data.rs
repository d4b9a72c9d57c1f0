//! Frequency responses of the radiation and excitation problems from hydrodynamic coefficients
//! (thesis Eq. 2.4 and Ke of Eq. 2.5), given as plain arrays so this crate does not depend on any
//! file reader.

use crate::error::{IdentError, Result};
use crate::frequency::FrequencyResponse;
use faer::Mat;
use num_complex::Complex64 as C64;

/// Kr(iω) = B(ω) + iω [A(ω) − A∞] (thesis Eq. 2.4): platform velocity → fluid-memory force.
/// `added_mass[k]`, `damping[k]` are the n × n matrices at `omega[k]` (rad/s, SI units).
pub fn radiation_response(
    omega: &[f64],
    added_mass: &[Mat<f64>],
    damping: &[Mat<f64>],
    added_mass_inf: &Mat<f64>,
) -> Result<FrequencyResponse> {
    if added_mass.len() != omega.len() || damping.len() != omega.len() {
        return Err(IdentError::Dimension(format!(
            "{} frequencies, {} added-mass and {} damping matrices",
            omega.len(),
            added_mass.len(),
            damping.len()
        )));
    }
    let n = added_mass_inf.nrows();
    let k = omega
        .iter()
        .zip(added_mass.iter().zip(damping))
        .map(|(&w, (a, b))| {
            if a.nrows() != n || a.ncols() != n || b.nrows() != n || b.ncols() != n {
                return Err(IdentError::Dimension(format!(
                    "coefficient matrices at ω = {w} are not {n}x{n}"
                )));
            }
            Ok(Mat::from_fn(n, n, |i, j| {
                C64::new(b[(i, j)], w * (a[(i, j)] - added_mass_inf[(i, j)]))
            }))
        })
        .collect::<Result<Vec<_>>>()?;
    FrequencyResponse::new(omega.to_vec(), k)
}

/// Ke(iω): wave elevation at the origin → excitation forces, one column (6 × 1 per frequency).
/// `force[k][i]` is the complex excitation of DOF i per unit amplitude (N/m, N m/m) at omega[k],
/// phase convention exp(+iωt).
pub fn excitation_response(omega: &[f64], force: &[Vec<C64>]) -> Result<FrequencyResponse> {
    if force.len() != omega.len() {
        return Err(IdentError::Dimension(format!(
            "{} frequencies and {} excitation vectors",
            omega.len(),
            force.len()
        )));
    }
    let k = force
        .iter()
        .map(|f| Mat::from_fn(f.len(), 1, |i, _| f[i]))
        .collect();
    FrequencyResponse::new(omega.to_vec(), k)
}
