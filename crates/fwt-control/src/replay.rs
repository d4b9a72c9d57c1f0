//! Open-loop replay of a recorded measurement sequence through a controller, the comparison
//! metrics, and the NREL 5-MW sweep sequence used to check native against library ROSCO.
//!
//! Sequence file: CSV, `#` comment lines allowed, one header row with the column names below
//! (any order; missing columns are zero), SI units and radians:
//!
//! | column | unit | meaning |
//! |---|---|---|
//! | `Time` | s | time (uniform step = controller sample period) |
//! | `GenSpeed` | rad/s | generator speed |
//! | `RotSpeed` | rad/s | rotor speed |
//! | `GenTq` | N m | measured generator torque |
//! | `GenPwr` | W | measured electrical power |
//! | `BldPitch1..3` | rad | measured blade pitch |
//! | `HorWindV` | m/s | hub-height wind speed |
//! | `NacVane` | rad | nacelle wind vane |
//! | `NacHeading` | rad | nacelle heading |
//! | `FA_Acc_TT`, `SS_Acc_TT` | m/s^2 | tower-top accelerations |
//! | `NacIMU_FA_RAcc` | rad/s^2 | nacelle fore-aft rotational acceleration |
//! | `PtfmRVY` | rad/s | platform pitch rate |
//! | `Azimuth` | rad | rotor azimuth |

use crate::ControlError;
use crate::controller::{Controller, ControllerCommands, ControllerInputs};
use crate::drivetrain::Drivetrain;
use std::path::Path;

/// The sequence columns, in file order.
pub const COLUMNS: [&str; 17] = [
    "Time",
    "GenSpeed",
    "RotSpeed",
    "GenTq",
    "GenPwr",
    "BldPitch1",
    "BldPitch2",
    "BldPitch3",
    "HorWindV",
    "NacVane",
    "NacHeading",
    "FA_Acc_TT",
    "SS_Acc_TT",
    "NacIMU_FA_RAcc",
    "PtfmRVY",
    "Azimuth",
    "",
];

fn to_row(u: &ControllerInputs) -> [f64; 16] {
    [
        u.time,
        u.generator_speed,
        u.rotor_speed,
        u.generator_torque,
        u.electrical_power,
        u.blade_pitch[0],
        u.blade_pitch[1],
        u.blade_pitch[2],
        u.hub_wind_speed,
        u.nacelle_vane,
        u.nacelle_heading,
        u.tower_top_fa_acceleration,
        u.tower_top_ss_acceleration,
        u.nacelle_fa_angular_acceleration,
        u.platform_pitch_rate,
        u.azimuth,
    ]
}

fn from_row(r: &[f64; 16]) -> ControllerInputs {
    ControllerInputs {
        time: r[0],
        generator_speed: r[1],
        rotor_speed: r[2],
        generator_torque: r[3],
        electrical_power: r[4],
        blade_pitch: [r[5], r[6], r[7]],
        hub_wind_speed: r[8],
        nacelle_vane: r[9],
        nacelle_heading: r[10],
        tower_top_fa_acceleration: r[11],
        tower_top_ss_acceleration: r[12],
        nacelle_fa_angular_acceleration: r[13],
        platform_pitch_rate: r[14],
        azimuth: r[15],
    }
}

/// Writes a sequence (see the module documentation for the format).
pub fn write_sequence(
    path: &Path,
    header_comment: &str,
    samples: &[ControllerInputs],
) -> Result<(), ControlError> {
    use std::fmt::Write as _;
    let mut s = String::new();
    for line in header_comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    // Columns that are zero throughout are left out (the reader takes them as zero); values are
    // written in single precision, what a Bladed controller receives anyway.
    let rows: Vec<[f64; 16]> = samples.iter().map(to_row).collect();
    let keep: Vec<usize> = (0..16)
        .filter(|&c| c == 0 || rows.iter().any(|r| r[c] != 0.0))
        .collect();
    let names: Vec<&str> = keep.iter().map(|&c| COLUMNS[c]).collect();
    let _ = writeln!(s, "{}", names.join(","));
    for r in &rows {
        let fields: Vec<String> = keep
            .iter()
            .map(|&c| {
                if c == 0 {
                    format!("{}", r[c])
                } else {
                    format!("{}", r[c] as f32)
                }
            })
            .collect();
        let _ = writeln!(s, "{}", fields.join(","));
    }
    std::fs::write(path, s).map_err(|source| ControlError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a sequence; errors name the file and line.
pub fn read_sequence(path: &Path) -> Result<Vec<ControllerInputs>, ControlError> {
    let text = std::fs::read_to_string(path).map_err(|source| ControlError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |line: usize, what: String| ControlError::MalformedTable {
        path: path.to_path_buf(),
        line,
        what,
    };
    let mut map: Option<Vec<Option<usize>>> = None;
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some(m) = &map else {
            let mut m = Vec::with_capacity(fields.len());
            for f in &fields {
                let idx = COLUMNS[..16].iter().position(|c| c == f);
                if idx.is_none() {
                    return Err(bad(
                        i + 1,
                        format!("unknown column `{f}` (known: {})", COLUMNS[..16].join(", ")),
                    ));
                }
                m.push(idx);
            }
            if !m.contains(&Some(0)) {
                return Err(bad(i + 1, "the header has no `Time` column".into()));
            }
            map = Some(m);
            continue;
        };
        if fields.len() != m.len() {
            return Err(bad(
                i + 1,
                format!("expected {} values, found {}", m.len(), fields.len()),
            ));
        }
        let mut row = [0.0; 16];
        for (f, slot) in fields.iter().zip(m) {
            let v: f64 = f
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| bad(i + 1, format!("`{f}` is not a finite number")))?;
            if let Some(k) = slot {
                row[*k] = v;
            }
        }
        out.push(from_row(&row));
    }
    if out.len() < 2 {
        return Err(bad(
            0,
            "a sequence needs a header and at least two rows".into(),
        ));
    }
    Ok(out)
}

/// The uniform time step of a sequence, checked (relative tolerance 1e-6).
pub fn sequence_step(path: &Path, samples: &[ControllerInputs]) -> Result<f64, ControlError> {
    let [first, second, ..] = samples else {
        return Err(ControlError::MalformedTable {
            path: path.to_path_buf(),
            line: 0,
            what: format!(
                "a sequence needs at least two rows for its time step, found {}",
                samples.len()
            ),
        });
    };
    let dt = second.time - first.time;
    for (k, w) in samples.windows(2).enumerate() {
        let step = w[1].time - w[0].time;
        // written so that a NaN time fails the test
        if !((step - dt).abs() <= 1e-6 * dt.abs().max(1e-9) && dt > 0.0) {
            return Err(ControlError::MalformedTable {
                path: path.to_path_buf(),
                line: 0,
                what: format!(
                    "the time step must be uniform and positive: rows {} and {} differ by {} s, the first step is {dt} s",
                    k + 1,
                    k + 2,
                    w[1].time - w[0].time
                ),
            });
        }
    }
    Ok(dt)
}

/// One replayed sample: commands and the controller's diagnostics.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplaySample {
    pub time: f64,
    pub commands: ControllerCommands,
    pub diagnostics: Vec<f64>,
}

/// Replays `samples` through `controller` (open loop: the commands do not feed back).
pub fn replay(
    controller: &mut dyn Controller,
    samples: &[ControllerInputs],
) -> Result<(Vec<String>, Vec<ReplaySample>), ControlError> {
    let mut out = Vec::with_capacity(samples.len());
    let mut names = Vec::new();
    for (k, u) in samples.iter().enumerate() {
        let commands = controller.step(u)?;
        let d = controller.diagnostics();
        if k == 0 {
            names = d
                .iter()
                .map(|d| format!("{} ({})", d.name, d.unit))
                .collect();
        }
        out.push(ReplaySample {
            time: u.time,
            commands,
            diagnostics: d.iter().map(|d| d.value).collect(),
        });
    }
    controller.finish()?;
    Ok((names, out))
}

/// Comparison of two signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// RMS difference divided by the range (max - min) of the reference.
    pub nrmse: f64,
    /// Largest absolute difference and the index where it occurs.
    pub max_abs: f64,
    pub at: usize,
}

/// NRMSE of `test` against `reference`, normalised by the reference's range.
pub fn compare(reference: &[f64], test: &[f64]) -> Comparison {
    let n = reference.len().min(test.len());
    let (mut max_abs, mut at) = (0.0, 0);
    for k in 0..n {
        let d = (test[k] - reference[k]).abs();
        if d > max_abs {
            max_abs = d;
            at = k;
        }
    }
    Comparison {
        nrmse: fwt_core::metrics::nrmse(test, reference),
        max_abs,
        at,
    }
}

/// Hub wind speed of the NREL 5-MW sweep (m/s): 2 m/s (below cut-in), a ramp to 20 m/s and back, with a few
/// slow sinusoids on top so that the estimator and the set-point smoother have something to do.
pub fn sweep_wind(t: f64) -> f64 {
    let (t0, ramp, hold) = (30.0, 240.0, 30.0);
    let (v_lo, v_hi) = (2.0, 20.0);
    let base = if t < t0 {
        v_lo
    } else if t < t0 + ramp {
        v_lo + (v_hi - v_lo) * (t - t0) / ramp
    } else if t < t0 + ramp + hold {
        v_hi
    } else if t < t0 + 2.0 * ramp + hold {
        v_hi - (v_hi - v_lo) * (t - t0 - ramp - hold) / ramp
    } else {
        v_lo
    };
    let gust = 0.4 * (0.21 * t).sin() + 0.25 * (0.77 * t + 1.0).sin() + 0.1 * (2.3 * t + 0.4).sin();
    (base + gust * (base / 10.0).min(1.0)).max(0.5)
}

/// Duration of [`sweep_wind`], s.
pub const SWEEP_DURATION: f64 = 30.0 + 2.0 * 240.0 + 30.0 + 30.0;

/// Synthetic platform pitch motion of the sweep: `theta = A sin(w t) + A/3 sin(2.7 w t)`,
/// `w = 0.549 rad/s` (barge pitch), `A = 1 deg`; returns (angle, rate, acceleration).
pub fn sweep_platform_pitch(t: f64) -> (f64, f64, f64) {
    let (a, w) = (1f64.to_radians(), 0.549);
    let (a2, w2) = (a / 3.0, 2.7 * w);
    let th = a * (w * t).sin() + a2 * (w2 * t).sin();
    let rate = a * w * (w * t).cos() + a2 * w2 * (w2 * t).cos();
    let acc = -a * w * w * (w * t).sin() - a2 * w2 * w2 * (w2 * t).sin();
    (th, rate, acc)
}

/// Hub height above the platform pitch axis, m (NREL 5-MW on the barge, approximately).
pub const HUB_HEIGHT: f64 = 90.0;

/// Generates the sweep sequence by running `controller` in closed loop with `plant`: the rotor
/// sees the wind minus the hub's fore-aft velocity from the platform pitch, the controller gets
/// the platform's rotational and tower-top accelerations. Returns the inputs the controller
/// received (to replay open loop).
pub fn generate_sweep(
    plant: &Drivetrain,
    controller: &mut dyn Controller,
) -> Result<Vec<ControllerInputs>, ControlError> {
    let relative_wind = |t: f64| sweep_wind(t) - HUB_HEIGHT * sweep_platform_pitch(t).1;
    let omega0 = 0.45; // rad/s, just above the minimum rotor speed (VS_MinOMSpd / N = 0.357 rad/s)
    let log = plant.run(
        controller,
        omega0,
        0.0,
        SWEEP_DURATION,
        4,
        &relative_wind,
        &|t, u| {
            let (_, rate, acc) = sweep_platform_pitch(t);
            u.hub_wind_speed = sweep_wind(t);
            u.nacelle_fa_angular_acceleration = acc;
            u.tower_top_fa_acceleration = HUB_HEIGHT * acc;
            u.platform_pitch_rate = rate;
            u.azimuth = 0.0;
        },
    )?;
    Ok(log.into_iter().map(|s| s.inputs).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str, text: &str) -> std::path::PathBuf {
        let p =
            std::env::temp_dir().join(format!("fwt_control_replay_{}_{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn sequence_round_trips_and_missing_columns_are_zero() {
        let samples: Vec<ControllerInputs> = (0..5)
            .map(|k| ControllerInputs {
                time: k as f64 * 0.05,
                generator_speed: 100.0 + k as f64,
                hub_wind_speed: 11.0,
                blade_pitch: [0.1; 3],
                ..Default::default()
            })
            .collect();
        let p =
            std::env::temp_dir().join(format!("fwt_control_replay_{}_rt.csv", std::process::id()));
        write_sequence(&p, "test", &samples).unwrap();
        let back = read_sequence(&p).unwrap();
        assert_eq!(back.len(), 5);
        for (a, b) in samples.iter().zip(&back) {
            assert_eq!(a.time, b.time);
            assert_eq!(a.generator_speed as f32, b.generator_speed as f32);
            assert_eq!(b.nacelle_fa_angular_acceleration, 0.0);
        }
        assert!((sequence_step(&p, &back).unwrap() - 0.05).abs() < 1e-12);
        std::fs::remove_file(&p).ok();
    }

    #[test]
    fn bad_sequences_name_file_and_line() {
        let p = tmp("col.csv", "# c\nTime,Speed\n0,1\n0.1,2\n");
        let e = read_sequence(&p).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("unknown column `Speed`"),
            "{e}"
        );
        let p = tmp("num.csv", "Time,GenSpeed\n0,1\n0.1,x\n");
        let e = read_sequence(&p).unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("`x` is not a finite number"),
            "{e}"
        );
        let p = tmp("step.csv", "Time,GenSpeed\n0,1\n0.1,2\n0.3,2\n");
        let s = read_sequence(&p).unwrap();
        assert!(
            sequence_step(&p, &s)
                .unwrap_err()
                .to_string()
                .contains("uniform")
        );
        for name in ["col.csv", "num.csv", "step.csv"] {
            std::fs::remove_file(
                std::env::temp_dir()
                    .join(format!("fwt_control_replay_{}_{name}", std::process::id())),
            )
            .ok();
        }
    }

    #[test]
    fn nrmse_is_rms_over_range() {
        let r = [0.0, 1.0, 2.0, 3.0];
        let t = [0.0, 1.0, 2.0, 3.3];
        let c = compare(&r, &t);
        assert!((c.nrmse - (0.09f64 / 4.0).sqrt() / 3.0).abs() < 1e-12);
        assert_eq!(c.at, 3);
    }

    // Issue 19: `samples[1]` was indexed without a length check, and a NaN time passed.
    #[test]
    fn short_or_non_finite_sequences_are_errors() {
        let p = std::path::Path::new("seq.csv");
        let one = [ControllerInputs::default()];
        let e = sequence_step(p, &one).unwrap_err().to_string();
        assert!(e.contains("at least two rows"), "{e}");
        assert!(sequence_step(p, &[]).is_err());
        let mut two = [ControllerInputs::default(), ControllerInputs::default()];
        two[1].time = f64::NAN;
        assert!(sequence_step(p, &two).is_err());
        two[1].time = 0.05;
        assert_eq!(sequence_step(p, &two).unwrap(), 0.05);
        let f = tmp("nan.csv", "Time,GenSpeed\n0,1\n0.05,NaN\n");
        let e = read_sequence(&f).unwrap_err().to_string();
        assert!(e.contains("NaN") && e.contains("line 3"), "{e}");
    }
}
