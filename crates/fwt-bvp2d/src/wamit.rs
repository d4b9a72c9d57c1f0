//! WAMIT-format text output (.1 added mass and damping, .3 excitation, .hst hydrostatics)
//! of per-unit-length 2D coefficients in DoFs 1, 3, 5, with ULEN = 1:
//! Abar = A / rho, Bbar = B / (rho omega), Xbar = X / (rho g), Cbar = C / (rho g).
//! WAMIT's time factor is e^{i omega t}, as in the thesis, so phases are written unchanged.

use crate::coefficients::{DOFS, HydroCoefficients};
use crate::geometry::Hydrostatics;
use std::fmt::Write;

/// Contents of a `.1` file (rows sorted by decreasing period as WAMIT writes them).
pub fn format_1(coefficients: &[HydroCoefficients], rho: f64) -> String {
    let mut out = String::new();
    let mut sorted: Vec<&HydroCoefficients> = coefficients.iter().collect();
    sorted.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    for c in sorted {
        let per = 2.0 * std::f64::consts::PI / c.omega;
        for i in 0..3 {
            for j in 0..3 {
                let a = c.added_mass[i][j] / rho;
                let b = c.damping[i][j] / (rho * c.omega);
                let _ = writeln!(
                    out,
                    "{per:14.6E} {:5} {:5} {a:14.6E} {b:14.6E}",
                    DOFS[i], DOFS[j]
                );
            }
        }
    }
    out
}

/// Contents of a `.3` file for heading 0 deg.
pub fn format_3(coefficients: &[HydroCoefficients], rho: f64, g: f64) -> String {
    let mut out = String::new();
    let mut sorted: Vec<&HydroCoefficients> = coefficients.iter().collect();
    sorted.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    for c in sorted {
        let per = 2.0 * std::f64::consts::PI / c.omega;
        for i in 0..3 {
            let x = c.excitation[i] / (rho * g);
            let _ = writeln!(
                out,
                "{per:14.6E} {:10.4} {:5} {:14.6E} {:14.6E} {:14.6E} {:14.6E}",
                0.0,
                DOFS[i],
                x.norm(),
                x.arg().to_degrees(),
                x.re,
                x.im
            );
        }
    }
    out
}

/// Contents of a `.hst` file.
pub fn format_hst(h: &Hydrostatics, rho: f64, g: f64) -> String {
    let mut out = String::new();
    for i in 0..3 {
        for j in 0..3 {
            let _ = writeln!(
                out,
                "{:5} {:5} {:14.6E}",
                DOFS[i],
                DOFS[j],
                h.stiffness[i][j] / (rho * g)
            );
        }
    }
    out
}
