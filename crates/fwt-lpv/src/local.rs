//! Local linear models of a rolling 2D section at a grid of pitch angles (thesis 4.3.2.1):
//! per pose, from `fwt-bvp2d`, the added mass λ55(ω) and damping μ55(ω), the buoyancy moment
//! and hydrostatic stiffness; from them the impulse response, λ∞ and a local state-space model
//! identified by `fwt-ident` (thesis Eq. 4.42-4.44).
//!
//! * Impulse response (Eq. 2.3 of the thesis, cosine transform):
//!   `k(t) = (2/π) ∫₀^Ω μ(ω) cos(ωt) dω`, with μ piecewise linear between the BEM samples and
//!   μ(0) = 0, integrated exactly segment by segment (so the frequency spacing limits only the
//!   description of μ, not the quadrature); Ω is the highest BEM frequency.
//! * λ∞ by Ogilvie's relation `λ(ω) = λ∞ − (1/ω) ∫₀^T k(t) sin(ωt) dt`, averaged over the BEM
//!   frequencies above `ogilvie_min_omega` (fwt-bvp2d solves finite frequencies only).
//! * Radiation frequency response `Kr(iω) = μ(ω) + iω (λ(ω) − λ∞)` (Eq. 2.4), identified by
//!   N4SID (Eq. 4.1-4.11) at the fixed order `order`: `ẋ = A x + B θ̇`, `Fr = C x` (Eq. 4.44).

use crate::error::{LpvError, Result};
use faer::Mat;
use fwt_bvp2d::bem::BemSettings;
use fwt_bvp2d::geometry::{Pose, Section};
use fwt_bvp2d::sweep::{Method, PoseResult, solve_poses};
use fwt_ident::{C64, FrequencyResponse, N4sidOptions, StateSpace, n4sid};
use serde::{Deserialize, Serialize};

/// The van Daalen cylinder (thesis 4.3, Fig. 4.6): 4 m wide, 2 m high, 0.25 m corner radius,
/// centre of gravity at the origin on the still-water line (half submerged), water depth 10 m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CylinderSpec {
    pub width: f64,
    pub height: f64,
    pub corner_radius: f64,
    /// Chords per quarter arc of the rounded corners.
    pub arc_segments: usize,
    pub depth: f64,
    pub rho: f64,
    pub g: f64,
    /// Roll moment of inertia about the centre of gravity per unit length (kg m²/m).
    pub inertia: f64,
    /// Mass per unit length (kg/m); with the CG fixed it enters only the equilibrium check.
    pub mass: f64,
}

impl Default for CylinderSpec {
    fn default() -> Self {
        Self {
            width: 4.0,
            height: 2.0,
            corner_radius: 0.25,
            arc_segments: 6,
            depth: 10.0,
            rho: 1000.0,
            g: 9.81,
            inertia: 6541.12,
            mass: 3973.15,
        }
    }
}

impl CylinderSpec {
    /// The section, body origin at the centre of gravity = earth origin.
    pub fn section(&self) -> Result<Section> {
        Section::rounded_rectangle(
            self.width,
            self.height,
            self.corner_radius,
            -0.5 * self.height,
            self.arc_segments,
            [0.0, 0.0],
        )
        .map_err(|e| LpvError::Bem {
            pitch_deg: 0.0,
            source: e,
        })
    }
}

/// How the local models are computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalSettings {
    pub bem: BemSettings,
    /// BEM frequencies (rad/s), increasing.
    pub omegas: Vec<f64>,
    /// State-space order (thesis: 4 for the black box).
    pub order: usize,
    /// Duration (s) of the impulse response used in Ogilvie's relation.
    pub kernel_duration: f64,
    /// Lowest frequency (rad/s) used in the λ∞ average.
    pub ogilvie_min_omega: f64,
}

impl LocalSettings {
    /// Settings used for the shipped van Daalen models: 0.1 m body elements (0.02 m at the
    /// corners), 0.1 m free surface, truncation 4 m beyond the body (eigenfunction expansions
    /// take over there), 60 frequencies 0.2-12 rad/s.
    pub fn van_daalen(rho: f64, g: f64) -> Self {
        Self {
            bem: BemSettings {
                body_element: 0.1,
                corner_element: 0.02,
                free_surface_element: 0.1,
                far_field_element: 1.0,
                truncation_distance: 4.0,
                rho,
                g,
                ..BemSettings::default()
            },
            omegas: (1..=60).map(|k| 0.2 * k as f64).collect(),
            order: 4,
            kernel_duration: 30.0,
            ogilvie_min_omega: 1.0,
        }
    }
}

/// Everything known about one pose (SI units, about the centre of gravity).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalModel {
    /// Pitch angle (rad).
    pub pitch: f64,
    /// Buoyancy pitch moment Fb (N m/m); restoring: negative for positive pitch.
    pub buoyancy_moment: f64,
    /// Hydrostatic pitch stiffness K55 (N m/rad per m).
    pub stiffness: f64,
    pub lambda_inf: f64,
    pub omegas: Vec<f64>,
    pub added_mass: Vec<f64>,
    pub damping: Vec<f64>,
    /// Identified model in the basis the identification returned (row-major A, B, C).
    pub raw: MatrixTriple,
    /// Relative frequency-response error of the identified model over the BEM frequencies.
    pub fit_error: f64,
}

/// `[A, B, C]` of a single-input single-output model, row-major, serialisable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatrixTriple {
    pub a: Vec<Vec<f64>>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
}

impl MatrixTriple {
    pub fn from_model(m: &StateSpace) -> Self {
        let n = m.n_states();
        Self {
            a: (0..n)
                .map(|i| (0..n).map(|j| m.a[(i, j)]).collect())
                .collect(),
            b: (0..n).map(|i| m.b[(i, 0)]).collect(),
            c: (0..n).map(|j| m.c[(0, j)]).collect(),
        }
    }
    pub fn to_model(&self) -> Result<StateSpace> {
        let n = self.b.len();
        if self.a.len() != n || self.c.len() != n || self.a.iter().any(|r| r.len() != n) {
            return Err(LpvError::Dimension(format!(
                "model with B of {n} states but A {}x? and C of {}",
                self.a.len(),
                self.c.len()
            )));
        }
        StateSpace::strictly_proper(
            Mat::from_fn(n, n, |i, j| self.a[i][j]),
            Mat::from_fn(n, 1, |i, _| self.b[i]),
            Mat::from_fn(1, n, |_, j| self.c[j]),
        )
        .map_err(|e| LpvError::Ident {
            pitch_deg: f64::NAN,
            source: e,
        })
    }
    /// A, B, C flattened (A row-major, then B, then C) for interpolation.
    pub fn flat(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.a.iter().flatten().copied().collect();
        v.extend(&self.b);
        v.extend(&self.c);
        v
    }
}

impl LocalModel {
    /// Radiation frequency response Kr(iω) = μ + iω(λ − λ∞) at the BEM frequencies.
    pub fn radiation_response(&self) -> Vec<C64> {
        radiation_response(
            &self.omegas,
            &self.added_mass,
            &self.damping,
            self.lambda_inf,
        )
    }

    /// Impulse response k(t) at `t = 0, dt, 2 dt, ...` for `count` samples.
    pub fn impulse_response(&self, dt: f64, count: usize) -> Vec<f64> {
        impulse_response(&self.omegas, &self.damping, dt, count)
    }
}

/// `(2/π) ∫₀^Ω μ(ω) cos(ωt) dω` with μ linear between samples and μ(0) = 0.
pub fn impulse_response(omegas: &[f64], damping: &[f64], dt: f64, count: usize) -> Vec<f64> {
    let mut w = vec![0.0];
    w.extend_from_slice(omegas);
    let mut m = vec![0.0];
    m.extend_from_slice(damping);
    (0..count)
        .map(|k| {
            let t = k as f64 * dt;
            let mut sum = 0.0;
            for s in 0..w.len() - 1 {
                let (wa, wb, ma, mb) = (w[s], w[s + 1], m[s], m[s + 1]);
                if t == 0.0 {
                    sum += 0.5 * (ma + mb) * (wb - wa);
                } else {
                    let slope = (mb - ma) / (wb - wa);
                    // Antiderivative of (ma + slope (ω − wa)) cos(ωt).
                    let f = |om: f64, mu: f64| {
                        mu * (om * t).sin() / t + slope * (om * t).cos() / (t * t)
                    };
                    sum += f(wb, mb) - f(wa, ma);
                }
            }
            2.0 / std::f64::consts::PI * sum
        })
        .collect()
}

/// λ∞ from Ogilvie's relation, averaged over `ω >= min_omega`.
pub fn lambda_inf_ogilvie(
    omegas: &[f64],
    added_mass: &[f64],
    damping: &[f64],
    duration: f64,
    min_omega: f64,
) -> f64 {
    let dt = 0.01;
    let count = (duration / dt).ceil() as usize + 1;
    let k = impulse_response(omegas, damping, dt, count);
    let mut acc = (0.0, 0usize);
    for (&w, &l) in omegas.iter().zip(added_mass) {
        if w < min_omega {
            continue;
        }
        // Trapezoid of k(t) sin(ωt); k is smooth on the dt scale for ω up to the BEM maximum.
        let integral: f64 = (0..count)
            .map(|i| {
                let wt = if i == 0 || i == count - 1 { 0.5 } else { 1.0 };
                wt * k[i] * (w * i as f64 * dt).sin()
            })
            .sum::<f64>()
            * dt;
        acc.0 += l + integral / w;
        acc.1 += 1;
    }
    acc.0 / acc.1.max(1) as f64
}

/// Identifies `Kr` of a local model at order `order` (N4SID, frequency weights 1).
pub fn identify(
    omegas: &[f64],
    kr: &[C64],
    order: usize,
) -> std::result::Result<(StateSpace, f64), fwt_ident::IdentError> {
    let data = FrequencyResponse::new(
        omegas.to_vec(),
        kr.iter().map(|&k| Mat::from_fn(1, 1, |_, _| k)).collect(),
    )?;
    let id = n4sid(&data, &N4sidOptions::with_order(order))?;
    let (mut num, mut den) = (0.0, 0.0);
    for (&w, &k) in omegas.iter().zip(kr) {
        num += (id.model.freq_response(w)[(0, 0)] - k).norm_sqr();
        den += k.norm_sqr();
    }
    Ok((id.model, (num / den).sqrt()))
}

/// The pitch-radiation data of one pose: BEM result, λ55(ω), μ55(ω) and λ∞ (Ogilvie).
pub(crate) struct PitchRadiation {
    pub pitch: f64,
    pub result: PoseResult,
    pub added_mass: Vec<f64>,
    pub damping: Vec<f64>,
    pub lambda_inf: f64,
}

impl PitchRadiation {
    /// Kr(iω) = μ + iω(λ − λ∞) at the BEM frequencies.
    pub fn radiation_response(&self, omegas: &[f64]) -> Vec<C64> {
        radiation_response(omegas, &self.added_mass, &self.damping, self.lambda_inf)
    }
}

fn radiation_response(
    omegas: &[f64],
    added_mass: &[f64],
    damping: &[f64],
    lambda_inf: f64,
) -> Vec<C64> {
    omegas
        .iter()
        .zip(added_mass.iter().zip(damping))
        .map(|(&w, (&l, &m))| C64::new(m, w * (l - lambda_inf)))
        .collect()
}

/// BEM at every pitch (rad; rayon over poses) with potential sensors at `points` (m), reduced
/// to the pitch-radiation data.
pub(crate) fn pitch_radiation(
    spec: &CylinderSpec,
    settings: &LocalSettings,
    pitches: &[f64],
    points: &[[f64; 2]],
) -> Result<Vec<PitchRadiation>> {
    let section = spec.section()?;
    let poses: Vec<Pose> = pitches
        .iter()
        .map(|&p| Pose {
            xi1: 0.0,
            xi3: 0.0,
            xi5: p,
        })
        .collect();
    let results = solve_poses(
        &section,
        &poses,
        spec.depth,
        &Method::Bem(settings.bem.clone()),
        &settings.omegas,
        points,
    );
    results
        .into_iter()
        .zip(pitches)
        .map(|(r, &pitch)| {
            let result = r.map_err(|e| LpvError::Bem {
                pitch_deg: pitch.to_degrees(),
                source: e,
            })?;
            let added_mass: Vec<f64> = result
                .coefficients
                .iter()
                .map(|c| c.added_mass[2][2])
                .collect();
            let damping: Vec<f64> = result
                .coefficients
                .iter()
                .map(|c| c.damping[2][2])
                .collect();
            let lambda_inf = lambda_inf_ogilvie(
                &settings.omegas,
                &added_mass,
                &damping,
                settings.kernel_duration,
                settings.ogilvie_min_omega,
            );
            Ok(PitchRadiation {
                pitch,
                result,
                added_mass,
                damping,
                lambda_inf,
            })
        })
        .collect()
}

/// Local models at `pitches` (rad), BEM over poses in parallel (rayon).
pub fn build_local_models(
    spec: &CylinderSpec,
    settings: &LocalSettings,
    pitches: &[f64],
) -> Result<Vec<LocalModel>> {
    pitch_radiation(spec, settings, pitches, &[])?
        .into_iter()
        .map(|p| {
            let PitchRadiation {
                pitch,
                result: r,
                added_mass,
                damping,
                lambda_inf,
            } = p;
            let mut local = LocalModel {
                pitch,
                buoyancy_moment: r.hydrostatics.buoyancy[2],
                stiffness: r.hydrostatics.stiffness[2][2],
                lambda_inf,
                omegas: settings.omegas.clone(),
                added_mass,
                damping,
                raw: MatrixTriple {
                    a: vec![],
                    b: vec![],
                    c: vec![],
                },
                fit_error: 0.0,
            };
            let (model, fit_error) =
                identify(&local.omegas, &local.radiation_response(), settings.order).map_err(
                    |e| LpvError::Ident {
                        pitch_deg: pitch.to_degrees(),
                        source: e,
                    },
                )?;
            local.raw = MatrixTriple::from_model(&model);
            local.fit_error = fit_error;
            Ok(local)
        })
        .collect()
}
