//! Roots of the dispersion relations (thesis Eq. 3.6, 3.14, 3.25).
//!
//! For a layer of depth `d` with a free surface on top (open water: d = h, Eq. 3.14; fluid
//! above a submerged body face: d = -z_j, Eq. 3.25, which is the same relation with h -> d),
//! the vertical eigenfunctions cos(beta (z + d)) / cos(beta d) need
//!
//!   omega^2 = -g beta tan(beta d).
//!
//! One root is imaginary, beta_1 = i k with omega^2 = g k tanh(k d) (Eq. 3.6); the real
//! roots satisfy (n - 3/2) pi < beta_n d < (n - 1) pi, n = 2, 3, ...  We solve for the gap
//! eps = (n - 1) pi - beta_n d in (0, pi/2), which is the small unknown as omega -> 0 or
//! n -> infinity, so no precision is lost to cancellation:
//!
//!   ((n - 1) pi - eps) tan(eps) = K,  K = omega^2 d / g.
//!
//! Each equation has exactly one root in its bracket; a Newton step that leaves the bracket
//! is replaced by bisection, so convergence is guaranteed.

use crate::error::{Bvp2dError, Result};
use std::f64::consts::{FRAC_PI_2, PI};

/// Propagating wavenumber k (1/m) with omega^2 = g k tanh(k d).
pub fn wavenumber(omega: f64, depth: f64, g: f64) -> Result<f64> {
    crate::error::check_positive("omega", omega)?;
    crate::error::check_positive("depth", depth)?;
    crate::error::check_positive("g", g)?;
    let kk = omega * omega * depth / g;
    // F(y) = y tanh y - K is increasing and convex; F(0) < 0 < F(K + 2).
    let (mut lo, mut hi) = (0.0, kk + 2.0);
    let mut y = if kk < 1.0 {
        kk.sqrt() * (1.0 + kk / 6.0)
    } else {
        kk
    };
    for _ in 0..200 {
        let t = y.tanh();
        let f = y * t - kk;
        if f.abs() <= 1e-15 * kk.max(1e-300) {
            return Ok(y / depth);
        }
        if f > 0.0 {
            hi = y;
        } else {
            lo = y;
        }
        let df = t + y * (1.0 - t * t);
        let mut next = y - f / df;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - y).abs() <= 1e-16 * y {
            return Ok(next / depth);
        }
        y = next;
    }
    Err(Bvp2dError::DispersionRoot {
        index: 1,
        omega,
        depth,
    })
}

/// The first `count - 1` real roots beta_2 .. beta_count (1/m) of
/// omega^2 = -g beta tan(beta d) (evanescent modes). `omega = 0` is allowed and gives
/// beta_n = (n - 1) pi / d.
pub fn evanescent_roots(omega: f64, depth: f64, g: f64, count: usize) -> Result<Vec<f64>> {
    if !(omega.is_finite() && omega >= 0.0) {
        return Err(Bvp2dError::InvalidInput {
            name: "omega",
            value: omega,
            expected: "a finite number >= 0",
        });
    }
    crate::error::check_positive("depth", depth)?;
    crate::error::check_positive("g", g)?;
    let kk = omega * omega * depth / g;
    let mut out = Vec::with_capacity(count.saturating_sub(1));
    for n in 2..=count {
        let m = (n - 1) as f64 * PI;
        let eps = evanescent_gap(m, kk).ok_or(Bvp2dError::DispersionRoot {
            index: n,
            omega,
            depth,
        })?;
        out.push((m - eps) / depth);
    }
    Ok(out)
}

/// Root eps in (0, pi/2) of (m - eps) sin(eps) - K cos(eps) = 0.
fn evanescent_gap(m: f64, kk: f64) -> Option<f64> {
    if kk == 0.0 {
        return Some(0.0);
    }
    let f = |e: f64| (m - e) * e.sin() - kk * e.cos();
    let (mut lo, mut hi) = (0.0, FRAC_PI_2);
    let mut e = (kk / m).atan().min(0.5 * FRAC_PI_2);
    for _ in 0..200 {
        let fe = f(e);
        if fe == 0.0 {
            return Some(e);
        }
        if fe > 0.0 {
            hi = e;
        } else {
            lo = e;
        }
        let df = -e.sin() + (m - e) * e.cos() + kk * e.sin();
        let mut next = e - fe / df;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - e).abs() <= 4.0 * f64::EPSILON * next.max(1e-300) {
            return Some(next);
        }
        e = next;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn propagating_root_satisfies_dispersion_in_deep_and_shallow_water() {
        let g = 9.81;
        for &(omega, d) in &[
            (1e-4, 150.0),
            (0.1, 150.0),
            (2.0, 150.0),
            (5.0, 150.0),
            (1.0, 0.05),
            (0.5, 1.647),
            (3.0, 1e4),
        ] {
            let k = wavenumber(omega, d, g).unwrap();
            let residual = g * k * (k * d).tanh() - omega * omega;
            assert!(
                residual.abs() <= 1e-13 * omega * omega,
                "omega {omega} d {d}: {residual}"
            );
        }
        // Deep-water and shallow-water limits.
        assert!((wavenumber(3.0, 1e4, g).unwrap() - 9.0 / g).abs() < 1e-12);
        let k = wavenumber(1e-3, 10.0, g).unwrap();
        assert!((k - 1e-3 / (g * 10.0f64).sqrt()).abs() < 1e-6 * k);
    }

    #[test]
    fn hundred_evanescent_roots_are_bracketed_and_solve_the_relation() {
        let g = 9.81;
        for &(omega, d) in &[
            (0.0, 150.0),
            (1e-3, 150.0),
            (0.1, 150.0),
            (2.0, 150.0),
            (5.0, 150.0),
            (2.0, 1.647),
            (5.0, 0.01),
        ] {
            let roots = evanescent_roots(omega, d, g, 120).unwrap();
            assert_eq!(roots.len(), 119);
            for (i, &b) in roots.iter().enumerate() {
                let n = (i + 2) as f64;
                let y = b * d;
                assert!(
                    y > (n - 1.5) * PI && y <= (n - 1.0) * PI * (1.0 + 1e-15),
                    "root {n} out of bracket: {y}"
                );
                // Residual of omega^2 cos + g beta sin = 0 relative to its scale.
                let res = omega * omega * y.cos() + g * b * y.sin();
                assert!(
                    res.abs() <= 1e-12 * (omega * omega + g * b),
                    "root {n}: residual {res}"
                );
            }
            assert!(roots.windows(2).all(|w| w[1] > w[0]));
        }
    }
}
