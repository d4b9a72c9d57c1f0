//! The case file of `fwt-sim run`: TOML, SI units unless a key says otherwise (angles of the
//! initial pose in degrees), every number optionally given with a unit as a string
//! (`pitch = "4 deg"`), paths relative to the case file. `--set dotted.key=value` overrides any
//! value before validation. Every field is documented here; `docs/case-format.md` lists them.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::coordinator::FirstOrderScheme;
use crate::quantity::{Dimension, Quantity};

/// A case-file problem, naming the file and the key.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {key}: {message}")]
pub struct CaseError {
    pub file: PathBuf,
    pub key: String,
    pub message: String,
}

fn err(file: &Path, key: &str, message: impl Into<String>) -> CaseError {
    CaseError {
        file: file.to_path_buf(),
        key: key.to_string(),
        message: message.into(),
    }
}

/// The whole case.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// One line describing the case (written into the `.out` header).
    #[serde(default)]
    pub description: String,
    pub simulation: SimulationSection,
    #[serde(default)]
    pub integrator: IntegratorSection,
    #[serde(default)]
    pub environment: EnvironmentSection,
    /// Required unless `[body2d]` is given.
    pub structure: Option<StructureSection>,
    #[serde(default)]
    pub initial: InitialSection,
    /// A 2D floating section with pose-dependent hydrodynamics (thesis chapter 4); its keys are
    /// defined and checked by `fwt_lpv::case`.
    pub body2d: Option<toml::Table>,
    pub hydro: Option<HydroSection>,
    pub mooring: Option<MooringSection>,
    /// Irregular waves (needs `[hydro]`): JONSWAP synthesis with a seed, or the components of
    /// a reference sea state read from file; drives the excitation and the drag members.
    pub waves: Option<WavesSection>,
    /// The rotor and drivetrain: makes the structure the rigid turbine of
    /// `fwt_struct::RigidTurbine` (platform, tower, nacelle, turning rotor, generator).
    pub rotor: Option<RotorSection>,
    /// How the platform moves: free (default), fixed, or prescribed.
    pub base_motion: Option<BaseMotionSection>,
    /// The blades' structural model (needs `[rotor]`): rigid line masses of the structure file
    /// (default) or flexible chains of Craig-Bampton substructures (`fwt_struct::FlexibleBlade`).
    pub blades: Option<BladesSection>,
    /// The tower's structural model (needs `[rotor]` or `[base_motion]` and a free base): rigid
    /// (default) or a flexible chain of Craig-Bampton substructures (`fwt_struct::FlexibleTower`).
    pub tower: Option<TowerSection>,
    /// Inflow (`fwt_aero::case::WindSection`: uniform, power_law, bts, kaimal); needs `[aero]`.
    pub wind: Option<fwt_aero::case::WindSection>,
    /// Rotor aerodynamics on the moving rotor; needs `[rotor]` and `[wind]`.
    pub aero: Option<AeroSection>,
    /// The controller (`fwt_control::ControllerConfig`: native ROSCO or a DISCON library);
    /// needs `[aero]` and a free rotor.
    pub control: Option<fwt_control::ControllerConfig>,
}

/// `[rotor]`: drivetrain figures and the rotor's initial state (geometry and mass come from the
/// structure file's `[rotor]`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSection {
    /// Gearbox ratio, generator speed / rotor speed (ElastoDyn GBRatio).
    pub gearbox_ratio: f64,
    /// Generator inertia about the high-speed shaft (kg m^2, ElastoDyn GenIner).
    pub generator_inertia: f64,
    /// Generator efficiency, 0-1 (ServoDyn GenEff / 100); default 1.
    #[serde(default = "one")]
    pub generator_efficiency: f64,
    /// "free" (default: the azimuth is a degree of freedom) or "held" (constant speed).
    #[serde(default = "default_speed_mode")]
    pub speed: String,
    /// Initial (or held) rotor speed (rpm by default); default 0.
    pub initial_speed: Option<Quantity>,
    /// Initial azimuth of blade 1 (deg by default, 0 = up); default 0.
    pub initial_azimuth: Option<Quantity>,
    /// Blade pitch (deg by default): fixed without `[control]`, the initial pitch with it.
    pub pitch: Option<Quantity>,
    /// Generator torque on the high-speed shaft without `[control]` (N m); default 0.
    #[serde(default)]
    pub generator_torque: f64,
    /// Overrides of the structure file's shaft tilt and precone (deg by default, OpenFAST signs).
    pub shaft_tilt: Option<Quantity>,
    pub precone: Option<Quantity>,
    /// Apex height above the platform reference point (m by default), as the AeroDyn driver's
    /// HubHt: when given, the structure's Twr2Shft is replaced by the value that puts the apex
    /// there.
    pub hub_height: Option<Quantity>,
    /// Nacelle IMU position from the tower top (m): ElastoDyn NcIMUxn, NcIMUyn, NcIMUzn.
    #[serde(default)]
    pub imu_offset: [f64; 3],
    /// Drivetrain torsion (ElastoDyn DrTrDOF): spring (N m/rad) and damper (N m s/rad) on the
    /// low-speed shaft, DTTorSpr and DTTorDmp; absent: rigid drivetrain.
    pub drivetrain_stiffness: Option<f64>,
    pub drivetrain_damping: Option<f64>,
}

impl RotorSection {
    /// A parked rotor (held at zero speed, no drivetrain): what a case with `[base_motion]` but
    /// no `[rotor]` gets.
    pub fn parked() -> Self {
        RotorSection {
            gearbox_ratio: 1.0,
            generator_inertia: 0.0,
            generator_efficiency: 1.0,
            speed: "held".into(),
            initial_speed: None,
            initial_azimuth: None,
            pitch: None,
            generator_torque: 0.0,
            shaft_tilt: None,
            precone: None,
            hub_height: None,
            imu_offset: [0.0; 3],
            drivetrain_stiffness: None,
            drivetrain_damping: None,
        }
    }
}

/// `[blades]`: the blade structural model. Keys (all settable with `--set blades.<key>=...`):
/// `model` (`"rigid"` default, `"flexible"`), the section files (`beamdyn_primary` and
/// `beamdyn_blade`, or `elastodyn_blade` with `beamdyn_blade` for the properties ElastoDyn's
/// file lacks), `elements_per_interval` (finite elements between consecutive stations),
/// `substructures` (floating-frame substructures per blade), `modes` (fixed-interface modes kept
/// per substructure: a fraction such as 0.125, the thesis' default, or `"all"`, or `modes_count`
/// for a count), `initial_deflection` (`"zero"` or `"static"`: the quasi-static deflection under
/// gravity and the rotor's motion at t = 0, as BeamDyn's `QuasiStaticInit`), `shear_deformation`
/// (`true` default: Timoshenko shear flexibility from BeamDyn's K11, K22; `false`:
/// Euler-Bernoulli), `torsional_stiffness_scale` (factor on GJ, default 1).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BladesSection {
    #[serde(default = "default_blade_model")]
    pub model: String,
    pub beamdyn_primary: Option<PathBuf>,
    pub beamdyn_blade: Option<PathBuf>,
    pub elastodyn_blade: Option<PathBuf>,
    #[serde(default = "default_one")]
    pub elements_per_interval: usize,
    #[serde(default = "default_substructures")]
    pub substructures: usize,
    /// A fraction in [0, 1] of each substructure's interior modes, or the string `"all"`.
    pub modes: Option<toml::Value>,
    /// A fixed number of modes per substructure (instead of `modes`).
    pub modes_count: Option<usize>,
    #[serde(default = "default_initial_deflection")]
    pub initial_deflection: String,
    /// Transverse shear flexibility from the BeamDyn blade's K11, K22 (Timoshenko); `false` is
    /// the thesis' Euler-Bernoulli element. Default true (ElastoDyn files have none either way).
    #[serde(default = "default_true")]
    pub shear_deformation: bool,
    /// Factor on the blades' torsional rigidity GJ (default 1); ElastoDyn's blades have no
    /// torsion DOF, so a like-for-like comparison with it makes them rigid in torsion (1000).
    #[serde(default = "default_one_f")]
    pub torsional_stiffness_scale: f64,
    /// An ElastoDyn blade without a BeamDyn file: the properties ElastoDyn's file lacks as
    /// stated ratios (`fwt_struct::readers::elastodyn::MissingBladeProperties::Ratios`):
    /// EA = `axial_per_bending` x max EI (1/m^2), GJ = `torsion_per_bending` x min EI,
    /// i_z = `polar_gyration_squared` (m^2) x rho. All three or none.
    pub axial_per_bending: Option<f64>,
    pub torsion_per_bending: Option<f64>,
    pub polar_gyration_squared: Option<f64>,
    /// Stiffness-proportional damping coefficients [axial, bending x, bending y, torsion] (s);
    /// default the BeamDyn file's (required without one).
    pub damping: Option<[f64; 4]>,
}

fn default_true() -> bool {
    true
}

/// `[tower]`: the tower's structural model. Keys (settable with `--set tower.<key>=...`): `model`
/// (`"rigid"` default, `"flexible"`), `elastodyn_tower` (the ElastoDyn tower file; EA, GJ and
/// inertias from the NREL 5-MW steel), `elements_per_interval`, `substructures` (default 11,
/// the thesis' tower), `modes` / `modes_count` as for `[blades]`, `damping` (stiffness-
/// proportional coefficients [axial, bending x, bending y, torsion] in s, default 0),
/// `torsional_stiffness_scale` (factor on GJ, default 1), `bending_stiffness_scale` (factor on
/// both EI, default 1); the yaw bearing as a DoF on the flexible tower's top: `yaw_stiffness`
/// (N m/rad) and `yaw_damping` (N m s/rad), ServoDyn's YawSpr and YawDamp, `yaw_neutral`
/// (YawNeut, deg by default, default 0) and `initial_yaw` (ElastoDyn NacYaw, deg by default,
/// default 0); without `yaw_stiffness` the bearing is rigid.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TowerSection {
    #[serde(default = "default_blade_model")]
    pub model: String,
    pub elastodyn_tower: Option<PathBuf>,
    #[serde(default = "default_one")]
    pub elements_per_interval: usize,
    #[serde(default = "default_tower_substructures")]
    pub substructures: usize,
    pub modes: Option<toml::Value>,
    pub modes_count: Option<usize>,
    #[serde(default)]
    pub damping: [f64; 4],
    /// Factor on the tower's torsional rigidity GJ; ElastoDyn's tower has no torsion DOF, so
    /// a like-for-like comparison with it makes the tower effectively rigid in torsion (1000).
    #[serde(default = "default_one_f")]
    pub torsional_stiffness_scale: f64,
    /// Factor on the bending rigidities EI (ElastoDyn's AdjFASt / AdjSSSt); default 1. Large
    /// values approach the rigid tower (a consistency check of the flexible one).
    #[serde(default = "default_one_f")]
    pub bending_stiffness_scale: f64,
    /// The yaw bearing (ElastoDyn YawDOF, ServoDyn YawSpr / YawDamp, YCMode 0): a spring and a
    /// damper about the tower-top axis between the tower top and the nacelle. Needs the flexible
    /// tower; absent: rigid bearing.
    pub yaw_stiffness: Option<f64>,
    pub yaw_damping: Option<f64>,
    pub yaw_neutral: Option<Quantity>,
    pub initial_yaw: Option<Quantity>,
}

fn default_one_f() -> f64 {
    1.0
}

fn default_tower_substructures() -> usize {
    11
}

fn default_blade_model() -> String {
    "rigid".into()
}
fn default_one() -> usize {
    1
}
fn default_substructures() -> usize {
    10
}
fn default_initial_deflection() -> String {
    "zero".into()
}

fn default_speed_mode() -> String {
    "free".into()
}

/// `[base_motion]`: how the platform moves.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseMotionSection {
    /// "free" (default), "fixed" (held at the `[initial]` pose), "planar" (surge, heave and
    /// pitch free; sway, roll and yaw held at the `[initial]` pose: thesis 4.4) or "prescribed".
    #[serde(default = "default_base_mode")]
    pub mode: String,
    /// Prescribed: an OpenFAST `.out` (or `.out.gz`) file whose PtfmSurge..PtfmYaw channels (m,
    /// deg) are replayed, relative to the case file.
    pub file: Option<PathBuf>,
    /// Prescribed: sinusoids per degree of freedom (`[base_motion.pitch]` etc.).
    pub surge: Option<SinusoidSection>,
    pub sway: Option<SinusoidSection>,
    pub heave: Option<SinusoidSection>,
    pub roll: Option<SinusoidSection>,
    pub pitch: Option<SinusoidSection>,
    pub yaw: Option<SinusoidSection>,
}

/// The values of `base_motion.mode` (checked when the case is read; `crate::turbine` builds them).
pub const BASE_MOTION_MODES: &[&str] = &["free", "fixed", "planar", "prescribed"];

fn default_base_mode() -> String {
    "free".into()
}

/// `mean + amplitude sin(2 pi frequency t + phase)`: lengths in m, angles in deg by default.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinusoidSection {
    pub amplitude: Quantity,
    /// Hz by default.
    pub frequency: Quantity,
    pub mean: Option<Quantity>,
    /// deg by default.
    pub phase: Option<Quantity>,
}

/// `[aero]`: the rotor aerodynamics (`fwt-aero`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroSection {
    /// Rotor definition: a project rotor TOML (e.g. `cases/nrel5mw/nrel5mw_rotor.toml`), or the
    /// same keys inline (`rotor = { n_blades = 3, hub_radius = 1.5, airfoils = [...],
    /// aerodyn_blade_file = "..." }`, paths relative to the case file; the deck import writes
    /// this form).
    pub rotor: RotorSpec,
    /// Air density (kg/m^3); default 1.225.
    #[serde(default = "default_air_density")]
    pub air_density: f64,
    /// Model switches (`fwt_aero::case::ModelSection`; defaults as AeroDyn's NREL 5-MW deck).
    #[serde(default)]
    pub model: fwt_aero::case::ModelSection,
    /// Blade-1 sections written as node channels, as spans from the blade root (m).
    #[serde(default)]
    pub node_spans: Vec<f64>,
}

/// `aero.rotor`: a file or an inline table.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum RotorSpec {
    File(PathBuf),
    Inline(toml::Table),
}

impl RotorSpec {
    /// Reads the rotor definition; `case_path` resolves relative paths.
    pub fn load(&self, case_path: &Path) -> Result<fwt_aero::blade::RotorDef, fwt_aero::AeroError> {
        let base = case_path.parent().unwrap_or(Path::new("."));
        match self {
            RotorSpec::File(p) => fwt_aero::blade::RotorDef::read_toml(&base.join(p)),
            RotorSpec::Inline(t) => fwt_aero::blade::RotorDef::from_table(t, base, case_path),
        }
    }

    /// What to name in messages: the file, or the case file's `aero.rotor` table.
    pub fn describe(&self, case_path: &Path) -> String {
        match self {
            RotorSpec::File(p) => case_path
                .parent()
                .unwrap_or(Path::new("."))
                .join(p)
                .display()
                .to_string(),
            RotorSpec::Inline(_) => format!("{} [aero.rotor]", case_path.display()),
        }
    }
}

fn default_air_density() -> f64 {
    1.225
}

/// `[simulation]`
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Simulated time (s).
    pub duration: Quantity,
    /// Integration step (s); default 0.0125 (as OpenFAST).
    pub dt: Option<Quantity>,
    /// Output interval (s), an integer multiple of `dt`; default `dt`.
    pub output_dt: Option<Quantity>,
    /// Result formats among "out" (OpenFAST text), "outb" (OpenFAST binary, FileFmtID 4 as
    /// OpenFAST v5 writes it), "csv", "mcap"; default "out", "csv", "mcap".
    pub outputs: Option<Vec<String>>,
    /// Structural fidelity preset (see [`apply_fidelity`]): "rigid", "flexible_tower",
    /// "flexible"; absent or "case": the `[tower]`, `[blades]` and `[rotor]` sections as given.
    pub fidelity: Option<String>,
}

/// `[integrator]`
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSection {
    /// Generalized-alpha spectral radius at infinite frequency (0..1); default 0.9.
    #[serde(default = "default_rho")]
    pub rho_inf: f64,
    /// "bdf2" (default) or "trapezoidal" for first-order states.
    #[serde(default = "default_scheme")]
    pub first_order: FirstOrderScheme,
    /// Newton tolerance on scaled increments and residuals; default 1e-6.
    #[serde(default = "default_tol")]
    pub tolerance: f64,
    /// Newton iterations per step before the step is retried or the run stops; default 20.
    #[serde(default = "default_iter")]
    pub max_iterations: usize,
    /// A failed step is retried as two halves, recursively, down to dt / 2^max_step_halvings;
    /// 0 stops at the first failure. Default 4.
    #[serde(default = "default_halvings")]
    pub max_step_halvings: usize,
    /// Every n-th step confirms its Newton convergence by a residual evaluation; the others
    /// are accepted on the predicted error (`IntegratorSettings::verify_every`). 1: every step.
    /// Default 4.
    #[serde(default = "default_verify_every")]
    pub verify_every: usize,
    /// A stale Newton matrix of a turning rotor is used as the matrix of the rotor turned by the
    /// azimuth change since it was factored (`IntegratorSettings::rotate_stale_matrix`).
    /// Default true.
    #[serde(default = "default_true")]
    pub rotate_stale_matrix: bool,
    /// Dense Newton matrices of 128 unknowns or more factored in single precision
    /// (`IntegratorSettings::single_precision_factors`). Default true.
    #[serde(default = "default_true")]
    pub single_precision_factors: bool,
}

fn default_halvings() -> usize {
    4
}

fn default_verify_every() -> usize {
    4
}

fn default_rho() -> f64 {
    0.9
}
fn default_scheme() -> FirstOrderScheme {
    FirstOrderScheme::Bdf2
}
fn default_tol() -> f64 {
    1e-6
}
fn default_iter() -> usize {
    20
}

impl Default for IntegratorSection {
    fn default() -> Self {
        IntegratorSection {
            rho_inf: 0.9,
            first_order: FirstOrderScheme::Bdf2,
            tolerance: 1e-6,
            max_iterations: 20,
            max_step_halvings: 4,
            verify_every: 4,
            rotate_stale_matrix: true,
            single_precision_factors: true,
        }
    }
}

/// `[environment]`
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSection {
    /// Gravitational acceleration (m/s^2); default 9.80665.
    #[serde(default = "default_g")]
    pub gravity: f64,
    /// Water density (kg/m^3); default 1025.
    #[serde(default = "default_rho_w")]
    pub water_density: f64,
    /// Water depth (m); default 200.
    #[serde(default = "default_depth")]
    pub water_depth: f64,
}

fn default_g() -> f64 {
    9.80665
}
fn default_rho_w() -> f64 {
    1025.0
}
fn default_depth() -> f64 {
    200.0
}

impl Default for EnvironmentSection {
    fn default() -> Self {
        EnvironmentSection {
            gravity: 9.80665,
            water_density: 1025.0,
            water_depth: 200.0,
        }
    }
}

/// `[structure]`
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureSection {
    /// Mass properties file (TOML, `fwt_struct::TurbineMassInput`: `[platform]`, `[tower]`,
    /// `[nacelle]`, `[rotor]`), relative to the case file.
    pub file: Option<PathBuf>,
    /// Or the same four tables inline (`[structure.platform]`, ...; the deck import writes
    /// this form).
    pub platform: Option<toml::Value>,
    pub tower: Option<toml::Value>,
    pub nacelle: Option<toml::Value>,
    pub rotor: Option<toml::Value>,
}

/// `[initial]`: initial platform displacement. Translations in m, rotations in deg.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    pub surge: Option<Quantity>,
    pub sway: Option<Quantity>,
    pub heave: Option<Quantity>,
    pub roll: Option<Quantity>,
    pub pitch: Option<Quantity>,
    pub yaw: Option<Quantity>,
}

/// `[hydro]`: linear potential-flow platform hydrodynamics (HydroDyn-like).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydroSection {
    /// Root of the WAMIT files (`<root>.1`, `.3`, `.hst`), relative to the case file.
    pub potential_file: PathBuf,
    /// WAMIT length scale (m); default 1.
    #[serde(default = "one")]
    pub wamit_ulen: f64,
    /// Displaced volume at the undisplaced position (m^3).
    pub displaced_volume: f64,
    /// Horizontal centre of buoyancy (m); default [0, 0].
    #[serde(default)]
    pub centre_of_buoyancy_xy: [f64; 2],
    /// "convolution" (default), "state-space" or "none".
    #[serde(default = "default_radiation")]
    pub radiation: String,
    /// Convolution kernel truncation time (s); default 60.
    pub kernel_t_max: Option<Quantity>,
    /// Convolution kernel sampling step (s); default the integration step.
    pub kernel_dt: Option<Quantity>,
    /// For "state-space": a HydroDyn `.ss` file (e.g. written by `fwt-sim ident`); when absent the
    /// model is realised from the convolution kernel (ERA) with `state_space_order` states.
    pub state_space_file: Option<PathBuf>,
    /// States per coupled DoF group of the ERA realisation; default that of
    /// `fwt_hydro::statespace::EraSettings` (40).
    pub state_space_order: Option<usize>,
    /// Viscous-drag members (HydroDyn Morison members with `PropPot = TRUE`: drag only),
    /// `[[hydro.drag_members]]`; default none.
    #[serde(default)]
    pub drag_members: Vec<DragMemberSection>,
    /// Geometrically nonlinear hydrodynamics added to the linear model as a pose-dependent
    /// correction (`fwt_lpv::platform`, thesis 4.4): "partly_nonlinear", "nonlinear_conv",
    /// "lpv_balanced", "lpv_tracked", "lpv_raw_jordan", "lpv_raw" or "lpv_physical" (the gray
    /// box); default none (the linear model).
    pub nonlinear: Option<String>,
    /// Pose-grid model file (`fwt_lpv::barge::BargeModels`) of `nonlinear`; default
    /// `hydro/barge_lpv.json` next to the case.
    pub nonlinear_models: Option<PathBuf>,
    /// `nonlinear = "lpv_physical"` only: the gray-box radiation models
    /// (`fwt_lpv::barge_physical::BargePhysicalModels`); default
    /// `hydro/barge_lpv_physical.json` next to the case.
    pub nonlinear_physical_models: Option<PathBuf>,
    /// Add the velocity-squared force of the pose-dependent added mass; default false.
    #[serde(default)]
    pub nonlinear_velocity_terms: bool,
    /// Beyond the pose grid: "clamp" (default) or "error".
    pub nonlinear_out_of_grid: Option<String>,
}

/// `[[hydro.drag_members]]`: a straight cylinder loaded by quadratic drag of the relative
/// velocity (`fwt_hydro::drag`), strip-integrated as HydroDyn.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragMemberSection {
    /// Start joint `[x, y, z]` (m) at the undisplaced position relative to the platform
    /// reference point (HydroDyn joint coordinates), z up from the still-water level.
    pub start: [f64; 3],
    /// End joint (m).
    pub end: [f64; 3],
    /// Outer diameter (m).
    pub diameter: f64,
    /// Transverse drag coefficient (HydroDyn `Cd`).
    pub cd_transverse: f64,
    /// Drag coefficient of each end plate in the water (HydroDyn joint `AxCd`, `AxFDMod = 0`:
    /// 1/4 rho AxCd A |v_n| v_n per plate); default 0.
    #[serde(default)]
    pub cd_axial: f64,
    /// Number of strips (equal elements); default `ceil(length / 0.5 m)` (HydroDyn
    /// `MDivSize = 0.5`).
    pub strips: Option<usize>,
}

impl DragMemberSection {
    /// The number of strips in use.
    pub fn strip_count(&self) -> usize {
        self.strips.unwrap_or_else(|| {
            let l = (0..3)
                .map(|i| (self.end[i] - self.start[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            ((l / 0.5 - 1e-9).ceil() as usize).max(1)
        })
    }
}

/// `[waves]`: long-crested irregular waves. Either a JONSWAP / Pierson-Moskowitz synthesis
/// (`hs`, `tp`, ...) or `components = "file"` (exclusive).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavesSection {
    /// A `*_wave_components.csv` (SeaState's complex DFT of the elevation at the origin, see
    /// `fwt_hydro::wave_components`), relative to the case file.
    pub components: Option<PathBuf>,
    /// For `components`: SeaState's FFT size `N = WaveTMax / WaveDT` of the `2/N`
    /// normalisation; default the file's `N = ...` comment.
    pub fft_points: Option<usize>,
    /// Significant wave height (m) of the synthesis.
    pub hs: Option<Quantity>,
    /// Peak period (s) of the synthesis.
    pub tp: Option<Quantity>,
    /// JONSWAP peak-shape factor (1 = Pierson-Moskowitz); default the IEC value from Hs, Tp.
    pub gamma: Option<f64>,
    /// Lower end of the synthesised band (rad/s by default); default 0.1 (SeaState WvLowCOff).
    pub omega_min: Option<Quantity>,
    /// Upper end of the band (rad/s by default); default 4.0 (SeaState WvHiCOff).
    pub omega_max: Option<Quantity>,
    /// Number of components across the band (frequency step `(max - min) / count`; the record
    /// repeats after `2 pi / step`); default 2000.
    pub count: Option<usize>,
    /// Seed of the random phases; default 0.
    pub seed: Option<u64>,
    /// Propagation direction (deg by default, 0 = towards +x); default 0, or the file's
    /// direction for `components` (a different value is refused).
    pub heading: Option<Quantity>,
    /// Excitation model: "frequency" (default: synthesis from the WAMIT `.3` file, thesis
    /// Eq. 2.5, HydroDyn `ExctnMod = 1`) or "state_space" (the identified model of
    /// `excitation_file`, HydroDyn `ExctnMod = 2`).
    #[serde(default = "default_excitation")]
    pub excitation: String,
    /// For "state_space": a HydroDyn `.ssexctn` file (e.g. written by `fwt-sim ident`), relative
    /// to the case file; its wave direction must be the heading of the sea.
    pub excitation_file: Option<PathBuf>,
}

fn default_excitation() -> String {
    "frequency".into()
}

/// The sea of `[waves]`, numbers in SI units.
#[derive(Clone, Debug, PartialEq)]
pub enum WaveSpec {
    /// JONSWAP random-phase synthesis on `w_k = k d_omega` in `[omega_min, omega_max]`.
    Jonswap {
        hs: f64,
        tp: f64,
        gamma: Option<f64>,
        omega_min: f64,
        omega_max: f64,
        d_omega: f64,
        seed: u64,
    },
    /// Components from file (resolved path).
    Components {
        file: PathBuf,
        fft_points: Option<usize>,
    },
}

impl WavesSection {
    /// The sea in SI units, and the heading (rad) if given; checks every key.
    pub fn resolve(&self, path: &Path) -> Result<(WaveSpec, Option<f64>), CaseError> {
        let heading = self
            .heading
            .as_ref()
            .map(|q| q.to_si(Dimension::Angle, "deg"))
            .transpose()
            .map_err(|m| err(path, "waves.heading", m))?;
        if let Some(h) = heading {
            finite(path, "waves.heading", h)?;
        }
        match (self.excitation.as_str(), &self.excitation_file) {
            ("frequency", None) => {}
            ("frequency", Some(_)) => {
                return Err(err(
                    path,
                    "waves.excitation_file",
                    "applies only with waves.excitation = \"state_space\"",
                ));
            }
            ("state_space", None) => {
                return Err(err(
                    path,
                    "waves.excitation_file",
                    "missing: waves.excitation = \"state_space\" needs a .ssexctn file",
                ));
            }
            ("state_space", Some(f)) => {
                if !resolve(path, f).is_file() {
                    return Err(err(
                        path,
                        "waves.excitation_file",
                        format!("file {} not found", resolve(path, f).display()),
                    ));
                }
            }
            (other, _) => {
                return Err(err(
                    path,
                    "waves.excitation",
                    format!("unknown model `{other}`: expected frequency or state_space"),
                ));
            }
        }
        let synthesis_keys = [
            ("waves.hs", self.hs.is_some()),
            ("waves.tp", self.tp.is_some()),
            ("waves.gamma", self.gamma.is_some()),
            ("waves.omega_min", self.omega_min.is_some()),
            ("waves.omega_max", self.omega_max.is_some()),
            ("waves.count", self.count.is_some()),
            ("waves.seed", self.seed.is_some()),
        ];
        if let Some(file) = &self.components {
            if let Some((key, _)) = synthesis_keys.iter().find(|(_, given)| *given) {
                return Err(err(
                    path,
                    key,
                    "does not apply with waves.components (the sea comes from the file)",
                ));
            }
            let file = resolve(path, file);
            if !file.is_file() {
                return Err(err(
                    path,
                    "waves.components",
                    format!("file {} not found", file.display()),
                ));
            }
            if self.fft_points == Some(0) {
                return Err(err(path, "waves.fft_points", "must be positive"));
            }
            return Ok((
                WaveSpec::Components {
                    file,
                    fft_points: self.fft_points,
                },
                heading,
            ));
        }
        if self.fft_points.is_some() {
            return Err(err(
                path,
                "waves.fft_points",
                "applies only with waves.components",
            ));
        }
        let need = |key: &str, q: &Option<Quantity>, dim: Dimension, unit: &str| {
            let q = q.as_ref().ok_or_else(|| {
                err(
                    path,
                    key,
                    "missing: [waves] needs either components = \"file\" or hs and tp",
                )
            })?;
            let v = q.to_si(dim, unit).map_err(|m| err(path, key, m))?;
            positive(path, key, v)
        };
        let hs = need("waves.hs", &self.hs, Dimension::Length, "m")?;
        let tp = need("waves.tp", &self.tp, Dimension::Time, "s")?;
        if let Some(g) = self.gamma
            && !(g.is_finite() && g >= 1.0)
        {
            return Err(err(path, "waves.gamma", format!("must be >= 1, got {g}")));
        }
        let omega_min = q_si(
            path,
            "waves.omega_min",
            &self.omega_min,
            Dimension::AngularVelocity,
            "rad/s",
            0.1,
        )?;
        let omega_max = q_si(
            path,
            "waves.omega_max",
            &self.omega_max,
            Dimension::AngularVelocity,
            "rad/s",
            4.0,
        )?;
        if !(omega_min.is_finite()
            && omega_min >= 0.0
            && omega_max > omega_min
            && omega_max.is_finite())
        {
            return Err(err(
                path,
                "waves.omega_max",
                format!("need 0 <= omega_min < omega_max, got {omega_min} and {omega_max} rad/s"),
            ));
        }
        let count = self.count.unwrap_or(2000);
        if count == 0 {
            return Err(err(path, "waves.count", "must be positive"));
        }
        Ok((
            WaveSpec::Jonswap {
                hs,
                tp,
                gamma: self.gamma,
                omega_min,
                omega_max,
                d_omega: (omega_max - omega_min) / count as f64,
                seed: self.seed.unwrap_or(0),
            },
            heading,
        ))
    }
}

fn one() -> f64 {
    1.0
}
fn default_radiation() -> String {
    "convolution".into()
}

/// `[mooring]`: quasi-static catenary lines from a MAP++ input file (`map_file`), and/or the
/// linear 6x6 law of thesis Eq. 2.28-2.29, F = F0 - K xi - C xi' (with `map_file`, the linear
/// part adds to the lines, e.g. the damping the quasi-static lines do not have).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MooringSection {
    /// MAP++ input file (relative to the case file): elastic catenary lines with seabed contact
    /// (`fwt_hydro::catenary_mooring`); `depth` anchors use `environment.water_depth`.
    pub map_file: Option<PathBuf>,
    /// Preload (N, N m); default zero.
    #[serde(default)]
    pub preload: [f64; 6],
    /// Stiffness rows (N/m, N/rad, N m/m, N m/rad); required without `map_file`, default zero
    /// with it.
    pub stiffness: Option<[[f64; 6]; 6]>,
    /// Damping rows (N s/m, N s/rad, N m s/m, N m s/rad).
    #[serde(default)]
    pub damping: [[f64; 6]; 6],
}

/// A case file read, overridden and checked, with numbers in SI units.
#[derive(Clone, Debug)]
pub struct Case {
    pub path: PathBuf,
    pub stem: String,
    pub file: CaseFile,
    pub duration: f64,
    pub dt: f64,
    pub output_every: u64,
    pub outputs: Vec<String>,
    /// Initial coordinates `[x, y, z, roll, pitch, yaw]` (m, rad).
    pub initial_q: [f64; 6],
    /// Mass properties (absent for `[body2d]` cases).
    pub structure: Option<fwt_struct::TurbineMassInput>,
    /// What reading the case reported besides errors: for an OpenFAST deck, the options it
    /// approximated and the ones it ignored ([`crate::deck::DeckImport::summary`]), one line
    /// each; the CLI prints them.
    pub notes: Vec<String>,
}

/// Applies `dotted.key=value` to a TOML table; the value is parsed as TOML, or taken as a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (key, value) = assignment
        .split_once('=')
        .ok_or_else(|| format!("`{assignment}` is not of the form dotted.key=value"))?;
    let key = key.trim();
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {}", value.trim()))
    {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(value.trim().to_string())),
        Err(_) => toml::Value::String(value.trim().to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("`{key}` is not a dotted key"));
    }
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{key}`: `{p}` is a value, not a table"))?;
    }
    t.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}

/// A case file's table: TOML, or the case of an OpenFAST deck (`.fst`) with what its import
/// reported.
fn read_case_table(
    path: &Path,
) -> Result<(toml::Table, Option<crate::deck::DeckImport>), CaseError> {
    if crate::deck::is_deck(path) {
        let mut deck = crate::deck::import(path, None)?;
        let table = std::mem::take(&mut deck.table);
        Ok((table, Some(deck)))
    } else {
        Ok((read_toml(path)?, None))
    }
}

impl From<fwt_core::openfast_file::ReadError> for CaseError {
    /// `file:line: field: reason`, as every OpenFAST-file error prints.
    fn from(e: fwt_core::openfast_file::ReadError) -> Self {
        let file = if e.line == 0 {
            e.file
        } else {
            PathBuf::from(format!("{}:{}", e.file.display(), e.line))
        };
        CaseError {
            file,
            key: e.field,
            message: e.reason,
        }
    }
}

fn read_toml(path: &Path) -> Result<toml::Table, CaseError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| err(path, "(file)", format!("cannot read: {e}")))?;
    toml::from_str(&text).map_err(|e| err(path, "(syntax)", e.to_string()))
}

fn q_si(
    path: &Path,
    key: &str,
    q: &Option<Quantity>,
    dim: Dimension,
    unit: &str,
    default: f64,
) -> Result<f64, CaseError> {
    match q {
        None => Ok(default),
        Some(q) => q.to_si(dim, unit).map_err(|m| err(path, key, m)),
    }
}

fn finite(path: &Path, key: &str, v: f64) -> Result<f64, CaseError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(path, key, format!("{v} is not a finite number")))
    }
}

fn positive(path: &Path, key: &str, v: f64) -> Result<f64, CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(err(
            path,
            key,
            format!("must be a positive number, got {v}"),
        ))
    }
}

/// Deserialises a table into `T`, naming the file and the key of any problem.
fn typed<T: serde::de::DeserializeOwned>(path: &Path, table: toml::Table) -> Result<T, CaseError> {
    // Re-serialise so that toml's error carries the position and the key of the problem.
    let text = toml::to_string(&table).map_err(|e| err(path, "(internal)", e.to_string()))?;
    toml::from_str(&text).map_err(|e: toml::de::Error| {
        let key = e
            .span()
            .map(|s| key_at(&text, s.start))
            .unwrap_or_else(|| "(case)".into());
        err(path, &key, e.message().to_string())
    })
}

/// The dotted key whose line contains byte `at` of a TOML text written by `toml::to_string`.
fn key_at(text: &str, at: usize) -> String {
    let mut section = String::new();
    let mut key = String::new();
    let mut pos = 0;
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            section = t.trim_matches(|c| c == '[' || c == ']').to_string();
            key.clear();
        } else if let Some((k, _)) = t.split_once('=') {
            key = k.trim().trim_matches('"').to_string();
        }
        if pos + line.len() >= at {
            break;
        }
        pos += line.len() + 1;
    }
    match (section.is_empty(), key.is_empty()) {
        (true, _) => key,
        (false, true) => section,
        (false, false) => format!("{section}.{key}"),
    }
}

/// The structural fidelity presets of `simulation.fidelity` (thesis Table 2.4), applied to the
/// case table after the `--set` overrides, so one case file runs at every preset:
///
/// | preset           | tower                  | blades                | drivetrain          |
/// |------------------|------------------------|-----------------------|---------------------|
/// | `rigid`          | rigid                  | rigid                 | rigid (7 DoF in all)|
/// | `flexible_tower` | `[tower]` chain        | rigid                 | as `[rotor]` says   |
/// | `flexible`       | `[tower]` chain        | `[blades]` chains     | as `[rotor]` says   |
/// | `case` / absent  | as the sections say    | as the sections say   | as `[rotor]` says   |
///
/// The yaw bearing follows the tower: `rigid` drops the `[tower]` yaw keys, the flexible
/// presets keep them.
///
/// The flexible members keep their section's discretisation keys (substructures, modes,
/// damping, member files), so a preset that makes a member flexible needs its section.
/// The `[tower]` keys of the yaw bearing.
pub const YAW_BEARING_KEYS: &[&str] =
    &["yaw_stiffness", "yaw_damping", "yaw_neutral", "initial_yaw"];

pub fn apply_fidelity(table: &mut toml::Table) -> Result<(), String> {
    let preset = match table.get("simulation").and_then(|s| s.get("fidelity")) {
        None => return Ok(()),
        Some(toml::Value::String(p)) => p.clone(),
        Some(other) => return Err(format!("expected a string, got `{other}`")),
    };
    let (tower, blades, rigid_drivetrain) = match preset.as_str() {
        "case" => return Ok(()),
        "rigid" => ("rigid", "rigid", true),
        "flexible_tower" => ("flexible", "rigid", false),
        "flexible" => ("flexible", "flexible", false),
        other => {
            return Err(format!(
                "unknown preset `{other}`: expected rigid, flexible_tower, flexible or case"
            ));
        }
    };
    for (section, model) in [("tower", tower), ("blades", blades)] {
        match table.get_mut(section) {
            Some(toml::Value::Table(t)) => {
                t.insert("model".into(), toml::Value::String(model.into()));
            }
            Some(_) => return Err(format!("[{section}] must be a table")),
            None if model == "flexible" => {
                return Err(format!(
                    "preset `{preset}` needs a [{section}] section with the member's files"
                ));
            }
            None => {}
        }
    }
    if rigid_drivetrain && let Some(toml::Value::Table(rotor)) = table.get_mut("rotor") {
        rotor.remove("drivetrain_stiffness");
        rotor.remove("drivetrain_damping");
    }
    // The rigid preset is the thesis' 7 DoF: a rigid yaw bearing too.
    if tower == "rigid"
        && let Some(toml::Value::Table(t)) = table.get_mut("tower")
    {
        for key in YAW_BEARING_KEYS {
            t.remove(*key);
        }
    }
    Ok(())
}

impl Case {
    /// Reads a case file, applies the overrides and checks every value.
    ///
    /// An OpenFAST glue-code file (`.fst`) is read as the case its deck describes
    /// ([`crate::deck::import`]); the overrides then apply to that case's keys.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Case, CaseError> {
        let (mut table, deck) = read_case_table(path)?;
        let notes = deck.map_or_else(Vec::new, |d| d.notes_after(overrides));
        for o in overrides {
            apply_override(&mut table, o).map_err(|m| err(path, "--set", m))?;
        }
        let mut case = Case::from_table(path, table)?;
        case.notes = notes;
        Ok(case)
    }

    /// Reads a case file's TOML table without checking it (for tools that edit it before
    /// [`Case::from_table`], e.g. `fwt-sim sweep`).
    pub fn read_table(path: &Path) -> Result<toml::Table, CaseError> {
        read_case_table(path).map(|(table, _)| table)
    }

    /// Checks a case table as if read from `path` (relative paths and messages refer to it),
    /// after applying its fidelity preset ([`apply_fidelity`]).
    pub fn from_table(path: &Path, mut table: toml::Table) -> Result<Case, CaseError> {
        apply_fidelity(&mut table).map_err(|m| err(path, "simulation.fidelity", m))?;
        let file: CaseFile = typed(path, table)?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "case".into());
        let sim = &file.simulation;
        let duration = positive(
            path,
            "simulation.duration",
            q_si(
                path,
                "simulation.duration",
                &Some(sim.duration.clone()),
                Dimension::Time,
                "s",
                0.0,
            )?,
        )?;
        let dt = positive(
            path,
            "simulation.dt",
            q_si(path, "simulation.dt", &sim.dt, Dimension::Time, "s", 0.0125)?,
        )?;
        let output_dt = positive(
            path,
            "simulation.output_dt",
            q_si(
                path,
                "simulation.output_dt",
                &sim.output_dt,
                Dimension::Time,
                "s",
                dt,
            )?,
        )?;
        let ratio = output_dt / dt;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 {
            return Err(err(
                path,
                "simulation.output_dt",
                format!("{output_dt} s is not an integer multiple of simulation.dt = {dt} s"),
            ));
        }
        let outputs = sim
            .outputs
            .clone()
            .unwrap_or_else(|| vec!["out".into(), "csv".into(), "mcap".into()]);
        for o in &outputs {
            if !crate::output::KNOWN_FORMATS.contains(&o.as_str()) {
                return Err(err(
                    path,
                    "simulation.outputs",
                    format!(
                        "unknown format `{o}`: expected one of {}",
                        crate::output::KNOWN_FORMATS.join(", ")
                    ),
                ));
            }
        }
        let ig = &file.integrator;
        if !(0.0..=1.0).contains(&ig.rho_inf) {
            return Err(err(
                path,
                "integrator.rho_inf",
                format!("must be in [0, 1], got {}", ig.rho_inf),
            ));
        }
        positive(path, "integrator.tolerance", ig.tolerance)?;
        if ig.verify_every == 0 {
            return Err(err(
                path,
                "integrator.verify_every",
                "must be at least 1 (1: every step confirms its convergence)".to_string(),
            ));
        }
        let env = &file.environment;
        positive(path, "environment.gravity", env.gravity)?;
        positive(path, "environment.water_density", env.water_density)?;
        positive(path, "environment.water_depth", env.water_depth)?;
        let i = &file.initial;
        let initial_q = [
            q_si(path, "initial.surge", &i.surge, Dimension::Length, "m", 0.0)?,
            q_si(path, "initial.sway", &i.sway, Dimension::Length, "m", 0.0)?,
            q_si(path, "initial.heave", &i.heave, Dimension::Length, "m", 0.0)?,
            q_si(path, "initial.roll", &i.roll, Dimension::Angle, "deg", 0.0)?,
            q_si(
                path,
                "initial.pitch",
                &i.pitch,
                Dimension::Angle,
                "deg",
                0.0,
            )?,
            q_si(path, "initial.yaw", &i.yaw, Dimension::Angle, "deg", 0.0)?,
        ];
        if initial_q[4].abs() >= 0.5 * std::f64::consts::PI - 1e-6 {
            return Err(err(
                path,
                "initial.pitch",
                "must be within +-90 deg (the X-Y'-Z'' angles are singular there)",
            ));
        }
        let structure = match (&file.structure, &file.body2d) {
            (Some(section), _) => {
                let inline = [
                    ("platform", &section.platform),
                    ("tower", &section.tower),
                    ("nacelle", &section.nacelle),
                    ("rotor", &section.rotor),
                ];
                let (structure_path, table) = match &section.file {
                    Some(file) => {
                        if let Some((k, _)) = inline.iter().find(|(_, v)| v.is_some()) {
                            return Err(err(
                                path,
                                &format!("structure.{k}"),
                                "give `structure.file` or the tables inline, not both",
                            ));
                        }
                        let structure_path = resolve(path, file);
                        if !structure_path.is_file() {
                            return Err(err(
                                path,
                                "structure.file",
                                format!("file {} not found", structure_path.display()),
                            ));
                        }
                        let table = read_toml(&structure_path)?;
                        (structure_path, table)
                    }
                    None => {
                        let mut table = toml::Table::new();
                        for (k, v) in inline {
                            match v {
                                Some(v) => {
                                    table.insert(k.to_string(), v.clone());
                                }
                                None => {
                                    return Err(err(
                                        path,
                                        &format!("structure.{k}"),
                                        "missing: [structure] needs `file` or the tables platform, tower, nacelle and rotor",
                                    ));
                                }
                            }
                        }
                        (path.to_path_buf(), table)
                    }
                };
                let structure: fwt_struct::TurbineMassInput = typed(&structure_path, table)?;
                structure
                    .assemble()
                    .map_err(|e| err(&structure_path, &e.field, e.reason))?;
                Some(structure)
            }
            (None, Some(_)) => None,
            (None, None) => {
                return Err(err(
                    path,
                    "structure",
                    "missing: a case needs [structure] (or [body2d])",
                ));
            }
        };
        if let Some(h) = &file.hydro {
            let root = resolve(path, &h.potential_file);
            for ext in [".1", ".hst"] {
                let mut p = root.clone().into_os_string();
                p.push(ext);
                if !Path::new(&p).is_file() {
                    return Err(err(
                        path,
                        "hydro.potential_file",
                        format!("file {} not found", Path::new(&p).display()),
                    ));
                }
            }
            positive(path, "hydro.displaced_volume", h.displaced_volume)?;
            positive(path, "hydro.wamit_ulen", h.wamit_ulen)?;
            for v in h.centre_of_buoyancy_xy {
                finite(path, "hydro.centre_of_buoyancy_xy", v)?;
            }
            if let Some(v) = &h.nonlinear
                && !fwt_lpv::platform::PlatformVariant::NAMES.contains(&v.as_str())
            {
                return Err(err(
                    path,
                    "hydro.nonlinear",
                    format!(
                        "unknown model `{v}`: expected one of {}",
                        fwt_lpv::platform::PlatformVariant::NAMES.join(", ")
                    ),
                ));
            }
            if let Some(v) = h
                .nonlinear_out_of_grid
                .as_ref()
                .filter(|v| *v != "clamp" && *v != "error")
            {
                return Err(err(
                    path,
                    "hydro.nonlinear_out_of_grid",
                    format!("`{v}`: expected clamp or error"),
                ));
            }
            if !["convolution", "state-space", "none"].contains(&h.radiation.as_str()) {
                return Err(err(
                    path,
                    "hydro.radiation",
                    format!(
                        "unknown model `{}`: expected convolution, state-space or none",
                        h.radiation
                    ),
                ));
            }
            q_si(
                path,
                "hydro.kernel_t_max",
                &h.kernel_t_max,
                Dimension::Time,
                "s",
                60.0,
            )
            .and_then(|v| positive(path, "hydro.kernel_t_max", v))?;
            q_si(
                path,
                "hydro.kernel_dt",
                &h.kernel_dt,
                Dimension::Time,
                "s",
                dt,
            )
            .and_then(|v| positive(path, "hydro.kernel_dt", v))?;
            if let Some(f) = &h.state_space_file
                && !resolve(path, f).is_file()
            {
                return Err(err(
                    path,
                    "hydro.state_space_file",
                    format!("file {} not found", resolve(path, f).display()),
                ));
            }
        }
        if let Some(m) = &file.mooring {
            match (&m.map_file, &m.stiffness) {
                (None, None) => {
                    return Err(err(
                        path,
                        "mooring",
                        "needs `map_file` (catenary lines) or `stiffness` (the linear law)",
                    ));
                }
                (Some(f), _) if !resolve(path, f).is_file() => {
                    return Err(err(
                        path,
                        "mooring.map_file",
                        format!("file {} not found", resolve(path, f).display()),
                    ));
                }
                _ => {}
            }
            let zero = [[0.0; 6]; 6];
            for (name, rows) in [
                ("mooring.stiffness", m.stiffness.as_ref().unwrap_or(&zero)),
                ("mooring.damping", &m.damping),
            ] {
                if rows.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(err(path, name, "has a non-finite entry"));
                }
            }
            if m.preload.iter().any(|v| !v.is_finite()) {
                return Err(err(path, "mooring.preload", "has a non-finite entry"));
            }
        }
        check_sections(path, &file)?;
        Ok(Case {
            path: path.to_path_buf(),
            stem,
            duration,
            dt,
            output_every: ratio.round() as u64,
            outputs,
            initial_q,
            structure,
            file,
            notes: Vec::new(),
        })
    }

    /// Path of the case file made absolute relative to the case's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        resolve(&self.path, p)
    }
}

/// Sections that do not apply to each other are refused, naming both, instead of being ignored.
fn check_sections(path: &Path, f: &CaseFile) -> Result<(), CaseError> {
    let present = |name: &str| -> bool {
        match name {
            "body2d" => f.body2d.is_some(),
            "hydro" => f.hydro.is_some(),
            "mooring" => f.mooring.is_some(),
            "waves" => f.waves.is_some(),
            "rotor" => f.rotor.is_some(),
            "base_motion" => f.base_motion.is_some(),
            "blades" => f.blades.is_some(),
            "tower" => f.tower.is_some(),
            "wind" => f.wind.is_some(),
            "aero" => f.aero.is_some(),
            "control" => f.control.is_some(),
            "structure" => f.structure.is_some(),
            _ => false,
        }
    };
    if f.body2d.is_some() {
        for other in [
            "structure",
            "hydro",
            "mooring",
            "rotor",
            "base_motion",
            "blades",
            "tower",
            "wind",
            "aero",
            "control",
        ] {
            if present(other) {
                return Err(err(
                    path,
                    other,
                    format!(
                        "[{other}] does not apply to a [body2d] case (the 2D body has its own hydrodynamics and no turbine)"
                    ),
                ));
            }
        }
    }
    for (needs, what) in [
        ("hydro", "waves"),
        ("rotor", "aero"),
        ("rotor", "blades"),
        ("aero", "wind"),
        ("aero", "control"),
    ] {
        if present(what) && !present(needs) {
            return Err(err(path, what, format!("[{what}] needs [{needs}]")));
        }
    }
    check_waves_and_drag(path, f)?;
    if f.wind.is_some() && f.aero.is_none() {
        return Err(err(
            path,
            "wind",
            "[wind] is used only by [aero], which is missing",
        ));
    }
    if let Some(r) = &f.rotor {
        if !["free", "held"].contains(&r.speed.as_str()) {
            return Err(err(
                path,
                "rotor.speed",
                format!("`{}` is not one of free, held", r.speed),
            ));
        }
        if f.control.is_some() && r.speed == "held" {
            return Err(err(
                path,
                "rotor.speed",
                "a held rotor speed leaves nothing for [control] to control: use speed = \"free\"",
            ));
        }
        for (key, v) in [
            ("rotor.gearbox_ratio", r.gearbox_ratio),
            ("rotor.generator_inertia", r.generator_inertia),
            ("rotor.generator_efficiency", r.generator_efficiency),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(err(path, key, format!("must be finite and >= 0, got {v}")));
            }
        }
        if !(r.generator_efficiency > 0.0 && r.generator_efficiency <= 1.0) {
            return Err(err(
                path,
                "rotor.generator_efficiency",
                format!(
                    "must be in (0, 1] (a fraction, not percent), got {}",
                    r.generator_efficiency
                ),
            ));
        }
        finite(path, "rotor.generator_torque", r.generator_torque)?;
        match (r.drivetrain_stiffness, r.drivetrain_damping) {
            (None, None) => {}
            (Some(k), c)
                if k > 0.0 && k.is_finite() && c.is_none_or(|c| c >= 0.0 && c.is_finite()) => {}
            (None, Some(_)) => {
                return Err(err(
                    path,
                    "rotor.drivetrain_damping",
                    "needs rotor.drivetrain_stiffness (the torsion DoF)",
                ));
            }
            (k, c) => {
                return Err(err(
                    path,
                    "rotor.drivetrain_stiffness",
                    format!("stiffness must be > 0 and damping >= 0, got {k:?} and {c:?}"),
                ));
            }
        }
        for v in r.imu_offset {
            finite(path, "rotor.imu_offset", v)?;
        }
        for (key, q, dim, unit) in [
            (
                "rotor.initial_speed",
                &r.initial_speed,
                Dimension::AngularVelocity,
                "rpm",
            ),
            (
                "rotor.initial_azimuth",
                &r.initial_azimuth,
                Dimension::Angle,
                "deg",
            ),
            ("rotor.pitch", &r.pitch, Dimension::Angle, "deg"),
            ("rotor.shaft_tilt", &r.shaft_tilt, Dimension::Angle, "deg"),
            ("rotor.precone", &r.precone, Dimension::Angle, "deg"),
            ("rotor.hub_height", &r.hub_height, Dimension::Length, "m"),
        ] {
            q_si(path, key, q, dim, unit, 0.0)?;
        }
    }
    if let Some(b) = &f.base_motion {
        if !BASE_MOTION_MODES.contains(&b.mode.as_str()) {
            return Err(err(
                path,
                "base_motion.mode",
                format!(
                    "`{}` is not one of {}",
                    b.mode,
                    BASE_MOTION_MODES.join(", ")
                ),
            ));
        }
        if let Some(file) = &b.file
            && !resolve(path, file).is_file()
        {
            return Err(err(
                path,
                "base_motion.file",
                format!("file {} not found", resolve(path, file).display()),
            ));
        }
    }
    if let Some(a) = &f.aero
        && let RotorSpec::File(rotor) = &a.rotor
        && !resolve(path, rotor).is_file()
    {
        return Err(err(
            path,
            "aero.rotor",
            format!("file {} not found", resolve(path, rotor).display()),
        ));
    }
    if let Some(c) = &f.control
        && !resolve(path, &c.parameters).is_file()
    {
        return Err(err(
            path,
            "control.parameters",
            format!("file {} not found", resolve(path, &c.parameters).display()),
        ));
    }
    Ok(())
}

/// `[waves]` (including the components file, read to report its problems with the case) and
/// `[[hydro.drag_members]]`.
fn check_waves_and_drag(path: &Path, f: &CaseFile) -> Result<(), CaseError> {
    if let Some(w) = &f.waves {
        let (spec, mut heading) = w.resolve(path)?;
        if let Some(h) = &f.hydro {
            let mut three = resolve(path, &h.potential_file).into_os_string();
            three.push(".3");
            if !Path::new(&three).is_file() {
                return Err(err(
                    path,
                    "hydro.potential_file",
                    format!(
                        "file {} (the excitation of [waves]) not found",
                        Path::new(&three).display()
                    ),
                ));
            }
        }
        if let WaveSpec::Components { file, fft_points } = spec {
            let c = fwt_hydro::wave_components::read_wave_components(&file)
                .map_err(|e| err(path, "waves.components", e.to_string()))?;
            c.wave_train(fft_points)
                .map_err(|e| err(path, "waves.fft_points", e.to_string()))?;
            if let Some(h) = heading
                && (h - c.direction).abs() > 1e-9
            {
                return Err(err(
                    path,
                    "waves.heading",
                    format!(
                        "{:.3} deg differs from the direction {:.3} deg of {}",
                        h.to_degrees(),
                        c.direction.to_degrees(),
                        file.display()
                    ),
                ));
            }
            heading = Some(c.direction);
        }
        if let Some(file) = &w.excitation_file {
            let file = resolve(path, file);
            let m = fwt_ident::hydrodyn::read_ssexctn(&file)
                .map_err(|e| err(path, "waves.excitation_file", e.to_string()))?;
            let h = heading.unwrap_or(0.0);
            if (m.wave_direction - h).abs() > 1e-9 {
                return Err(err(
                    path,
                    "waves.excitation_file",
                    format!(
                        "{} was identified for waves towards {:.3} deg, the sea travels towards {:.3} deg",
                        file.display(),
                        m.wave_direction.to_degrees(),
                        h.to_degrees()
                    ),
                ));
            }
        }
    }
    if let Some(h) = &f.hydro {
        for (n, m) in h.drag_members.iter().enumerate() {
            let key = |k: &str| format!("hydro.drag_members[{n}].{k}");
            for (k, v) in m.start.iter().chain(&m.end).map(|v| ("start/end", *v)) {
                finite(path, &key(k), v)?;
            }
            if m.start == m.end {
                return Err(err(
                    path,
                    &key("end"),
                    "equals start: the member has no length",
                ));
            }
            positive(path, &key("diameter"), m.diameter)?;
            for (k, v) in [("cd_transverse", m.cd_transverse), ("cd_axial", m.cd_axial)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(err(
                        path,
                        &key(k),
                        format!("must be finite and >= 0, got {v}"),
                    ));
                }
            }
            if m.strips == Some(0) {
                return Err(err(path, &key("strips"), "must be at least 1"));
            }
            let depth = f.environment.water_depth;
            if m.start[2].min(m.end[2]) < -depth {
                return Err(err(
                    path,
                    &key("start"),
                    format!(
                        "the member reaches below the sea bed (environment.water_depth = {depth} m)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn resolve(case: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        case.parent().unwrap_or(Path::new(".")).join(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_create_nested_keys_and_parse_toml_values() {
        let mut t: toml::Table = toml::from_str("[initial]\npitch = 4.0\n").unwrap();
        apply_override(&mut t, "initial.pitch=8.59").unwrap();
        apply_override(&mut t, "simulation.outputs=[\"out\"]").unwrap();
        apply_override(&mut t, "hydro.radiation=none").unwrap();
        assert_eq!(t["initial"]["pitch"].as_float(), Some(8.59));
        assert_eq!(t["simulation"]["outputs"].as_array().unwrap().len(), 1);
        assert_eq!(t["hydro"]["radiation"].as_str(), Some("none"));
        assert!(apply_override(&mut t, "initial.pitch.x=1").is_err());
        assert!(apply_override(&mut t, "no_equals").is_err());
    }

    #[test]
    fn key_at_names_section_and_key() {
        let text = "a = 1\n\n[sim]\nx = 2\ny = 3\n";
        assert_eq!(key_at(text, text.find("y").unwrap()), "sim.y");
        assert_eq!(key_at(text, 0), "a");
    }
}
