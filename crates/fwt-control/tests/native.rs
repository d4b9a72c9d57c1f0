//! Native ROSCO: parameter reading, region behaviour, set-point smoothing, anti-windup, floating
//! feedback, and the closed loop with a 1-DoF drivetrain on the NREL 5-MW Cp table.
#![allow(clippy::approx_constant, clippy::needless_range_loop)] // Table 2.2 values; 4x4 solve
mod common;
use common::*;
use fwt_control::TorqueRegion;
use fwt_control::filters::SecondOrderSection;
use fwt_control::{
    ControlError, Controller, ControllerInputs, FloatingFeedbackSignal, Rosco, RoscoParameters,
};
use num_complex::Complex64;

const DT: f64 = 0.0125;

#[test]
fn reference_discon_files_are_read_with_their_values() {
    if !discon_available() {
        return;
    }
    let Some(path) = fwt_core::testdata::reference_file("openfast/deck/DISCON.IN") else {
        return;
    };
    let (p, _) = RoscoParameters::read(&path).unwrap();
    assert_eq!(p.PC_GS_angles.len(), 30);
    assert_eq!(
        (p.VS_ControlMode, p.WE_Mode, p.PS_Mode, p.SS_Mode, p.Fl_Mode),
        (2, 2, 1, 1, 0)
    );
    assert_eq!(p.PC_RefSpd, 122.90967);
    assert_eq!(p.VS_RtPwr, 5.0e6);
    assert_eq!(p.F_LPFCornerFreq, 1.5708); // thesis Table 2.2, generator speed LPF
    assert_eq!(p.F_SSCornerFreq, 0.6283); // set-point smoother LPF
    assert_eq!(p.PerfTableSize, [36, 26]);
    let Some(path) = fwt_core::testdata::reference_file("openfast/deck/DISCON_FlOn.IN") else {
        return;
    };
    let (f, _) = RoscoParameters::read(&path).unwrap();
    assert_eq!(
        (f.Fl_Mode, f.Fl_Kp[0], f.Fl_U[0], f.F_FlCornerFreq),
        (2, -5.7195, 11.97, [0.549, 1.0])
    );
    assert_eq!(f.F_FlHighPassFreq, 0.01042); // Table 2.2 floating-feedback HPF
    // the shipped case copies differ only in the name of the Cp file
    let (c, _) = RoscoParameters::read(&discon(true)).unwrap();
    assert_eq!(
        RoscoParameters {
            PerfFileName: f.PerfFileName.clone(),
            ..c
        },
        f
    );
}

#[test]
fn malformed_and_unsupported_parameters_name_file_and_line() {
    if !discon_available() {
        return;
    }
    let text = std::fs::read_to_string(discon(false)).unwrap();
    let dir = std::env::temp_dir().join(format!("fwt_control_params_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.IN");
    let replace_line = |key: &str, new: &str| -> String {
        text.lines()
            .map(|l| {
                if l.contains(key) {
                    new.to_string()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    std::fs::write(
        &bad,
        replace_line("! VS_RtPwr", "5.0e+06x   ! VS_RtPwr - rated power"),
    )
    .unwrap();
    let e = Rosco::from_file(&bad, DT).unwrap_err();
    let line = text.lines().position(|l| l.contains("! VS_RtPwr")).unwrap() + 1;
    assert!(
        matches!(e, ControlError::MalformedParameter { line: l, .. } if l == line),
        "{e}"
    );
    assert!(
        e.to_string().contains("bad.IN") && e.to_string().contains("VS_RtPwr"),
        "{e}"
    );

    let ipc = dir.join("ipc.IN");
    std::fs::write(
        &ipc,
        replace_line("! IPC_ControlMode", "1   ! IPC_ControlMode - switched on"),
    )
    .unwrap();
    let e = Rosco::from_file(&ipc, DT).unwrap_err();
    assert!(
        matches!(&e, ControlError::Unsupported { name, .. } if name == "IPC_ControlMode"),
        "{e}"
    );
    let ipc_line = text
        .lines()
        .position(|l| l.contains("! IPC_ControlMode"))
        .unwrap()
        + 1;
    assert!(e.to_string().contains(&format!("line {ipc_line}")), "{e}");

    let missing = dir.join("missing.IN");
    std::fs::write(
        &missing,
        text.lines()
            .filter(|l| !l.contains("! PC_RefSpd"))
            .collect::<Vec<_>>()
            .join("\n"),
    )
    .unwrap();
    let e = Rosco::from_file(&missing, DT).unwrap_err();
    assert!(
        matches!(&e, ControlError::MissingParameter { name, .. } if name == "PC_RefSpd"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn closed_loop_regulates_from_6_to_12_1_rpm_at_14_mps_and_holds_rated_power() {
    if !discon_available() {
        return;
    }
    let path = discon(false);
    let (plant, p) = plant(&path);
    let mut c = Rosco::from_file(&path, DT).unwrap();
    let log = steady_run(&mut c, &plant, 14.0, 6.0 * RPM, 300.0);
    let rotor_rpm = mean(&log, 200.0, |s| s.inputs.rotor_speed) / RPM;
    let power = mean(&log, 200.0, electrical_power);
    println!(
        "native closed loop, 14 m/s: rotor {rotor_rpm:.4} rpm, power {:.1} kW, pitch {:.3} deg",
        power / 1e3,
        mean(&log, 200.0, pitch).to_degrees()
    );
    assert!(
        (rotor_rpm - 12.1).abs() < 0.05,
        "rotor speed {rotor_rpm} rpm"
    );
    assert!(
        (power - p.VS_RtPwr).abs() < 0.005 * p.VS_RtPwr,
        "power {power} W"
    );
    // steady state: the aerodynamic power of the Cp table balances the generator's input
    let last = log.last().unwrap();
    let aero = plant.aerodynamic_torque(last.inputs.rotor_speed, pitch(last), 14.0)
        * last.inputs.rotor_speed;
    assert!(
        (aero - p.VS_RtPwr / (p.VS_GenEff / 100.0)).abs() < 0.01 * aero,
        "aero power {aero}"
    );
    let reached = log
        .iter()
        .find(|s| s.inputs.rotor_speed > 12.0 * RPM)
        .map(|s| s.inputs.time)
        .unwrap();
    println!("12 rpm reached at t = {reached:.2} s");
    assert!(reached < 60.0);
}

#[test]
fn torque_regions_follow_the_rosco_documentation() {
    if !discon_available() {
        return;
    }
    let path = discon(false);
    let (plant, p) = plant(&path);
    let omega_rated = p.PC_RefSpd / p.WE_GearboxRatio;
    let mut last_pitch = -1.0;
    for wind in [2.0, 6.0, 8.0, 14.0, 18.0, 24.0] {
        let mut c = Rosco::from_file(&path, DT).unwrap();
        let log = steady_run(&mut c, &plant, wind, omega_rated * 0.8, 400.0);
        let omega = mean(&log, 300.0, |s| s.inputs.rotor_speed);
        let gen_speed = omega * p.WE_GearboxRatio;
        let beta = mean(&log, 300.0, pitch);
        let power = mean(&log, 300.0, electrical_power);
        let torque = mean(&log, 300.0, |s| s.commands.generator_torque);
        let tsr = omega * p.WE_BladeRadius / wind;
        println!(
            "V {wind:5.1}: gen {gen_speed:7.2} rad/s, TSR {tsr:5.2}, pitch {:6.3} deg, P {:8.1} kW, Tg {torque:8.1}",
            beta.to_degrees(),
            power / 1e3
        );
        match wind {
            // region 1 / 1.5: held at (or, without aerodynamic torque, below) the minimum speed
            w if w < 3.0 => {
                assert!(
                    gen_speed < 1.03 * p.VS_MinOMSpd,
                    "region 1.5 speed {gen_speed}"
                );
                assert!(torque < 0.1 * p.VS_RtTq);
            }
            // region 2: optimal tip-speed ratio, fine pitch
            w if w < 10.0 => {
                assert!((tsr - p.VS_TSRopt).abs() < 0.03 * p.VS_TSRopt, "TSR {tsr}");
                assert!(beta.abs() < 1e-3, "pitch {beta}");
                assert!(power < 0.8 * p.VS_RtPwr);
            }
            // region 3: rated speed and power, pitch growing with the wind
            _ => {
                assert!(
                    (gen_speed - p.PC_RefSpd).abs() < 0.01 * p.PC_RefSpd,
                    "gen speed {gen_speed}"
                );
                assert!(
                    (power - p.VS_RtPwr).abs() < 0.01 * p.VS_RtPwr,
                    "power {power}"
                );
                assert!(beta > last_pitch + 0.01, "pitch {beta} after {last_pitch}");
                // peak shaving: never below the minimum-pitch table at the estimated wind
                let min_pitch =
                    fwt_control::performance::interp1d(&p.PS_WindSpeeds, &p.PS_BldPitchMin, wind);
                assert!(
                    beta >= min_pitch - 0.01,
                    "pitch {beta} below minimum {min_pitch}"
                );
                last_pitch = beta;
            }
        }
        assert!(
            log.iter()
                .all(|s| s.commands.generator_torque <= p.VS_MaxTq + 1e-6
                    && s.commands.generator_torque >= p.VS_MinTq)
        );
    }
}

#[test]
fn setpoint_smoother_separates_the_torque_and_pitch_references() {
    if !discon_available() {
        return;
    }
    let path = discon(false);
    let (plant, p) = plant(&path);
    // below rated: negative shift, the pitch reference is raised, the torque reference is not
    let mut c = Rosco::from_file(&path, DT).unwrap();
    steady_run(&mut c, &plant, 8.0, 0.9, 300.0);
    let (vs_ref, pc_ref) = c.speed_references();
    let shift = c.setpoint_shift();
    assert!(shift < 0.0);
    // (the reference uses the previous sample's shift; in steady state the two agree)
    assert!((pc_ref - (p.PC_RefSpd - shift)).abs() < 1e-3);
    assert!(vs_ref < p.VS_RefSpd);
    // above rated: positive shift d = ((beta - beta_min)/0.524 k_VS - (P_r - P)/P_r k_PC) Omega_ref
    let mut c = Rosco::from_file(&path, DT).unwrap();
    let log = steady_run(&mut c, &plant, 18.0, 1.2, 300.0);
    let (vs_ref, pc_ref) = c.speed_references();
    let shift = c.setpoint_shift();
    let beta = mean(&log, 250.0, pitch);
    let power = mean(&log, 250.0, electrical_power);
    let expected = ((beta - c.minimum_pitch()) / 0.524 * p.SS_VSGain
        - (p.VS_RtPwr - power) / p.VS_RtPwr * p.SS_PCGain)
        * p.PC_RefSpd;
    println!(
        "18 m/s: shift {shift:.3} rad/s (formula {expected:.3}), VS ref {vs_ref:.2}, PC ref {pc_ref:.2}"
    );
    assert!(shift > 1.0);
    assert!((shift - expected).abs() < 0.02 * expected);
    assert_eq!(pc_ref, p.PC_RefSpd);
    assert!(
        (vs_ref - (p.VS_RefSpd - shift).max(p.VS_MinOMSpd)).abs() < 0.5,
        "torque reference lowered by the shift"
    );
}

#[test]
fn pitch_integrator_does_not_wind_up_below_rated() {
    if !discon_available() {
        return;
    }
    let path = discon(false);
    let (plant, p) = plant(&path);
    let mut c = Rosco::from_file(&path, DT).unwrap();
    // 300 s in region 2 (the speed error pushes the pitch integrator below fine pitch), then a
    // step to 16 m/s
    let log = plant
        .run(
            &mut c,
            0.9,
            0.0,
            400.0,
            2,
            &|t| if t < 300.0 { 8.0 } else { 16.0 },
            &|_, _| {},
        )
        .unwrap();
    let before = log
        .iter()
        .filter(|s| s.inputs.time > 250.0 && s.inputs.time < 300.0);
    assert!(before.clone().all(|s| pitch(s) == p.PC_FinePit));
    let crossing = log
        .iter()
        .find(|s| s.inputs.time > 300.0 && s.inputs.generator_speed > p.PC_RefSpd)
        .map(|s| s.inputs.time)
        .unwrap();
    let responding = log
        .iter()
        .find(|s| s.inputs.time > crossing && pitch(s) > 0.01)
        .map(|s| s.inputs.time)
        .unwrap();
    println!("speed above reference at {crossing:.2} s, pitch > 0.01 rad at {responding:.2} s");
    // a wound-up integrator would need the whole accumulated error back first
    assert!(
        responding - crossing < 2.0,
        "pitch response delayed by {} s",
        responding - crossing
    );
    // the rate limit holds
    let max_rate = log
        .windows(2)
        .map(|w| (pitch(&w[1]) - pitch(&w[0])).abs() / DT)
        .fold(0.0, f64::max);
    assert!(
        max_rate <= p.PC_MaxRat * (1.0 + 1e-9),
        "pitch rate {max_rate}"
    );
}

/// Steady sinusoidal response of the floating feedback (fit over the last 100 s of 1200 s).
fn floating_response(signal: FloatingFeedbackSignal, omega: f64) -> (Complex64, f64) {
    let path = discon(true);
    let mut c = Rosco::from_file(&path, DT)
        .unwrap()
        .with_floating_feedback_signal(signal);
    let amp = 0.01;
    let (mut a, mut rows) = (Vec::new(), Vec::new());
    let n = (1200.0 / DT) as usize;
    for k in 0..=n {
        let t = k as f64 * DT;
        let u = ControllerInputs {
            time: t,
            generator_speed: 122.9,
            rotor_speed: 122.9 / 97.0,
            generator_torque: 43000.0,
            electrical_power: 5e6,
            blade_pitch: [0.15; 3],
            hub_wind_speed: 14.0,
            nacelle_fa_angular_acceleration: -amp * omega * omega * (omega * t).sin(),
            platform_pitch_rate: amp * omega * (omega * t).cos(),
            ..Default::default()
        };
        c.step(&u).unwrap();
        if t >= 1100.0 {
            let (s, co) = (omega * t).sin_cos();
            rows.push([s, co, 1.0, t - 1150.0]);
            a.push(c.floating_feedback_pitch());
        }
    }
    // least squares for p sin + q cos + c + d t (the integrated high-pass start-up transient)
    let mut ata = [[0.0; 4]; 4];
    let mut atb = [0.0; 4];
    for (r, y) in rows.iter().zip(&a) {
        for i in 0..4 {
            atb[i] += r[i] * y;
            for j in 0..4 {
                ata[i][j] += r[i] * r[j];
            }
        }
    }
    let x = solve4(ata, atb);
    let kp = c.parameters().Fl_Kp[0];
    (Complex64::new(x[0], x[1]), kp)
}

fn solve4(mut m: [[f64; 4]; 4], mut b: [f64; 4]) -> [f64; 4] {
    for i in 0..4 {
        let piv = (i..4)
            .max_by(|&a, &c| m[a][i].abs().total_cmp(&m[c][i].abs()))
            .unwrap();
        m.swap(i, piv);
        b.swap(i, piv);
        for r in i + 1..4 {
            let f = m[r][i] / m[i][i];
            for c in i..4 {
                m[r][c] -= f * m[i][c];
            }
            b[r] -= f * b[i];
        }
    }
    let mut x = [0.0; 4];
    for i in (0..4).rev() {
        x[i] = (b[i] - (i + 1..4).map(|c| m[i][c] * x[c]).sum::<f64>()) / m[i][i];
    }
    x
}

#[test]
fn floating_feedback_is_minus_kp_times_the_filtered_rotation_rate() {
    if !discon_available() {
        return;
    }
    let omega = 0.549; // the barge pitch frequency, where DISCON_FlOn.IN puts its filter
    let amp = 0.01;
    let lp = SecondOrderSection::low_pass_2(0.549, 1.0, DT);
    let hp = SecondOrderSection::high_pass_1(0.01042, DT);
    let band = lp.discrete_response(omega) * hp.discrete_response(omega);
    // rotation rate amp w cos(w t) = Im-part convention: y = p sin + q cos <-> p + j q
    let rate = Complex64::new(0.0, amp * omega);
    for signal in [
        FloatingFeedbackSignal::FromParameterFile,
        FloatingFeedbackSignal::PlatformPitchRate,
    ] {
        let (measured, kp) = floating_response(signal, omega);
        let integrator = match signal {
            // acceleration integrated by ROSCO's forward-Euler integrator T / (1 - z^-1)
            FloatingFeedbackSignal::FromParameterFile => {
                let acc = Complex64::new(0.0, amp * omega) * Complex64::new(0.0, omega);
                let z = Complex64::from_polar(1.0, -omega * DT);
                DT / (1.0 - z) * acc / rate
            }
            FloatingFeedbackSignal::PlatformPitchRate => Complex64::new(1.0, 0.0),
        };
        let expected = -kp * band * integrator * rate;
        println!("{signal:?}: measured {measured:.6}, expected {expected:.6}");
        assert!((measured - expected).norm() < 0.01 * expected.norm());
        // it opposes the motion: a nose-down (positive) rotation rate gives more pitch (Kp < 0)
        assert!(kp < 0.0 && (measured / rate).re > 0.0);
    }
}

#[test]
fn non_finite_measurement_is_refused() {
    if !discon_available() {
        return;
    }
    let mut c = Rosco::from_file(&discon(false), DT).unwrap();
    let u = ControllerInputs {
        generator_speed: f64::NAN,
        ..Default::default()
    };
    assert!(matches!(c.step(&u), Err(ControlError::InvalidInput { .. })));
}

#[test]
fn k_omega_squared_mode_has_regions_1_5_2_2_5_and_3() {
    if !discon_available() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("fwt_control_komega_{}", std::process::id()));
    let path = modified_discon(false, &dir, &[("VS_ControlMode", "1")]);
    let (plant, p) = plant(&path);
    let vs_min_om_tq = p.VS_Rgn2K * p.VS_MinOMSpd * p.VS_MinOMSpd;
    for (wind, expected) in [
        (2.5, TorqueRegion::Region1_5),
        (7.0, TorqueRegion::Region2),
        (16.0, TorqueRegion::Region3ConstantPower),
    ] {
        let mut c = Rosco::from_file(&path, DT).unwrap();
        let log = steady_run(&mut c, &plant, wind, 0.9, 400.0);
        let last = log.last().unwrap();
        let (wg, tg) = (last.inputs.generator_speed, last.commands.generator_torque);
        println!(
            "K omega^2, V {wind}: region {:?}, gen speed {wg:.2}, torque {tg:.1}",
            c.torque_region()
        );
        assert_eq!(c.torque_region(), expected);
        match expected {
            // PI holds the minimum speed, torque below K omega_min^2
            TorqueRegion::Region1_5 => {
                assert!((wg - p.VS_MinOMSpd).abs() < 0.01 * p.VS_MinOMSpd && tg < vs_min_om_tq)
            }
            // the K omega^2 law on the filtered speed
            TorqueRegion::Region2 => assert!((tg - p.VS_Rgn2K * wg * wg).abs() < 0.01 * tg),
            _ => assert!((tg * wg * p.VS_GenEff / 100.0 - p.VS_RtPwr).abs() < 0.01 * p.VS_RtPwr),
        }
    }
    // region 2.5 is passed through on the way up: wind ramp 8 -> 13 m/s
    let mut c = Rosco::from_file(&path, DT).unwrap();
    let mut seen = Vec::new();
    let log = plant
        .run(
            &mut c,
            0.9,
            0.0,
            300.0,
            2,
            &|t| 8.0 + 5.0 * (t / 300.0),
            &|_, _| {},
        )
        .unwrap();
    assert!(!log.is_empty());
    let mut c2 = Rosco::from_file(&path, DT).unwrap();
    for s in &log {
        c2.step(&s.inputs).unwrap();
        if seen.last() != Some(&c2.torque_region()) {
            seen.push(c2.torque_region());
        }
    }
    println!("regions on an 8 -> 13 m/s ramp: {seen:?}");
    let pos = |r| seen.iter().position(|&x| x == r);
    assert!(pos(TorqueRegion::Region2).unwrap() < pos(TorqueRegion::Region2_5).unwrap());
    assert!(
        pos(TorqueRegion::Region2_5).unwrap() < pos(TorqueRegion::Region3ConstantPower).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}
