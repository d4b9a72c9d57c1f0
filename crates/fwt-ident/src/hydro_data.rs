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
/// `force[k][i]` is the complex excitation of DOF i per unit amplitude (N/m, N m/m) at `omega[k]`,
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

/// The added mass relative to A∞ that a damping curve implies (Kramers–Kronig):
/// A(ω) − A∞ = (2/π) PV∫₀^∞ B(ν) / (ν² − ω²) dν, with B taken piecewise linear between the
/// samples `(omega[k], b[k])`, B(0) = 0 and B = 0 above the last sample: the damping treatment of
/// the Cummins kernel K(t) = (2/π)∫ B(ν) cos(νt) dν built by `fwt_hydro::kernel` (and HydroDyn).
/// The integral is evaluated in closed form per linear segment, so the result is exact for that
/// B. `at` must be positive. At the last sample the jump of B to zero makes the integral diverge
/// logarithmically; there the divergent ln|ν − ω| term is dropped (its finite part is returned).
pub fn kramers_kronig_added_mass(omega: &[f64], b: &[f64], at: f64) -> Result<f64> {
    if omega.len() != b.len() || omega.is_empty() {
        return Err(IdentError::Dimension(format!(
            "{} frequencies and {} damping values",
            omega.len(),
            b.len()
        )));
    }
    if !(at > 0.0 && at.is_finite()) {
        return Err(IdentError::InvalidInput(format!(
            "Kramers–Kronig added mass at ω = {at}: needs a positive frequency"
        )));
    }
    // ln|x|, with the log-singular end terms at ν = ω dropped: they cancel between the two
    // segments meeting at ω because B is continuous there.
    let lg = |x: f64| {
        if x.abs() <= 1e-12 * at {
            0.0
        } else {
            x.abs().ln()
        }
    };
    let mut sum = 0.0;
    let mut prev = (0.0, 0.0);
    for (&w, &bv) in omega.iter().zip(b) {
        let (n0, b0) = prev;
        if w <= n0 {
            return Err(IdentError::InvalidInput(
                "frequencies must be positive and strictly increasing".into(),
            ));
        }
        let slope = (bv - b0) / (w - n0);
        let a = b0 - slope * n0;
        // ∫ (a + sν)/(ν² − ω²) dν = [(a + sω) ln|ν − ω| − (a − sω) ln(ν + ω)] / (2ω)
        let f = |nu: f64| (a + slope * at) * lg(nu - at) - (a - slope * at) * (nu + at).ln();
        sum += (f(w) - f(n0)) / (2.0 * at);
        prev = (w, bv);
    }
    Ok(2.0 / std::f64::consts::PI * sum)
}

/// K_B(iω) = B(ω) + iω [A(ω) − A∞]_KK: the radiation response of the damping alone, with the
/// added mass from [`kramers_kronig_added_mass`]. This is the frequency response of the Cummins
/// kernel computed from the same damping (up to the kernel's time truncation and sampling), so a
/// model fitted to it reproduces a Cummins convolution; the database A(ω) and A∞ are not used.
/// Use it when A and B are not consistent at the sampling of the database (e.g. a resonance
/// narrower than the frequency step, which the linearly interpolated B cannot carry).
pub fn radiation_response_from_damping(
    omega: &[f64],
    damping: &[Mat<f64>],
) -> Result<FrequencyResponse> {
    if damping.len() != omega.len() || damping.is_empty() {
        return Err(IdentError::Dimension(format!(
            "{} frequencies and {} damping matrices",
            omega.len(),
            damping.len()
        )));
    }
    let n = damping[0].nrows();
    if damping.iter().any(|b| b.nrows() != n || b.ncols() != n) {
        return Err(IdentError::Dimension(format!(
            "damping matrices are not all {n}x{n}"
        )));
    }
    let mut k: Vec<Mat<C64>> = damping
        .iter()
        .map(|b| Mat::from_fn(n, n, |i, j| C64::new(b[(i, j)], 0.0)))
        .collect();
    for i in 0..n {
        for j in 0..n {
            let bij: Vec<f64> = damping.iter().map(|b| b[(i, j)]).collect();
            if bij.iter().all(|&x| x == 0.0) {
                continue;
            }
            for (kk, &w) in omega.iter().enumerate() {
                k[kk][(i, j)].im = w * kramers_kronig_added_mass(omega, &bij, w)?;
            }
        }
    }
    FrequencyResponse::new(omega.to_vec(), k)
}
