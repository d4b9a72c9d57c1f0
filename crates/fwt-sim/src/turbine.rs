//! The turbine sections of a case — `[rotor]`, `[base_motion]`, `[wind]`, `[aero]`, `[control]` —
//! turned into subsystems and connections: the rigid turbine of `fwt_struct::RigidTurbine`, the
//! rotor aerodynamics of `fwt_aero` on its moving blade sections, and the controller of
//! `fwt_control` as a discrete subsystem at its own sample period.
//!
//! Wiring (subsystem names `turbine`, `aero`, `control`):
//!
//! ```text
//!   turbine.hub_motion, .section_motion, .blade_pitch  -> aero
//!   aero.hub_loads                                      -> turbine.aero_loads
//!   turbine.generator_speed, .rotor_speed, .blade_pitch,
//!     .tower_top_fa_acceleration, .nacelle_fa_angular_acceleration,
//!     .platform_pitch_rate; aero.hub_wind_speed         -> control
//!   control.generator_torque, .blade_pitch_command      -> turbine
//! ```
//!
//! The aerodynamic states start in equilibrium with the initial motion (`AeroSubsystem::prime`),
//! as AeroDyn initialises its BEM states.

use std::path::Path;

use anyhow::{Context, Result, bail};
use fwt_core::{PortValues, Subsystem, port_offsets};
use fwt_struct::{
    BaseMotion, GeneratorTorqueSource, PitchSource, RigidTurbine, RigidTurbineSettings, RotorSpeed,
    Signal,
};

use crate::case::{BaseMotionSection, Case, SinusoidSection};
use crate::coordinator::AssemblyBuilder;
use crate::quantity::{Dimension, Quantity};

/// Name of the rigid-turbine subsystem in an assembly.
pub const TURBINE: &str = "turbine";

fn si(q: &Option<Quantity>, key: &str, dim: Dimension, unit: &str, default: f64) -> Result<f64> {
    match q {
        None => Ok(default),
        Some(q) => q
            .to_si(dim, unit)
            .map_err(|m| anyhow::anyhow!("{key}: {m}")),
    }
}

/// The platform DoFs a `[base_motion]` section holds: sway, roll and yaw for `mode = "planar"`
/// (the planar joint of thesis 4.4), none otherwise.
pub fn held_platform_dofs(section: Option<&BaseMotionSection>) -> [bool; 6] {
    match section {
        Some(b) if b.mode == "planar" => [false, true, false, true, false, true],
        _ => [false; 6],
    }
}

/// The platform motion a `[base_motion]` section describes (signals in m and rad).
pub fn base_motion(case: &Case, section: Option<&BaseMotionSection>) -> Result<BaseMotion> {
    let Some(b) = section else {
        return Ok(BaseMotion::Free);
    };
    let sinusoids = [&b.surge, &b.sway, &b.heave, &b.roll, &b.pitch, &b.yaw];
    let names = ["surge", "sway", "heave", "roll", "pitch", "yaw"];
    let any_sinusoid = sinusoids.iter().any(|s| s.is_some());
    match b.mode.as_str() {
        "free" | "fixed" | "planar" => {
            if any_sinusoid || b.file.is_some() {
                bail!(
                    "base_motion: signals (file or sinusoids) need mode = \"prescribed\", not \"{}\"",
                    b.mode
                );
            }
            Ok(if b.mode == "fixed" {
                BaseMotion::Fixed
            } else {
                // "planar": free, with sway, roll and yaw held (`held_platform_dofs`)
                BaseMotion::Free
            })
        }
        "prescribed" => {
            let mut signals: [Option<Signal>; 6] = Default::default();
            if let Some(f) = &b.file {
                if any_sinusoid {
                    bail!("base_motion: give either `file` or sinusoids, not both");
                }
                let path = case.resolve(f);
                let out = crate::output::read_openfast_out(&path)
                    .with_context(|| format!("base_motion.file {}", path.display()))?;
                let time = out.time().to_vec();
                for (k, ch) in [
                    "PtfmSurge",
                    "PtfmSway",
                    "PtfmHeave",
                    "PtfmRoll",
                    "PtfmPitch",
                    "PtfmYaw",
                ]
                .iter()
                .enumerate()
                {
                    let Some(v) = out.channel(ch) else { continue };
                    let scale = if k >= 3 { 1f64.to_radians() } else { 1.0 };
                    signals[k] = Some(Signal::Series {
                        time: time.clone(),
                        value: v.iter().map(|x| x * scale).collect(),
                    });
                }
                if signals.iter().all(|s| s.is_none()) {
                    bail!(
                        "base_motion.file {}: none of the channels PtfmSurge..PtfmYaw is in it",
                        path.display()
                    );
                }
            } else {
                for k in 0..6 {
                    if let Some(s) = sinusoids[k] {
                        signals[k] = Some(sinusoid(s, names[k], k >= 3)?);
                    }
                }
                if signals.iter().all(|s| s.is_none()) {
                    bail!(
                        "base_motion: mode = \"prescribed\" needs `file` or at least one of [base_motion.surge] .. [base_motion.yaw]"
                    );
                }
            }
            Ok(BaseMotion::Prescribed(Box::new(signals)))
        }
        other => bail!(
            "base_motion.mode: `{other}` is not one of {}",
            crate::case::BASE_MOTION_MODES.join(", ")
        ),
    }
}

fn sinusoid(s: &SinusoidSection, dof: &str, angle: bool) -> Result<Signal> {
    let (dim, unit) = if angle {
        (Dimension::Angle, "deg")
    } else {
        (Dimension::Length, "m")
    };
    let key = |k: &str| format!("base_motion.{dof}.{k}");
    Ok(Signal::Sinusoid {
        amplitude: si(
            &Some(s.amplitude.clone()),
            &key("amplitude"),
            dim,
            unit,
            0.0,
        )?,
        frequency: si(
            &Some(s.frequency.clone()),
            &key("frequency"),
            Dimension::Frequency,
            "Hz",
            0.0,
        )?,
        mean: si(&s.mean, &key("mean"), dim, unit, 0.0)?,
        phase: si(&s.phase, &key("phase"), Dimension::Angle, "deg", 0.0)?,
    })
}

/// Whether the case's tower is flexible (`[tower] model = "flexible"`).
pub fn flexible_tower(case: &Case) -> Result<bool> {
    match case.file.tower.as_ref().map(|t| t.model.as_str()) {
        None | Some("rigid") => Ok(false),
        Some("flexible") => Ok(true),
        Some(other) => bail!("tower.model: `{other}` is not one of rigid, flexible"),
    }
}

/// Adds the turbine (and its aerodynamics and controller, when the case has them) to `b`.
/// `platform_loads` are the `(input name, "subsystem.output")` pairs of the loads acting on the
/// platform (hydrodynamics, mooring); they move a free base only: with a fixed or prescribed base
/// they are computed (their channels are written) but do not act. Without `[rotor]` the turbine is
/// parked (rotor held at zero speed, azimuth 0). `output_root` is where a controller library may
/// write.
pub fn add_turbine(
    case: &Case,
    b: &mut AssemblyBuilder,
    platform_loads: &[(String, String)],
    output_root: &Path,
) -> Result<()> {
    let f = &case.file;
    let parked = crate::case::RotorSection::parked();
    let rotor = f.rotor.as_ref().unwrap_or(&parked);
    let mut structure = case
        .structure
        .clone()
        .context("the case has no [structure]")?;
    if let Some(t) = &rotor.shaft_tilt {
        structure.rotor.shaft_tilt_deg = si(
            &Some(t.clone()),
            "rotor.shaft_tilt",
            Dimension::Angle,
            "deg",
            0.0,
        )?
        .to_degrees();
    }
    if let Some(c) = &rotor.precone {
        structure.rotor.precone_deg = si(
            &Some(c.clone()),
            "rotor.precone",
            Dimension::Angle,
            "deg",
            0.0,
        )?
        .to_degrees();
    }
    if let Some(h) = &rotor.hub_height {
        // The AeroDyn driver's HubHt: the apex at this height, Twr2Shft follows.
        let h = si(
            &Some(h.clone()),
            "rotor.hub_height",
            Dimension::Length,
            "m",
            0.0,
        )?;
        let r = &mut structure.rotor;
        r.twr2shft =
            h - structure.tower.top_height - r.overhang * r.shaft_tilt_deg.to_radians().sin();
    }
    let speed = si(
        &rotor.initial_speed,
        "rotor.initial_speed",
        Dimension::AngularVelocity,
        "rpm",
        0.0,
    )?;
    let azimuth = si(
        &rotor.initial_azimuth,
        "rotor.initial_azimuth",
        Dimension::Angle,
        "deg",
        0.0,
    )?;
    let pitch = si(&rotor.pitch, "rotor.pitch", Dimension::Angle, "deg", 0.0)?;
    let rotor_speed = match rotor.speed.as_str() {
        "free" => RotorSpeed::Free { initial: speed },
        "held" => RotorSpeed::Held { speed },
        other => bail!("rotor.speed: `{other}` is not one of free, held"),
    };
    let flexible_blades = match f.blades.as_ref().map(|b| b.model.as_str()) {
        None | Some("rigid") => false,
        Some("flexible") => true,
        Some(other) => bail!("blades.model: `{other}` is not one of rigid, flexible"),
    };
    if flexible_blades {
        // The chains carry the blades' mass; the rigid rotor keeps the hub's.
        structure.rotor.blade.density_scale = 0.0;
    }
    let base = base_motion(case, f.base_motion.as_ref())?;
    let free_base = matches!(base, BaseMotion::Free);
    let platform_loads: &[(String, String)] = if free_base { platform_loads } else { &[] };
    // A flexible tower: a chain between the platform and the nacelle, inside the turbine.
    let tower = if flexible_tower(case)? {
        let t = f.tower.as_ref().context("[tower]")?;
        let tw = &structure.tower;
        let length = tw.top_height - tw.base_height;
        let (_, _, chain) = crate::blades::tower_model(case, t, length)?;
        Some(
            fwt_struct::FlexibleTower::new(chain, tw.base_height, length)
                .map_err(|e| anyhow::anyhow!("tower: {e}"))?,
        )
    } else {
        None
    };
    let yaw_bearing = match f.tower.as_ref().map(|t| (t, t.yaw_stiffness)) {
        Some((t, Some(stiffness))) => {
            if tower.is_none() {
                bail!(
                    "tower.yaw_stiffness: the yaw bearing is a DoF of the flexible tower's top; with tower.model = \"rigid\" leave the tower's yaw keys out (the bearing is then rigid)"
                );
            }
            Some(fwt_struct::YawBearing {
                stiffness,
                damping: t.yaw_damping.unwrap_or(0.0),
                neutral: si(
                    &t.yaw_neutral,
                    "tower.yaw_neutral",
                    Dimension::Angle,
                    "deg",
                    0.0,
                )?,
                initial: si(
                    &t.initial_yaw,
                    "tower.initial_yaw",
                    Dimension::Angle,
                    "deg",
                    0.0,
                )?,
            })
        }
        Some((t, None))
            if t.yaw_damping.is_some() || t.yaw_neutral.is_some() || t.initial_yaw.is_some() =>
        {
            bail!(
                "tower.yaw_damping / yaw_neutral / initial_yaw: need tower.yaw_stiffness (the yaw bearing's spring)"
            )
        }
        _ => None,
    };
    // Aerodynamics first: its stations are the turbine's section radii.
    let aero = match &f.aero {
        None => None,
        Some(a) => {
            let wind = f.wind.as_ref().context("[aero] needs [wind]")?;
            let rotor_name = a.rotor.describe(&case.path);
            let def = a
                .rotor
                .load(&case.path)
                .with_context(|| format!("aero.rotor {rotor_name}"))?;
            if def.n_blades != structure.rotor.blades {
                bail!(
                    "aero.rotor {} has {} blades, the structure {}",
                    rotor_name,
                    def.n_blades,
                    structure.rotor.blades
                );
            }
            if !(a.air_density > 0.0) {
                bail!("aero.air_density: must be > 0, got {}", a.air_density);
            }
            let field = wind
                .build(
                    &case.path,
                    structure.tower.top_height + structure.rotor.twr2shft,
                )
                .context("[wind]")?;
            let stations = fwt_aero::case::nearest_stations(&def, &a.node_spans);
            let model = fwt_aero::rotor::RotorModel::new(def, a.model.options(a.air_density))
                .context("[aero]")?;
            Some(
                fwt_aero::subsystem::AeroSubsystem::new("aero", model, field, stations)
                    .map_err(|e| anyhow::anyhow!("aero.node_spans: {e}"))?,
            )
        }
    };
    let section_radii: Vec<f64> = aero
        .as_ref()
        .map(|a| (0..a.model.stations()).map(|k| a.model.radius(k)).collect())
        .unwrap_or_default();
    let section_radii_for_blades = section_radii.clone();
    let controlled = f.control.is_some();
    let settings = RigidTurbineSettings {
        held_platform_dofs: held_platform_dofs(f.base_motion.as_ref()),
        gravity: f.environment.gravity,
        gearbox_ratio: rotor.gearbox_ratio,
        generator_inertia: rotor.generator_inertia,
        generator_efficiency: rotor.generator_efficiency,
        base,
        rotor_speed,
        initial_azimuth: azimuth,
        pitch: if controlled {
            PitchSource::Commanded
        } else {
            PitchSource::Fixed([pitch; 3])
        },
        generator_torque: if controlled {
            GeneratorTorqueSource::Input
        } else {
            GeneratorTorqueSource::Constant(rotor.generator_torque)
        },
        aero_loads: aero.is_some(),
        platform_loads: platform_loads.iter().map(|(n, _)| n.clone()).collect(),
        tower,
        rotor_loads: if flexible_blades {
            vec![("blade_loads".into(), 3)]
        } else {
            vec![]
        },
        initial_pose: case.initial_q,
        initial_rates: [0.0; 6],
        section_radii,
        imu_offset: rotor.imu_offset,
        drivetrain_torsion: rotor.drivetrain_stiffness.map(|stiffness| {
            fwt_struct::DrivetrainTorsion {
                stiffness,
                damping: rotor.drivetrain_damping.unwrap_or(0.0),
            }
        }),
        yaw_bearing,
    };
    let turbine = RigidTurbine::new(TURBINE, &structure, settings)
        .map_err(|e| anyhow::anyhow!("{}: rotor/structure: {e}", case.path.display()))?;
    for (name, from) in platform_loads {
        b.connect(from, &format!("{TURBINE}.{name}"));
    }
    if let Some(mut aero) = aero {
        let (q0, qd0) = turbine.initial_state();
        let y = turbine.outputs_at(0.0, &q0, &qd0, &vec![0.0; q0.len()], [pitch; 3]);
        let y_off = port_offsets(turbine.output_ports());
        let mut u = Vec::new();
        use fwt_struct::rigid_turbine::output;
        for p in [
            output::HUB_MOTION,
            output::SECTION_MOTION,
            output::BLADE_PITCH,
        ] {
            u.extend_from_slice(&y[y_off[p]..y_off[p + 1]]);
        }
        let u_off = port_offsets(aero.input_ports());
        aero.prime(0.0, &PortValues::new(&u, &u_off))
            .map_err(|e| anyhow::anyhow!("aero: initial states: {e}"))?;
        b.add(Box::new(aero));
        for p in ["hub_motion", "blade_pitch"] {
            b.connect(&format!("{TURBINE}.{p}"), &format!("aero.{p}"));
        }
        if flexible_blades {
            // the sections of the deformed blades, and their loads back onto them
            b.connect("rotor.section_motion", "aero.section_motion");
            b.connect("aero.section_loads", "rotor.section_loads");
        } else {
            b.connect(&format!("{TURBINE}.section_motion"), "aero.section_motion");
        }
        b.connect("aero.hub_loads", &format!("{TURBINE}.aero_loads"));
    }
    if let Some(c) = &f.control {
        let initial = fwt_control::ControllerCommands {
            generator_torque: rotor.generator_torque,
            blade_pitch: [pitch; 3],
        };
        let control = c
            .build_subsystem(
                "control",
                case.path.parent().unwrap_or(Path::new(".")),
                case.dt,
                output_root,
                initial,
                speed * rotor.gearbox_ratio,
                rotor.generator_efficiency,
            )
            .context("[control]")?;
        b.add(control);
        for p in [
            "generator_speed",
            "rotor_speed",
            "blade_pitch",
            "tower_top_fa_acceleration",
            "nacelle_fa_angular_acceleration",
            "platform_pitch_rate",
        ] {
            b.connect(&format!("{TURBINE}.{p}"), &format!("control.{p}"));
        }
        b.connect("aero.hub_wind_speed", "control.hub_wind_speed");
        b.connect(
            "control.generator_torque",
            &format!("{TURBINE}.generator_torque"),
        );
        b.connect(
            "control.blade_pitch_command",
            &format!("{TURBINE}.blade_pitch_command"),
        );
    }
    if let Some(blades) = f.blades.as_ref().filter(|_| flexible_blades) {
        let (q0, qd0) = turbine.initial_state();
        let y = turbine.outputs_at(0.0, &q0, &qd0, &vec![0.0; q0.len()], [pitch; 3]);
        let y_off = port_offsets(turbine.output_ports());
        use fwt_struct::rigid_turbine::output;
        let hub = &y[y_off[output::HUB_MOTION]..y_off[output::HUB_MOTION + 1]];
        let r = &structure.rotor;
        crate::blades::add_flexible_blades(
            case,
            blades,
            b,
            TURBINE,
            r.blades,
            r.hub_radius,
            r.tip_radius,
            r.precone_deg.to_radians(),
            pitch,
            hub,
            &section_radii_for_blades,
        )?;
    }
    b.add(Box::new(turbine));
    Ok(())
}
