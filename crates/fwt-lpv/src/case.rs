//! The `[body2d]` section of `fwt-sim run` case files: a 2D floating section rolling about its
//! fixed centre of gravity with pose-dependent hydrodynamics (thesis 4.3), in one of the model
//! variants of thesis Table 4.2.
//!
//! ```toml
//! [initial]
//! pitch = 20.0                 # deg, reaches `assemble` as initial_q[4] in rad
//!
//! [body2d]
//! variant = "lpv_balanced"     # linear_conv | linear_ss | partly_nonlinear_conv | nonlinear_conv | lpv_balanced | lpv_raw | lpv_raw_jordan | lpv_balanced_uncorrected | lpv_physical
//! models = "models.json"       # grid models (fwt_lpv::models::GridModels), relative to the case file
//! out_of_grid = "clamp"        # or "error"
//! kernel_duration = 30.0       # s, convolution memory
//! # lpv_physical only (the gray box, fwt_lpv::physical):
//! physical_models = "models_physical.json"   # fwt_lpv::physical::PhysicalModels
//! states = 8                   # 8, 12 or 16 (thesis Table 4.1); must be in the file
//! ```
//!
//! `lpv_physical` takes λ∞ and Fb from `models` and the radiation from `physical_models`.
//! `lpv_raw_jordan` takes the raw models of `models` and turns each into real Jordan form when
//! the case is built (the incoherent bases of thesis 4.2.2.1, Fig. 4.26).

use std::path::Path;

use fwt_core::Subsystem;

use crate::body::{RollModel, RollingBody, Variant};
use crate::grid::OutOfGrid;
use crate::models::GridModels;
use crate::physical::PhysicalModels;

/// Environment of the case (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    pub gravity: f64,
    pub water_density: f64,
    pub water_depth: f64,
}

/// Subsystems and connections (`"subsystem.port"` pairs) that make up a `[body2d]` case.
pub struct Assembly {
    pub subsystems: Vec<Box<dyn Subsystem>>,
    pub connections: Vec<(String, String)>,
}

/// Why a `[body2d]` section cannot be built.
#[derive(Debug, thiserror::Error)]
#[error("{key}: {message}")]
pub struct CaseError {
    pub key: String,
    pub message: String,
}

fn err(key: &str, message: impl Into<String>) -> CaseError {
    CaseError {
        key: format!("body2d.{key}"),
        message: message.into(),
    }
}

const KEYS: [&str; 6] = [
    "variant",
    "models",
    "out_of_grid",
    "kernel_duration",
    "physical_models",
    "states",
];

/// Builds the subsystems of a `[body2d]` table. `initial_q` is the case's initial platform pose
/// `[x, y, z, roll, pitch, yaw]` (m, rad); `dt` the integration step (s).
pub fn assemble(
    table: &toml::Table,
    case_dir: &Path,
    initial_q: [f64; 6],
    env: &Environment,
    dt: f64,
) -> Result<Assembly, CaseError> {
    if initial_q
        .iter()
        .enumerate()
        .any(|(i, v)| i != 4 && *v != 0.0)
    {
        return Err(err(
            "initial",
            "the section only rolls about its fixed centre of gravity: only initial.pitch may be non-zero",
        ));
    }
    let model = roll_model(table, case_dir, env, dt)?;
    Ok(Assembly {
        subsystems: vec![Box::new(RollingBody::new(model, initial_q[4]))],
        connections: Vec::new(),
    })
}

/// The equations of a `[body2d]` table, as [`assemble`] wraps them in the [`RollingBody`]:
/// for driving the same model with the fixed-step [`crate::body::Simulator`] (tests, studies).
pub fn roll_model(
    table: &toml::Table,
    case_dir: &Path,
    env: &Environment,
    dt: f64,
) -> Result<RollModel, CaseError> {
    if let Some(k) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(err(
            k,
            format!("unknown key; expected one of {}", KEYS.join(", ")),
        ));
    }
    let names: Vec<&str> = Variant::ALL
        .iter()
        .chain(&[Variant::LpvPhysical])
        .map(|v| v.name())
        .collect();
    let variant = match table.get("variant") {
        Some(toml::Value::String(s)) => Variant::from_name(s).ok_or_else(|| {
            err(
                "variant",
                format!(
                    "`{s}` is not a variant; expected one of {}",
                    names.join(", ")
                ),
            )
        })?,
        Some(_) => return Err(err("variant", "expected a string")),
        None => {
            return Err(err(
                "variant",
                format!("missing; expected one of {}", names.join(", ")),
            ));
        }
    };
    let models_path = match table.get("models") {
        Some(toml::Value::String(s)) => case_dir.join(s),
        Some(_) => return Err(err("models", "expected a file name (string)")),
        None => case_dir.join("models.json"),
    };
    let policy = match table.get("out_of_grid") {
        None => OutOfGrid::Clamp,
        Some(toml::Value::String(s)) if s == "clamp" => OutOfGrid::Clamp,
        Some(toml::Value::String(s)) if s == "error" => OutOfGrid::Error,
        Some(_) => return Err(err("out_of_grid", "expected \"clamp\" or \"error\"")),
    };
    let kernel_duration = match table.get("kernel_duration") {
        None => 30.0,
        Some(toml::Value::Float(x)) if *x > 0.0 => *x,
        Some(toml::Value::Integer(x)) if *x > 0 => *x as f64,
        Some(_) => {
            return Err(err(
                "kernel_duration",
                "expected a positive number of seconds",
            ));
        }
    };
    let models = GridModels::load(&models_path).map_err(|e| {
        err(
            "models",
            format!(
                "{e} (build it with `cargo run --release -p fwt-lpv --example build_van_daalen`)"
            ),
        )
    })?;
    let mismatch = |what: &str, case: f64, file: f64| {
        err(
            "models",
            format!(
                "{} was built with {what} = {file}, the case has {case}",
                models_path.display()
            ),
        )
    };
    if (models.spec.rho - env.water_density).abs() > 1e-9 * env.water_density {
        return Err(mismatch(
            "water density",
            env.water_density,
            models.spec.rho,
        ));
    }
    if (models.spec.g - env.gravity).abs() > 1e-9 * env.gravity {
        return Err(mismatch("gravity", env.gravity, models.spec.g));
    }
    if (models.spec.depth - env.water_depth).abs() > 1e-9 * env.water_depth {
        return Err(mismatch("water depth", env.water_depth, models.spec.depth));
    }
    let physical_keys = ["physical_models", "states"];
    if variant != Variant::LpvPhysical
        && let Some(k) = physical_keys.iter().find(|k| table.contains_key(**k))
    {
        return Err(err(k, "only used by variant = \"lpv_physical\""));
    }
    if variant == Variant::LpvPhysical {
        let path = match table.get("physical_models") {
            Some(toml::Value::String(s)) => case_dir.join(s),
            Some(_) => return Err(err("physical_models", "expected a file name (string)")),
            None => case_dir.join("models_physical.json"),
        };
        let states = match table.get("states") {
            None => 8,
            Some(toml::Value::Integer(n)) if *n > 0 => *n as usize,
            Some(_) => return Err(err("states", "expected a positive integer (8, 12 or 16)")),
        };
        let physical = PhysicalModels::load(&path).map_err(|e| {
            err(
                "physical_models",
                format!(
                    "{e} (build it with `cargo run --release -p fwt-lpv --example build_van_daalen_physical`)"
                ),
            )
        })?;
        if physical.spec != models.spec {
            return Err(err(
                "physical_models",
                format!(
                    "{} and {} were built for different sections or environments",
                    path.display(),
                    models_path.display()
                ),
            ));
        }
        let family = physical
            .family(states)
            .map_err(|e| err("states", e.to_string()))?;
        RollModel::physical(&models, family, policy, dt, kernel_duration)
            .map_err(|e| err("physical_models", e.to_string()))
    } else {
        RollModel::new(&models, variant, policy, dt, kernel_duration)
            .map_err(|e| err("models", e.to_string()))
    }
}
