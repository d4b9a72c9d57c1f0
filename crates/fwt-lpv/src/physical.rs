//! Gray-box LPV radiation models on the physical state basis (thesis 4.2.2.3, 4.3.2.3,
//! Eq. 4.22-4.40).
//!
//! The state basis is `x_p = (φ1, φ̇1, φ2)`: the pitch radiation potentials at free-surface
//! sensors (φ1), their rates, and the potentials at far-field sensors (φ2). With the outputs
//! `y = (φ1, φ2, Fr)` and the input θ̇ the physical model has the structure of Eq. 4.34:
//!
//! ```text
//!       [ 0   I   0  ]         [ 0  ]         [ I   0   0  ]
//! A_p = [ A21 A22 A23 ],  B_p = [ B2 ],  C_p = [ 0   0   I  ]
//!       [ A31 A32 A33 ]         [ B3 ]         [ C31 C32 C33 ]
//! ```
//!
//! * Augmented frequency response `K(iω)` per pose ([`PoseResponse`]): the pitch radiation
//!   potentials of `fwt-bvp2d` at the sensors (per unit pitch velocity, m²/s per rad/s, time
//!   factor e^{iωt}, so `K(iω)` is the transfer function at `s = iω`) and
//!   `Kr(iω) = μ55 + iω(λ55 − λ∞)`.
//! * **Infinite-frequency part.** For ω → ∞ the free-surface condition becomes φ = 0, so the
//!   free-surface potentials vanish (like g φ_z / ω², consistent with `C1 B = 0`: relative
//!   degree 2), but a far-field sensor below the surface keeps the real potential φ∞ of the
//!   rigid-wall-free-surface problem, an instantaneous response to θ̇ that a strictly proper
//!   model cannot have. It is modelled as a feedthrough `D_Γ` (one real number per far-field
//!   sensor and pose) fitted together with the model; the state φ2 is the dynamic part
//!   φ2 − D_Γ θ̇. `D_Γ` changes neither the basis nor Fr (which has no feedthrough), so the
//!   simulation does not use it.
//! * Reference model ([`reference_model`]): N4SID (`fwt-ident`, Eq. 4.1-4.11) of the scaled
//!   `K` at `θ_ref`, order `n = 2 n_fs + n_ff`; `T = [C1; C1 Â; C2]` (Eq. 4.38); the physical
//!   form `T Â T⁻¹` with `B1 = C1 B̂` set to 0 (Eq. 4.39).
//! * Per-pose fit ([`fit_pose`]): Eq. 4.40 in the physical coordinates, where its constraints
//!   are exactly the structure of Eq. 4.34 — the free parameters are A21..A33, B2, B3, C3 and
//!   `D_Γ` — by a Levenberg-Marquardt / trust-region Gauss-Newton iteration. Each step solves the
//!   convex subproblem `min ‖J δ + r‖² s.t. ‖S δ‖ ≤ Δ` (a second-order-cone program, clarabel);
//!   a step after which A has a pole with real part above `−stability_margin` is rejected and
//!   the radius shrinks, so every accepted model is stable. [`build_family`] starts at
//!   `θ_ref` and walks outward, each pose starting from its converged neighbour.
//! * Optimised form ([`PhysicalFamily::optimised`]): `[A_opt, B_opt, C_opt] = T⁻¹ (A_p, B_p, C_p) T`
//!   with one `T` for every pose (the basis of the reference identification, better conditioned
//!   than the physical one, as the thesis recommends); interpolated multilinearly in θ by
//!   [`crate::body::Variant::LpvPhysical`].
//!
//! Residual scaling: the potential rows are multiplied by `potential_scale` (thesis: 10³ on the
//! free surface and 1.67·10³ in the far field) so that they weigh like Kr (N m s/rad per m).
//!
//! **Several inputs** ([`SensorLayout::inputs`], the platform section of
//! [`crate::barge_physical`]): with m input DoFs the states are the total potentials
//! `Σ_j φ_j ξ̇_j`, B is n×m, the Fr rows C3 are m×n and D_Γ is n_ff×m (row-major, so m = 1 is the
//! layout above); the residual of every (output, input) pair has its own weight
//! ([`SensorLayout::weights`]). Opt-in safeguards of [`FitSettings`] for that case:
//! `shrink_to_step` and `pole_band` (a linearised pole constraint inside the convex step), and
//! [`reference_model_with_decay`].

use crate::error::{LpvError, Result};
use crate::local::{CylinderSpec, LocalSettings, MatrixTriple};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SecondOrderConeT, SolverStatus, SupportedConeT,
};
use faer::Mat;
use faer::linalg::solvers::Solve;
use fwt_ident::{C64, FrequencyResponse, N4sidOptions, StateSpace, n4sid};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Horizontal position (m) of the far-field sensors (±). The truncation boundaries S± of the
/// shipped BEM settings lie 4 m beyond the wetted body, |x| <= 6.24 m at every pose of ±30 deg,
/// so sensors at ±7 m are always in the eigenfunction-expansion region (the analogue of the
/// thesis' far-field boundary, which the thesis places at ±50 m).
pub const FAR_FIELD_X: f64 = 7.0;

/// Sensor positions and reference pose of one gray-box model (thesis Table 4.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorLayout {
    /// Reference pitch θ_ref (rad), not 0: at 0 the symmetric sensors are dependent and T is
    /// singular.
    pub theta_ref: f64,
    /// Free-surface sensors, x (m) on z = 0.
    pub free_surface: Vec<f64>,
    /// Far-field sensors, (x, z) (m).
    pub far_field: Vec<[f64; 2]>,
    /// Residual scale of the free-surface potential rows (thesis 10³).
    pub free_surface_scale: f64,
    /// Residual scale of the far-field potential rows (thesis 1.67·10³).
    pub far_field_scale: f64,
    /// Several input DoFs (the barge: surge, heave, pitch): per-input residual scales, which
    /// replace `free_surface_scale` and `far_field_scale`. `None`: one input (pitch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<InputScales>,
}

/// Residual weights of a model with `m` input DoFs (thesis 4.4.1.3 for the barge). The
/// residual of output `o` and input `j` is multiplied by `free_surface[j]` (a free-surface
/// potential), `far_field[j]` (a far-field potential) or `kr[o'] kr[j]` (Kr row o', i.e. the
/// scaled `S Kr S` with `S = diag(kr)`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputScales {
    pub kr: Vec<f64>,
    pub free_surface: Vec<f64>,
    pub far_field: Vec<f64>,
}

impl SensorLayout {
    /// The layouts of Table 4.1 for n = 8, 12 or 16 states, far-field sensors at ±[`FAR_FIELD_X`].
    pub fn table_4_1(n_states: usize) -> Result<Self> {
        let (theta_deg, fs, ff): (f64, &[f64], [f64; 2]) = match n_states {
            8 => (1.0, &[4.0], [-2.0, -4.0]),
            12 => (0.5, &[3.0, 4.0], [-2.0, -6.0]),
            16 => (1.0, &[3.0, 4.0, 5.0], [-2.0, -8.0]),
            _ => {
                return Err(LpvError::InvalidInput(format!(
                    "Table 4.1 has layouts for 8, 12 and 16 states, not {n_states}"
                )));
            }
        };
        let mut free_surface: Vec<f64> = fs.iter().rev().map(|x| -x).collect();
        free_surface.extend_from_slice(fs);
        let far_field = vec![
            [-FAR_FIELD_X, ff[0]],
            [-FAR_FIELD_X, ff[1]],
            [FAR_FIELD_X, ff[0]],
            [FAR_FIELD_X, ff[1]],
        ];
        Ok(Self {
            theta_ref: theta_deg.to_radians(),
            free_surface,
            far_field,
            free_surface_scale: 1e3,
            far_field_scale: 1.67e3,
            inputs: None,
        })
    }
    pub fn n_fs(&self) -> usize {
        self.free_surface.len()
    }
    pub fn n_ff(&self) -> usize {
        self.far_field.len()
    }
    /// Number of states `2 n_fs + n_ff`.
    pub fn n_states(&self) -> usize {
        2 * self.n_fs() + self.n_ff()
    }
    /// Input DoFs (= rows of Fr): 1 (pitch) or the length of [`InputScales::kr`].
    pub fn n_inputs(&self) -> usize {
        self.inputs.as_ref().map_or(1, |s| s.kr.len())
    }
    /// Outputs `(φ1, φ2, Fr)`.
    pub fn n_outputs(&self) -> usize {
        self.n_fs() + self.n_ff() + self.n_inputs()
    }
    /// Sensor points in output order (free surface, then far field).
    pub fn points(&self) -> Vec<[f64; 2]> {
        let mut p: Vec<[f64; 2]> = self.free_surface.iter().map(|&x| [x, 0.0]).collect();
        p.extend_from_slice(&self.far_field);
        p
    }
    /// At least one free-surface sensor, finite positions, positive finite scales.
    pub fn validate(&self) -> Result<()> {
        let finite = self.free_surface.iter().all(|x| x.is_finite())
            && self.far_field.iter().flatten().all(|x| x.is_finite())
            && self.theta_ref.is_finite();
        let mut scales = [self.free_surface_scale, self.far_field_scale]
            .iter()
            .all(|s| s.is_finite() && *s > 0.0);
        if let Some(s) = &self.inputs {
            let m = s.kr.len();
            scales &= m >= 1
                && s.free_surface.len() == m
                && s.far_field.len() == m
                && s.kr
                    .iter()
                    .chain(&s.free_surface)
                    .chain(&s.far_field)
                    .all(|v| v.is_finite() && *v > 0.0);
        }
        if self.free_surface.is_empty() || !finite || !scales {
            return Err(LpvError::InvalidInput(format!(
                "sensor layout needs >= 1 free-surface sensor, finite positions and positive scales: {self:?}"
            )));
        }
        Ok(())
    }
    /// Residual scale per output (one input).
    pub fn output_scales(&self) -> Vec<f64> {
        let mut s = vec![self.free_surface_scale; self.n_fs()];
        s.extend(std::iter::repeat_n(self.far_field_scale, self.n_ff()));
        s.push(1.0);
        s
    }
    /// Residual weight of output `o`, input `j`, row-major (`l x m`).
    pub fn weights(&self) -> Vec<f64> {
        let Some(s) = &self.inputs else {
            return self.output_scales();
        };
        let (f, g, m) = (self.n_fs(), self.n_ff(), self.n_inputs());
        let mut w = Vec::with_capacity((f + g + m) * m);
        for o in 0..f + g + m {
            for j in 0..m {
                w.push(if o < f {
                    s.free_surface[j]
                } else if o < f + g {
                    s.far_field[j]
                } else {
                    s.kr[o - f - g] * s.kr[j]
                });
            }
        }
        w
    }
    /// Output and input scalings of the N4SID identification (separable, unlike
    /// [`Self::weights`]): inputs `kr[j]`, Kr rows `kr[o']`, potential rows the largest
    /// `scale[j] / kr[j]` of their group.
    fn ident_scales(&self) -> (Vec<f64>, Vec<f64>) {
        let Some(s) = &self.inputs else {
            return (self.output_scales(), vec![1.0]);
        };
        let grp = |v: &[f64]| v.iter().zip(&s.kr).map(|(a, b)| a / b).fold(0.0, f64::max);
        let mut o = vec![grp(&s.free_surface); self.n_fs()];
        o.extend(std::iter::repeat_n(grp(&s.far_field), self.n_ff()));
        o.extend_from_slice(&s.kr);
        (o, s.kr.clone())
    }
}

/// Augmented frequency response of one pose: per frequency the potentials at all sensors of
/// [`PoseResponse::points`] (pitch radiation problem, per unit pitch velocity) and Kr.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseResponse {
    pub pitch: f64,
    pub omegas: Vec<f64>,
    pub points: Vec<[f64; 2]>,
    /// `potentials[k][j]`: sensor j at frequency k.
    pub potentials: Vec<Vec<C64>>,
    /// Kr(iω_k) = μ55 + iω(λ55 − λ∞).
    pub kr: Vec<C64>,
    pub lambda_inf: f64,
}

impl PoseResponse {
    /// `K(iω_k)` with the outputs of `layout` (φ1, φ2, Fr), one vector per frequency.
    pub fn augmented(&self, layout: &SensorLayout) -> Result<Vec<Vec<C64>>> {
        let q = self.omegas.len();
        if self.kr.len() != q
            || self.potentials.len() != q
            || self.potentials.iter().any(|v| v.len() != self.points.len())
        {
            return Err(LpvError::Dimension(format!(
                "pose response at {} deg: {q} frequencies, {} Kr values, {} potential rows for {} sensors",
                self.pitch.to_degrees(),
                self.kr.len(),
                self.potentials.len(),
                self.points.len()
            )));
        }
        let idx: Vec<usize> = layout
            .points()
            .iter()
            .map(|p| {
                self.points
                    .iter()
                    .position(|q| (q[0] - p[0]).abs() < 1e-12 && (q[1] - p[1]).abs() < 1e-12)
                    .ok_or_else(|| {
                        LpvError::InvalidInput(format!(
                            "sensor ({}, {}) was not evaluated by the BEM",
                            p[0], p[1]
                        ))
                    })
            })
            .collect::<Result<_>>()?;
        Ok((0..self.omegas.len())
            .map(|k| {
                let mut v: Vec<C64> = idx.iter().map(|&j| self.potentials[k][j]).collect();
                v.push(self.kr[k]);
                v
            })
            .collect())
    }
}

/// The union of the sensors of `layouts`, each point once.
pub fn union_points(layouts: &[SensorLayout]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    for l in layouts {
        for p in l.points() {
            if !out.iter().any(|q| q[0] == p[0] && q[1] == p[1]) {
                out.push(p);
            }
        }
    }
    out
}

/// BEM at every pitch (rad, rayon over poses) with potential sensors at `points`.
pub fn pose_responses(
    spec: &CylinderSpec,
    settings: &LocalSettings,
    pitches: &[f64],
    points: &[[f64; 2]],
) -> Result<Vec<PoseResponse>> {
    crate::local::pitch_radiation(spec, settings, pitches, points)?
        .into_iter()
        .map(|p| {
            let kr = p.radiation_response(&settings.omegas);
            let (pitch, lambda_inf, r) = (p.pitch, p.lambda_inf, p.result);
            Ok(PoseResponse {
                pitch,
                omegas: settings.omegas.clone(),
                points: points.to_vec(),
                potentials: r
                    .sensors
                    .iter()
                    .map(|per_freq| per_freq.iter().map(|v| v[2]).collect())
                    .collect(),
                kr,
                lambda_inf,
            })
        })
        .collect()
}

/// A model in the physical basis: A (n×n, first block row [0 I 0] implied by the layout), B
/// (n×m row-major, first n_fs rows 0), C3 (the Fr rows, m×n row-major) and the far-field
/// feedthrough D_Γ (n_ff×m row-major); m = 1 input for the pitching section.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicalModel {
    pub a: Mat<f64>,
    pub b: Vec<f64>,
    pub c3: Vec<f64>,
    pub d_ff: Vec<f64>,
}

impl PhysicalModel {
    /// Number of free parameters for `layout`.
    fn n_params(layout: &SensorLayout) -> usize {
        let (n, f, m) = (layout.n_states(), layout.n_fs(), layout.n_inputs());
        (n - f) * n + (n - f) * m + m * n + layout.n_ff() * m
    }
    fn pack(&self, layout: &SensorLayout) -> Vec<f64> {
        let (n, f, m) = (layout.n_states(), layout.n_fs(), layout.n_inputs());
        let mut p = Vec::with_capacity(Self::n_params(layout));
        for i in f..n {
            for j in 0..n {
                p.push(self.a[(i, j)]);
            }
        }
        p.extend_from_slice(&self.b[f * m..]);
        p.extend_from_slice(&self.c3);
        p.extend_from_slice(&self.d_ff);
        p
    }
    fn unpack(layout: &SensorLayout, p: &[f64]) -> Self {
        let (n, f, g, m) = (
            layout.n_states(),
            layout.n_fs(),
            layout.n_ff(),
            layout.n_inputs(),
        );
        let mut a = Mat::<f64>::zeros(n, n);
        for i in 0..f {
            a[(i, f + i)] = 1.0;
        }
        let mut k = 0;
        for i in f..n {
            for j in 0..n {
                a[(i, j)] = p[k];
                k += 1;
            }
        }
        let mut b = vec![0.0; n * m];
        b[f * m..].copy_from_slice(&p[k..k + (n - f) * m]);
        k += (n - f) * m;
        let c3 = p[k..k + m * n].to_vec();
        k += m * n;
        let d_ff = p[k..k + g * m].to_vec();
        Self { a, b, c3, d_ff }
    }
    /// The full output matrix C_p of Eq. 4.34 (rows φ1, φ2, Fr).
    pub fn c_full(&self, layout: &SensorLayout) -> Mat<f64> {
        let (n, f, g, m) = (
            layout.n_states(),
            layout.n_fs(),
            layout.n_ff(),
            layout.n_inputs(),
        );
        let mut c = Mat::<f64>::zeros(f + g + m, n);
        for i in 0..f {
            c[(i, i)] = 1.0;
        }
        for j in 0..g {
            c[(f + j, 2 * f + j)] = 1.0;
        }
        for r in 0..m {
            for j in 0..n {
                c[(f + g + r, j)] = self.c3[r * n + j];
            }
        }
        c
    }
    /// `C_p (iωI − A_p)⁻¹ B_p + D` for the outputs (φ1, φ2, Fr), row-major `l x m`.
    pub fn response(&self, layout: &SensorLayout, omega: f64) -> Result<Vec<C64>> {
        let (r, x) = resolvent(&self.a, &self.b, layout.n_inputs(), omega)?;
        Ok(outputs(self, layout, &r, &x))
    }
    /// The model as a state space (outputs φ1, φ2, Fr; D = D_Γ on the far-field rows).
    pub fn state_space(&self, layout: &SensorLayout) -> Result<StateSpace> {
        let (n, f, g, m) = (
            layout.n_states(),
            layout.n_fs(),
            layout.n_ff(),
            layout.n_inputs(),
        );
        let d = Mat::from_fn(f + g + m, m, |i, j| {
            if i >= f && i < f + g {
                self.d_ff[(i - f) * m + j]
            } else {
                0.0
            }
        });
        StateSpace::new(
            self.a.clone(),
            Mat::from_fn(n, m, |i, j| self.b[i * m + j]),
            self.c_full(layout),
            d,
        )
        .map_err(|e| LpvError::Numerical(format!("physical model: {e}")))
    }
    /// Largest real part of the poles.
    pub fn spectral_abscissa(&self) -> Result<f64> {
        spectral_abscissa(&self.a)
    }
}

fn spectral_abscissa(a: &Mat<f64>) -> Result<f64> {
    let ev = a
        .eigenvalues()
        .map_err(|e| LpvError::Numerical(format!("eigenvalues of A: {e:?}")))?;
    Ok(ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
}

/// `R = (iωI − A)⁻¹` and `X = R B` (n×m row-major).
fn resolvent(a: &Mat<f64>, b: &[f64], m: usize, omega: f64) -> Result<(Mat<C64>, Vec<C64>)> {
    let n = a.nrows();
    let mat = Mat::<C64>::from_fn(n, n, |i, j| {
        let d = if i == j {
            C64::new(0.0, omega)
        } else {
            C64::new(0.0, 0.0)
        };
        d - C64::new(a[(i, j)], 0.0)
    });
    let r = mat
        .partial_piv_lu()
        .solve(Mat::<C64>::identity(n, n).as_ref());
    if r.col_iter()
        .flat_map(|c| c.iter().copied().collect::<Vec<_>>())
        .any(|z| !z.is_finite())
    {
        return Err(LpvError::Numerical(format!(
            "iωI − A singular at ω = {omega}"
        )));
    }
    let x = (0..n * m)
        .map(|e| {
            let (i, c) = (e / m, e % m);
            (0..n).map(|j| r[(i, j)] * b[j * m + c]).sum()
        })
        .collect();
    Ok((r, x))
}

/// Outputs `(φ1, φ2, Fr)` (row-major `l x m`) from `X = R B`.
fn outputs(md: &PhysicalModel, layout: &SensorLayout, _r: &Mat<C64>, x: &[C64]) -> Vec<C64> {
    let (f, g, m, n) = (
        layout.n_fs(),
        layout.n_ff(),
        layout.n_inputs(),
        layout.n_states(),
    );
    let mut y = Vec::with_capacity((f + g + m) * m);
    for i in 0..f {
        for c in 0..m {
            y.push(x[i * m + c]);
        }
    }
    for j in 0..g {
        for c in 0..m {
            y.push(x[(2 * f + j) * m + c] + md.d_ff[j * m + c]);
        }
    }
    for r in 0..m {
        for c in 0..m {
            y.push((0..n).map(|q| x[q * m + c] * md.c3[r * n + q]).sum());
        }
    }
    y
}

/// Weighted residuals `w_oj (K_oj − G_oj)` (real and imaginary parts) and their Jacobian with
/// respect to the packed parameters (rows: frequency, output, input, re/im).
fn residual_jacobian(
    layout: &SensorLayout,
    omegas: &[f64],
    data: &[Vec<C64>],
    p: &[f64],
    with_jacobian: bool,
) -> Result<(Vec<f64>, Mat<f64>)> {
    let model = PhysicalModel::unpack(layout, p);
    let (n, f, g, m) = (
        layout.n_states(),
        layout.n_fs(),
        layout.n_ff(),
        layout.n_inputs(),
    );
    let l = f + g + m;
    let scales = layout.weights();
    let np = p.len();
    let rows = 2 * l * m * omegas.len();
    let mut res = vec![0.0; rows];
    let mut jac = if with_jacobian {
        Mat::<f64>::zeros(rows, np)
    } else {
        Mat::<f64>::zeros(0, 0)
    };
    for (k, &w) in omegas.iter().enumerate() {
        let (r, x) = resolvent(&model.a, &model.b, m, w)?;
        let y = outputs(&model, layout, &r, &x);
        for e in 0..l * m {
            let v = (data[k][e] - y[e]) * scales[e];
            res[2 * (k * l * m + e)] = v.re;
            res[2 * (k * l * m + e) + 1] = v.im;
        }
        if !with_jacobian {
            continue;
        }
        // Row o of C_p R (1×n) for every output.
        let cr: Vec<Vec<C64>> = (0..l)
            .map(|o| {
                if o < f {
                    (0..n).map(|j| r[(o, j)]).collect()
                } else if o < f + g {
                    (0..n).map(|j| r[(2 * f + o - f, j)]).collect()
                } else {
                    let c3 = &model.c3[(o - f - g) * n..(o - f - g + 1) * n];
                    (0..n)
                        .map(|j| (0..n).map(|q| r[(q, j)] * c3[q]).sum())
                        .collect()
                }
            })
            .collect();
        for o in 0..l {
            for c in 0..m {
                let s = scales[o * m + c];
                let base = 2 * (k * l * m + o * m + c);
                let mut col = 0;
                // dG/dA_ij = (C R)_i (R B)_j; residual = K − G, so the Jacobian is −dG.
                for i in f..n {
                    for j in 0..n {
                        let d = -cr[o][i] * x[j * m + c] * s;
                        jac[(base, col)] = d.re;
                        jac[(base + 1, col)] = d.im;
                        col += 1;
                    }
                }
                for i in f..n {
                    for cc in 0..m {
                        if cc == c {
                            let d = -cr[o][i] * s;
                            jac[(base, col)] = d.re;
                            jac[(base + 1, col)] = d.im;
                        }
                        col += 1;
                    }
                }
                for rr in 0..m {
                    for j in 0..n {
                        if o == f + g + rr {
                            let d = -x[j * m + c] * s;
                            jac[(base, col)] = d.re;
                            jac[(base + 1, col)] = d.im;
                        }
                        col += 1;
                    }
                }
                for j in 0..g {
                    for cc in 0..m {
                        if o == f + j && cc == c {
                            jac[(base, col)] = -s;
                        }
                        col += 1;
                    }
                }
            }
        }
    }
    Ok((res, jac))
}

/// Settings of the per-pose fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    pub max_iterations: usize,
    /// Every accepted model has all poles with real part <= −stability_margin (rad/s).
    pub stability_margin: f64,
    /// Initial trust radius, relative to the scaled parameter norm.
    pub initial_radius: f64,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub tolerance: f64,
    /// Weight β of the smoothness penalty `β ‖S0 (p − p_init)‖²` added to the cost, with S0
    /// the column norms of the initial Jacobian (so β is relative to the data curvature): it
    /// pins the directions the data barely determine (near θ = 0 the symmetric sums of the
    /// sensor potentials are almost uncontrollable) to the neighbour's values, so that A(θ)
    /// varies smoothly between grid nodes. 0 gives Eq. 4.40 as written.
    pub smoothness: f64,
    /// After a rejected step the radius becomes a quarter of the smaller of the radius and
    /// the step length (the usual trust-region update). `false` (the pitching section's
    /// builds): a quarter of the radius, which can stay far above the step when the
    /// Gauss-Newton step is inside the region, so that all retries repeat the same step.
    #[serde(default)]
    pub shrink_to_step: bool,
    /// Add to the convex step the linearised pole constraints
    /// `Re λ_k + Re(∂λ_k/∂p · δ) <= −1.5 margin` for every pole with
    /// `Re λ_k > −pole_band` (`∂λ_k/∂A_ij = w_ki v_jk`, left and right eigenvectors), so a
    /// pole at the margin is held there to first order while the other parameters move;
    /// 0 (default): no constraint, unstable steps are only rejected.
    #[serde(default)]
    pub pole_band: f64,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            max_iterations: 60,
            stability_margin: 1e-2,
            initial_radius: 0.05,
            tolerance: 1e-7,
            smoothness: 1e-3,
            shrink_to_step: false,
            pole_band: 0.0,
        }
    }
}

/// Outcome of one pose fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseFit {
    pub pitch: f64,
    /// Relative error of Kr: sqrt(Σ|Kr − G_Fr|² / Σ|Kr|²).
    pub kr_error: f64,
    /// Same for the free-surface potentials and the far-field potentials (all sensors).
    pub free_surface_error: f64,
    pub far_field_error: f64,
    /// Largest real part of the poles (rad/s).
    pub spectral_abscissa: f64,
    pub iterations: usize,
    /// Steps rejected because they made A unstable.
    pub rejected_unstable: usize,
    /// Whether the node is in the kept (interpolated) range.
    pub kept: bool,
}

/// Relative errors (Kr, free surface, far field) of `model` against `data`. With several
/// inputs each entry is weighted by [`SensorLayout::weights`] (Kr: the error of `S Kr S`).
pub fn fit_errors(
    layout: &SensorLayout,
    model: &PhysicalModel,
    omegas: &[f64],
    data: &[Vec<C64>],
) -> Result<[f64; 3]> {
    let (f, g, m) = (layout.n_fs(), layout.n_ff(), layout.n_inputs());
    let w = layout.inputs.as_ref().map(|_| layout.weights());
    let mut acc = [[0.0f64; 2]; 3];
    for (k, &om) in omegas.iter().enumerate() {
        let y = model.response(layout, om)?;
        for e in 0..(f + g + m) * m {
            let o = e / m;
            let grp = if o < f {
                1
            } else if o < f + g {
                2
            } else {
                0
            };
            let s2 = w.as_ref().map_or(1.0, |w| w[e] * w[e]);
            acc[grp][0] += (data[k][e] - y[e]).norm_sqr() * s2;
            acc[grp][1] += data[k][e].norm_sqr() * s2;
        }
    }
    Ok(acc.map(|a| (a[0] / a[1].max(1e-300)).sqrt()))
}

/// Trust-region step: `min ‖J δ + r‖²` subject to `‖δ‖ <= radius` (J already column-scaled),
/// a second-order-cone program solved by clarabel.
fn trust_region_step(
    j: &Mat<f64>,
    r: &[f64],
    radius: f64,
    linear: &[(Vec<f64>, f64)],
) -> Result<Vec<f64>> {
    let np = j.ncols();
    let jtj = j.transpose() * j;
    let jtr: Vec<f64> = (0..np)
        .map(|c| (0..j.nrows()).map(|i| j[(i, c)] * r[i]).sum())
        .collect();
    // The objective is normalised by ‖r‖² so that the solver tolerances are relative.
    let norm = r.iter().map(|v| v * v).sum::<f64>().max(1e-300);
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for c in 0..np {
        for rr in 0..=c {
            let mut v = 2.0 * jtj[(rr, c)] / norm;
            if rr == c {
                v += 1e-12;
            }
            if v != 0.0 || rr == c {
                pi.push(rr);
                pj.push(c);
                pv.push(v);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(np, np, pi, pj, pv);
    let q: Vec<f64> = jtr.iter().map(|v| 2.0 * v / norm).collect();
    // s = b − A δ: first the linear constraints g·δ <= h (nonnegative cone), then
    // [radius; δ] in the second-order cone.
    let nl = linear.len();
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    for (row, (g, _)) in linear.iter().enumerate() {
        for (c, v) in g.iter().enumerate() {
            if *v != 0.0 {
                ai.push(row);
                aj.push(c);
                av.push(*v);
            }
        }
    }
    ai.extend((1..=np).map(|i| i + nl));
    aj.extend(0..np);
    av.extend(std::iter::repeat_n(-1.0, np));
    let a = CscMatrix::new_from_triplets(nl + np + 1, np, ai, aj, av);
    let mut b: Vec<f64> = linear.iter().map(|l| l.1).collect();
    b.extend(std::iter::repeat_n(0.0, np + 1));
    b[nl] = radius;
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if nl > 0 {
        cones.push(clarabel::solver::NonnegativeConeT(nl));
    }
    cones.push(SecondOrderConeT(np + 1));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(100)
        .presolve_enable(false)
        .build()
        .map_err(|e| LpvError::Numerical(format!("clarabel settings: {e:?}")))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| LpvError::Numerical(format!("clarabel setup: {e:?}")))?;
    solver.solve();
    match solver.solution.status {
        // An inexact step is still a candidate: the caller accepts it only if the true cost
        // falls and the model stays stable. It is pulled back into the ball.
        SolverStatus::Solved
        | SolverStatus::AlmostSolved
        | SolverStatus::InsufficientProgress
        | SolverStatus::MaxIterations
            if solver.solution.x.iter().all(|v| v.is_finite()) =>
        {
            let mut x = solver.solution.x.clone();
            let len = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            if len > radius {
                x.iter_mut().for_each(|v| *v *= radius / len);
            }
            Ok(x)
        }
        s => Err(LpvError::Numerical(format!(
            "trust-region subproblem not solved: {s:?}"
        ))),
    }
}

/// Eq. 4.40 at one pose in the physical coordinates, from `init` (which must be stable).
/// Returns the fitted model, its errors and iteration counts.
pub fn fit_pose(
    layout: &SensorLayout,
    omegas: &[f64],
    data: &[Vec<C64>],
    init: &PhysicalModel,
    settings: &FitSettings,
) -> Result<(PhysicalModel, PoseFit)> {
    let lm = layout.n_outputs() * layout.n_inputs();
    if data.len() != omegas.len() || data.iter().any(|d| d.len() != lm) {
        return Err(LpvError::Dimension(format!(
            "{} frequencies, {} samples of {lm} outputs x inputs expected",
            omegas.len(),
            data.len(),
        )));
    }
    let margin = settings.stability_margin;
    let sa0 = init.spectral_abscissa()?;
    if !(sa0 < -margin) {
        return Err(LpvError::Numerical(format!(
            "initial model has a pole with real part {sa0:.3e} >= −{margin}"
        )));
    }
    let anchor = init.pack(layout);
    let mut p = anchor.clone();
    let (r0, j0) = residual_jacobian(layout, omegas, data, &p, true)?;
    let s0: Vec<f64> = {
        let c: Vec<f64> = (0..p.len())
            .map(|k| {
                (0..j0.nrows())
                    .map(|i| j0[(i, k)].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        let cmax = c.iter().copied().fold(0.0, f64::max);
        c.iter().map(|v| v.max(1e-6 * cmax).max(1e-300)).collect()
    };
    let beta = settings.smoothness.max(0.0).sqrt();
    let rows = j0.nrows();
    // Data residuals followed by the smoothness residuals √β S0 (p − p_init).
    let augment = |r: Vec<f64>, j: Option<Mat<f64>>, p: &[f64]| {
        let mut ra = r;
        ra.extend(
            p.iter()
                .zip(&anchor)
                .zip(&s0)
                .map(|((a, b), s)| beta * s * (a - b)),
        );
        let ja = j.map(|j| {
            Mat::<f64>::from_fn(rows + p.len(), p.len(), |i, k| {
                if i < rows {
                    j[(i, k)]
                } else if i - rows == k {
                    beta * s0[k]
                } else {
                    0.0
                }
            })
        });
        (ra, ja)
    };
    let (r_a, j_a) = augment(r0, Some(j0), &p);
    let (mut r, mut jac) = (r_a, j_a.unwrap_or_else(|| Mat::zeros(0, 0)));
    let mut cost: f64 = r.iter().map(|v| v * v).sum();
    let mut radius = f64::NAN;
    let (mut iterations, mut rejected_unstable) = (0, 0);
    for _ in 0..settings.max_iterations {
        iterations += 1;
        // Column scaling S = sqrt(diag JᵀJ), floored so insensitive parameters stay bounded.
        let np = p.len();
        let mut s: Vec<f64> = (0..np)
            .map(|c| {
                (0..jac.nrows())
                    .map(|i| jac[(i, c)].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        let smax = s.iter().copied().fold(0.0, f64::max);
        for v in &mut s {
            *v = v.max(1e-6 * smax).max(1e-300);
        }
        if radius.is_nan() {
            let pn: f64 = p
                .iter()
                .zip(&s)
                .map(|(a, b)| (a * b).powi(2))
                .sum::<f64>()
                .sqrt();
            radius = if settings.shrink_to_step {
                // ‖J δ‖ ≈ ‖δ‖ in the scaled variables: no useful step is longer than ‖r‖.
                settings.initial_radius * cost.sqrt()
            } else {
                settings.initial_radius * pn.max(cost.sqrt())
            };
        }
        let js = Mat::<f64>::from_fn(jac.nrows(), np, |i, c| jac[(i, c)] / s[c]);
        let linear = if settings.pole_band > 0.0 {
            pole_constraints(layout, &p, &s, margin, settings.pole_band)?
        } else {
            Vec::new()
        };
        let mut accepted = false;
        for _ in 0..12 {
            let step = trust_region_step(&js, &r, radius, &linear)?;
            let pred_r: Vec<f64> = (0..js.nrows())
                .map(|i| r[i] + (0..np).map(|c| js[(i, c)] * step[c]).sum::<f64>())
                .collect();
            let predicted = cost - pred_r.iter().map(|v| v * v).sum::<f64>();
            let step_norm = step.iter().map(|v| v * v).sum::<f64>().sqrt();
            let trial: Vec<f64> = p
                .iter()
                .zip(&step)
                .zip(&s)
                .map(|((a, d), sc)| a + d / sc)
                .collect();
            let stable = PhysicalModel::unpack(layout, &trial)
                .spectral_abscissa()
                .map(|x| x < -margin)
                .unwrap_or(false);
            if !stable {
                rejected_unstable += 1;
                if settings.shrink_to_step {
                    radius = radius.min(step_norm);
                }
                radius *= 0.25;
                continue;
            }
            let (r_new, _) = residual_jacobian(layout, omegas, data, &trial, false)?;
            let (r_new, _) = augment(r_new, None, &trial);
            let cost_new: f64 = r_new.iter().map(|v| v * v).sum();
            let rho = (cost - cost_new) / predicted.max(1e-300);
            if rho > 1e-4 && cost_new < cost {
                let improvement = (cost - cost_new) / cost;
                p = trial;
                let (r2, j2) = residual_jacobian(layout, omegas, data, &p, true)?;
                let (r2, j2) = augment(r2, Some(j2), &p);
                r = r2;
                jac = j2.unwrap_or_else(|| Mat::zeros(0, 0));
                cost = cost_new;
                if settings.shrink_to_step {
                    // The radius follows the accepted step, so the region stays active
                    // (damping the ill-conditioned subproblem) instead of growing unbounded.
                    radius = radius.min(step_norm)
                        * if rho > 0.75 {
                            2.0
                        } else if rho < 0.25 {
                            0.5
                        } else {
                            1.0
                        };
                } else if rho > 0.75 && step_norm > 0.9 * radius {
                    radius *= 2.0;
                } else if rho < 0.25 {
                    radius *= 0.5;
                }
                accepted = true;
                if improvement < settings.tolerance {
                    return finish(layout, omegas, data, p, iterations, rejected_unstable);
                }
                break;
            }
            if settings.shrink_to_step {
                radius = radius.min(step_norm);
            }
            radius *= 0.25;
        }
        if !accepted {
            break;
        }
    }
    finish(layout, omegas, data, p, iterations, rejected_unstable)
}

/// The linearised pole constraints of [`FitSettings::pole_band`] in the scaled step
/// variables `δ_s = S δ`: rows `(g, h)` meaning `g · δ_s <= h`.
fn pole_constraints(
    layout: &SensorLayout,
    p: &[f64],
    s: &[f64],
    margin: f64,
    band: f64,
) -> Result<Vec<(Vec<f64>, f64)>> {
    let model = PhysicalModel::unpack(layout, p);
    let (n, f) = (layout.n_states(), layout.n_fs());
    let e = model
        .a
        .eigen()
        .map_err(|e| LpvError::Numerical(format!("eigen decomposition: {e:?}")))?;
    let v = Mat::<C64>::from_fn(n, n, |i, j| e.U()[(i, j)]);
    let w = v
        .partial_piv_lu()
        .solve(Mat::<C64>::identity(n, n).as_ref());
    let mut out = Vec::new();
    for k in 0..n {
        let lam = e.S().column_vector()[k];
        // One row per real pole or complex pair (the conjugate has the same real part).
        if lam.re <= -band || lam.im < 0.0 || !w[(k, 0)].is_finite() {
            continue;
        }
        let mut g = vec![0.0; p.len()];
        for i in f..n {
            for j in 0..n {
                g[(i - f) * n + j] = (w[(k, i)] * v[(j, k)]).re / s[(i - f) * n + j];
            }
        }
        // To first order the pole goes to at most −1.5 margin (left of it, if it is right
        // of it now), so the second-order change does not cross −margin.
        let h = -1.5 * margin - lam.re;
        // Rows normalised to unit length (the solver's tolerances are absolute).
        let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        if gn > 0.0 && gn.is_finite() {
            out.push((g.iter().map(|x| x / gn).collect(), h / gn));
        }
    }
    Ok(out)
}

fn finish(
    layout: &SensorLayout,
    omegas: &[f64],
    data: &[Vec<C64>],
    p: Vec<f64>,
    iterations: usize,
    rejected_unstable: usize,
) -> Result<(PhysicalModel, PoseFit)> {
    let model = PhysicalModel::unpack(layout, &p);
    let [kr, fs, ff] = fit_errors(layout, &model, omegas, data)?;
    let sa = model.spectral_abscissa()?;
    Ok((
        model,
        PoseFit {
            pitch: f64::NAN,
            kr_error: kr,
            free_surface_error: fs,
            far_field_error: ff,
            spectral_abscissa: sa,
            iterations,
            rejected_unstable,
            kept: false,
        },
    ))
}

/// The reference identification at θ_ref: N4SID model `[Â, B̂, Ĉ, D̂]` of the scaled augmented
/// response, the transformation `T = [C1; C1 Â; C2]` (Eq. 4.38) and the physical model
/// `T Â T⁻¹` with the structure of Eq. 4.34 imposed (`B1 = 0`, Eq. 4.39).
pub struct Reference {
    pub identified: StateSpace,
    pub t: Mat<f64>,
    pub physical: PhysicalModel,
    /// ‖C1 B̂‖ / ‖B̂‖ before it was set to zero.
    pub c1b_ratio: f64,
    /// 2-norm condition number of T.
    pub t_condition: f64,
}

/// See [`Reference`].
pub fn reference_model(
    layout: &SensorLayout,
    omegas: &[f64],
    data: &[Vec<C64>],
) -> Result<Reference> {
    reference_model_with_decay(layout, omegas, data, None)
}

/// [`reference_model`]; if `min_decay` is given and the identified `Â` has a pole with real
/// part above `−min_decay`, `Â` is replaced by `Â − (abscissa + min_decay) I` (every pole
/// moved left by the same amount) before T is formed, so that the per-pose fit starts from a
/// stable model. The platform section needs this: its heave potentials grow like `1/(iω)` at
/// low frequency (the volume flux of a heaving body carried away by a long wave), which
/// N4SID identifies as a pole at the origin.
pub fn reference_model_with_decay(
    layout: &SensorLayout,
    omegas: &[f64],
    data: &[Vec<C64>],
    min_decay: Option<f64>,
) -> Result<Reference> {
    layout.validate()?;
    let (n, f, g, mi) = (
        layout.n_states(),
        layout.n_fs(),
        layout.n_ff(),
        layout.n_inputs(),
    );
    let l = layout.n_outputs();
    if data.len() != omegas.len() || data.iter().any(|d| d.len() != l * mi) {
        return Err(LpvError::Dimension(format!(
            "{} frequencies, {} samples of {l} x {mi} outputs x inputs expected",
            omegas.len(),
            data.len()
        )));
    }
    let (scales, in_scales) = layout.ident_scales();
    let k: Vec<Mat<C64>> = data
        .iter()
        .map(|d| Mat::from_fn(l, mi, |i, j| d[i * mi + j] * scales[i] * in_scales[j]))
        .collect();
    let resp = FrequencyResponse::new(omegas.to_vec(), k).map_err(|e| LpvError::Ident {
        pitch_deg: layout.theta_ref.to_degrees(),
        source: e,
    })?;
    let mut opts = N4sidOptions::with_order(n);
    opts.estimate_d = true;
    let id = n4sid(&resp, &opts).map_err(|e| LpvError::Ident {
        pitch_deg: layout.theta_ref.to_degrees(),
        source: e,
    })?;
    let inv: Vec<f64> = scales.iter().map(|s| 1.0 / s).collect();
    let inv_in: Vec<f64> = in_scales.iter().map(|s| 1.0 / s).collect();
    let m = id
        .model
        .unscaled(&inv, &inv_in)
        .map_err(|e| LpvError::Ident {
            pitch_deg: layout.theta_ref.to_degrees(),
            source: e,
        })?;
    let mut m = m;
    if let Some(d) = min_decay {
        let sa = spectral_abscissa(&m.a)?;
        if sa > -d {
            for i in 0..n {
                m.a[(i, i)] -= sa + d;
            }
        }
    }
    // T = [C1; C1 A; C2] (Eq. 4.38).
    let c1a = m.c.as_ref().subrows(0, f) * &m.a;
    let t = Mat::<f64>::from_fn(n, n, |i, j| {
        if i < f {
            m.c[(i, j)]
        } else if i < 2 * f {
            c1a[(i - f, j)]
        } else {
            m.c[(f + i - 2 * f, j)]
        }
    });
    let sv = t
        .singular_values()
        .map_err(|e| LpvError::Numerical(format!("SVD of T: {e:?}")))?;
    let t_condition = sv[0] / sv[n - 1];
    if !(t_condition < 1e12) {
        return Err(LpvError::Numerical(format!(
            "T = [C1; C1 A; C2] is singular (condition {t_condition:.2e}); choose θ_ref != 0"
        )));
    }
    let t_inv = t
        .partial_piv_lu()
        .solve(Mat::<f64>::identity(n, n).as_ref());
    let ap = &t * &m.a * &t_inv;
    let bp = &t * &m.b;
    let cp = &m.c * &t_inv;
    let bnorm = (0..n * mi)
        .map(|e| m.b[(e / mi, e % mi)].powi(2))
        .sum::<f64>()
        .sqrt();
    let c1b = (0..f * mi)
        .map(|e| bp[(e / mi, e % mi)].powi(2))
        .sum::<f64>()
        .sqrt();
    let mut physical = PhysicalModel {
        a: ap,
        b: (0..n * mi).map(|e| bp[(e / mi, e % mi)]).collect(),
        c3: (0..mi * n).map(|e| cp[(f + g + e / n, e % n)]).collect(),
        d_ff: (0..g * mi).map(|e| m.d[(f + e / mi, e % mi)]).collect(),
    };
    // Impose the structure exactly (it holds up to round-off, except B1).
    for i in 0..f {
        for j in 0..n {
            physical.a[(i, j)] = if j == f + i { 1.0 } else { 0.0 };
        }
        for c in 0..mi {
            physical.b[i * mi + c] = 0.0;
        }
    }
    Ok(Reference {
        identified: m,
        t,
        physical,
        c1b_ratio: c1b / bnorm.max(1e-300),
        t_condition,
    })
}

/// The gray-box models of one sensor layout over the pitch grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicalFamily {
    pub layout: SensorLayout,
    /// T (row-major), common to every pose: x_p = T x.
    pub t: Vec<Vec<f64>>,
    pub t_condition: f64,
    /// ‖C1 B̂‖/‖B̂‖ of the reference identification (set to 0 by Eq. 4.39).
    pub reference_c1b_ratio: f64,
    /// Kept (interpolated) nodes, rad, increasing, containing θ_ref.
    pub pitches: Vec<f64>,
    /// `[A_opt, B_opt, C_opt]` at the kept nodes, C_opt the Fr row of `C_p T`.
    pub optimised: Vec<MatrixTriple>,
    /// Far-field feedthrough D_Γ at the kept nodes (not used in the simulation).
    pub far_field_feedthrough: Vec<Vec<f64>>,
    /// Fit report of every fitted node (kept or not).
    pub fits: Vec<PoseFit>,
    /// Wall time of the reference identification and the fits (s), BEM excluded.
    pub fit_seconds: f64,
    /// The settings the family was built with.
    #[serde(default)]
    pub settings: Option<FamilySettings>,
}

impl PhysicalFamily {
    pub fn n_states(&self) -> usize {
        self.layout.n_states()
    }
    pub fn t_matrix(&self) -> Mat<f64> {
        let n = self.t.len();
        Mat::from_fn(n, n, |i, j| self.t[i][j])
    }
    /// Physical form `T A_opt T⁻¹, T B_opt, C_opt T⁻¹` of the kept node `i` (Fr row of C only).
    pub fn physical_at(&self, i: usize) -> Result<MatrixTriple> {
        if i >= self.optimised.len() || i >= self.pitches.len() {
            return Err(LpvError::InvalidInput(format!(
                "node {i} of a family with {} kept nodes",
                self.optimised.len()
            )));
        }
        let m = self.optimised[i].to_model()?;
        let t = self.t_matrix();
        let n = t.nrows();
        let t_inv = t
            .partial_piv_lu()
            .solve(Mat::<f64>::identity(n, n).as_ref());
        let p = m.transformed(&t_inv).map_err(|e| LpvError::Ident {
            pitch_deg: self.pitches[i].to_degrees(),
            source: e,
        })?;
        Ok(MatrixTriple::from_model(&p))
    }
}

/// How the family is built and which nodes are kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FamilySettings {
    pub fit: FitSettings,
    /// A node is an outlier when its Kr error exceeds this.
    pub max_kr_error: f64,
    /// Largest |θ| kept (rad).
    pub max_pitch: f64,
}

/// Reference model at the grid node nearest θ_ref, then the fits walking outward from it
/// (each node from its neighbour's solution), optimised forms, and the kept range: the
/// contiguous nodes around θ_ref with Kr error <= `max_kr_error` and |θ| <= `max_pitch`
/// (all fitted models are stable by construction).
///
/// `reference` is the response used for the N4SID identification at θ_ref, if it is not the
/// grid response there: N4SID needs `(l + 1) p <= 2 q` with a horizon `p > n` (l outputs, q
/// frequencies), so 12 and 16 states with 9 and 11 outputs need more than the 60 frequencies
/// of the grid (the pose must be the grid node nearest θ_ref).
pub fn build_family(
    layout: &SensorLayout,
    responses: &[PoseResponse],
    reference: Option<&PoseResponse>,
    settings: &FamilySettings,
) -> Result<PhysicalFamily> {
    let start = std::time::Instant::now();
    layout.validate()?;
    if layout.n_inputs() != 1 {
        return Err(LpvError::InvalidInput(
            "build_family is the one-input (pitch) family; see crate::barge_physical".into(),
        ));
    }
    if responses.len() < 2 || responses.windows(2).any(|w| !(w[1].pitch > w[0].pitch)) {
        return Err(LpvError::InvalidInput(
            "need at least two pose responses with increasing pitch".into(),
        ));
    }
    let iref = (0..responses.len())
        .min_by(|&a, &b| {
            (responses[a].pitch - layout.theta_ref)
                .abs()
                .total_cmp(&(responses[b].pitch - layout.theta_ref).abs())
        })
        .unwrap_or(0);
    let data: Vec<Vec<Vec<C64>>> = responses
        .iter()
        .map(|r| r.augmented(layout))
        .collect::<Result<_>>()?;
    let reference = match reference {
        Some(r) => {
            if (r.pitch - responses[iref].pitch).abs() > 1e-12 {
                return Err(LpvError::InvalidInput(format!(
                    "reference response at {} deg, the grid node nearest θ_ref is {} deg",
                    r.pitch.to_degrees(),
                    responses[iref].pitch.to_degrees()
                )));
            }
            reference_model(layout, &r.omegas, &r.augmented(layout)?)?
        }
        None => reference_model(layout, &responses[iref].omegas, &data[iref])?,
    };
    let mut models: Vec<Option<(PhysicalModel, PoseFit)>> = vec![None; responses.len()];
    let fit_at = |i: usize, init: &PhysicalModel| -> Result<(PhysicalModel, PoseFit)> {
        let (m, mut f) = fit_pose(layout, &responses[i].omegas, &data[i], init, &settings.fit)
            .map_err(|e| match e {
                LpvError::Numerical(s) => LpvError::Numerical(format!(
                    "pitch {:.2} deg: {s}",
                    responses[i].pitch.to_degrees()
                )),
                other => other,
            })?;
        f.pitch = responses[i].pitch;
        Ok((m, f))
    };
    // The reference pose starts from (and its penalty anchors to) the N4SID model in the
    // physical basis, as in Eq. 4.40 with the initial guess [Â_ref, B̂_ref, Ĉ3_ref].
    models[iref] = Some(fit_at(iref, &reference.physical)?);
    for dir in [1isize, -1] {
        let mut i = iref as isize + dir;
        while i >= 0 && (i as usize) < responses.len() {
            let prev = models[(i - dir) as usize].as_ref().map(|m| m.0.clone());
            if let Some(init) = prev {
                models[i as usize] = Some(fit_at(i as usize, &init)?);
            }
            i += dir;
        }
    }
    let good = |i: usize| {
        let f = &models[i].as_ref().map(|m| m.1.clone());
        f.as_ref().is_some_and(|f| {
            f.kr_error <= settings.max_kr_error
                && responses[i].pitch.abs() <= settings.max_pitch + 1e-12
        })
    };
    let (mut lo, mut hi) = (iref, iref);
    while lo > 0 && good(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < responses.len() && good(hi + 1) {
        hi += 1;
    }
    let t = reference.t.clone();
    let n = layout.n_states();
    let mut optimised = Vec::new();
    let mut feed = Vec::new();
    let mut fits = Vec::new();
    for (i, m) in models.into_iter().enumerate() {
        let Some((pm, mut f)) = m else { continue };
        f.kept = i >= lo && i <= hi;
        if f.kept {
            // [A_opt, B_opt, C_opt] = T⁻¹ (A_p, B_p, C_p) T.
            let ss = StateSpace::strictly_proper(
                pm.a.clone(),
                Mat::from_fn(n, 1, |r, _| pm.b[r]),
                Mat::from_fn(1, n, |_, c| pm.c3[c]),
            )
            .and_then(|s| s.transformed(&t))
            .map_err(|e| LpvError::Ident {
                pitch_deg: responses[i].pitch.to_degrees(),
                source: e,
            })?;
            optimised.push(MatrixTriple::from_model(&ss));
            feed.push(pm.d_ff.clone());
        }
        fits.push(f);
    }
    Ok(PhysicalFamily {
        layout: layout.clone(),
        t: (0..n)
            .map(|i| (0..n).map(|j| t[(i, j)]).collect())
            .collect(),
        t_condition: reference.t_condition,
        reference_c1b_ratio: reference.c1b_ratio,
        pitches: responses[lo..=hi].iter().map(|r| r.pitch).collect(),
        optimised,
        far_field_feedthrough: feed,
        fits,
        fit_seconds: start.elapsed().as_secs_f64(),
        settings: Some(settings.clone()),
    })
}

/// The gray-box families of a section (one per sensor layout), as stored next to
/// `models.json`; λ∞ and Fb come from the black-box grid models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicalModels {
    pub description: String,
    pub spec: CylinderSpec,
    pub settings: LocalSettings,
    pub families: Vec<PhysicalFamily>,
    /// Wall time of the BEM with potential sensors (s).
    pub bem_seconds: f64,
}

impl PhysicalModels {
    /// The family with `n` states.
    pub fn family(&self, n: usize) -> Result<&PhysicalFamily> {
        self.families
            .iter()
            .find(|f| f.n_states() == n)
            .ok_or_else(|| {
                LpvError::InvalidInput(format!(
                    "no gray-box model with {n} states (the file has {:?})",
                    self.families
                        .iter()
                        .map(|f| f.n_states())
                        .collect::<Vec<_>>()
                ))
            })
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        crate::models::save_json(self, path)
    }

    /// Reads and checks a file written by [`PhysicalModels::save`].
    pub fn load(path: &Path) -> Result<Self> {
        let bad = |message: String| LpvError::File {
            path: path.display().to_string(),
            message,
        };
        let m: Self = crate::models::load_json(path, "gray-box model")?;
        for f in &m.families {
            let n = f.n_states();
            if f.pitches.len() < 2
                || f.pitches.len() != f.optimised.len()
                || f.t.len() != n
                || f.t.iter().any(|r| r.len() != n)
                || f.optimised.iter().any(|o| o.b.len() != n)
            {
                return Err(bad(format!(
                    "{n}-state family: pitches, models and T do not fit together"
                )));
            }
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_layout() -> SensorLayout {
        SensorLayout {
            theta_ref: 0.0,
            free_surface: vec![-3.0, 3.0],
            far_field: vec![[-7.0, -2.0]],
            free_surface_scale: 1e3,
            far_field_scale: 1.67e3,
            inputs: None,
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let layout = small_layout();
        let np = PhysicalModel::n_params(&layout);
        // A stable model of the structure: parameters from a fixed pseudo-random sequence.
        let mut p: Vec<f64> = (0..np)
            .map(|k| ((k * 7919 % 97) as f64 / 97.0 - 0.5) * 0.4)
            .collect();
        let n = layout.n_states();
        let f = layout.n_fs();
        for i in f..n {
            p[(i - f) * n + i] = -1.5; // diagonal of the free rows
        }
        let omegas = [0.3, 1.1, 4.0];
        let data = vec![vec![C64::new(0.1, -0.2); layout.n_outputs()]; 3];
        let (r0, j) = residual_jacobian(&layout, &omegas, &data, &p, true).unwrap();
        let h = 1e-7;
        for k in 0..np {
            let mut q = p.clone();
            q[k] += h;
            let (r1, _) = residual_jacobian(&layout, &omegas, &data, &q, false).unwrap();
            for i in 0..r0.len() {
                let fd = (r1[i] - r0[i]) / h;
                assert!(
                    (fd - j[(i, k)]).abs() <= 1e-4 * (1.0 + fd.abs()),
                    "parameter {k}, residual {i}: {fd} vs {}",
                    j[(i, k)]
                );
            }
        }
    }

    #[test]
    fn packing_keeps_the_structure_of_eq_4_34() {
        let layout = small_layout();
        let np = PhysicalModel::n_params(&layout);
        let p: Vec<f64> = (0..np).map(|k| k as f64 + 1.0).collect();
        let m = PhysicalModel::unpack(&layout, &p);
        let (n, f) = (layout.n_states(), layout.n_fs());
        for i in 0..f {
            for j in 0..n {
                assert_eq!(m.a[(i, j)], if j == f + i { 1.0 } else { 0.0 });
            }
            assert_eq!(m.b[i], 0.0);
        }
        assert_eq!(m.pack(&layout), p);
        let c = m.c_full(&layout);
        assert_eq!(c[(0, 0)], 1.0);
        assert_eq!(c[(f, 2 * f)], 1.0);
        assert_eq!(c[(f + 1, 0)], m.c3[0]);
    }
}
