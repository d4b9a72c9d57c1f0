//! The sea of a case: `[waves]` (JONSWAP synthesis or reference components) and the subsystems
//! that use it under `[hydro]` — the first-order excitation and `Wave1Elev` of the platform
//! (`fwt_hydro::platform::PlatformHydro`) and the viscous-drag members
//! (`fwt_hydro::drag::MorisonDrag`).

use std::path::Path;

use anyhow::{Context, Result};
use fwt_hydro::drag::{DragMember, DragModel, DragSea, MorisonDrag};
use fwt_hydro::platform::PlatformHydro;
use fwt_hydro::wamit::{Dimensions, read_wamit3};
use fwt_hydro::waves::{Jonswap, WaveTrain};

use crate::case::{Case, WaveSpec};

/// The incident sea of the case and its heading (rad), `None` without `[waves]`.
pub fn sea_state(case: &Case) -> Result<Option<(WaveTrain, f64)>> {
    let Some(w) = &case.file.waves else {
        return Ok(None);
    };
    let (spec, heading) = w.resolve(&case.path)?;
    Ok(Some(match spec {
        WaveSpec::Jonswap {
            hs,
            tp,
            gamma,
            omega_min,
            omega_max,
            d_omega,
            seed,
        } => (
            WaveTrain::random_phase(
                &Jonswap { hs, tp, gamma },
                omega_min,
                omega_max,
                d_omega,
                seed,
            )
            .with_context(|| format!("{}: [waves]", case.path.display()))?,
            heading.unwrap_or(0.0),
        ),
        WaveSpec::Components { file, fft_points } => {
            let c = fwt_hydro::wave_components::read_wave_components(&file)?;
            (c.wave_train(fft_points)?, heading.unwrap_or(c.direction))
        }
    }))
}

/// Adds the excitation of `sea` and its `Wave1Elev` to the platform subsystem: frequency
/// synthesis from `<wamit_root>.3` (thesis Eq. 2.5, HydroDyn `ExctnMod = 1`, `ExctnDisp = 0`), or
/// the state-space model of `waves.excitation_file` (`ExctnMod = 2`).
pub fn with_waves(
    case: &Case,
    hydro: PlatformHydro,
    wamit_root: &Path,
    dims: &Dimensions,
    sea: &(WaveTrain, f64),
) -> Result<PlatformHydro> {
    if let Some(w) = &case.file.waves
        && w.excitation == "state_space"
    {
        let file = case.resolve(
            w.excitation_file
                .as_ref()
                .context("waves.excitation_file is missing")?,
        );
        let m = fwt_ident::hydrodyn::read_ssexctn(&file)?;
        let model = fwt_hydro::excitation_ss::ExcitationStateSpace {
            a: m.model.a,
            b: m.model.b,
            c: m.model.c,
            time_advance: m.model.time_advance,
        };
        return Ok(hydro
            .with_excitation_state_space(model, sea.0.clone())
            .with_context(|| format!("{}: the excitation model", file.display()))?
            .with_wave_elevation(sea.0.clone()));
    }
    let mut three = wamit_root.as_os_str().to_owned();
    three.push(".3");
    let table = read_wamit3(Path::new(&three), dims)?;
    let excitation = sea.0.excitation(&table, sea.1).with_context(|| {
        format!(
            "{}: the excitation of heading {} deg",
            Path::new(&three).display(),
            sea.1.to_degrees()
        )
    })?;
    Ok(hydro
        .with_excitation(excitation)
        .with_wave_elevation(sea.0.clone())
        .with_wave_record(case.dt, case.duration))
}

/// The drag members of `[[hydro.drag_members]]` as a subsystem `drag` (in the case's sea, or in
/// still water), `None` without members.
pub fn drag_subsystem(case: &Case, sea: Option<&(WaveTrain, f64)>) -> Result<Option<MorisonDrag>> {
    let Some(h) = &case.file.hydro else {
        return Ok(None);
    };
    if h.drag_members.is_empty() {
        return Ok(None);
    }
    let env = &case.file.environment;
    let members: Vec<DragMember> = h
        .drag_members
        .iter()
        .map(|m| DragMember {
            start: m.start,
            end: m.end,
            diameter: m.diameter,
            cd_transverse: m.cd_transverse,
            cd_end_plate: m.cd_axial,
            elements: m.strip_count(),
        })
        .collect();
    let mut model = DragModel::new(
        env.water_density,
        &members,
        sea.map(|(waves, heading)| DragSea {
            waves,
            heading: *heading,
            depth: env.water_depth,
            g: env.gravity,
        }),
    )
    .with_context(|| format!("{}: hydro.drag_members", case.path.display()))?;
    model.with_wave_record(case.dt, case.duration);
    Ok(Some(MorisonDrag::new("drag", model)))
}
