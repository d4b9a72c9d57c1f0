//! `fwt-sim control-replay CASE.toml --out DIR`: replays a recorded measurement sequence through a
//! controller, open loop, and writes the commands to `DIR/<stem>.out` (OpenFAST text format).
//!
//! The controller is the native Rust ROSCO or any Bladed-style shared library (the real ROSCO
//! `libdiscon.so`, or a user's own), chosen in the case. The sequence format is documented in
//! `fwt_control::replay`; the case keys below and in `docs/control.md`. Example:
//! `cases/nrel5mw/control_replay_native.toml`.

use anyhow::{Context, bail};
use fwt_control::replay::{read_sequence, replay, sequence_step};
use fwt_control::{ControllerConfig, ControllerInputs, ControllerKind};
use fwt_sim::output::{ChannelInfo, OpenFastOutWriter, OutHeader, OutputSink};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override a case value, e.g. `--set controller=\"library\"` (repeatable; as for `fwt-sim run`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// A control-replay case.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// One line describing the case (written into the `.out` header).
    #[serde(default)]
    pub description: String,
    /// `"native"` (Rust ROSCO) or `"library"` (Bladed-style shared library).
    pub controller: ControllerKind,
    /// The controller's parameter file (ROSCO `DISCON.IN`), relative to the case file. For a
    /// library it is passed as `accINFILE`.
    pub parameters: PathBuf,
    /// The recorded measurement sequence (CSV; time step = controller sample period, s; SI
    /// units and radians), relative to the case file.
    pub sequence: PathBuf,
    /// Library only: the shared library, relative to the case file, or `"auto"` (default):
    /// `$FWT_DISCON_LIB`, else `rosco/lib/libdiscon.so` of the installed `rosco` Python package.
    pub library: Option<String>,
    /// Library only: the exported procedure (default `"DISCON"`).
    pub procedure: Option<String>,
    /// Library only: blade pitch limits written to avrSWAP records 6 and 7, rad (default
    /// `[0, pi/2]`).
    pub pitch_limits: Option<[f64; 2]>,
    /// Native only: give the controller the inputs and sample period in single precision, as a
    /// Bladed library receives them (default `true`, so both controllers see the same numbers).
    pub single_precision: Option<bool>,
}

fn load_case(path: &Path, overrides: &[String]) -> anyhow::Result<Case> {
    let text = super::case_text(path, overrides)?;
    let case: Case =
        toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if case.controller == ControllerKind::Native {
        for (key, set) in [
            ("library", case.library.is_some()),
            ("procedure", case.procedure.is_some()),
            ("pitch_limits", case.pitch_limits.is_some()),
        ] {
            if set {
                bail!(
                    "{}: key `{key}` is only used with controller = \"library\"",
                    path.display()
                );
            }
        }
    } else if case.single_precision.is_some() {
        bail!(
            "{}: key `single_precision` is only used with controller = \"native\"",
            path.display()
        );
    }
    Ok(case)
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let case = load_case(&args.case, &args.overrides)?;
    let base = args.case.parent().unwrap_or(Path::new("."));
    let sequence_path = base.join(&case.sequence);
    let mut samples = read_sequence(&sequence_path)?;
    let dt = sequence_step(&sequence_path, &samples)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let stem = args
        .case
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "control_replay".into());
    let single_precision =
        case.controller == ControllerKind::Native && case.single_precision.unwrap_or(true);
    if single_precision {
        samples = samples
            .iter()
            .map(ControllerInputs::rounded_to_f32)
            .collect();
    }
    let config = ControllerConfig {
        controller: case.controller,
        parameters: case.parameters.clone(),
        library: case.library.clone(),
        procedure: case.procedure.clone(),
        pitch_limits: case.pitch_limits,
        floating_feedback_signal: None,
        gain_scale: None,
        run_up_gain_scale: None,
    };
    // a library receives DT in single precision; give the native the same when asked
    let dt_used = if single_precision {
        f64::from(dt as f32)
    } else {
        dt
    };
    // ROSCO writes its own debug file, <root>.RO.dbg, next to our output
    let mut controller = config
        .build(base, dt_used, &args.out.join(&stem))
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.case.display()))?;
    let description = if case.description.is_empty() {
        format!("control replay of {}", sequence_path.display())
    } else {
        case.description.clone()
    };
    let started = std::time::Instant::now();
    let (diag_names, out) = replay(controller.as_mut(), &samples)?;
    let elapsed = started.elapsed().as_secs_f64();
    let path = args.out.join(format!("{stem}.out"));
    let mut writer = OpenFastOutWriter::create(
        &path,
        OutHeader::new(format!("{description} -- {}", controller.describe())),
    )?
    .with_flush_interval(2000);
    let mut channels = vec![
        ChannelInfo::new("GenTq", "kN-m", "control"),
        ChannelInfo::new("BldPitch1", "deg", "control"),
        ChannelInfo::new("BldPitch2", "deg", "control"),
        ChannelInfo::new("BldPitch3", "deg", "control"),
        ChannelInfo::new("GenSpeed", "rpm", "input"),
        ChannelInfo::new("RotSpeed", "rpm", "input"),
        ChannelInfo::new("HorWindV", "m/s", "input"),
    ];
    // native diagnostics, in OpenFAST units
    let diag = controller.diagnostics();
    let scales: Vec<f64> = diag
        .iter()
        .map(|d| match d.unit {
            "rad/s" => 30.0 / std::f64::consts::PI,
            "rad" | "rad/s^2" => 180.0 / std::f64::consts::PI,
            _ => 1.0,
        })
        .collect();
    for d in &diag {
        let unit = match d.unit {
            "rad/s" => "rpm",
            "rad" => "deg",
            "rad/s^2" => "deg/s^2",
            u => u,
        };
        channels.push(ChannelInfo::new(d.name, unit, "controller"));
    }
    debug_assert_eq!(diag_names.len(), diag.len());
    writer.begin(&channels)?;
    let rpm = 30.0 / std::f64::consts::PI;
    let mut row = Vec::with_capacity(channels.len());
    for (s, u) in out.iter().zip(&samples) {
        row.clear();
        row.push(s.commands.generator_torque / 1000.0);
        row.extend(s.commands.blade_pitch.iter().map(|b| b.to_degrees()));
        row.extend([
            u.generator_speed * rpm,
            u.rotor_speed * rpm,
            u.hub_wind_speed,
        ]);
        row.extend(s.diagnostics.iter().zip(&scales).map(|(v, k)| v * k));
        writer.row(s.time, &row)?;
    }
    writer.finish()?;
    let torque_max = out
        .iter()
        .map(|s| s.commands.generator_torque)
        .fold(0.0, f64::max);
    let pitch_max = out
        .iter()
        .map(|s| s.commands.blade_pitch[0])
        .fold(0.0, f64::max);
    println!(
        "wrote {} ({} rows, {} channels, {}); controller time {elapsed:.3} s; max GenTq {:.1} kN-m, max BldPitch1 {:.2} deg",
        path.display(),
        out.len(),
        channels.len(),
        controller.describe(),
        torque_max / 1000.0,
        pitch_max.to_degrees()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cases() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw")
    }

    #[test]
    fn shipped_cases_parse_and_unknown_keys_are_refused() {
        for name in ["control_replay_native.toml", "control_replay_library.toml"] {
            let c = load_case(&cases().join(name), &[]).unwrap();
            assert_eq!(c.sequence, PathBuf::from("control_replay_sequence.csv"));
        }
        let dir =
            std::env::temp_dir().join(format!("fwt_sim_control_replay_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.toml");
        std::fs::write(
            &bad,
            "controller = \"native\"\nparameters = \"x\"\nsequence = \"y\"\nspeed = 3\n",
        )
        .unwrap();
        let e = load_case(&bad, &[]).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("speed"), "{e}");
        std::fs::write(
            &bad,
            "controller = \"native\"\nparameters = \"x\"\nsequence = \"y\"\nlibrary = \"auto\"\n",
        )
        .unwrap();
        let e = load_case(&bad, &[]).unwrap_err().to_string();
        assert!(e.contains("library"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn native_replay_writes_the_commands() {
        let case_file = cases().join("control_replay_native.toml");
        let parameters = case_file
            .parent()
            .unwrap()
            .join(load_case(&case_file, &[]).unwrap().parameters);
        if !parameters.is_file()
            && !fwt_core::testdata::require_or_skip(&format!(
                "the ROSCO parameter file {} (from ../shared) is absent",
                parameters.display()
            ))
        {
            return;
        }
        let out =
            std::env::temp_dir().join(format!("fwt_sim_control_replay_out_{}", std::process::id()));
        run(&Args {
            case: case_file,
            out: out.clone(),
            overrides: Vec::new(),
        })
        .unwrap();
        let f = fwt_sim::output::read_openfast_out(out.join("control_replay_native.out")).unwrap();
        let tq = f.channel("GenTq").unwrap();
        let pitch = f.channel("BldPitch1").unwrap();
        // rated torque is reached (constant power near rated speed) and the pitch control works
        assert!(tq.iter().cloned().fold(0.0, f64::max) > 40.0);
        assert!(pitch.iter().cloned().fold(0.0, f64::max) > 15.0);
        std::fs::remove_dir_all(&out).ok();
    }
}
