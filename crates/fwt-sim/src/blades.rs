//! `[blades] model = "flexible"`: each blade a [`fwt_struct::FlexibleBlade`] (a chain of
//! floating-frame Craig-Bampton substructures) on the turbine's hub.
//!
//! Wiring (subsystem names `blade1`, `blade2`, ...): `turbine.hub_motion -> bladeK.hub_motion`.
//! The blades' root loads are an output (`bladeK.root_loads`) and channels; in this version they
//! do not act back on the turbine, so flexible blades need a held rotor and a fixed or prescribed
//! base (a free rotor or platform with flexible blades is the full flexible turbine of a later
//! issue, refused with that reason rather than run with the rigid blades' inertia).
//!
//! Section properties: a BeamDyn blade (`beamdyn_primary`, its `BldFile`, or `beamdyn_blade`
//! overriding it), or an ElastoDyn blade (`elastodyn_blade`, with the BeamDyn blade for EA, GJ
//! and the rotary inertias ElastoDyn's file lacks). Structural damping: the BeamDyn file's
//! stiffness-proportional coefficients in both cases.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fwt_core::rigid::{MOTION_LEN, RigidMotion};
use fwt_struct::beam::{BeamMember, ModeSelection, ReducedMember, StiffnessDamping};
use fwt_struct::readers::beamdyn::{
    beamdyn_blade_stations, read_beamdyn_blade, read_beamdyn_primary,
};
use fwt_struct::readers::elastodyn::{
    MissingBladeProperties, elastodyn_blade_stations, read_elastodyn_blade,
};
use fwt_struct::{BladeMounting, FlexibleBlade, FlexibleChain};

use crate::case::{BladesSection, Case};
use crate::coordinator::AssemblyBuilder;

/// The built blade model: member, reduction and chain of one blade (all blades are identical).
pub struct BladeModel {
    pub member: BeamMember,
    pub reduced: ReducedMember,
    pub chain: FlexibleChain,
    pub length: f64,
}

fn mode_selection(s: &BladesSection) -> Result<ModeSelection> {
    modes_from(&s.modes, s.modes_count, "blades")
}

/// `modes` (a fraction or "all") / `modes_count` of a `[blades]` or `[tower]` section.
pub fn modes_from(
    modes: &Option<toml::Value>,
    count: Option<usize>,
    section: &str,
) -> Result<ModeSelection> {
    match (modes, count) {
        (Some(_), Some(_)) => bail!("{section}: give `modes` or `modes_count`, not both"),
        (None, Some(n)) => Ok(ModeSelection::Count(n)),
        (None, None) => Ok(ModeSelection::THESIS),
        (Some(toml::Value::String(v)), None) if v == "all" => Ok(ModeSelection::All),
        (Some(toml::Value::Float(f)), None) if (0.0..=1.0).contains(f) => {
            Ok(ModeSelection::Fraction(*f))
        }
        (Some(toml::Value::Integer(i)), None) if *i == 0 || *i == 1 => {
            Ok(ModeSelection::Fraction(*i as f64))
        }
        (Some(v), None) => bail!(
            "{section}.modes: expected a fraction in [0, 1] (e.g. 0.125) or \"all\", got {v} (a count is `modes_count`)"
        ),
    }
}

/// Reads the blade files and builds the member, its reduction and the chain.
pub fn blade_model(case: &Case, s: &BladesSection, span: f64) -> Result<BladeModel> {
    if s.elements_per_interval == 0 {
        bail!("blades.elements_per_interval: must be at least 1");
    }
    let ratios = match (
        s.axial_per_bending,
        s.torsion_per_bending,
        s.polar_gyration_squared,
    ) {
        (None, None, None) => None,
        (Some(a), Some(t), Some(g)) => {
            for (k, v) in [
                ("axial_per_bending", a),
                ("torsion_per_bending", t),
                ("polar_gyration_squared", g),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    bail!("blades.{k}: must be positive, got {v}");
                }
            }
            if s.elastodyn_blade.is_none()
                || s.beamdyn_primary.is_some()
                || s.beamdyn_blade.is_some()
            {
                bail!(
                    "blades: the ratios axial_per_bending/torsion_per_bending/polar_gyration_squared are for an `elastodyn_blade` without BeamDyn files"
                );
            }
            Some(MissingBladeProperties::Ratios {
                axial_per_bending: a,
                torsion_per_bending: t,
                polar_gyration_squared: g,
            })
        }
        _ => bail!(
            "blades: give all of axial_per_bending, torsion_per_bending, polar_gyration_squared, or none"
        ),
    };
    let (stations, length, file_damping) = match (ratios, &s.elastodyn_blade) {
        (Some(missing), Some(p)) => {
            let path = case.resolve(p);
            let ed = read_elastodyn_blade(&path)
                .with_context(|| format!("blades.elastodyn_blade {}", path.display()))?;
            let st = elastodyn_blade_stations(&ed, span, missing)
                .map_err(|e| anyhow::anyhow!("blades: {e}"))?;
            (st, span, None)
        }
        _ => {
            let primary_path = s
                .beamdyn_primary
                .as_ref()
                .map(|p| case.resolve(p))
                .context("blades: `beamdyn_primary` (the BeamDyn blade's key points) is required, or an `elastodyn_blade` with axial_per_bending/torsion_per_bending/polar_gyration_squared")?;
            let primary = read_beamdyn_primary(&primary_path)
                .with_context(|| format!("blades.beamdyn_primary {}", primary_path.display()))?;
            let blade_path: PathBuf = match &s.beamdyn_blade {
                Some(p) => case.resolve(p),
                None => {
                    let named = Path::new(&primary.blade_file);
                    if named.is_absolute() {
                        named.to_path_buf()
                    } else {
                        primary_path.parent().unwrap_or(Path::new(".")).join(named)
                    }
                }
            };
            let bd = read_beamdyn_blade(&blade_path)
                .with_context(|| format!("blades: BeamDyn blade {}", blade_path.display()))?;
            match &s.elastodyn_blade {
                None => {
                    let st = beamdyn_blade_stations(&primary, &bd)
                        .map_err(|e| anyhow::anyhow!("blades: {e}"))?;
                    let l = st.last().map(|x| x.z).unwrap_or(0.0) - st[0].z;
                    (st, l, Some(bd.damping()))
                }
                Some(p) => {
                    let path = case.resolve(p);
                    let ed = read_elastodyn_blade(&path)
                        .with_context(|| format!("blades.elastodyn_blade {}", path.display()))?;
                    let st =
                        elastodyn_blade_stations(&ed, span, MissingBladeProperties::BeamDyn(&bd))
                            .map_err(|e| anyhow::anyhow!("blades: {e}"))?;
                    (st, span, Some(bd.damping()))
                }
            }
        }
    };
    let damping = match (s.damping, file_damping) {
        (Some(d), _) => {
            if d.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                bail!("blades.damping: must be finite and >= 0, got {d:?}");
            }
            StiffnessDamping {
                axial: d[0],
                bending_x: d[1],
                bending_y: d[2],
                torsion: d[3],
                shear: [0.0; 2],
            }
        }
        (None, Some(d)) => d,
        (None, None) => bail!(
            "blades.damping: required without a BeamDyn file ([axial, bending x, bending y, torsion] stiffness-proportional coefficients, s)"
        ),
    };
    let scale = s.torsional_stiffness_scale;
    if !(scale.is_finite() && scale > 0.0) {
        bail!("blades.torsional_stiffness_scale: must be positive, got {scale}");
    }
    let stations: Vec<_> = stations
        .into_iter()
        .map(|mut st| {
            st.section.torsional_stiffness *= scale;
            st
        })
        .collect();
    let stations: Vec<_> = if s.shear_deformation {
        stations
    } else {
        stations
            .into_iter()
            .map(|mut st| {
                st.section.shear_stiffness = [0.0; 2];
                st
            })
            .collect()
    };
    if (length - span).abs() > 1e-6 * span {
        bail!(
            "blades: the blade is {length} m long but the structure's rotor spans {span} m from hub to tip (TipRad - HubRad)"
        );
    }
    let member = BeamMember::from_stations(&stations, s.elements_per_interval)
        .map_err(|e| anyhow::anyhow!("blades: {e}"))?
        .with_damping(damping);
    let modes = mode_selection(s)?;
    let reduced = ReducedMember::split_evenly(&member, s.substructures, modes)
        .map_err(|e| anyhow::anyhow!("blades.substructures: {e}"))?;
    let chain =
        FlexibleChain::new(&member, &reduced).map_err(|e| anyhow::anyhow!("blades: {e}"))?;
    Ok(BladeModel {
        member,
        reduced,
        chain,
        length,
    })
}

/// Adds the flexible rotor (`rotor`: one chain per blade, `fwt_struct::FlexibleRotor`) fed by
/// `turbine.hub_motion` and `turbine.blade_pitch`, its root loads into `turbine.blade_loads`;
/// `hub_at_start` is the hub motion at t = 0 (for the quasi-static initial deflection) and
/// `section_radii` the aerodynamic sections' distances from the apex (empty: no aerodynamics;
/// otherwise the caller wires `rotor.section_motion` and `rotor.section_loads` to the aero).
#[allow(clippy::too_many_arguments)]
pub fn add_flexible_blades(
    case: &Case,
    s: &BladesSection,
    b: &mut AssemblyBuilder,
    turbine: &str,
    blades: usize,
    hub_radius: f64,
    tip_radius: f64,
    precone: f64,
    pitch: f64,
    hub_at_start: &[f64],
    section_radii: &[f64],
) -> Result<()> {
    let model = blade_model(case, s, tip_radius - hub_radius)?;
    if hub_at_start.len() < MOTION_LEN {
        bail!("blades: the turbine gave no hub motion");
    }
    let hub = RigidMotion::read(hub_at_start);
    let mut list = Vec::with_capacity(blades);
    for k in 0..blades {
        let mounting = BladeMounting {
            index: k,
            blades,
            hub_radius,
            precone,
            pitch,
            gravity: case.file.environment.gravity,
        };
        let name = format!("blade{}", k + 1);
        let mut blade = FlexibleBlade::new(&name, model.chain.clone(), mounting, model.length)
            .map_err(|e| anyhow::anyhow!("blades: {e}"))?;
        match s.initial_deflection.as_str() {
            "zero" => {}
            "static" => {
                let q = blade
                    .static_deflection(&hub)
                    .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                blade = blade
                    .with_initial_deflection(q)
                    .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            }
            other => bail!("blades.initial_deflection: `{other}` is not one of zero, static"),
        }
        list.push(blade);
    }
    let spans: Vec<f64> = section_radii.iter().map(|r| r - hub_radius).collect();
    let rotor = fwt_struct::FlexibleRotor::new("rotor", list, &spans)
        .map_err(|e| anyhow::anyhow!("blades: {e}"))?;
    b.add(Box::new(rotor));
    b.connect(&format!("{turbine}.hub_motion"), "rotor.hub_motion");
    b.connect(&format!("{turbine}.blade_pitch"), "rotor.blade_pitch");
    b.connect("rotor.root_loads", &format!("{turbine}.blade_loads"));
    Ok(())
}

/// The flexible tower of a `[tower] model = "flexible"` section, `length` = TowerHt - TowerBsHt.
pub fn tower_model(
    case: &Case,
    s: &crate::case::TowerSection,
    length: f64,
) -> Result<(BeamMember, ReducedMember, FlexibleChain)> {
    use fwt_struct::readers::elastodyn::{
        TowerMaterial, elastodyn_tower_stations, read_elastodyn_tower,
    };
    if s.elements_per_interval == 0 {
        bail!("tower.elements_per_interval: must be at least 1");
    }
    let path = s
        .elastodyn_tower
        .as_ref()
        .map(|p| case.resolve(p))
        .context("tower: `elastodyn_tower` (the ElastoDyn tower file) is required")?;
    let tower = read_elastodyn_tower(&path)
        .with_context(|| format!("tower.elastodyn_tower {}", path.display()))?;
    let mut stations = elastodyn_tower_stations(&tower, length, &TowerMaterial::NREL_5MW_STEEL)
        .map_err(|e| anyhow::anyhow!("tower: {e}"))?;
    let scale = s.torsional_stiffness_scale;
    if !(scale.is_finite() && scale > 0.0) {
        bail!("tower.torsional_stiffness_scale: must be positive, got {scale}");
    }
    let bending = s.bending_stiffness_scale;
    if !(bending.is_finite() && bending > 0.0) {
        bail!("tower.bending_stiffness_scale: must be positive, got {bending}");
    }
    for st in &mut stations {
        st.section.torsional_stiffness *= scale;
        st.section.bending_stiffness_x *= bending;
        st.section.bending_stiffness_y *= bending;
    }
    if s.damping.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        bail!(
            "tower.damping: must be finite and >= 0, got {:?}",
            s.damping
        );
    }
    let member = BeamMember::from_stations(&stations, s.elements_per_interval)
        .map_err(|e| anyhow::anyhow!("tower: {e}"))?
        .with_damping(StiffnessDamping {
            axial: s.damping[0],
            bending_x: s.damping[1],
            bending_y: s.damping[2],
            torsion: s.damping[3],
            shear: [0.0; 2],
        });
    let modes = modes_from(&s.modes, s.modes_count, "tower")?;
    let reduced = ReducedMember::split_evenly(&member, s.substructures, modes)
        .map_err(|e| anyhow::anyhow!("tower.substructures: {e}"))?;
    let chain = FlexibleChain::new(&member, &reduced).map_err(|e| anyhow::anyhow!("tower: {e}"))?;
    Ok((member, reduced, chain))
}
