//! BeamDyn primary and blade files.
//!
//! BeamDyn's 6 x 6 sectional matrices are in the section frame (x1, x2 in the section, x3 along
//! the axis; strain order: two shears, axial strain, curvatures about x1 and x2, twist rate).
//! The Euler-Bernoulli element keeps the axial-bending-torsion 4 x 4 block (Eq. 2.15):
//! - tension centre from the axial-bending couplings, K34 = EA y_t, K35 = -EA x_t;
//! - principal bending axes from the bending block about the tension centre,
//!   [K44 - EA y_t^2, K45 + EA x_t y_t; ., K55 - EA x_t^2];
//! - bending-torsion couplings K46, K56 turned into the principal axes;
//! - shear centre from the shear-torsion couplings, y_s = -K16 / K11, x_s = K26 / K22;
//! - mass centre x_g = -M35 / m, y_g = M34 / m; inertias about it by the parallel-axis theorem,
//!   principal inertia axes from their 2 x 2 block, i_z = M66 - m (x_g^2 + y_g^2).
//!
//! The transverse shear stiffnesses K11, K22 have no Euler-Bernoulli counterpart and are dropped.

use std::path::Path;

use nalgebra::Matrix6;

use crate::beam::{BeamError, BeamSection, BeamStation, StiffnessDamping};
use crate::readers::{ReadError, TextFile, interpolate};

/// One station of a BeamDyn blade file.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamDynStation {
    /// Non-dimensional arc-length coordinate eta (0 root, 1 tip).
    pub eta: f64,
    pub stiffness: Matrix6<f64>,
    pub mass: Matrix6<f64>,
    /// 1-based line of the eta value.
    pub line: usize,
}

/// A BeamDyn blade (properties) file.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamDynBlade {
    /// damp_type: 0 none, 1 stiffness-proportional, 2 modal.
    pub damping_type: usize,
    /// mu1..mu6 of the stiffness-proportional damping.
    pub damping_mu: [f64; 6],
    pub stations: Vec<BeamDynStation>,
}

/// Key points of a BeamDyn primary file: (x, y, z, initial twist in deg) in the blade-root
/// frame, plus the blade file it names.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamDynPrimary {
    pub key_points: Vec<[f64; 4]>,
    /// BldFile as written (relative to the primary file's folder unless absolute).
    pub blade_file: String,
}

/// Reads a BeamDyn blade file.
pub fn read_beamdyn_blade(path: impl AsRef<Path>) -> Result<BeamDynBlade, ReadError> {
    let f = TextFile::read(path.as_ref())?;
    let n = f.count("station_total")?;
    if n < 2 {
        let i = f.find_entry("station_total")?;
        return Err(f.error(i + 1, "station_total", "need at least 2 stations"));
    }
    let damping_type = f.count("damp_type")?;
    let mu_header = f.find_line(0, "mu1", "mu1..mu6")?;
    let mu_values = f.numbers(mu_header + 2, "mu1..mu6")?;
    if mu_values.len() < 6 {
        return Err(f.error(
            mu_header + 3,
            "mu1..mu6",
            format!("6 values expected, got {}", mu_values.len()),
        ));
    }
    let damping_mu = std::array::from_fn(|k| mu_values[k]);
    let start = f.find_line(0, "Distributed Properties", "Distributed Properties")?;
    // Non-empty lines after the marker: eta, 6 stiffness rows, 6 mass rows, per station.
    let rows: Vec<usize> = (start + 1..f.lines.len())
        .filter(|&i| !f.lines[i].trim().is_empty())
        .collect();
    let mut stations = Vec::with_capacity(n);
    for s in 0..n {
        let base = 13 * s;
        if base + 12 >= rows.len() {
            return Err(f.error(
                f.lines.len(),
                &format!("station {}", s + 1),
                format!("file ends after {s} of {n} stations"),
            ));
        }
        let eta_line = rows[base];
        let eta_values = f.numbers(eta_line, &format!("station {} eta", s + 1))?;
        if eta_values.len() != 1 {
            return Err(f.error(
                eta_line + 1,
                &format!("station {} eta", s + 1),
                format!("one value expected, got {}", eta_values.len()),
            ));
        }
        let matrix = |first: usize, what: &str| -> Result<Matrix6<f64>, ReadError> {
            let mut m = Matrix6::zeros();
            for r in 0..6 {
                let i = rows[first + r];
                let field = format!("station {} {what} row {}", s + 1, r + 1);
                let v = f.numbers(i, &field)?;
                if v.len() != 6 {
                    return Err(f.error(
                        i + 1,
                        &field,
                        format!("6 values expected, got {}", v.len()),
                    ));
                }
                for c in 0..6 {
                    m[(r, c)] = v[c];
                }
            }
            for r in 0..6 {
                for c in r + 1..6 {
                    let (a, b) = (m[(r, c)], m[(c, r)]);
                    if (a - b).abs() > 1e-6 * (a.abs() + b.abs()) {
                        return Err(f.error(
                            rows[first + r] + 1,
                            &format!("station {} {what}", s + 1),
                            format!(
                                "not symmetric: ({}, {}) = {a} but ({}, {}) = {b}",
                                r + 1,
                                c + 1,
                                c + 1,
                                r + 1
                            ),
                        ));
                    }
                }
            }
            Ok(m)
        };
        let stiffness = matrix(base + 1, "stiffness")?;
        let mass = matrix(base + 7, "mass")?;
        let eta = eta_values[0];
        if !(0.0..=1.0).contains(&eta)
            || stations
                .last()
                .is_some_and(|p: &BeamDynStation| eta <= p.eta)
        {
            return Err(f.error(
                eta_line + 1,
                &format!("station {} eta", s + 1),
                format!("must increase within [0, 1], got {eta}"),
            ));
        }
        stations.push(BeamDynStation {
            eta,
            stiffness,
            mass,
            line: eta_line + 1,
        });
    }
    let blade = BeamDynBlade {
        damping_type,
        damping_mu,
        stations,
    };
    // Convert once so that a non-physical station is reported with its line.
    for st in &blade.stations {
        let section = section_from_matrices(&st.stiffness, &st.mass);
        section.validate("section").map_err(|e| {
            f.error(
                st.line,
                &format!("station at eta = {}", st.eta),
                e.to_string(),
            )
        })?;
    }
    Ok(blade)
}

/// Reads a BeamDyn primary file's key points and blade-file name.
pub fn read_beamdyn_primary(path: impl AsRef<Path>) -> Result<BeamDynPrimary, ReadError> {
    let f = TextFile::read(path.as_ref())?;
    let n = f.count("kp_total")?;
    let header = f.find_line(0, "kp_xr", "kp_xr")?;
    let mut key_points = Vec::with_capacity(n);
    for k in 0..n {
        let i = header + 2 + k;
        let field = format!("key point {}", k + 1);
        let v = f.numbers(i, &field)?;
        if v.len() < 4 {
            return Err(f.error(
                i + 1,
                &field,
                format!("4 values (x, y, z, twist) expected, got {}", v.len()),
            ));
        }
        key_points.push([v[0], v[1], v[2], v[3]]);
    }
    let i = f.find_entry("BldFile")?;
    let token = f.lines[i].split_whitespace().next().unwrap_or("");
    let blade_file = token.trim_matches('"').to_string();
    if blade_file.is_empty() {
        return Err(f.error(i + 1, "BldFile", "empty file name"));
    }
    Ok(BeamDynPrimary {
        key_points,
        blade_file,
    })
}

/// The Euler-Bernoulli section of one pair of BeamDyn matrices (see the module notes);
/// `twist` is left 0 (it comes from the key points).
pub fn section_from_matrices(k: &Matrix6<f64>, m: &Matrix6<f64>) -> BeamSection {
    let ea = k[(2, 2)];
    let (xt, yt) = (-k[(2, 4)] / ea, k[(2, 3)] / ea);
    let b00 = k[(3, 3)] - ea * yt * yt;
    let b11 = k[(4, 4)] - ea * xt * xt;
    let b01 = k[(3, 4)] + ea * xt * yt;
    let alpha_t = principal_angle(b00, b11, b01);
    let (s, c) = alpha_t.sin_cos();
    let ei_x = c * c * b00 + 2.0 * c * s * b01 + s * s * b11;
    let ei_y = s * s * b00 - 2.0 * c * s * b01 + c * c * b11;
    let (k46, k56) = (k[(3, 5)], k[(4, 5)]);
    let shear_x = if k[(1, 1)] > 0.0 {
        k[(1, 5)] / k[(1, 1)]
    } else {
        0.0
    };
    let shear_y = if k[(0, 0)] > 0.0 {
        -k[(0, 5)] / k[(0, 0)]
    } else {
        0.0
    };

    let mass = m[(2, 2)];
    let (xg, yg) = (-m[(2, 4)] / mass, m[(2, 3)] / mass);
    let i00 = m[(3, 3)] - mass * yg * yg;
    let i11 = m[(4, 4)] - mass * xg * xg;
    let i01 = m[(3, 4)] + mass * xg * yg;
    let alpha_g = principal_angle(i00, i11, i01);
    let (sg, cg) = alpha_g.sin_cos();
    BeamSection {
        mass_per_length: mass,
        inertia_x: cg * cg * i00 + 2.0 * cg * sg * i01 + sg * sg * i11,
        inertia_y: sg * sg * i00 - 2.0 * cg * sg * i01 + cg * cg * i11,
        inertia_polar: m[(5, 5)] - mass * (xg * xg + yg * yg),
        axial_stiffness: ea,
        bending_stiffness_x: ei_x,
        bending_stiffness_y: ei_y,
        torsional_stiffness: k[(5, 5)],
        bend_twist_coupling_x: c * k46 + s * k56,
        bend_twist_coupling_y: -s * k46 + c * k56,
        tension_centre: [xt, yt],
        shear_centre: [shear_x, shear_y],
        shear_stiffness: [k[(0, 0)].max(0.0), k[(1, 1)].max(0.0)],
        mass_centre: [xg, yg],
        principal_bending_angle: alpha_t,
        principal_inertia_angle: alpha_g,
        twist: 0.0,
    }
}

/// The angle in [-pi/4, pi/4] that diagonalises [[a, c], [c, b]] (0 when already diagonal),
/// so that x stays the axis nearest the file's x1.
fn principal_angle(a: f64, b: f64, c: f64) -> f64 {
    if c == 0.0 {
        0.0
    } else if a == b {
        std::f64::consts::FRAC_PI_4.copysign(c)
    } else {
        0.5 * (2.0 * c / (a - b)).atan()
    }
}

impl BeamDynBlade {
    /// Section properties at `eta`, linearly interpolated between the stations' converted
    /// sections (twist 0).
    pub fn properties_at(&self, eta: f64) -> BeamSection {
        let sections: Vec<BeamSection> = self
            .stations
            .iter()
            .map(|s| section_from_matrices(&s.stiffness, &s.mass))
            .collect();
        let k = self.stations.partition_point(|s| s.eta < eta);
        if k == 0 {
            return sections[0];
        }
        if k >= sections.len() {
            return sections[sections.len() - 1];
        }
        let (a, b) = (&self.stations[k - 1], &self.stations[k]);
        sections[k - 1].lerp(&sections[k], (eta - a.eta) / (b.eta - a.eta))
    }

    /// Stiffness-proportional damping of the file (zero unless damp_type = 1).
    pub fn damping(&self) -> StiffnessDamping {
        if self.damping_type == 1 {
            StiffnessDamping::from_beamdyn(self.damping_mu)
        } else {
            StiffnessDamping::default()
        }
    }
}

/// Beam stations of a straight BeamDyn blade: key points on the z axis, length from the last
/// key point, twist = -initial_twist interpolated at each station's eta.
pub fn beamdyn_blade_stations(
    primary: &BeamDynPrimary,
    blade: &BeamDynBlade,
) -> Result<Vec<BeamStation>, BeamError> {
    let kp = &primary.key_points;
    if kp.len() < 2 {
        return Err(BeamError::invalid("key points", "need at least 2"));
    }
    for (i, p) in kp.iter().enumerate() {
        if p[0] != 0.0 || p[1] != 0.0 {
            return Err(BeamError::invalid(
                &format!("key point {}", i + 1),
                "curved or swept reference axes (kp_xr, kp_yr != 0) are not supported: the members are straight",
            ));
        }
        if i > 0 && p[2] <= kp[i - 1][2] {
            return Err(BeamError::invalid(
                &format!("key point {}", i + 1),
                "kp_zr must increase",
            ));
        }
    }
    let z0 = kp[0][2];
    let length = kp[kp.len() - 1][2] - z0;
    let zs: Vec<f64> = kp.iter().map(|p| p[2] - z0).collect();
    let twists: Vec<f64> = kp.iter().map(|p| p[3]).collect();
    blade
        .stations
        .iter()
        .map(|s| {
            let z = s.eta * length;
            let section = BeamSection {
                twist: -interpolate(&zs, &twists, z).to_radians(),
                ..section_from_matrices(&s.stiffness, &s.mass)
            };
            section.validate(&format!("BeamDyn station eta = {}", s.eta))?;
            Ok(BeamStation { z, section })
        })
        .collect()
}
