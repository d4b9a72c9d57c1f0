//! Hydrodynamic coefficients per unit length (thesis Eq. 3.11) and the physics checks that
//! can be made on them: far-field energy damping and Haskind excitation.

use num_complex::Complex64 as C64;

/// Index of the radiation problems in every 4-column array: surge, heave, pitch, then
/// diffraction.
pub const DOFS: [usize; 3] = [1, 3, 5];

/// Frequency-domain coefficients of one pose and one frequency, per unit length, about the
/// reference point (x0, z0). Time factor e^{i omega t}; the incident wave is
/// phi_I = (i g / omega) cosh k(z+h) / cosh kh e^{-ikx} (Eq. 3.5), so the excitation phase is
/// relative to the wave elevation at x = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct HydroCoefficients {
    /// Wave frequency omega (rad/s).
    pub omega: f64,
    /// Wavenumber k (1/m).
    pub wavenumber: f64,
    /// Added mass lambda_ij, i = force DoF, j = motion DoF, in the order (1, 3, 5)
    /// (kg/m, kg, kg m^2/m).
    pub added_mass: [[f64; 3]; 3],
    /// Radiation damping mu_ij, same layout (kg/(m s), ...).
    pub damping: [[f64; 3]; 3],
    /// Excitation Ke_i per unit wave amplitude from the diffraction solution (N/m^2, N m/m^2).
    pub excitation: [C64; 3],
    /// Excitation from the radiation potentials by the Haskind relation (same units).
    pub excitation_haskind: [C64; 3],
    /// Amplitude a of the far-field propagating potential a cosh k(z+h)/cosh kh e^{-ikx}
    /// for x -> +inf: radiation problems (per unit velocity, m) and the scattered part of the
    /// diffraction problem (per unit wave amplitude, m^2/s).
    pub far_field_right: [C64; 4],
    /// Same for x -> -inf with e^{+ikx}.
    pub far_field_left: [C64; 4],
    /// Integral of (cosh k(z+h)/cosh kh)^2 over the depth (m), Eq. 3.16 with beta = ik.
    pub propagating_norm: f64,
}

/// Names of [`HydroCoefficients::validation_quantities`], in its order.
pub const VALIDATION_QUANTITY_NAMES: [&str; 11] = [
    "A11", "A33", "A55", "A15", "B11", "B33", "B55", "B15", "|X1|", "|X3|", "|X5|",
];

impl HydroCoefficients {
    /// The quantities the two methods are validated on (thesis 3.5): lambda11, lambda33,
    /// lambda55, lambda15, mu11, mu33, mu55, mu15, |X1|, |X3|, |X5|.
    pub fn validation_quantities(&self) -> [f64; 11] {
        [
            self.added_mass[0][0],
            self.added_mass[1][1],
            self.added_mass[2][2],
            self.added_mass[0][2],
            self.damping[0][0],
            self.damping[1][1],
            self.damping[2][2],
            self.damping[0][2],
            self.excitation[0].norm(),
            self.excitation[1].norm(),
            self.excitation[2].norm(),
        ]
    }

    /// Damping from the energy radiated to both far fields:
    /// mu_ij = rho omega k C_1 Re(a_i^+ conj a_j^+ + a_i^- conj a_j^-).
    pub fn damping_from_far_field(&self, rho: f64) -> [[f64; 3]; 3] {
        let f = rho * self.omega * self.wavenumber * self.propagating_norm;
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = f
                    * (self.far_field_right[i] * self.far_field_right[j].conj()
                        + self.far_field_left[i] * self.far_field_left[j].conj())
                    .re;
            }
        }
        m
    }

    /// Reflection and transmission coefficients (|R|, |T|) of the incident wave amplitude.
    pub fn reflection_transmission(&self, g: f64) -> (f64, f64) {
        let a_inc = C64::new(0.0, g / self.omega);
        (
            (self.far_field_left[3] / a_inc).norm(),
            ((self.far_field_right[3] + a_inc) / a_inc).norm(),
        )
    }
}

/// Augmented normal [nx, nz, (z - z0) nx - (x - x0) nz] (Eq. 3.8) at (x, z) for the normal n
/// pointing out of the fluid.
pub(crate) fn augmented_normal(n: [f64; 2], x: f64, z: f64, reference: [f64; 2]) -> [f64; 3] {
    [
        n[0],
        n[1],
        (z - reference[1]) * n[0] - (x - reference[0]) * n[1],
    ]
}

/// Incident potential (Eq. 3.5) and its gradient at (x, z).
pub(crate) fn incident(omega: f64, k: f64, depth: f64, g: f64, x: f64, z: f64) -> (C64, [C64; 2]) {
    let s = z + depth;
    // cosh(k s)/cosh(k h) and sinh(k s)/cosh(k h) without overflow.
    let e = (k * (s - depth)).exp() / (1.0 + (-2.0 * k * depth).exp());
    let ch = e * (1.0 + (-2.0 * k * s).exp());
    let sh = e * (1.0 - (-2.0 * k * s).exp());
    let amp = C64::new(0.0, g / omega) * C64::from_polar(1.0, -k * x);
    let phi = amp * ch;
    (phi, [phi * C64::new(0.0, -k), amp * (k * sh)])
}
