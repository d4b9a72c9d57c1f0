//! The gray-box LPV radiation model on the physical basis for the 3x3 (surge, heave, pitch)
//! platform section (thesis 4.4.1.3): the machinery of [`crate::physical`] with three inputs,
//! over the (ξ3, ξ5) pose grid of [`crate::barge`].
//!
//! * Sensors: `N1 = 4` free-surface sensors at x = ±24, ±28 m and `N2 = 8` far-field sensors at
//!   z = −50, −60, −70, −80 m on x = ±[`FAR_FIELD_X`] (the thesis: ±200 m, where its BEM
//!   domain ended; ours ends 5 m beyond the wetted body, |x| <= 25.7 m over the grid, so the
//!   far-field sensors sit in the eigenfunction-expansion region just outside it), so
//!   `n = 2 N1 + N2 = 16` states. The states are the total potentials
//!   `φ(x_s) = Σ_j φ_j(x_s) ξ̇_j` at the sensors (and the rates of the free-surface ones).
//! * Augmented response per pose: `(N1 + N2 + 3) x 3`, rows (φ1, φ2, Fr), columns the input
//!   velocities (ẋ, ż, θ̇); potentials of `fwt-bvp2d` per unit velocity,
//!   `Kr = μ + iω (λ − λ∞)` per unit length.
//! * Residual weights (thesis 4.4.1.3): Kr entry (i, j) by `s_i s_j` with `s = (1, 1, 0.1)`,
//!   free-surface potentials by (10⁴, 3.33·10³, 10³) and far-field potentials by
//!   (3.33·10⁴, 3.33·10³, 3.33·10³) per input DoF. The models themselves are stored in SI
//!   (the weights act on the residuals only, so no final rescaling by (1, 1, 10) is needed).
//! * Reference model at (ξ3, ξ5) = (0, 3 deg) by N4SID on a finer frequency list (the
//!   grid's 60 frequencies allow a horizon of only 7 < 16 for 15 outputs), `T` (Eq. 4.38),
//!   then per node the fit of Eq. 4.40 ([`crate::physical::fit_pose`]) with continuation:
//!   first along ξ5 at ξ3 = 0 outward from the reference, then along ξ3 from every
//!   ξ3 = 0 node (columns in parallel), each node starting from (and, with the smoothness
//!   penalty, anchored to) its neighbour's solution.
//! * Stored and interpolated (bilinearly) are the optimised forms
//!   `[A_opt, B_opt, C_opt] = T⁻¹ (A_p, B_p, C_p) T` over the kept rectangle of the grid
//!   ([`BargePhysicalModels`]); [`crate::platform::PoseCorrection::with_radiation`] uses them
//!   as the `lpv_physical` correction.

use crate::barge::{
    BargeSpec, Mimo, PoseGrid, PoseGridSettings, PoseSample, lambda_inf, pose_sample,
    radiation_response,
};
use crate::error::{LpvError, Result};
use crate::grid::Grid;
use crate::physical::{
    FitSettings, InputScales, PhysicalModel, SensorLayout, fit_pose, reference_model_with_decay,
};
use faer::Mat;
use fwt_bvp2d::geometry::Pose;
use fwt_bvp2d::sweep::{Method, solve_pose};
use fwt_ident::{C64, StateSpace};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Horizontal position (m) of the far-field sensors (±): at least 4.3 m beyond the largest BEM
/// truncation boundary of the grid (ξ5 = ±8 deg), always in the eigenfunction-expansion region.
pub const FAR_FIELD_X: f64 = 30.0;

/// The sensor layout of thesis 4.4.1.3 (16 states) with far-field sensors at ±`x_gamma`,
/// reference pitch 3 deg, the thesis' residual weights.
pub fn thesis_layout(x_gamma: f64) -> SensorLayout {
    let mut far_field = Vec::new();
    for x in [-x_gamma, x_gamma] {
        for z in [-50.0, -60.0, -70.0, -80.0] {
            far_field.push([x, z]);
        }
    }
    SensorLayout {
        theta_ref: 3f64.to_radians(),
        free_surface: vec![-28.0, -24.0, 24.0, 28.0],
        far_field,
        free_surface_scale: 1.0,
        far_field_scale: 1.0,
        inputs: Some(InputScales {
            kr: vec![1.0, 1.0, 0.1],
            free_surface: vec![1e4, 3.33e3, 1e3],
            far_field: vec![3.33e4, 3.33e3, 3.33e3],
        }),
    }
}

/// The black box's pose grid ([`PoseGridSettings::thesis_restricted`]) with the layout's
/// sensors evaluated by the BEM.
pub fn sensor_grid_settings(
    spec: &BargeSpec,
    dxi3: f64,
    dxi5_deg: f64,
    layout: &SensorLayout,
) -> PoseGridSettings {
    let mut s = PoseGridSettings::thesis_restricted(spec, dxi3, dxi5_deg);
    s.sensors = layout.points();
    s
}

/// The augmented response `K(iω_k)` (row-major `(N1 + N2 + 3) x 3`) of one pose: the
/// potentials at the layout's sensors (which must be `sensors`, in the same order) and Kr
/// with the given λ∞.
pub fn augmented(
    sample: &PoseSample,
    sensors: &[[f64; 2]],
    layout: &SensorLayout,
    omegas: &[f64],
    lambda_inf: &[[f64; 3]; 3],
) -> Result<Vec<Vec<C64>>> {
    if layout.n_inputs() != 3 {
        return Err(LpvError::InvalidInput(format!(
            "the platform section has 3 inputs, the layout {}",
            layout.n_inputs()
        )));
    }
    if layout.points() != sensors {
        return Err(LpvError::InvalidInput(
            "the pose grid's sensors are not the layout's".into(),
        ));
    }
    if sample.potentials.len() != omegas.len()
        || sample.damping.len() != omegas.len()
        || sample.potentials.iter().any(|v| v.len() != sensors.len())
    {
        return Err(LpvError::Dimension(format!(
            "pose (xi3 {} m, xi5 {:.2} deg): {} potential rows, {} damping matrices for {} frequencies and {} sensors",
            sample.xi3,
            sample.xi5.to_degrees(),
            sample.potentials.len(),
            sample.damping.len(),
            omegas.len(),
            sensors.len()
        )));
    }
    let kr = radiation_response(sample, omegas, lambda_inf);
    Ok((0..omegas.len())
        .map(|k| {
            let mut v = Vec::with_capacity((sensors.len() + 3) * 3);
            for s in &sample.potentials[k] {
                for j in 0..3 {
                    v.push(C64::new(s[2 * j], s[2 * j + 1]));
                }
            }
            for row in &kr[k] {
                v.extend_from_slice(row);
            }
            v
        })
        .collect())
}

/// The BEM (same section and settings as the grid) at one pose and other frequencies, with
/// the grid's sensors: the data of the reference identification.
pub fn pose_at(
    spec: &BargeSpec,
    settings: &PoseGridSettings,
    xi3: f64,
    xi5: f64,
    omegas: &[f64],
) -> Result<PoseSample> {
    let pose = Pose { xi1: 0.0, xi3, xi5 };
    let r = solve_pose(
        &spec.section()?,
        pose,
        spec.depth,
        &Method::Bem(settings.bem.clone()),
        omegas,
        &settings.sensors,
    );
    pose_sample(r, &pose)
}

/// How the family is built and which nodes are kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridFamilySettings {
    pub fit: FitSettings,
    /// A node is an outlier when its Kr error (of `S Kr S`) exceeds this.
    pub max_kr_error: f64,
    /// Reference pose (ξ3 m, ξ5 rad), a grid node.
    pub reference: [f64; 2],
    /// Frequencies (rad/s) of the reference identification.
    pub reference_omegas: Vec<f64>,
}

impl GridFamilySettings {
    /// Thesis 4.4.1.3: reference (0 m, 3 deg), 240 frequencies 0.0125..3 rad/s for N4SID;
    /// Kr error bound 0.2 as for the pitching section; no smoothness penalty; stability
    /// margin 1e-3 rad/s with the linearised pole constraint; 40 iterations per node.
    pub fn thesis() -> Self {
        Self {
            fit: FitSettings {
                shrink_to_step: true,
                pole_band: 0.1,
                stability_margin: 1e-3,
                max_iterations: 40,
                initial_radius: 1.0,
                // Eq. 4.40 as written: on this grid the penalty of the pitching section is
                // not needed (docs/hydro.md: β = 1e-3 gave the same fits and a less smooth
                // family).
                smoothness: 0.0,
                ..FitSettings::default()
            },
            max_kr_error: 0.2,
            reference: [0.0, 3f64.to_radians()],
            reference_omegas: (1..=240).map(|k| 0.0125 * k as f64).collect(),
        }
    }
}

/// Fit report of one grid node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridFit {
    pub xi3: f64,
    pub xi5: f64,
    /// Relative errors of `S Kr S`, the weighted free-surface and far-field potentials.
    pub kr_error: f64,
    pub free_surface_error: f64,
    pub far_field_error: f64,
    /// Largest real part of the poles (rad/s).
    pub spectral_abscissa: f64,
    pub iterations: usize,
    pub rejected_unstable: usize,
    /// Wall time of the fit (s).
    pub seconds: f64,
    pub kept: bool,
}

/// The gray-box family over the kept rectangle of the pose grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BargePhysicalFamily {
    pub layout: SensorLayout,
    pub settings: GridFamilySettings,
    /// T (row-major): x_p = T x.
    pub t: Vec<Vec<f64>>,
    pub t_condition: f64,
    /// ‖C1 B̂‖ / ‖B̂‖ of the reference identification (set to 0 by Eq. 4.39).
    pub reference_c1b_ratio: f64,
    /// Kept axes (a rectangle of the grid containing (0, 0) and the reference).
    pub xi3: Vec<f64>,
    pub xi5: Vec<f64>,
    /// `[A_opt, B_opt, C_opt]` (C: the three Fr rows), SI, flat order ξ3 fastest.
    pub optimised: Vec<Mimo>,
    /// Far-field feedthrough D_Γ (8 x 3 row-major) at the kept nodes (not simulated).
    pub far_field_feedthrough: Vec<Vec<f64>>,
    /// Every fitted node of the grid.
    pub fits: Vec<GridFit>,
    /// Reference identification and all fits (s).
    pub fit_seconds: f64,
}

impl BargePhysicalFamily {
    pub fn n_states(&self) -> usize {
        self.layout.n_states()
    }
    pub fn t_matrix(&self) -> Mat<f64> {
        let n = self.t.len();
        Mat::from_fn(n, n, |i, j| self.t[i][j])
    }
    /// The physical form `T A_opt T⁻¹, T B_opt, C_opt T⁻¹` of kept node `k`.
    pub fn physical_at(&self, k: usize) -> Result<StateSpace> {
        let m = self
            .optimised
            .get(k)
            .ok_or_else(|| LpvError::InvalidInput(format!("no kept node {k}")))?
            .to_model()?;
        let t = self.t_matrix();
        let n = t.nrows();
        let t_inv = faer::linalg::solvers::Solve::solve(
            &t.partial_piv_lu(),
            Mat::<f64>::identity(n, n).as_ref(),
        );
        m.transformed(&t_inv)
            .map_err(|e| LpvError::Numerical(format!("physical form of node {k}: {e}")))
    }
}

/// The largest rectangle `[i3lo, i3hi] x [i5lo, i5hi]` of good nodes (flat index ξ3 fastest)
/// that contains every node of `must`.
fn largest_rectangle(
    n3: usize,
    n5: usize,
    good: &[bool],
    must: &[(usize, usize)],
) -> Option<[usize; 4]> {
    // Prefix sums of bad nodes.
    let mut bad = vec![0usize; (n3 + 1) * (n5 + 1)];
    for j in 0..n5 {
        for i in 0..n3 {
            bad[(j + 1) * (n3 + 1) + i + 1] =
                bad[j * (n3 + 1) + i + 1] + bad[(j + 1) * (n3 + 1) + i] - bad[j * (n3 + 1) + i]
                    + usize::from(!good[i + n3 * j]);
        }
    }
    let count = |a: usize, b: usize, c: usize, d: usize| {
        bad[(d + 1) * (n3 + 1) + b + 1] + bad[c * (n3 + 1) + a]
            - bad[c * (n3 + 1) + b + 1]
            - bad[(d + 1) * (n3 + 1) + a]
    };
    let (mi3, ma3) = must
        .iter()
        .fold((n3, 0), |(l, h), p| (l.min(p.0), h.max(p.0)));
    let (mi5, ma5) = must
        .iter()
        .fold((n5, 0), |(l, h), p| (l.min(p.1), h.max(p.1)));
    let mut best: Option<([usize; 4], usize)> = None;
    for a in 0..=mi3 {
        for b in ma3..n3 {
            for c in 0..=mi5 {
                for d in ma5..n5 {
                    if count(a, b, c, d) == 0 {
                        let size = (b - a + 1) * (d - c + 1);
                        if best.is_none_or(|(_, s)| size > s) {
                            best = Some(([a, b, c, d], size));
                        }
                    }
                }
            }
        }
    }
    best.map(|b| b.0)
}

/// Reference identification, continuation over the grid, kept rectangle and optimised forms.
/// `reference` is the reference pose's sample at `settings.reference_omegas` ([`pose_at`]).
pub fn build_family(
    layout: &SensorLayout,
    pg: &PoseGrid,
    reference: &PoseSample,
    settings: &GridFamilySettings,
) -> Result<BargePhysicalFamily> {
    use rayon::prelude::*;
    let start = std::time::Instant::now();
    layout.validate()?;
    let s = &pg.settings;
    let grid = Grid::new(vec![s.xi3.clone(), s.xi5.clone()])?;
    if pg.samples.len() != grid.len() {
        return Err(LpvError::Dimension(format!(
            "{} pose samples for a {}-node grid",
            pg.samples.len(),
            grid.len()
        )));
    }
    let (n3, n5) = (s.xi3.len(), s.xi5.len());
    let find = |axis: &[f64], v: f64, what: &str| {
        axis.iter()
            .position(|a| (a - v).abs() < 1e-9)
            .ok_or_else(|| LpvError::InvalidInput(format!("{what} = {v} is not a grid value")))
    };
    let i30 = find(&s.xi3, 0.0, "xi3")?;
    let i50 = find(&s.xi5, 0.0, "xi5")?;
    let i3r = find(&s.xi3, settings.reference[0], "reference xi3")?;
    let i5r = find(&s.xi5, settings.reference[1], "reference xi5")?;
    if i3r != i30 {
        return Err(LpvError::InvalidInput(
            "the continuation starts on the xi3 = 0 line: the reference must have xi3 = 0".into(),
        ));
    }
    let iref = i3r + n3 * i5r;
    if (reference.xi3 - s.xi3[i3r]).abs() > 1e-12 || (reference.xi5 - s.xi5[i5r]).abs() > 1e-12 {
        return Err(LpvError::InvalidInput(
            "the reference sample is not at the reference pose".into(),
        ));
    }
    // λ∞ of the grid node (the reference data use the same λ∞, so Kr is the same function).
    let linf: Vec<[[f64; 3]; 3]> = pg.samples.par_iter().map(|p| lambda_inf(p, s)).collect();
    let data: Vec<Vec<Vec<C64>>> = pg
        .samples
        .iter()
        .zip(&linf)
        .map(|(p, l)| augmented(p, &s.sensors, layout, &s.omegas, l))
        .collect::<Result<_>>()?;
    let ref_data = augmented(
        reference,
        &s.sensors,
        layout,
        &settings.reference_omegas,
        &linf[iref],
    )?;
    let rm = reference_model_with_decay(
        layout,
        &settings.reference_omegas,
        &ref_data,
        Some(2.0 * settings.fit.stability_margin),
    )?;
    let fit_at = |k: usize, init: &PhysicalModel| -> Result<(PhysicalModel, GridFit)> {
        let t0 = std::time::Instant::now();
        // The reference node starts from N4SID: five times the iterations (the others start
        // from a converged neighbour).
        let mut fs = settings.fit.clone();
        if k == iref {
            fs.max_iterations *= 5;
        }
        let (m, f) = fit_pose(layout, &s.omegas, &data[k], init, &fs).map_err(|e| {
            LpvError::Numerical(format!(
                "gray-box fit at xi3 = {} m, xi5 = {:.1} deg: {e}",
                s.xi3[k % n3],
                s.xi5[k / n3].to_degrees()
            ))
        })?;
        Ok((
            m,
            GridFit {
                xi3: s.xi3[k % n3],
                xi5: s.xi5[k / n3],
                kr_error: f.kr_error,
                free_surface_error: f.free_surface_error,
                far_field_error: f.far_field_error,
                spectral_abscissa: f.spectral_abscissa,
                iterations: f.iterations,
                rejected_unstable: f.rejected_unstable,
                seconds: t0.elapsed().as_secs_f64(),
                kept: false,
            },
        ))
    };
    let mut models: Vec<Option<(PhysicalModel, GridFit)>> = vec![None; grid.len()];
    models[iref] = Some(fit_at(iref, &rm.physical)?);
    // Along ξ5 at ξ3 = 0, outward from the reference.
    for dir in [1isize, -1] {
        let mut j = i5r as isize + dir;
        while j >= 0 && (j as usize) < n5 {
            let prev = (j - dir) as usize;
            let init = models[i30 + n3 * prev]
                .as_ref()
                .map(|m| m.0.clone())
                .ok_or_else(|| LpvError::Numerical("continuation lost its start".into()))?;
            let k = i30 + n3 * j as usize;
            models[k] = Some(fit_at(k, &init)?);
            j += dir;
        }
    }
    // Along ξ3 from every ξ3 = 0 node, columns in parallel.
    let columns: Vec<Vec<(usize, (PhysicalModel, GridFit))>> = (0..n5)
        .into_par_iter()
        .map(|j| -> Result<Vec<(usize, (PhysicalModel, GridFit))>> {
            let mut out = Vec::new();
            let start_model = models[i30 + n3 * j]
                .as_ref()
                .map(|m| m.0.clone())
                .ok_or_else(|| LpvError::Numerical("ξ5 line not fitted".into()))?;
            for dir in [1isize, -1] {
                let mut prev = start_model.clone();
                let mut i = i30 as isize + dir;
                while i >= 0 && (i as usize) < n3 {
                    let k = i as usize + n3 * j;
                    let r = fit_at(k, &prev)?;
                    prev = r.0.clone();
                    out.push((k, r));
                    i += dir;
                }
            }
            Ok(out)
        })
        .collect::<Result<_>>()?;
    for col in columns {
        for (k, r) in col {
            models[k] = Some(r);
        }
    }
    let fitted: Vec<(PhysicalModel, GridFit)> = models
        .into_iter()
        .map(|m| m.ok_or_else(|| LpvError::Numerical("a grid node was not fitted".into())))
        .collect::<Result<_>>()?;
    let good: Vec<bool> = fitted
        .iter()
        .map(|(_, f)| f.kr_error <= settings.max_kr_error && f.spectral_abscissa < 0.0)
        .collect();
    let [a, b, c, d] = largest_rectangle(n3, n5, &good, &[(i30, i50), (i3r, i5r), (i30, i5r)])
        .ok_or_else(|| {
            LpvError::Numerical(format!(
                "no kept rectangle: the equilibrium or the reference node has Kr error > {}",
                settings.max_kr_error
            ))
        })?;
    let t = rm.t.clone();
    let n = layout.n_states();
    let mut optimised = Vec::new();
    let mut feed = Vec::new();
    let mut fits = Vec::new();
    for (k, (pm, mut f)) in fitted.into_iter().enumerate() {
        let (i, j) = (k % n3, k / n3);
        f.kept = i >= a && i <= b && j >= c && j <= d;
        fits.push(f);
        if i >= a && i <= b && j >= c && j <= d {
            let ss = StateSpace::strictly_proper(
                pm.a.clone(),
                Mat::from_fn(n, 3, |r, q| pm.b[r * 3 + q]),
                Mat::from_fn(3, n, |r, q| pm.c3[r * n + q]),
            )
            .and_then(|m| m.transformed(&t))
            .map_err(|e| LpvError::Numerical(format!("optimised form: {e}")))?;
            optimised.push((k, Mimo::from_model(&ss), pm.d_ff.clone()));
        }
    }
    // Flat order of the kept rectangle, ξ3 fastest (the enumeration above already is).
    optimised.sort_by_key(|o| (o.0 / n3, o.0 % n3));
    for (_, _, dff) in &optimised {
        feed.push(dff.clone());
    }
    Ok(BargePhysicalFamily {
        layout: layout.clone(),
        settings: settings.clone(),
        t: (0..n)
            .map(|i| (0..n).map(|j| t[(i, j)]).collect())
            .collect(),
        t_condition: rm.t_condition,
        reference_c1b_ratio: rm.c1b_ratio,
        xi3: s.xi3[a..=b].to_vec(),
        xi5: s.xi5[c..=d].to_vec(),
        optimised: optimised.into_iter().map(|o| o.1).collect(),
        far_field_feedthrough: feed,
        fits,
        fit_seconds: start.elapsed().as_secs_f64(),
    })
}

/// The shipped gray-box file of the platform section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BargePhysicalModels {
    pub description: String,
    /// How the file was made (command, pose-grid content hash, build times).
    pub provenance: String,
    pub grid_key: String,
    pub spec: BargeSpec,
    /// The pose grid's settings (with the sensors).
    pub settings: PoseGridSettings,
    pub family: BargePhysicalFamily,
    /// Wall time of the BEM with sensors when it was computed (s).
    pub bem_seconds: f64,
}

impl BargePhysicalModels {
    /// The kept models for [`crate::platform::PoseCorrection::with_radiation`].
    pub fn radiation_grid(&self) -> crate::platform::RadiationGrid {
        crate::platform::RadiationGrid {
            xi3: self.family.xi3.clone(),
            xi5: self.family.xi5.clone(),
            models: self.family.optimised.clone(),
        }
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        crate::models::save_json(self, path)
    }

    /// Reads and checks a file written by [`BargePhysicalModels::save`].
    pub fn load(path: &Path) -> Result<Self> {
        let bad = |message: String| LpvError::File {
            path: path.display().to_string(),
            message,
        };
        let m: Self = crate::models::load_json(path, "barge gray-box model")?;
        let f = &m.family;
        let n = f.n_states();
        Grid::new(vec![f.xi3.clone(), f.xi5.clone()]).map_err(|e| bad(e.to_string()))?;
        if f.optimised.len() != f.xi3.len() * f.xi5.len()
            || f.t.len() != n
            || f.t.iter().any(|r| r.len() != n)
            || f.optimised
                .iter()
                .any(|o| o.states != n || o.inputs != 3 || o.outputs != 3 || o.to_model().is_err())
        {
            return Err(bad(format!(
                "{n}-state family: axes, models and T do not fit together"
            )));
        }
        if !f.xi3.iter().any(|v| v.abs() < 1e-12) || !f.xi5.iter().any(|v| v.abs() < 1e-12) {
            return Err(bad(
                "the kept grid does not contain the equilibrium pose".into()
            ));
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn largest_rectangle_avoids_bad_nodes_and_keeps_the_required_ones() {
        // 4 x 3 grid, bad node at (3, 2): the best rectangle containing (1, 1) drops either
        // column 3 (9 nodes) or row 2 (8 nodes).
        let (n3, n5) = (4, 3);
        let mut good = vec![true; n3 * n5];
        good[3 + n3 * 2] = false;
        assert_eq!(
            largest_rectangle(n3, n5, &good, &[(1, 1)]),
            Some([0, 2, 0, 2])
        );
        good[1 + n3] = false;
        assert_eq!(largest_rectangle(n3, n5, &good, &[(1, 1)]), None);
    }

    #[test]
    fn thesis_layout_has_16_states_15_outputs_3_inputs() {
        let l = thesis_layout(FAR_FIELD_X);
        l.validate().unwrap();
        assert_eq!(l.n_states(), 16);
        assert_eq!(l.n_outputs(), 15);
        assert_eq!(l.n_inputs(), 3);
        let w = l.weights();
        assert_eq!(w.len(), 45);
        // Kr (pitch, pitch) weighted by 0.1², surge potential of a free-surface sensor by 1e4.
        assert!((w[14 * 3 + 2] - 0.01).abs() < 1e-15);
        assert_eq!(w[0], 1e4);
    }
}
