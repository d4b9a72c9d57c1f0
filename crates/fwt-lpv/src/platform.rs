//! Geometrically nonlinear hydrodynamics of a 3D platform as a correction around its linear
//! (3D WAMIT) model (thesis 4.4.1.4, Fig. 4.42), from the 2D pose-grid models of
//! [`crate::barge`] by strip scaling with the body length `L`:
//!
//! ```text
//! ΔF = L [ Fb(ξ3, ξ5) − Fb(0) + K0 (0, ξ3, ξ5) ]          buoyancy beyond its linearisation
//!    − L [ λ∞(ξ3, ξ5) − λ∞(0) ] (ẍ, z̈, θ̈)                pose-dependent added mass
//!    − L [ Fr(t; ξ) − Fr,0(t) ]                          pose-dependent radiation
//!  [ + Q_v,  Q_v,i = −(dΔM/dt ξ̇)_i + ½ ξ̇ᵀ ∂ΔM/∂ξ_i ξ̇,  ΔM = L (λ∞(ξ) − λ∞(0)) ]   optional
//! ```
//!
//! in (surge force, heave force, pitch moment) about the platform reference point, where `K0`
//! is the 2D hydrostatic stiffness at the equilibrium pose, `Fr,0` the 2D radiation of the
//! equilibrium model driven by the same velocities, and `Fr(t; ξ)` the pose-dependent one:
//! the LPV state space `ẋ = A(ξ) x + B(ξ) ξ̇, Fr = C(ξ) x` (Eq. 4.44, matrices interpolated
//! bilinearly in (ξ3, ξ5); for `lpv_physical` the gray box of [`crate::barge_physical`] on its
//! own kept grid, [`PoseCorrection::with_radiation`]) or the convolution with the interpolated kernel
//! `Fr = ∫ k(t − τ; ξ(t)) ξ̇(τ) dτ` (Eq. 4.43, the basis-free benchmark). The added
//! `Q_v` is the velocity-squared force a pose-dependent added mass implies through the
//! Lagrangian of the fluid's kinetic energy `T = ½ ξ̇ᵀ M(ξ) ξ̇` (absent from the thesis'
//! model; off by default, always written as channels for comparison).
//!
//! Every term vanishes at the equilibrium pose, and the buoyancy term is quadratic in the
//! pose, so at small motion the run equals the linear 3D model (at ξ = 0 exactly). Heave
//! ξ3 is the reference point's z, pitch ξ5 the Y' Euler angle; velocities and accelerations
//! are earth-frame (vx, vz, ωy), as the linear model's.

use crate::barge::BargeModels;
use crate::error::{LpvError, Result};
use crate::grid::{Grid, Interpolator, OutOfGrid};
use fwt_core::rigid::{MOTION_LEN, RigidMotion};
use fwt_core::{
    ChannelSpec, DynamicsOut, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};
use std::collections::VecDeque;

/// Which pose-dependent terms are added (thesis Table 4.2 for the FWT, 4.4.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlatformVariant {
    /// Buoyancy and λ∞ only; radiation as the linear model.
    PartlyNonlinear,
    /// Plus the convolution with the interpolated kernels (benchmark).
    NonlinearConv,
    /// Plus the LPV radiation on the balanced, basis-corrected models (black box).
    LpvBalanced,
    /// Plus the LPV radiation on the identified models in their real Jordan form
    /// (an incoherent basis: thesis' "LPV-inconsistent").
    LpvRawJordan,
    /// Plus the LPV radiation on the N4SID models as returned.
    LpvRaw,
    /// Plus the LPV radiation on the tracked models (real Jordan form, continuation).
    LpvTracked,
    /// Plus the LPV radiation of the gray box on the physical basis
    /// ([`crate::barge_physical`], its own pose grid: [`PoseCorrection::with_radiation`]).
    LpvPhysical,
}

impl PlatformVariant {
    pub const NAMES: [&'static str; 7] = [
        "partly_nonlinear",
        "nonlinear_conv",
        "lpv_balanced",
        "lpv_raw_jordan",
        "lpv_raw",
        "lpv_tracked",
        "lpv_physical",
    ];
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "partly_nonlinear" => Self::PartlyNonlinear,
            "nonlinear_conv" => Self::NonlinearConv,
            "lpv_balanced" => Self::LpvBalanced,
            "lpv_raw_jordan" => Self::LpvRawJordan,
            "lpv_raw" => Self::LpvRaw,
            "lpv_tracked" => Self::LpvTracked,
            "lpv_physical" => Self::LpvPhysical,
            _ => return None,
        })
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::PartlyNonlinear => "partly_nonlinear",
            Self::NonlinearConv => "nonlinear_conv",
            Self::LpvBalanced => "lpv_balanced",
            Self::LpvRawJordan => "lpv_raw_jordan",
            Self::LpvRaw => "lpv_raw",
            Self::LpvTracked => "lpv_tracked",
            Self::LpvPhysical => "lpv_physical",
        }
    }
    fn is_lpv(self) -> bool {
        matches!(
            self,
            Self::LpvBalanced
                | Self::LpvRawJordan
                | Self::LpvRaw
                | Self::LpvTracked
                | Self::LpvPhysical
        )
    }
}

/// Options of [`PoseCorrection`].
#[derive(Clone, Debug)]
pub struct PlatformOptions {
    pub variant: PlatformVariant,
    pub policy: OutOfGrid,
    /// Include the velocity-squared added-mass force `Q_v` in the loads.
    pub velocity_terms: bool,
    /// Convolution step (s) = the coordinator's step (nonlinear_conv only).
    pub dt: f64,
    /// Kernel memory (s) (nonlinear_conv only).
    pub kernel_duration: f64,
}

/// LPV radiation models on a pose grid of their own (the gray box: its kept rectangle), flat
/// order ξ3 fastest, per unit length, (surge, heave, pitch).
#[derive(Clone, Debug, PartialEq)]
pub struct RadiationGrid {
    pub xi3: Vec<f64>,
    pub xi5: Vec<f64>,
    pub models: Vec<crate::barge::Mimo>,
}

/// The correction subsystem `hydro_nl`: input `platform_motion`, output `hydro_nl_loads`.
pub struct PoseCorrection {
    name: String,
    opts: PlatformOptions,
    length: f64,
    interp: Interpolator,
    weights: Vec<(usize, f64)>,
    statics_interp: Interpolator,
    statics_weights: Vec<(usize, f64)>,
    reference: usize,
    /// Per node: [Fb(3) − Fb0 + K0 (0, ξ3, ξ5)] (3) then λ∞ − λ∞0 (9), unscaled (per metre).
    statics: Vec<Vec<f64>>,
    /// Per node flat [A, B, C] of the variant's LPV family.
    ss: Vec<Vec<f64>>,
    n: usize,
    buf_ss: Vec<f64>,
    /// nonlinear_conv: models for lazily built kernels, kernels per node, history.
    models: Option<BargeModels>,
    kernels: Vec<Option<Vec<[f64; 9]>>>,
    count: usize,
    history: VecDeque<[f64; 3]>,
    hist_sums: Vec<Option<[f64; 3]>>,
    touched: Vec<usize>,
    grid_spacing: [f64; 2],
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    states: Vec<VariableSpec>,
    channels: Vec<ChannelSpec>,
    out_of_grid: bool,
    last: Terms,
}

/// The parts of the last evaluation (per 3D body), (surge, heave, pitch).
#[derive(Clone, Copy, Debug, Default)]
pub struct Terms {
    pub buoyancy: [f64; 3],
    pub added_mass: [f64; 3],
    pub radiation: [f64; 3],
    pub velocity: [f64; 3],
}

fn fail(e: LpvError) -> SubsystemError {
    SubsystemError::Failed(e.to_string())
}

impl PoseCorrection {
    /// Every variant but `lpv_physical`, whose radiation models are not in [`BargeModels`].
    pub fn new(name: &str, models: BargeModels, opts: PlatformOptions) -> Result<Self> {
        Self::build(name, models, None, opts)
    }

    /// `lpv_physical`: buoyancy and λ∞ from `models`, the radiation from `radiation` (bilinear
    /// on its own grid, which must contain the equilibrium pose), with the same correction
    /// scheme as the other LPV variants (pose model minus the frozen equilibrium copy).
    pub fn with_radiation(
        name: &str,
        models: BargeModels,
        radiation: RadiationGrid,
        opts: PlatformOptions,
    ) -> Result<Self> {
        Self::build(name, models, Some(radiation), opts)
    }

    fn build(
        name: &str,
        models: BargeModels,
        radiation: Option<RadiationGrid>,
        opts: PlatformOptions,
    ) -> Result<Self> {
        let physical = opts.variant == PlatformVariant::LpvPhysical;
        if physical != radiation.is_some() {
            return Err(LpvError::InvalidInput(format!(
                "variant {}: {}",
                opts.variant.name(),
                if physical {
                    "needs the gray-box radiation models (PoseCorrection::with_radiation)"
                } else {
                    "takes its radiation models from the pose-grid file, not from a separate grid"
                }
            )));
        }
        let mut grid = Grid::new(vec![models.xi3.clone(), models.xi5.clone()])?;
        let mut reference = models.reference();
        let r = &models.nodes[reference];
        let mut phys_ref = None;
        let mut phys_ss = Vec::new();
        if let Some(rg) = &radiation {
            let g = Grid::new(vec![rg.xi3.clone(), rg.xi5.clone()])?;
            let z = g.nearest(&[0.0, 0.0]);
            let node = g.node(z);
            if rg.models.len() != g.len() || node[0].abs() > 1e-12 || node[1].abs() > 1e-12 {
                return Err(LpvError::InvalidInput(format!(
                    "radiation grid: {} models for {} nodes, nearest node to the equilibrium ({}, {})",
                    rg.models.len(),
                    g.len(),
                    node[0],
                    node[1]
                )));
            }
            let n0 = rg.models[z].states;
            if rg
                .models
                .iter()
                .any(|m| m.states != n0 || m.inputs != 3 || m.outputs != 3 || m.to_model().is_err())
            {
                return Err(LpvError::InvalidInput(
                    "radiation grid: models of different sizes or inconsistent matrices".into(),
                ));
            }
            phys_ss = rg.models.iter().map(|m| m.flat()).collect();
            phys_ref = Some(rg.models[z].to_model()?);
            grid = g;
            reference = z;
        }
        // Statics on the wide grid if the file has one (basis-free, so usable beyond the
        // radiation models' range), else on the model grid.
        let k0 = r.stiffness;
        let correction = |xi3: f64, xi5: f64, fb: &[f64], l: &[f64], fb0: &[f64], l0: &[f64]| {
            let mut v = vec![0.0; 12];
            let xi = [0.0, xi3, xi5];
            for i in 0..3 {
                let lin: f64 = (0..3).map(|j| k0[i][j] * xi[j]).sum();
                v[i] = fb[i] - fb0[i] + lin;
                for j in 0..3 {
                    v[3 + 3 * i + j] = l[3 * i + j] - l0[3 * i + j];
                }
            }
            v
        };
        let (statics_grid, statics): (Grid, Vec<Vec<f64>>) = match &models.statics_wide {
            Some(w) => {
                let g = Grid::new(vec![w.xi3.clone(), w.xi5.clone()])?;
                let z = g.nearest(&[0.0, 0.0]);
                let (fb0, l0) = (&w.values[z][..3], &w.values[z][3..]);
                let st = (0..g.len())
                    .map(|k| {
                        let n = g.node(k);
                        correction(n[0], n[1], &w.values[k][..3], &w.values[k][3..], fb0, l0)
                    })
                    .collect();
                (g, st)
            }
            None => {
                let flat =
                    |l: &[[f64; 3]; 3]| -> Vec<f64> { l.iter().flatten().copied().collect() };
                let l0 = flat(&r.lambda_inf);
                let st = models
                    .nodes
                    .iter()
                    .map(|nd| {
                        correction(
                            nd.xi3,
                            nd.xi5,
                            &nd.buoyancy,
                            &flat(&nd.lambda_inf),
                            &r.buoyancy,
                            &l0,
                        )
                    })
                    .collect();
                (grid.clone(), st)
            }
        };
        let ss: Vec<Vec<f64>> = match opts.variant {
            PlatformVariant::LpvBalanced => {
                models.nodes.iter().map(|n| n.balanced.flat()).collect()
            }
            PlatformVariant::LpvRawJordan => {
                models.nodes.iter().map(|n| n.raw_jordan.flat()).collect()
            }
            PlatformVariant::LpvRaw => models.nodes.iter().map(|n| n.raw.flat()).collect(),
            PlatformVariant::LpvTracked => models.nodes.iter().map(|n| n.tracked.flat()).collect(),
            PlatformVariant::LpvPhysical => phys_ss,
            _ => Vec::new(),
        };
        let n = match &phys_ref {
            Some(m) => m.n_states(),
            None if opts.variant.is_lpv() => r.balanced.states,
            None => 0,
        };
        if opts.variant == PlatformVariant::NonlinearConv
            && (!(opts.dt > 0.0) || !(opts.kernel_duration > opts.dt))
        {
            return Err(LpvError::InvalidInput(format!(
                "nonlinear_conv needs 0 < dt ({}) < kernel duration ({})",
                opts.dt, opts.kernel_duration
            )));
        }
        let count = if opts.variant == PlatformVariant::NonlinearConv {
            (opts.kernel_duration / opts.dt).round() as usize + 1
        } else {
            0
        };
        let mut states = Vec::new();
        if n > 0 {
            // Scale of each state: its quasi-static response to 0.1 m/s, 0.01 rad/s (reference
            // model), as fwt-hydro's radiation states.
            let m = match opts.variant {
                PlatformVariant::LpvPhysical => phys_ref.clone().ok_or_else(|| {
                    LpvError::InvalidInput("lpv_physical without radiation models".into())
                })?,
                PlatformVariant::LpvBalanced => r.balanced.to_model()?,
                PlatformVariant::LpvRawJordan => r.raw_jordan.to_model()?,
                PlatformVariant::LpvTracked => r.tracked.to_model()?,
                _ => r.raw.to_model()?,
            };
            let u = [0.1, 0.1, 0.01];
            let lu = m.a.partial_piv_lu();
            let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| {
                (0..3).map(|j| (m.b[(i, j)] * u[j]).abs()).sum()
            });
            let x = faer::linalg::solvers::Solve::solve(&lu, &rhs);
            for copy in ["Lpv", "Lin"] {
                for k in 0..n {
                    let nominal = if x[(k, 0)].is_finite() && x[(k, 0)] > 0.0 {
                        x[(k, 0)].abs()
                    } else {
                        1.0
                    };
                    let rate = m.a[(k, k)].abs().max(1e-3);
                    states.push(VariableSpec::new(
                        format!("Nl{copy}SS{}", k + 1),
                        "-",
                        nominal,
                        nominal * rate,
                    ));
                }
            }
        }
        let mut channels = Vec::new();
        for part in ["NlHyd", "NlBuoy", "NlAddM", "NlRdt", "NlVel"] {
            channels.push(ChannelSpec::new(format!("{part}Fxi"), "N"));
            channels.push(ChannelSpec::new(format!("{part}Fzi"), "N"));
            channels.push(ChannelSpec::new(format!("{part}Myi"), "N-m"));
        }
        channels.push(ChannelSpec::new("NlOutOfGrid", "-"));
        let nominal = models.spec.rho
            * models.spec.g
            * models.spec.width
            * models.spec.draft
            * models.spec.strip_length;
        let spacing = |a: &[f64]| {
            a.windows(2)
                .map(|p| p[1] - p[0])
                .fold(f64::INFINITY, f64::min)
        };
        let grid_spacing = [
            spacing(&statics_grid.axes()[0]),
            spacing(&statics_grid.axes()[1]),
        ];
        let nodes = models.nodes.len();
        Ok(Self {
            name: name.to_string(),
            length: models.spec.strip_length,
            interp: Interpolator::new(grid, opts.policy),
            weights: Vec::with_capacity(4),
            statics_interp: Interpolator::new(statics_grid, opts.policy),
            statics_weights: Vec::with_capacity(4),
            reference,
            statics,
            buf_ss: vec![0.0; ss.first().map_or(0, |v| v.len())],
            ss,
            n,
            kernels: vec![None; if count > 0 { nodes } else { 0 }],
            count,
            history: VecDeque::with_capacity(count + 1),
            hist_sums: vec![None; if count > 0 { nodes } else { 0 }],
            touched: Vec::new(),
            grid_spacing,
            models: if count > 0 { Some(models) } else { None },
            inputs: vec![PortSpec::motion("platform_motion", 1)
                .at("platform reference point")
                .describe("platform motion")],
            outputs: vec![PortSpec::loads("hydro_nl_loads", 1)
                .at("platform reference point")
                .nominal(0.01 * nominal)
                .describe("pose-dependent hydrodynamic correction about the reference point, earth components")],
            states,
            channels,
            out_of_grid: false,
            last: Terms::default(),
            opts,
        })
    }

    /// Number of evaluations clamped at the boundary of the radiation-model grid so far.
    pub fn clamped_count(&self) -> usize {
        self.interp.clamped_count()
    }

    /// The terms of the last evaluation (the velocity-squared force only where it was evaluated:
    /// applied, or at the last channel output).
    pub fn last_terms(&self) -> Terms {
        self.last
    }

    fn kernel(&mut self, node: usize) -> &[[f64; 9]] {
        if self.kernels[node].is_none() {
            let m = self.models.as_ref().expect("convolution keeps its models");
            self.kernels[node] = Some(m.kernel(node, self.opts.dt, self.count));
        }
        self.kernels[node].as_deref().expect("just built")
    }

    /// Σ_{m≥1} w_m K_m v_{n+1−m} of node `node` (trapezoid end weight ½), cached per step.
    fn history_sum(&mut self, node: usize) -> [f64; 3] {
        if let Some(s) = self.hist_sums[node] {
            return s;
        }
        let len = self.history.len();
        let m = self.count.min(len + 1);
        let mut sum = [0.0; 3];
        {
            let history = std::mem::take(&mut self.history);
            let k = self.kernel(node);
            for (j, v) in history.iter().take(m - 1).enumerate() {
                let w = if j + 2 == m && m == len + 1 { 0.5 } else { 1.0 };
                let kk = &k[j + 1];
                for i in 0..3 {
                    sum[i] += w * (kk[3 * i] * v[0] + kk[3 * i + 1] * v[1] + kk[3 * i + 2] * v[2]);
                }
            }
            self.history = history;
        }
        self.hist_sums[node] = Some(sum);
        self.touched.push(node);
        sum
    }

    /// Convolution radiation (per metre) of node `node` with the current velocity `v`.
    fn conv_node(&mut self, node: usize, v: &[f64; 3]) -> [f64; 3] {
        let h = self.history_sum(node);
        let k0 = self.kernel(node)[0];
        let dt = self.opts.dt;
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = dt
                * (h[i] + 0.5 * (k0[3 * i] * v[0] + k0[3 * i + 1] * v[1] + k0[3 * i + 2] * v[2]));
        }
        out
    }

    /// Statics (per metre) at (ξ3, ξ5): correction of Fb (3) and Δλ∞ (9).
    fn statics_at(&mut self, xi3: f64, xi5: f64, out: &mut [f64; 12]) -> Result<()> {
        self.statics_interp
            .weights_into(&[xi3, xi5], &mut self.statics_weights)?;
        Interpolator::blend_weighted(&self.statics_weights, &self.statics, out);
        Ok(())
    }

    /// Evaluates all terms; `xdot` (if given) receives the LPV state derivatives. The
    /// velocity-squared force is evaluated when it is applied (`velocity_terms`) or when
    /// `report_velocity` asks for it (the channels): its derivative of the statics costs four
    /// more grid look-ups, two thirds of an evaluation.
    fn evaluate(
        &mut self,
        motion: &RigidMotion,
        x: &[f64],
        xdot: Option<&mut [f64]>,
        report_velocity: bool,
    ) -> Result<Terms> {
        let angles = motion.euler_xyz();
        let (xi3, xi5) = (motion.position.z, angles.y);
        let v = [
            motion.velocity.x,
            motion.velocity.z,
            motion.angular_velocity.y,
        ];
        let a = [
            motion.acceleration.x,
            motion.acceleration.z,
            motion.angular_acceleration.y,
        ];
        let mut st = [0.0; 12];
        self.statics_at(xi3, xi5, &mut st)?;
        // Radiation-model weights (and whether the pose is beyond that grid).
        let clamped_before = self.interp.clamped_count();
        self.interp.weights_into(&[xi3, xi5], &mut self.weights)?;
        self.out_of_grid = self.interp.clamped_count() > clamped_before;
        let l = self.length;
        let mut t = Terms::default();
        for i in 0..3 {
            t.buoyancy[i] = l * st[i];
            t.added_mass[i] = -l * (0..3).map(|j| st[3 + 3 * i + j] * a[j]).sum::<f64>();
        }
        // Velocity-squared force of the pose-dependent added mass (Lagrangian), by central
        // differences of the interpolated ΔM over half a grid step.
        if self.opts.velocity_terms || report_velocity {
            let (h3, h5) = (0.5 * self.grid_spacing[0], 0.5 * self.grid_spacing[1]);
            let mut dm = [[0.0; 9]; 3]; // ∂ΔM/∂ξ1 (zero), ∂/∂ξ3, ∂/∂ξ5
            for (k, (d3, d5, h)) in [(h3, 0.0, h3), (0.0, h5, h5)].into_iter().enumerate() {
                let (mut p, mut m) = ([0.0; 12], [0.0; 12]);
                self.statics_at(xi3 + d3, xi5 + d5, &mut p)?;
                self.statics_at(xi3 - d3, xi5 - d5, &mut m)?;
                for e in 0..9 {
                    dm[k + 1][e] = l * (p[3 + e] - m[3 + e]) / (2.0 * h);
                }
            }
            let mdot: Vec<f64> = (0..9)
                .map(|e| (0..3).map(|k| dm[k][e] * v[k]).sum())
                .collect();
            for i in 0..3 {
                let a1: f64 = (0..3).map(|j| mdot[3 * i + j] * v[j]).sum();
                let a2: f64 = (0..3)
                    .map(|j| (0..3).map(|k| dm[i][3 * j + k] * v[j] * v[k]).sum::<f64>())
                    .sum();
                t.velocity[i] = -a1 + 0.5 * a2;
            }
        }
        match self.opts.variant {
            PlatformVariant::PartlyNonlinear => {}
            PlatformVariant::NonlinearConv => {
                let weights = std::mem::take(&mut self.weights);
                let mut fr = [0.0; 3];
                for &(node, w) in &weights {
                    let f = self.conv_node(node, &v);
                    for i in 0..3 {
                        fr[i] += w * f[i];
                    }
                }
                self.weights = weights;
                let f0 = self.conv_node(self.reference, &v);
                for i in 0..3 {
                    t.radiation[i] = -l * (fr[i] - f0[i]);
                }
            }
            _ => {
                let n = self.n;
                Interpolator::blend_weighted(&self.weights, &self.ss, &mut self.buf_ss);
                let r = &self.ss[self.reference];
                let (ab, bb, cb) = (
                    &self.buf_ss[..n * n],
                    &self.buf_ss[n * n..n * n + 3 * n],
                    &self.buf_ss[n * n + 3 * n..],
                );
                let (a0, b0, c0) = (&r[..n * n], &r[n * n..n * n + 3 * n], &r[n * n + 3 * n..]);
                let (xl, x0) = x.split_at(n);
                for i in 0..3 {
                    let f: f64 = (0..n)
                        .map(|k| cb[i * n + k] * xl[k] - c0[i * n + k] * x0[k])
                        .sum();
                    t.radiation[i] = -l * f;
                }
                if let Some(xd) = xdot {
                    let (dl, d0) = xd.split_at_mut(n);
                    for i in 0..n {
                        let mut s1 = 0.0;
                        let mut s0 = 0.0;
                        for k in 0..n {
                            s1 += ab[i * n + k] * xl[k];
                            s0 += a0[i * n + k] * x0[k];
                        }
                        for j in 0..3 {
                            s1 += bb[i * 3 + j] * v[j];
                            s0 += b0[i * 3 + j] * v[j];
                        }
                        dl[i] = s1;
                        d0[i] = s0;
                    }
                }
            }
        }
        self.last = t;
        Ok(t)
    }

    fn total(&self, t: &Terms) -> [f64; 3] {
        let mut f = [0.0; 3];
        for i in 0..3 {
            f[i] = t.buoyancy[i] + t.added_mass[i] + t.radiation[i];
            if self.opts.velocity_terms {
                f[i] += t.velocity[i];
            }
        }
        f
    }
}

impl Subsystem for PoseCorrection {
    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn states(&self) -> &[VariableSpec] {
        &self.states
    }
    fn allows_shorter_steps(&self) -> bool {
        self.count == 0
    }
    fn begin_step(&mut self, _t_next: f64, h: f64) -> std::result::Result<(), SubsystemError> {
        if self.count > 0 {
            if (h - self.opts.dt).abs() > 1e-9 * self.opts.dt {
                return Err(SubsystemError::Failed(format!(
                    "{}: convolution memory sampled at {} s but the step is {h} s",
                    self.name, self.opts.dt
                )));
            }
            for k in self.touched.drain(..) {
                self.hist_sums[k] = None;
            }
        }
        Ok(())
    }
    fn outputs(
        &mut self,
        s: &StateView,
        u: PortValues,
        mut y: PortValuesMut,
    ) -> std::result::Result<(), SubsystemError> {
        let m = RigidMotion::read(&u.port(0)[..MOTION_LEN]);
        let t = self.evaluate(&m, s.x, None, false).map_err(fail)?;
        let f = self.total(&t);
        let out = y.port(0);
        out.fill(0.0);
        out[0] = f[0];
        out[2] = f[1];
        out[4] = f[2];
        if out.iter().any(|v| !v.is_finite()) {
            return Err(SubsystemError::NonFinite {
                what: format!("{} loads", self.name),
            });
        }
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        u: PortValues,
        out: DynamicsOut,
    ) -> std::result::Result<(), SubsystemError> {
        if self.n > 0 {
            let m = RigidMotion::read(&u.port(0)[..MOTION_LEN]);
            self.evaluate(&m, s.x, Some(out.xdot), false)
                .map_err(fail)?;
        }
        Ok(())
    }
    /// The velocity history of the convolution; the per-step history sums are rebuilt from it
    /// (they are cleared at the start of every step anyway).
    fn save_state(&self) -> std::result::Result<Vec<u8>, SubsystemError> {
        fwt_core::checkpoint::encode(&self.history)
    }
    fn restore_state(&mut self, bytes: &[u8]) -> std::result::Result<(), SubsystemError> {
        let history: VecDeque<[f64; 3]> = fwt_core::checkpoint::decode(bytes, &self.name)?;
        if history.len() > self.count.max(1) {
            return Err(SubsystemError::Failed(format!(
                "{}: the checkpointed history has {} samples, this model keeps {}",
                self.name,
                history.len(),
                self.count
            )));
        }
        self.history = history;
        self.hist_sums.iter_mut().for_each(|s| *s = None);
        self.touched.clear();
        Ok(())
    }
    fn end_step(
        &mut self,
        _s: &StateView,
        u: PortValues,
    ) -> std::result::Result<(), SubsystemError> {
        if self.count > 0 {
            let m = RigidMotion::read(&u.port(0)[..MOTION_LEN]);
            if self.history.is_empty() {
                // The rest state at t = 0.
                self.history.push_front([0.0; 3]);
            }
            self.history
                .push_front([m.velocity.x, m.velocity.z, m.angular_velocity.y]);
            self.history.truncate(self.count);
        }
        Ok(())
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, s: &StateView, u: PortValues, v: &mut [f64]) {
        let m = RigidMotion::read(&u.port(0)[..MOTION_LEN]);
        let Ok(t) = self.evaluate(&m, s.x, None, true) else {
            v.fill(f64::NAN);
            return;
        };
        let f = self.total(&t);
        for (k, part) in [f, t.buoyancy, t.added_mass, t.radiation, t.velocity]
            .iter()
            .enumerate()
        {
            v[3 * k..3 * k + 3].copy_from_slice(part);
        }
        v[15] = if self.out_of_grid { 1.0 } else { 0.0 };
    }
}
