//! Pose-dependent hydrodynamics of a floating platform section over a (heave, pitch) grid
//! (thesis 4.4.1.1-4.4.1.2): the `fwt-bvp2d` BEM at every pose, cached on disk under a content
//! hash of geometry and settings; per pose the buoyancy `Fb(ξ3, ξ5)`, λ∞ (Ogilvie) and the
//! 3x3 (surge, heave, pitch) radiation frequency response
//! `Kr(iω) = μ(ω) + iω (λ(ω) − λ∞)` (Eq. 2.4), identified by N4SID (Eq. 4.1-4.11) on the
//! scaled response `S Kr S`, `S = diag(1, 1, s5)` (thesis 4.4.1.3: `s5 = 0.1`), then
//! balanced (Eq. 4.15-4.19) and basis-corrected over the 2D grid (Eq. 4.20-4.21).
//!
//! Everything is per unit length of the section, about the reference point (the platform
//! reference point on the still-water line for the ITI barge, so the moments are those of the
//! 3D WAMIT model), in the DoF order (surge, heave, pitch). [`BargeModels`] is the shipped
//! model file; [`crate::platform`] turns it into a `Subsystem`.

use crate::balance::balanced_realisation;
use crate::coherence::{correct_bases, mac_against_reference};
use crate::error::{LpvError, Result};
use crate::grid::Grid;
use crate::local::{impulse_response, lambda_inf_ogilvie};
use faer::Mat;
use fwt_bvp2d::bem::BemSettings;
use fwt_bvp2d::geometry::{Pose, Section};
use fwt_bvp2d::sweep::{Method, solve_poses};
use fwt_ident::{C64, FrequencyResponse, N4sidOptions, StateSpace, n4sid};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of the pose-grid cache layout and of the BEM/post-processing it stores; part of
/// the content hash, so a change here invalidates old cache files.
const CACHE_VERSION: &str = "barge-pose-grid-v1";

/// A rectangular platform section (thesis 3.5, 4.4): width x height, `draft` below the
/// still-water line at zero pose, reference point on the still-water line at x = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BargeSpec {
    pub width: f64,
    pub height: f64,
    pub draft: f64,
    pub depth: f64,
    pub rho: f64,
    pub g: f64,
    /// Length of the 3D body along y (m): the strip scaling of the 2D per-unit-length values.
    pub strip_length: f64,
}

impl BargeSpec {
    /// The ITI barge: 40 m x 40 m x 10 m, 4 m draft, water depth 150 m, rho 1025, g 9.80665
    /// (the deck's values; the thesis' BEM cases use g = 9.81).
    pub fn iti_barge() -> Self {
        Self {
            width: 40.0,
            height: 10.0,
            draft: 4.0,
            depth: 150.0,
            rho: 1025.0,
            g: 9.80665,
            strip_length: 40.0,
        }
    }
    /// The 2D section, body origin = earth origin (still-water line, centreline).
    pub fn section(&self) -> Result<Section> {
        Section::rectangle(self.width, self.height, -self.draft, [0.0, 0.0])
            .map_err(|e| LpvError::InvalidInput(format!("barge section: {e}")))
    }
}

/// How the pose grid and its models are computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseGridSettings {
    /// Heave axis (m), increasing, containing 0.
    pub xi3: Vec<f64>,
    /// Pitch axis (rad), increasing, containing 0.
    pub xi5: Vec<f64>,
    pub bem: BemSettings,
    /// BEM frequencies (rad/s), increasing.
    pub omegas: Vec<f64>,
    /// Kernel duration (s) in Ogilvie's relation.
    pub kernel_duration: f64,
    /// Lowest frequency (rad/s) of the λ∞ average.
    pub ogilvie_min_omega: f64,
    /// States of the black-box models (thesis: 8).
    pub order: usize,
    /// Pitch scaling s5 of the identification (thesis 4.4.1.3: 0.1).
    pub pitch_scaling: f64,
    /// Levenberg-Marquardt iterations of the continuation refinement per node (the start
    /// node gets ten times as many); 0: no tracked family.
    #[serde(default = "default_track_iterations")]
    pub track_iterations: usize,
    /// Field points (x, z) (m) where the BEM also evaluates the radiation potentials
    /// (the gray box, [`crate::barge_physical`]); empty for the black box.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensors: Vec<[f64; 2]>,
}

fn default_track_iterations() -> usize {
    40
}

impl PoseGridSettings {
    /// The whole thesis grid (4.4.1.1): ξ3 = −2..2 m every 0.1 m, ξ5 = −10..10 deg every
    /// 0.5 deg (41 x 41 = 1681 poses), same BEM and frequencies as [`Self::thesis_restricted`].
    pub fn thesis_full(spec: &BargeSpec) -> Self {
        let mut s = Self::thesis_restricted(spec, 0.1, 0.5);
        s.xi3 = (0..=40)
            .map(|k| ((-2.0 + 0.1 * k as f64) * 1e9).round() / 1e9)
            .collect();
        s.xi5 = (0..=40)
            .map(|k| ((-10.0 + 0.5 * k as f64) * 1e9).round() / 1e9)
            .map(f64::to_radians)
            .collect();
        s
    }

    /// The thesis grid restricted to where the models are used (4.4.1.2): ξ3 = −2..0.6 m every
    /// `dxi3`, ξ5 = −8..8 deg every `dxi5_deg`; BEM on the 1 % mesh
    /// (`BemSettings::barge_one_percent`), 60 frequencies 0.05..3 rad/s, 8 states.
    pub fn thesis_restricted(spec: &BargeSpec, dxi3: f64, dxi5_deg: f64) -> Self {
        let axis = |lo: f64, hi: f64, d: f64| -> Vec<f64> {
            let n = ((hi - lo) / d + 1e-9).floor() as i64;
            (0..=n)
                .map(|k| lo + d * k as f64)
                .map(|v| (v * 1e9).round() / 1e9)
                .collect()
        };
        Self {
            xi3: axis(-2.0, 0.6, dxi3),
            xi5: axis(-8.0, 8.0, dxi5_deg)
                .into_iter()
                .map(f64::to_radians)
                .collect(),
            bem: BemSettings {
                rho: spec.rho,
                g: spec.g,
                ..BemSettings::barge_one_percent()
            },
            omegas: (1..=60).map(|k| 0.05 * k as f64).collect(),
            kernel_duration: 60.0,
            ogilvie_min_omega: 1.0,
            order: 8,
            pitch_scaling: 0.1,
            track_iterations: 40,
            sensors: Vec::new(),
        }
    }
}

/// The BEM results of one pose reduced to what the models need (per unit length).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseSample {
    pub xi3: f64,
    pub xi5: f64,
    /// Static buoyancy `[0, ρ g A, −ρ g A (xB − x0)]` at the pose (N/m, N/m, N m/m).
    pub buoyancy: [f64; 3],
    /// Hydrostatic stiffness (fwt-bvp2d, Eq. 3.59-3.62) at the pose.
    pub stiffness: [[f64; 3]; 3],
    /// λ_ij(ω) per frequency, (surge, heave, pitch).
    pub added_mass: Vec<[[f64; 3]; 3]>,
    /// μ_ij(ω) per frequency.
    pub damping: Vec<[[f64; 3]; 3]>,
    /// Radiation potentials per unit velocity at the settings' sensors, per frequency and
    /// sensor: re, im of (surge, heave, pitch) (m²/s per m/s or per rad/s); empty without
    /// sensors.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub potentials: Vec<Vec<[f64; 6]>>,
}

/// The pose grid: one [`PoseSample`] per node in the flat order of
/// `Grid::new(vec![xi3, xi5])` (ξ3 fastest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseGrid {
    pub key: String,
    pub spec: BargeSpec,
    pub settings: PoseGridSettings,
    pub samples: Vec<PoseSample>,
    /// Wall time of the BEM sweep when it was computed (s).
    pub build_seconds: f64,
}

/// 64-bit FNV-1a of a byte string, as 16 hex digits.
fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Content hash of what the BEM sweep depends on: geometry, poses, frequencies and BEM
/// settings, with the cache layout version (not the identification settings, which are
/// applied after the cache).
pub fn content_key(spec: &BargeSpec, settings: &PoseGridSettings) -> Result<String> {
    let text = serde_json::to_string(&(
        CACHE_VERSION,
        spec,
        &settings.xi3,
        &settings.xi5,
        &settings.omegas,
        &settings.bem,
    ))
    .map_err(|e| LpvError::InvalidInput(format!("settings not serialisable: {e}")))?;
    // Sensors enter the hash only when there are any, so the black-box keys are unchanged.
    let text = if settings.sensors.is_empty() {
        text
    } else {
        format!(
            "{text}{}",
            serde_json::to_string(&settings.sensors)
                .map_err(|e| LpvError::InvalidInput(format!("sensors: {e}")))?
        )
    };
    Ok(fnv1a64(text.as_bytes()))
}

fn check_axis(name: &str, a: &[f64]) -> Result<()> {
    if a.len() < 2 || a.windows(2).any(|p| !(p[1] > p[0])) || a.iter().any(|v| !v.is_finite()) {
        return Err(LpvError::InvalidInput(format!(
            "{name}: at least two finite, strictly increasing values expected, found {a:?}"
        )));
    }
    if !a.iter().any(|v| v.abs() < 1e-12) {
        return Err(LpvError::InvalidInput(format!(
            "{name}: the equilibrium pose 0 must be a grid value, found {a:?}"
        )));
    }
    Ok(())
}

/// The BEM sweep over all grid poses (rayon over poses), uncached.
pub fn compute_pose_grid(spec: &BargeSpec, settings: &PoseGridSettings) -> Result<PoseGrid> {
    check_axis("xi3", &settings.xi3)?;
    check_axis("xi5", &settings.xi5)?;
    let start = std::time::Instant::now();
    let grid = Grid::new(vec![settings.xi3.clone(), settings.xi5.clone()])?;
    let poses: Vec<Pose> = (0..grid.len())
        .map(|f| {
            let n = grid.node(f);
            Pose {
                xi1: 0.0,
                xi3: n[0],
                xi5: n[1],
            }
        })
        .collect();
    let section = spec.section()?;
    let results = solve_poses(
        &section,
        &poses,
        spec.depth,
        &Method::Bem(settings.bem.clone()),
        &settings.omegas,
        &settings.sensors,
    );
    let samples = results
        .into_iter()
        .zip(&poses)
        .map(|(r, p)| pose_sample(r, p))
        .collect::<Result<Vec<_>>>()?;
    Ok(PoseGrid {
        key: content_key(spec, settings)?,
        spec: spec.clone(),
        settings: settings.clone(),
        samples,
        build_seconds: start.elapsed().as_secs_f64(),
    })
}

/// One BEM result reduced to a [`PoseSample`].
pub(crate) fn pose_sample(
    r: fwt_bvp2d::error::Result<fwt_bvp2d::sweep::PoseResult>,
    p: &Pose,
) -> Result<PoseSample> {
    let r = r.map_err(|e| {
        LpvError::Numerical(format!(
            "BEM at xi3 = {} m, xi5 = {:.3} deg: {e}",
            p.xi3,
            p.xi5.to_degrees()
        ))
    })?;
    Ok(PoseSample {
        xi3: p.xi3,
        xi5: p.xi5,
        buoyancy: r.hydrostatics.buoyancy,
        stiffness: r.hydrostatics.stiffness,
        added_mass: r.coefficients.iter().map(|c| c.added_mass).collect(),
        damping: r.coefficients.iter().map(|c| c.damping).collect(),
        potentials: r
            .sensors
            .iter()
            .map(|per_freq| {
                per_freq
                    .iter()
                    .map(|v| [v[0].re, v[0].im, v[1].re, v[1].im, v[2].re, v[2].im])
                    .collect()
            })
            .collect(),
    })
}

/// Where the cache file of these settings lives in `cache_dir`.
pub fn cache_path(
    cache_dir: &Path,
    spec: &BargeSpec,
    settings: &PoseGridSettings,
) -> Result<PathBuf> {
    Ok(cache_dir.join(format!("pose_grid_{}.json", content_key(spec, settings)?)))
}

/// The pose grid from `cache_dir` if a file of the same content hash is there (and its
/// stored spec and settings equal the requested ones), else computed and written there.
/// Returns the grid and whether it came from the cache.
pub fn pose_grid_cached(
    spec: &BargeSpec,
    settings: &PoseGridSettings,
    cache_dir: &Path,
) -> Result<(PoseGrid, bool)> {
    let path = cache_path(cache_dir, spec, settings)?;
    let file_err = |message: String| LpvError::File {
        path: path.display().to_string(),
        message,
    };
    if path.exists() {
        let g: PoseGrid = crate::models::load_json(&path, "pose-grid cache")?;
        let same = g.spec == *spec
            && g.settings.xi3 == settings.xi3
            && g.settings.xi5 == settings.xi5
            && g.settings.omegas == settings.omegas
            && g.settings.bem == settings.bem
            && g.settings.sensors == settings.sensors
            && g.samples.len() == settings.xi3.len() * settings.xi5.len();
        if same {
            // The identification settings are the caller's.
            let mut g = g;
            g.settings = settings.clone();
            g.key = content_key(spec, settings)?;
            return Ok((g, true));
        }
        // Same hash, different content: never use it.
        return Err(file_err(
            "cache file of this content hash holds other settings (hash collision or edited file)"
                .into(),
        ));
    }
    let g = compute_pose_grid(spec, settings)?;
    std::fs::create_dir_all(cache_dir).map_err(|e| file_err(e.to_string()))?;
    let text = serde_json::to_string(&g).map_err(|e| file_err(e.to_string()))?;
    std::fs::write(&path, text).map_err(|e| file_err(e.to_string()))?;
    Ok((g, false))
}

/// A MIMO `[A, B, C]` (D = 0), row-major, serialisable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mimo {
    pub states: usize,
    pub inputs: usize,
    pub outputs: usize,
    /// A (states x states), B (states x inputs), C (outputs x states), each row-major.
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
}

impl Mimo {
    pub fn from_model(m: &StateSpace) -> Self {
        let (n, mi, p) = (m.n_states(), m.n_inputs(), m.n_outputs());
        Self {
            states: n,
            inputs: mi,
            outputs: p,
            a: (0..n * n).map(|k| m.a[(k / n, k % n)]).collect(),
            b: (0..n * mi).map(|k| m.b[(k / mi, k % mi)]).collect(),
            c: (0..p * n).map(|k| m.c[(k / n, k % n)]).collect(),
        }
    }
    pub fn to_model(&self) -> Result<StateSpace> {
        let (n, mi, p) = (self.states, self.inputs, self.outputs);
        if self.a.len() != n * n || self.b.len() != n * mi || self.c.len() != p * n {
            return Err(LpvError::Dimension(format!(
                "model of {n} states, {mi} inputs, {p} outputs with {} / {} / {} entries in A / B / C",
                self.a.len(),
                self.b.len(),
                self.c.len()
            )));
        }
        StateSpace::strictly_proper(
            Mat::from_fn(n, n, |i, j| self.a[i * n + j]),
            Mat::from_fn(n, mi, |i, j| self.b[i * mi + j]),
            Mat::from_fn(p, n, |i, j| self.c[i * n + j]),
        )
        .map_err(|e| LpvError::Numerical(format!("state-space model: {e}")))
    }
    /// A, B, C concatenated (for interpolation).
    pub fn flat(&self) -> Vec<f64> {
        let mut v = self.a.clone();
        v.extend(&self.b);
        v.extend(&self.c);
        v
    }
}

/// The 3x3 radiation response `Kr(iω) = μ + iω(λ − λ∞)` of one pose.
pub fn radiation_response(
    sample: &PoseSample,
    omegas: &[f64],
    lambda_inf: &[[f64; 3]; 3],
) -> Vec<[[C64; 3]; 3]> {
    omegas
        .iter()
        .enumerate()
        .map(|(k, &w)| {
            let mut m = [[C64::new(0.0, 0.0); 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] = C64::new(
                        sample.damping[k][i][j],
                        w * (sample.added_mass[k][i][j] - lambda_inf[i][j]),
                    );
                }
            }
            m
        })
        .collect()
}

/// λ∞ of every entry by Ogilvie's relation.
pub fn lambda_inf(sample: &PoseSample, settings: &PoseGridSettings) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let am: Vec<f64> = sample.added_mass.iter().map(|m| m[i][j]).collect();
            let dm: Vec<f64> = sample.damping.iter().map(|m| m[i][j]).collect();
            out[i][j] = lambda_inf_ogilvie(
                &settings.omegas,
                &am,
                &dm,
                settings.kernel_duration,
                settings.ogilvie_min_omega,
            );
        }
    }
    out
}

/// `S K S` with `S = diag(1, 1, s5)` (or its inverse scaling of a model: `B S⁻¹`, `S⁻¹ C`).
fn scaled(kr: &[[C64; 3]; 3], s5: f64) -> Mat<C64> {
    let s = [1.0, 1.0, s5];
    Mat::from_fn(3, 3, |i, j| kr[i][j] * (s[i] * s[j]))
}

fn unscale(m: &StateSpace, s5: f64) -> Result<StateSpace> {
    let s = [1.0, 1.0, s5];
    let n = m.n_states();
    StateSpace::strictly_proper(
        m.a.clone(),
        Mat::from_fn(n, 3, |i, j| m.b[(i, j)] / s[j]),
        Mat::from_fn(3, n, |i, j| m.c[(i, j)] / s[i]),
    )
    .map_err(|e| LpvError::Numerical(format!("unscaling: {e}")))
}

/// Relative error `‖K_model − K‖_F / ‖K‖_F` over the frequencies, on the scaled responses.
pub fn fit_error(model: &StateSpace, omegas: &[f64], kr: &[[[C64; 3]; 3]], s5: f64) -> f64 {
    let s = [1.0, 1.0, s5];
    let (mut num, mut den) = (0.0, 0.0);
    for (&w, k) in omegas.iter().zip(kr) {
        let h = model.freq_response(w);
        for i in 0..3 {
            for j in 0..3 {
                let sc = s[i] * s[j];
                num += ((h[(i, j)] - k[i][j]) * sc).norm_sqr();
                den += (k[i][j] * sc).norm_sqr();
            }
        }
    }
    (num / den).sqrt()
}

/// The tracked family (scaled models, real Jordan form): N4SID + real Jordan form at the node
/// next to the equilibrium in +ξ5 (where heave couples with surge and pitch, so that its pole
/// structure is that of the tilted poses), refined there; then breadth-first over the grid,
/// each node refined by joint Levenberg-Marquardt (`fwt_ident::refine::refine_joint`) from its
/// already fitted neighbour.
fn track_family(
    grid: &Grid,
    scaled: &[StateSpace],
    data: &[FrequencyResponse],
    s: &PoseGridSettings,
) -> Result<Vec<StateSpace>> {
    let i5 = s.xi5.iter().position(|v| *v > 1e-12).unwrap_or(0);
    let start = grid.nearest(&[0.0, s.xi5[i5]]);
    let weights = vec![1.0; s.omegas.len()];
    let ident =
        |e: fwt_ident::IdentError| LpvError::Numerical(format!("continuation refinement: {e}"));
    let (rj, modes) = fwt_ident::modal::real_jordan(&scaled[start]).map_err(ident)?;
    let first = fwt_ident::refine::refine_joint(
        &rj,
        &modes,
        &data[start],
        &weights,
        10 * s.track_iterations,
    )
    .map_err(ident)?;
    let mut out: Vec<Option<(StateSpace, Vec<fwt_ident::modal::Mode>)>> = vec![None; grid.len()];
    out[start] = Some((first.model, first.modes));
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(i) = queue.pop_front() {
        for j in grid.neighbours(i) {
            if out[j].is_some() {
                continue;
            }
            let (m, md) = out[i].clone().expect("queued nodes are fitted");
            let r =
                fwt_ident::refine::refine_joint(&m, &md, &data[j], &weights, s.track_iterations)
                    .map_err(ident)?;
            out[j] = Some((r.model, r.modes));
            queue.push_back(j);
        }
    }
    Ok(out
        .into_iter()
        .map(|o| o.expect("grid is connected").0)
        .collect())
}

/// Everything the simulation needs at one grid node (per unit length).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeModel {
    pub xi3: f64,
    pub xi5: f64,
    pub buoyancy: [f64; 3],
    pub stiffness: [[f64; 3]; 3],
    pub lambda_inf: [[f64; 3]; 3],
    /// μ_ij(ω) at the grid frequencies (for the impulse responses of the convolution).
    pub damping: Vec<[[f64; 3]; 3]>,
    /// N4SID as returned (unscaled to SI).
    pub raw: Mimo,
    /// The same model in the real Jordan form of `fwt_ident::modal::real_jordan`.
    pub raw_jordan: Mimo,
    /// Balanced realisation (of the scaled model, then unscaled) after the basis correction,
    /// of the tracked model.
    pub balanced: Mimo,
    /// Tracked model: real Jordan form refined by continuation from the already fitted
    /// neighbour (one pole structure over the whole grid); unscaled.
    pub tracked: Mimo,
    /// Relative fit error of the tracked model on the scaled Kr.
    pub tracked_fit_error: f64,
    /// Relative fit error of the identified model on the scaled Kr.
    pub fit_error: f64,
    /// Largest real part of the identified poles (1/s); negative = stable.
    pub max_pole_real: f64,
}

/// The shipped model file: grid axes, node models (flat order, ξ3 fastest), provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BargeModels {
    pub description: String,
    /// How the file was made (command, pose-grid content hash, build time).
    pub provenance: String,
    pub grid_key: String,
    pub spec: BargeSpec,
    pub settings: PoseGridSettings,
    pub xi3: Vec<f64>,
    pub xi5: Vec<f64>,
    pub omegas: Vec<f64>,
    pub nodes: Vec<NodeModel>,
    /// Nodes whose balanced model needed a sign flip or a swap relative to its parent.
    pub corrected_nodes: usize,
    /// Nodes whose rounding to a signed permutation was ambiguous.
    pub ambiguous_nodes: usize,
    /// Smallest best-MAC against the equilibrium pose over the grid (Eq. 4.45).
    pub min_mac: f64,
    /// Wall time of identification, balancing and correction (s).
    pub model_seconds: f64,
    /// Buoyancy and λ∞ on a wider (and possibly finer) grid than the radiation models: they
    /// are basis-free, so usable where the state-space models are not (thesis 4.4.1.2 keeps
    /// the radiation models inside ξ3 −2..0.65 m, ξ5 −8..8 deg).
    #[serde(default)]
    pub statics_wide: Option<WideStatics>,
}

/// Buoyancy and λ∞ per node of a (ξ3, ξ5) grid, flat order ξ3 fastest (per metre).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WideStatics {
    pub xi3: Vec<f64>,
    pub xi5: Vec<f64>,
    /// Pose-grid content hash they come from.
    pub grid_key: String,
    /// Fb (3) then λ∞ row-major (9) per node.
    pub values: Vec<[f64; 12]>,
}

impl WideStatics {
    /// From a pose grid (λ∞ by Ogilvie per entry, rayon over poses). The grid must contain
    /// the equilibrium pose; its values there equal those of the model grid's equilibrium
    /// node when both come from the same BEM settings.
    pub fn from_grid(pg: &PoseGrid) -> Result<Self> {
        use rayon::prelude::*;
        check_axis("xi3", &pg.settings.xi3)?;
        check_axis("xi5", &pg.settings.xi5)?;
        let values = pg
            .samples
            .par_iter()
            .map(|p| {
                let l = lambda_inf(p, &pg.settings);
                let mut v = [0.0; 12];
                v[..3].copy_from_slice(&p.buoyancy);
                for i in 0..3 {
                    for j in 0..3 {
                        v[3 + 3 * i + j] = l[i][j];
                    }
                }
                v
            })
            .collect();
        Ok(Self {
            xi3: pg.settings.xi3.clone(),
            xi5: pg.settings.xi5.clone(),
            grid_key: pg.key.clone(),
            values,
        })
    }
}

impl BargeModels {
    /// Identification, balancing and correction on a pose grid.
    pub fn build(pg: &PoseGrid, provenance: &str) -> Result<Self> {
        let start = std::time::Instant::now();
        let s = &pg.settings;
        let grid = Grid::new(vec![s.xi3.clone(), s.xi5.clone()])?;
        if pg.samples.len() != grid.len() {
            return Err(LpvError::Dimension(format!(
                "{} pose samples for a {}-node grid",
                pg.samples.len(),
                grid.len()
            )));
        }
        let per_node: Vec<(NodeModel, StateSpace, FrequencyResponse)> = {
            use rayon::prelude::*;
            pg.samples
                .par_iter()
                .map(|p| -> Result<(NodeModel, StateSpace, FrequencyResponse)> {
                    let linf = lambda_inf(p, s);
                    let kr = radiation_response(p, &s.omegas, &linf);
                    let data = FrequencyResponse::new(
                        s.omegas.clone(),
                        kr.iter().map(|k| scaled(k, s.pitch_scaling)).collect(),
                    )
                    .map_err(|e| LpvError::Numerical(format!("Kr data: {e}")))?;
                    let id = n4sid(&data, &N4sidOptions::with_order(s.order)).map_err(|e| {
                        LpvError::Numerical(format!(
                            "N4SID at xi3 = {} m, xi5 = {:.2} deg: {e}",
                            p.xi3,
                            p.xi5.to_degrees()
                        ))
                    })?;
                    let scaled_model = id.model;
                    let raw = unscale(&scaled_model, s.pitch_scaling)?;
                    let (rj, _) = fwt_ident::modal::real_jordan(&raw)
                        .map_err(|e| LpvError::Numerical(format!("real Jordan form: {e}")))?;
                    let eig = crate::coherence::modes(&raw.a)?.0;
                    let max_pole_real = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
                    let node = NodeModel {
                        xi3: p.xi3,
                        xi5: p.xi5,
                        buoyancy: p.buoyancy,
                        stiffness: p.stiffness,
                        lambda_inf: linf,
                        damping: p.damping.clone(),
                        fit_error: fit_error(&raw, &s.omegas, &kr, s.pitch_scaling),
                        raw: Mimo::from_model(&raw),
                        raw_jordan: Mimo::from_model(&rj),
                        balanced: Mimo::from_model(&raw), // replaced after the correction
                        tracked: Mimo::from_model(&raw),  // replaced after the continuation
                        tracked_fit_error: f64::NAN,
                        max_pole_real,
                    };
                    Ok((node, scaled_model, data))
                })
                .collect::<Result<Vec<_>>>()?
        };
        let mut nodes = Vec::with_capacity(per_node.len());
        let mut scaled_models = Vec::with_capacity(per_node.len());
        let mut datas = Vec::with_capacity(per_node.len());
        for (n, m, d) in per_node {
            nodes.push(n);
            scaled_models.push(m);
            datas.push(d);
        }
        let reference = grid.nearest(&[0.0, 0.0]);
        // Continuation: N4SID at the start node gives the pole structure (number of real poles
        // and pairs); every other node is refined from its already fitted neighbour in real
        // Jordan form, so the structure and the state basis move continuously over the grid.
        let tracked = track_family(&grid, &scaled_models, &datas, s)?;
        let mut balanced_scaled = Vec::with_capacity(nodes.len());
        for (k, node) in nodes.iter_mut().enumerate() {
            let t = unscale(&tracked[k], s.pitch_scaling)?;
            let kr = radiation_response(&pg.samples[k], &s.omegas, &node.lambda_inf);
            node.tracked_fit_error = fit_error(&t, &s.omegas, &kr, s.pitch_scaling);
            node.tracked = Mimo::from_model(&t);
            let bal = balanced_realisation(&tracked[k]).map_err(|e| {
                LpvError::Numerical(format!(
                    "balancing at xi3 = {} m, xi5 = {:.2} deg: {e}",
                    node.xi3,
                    node.xi5.to_degrees()
                ))
            })?;
            balanced_scaled.push(bal.model);
        }
        let (coherent, report) = correct_bases(&grid, &balanced_scaled, reference, 0.5)?;
        for (node, m) in nodes.iter_mut().zip(&coherent) {
            node.balanced = Mimo::from_model(&unscale(m, s.pitch_scaling)?);
        }
        let mac = mac_against_reference(&coherent, reference)?;
        Ok(Self {
            description: format!(
                "2D section {} m x {} m, draft {} m, depth {} m, strip length {} m: pose grid xi3 {:.2}..{:.2} m ({} values), xi5 {:.2}..{:.2} deg ({} values), {} states",
                pg.spec.width,
                pg.spec.height,
                pg.spec.draft,
                pg.spec.depth,
                pg.spec.strip_length,
                s.xi3[0],
                s.xi3[s.xi3.len() - 1],
                s.xi3.len(),
                s.xi5[0].to_degrees(),
                s.xi5[s.xi5.len() - 1].to_degrees(),
                s.xi5.len(),
                s.order
            ),
            provenance: provenance.to_string(),
            grid_key: pg.key.clone(),
            spec: pg.spec.clone(),
            settings: s.clone(),
            xi3: s.xi3.clone(),
            xi5: s.xi5.clone(),
            omegas: s.omegas.clone(),
            nodes,
            corrected_nodes: report
                .iter()
                .filter(|r| !r.rounding.permutation.is_identity())
                .count(),
            ambiguous_nodes: report.iter().filter(|r| r.rounding.ambiguous).count(),
            min_mac: mac.iter().copied().fold(f64::INFINITY, f64::min),
            model_seconds: start.elapsed().as_secs_f64(),
            statics_wide: None,
        })
    }

    /// Flat index of the equilibrium node (ξ3 = 0, ξ5 = 0).
    pub fn reference(&self) -> usize {
        let i = self.xi3.iter().position(|v| v.abs() < 1e-12).unwrap_or(0);
        let j = self.xi5.iter().position(|v| v.abs() < 1e-12).unwrap_or(0);
        i + self.xi3.len() * j
    }

    /// The 3x3 impulse response k_ij(m dt), m = 0..count, of node `node`.
    pub fn kernel(&self, node: usize, dt: f64, count: usize) -> Vec<[f64; 9]> {
        let mut out = vec![[0.0; 9]; count];
        let n = &self.nodes[node];
        for i in 0..3 {
            for j in 0..3 {
                let dm: Vec<f64> = n.damping.iter().map(|m| m[i][j]).collect();
                for (k, v) in impulse_response(&self.omegas, &dm, dt, count)
                    .into_iter()
                    .enumerate()
                {
                    out[k][3 * i + j] = v;
                }
            }
        }
        out
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        crate::models::save_json(self, path)
    }

    /// Reads a file written by [`BargeModels::save`], checking its sizes.
    pub fn load(path: &Path) -> Result<Self> {
        let err = |message: String| LpvError::File {
            path: path.display().to_string(),
            message,
        };
        let m: Self = crate::models::load_json(path, "barge model")?;
        check_axis("xi3", &m.xi3).map_err(|e| err(e.to_string()))?;
        check_axis("xi5", &m.xi5).map_err(|e| err(e.to_string()))?;
        if m.nodes.len() != m.xi3.len() * m.xi5.len() {
            return Err(err(format!(
                "{} nodes for a {} x {} grid",
                m.nodes.len(),
                m.xi3.len(),
                m.xi5.len()
            )));
        }
        if let Some(w) = &m.statics_wide {
            check_axis("statics_wide.xi3", &w.xi3).map_err(|e| err(e.to_string()))?;
            check_axis("statics_wide.xi5", &w.xi5).map_err(|e| err(e.to_string()))?;
            if w.values.len() != w.xi3.len() * w.xi5.len() {
                return Err(err(format!(
                    "statics_wide: {} values for a {} x {} grid",
                    w.values.len(),
                    w.xi3.len(),
                    w.xi5.len()
                )));
            }
        }
        let n = m.nodes[0].balanced.states;
        for (k, node) in m.nodes.iter().enumerate() {
            for (name, mm) in [
                ("raw", &node.raw),
                ("raw_jordan", &node.raw_jordan),
                ("balanced", &node.balanced),
                ("tracked", &node.tracked),
            ] {
                if mm.states != n || mm.inputs != 3 || mm.outputs != 3 || mm.to_model().is_err() {
                    return Err(err(format!(
                        "node {k}: {name} model is not {n} states, 3 inputs, 3 outputs"
                    )));
                }
            }
            if node.damping.len() != m.omegas.len() {
                return Err(err(format!(
                    "node {k}: {} damping matrices for {} frequencies",
                    node.damping.len(),
                    m.omegas.len()
                )));
            }
        }
        Ok(m)
    }
}
