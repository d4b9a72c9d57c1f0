//! Cross-section properties of a beam station (thesis Fig. 2.5, Eq. 2.13, 2.15, 2.16).

use crate::beam::BeamError;

/// Properties of one cross-section, in its element reference frame Oe-xe ye ze (thesis Fig. 2.5):
/// ze along the member axis, Oe on the reference axis (pitch axis of a blade, centre line of a
/// tower). The element frame is the member frame turned by [`BeamSection::twist`] about z.
///
/// Stiffnesses are about the principal bending axes T-xt yt (turned by
/// `principal_bending_angle` from Oe-xe ye, through the tension centre); inertias about the
/// principal inertia axes G-xg yg (turned by `principal_inertia_angle`, through the mass centre).
/// SI units, angles in rad. "About x" means a moment vector along x: bending about x deflects the
/// beam along y.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BeamSection {
    /// Mass per unit length rho (kg/m).
    pub mass_per_length: f64,
    /// Mass moment of inertia per unit length about G-xg, i_x (kg m).
    pub inertia_x: f64,
    /// Mass moment of inertia per unit length about G-yg, i_y (kg m).
    pub inertia_y: f64,
    /// Polar mass moment of inertia per unit length about the axis through G, i_z (kg m);
    /// i_x + i_y for a thin section. Must be positive (it carries the torsional inertia).
    pub inertia_polar: f64,
    /// Axial rigidity EA (N).
    pub axial_stiffness: f64,
    /// Bending rigidity about T-xt, EI_x (N m^2).
    pub bending_stiffness_x: f64,
    /// Bending rigidity about T-yt, EI_y (N m^2).
    pub bending_stiffness_y: f64,
    /// Saint-Venant torsional rigidity GJ (N m^2).
    pub torsional_stiffness: f64,
    /// Bending(x)-torsion coupling B_xT of Eq. 2.15 (N m^2); 0 for uncoupled sections.
    pub bend_twist_coupling_x: f64,
    /// Bending(y)-torsion coupling B_yT of Eq. 2.15 (N m^2).
    pub bend_twist_coupling_y: f64,
    /// Tension centre (x_t, y_t) in Oe-xe ye (m): where axial force produces no bending.
    pub tension_centre: [f64; 2],
    /// Shear centre (x_s, y_s) in Oe-xe ye (m): where a transverse force produces no twist.
    pub shear_centre: [f64; 2],
    /// Mass centre (x_g, y_g) in Oe-xe ye (m).
    pub mass_centre: [f64; 2],
    /// Transverse shear rigidities (GA_x, GA_y) along Oe-xe and Oe-ye (N), BeamDyn's K11 and
    /// K22; 0 is shear-rigid (Euler-Bernoulli, the thesis' element and ElastoDyn's blades). A
    /// positive value adds the shear flexibility of a Timoshenko beam to the element (see
    /// [`crate::beam::element::element_matrices`]).
    pub shear_stiffness: [f64; 2],
    /// Angle alpha_t from Oe-xe to the principal bending axis T-xt, right-handed about ze (rad).
    pub principal_bending_angle: f64,
    /// Angle alpha_g from Oe-xe to the principal inertia axis G-xg, right-handed about ze (rad).
    pub principal_inertia_angle: f64,
    /// Angle of the element frame Oe-xe about the member z axis, right-handed (rad): the
    /// pre-twist, applied in the assembly. OpenFAST's structural twist (positive to feather) is
    /// `twist = -StrcTwst` (BeamDyn's root section has Wiener-Milenkovic z = -4 tan(13.308 deg/4)).
    pub twist: f64,
}

impl BeamSection {
    /// A section with all centres on the reference axis and aligned axes, iz = ix + iy.
    #[allow(clippy::too_many_arguments)]
    pub fn centred(
        mass_per_length: f64,
        inertia_x: f64,
        inertia_y: f64,
        axial_stiffness: f64,
        bending_stiffness_x: f64,
        bending_stiffness_y: f64,
        torsional_stiffness: f64,
    ) -> Self {
        BeamSection {
            mass_per_length,
            inertia_x,
            inertia_y,
            inertia_polar: inertia_x + inertia_y,
            axial_stiffness,
            bending_stiffness_x,
            bending_stiffness_y,
            torsional_stiffness,
            ..Default::default()
        }
    }

    /// Checks signs and finiteness; `what` names the station in the error.
    pub fn validate(&self, what: &str) -> Result<(), BeamError> {
        let positive = [
            ("mass_per_length", self.mass_per_length),
            ("inertia_polar", self.inertia_polar),
            ("axial_stiffness", self.axial_stiffness),
            ("bending_stiffness_x", self.bending_stiffness_x),
            ("bending_stiffness_y", self.bending_stiffness_y),
            ("torsional_stiffness", self.torsional_stiffness),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(BeamError::invalid(
                    &format!("{what}.{name}"),
                    format!("must be finite and positive, got {v}"),
                ));
            }
        }
        let non_negative = [("inertia_x", self.inertia_x), ("inertia_y", self.inertia_y)];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(BeamError::invalid(
                    &format!("{what}.{name}"),
                    format!("must be finite and non-negative, got {v}"),
                ));
            }
        }
        let finite = [
            ("bend_twist_coupling_x", self.bend_twist_coupling_x),
            ("bend_twist_coupling_y", self.bend_twist_coupling_y),
            ("tension_centre[0]", self.tension_centre[0]),
            ("tension_centre[1]", self.tension_centre[1]),
            ("shear_centre[0]", self.shear_centre[0]),
            ("shear_centre[1]", self.shear_centre[1]),
            ("mass_centre[0]", self.mass_centre[0]),
            ("mass_centre[1]", self.mass_centre[1]),
            ("principal_bending_angle", self.principal_bending_angle),
            ("principal_inertia_angle", self.principal_inertia_angle),
            ("twist", self.twist),
        ];
        for (i, v) in self.shear_stiffness.iter().enumerate() {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(BeamError::invalid(
                    &format!("{what}.shear_stiffness[{i}]"),
                    format!("must be finite and non-negative (0: shear-rigid), got {v}"),
                ));
            }
        }
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(BeamError::invalid(
                    &format!("{what}.{name}"),
                    "must be finite",
                ));
            }
        }
        // The 3x3 bending-torsion block of Eq. 2.15 must be positive definite.
        let (ex, ey, gj) = (
            self.bending_stiffness_x,
            self.bending_stiffness_y,
            self.torsional_stiffness,
        );
        let (bx, by) = (self.bend_twist_coupling_x, self.bend_twist_coupling_y);
        let det = ex * (ey * gj - by * by) - bx * (bx * ey);
        if !(ex * ey > 0.0 && det > 0.0) {
            return Err(BeamError::invalid(
                &format!("{what}.bend_twist_coupling"),
                "the bending-torsion stiffness block (Eq. 2.15) is not positive definite",
            ));
        }
        Ok(())
    }

    /// Linear interpolation between two sections, `t` in [0, 1] (every field, angles included).
    pub fn lerp(&self, other: &BeamSection, t: f64) -> BeamSection {
        let l = |a: f64, b: f64| a + (b - a) * t;
        let l2 = |a: [f64; 2], b: [f64; 2]| [l(a[0], b[0]), l(a[1], b[1])];
        BeamSection {
            mass_per_length: l(self.mass_per_length, other.mass_per_length),
            inertia_x: l(self.inertia_x, other.inertia_x),
            inertia_y: l(self.inertia_y, other.inertia_y),
            inertia_polar: l(self.inertia_polar, other.inertia_polar),
            axial_stiffness: l(self.axial_stiffness, other.axial_stiffness),
            bending_stiffness_x: l(self.bending_stiffness_x, other.bending_stiffness_x),
            bending_stiffness_y: l(self.bending_stiffness_y, other.bending_stiffness_y),
            torsional_stiffness: l(self.torsional_stiffness, other.torsional_stiffness),
            bend_twist_coupling_x: l(self.bend_twist_coupling_x, other.bend_twist_coupling_x),
            bend_twist_coupling_y: l(self.bend_twist_coupling_y, other.bend_twist_coupling_y),
            tension_centre: l2(self.tension_centre, other.tension_centre),
            shear_centre: l2(self.shear_centre, other.shear_centre),
            mass_centre: l2(self.mass_centre, other.mass_centre),
            shear_stiffness: l2(self.shear_stiffness, other.shear_stiffness),
            principal_bending_angle: l(self.principal_bending_angle, other.principal_bending_angle),
            principal_inertia_angle: l(self.principal_inertia_angle, other.principal_inertia_angle),
            twist: l(self.twist, other.twist),
        }
    }
}

/// A section at an axial position `z` (m from the member origin, along the member z axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamStation {
    pub z: f64,
    pub section: BeamSection,
}

/// Stiffness-proportional damping coefficients mu_d = diag(mu_z, mu_thx, mu_thy, mu_thz) of
/// Eq. 2.20 (s): the damping matrix of a section is mu_d C_t, so a mode dominated by strain
/// component k has a damping ratio of about mu_k omega / 2.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StiffnessDamping {
    pub axial: f64,
    pub bending_x: f64,
    pub bending_y: f64,
    pub torsion: f64,
    /// Transverse shear strains along x and y (BeamDyn's mu1, mu2); act only on sections with
    /// shear flexibility ([`BeamSection::shear_stiffness`]).
    pub shear: [f64; 2],
}

impl StiffnessDamping {
    /// BeamDyn's mu1..mu6 (shear x, shear y, axial, bending about x, about y, torsion).
    pub fn from_beamdyn(mu: [f64; 6]) -> Self {
        StiffnessDamping {
            shear: [mu[0], mu[1]],
            axial: mu[2],
            bending_x: mu[3],
            bending_y: mu[4],
            torsion: mu[5],
        }
    }

    pub(crate) fn as_array(&self) -> [f64; 4] {
        [self.axial, self.bending_x, self.bending_y, self.torsion]
    }
}
