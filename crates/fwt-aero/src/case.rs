//! The aero driver case file (TOML), as run by `fwt-sim aero CASE.toml`. Paths are relative to
//! the case file. See `cases/nrel5mw/aero_pitching_platform.toml` for an annotated example.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::blade::RotorDef;
use crate::bts::TurbulenceBox;
use crate::driver::{BaseMotion, DriverCase, RotorGeometry};
use crate::error::AeroError;
use crate::rotor::{AeroOptions, RotorModel};
use crate::subsystem::AeroSubsystem;
use crate::wind::WindField;

/// Top level of the case file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroCaseFile {
    /// Free text written into the output header.
    #[serde(default)]
    pub description: String,
    /// Rotor definition file (project rotor TOML), relative to the case file.
    pub rotor: PathBuf,
    /// Air density (kg/m^3); default 1.225.
    #[serde(default = "default_density")]
    pub air_density: f64,
    pub wind: WindSection,
    pub geometry: GeometrySection,
    pub operation: OperationSection,
    /// Optional sinusoidal base motion; absent = fixed base.
    pub base_motion: Option<BaseMotionSection>,
    pub time: TimeSection,
    #[serde(default)]
    pub model: ModelSection,
    #[serde(default)]
    pub output: OutputSection,
}

fn default_density() -> f64 {
    1.225
}

/// Inflow.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSection {
    /// `"uniform"`, `"power_law"`, `"bts"` or `"kaimal"` (generated IEC Kaimal box).
    #[serde(rename = "type")]
    pub kind: String,
    /// Hub-height (reference-height) speed along +X (m/s); uniform and power_law.
    #[serde(default)]
    pub speed: f64,
    /// Reference height of the power law (m).
    #[serde(default = "default_ref_height")]
    pub ref_height: f64,
    /// Power-law exponent (-).
    #[serde(default)]
    pub exponent: f64,
    /// TurbSim `.bts` file, relative to the case file (type = "bts").
    pub file: Option<PathBuf>,
    /// IEC Kaimal box (type = "kaimal"): longitudinal standard deviation (m/s).
    pub sigma_u: Option<f64>,
    /// Kaimal grid points across and up, spacing (m), time step (s), duration (s), seed.
    pub grid_ny: Option<usize>,
    pub grid_nz: Option<usize>,
    pub grid_spacing: Option<f64>,
    pub grid_dt: Option<f64>,
    pub duration: Option<f64>,
    pub seed: Option<u64>,
    /// Hub height of the Kaimal box (m); default the geometry's hub height.
    pub hub_height: Option<f64>,
    /// Optional `.bts` file (relative to the case file) the generated Kaimal box is written to.
    pub write_bts: Option<PathBuf>,
}

impl WindSection {
    /// The wind field this section describes; `path` is the case file (relative paths and
    /// error messages refer to it), `hub_height` the default height of a generated Kaimal box.
    pub fn build(&self, path: &Path, hub_height: f64) -> Result<WindField, AeroError> {
        let base = path.parent().unwrap_or(Path::new("."));
        let file_wind = self;
        let wind = match file_wind.kind.as_str() {
            "uniform" => WindField::Uniform {
                speed: file_wind.speed,
            },
            "power_law" => {
                if !(file_wind.ref_height > 0.0) {
                    return Err(invalid(path, "wind.ref_height", "must be > 0"));
                }
                WindField::PowerLaw {
                    speed: file_wind.speed,
                    ref_height: file_wind.ref_height,
                    exponent: file_wind.exponent,
                }
            }
            "bts" => {
                let f = file_wind
                    .file
                    .as_ref()
                    .ok_or_else(|| invalid(path, "wind.file", "required for type = \"bts\""))?;
                WindField::Box(Box::new(TurbulenceBox::read(&base.join(f))?))
            }
            "kaimal" => {
                let w = file_wind;
                let need = |v: Option<f64>, key: &str| {
                    v.ok_or_else(|| {
                        invalid(
                            path,
                            &format!("wind.{key}"),
                            "required for type = \"kaimal\"",
                        )
                    })
                };
                let dt = need(w.grid_dt, "grid_dt")?;
                let duration = need(w.duration, "duration")?;
                let spacing = need(w.grid_spacing, "grid_spacing")?;
                let nt = ((duration / dt).ceil() as usize).max(2).div_ceil(2) * 2;
                let spec = crate::kaimal::KaimalSpec {
                    mean_speed: w.speed,
                    z_hub: w.hub_height.unwrap_or(hub_height),
                    sigma_u: need(w.sigma_u, "sigma_u")?,
                    shear_exponent: w.exponent,
                    ny: w.grid_ny.unwrap_or(15),
                    nz: w.grid_nz.unwrap_or(15),
                    dy: spacing,
                    dz: spacing,
                    dt,
                    nt,
                    seed: w.seed.unwrap_or(1),
                };
                let b = crate::kaimal::generate(&spec).map_err(|e| invalid(path, "wind", e))?;
                if let Some(out) = &w.write_bts {
                    b.write(&base.join(out))?;
                }
                WindField::Box(Box::new(b))
            }
            other => {
                return Err(invalid(
                    path,
                    "wind.type",
                    format!("`{other}` is not one of uniform, power_law, bts, kaimal"),
                ));
            }
        };
        Ok(wind)
    }
}

fn default_ref_height() -> f64 {
    90.0
}

/// Rigid rotor geometry (AeroDyn driver "basic HAWT" inputs).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometrySection {
    /// Hub height above the base origin (m).
    pub hub_height: f64,
    /// Hub distance from the tower axis along the shaft, negative upwind (m).
    pub overhang: f64,
    /// Shaft tilt (deg), OpenFAST sign.
    #[serde(default)]
    pub shaft_tilt_deg: f64,
    /// Precone (deg), OpenFAST sign.
    #[serde(default)]
    pub precone_deg: f64,
}

/// Prescribed operation.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperationSection {
    /// Rotor speed (rpm).
    pub rotor_speed_rpm: f64,
    /// Blade pitch of all blades (deg).
    #[serde(default)]
    pub pitch_deg: f64,
    /// Azimuth of blade 1 at t = 0 (deg), 0 = up.
    #[serde(default)]
    pub initial_azimuth_deg: f64,
}

/// Sinusoidal base motion `amplitude sin(2 pi frequency t)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseMotionSection {
    /// 1..6: surge, sway, heave, roll, pitch, yaw (about the base origin).
    pub dof: usize,
    /// Amplitude (m for 1..3, deg for 4..6).
    pub amplitude: f64,
    /// Frequency (Hz).
    pub frequency_hz: f64,
}

/// Time stepping.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSection {
    /// Step (s), also the output interval.
    pub dt: f64,
    /// End time (s).
    pub t_max: f64,
}

/// Model switches (defaults: everything on, as AeroDyn's NREL 5-MW deck).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelSection {
    /// Oye dynamic inflow.
    pub dynamic_inflow: bool,
    /// Oye dynamic stall.
    pub dynamic_stall: bool,
    /// Pitt/Peters skewed-wake correction.
    pub skewed_wake: bool,
    /// Prandtl tip loss.
    pub tip_loss: bool,
    /// Prandtl hub loss.
    pub hub_loss: bool,
    /// Tangential induction.
    pub tangential_induction: bool,
    /// Drag in the axial-induction equation (AeroDyn AIDrag).
    pub axial_drag: bool,
    /// Drag in the tangential-induction equation (AeroDyn TIDrag).
    pub tangential_drag: bool,
    /// Pitching moment coefficient in the section moment.
    pub use_cm: bool,
    /// Quasi-steady induction solved once per step and held (see `AeroOptions`).
    pub hold_quasi_steady: bool,
    /// Loads at nodes with loss factor zero: "unloaded" (default) or "aerodyn"
    /// (`AeroOptions::end_nodes`).
    pub end_nodes: crate::rotor::EndNodes,
}

impl Default for ModelSection {
    fn default() -> Self {
        ModelSection {
            dynamic_inflow: true,
            dynamic_stall: true,
            skewed_wake: true,
            tip_loss: true,
            hub_loss: true,
            tangential_induction: true,
            axial_drag: false,
            tangential_drag: false,
            use_cm: true,
            hold_quasi_steady: true,
            end_nodes: crate::rotor::EndNodes::Unloaded,
        }
    }
}

impl ModelSection {
    /// The rotor-model options these switches select, with air density `air_density`.
    pub fn options(&self, air_density: f64) -> AeroOptions {
        let mut opt = AeroOptions {
            dynamic_inflow: self.dynamic_inflow,
            dynamic_stall: self.dynamic_stall,
            skewed_wake: self.skewed_wake,
            use_cm: self.use_cm,
            air_density,
            hold_quasi_steady: self.hold_quasi_steady,
            end_nodes: self.end_nodes,
            ..Default::default()
        };
        opt.bem.tip_loss = self.tip_loss;
        opt.bem.hub_loss = self.hub_loss;
        opt.bem.tangential_induction = self.tangential_induction;
        opt.bem.axial_drag = self.axial_drag;
        opt.bem.tangential_drag = self.tangential_drag;
        opt
    }
}

/// Output selection.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Blade-1 sections written as node channels, given as span from the blade root (m): the
    /// nearest station is used (AeroDyn `BlOutNd`).
    #[serde(default)]
    pub node_spans: Vec<f64>,
}

/// A loaded case, ready to run.
pub struct LoadedCase {
    pub description: String,
    pub subsystem: AeroSubsystem,
    pub driver: DriverCase,
}

fn invalid(path: &Path, key: &str, what: impl std::fmt::Display) -> AeroError {
    AeroError::Parse {
        path: path.to_owned(),
        line: 0,
        message: format!("`{key}`: {what}"),
    }
}

/// 1-based station numbers nearest to the given spans from the blade root (AeroDyn `BlOutNd`).
pub fn nearest_stations(rotor: &RotorDef, spans: &[f64]) -> Vec<usize> {
    spans
        .iter()
        .map(|&s| {
            rotor
                .blade
                .stations
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1.span - s).abs().total_cmp(&(b.1.span - s).abs()))
                .map(|(k, _)| k + 1)
                .unwrap_or(1)
        })
        .collect()
}

/// Reads and checks a case file.
pub fn load(path: &Path) -> Result<LoadedCase, AeroError> {
    let text = std::fs::read_to_string(path).map_err(AeroError::io(path))?;
    load_str(path, &text)
}

/// Checks the case `text` of the file `path` (files it names are relative to `path`).
pub fn load_str(path: &Path, text: &str) -> Result<LoadedCase, AeroError> {
    let file: AeroCaseFile = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start].lines().count().max(1))
            .unwrap_or(0);
        AeroError::parse(path, line, e.message().to_string())
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let rotor = RotorDef::read_toml(&base.join(&file.rotor))?;
    let wind = file.wind.build(path, file.geometry.hub_height)?;
    let opt = file.model.options(file.air_density);
    if !(file.air_density > 0.0) {
        return Err(invalid(path, "air_density", "must be > 0"));
    }
    let stations = nearest_stations(&rotor, &file.output.node_spans);
    let model = RotorModel::new(rotor, opt).map_err(|e| AeroError::Parse {
        path: path.to_owned(),
        line: 0,
        message: e.to_string(),
    })?;
    let subsystem = AeroSubsystem::new("aero", model, wind, stations)
        .map_err(|e| invalid(path, "output.node_spans", e))?;
    let base_motion = match &file.base_motion {
        None => None,
        Some(b) => {
            if !(1..=6).contains(&b.dof) {
                return Err(invalid(
                    path,
                    "base_motion.dof",
                    format!("{} is not in 1..=6", b.dof),
                ));
            }
            let amplitude = if b.dof >= 4 {
                b.amplitude.to_radians()
            } else {
                b.amplitude
            };
            Some(BaseMotion {
                dof: b.dof,
                amplitude,
                frequency: b.frequency_hz,
            })
        }
    };
    if !(file.time.dt > 0.0) || !(file.time.t_max >= 0.0) {
        return Err(invalid(path, "time", "dt must be > 0 and t_max >= 0"));
    }
    let g = &file.geometry;
    let driver = DriverCase {
        geometry: RotorGeometry {
            hub_height: g.hub_height,
            overhang: g.overhang,
            shaft_tilt: g.shaft_tilt_deg.to_radians(),
            precone: g.precone_deg.to_radians(),
        },
        rotor_speed: file.operation.rotor_speed_rpm * std::f64::consts::PI / 30.0,
        pitch: file.operation.pitch_deg.to_radians(),
        initial_azimuth: file.operation.initial_azimuth_deg.to_radians(),
        base_motion,
        dt: file.time.dt,
        t_max: file.time.t_max,
    };
    Ok(LoadedCase {
        description: file.description,
        subsystem,
        driver,
    })
}
