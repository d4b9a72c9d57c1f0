//! `[hydro] nonlinear = ...`: the pose-dependent hydrodynamic correction of `fwt_lpv::platform`
//! (thesis 4.4) as one more platform load beside the linear `hydro` subsystem. The model file
//! (`hydro.nonlinear_models`, default `hydro/barge_lpv.json`) is built by
//! `cargo run --release -p fwt-lpv --example build_itibarge`; its water density, gravity and
//! depth must equal the case's. `lpv_physical` takes its radiation models from
//! `hydro.nonlinear_physical_models` (default `hydro/barge_lpv_physical.json`, example
//! `build_itibarge_physical`), built for the same section.

use anyhow::{Context, Result, bail};
use fwt_lpv::barge::BargeModels;
use fwt_lpv::barge_physical::BargePhysicalModels;
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::platform::{PlatformOptions, PlatformVariant, PoseCorrection};

use crate::case::{Case, HydroSection};
use crate::coordinator::AssemblyBuilder;

/// Name of the correction subsystem.
pub const NAME: &str = "hydro_nl";

/// Adds the correction subsystem if the case asks for one; returns the platform load it drives
/// (`(load input name, output)`).
pub fn add(
    case: &Case,
    h: &HydroSection,
    b: &mut AssemblyBuilder,
    motion: &str,
) -> Result<Option<(String, String)>> {
    let Some(name) = &h.nonlinear else {
        return Ok(None);
    };
    let variant = PlatformVariant::from_name(name).with_context(|| {
        format!(
            "hydro.nonlinear: `{name}` is not one of {}",
            PlatformVariant::NAMES.join(", ")
        )
    })?;
    let path = case.resolve(
        h.nonlinear_models
            .as_deref()
            .unwrap_or(std::path::Path::new("hydro/barge_lpv.json")),
    );
    let models = BargeModels::load(&path).context("hydro.nonlinear_models")?;
    let env = &case.file.environment;
    for (what, case_v, model_v) in [
        (
            "environment.water_density",
            env.water_density,
            models.spec.rho,
        ),
        ("environment.gravity", env.gravity, models.spec.g),
        (
            "environment.water_depth",
            env.water_depth,
            models.spec.depth,
        ),
    ] {
        if (case_v - model_v).abs() > 1e-9 * model_v.abs() {
            bail!(
                "{what} = {case_v} but the models of {} were built with {model_v}",
                path.display()
            );
        }
    }
    let kernel_duration = h
        .kernel_t_max
        .as_ref()
        .map(|q| q.to_si(crate::quantity::Dimension::Time, "s"))
        .transpose()
        .map_err(anyhow::Error::msg)?
        .unwrap_or(60.0);
    let opts = PlatformOptions {
        variant,
        policy: match h.nonlinear_out_of_grid.as_deref() {
            None | Some("clamp") => OutOfGrid::Clamp,
            Some("error") => OutOfGrid::Error,
            Some(other) => bail!("hydro.nonlinear_out_of_grid: `{other}` is not clamp or error"),
        },
        velocity_terms: h.nonlinear_velocity_terms,
        dt: case.dt,
        kernel_duration,
    };
    let sub = if variant == PlatformVariant::LpvPhysical {
        let ppath = case.resolve(
            h.nonlinear_physical_models
                .as_deref()
                .unwrap_or(std::path::Path::new("hydro/barge_lpv_physical.json")),
        );
        let phys = BargePhysicalModels::load(&ppath).context("hydro.nonlinear_physical_models")?;
        if phys.spec != models.spec {
            bail!(
                "the gray-box models of {} were built for another section than {}",
                ppath.display(),
                path.display()
            );
        }
        PoseCorrection::with_radiation(NAME, models, phys.radiation_grid(), opts)
            .with_context(|| format!("hydro.nonlinear = {name} ({})", ppath.display()))?
    } else {
        PoseCorrection::new(NAME, models, opts)
            .with_context(|| format!("hydro.nonlinear = {name} ({})", path.display()))?
    };
    b.add(Box::new(sub));
    b.connect(motion, &format!("{NAME}.platform_motion"));
    Ok(Some((
        "hydro_nl_loads".into(),
        format!("{NAME}.hydro_nl_loads"),
    )))
}
