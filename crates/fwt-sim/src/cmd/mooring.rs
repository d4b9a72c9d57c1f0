//! `fwt-sim mooring MAP_FILE --motion RUN.out --out DIR`: a MAP++-driver-like tool. Reads a
//! MAP++ input file, replays the platform motion `PtfmSurge .. PtfmYaw` (m, deg; OpenFAST names)
//! of an OpenFAST text output (`.out` or `.out.gz`) through the quasi-static catenary mooring of
//! `fwt_hydro::catenary_mooring`, and writes `DIR/<stem of RUN>.out` with `Time`, the fairlead
//! tensions `T[1] .. T[n]` (N, MAP++'s names) and the six loads on the platform about its
//! reference point, earth components (`MoorFxi .. MoorMzi`, N and N-m).
//!
//! Orientation from the three angles (`--angles`): ElastoDyn builds the platform orientation from
//! its small-rotation DoFs with `SmllRotTrans` (an exact rotation about the axis of the vector
//! `(roll, pitch, yaw)` by the angle `atan(|(roll, pitch, yaw)|)`), while `fwt-sim` writes X-Y'-Z''
//! Euler angles (`fwt_core::rigid`). `auto` (default) takes Euler angles for a file written by
//! fwt-sim (its header says so) and ElastoDyn's convention otherwise. The two differ at second
//! order in the angles; for the barge runs of the reference pack ElastoDyn's halves the gap to
//! MAP++ (NRMSE 0.13 % -> 0.05 % for the worst line of `controller_platform_14mps/FlOff`).
//! Each row starts Newton from the previous row's solution.

use anyhow::{Context, bail};
use fwt_core::rigid::rotation_xyz;
use fwt_hydro::catenary_mooring::{CatenarySystem, MooringEnvironment, SystemState};
use fwt_sim::output::{ChannelInfo, OpenFastOutWriter, OutHeader, OutputSink, read_openfast_out};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3, Vector6};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// MAP++ input file (LINE DICTIONARY, NODE PROPERTIES, LINE PROPERTIES, SOLVER OPTIONS).
    pub map_file: PathBuf,
    /// OpenFAST text output (`.out` or `.out.gz`) with `Time` and `PtfmSurge .. PtfmYaw` (m, deg).
    #[arg(long)]
    pub motion: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Water depth (m), needed where the MAP++ file says `depth`.
    #[arg(long)]
    pub depth: Option<f64>,
    /// Water density (kg/m^3).
    #[arg(long, default_value_t = 1025.0)]
    pub rho: f64,
    /// Gravitational acceleration (m/s^2).
    #[arg(long, default_value_t = 9.80665)]
    pub gravity: f64,
    /// How PtfmRoll/Pitch/Yaw define the orientation: `elastodyn` (OpenFAST's small-rotation
    /// parameterisation), `euler` (X-Y'-Z'', as fwt-sim writes them) or `auto` (euler for a file
    /// written by fwt-sim, elastodyn otherwise).
    #[arg(long, value_enum, default_value_t = Angles::Auto)]
    pub angles: Angles,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Angles {
    Auto,
    Elastodyn,
    Euler,
}

/// ElastoDyn's platform orientation (body to earth) from its small-rotation DoFs
/// `theta = (roll, pitch, yaw)` (rad): the transpose of NWTC `SmllRotTrans`, which is the rotation
/// about `theta / |theta|` by `atan(|theta|)`.
fn elastodyn_rotation(theta: &Vector3<f64>) -> Matrix3<f64> {
    let n = theta.norm();
    if n == 0.0 {
        return Matrix3::identity();
    }
    Rotation3::from_axis_angle(&Unit::new_normalize(*theta), n.atan()).into_inner()
}

const MOTION_CHANNELS: [&str; 6] = [
    "PtfmSurge",
    "PtfmSway",
    "PtfmHeave",
    "PtfmRoll",
    "PtfmPitch",
    "PtfmYaw",
];

/// `run.out.gz` and `run.out` both give `run`.
fn run_stem(path: &std::path::Path) -> String {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mooring".into());
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    name.strip_suffix(".out").unwrap_or(name).to_string()
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let env = MooringEnvironment {
        gravity: args.gravity,
        water_density: args.rho,
        water_depth: args.depth,
    };
    let system = CatenarySystem::from_map_file(&args.map_file, &env)?;
    let n = system.lines().len();
    let input = read_openfast_out(&args.motion)?;
    let time = input.time().to_vec();
    let euler = match args.angles {
        Angles::Euler => true,
        Angles::Elastodyn => false,
        Angles::Auto => input.header.iter().any(|l| l.contains("using fwt-sim")),
    };
    if time.is_empty() {
        bail!("{}: no `Time` column or no rows", args.motion.display());
    }
    let mut columns = Vec::with_capacity(6);
    for name in MOTION_CHANNELS {
        let c = input
            .channel(name)
            .with_context(|| format!("{}: channel `{name}` not found", args.motion.display()))?;
        let unit = input.unit(name).unwrap_or("");
        let expected =
            if name.ends_with("Surge") || name.ends_with("Sway") || name.ends_with("Heave") {
                "m"
            } else {
                "deg"
            };
        if unit != expected {
            bail!(
                "{}: channel `{name}` is in `{unit}`, expected `{expected}`",
                args.motion.display()
            );
        }
        columns.push(c);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let stem = run_stem(&args.motion);
    let path = args.out.join(format!("{stem}.out"));
    let mut writer = OpenFastOutWriter::create(
        &path,
        OutHeader::new(format!(
            "quasi-static catenary mooring of {} replaying the platform motion of {} ({} angles)",
            args.map_file.display(),
            args.motion.display(),
            if euler {
                "X-Y'-Z'' Euler"
            } else {
                "ElastoDyn small-rotation"
            }
        )),
    )?
    .with_flush_interval(2000);
    let mut channels: Vec<ChannelInfo> = (1..=n)
        .map(|i| ChannelInfo::new(format!("T[{i}]"), "N", "mooring"))
        .collect();
    for (name, unit) in [
        ("MoorFxi", "N"),
        ("MoorFyi", "N"),
        ("MoorFzi", "N"),
        ("MoorMxi", "N-m"),
        ("MoorMyi", "N-m"),
        ("MoorMzi", "N-m"),
    ] {
        channels.push(ChannelInfo::new(name, unit, "mooring"));
    }
    writer.begin(&channels)?;
    let started = std::time::Instant::now();
    let mut warm: Vec<Option<(f64, f64)>> = vec![None; n];
    let mut state = SystemState {
        lines: Vec::with_capacity(n),
        loads: Vector6::zeros(),
    };
    let mut row = vec![0.0; n + 6];
    let mut t_max: f64 = 0.0;
    for (k, &t) in time.iter().enumerate() {
        let xi: Vec<f64> = columns.iter().map(|c| c[k]).collect();
        let angles = Vector3::new(xi[3], xi[4], xi[5]).map(f64::to_radians);
        system
            .solve_into(
                &Vector3::new(xi[0], xi[1], xi[2]),
                &if euler {
                    rotation_xyz(&angles)
                } else {
                    elastodyn_rotation(&angles)
                },
                &warm,
                &mut state,
            )
            .with_context(|| format!("{} at t = {t} s", args.motion.display()))?;
        for (i, ls) in state.lines.iter().enumerate() {
            row[i] = ls.solution.fairlead_tension();
            warm[i] = Some((ls.solution.horizontal, ls.solution.vertical));
            t_max = t_max.max(row[i]);
        }
        row[n..].copy_from_slice(state.loads.as_slice());
        writer.row(t, &row)?;
    }
    writer.finish()?;
    println!(
        "wrote {} ({} rows, {n} lines; largest fairlead tension {:.1} kN; mooring time {:.3} s)",
        path.display(),
        time.len(),
        t_max / 1e3,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// NWTC Library `SmllRotTrans` written out entry by entry (earth-to-body transformation).
    fn smll_rot_trans(t: [f64; 3]) -> Matrix3<f64> {
        let s: f64 = t.iter().map(|v| v * v).sum();
        let q = (1.0 + s).sqrt();
        let d = s * q;
        let c = (q - 1.0) / d;
        Matrix3::new(
            (t[0] * t[0] * q + t[1] * t[1] + t[2] * t[2]) / d,
            t[2] / q + t[0] * t[1] * c,
            -t[1] / q + t[0] * t[2] * c,
            -t[2] / q + t[0] * t[1] * c,
            (t[1] * t[1] * q + t[0] * t[0] + t[2] * t[2]) / d,
            t[0] / q + t[1] * t[2] * c,
            t[1] / q + t[0] * t[2] * c,
            -t[0] / q + t[1] * t[2] * c,
            (t[2] * t[2] * q + t[0] * t[0] + t[1] * t[1]) / d,
        )
    }

    #[test]
    fn elastodyn_rotation_is_the_transpose_of_smllrottrans() {
        for t in [[0.02, 0.1, -0.05], [0.0, 0.12, 0.0], [-0.3, 0.2, 0.4]] {
            let r = elastodyn_rotation(&Vector3::from(t));
            assert!(
                (r.transpose() - smll_rot_trans(t)).abs().max() < 1e-14,
                "{t:?}"
            );
        }
        assert_eq!(elastodyn_rotation(&Vector3::zeros()), Matrix3::identity());
    }

    #[test]
    fn stem_drops_out_and_gz() {
        assert_eq!(run_stem(std::path::Path::new("a/b/run.out.gz")), "run");
        assert_eq!(run_stem(std::path::Path::new("run.out")), "run");
        assert_eq!(run_stem(std::path::Path::new("run.txt")), "run.txt");
    }
}
