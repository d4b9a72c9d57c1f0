//! Mass properties of a floating turbine assembled from its components, with the figures an
//! ElastoDyn input deck gives (platform, tower as distributed mass, nacelle, hub, blades as
//! distributed mass on a coned, tilted rotor).
//!
//! Frame: origin at the platform reference point, x downwind, z up. The tower runs from
//! `tower.base_height` to `tower.top_height` on the z axis. The shaft passes `rotor.twr2shft`
//! above the tower top with direction `d = (cos tilt, 0, sin tilt)`; the rotor apex is at
//! `overhang * d` from there (negative overhang: upwind). Blade `k` points along
//! `cos(precone) e_r(azimuth_k) + sin(precone) d`, its root at `hub_radius` from the apex.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use serde::Deserialize;

use crate::StructError;
use crate::mass::{LineMass, MassProperties};

/// The platform's own mass properties.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlatformMass {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass relative to the reference point (m).
    pub center_of_mass: [f64; 3],
    /// Roll, pitch, yaw inertia about the centre of mass (kg m^2).
    pub inertia: [f64; 3],
}

/// A line of distributed mass given at stations.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DistributedMass {
    /// Station positions as fractions of the length (0 to 1, ascending).
    pub station_fraction: Vec<f64>,
    /// Mass per unit length at the stations (kg/m).
    pub mass_density: Vec<f64>,
    /// Number of integration elements (ElastoDyn's TwrNodes / BldNodes).
    pub nodes: usize,
    /// Factor on the density (ElastoDyn's AdjTwMa / AdjBlMs); default 1.
    #[serde(default = "one")]
    pub density_scale: f64,
}

fn one() -> f64 {
    1.0
}

/// The tower.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TowerMass {
    /// Height of the tower base above the reference point (m).
    pub base_height: f64,
    /// Height of the tower top above the reference point (m).
    pub top_height: f64,
    /// Distributed mass along the tower.
    pub distribution: DistributedMass,
}

/// The nacelle (everything on the yaw bearing but the rotor).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NacelleMass {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass relative to the tower top: downwind, lateral, up (m).
    pub center_of_mass: [f64; 3],
    /// Inertia about the yaw (tower) axis (kg m^2).
    pub yaw_inertia: f64,
    /// Point mass at the yaw bearing (kg); default 0.
    #[serde(default)]
    pub yaw_bearing_mass: f64,
}

/// Rotor geometry and hub.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RotorMass {
    /// Number of blades.
    pub blades: usize,
    /// Tip radius from the apex, along the coned blade (m).
    pub tip_radius: f64,
    /// Hub radius: blade root distance from the apex (m).
    pub hub_radius: f64,
    /// Precone (deg, negative: blades coned upwind).
    pub precone_deg: f64,
    /// Shaft tilt (deg, ElastoDyn's ShftTilt).
    pub shaft_tilt_deg: f64,
    /// Distance from the yaw axis to the apex along the shaft (m, negative upwind).
    pub overhang: f64,
    /// Height of the shaft above the tower top on the yaw axis (m).
    pub twr2shft: f64,
    /// Azimuth of blade 1 (deg, 0 = up).
    #[serde(default)]
    pub azimuth_deg: f64,
    /// Hub mass at the apex (kg).
    pub hub_mass: f64,
    /// Hub inertia about the shaft (kg m^2).
    pub hub_inertia: f64,
    /// Distributed blade mass from root (0) to tip (1).
    pub blade: DistributedMass,
}

/// All components.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TurbineMassInput {
    pub platform: PlatformMass,
    pub tower: TowerMass,
    pub nacelle: NacelleMass,
    pub rotor: RotorMass,
}

/// Breakdown of the assembled mass properties.
#[derive(Clone, Debug)]
pub struct TurbineMass {
    pub platform: MassProperties,
    pub tower: MassProperties,
    pub nacelle: MassProperties,
    pub hub: MassProperties,
    /// One entry per blade.
    pub blades: Vec<MassProperties>,
    /// Everything together.
    pub total: MassProperties,
}

fn check_mass(what: &str, m: f64) -> Result<(), StructError> {
    if !m.is_finite() || m < 0.0 {
        return Err(StructError::invalid(
            what,
            format!("must be a finite non-negative mass, got {m}"),
        ));
    }
    Ok(())
}

fn line(d: &DistributedMass, start: Vector3<f64>, end: Vector3<f64>) -> LineMass {
    LineMass {
        start,
        end,
        station_fraction: d.station_fraction.clone(),
        density: d.mass_density.clone(),
        nodes: d.nodes,
        density_scale: d.density_scale,
    }
}

impl TurbineMassInput {
    /// Assembles the components. Errors name the offending field.
    pub fn assemble(&self) -> Result<TurbineMass, StructError> {
        let p = &self.platform;
        check_mass("platform.mass", p.mass)?;
        for (i, v) in p.inertia.iter().enumerate() {
            if !v.is_finite() || *v < 0.0 {
                return Err(StructError::invalid(
                    &format!("platform.inertia[{i}]"),
                    format!("must be finite and non-negative, got {v}"),
                ));
            }
        }
        let platform = MassProperties {
            mass: p.mass,
            center_of_mass: Vector3::from(p.center_of_mass),
            inertia_about_cm: Matrix3::from_diagonal(&Vector3::from(p.inertia)),
        };
        let t = &self.tower;
        if t.top_height <= t.base_height {
            return Err(StructError::invalid(
                "tower.top_height",
                "must be above tower.base_height",
            ));
        }
        let tower = line(
            &t.distribution,
            Vector3::new(0.0, 0.0, t.base_height),
            Vector3::new(0.0, 0.0, t.top_height),
        )
        .mass_properties("tower.distribution")?;
        let top = Vector3::new(0.0, 0.0, t.top_height);

        let n = &self.nacelle;
        check_mass("nacelle.mass", n.mass)?;
        check_mass("nacelle.yaw_bearing_mass", n.yaw_bearing_mass)?;
        let nac_cm = top + Vector3::from(n.center_of_mass);
        let arm2 = n.center_of_mass[0].powi(2) + n.center_of_mass[1].powi(2);
        let own_yaw = n.yaw_inertia - n.mass * arm2;
        if own_yaw < -1e-9 * n.yaw_inertia.abs().max(1.0) {
            return Err(StructError::invalid(
                "nacelle.yaw_inertia",
                "is smaller than the mass times the squared distance of its centre of mass to the yaw axis",
            ));
        }
        let nacelle = MassProperties {
            mass: n.mass,
            center_of_mass: nac_cm,
            inertia_about_cm: Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, own_yaw.max(0.0))),
        }
        .combine(&MassProperties::point(n.yaw_bearing_mass, top));

        let r = &self.rotor;
        check_mass("rotor.hub_mass", r.hub_mass)?;
        if r.blades == 0 {
            return Err(StructError::invalid("rotor.blades", "must be at least 1"));
        }
        if r.tip_radius <= r.hub_radius || r.hub_radius < 0.0 {
            return Err(StructError::invalid(
                "rotor.tip_radius",
                "must exceed rotor.hub_radius >= 0",
            ));
        }
        let tilt = r.shaft_tilt_deg.to_radians();
        let shaft = Vector3::new(tilt.cos(), 0.0, tilt.sin());
        let apex = top + Vector3::new(0.0, 0.0, r.twr2shft) + shaft * r.overhang;
        let shaft_inertia = shaft * shaft.transpose() * r.hub_inertia;
        let hub = MassProperties {
            mass: r.hub_mass,
            center_of_mass: apex,
            inertia_about_cm: shaft_inertia,
        };
        let up = Vector3::new(-tilt.sin(), 0.0, tilt.cos());
        let cone = r.precone_deg.to_radians();
        let mut blades = Vec::with_capacity(r.blades);
        for k in 0..r.blades {
            let azimuth = r.azimuth_deg.to_radians()
                + 2.0 * std::f64::consts::PI * k as f64 / r.blades as f64;
            let radial = Rotation3::from_axis_angle(&Unit::new_normalize(shaft), azimuth) * up;
            let axis = radial * cone.cos() + shaft * cone.sin();
            blades.push(
                line(
                    &r.blade,
                    apex + axis * r.hub_radius,
                    apex + axis * r.tip_radius,
                )
                .mass_properties("rotor.blade")?,
            );
        }
        let mut parts = vec![platform, tower, nacelle, hub];
        parts.extend(blades.iter().copied());
        let total = MassProperties::sum(parts.iter());
        Ok(TurbineMass {
            platform,
            tower,
            nacelle,
            hub,
            blades,
            total,
        })
    }
}
