//! Inflow wind: steady uniform, power-law shear, and full-field turbulence boxes (TurbSim `.bts`).

use nalgebra::Vector3;

use crate::bts::TurbulenceBox;

/// A wind field `V(t, p)` in earth components (m/s), `p` in earth coordinates (m, Z up from the
/// still water level).
#[derive(Clone, Debug)]
pub enum WindField {
    /// The same velocity everywhere (`speed` along +X, the downwind direction).
    Uniform { speed: f64 },
    /// Power-law shear `V = speed (z / ref_height)^exponent` along +X; zero at and below z = 0.
    PowerLaw {
        speed: f64,
        ref_height: f64,
        exponent: f64,
    },
    /// Frozen turbulence box advected along +X at its mean speed (Taylor), interpolated in y, z, t.
    Box(Box<TurbulenceBox>),
}

impl WindField {
    /// Wind velocity at time `t` (s) and point `p` (m).
    pub fn velocity(&self, t: f64, p: &Vector3<f64>) -> Vector3<f64> {
        match self {
            WindField::Uniform { speed } => Vector3::new(*speed, 0.0, 0.0),
            WindField::PowerLaw {
                speed,
                ref_height,
                exponent,
            } => {
                if p.z <= 0.0 {
                    Vector3::zeros()
                } else {
                    Vector3::new(speed * (p.z / ref_height).powf(*exponent), 0.0, 0.0)
                }
            }
            WindField::Box(b) => b.velocity(t, p),
        }
    }

    /// Nominal (hub-height mean) speed, for normalisations.
    pub fn nominal_speed(&self) -> f64 {
        match self {
            WindField::Uniform { speed } | WindField::PowerLaw { speed, .. } => *speed,
            WindField::Box(b) => b.mean_speed,
        }
    }
}
