//! Mass properties assembled from components at their locations.
//!
//! Each component is reduced to (mass, centre of mass, inertia about the centre of mass) in the
//! body frame of the platform (origin at the platform reference point, axes aligned with the earth
//! frame in the undisplaced position). Components combine by the parallel-axis theorem
//! `I_O = sum_k [ I_k + m_k ((c_k . c_k) 1 - c_k c_k^T) ]`.

use nalgebra::{Matrix3, Vector3};

use crate::StructError;

/// Mass, centre of mass and inertia about the centre of mass (body frame, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    pub mass: f64,
    pub center_of_mass: Vector3<f64>,
    pub inertia_about_cm: Matrix3<f64>,
}

impl MassProperties {
    /// Nothing.
    pub fn zero() -> Self {
        MassProperties {
            mass: 0.0,
            center_of_mass: Vector3::zeros(),
            inertia_about_cm: Matrix3::zeros(),
        }
    }

    /// A point mass.
    pub fn point(mass: f64, at: Vector3<f64>) -> Self {
        MassProperties {
            mass,
            center_of_mass: at,
            inertia_about_cm: Matrix3::zeros(),
        }
    }

    /// Inertia tensor about another point `p` (parallel-axis theorem).
    pub fn inertia_about(&self, p: &Vector3<f64>) -> Matrix3<f64> {
        let d = self.center_of_mass - p;
        self.inertia_about_cm + self.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
    }

    /// The combination of two bodies rigidly joined.
    pub fn combine(&self, other: &MassProperties) -> MassProperties {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            return MassProperties::zero();
        }
        let cm = (self.center_of_mass * self.mass + other.center_of_mass * other.mass) / mass;
        MassProperties {
            mass,
            center_of_mass: cm,
            inertia_about_cm: self.inertia_about(&cm) + other.inertia_about(&cm),
        }
    }

    /// Sum of many components.
    pub fn sum<'a>(parts: impl IntoIterator<Item = &'a MassProperties>) -> MassProperties {
        parts
            .into_iter()
            .fold(MassProperties::zero(), |acc, p| acc.combine(p))
    }
}

/// A line mass along a straight segment, given by its density at stations and integrated like
/// ElastoDyn does: the segment split in `nodes` equal elements, each a point mass at its midpoint
/// with the density interpolated linearly between stations (`density_scale` multiplies it, as
/// ElastoDyn's AdjBlMs / AdjTwMa).
#[derive(Clone, Debug, PartialEq)]
pub struct LineMass {
    /// Start of the segment (body frame, m).
    pub start: Vector3<f64>,
    /// End of the segment (body frame, m).
    pub end: Vector3<f64>,
    /// Station positions as fractions of the segment length, ascending from 0 to 1.
    pub station_fraction: Vec<f64>,
    /// Mass per unit length at the stations (kg/m).
    pub density: Vec<f64>,
    /// Number of integration elements.
    pub nodes: usize,
    /// Factor on the density.
    pub density_scale: f64,
}

impl LineMass {
    /// Checks the tables and returns the node point masses (position, mass).
    pub fn node_masses(&self, what: &str) -> Result<Vec<(Vector3<f64>, f64)>, StructError> {
        let n = self.station_fraction.len();
        if n < 2 || self.density.len() != n {
            return Err(StructError::invalid(
                what,
                "needs at least two stations with one density each",
            ));
        }
        if self.station_fraction.windows(2).any(|w| w[1] <= w[0]) {
            return Err(StructError::invalid(
                what,
                "station fractions must increase strictly",
            ));
        }
        if let Some(d) = self.density.iter().find(|d| !d.is_finite() || **d < 0.0) {
            return Err(StructError::invalid(
                what,
                format!("mass density {d} kg/m is not a finite non-negative number"),
            ));
        }
        if self.nodes == 0 {
            return Err(StructError::invalid(what, "needs at least one node"));
        }
        let length = (self.end - self.start).norm();
        let dr = 1.0 / self.nodes as f64;
        Ok((0..self.nodes)
            .map(|i| {
                let f = (i as f64 + 0.5) * dr;
                let rho =
                    interpolate(&self.station_fraction, &self.density, f) * self.density_scale;
                (self.start + (self.end - self.start) * f, rho * length * dr)
            })
            .collect())
    }

    /// Mass properties of the line (inertia of the point masses; the cross-section inertia is
    /// neglected, as ElastoDyn does for the tower and blade mass).
    pub fn mass_properties(&self, what: &str) -> Result<MassProperties, StructError> {
        let nodes = self.node_masses(what)?;
        Ok(MassProperties::sum(
            nodes
                .iter()
                .map(|(p, m)| MassProperties::point(*m, *p))
                .collect::<Vec<_>>()
                .iter(),
        ))
    }
}

/// Linear interpolation in an ascending table, held constant outside.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    if at <= x[0] {
        return y[0];
    }
    if at >= x[x.len() - 1] {
        return y[y.len() - 1];
    }
    let i = x.partition_point(|v| *v <= at) - 1;
    let w = (at - x[i]) / (x[i + 1] - x[i]);
    y[i] * (1.0 - w) + y[i + 1] * w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_rod_converges_to_ml2_over_12() {
        let rod = LineMass {
            start: Vector3::new(0.0, 0.0, -5.0),
            end: Vector3::new(0.0, 0.0, 5.0),
            station_fraction: vec![0.0, 1.0],
            density: vec![2.0, 2.0],
            nodes: 400,
            density_scale: 1.0,
        };
        let mp = rod.mass_properties("rod").unwrap();
        assert!((mp.mass - 20.0).abs() < 1e-12);
        assert!(mp.center_of_mass.norm() < 1e-12);
        let exact = 20.0 * 100.0 / 12.0;
        assert!((mp.inertia_about_cm[(0, 0)] - exact).abs() / exact < 1e-5);
        assert!(mp.inertia_about_cm[(2, 2)].abs() < 1e-9);
    }

    #[test]
    fn combination_is_independent_of_grouping() {
        let a = MassProperties::point(3.0, Vector3::new(1.0, 2.0, 3.0));
        let b = MassProperties {
            mass: 2.0,
            center_of_mass: Vector3::new(-1.0, 0.5, 0.0),
            inertia_about_cm: Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
        };
        let c = MassProperties::point(5.0, Vector3::new(0.0, -3.0, 1.0));
        let left = a.combine(&b).combine(&c);
        let right = a.combine(&b.combine(&c));
        assert!((left.mass - right.mass).abs() < 1e-12);
        assert!((left.center_of_mass - right.center_of_mass).norm() < 1e-12);
        assert!((left.inertia_about_cm - right.inertia_about_cm).norm() < 1e-10);
        let about_origin: Matrix3<f64> = [a, b, c]
            .iter()
            .map(|p| p.inertia_about(&Vector3::zeros()))
            .sum();
        assert!((left.inertia_about(&Vector3::zeros()) - about_origin).norm() < 1e-10);
    }

    #[test]
    fn rejects_bad_tables() {
        let mut rod = LineMass {
            start: Vector3::zeros(),
            end: Vector3::new(0.0, 0.0, 1.0),
            station_fraction: vec![0.0, 1.0],
            density: vec![1.0, -1.0],
            nodes: 2,
            density_scale: 1.0,
        };
        assert!(
            rod.mass_properties("tower")
                .unwrap_err()
                .to_string()
                .contains("tower")
        );
        rod.density = vec![1.0];
        assert!(rod.mass_properties("tower").is_err());
    }
}
