//! The external-library path with the real ROSCO `libdiscon.so` (`pip install --no-deps rosco`,
//! or `FWT_DISCON_LIB=/path/to/libdiscon.so`): skipped with a message when it is not installed.
mod common;
use common::*;
use fwt_control::replay::{compare, read_sequence, replay};
use fwt_control::{
    ControlError, Controller, DisconConfig, DisconLibrary, Rosco, find_rosco_library,
};
use std::path::{Path, PathBuf};

/// The ROSCO library, or a skip (a failure with `FWT_REQUIRE_REFERENCE=1`) naming why it is absent.
fn library() -> Option<PathBuf> {
    fwt_core::testdata::or_skip(find_rosco_library(), "ROSCO library not available")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fwt_control_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn load(lib: &Path, discon_in: &Path, out: &Path, dt: f64) -> Result<DisconLibrary, ControlError> {
    DisconLibrary::load(DisconConfig {
        library: lib.to_path_buf(),
        procedure: "DISCON".into(),
        input_file: discon_in.to_path_buf(),
        output_root: out.join("rosco"),
        dt,
        pitch_limits: (0.0, 1.57),
    })
}

#[test]
fn native_and_library_agree_over_the_region_sweep() {
    if !discon_available() {
        return;
    }
    let Some(lib) = library() else { return };
    let seq = read_sequence(&cases().join("control_replay_sequence.csv")).unwrap();
    let dt = seq[1].time - seq[0].time;
    // the library receives single precision (inputs and the sample period); so does the native
    let dt32 = f64::from(dt as f32);
    let rounded: Vec<_> = seq
        .iter()
        .map(fwt_control::ControllerInputs::rounded_to_f32)
        .collect();
    for floating in [false, true] {
        let out = scratch(if floating {
            "equiv_flon"
        } else {
            "equiv_floff"
        });
        let mut native = Rosco::from_file(&discon(floating), dt32).unwrap();
        let (_, a) = replay(&mut native, &rounded).unwrap();
        let mut ext = load(&lib, &discon(floating), &out, dt).unwrap();
        let (_, b) = replay(&mut ext as &mut dyn Controller, &seq).unwrap();
        drop(ext);
        let get = |s: &[fwt_control::replay::ReplaySample],
                   f: &dyn Fn(&fwt_control::ControllerCommands) -> f64| {
            s.iter().map(|x| f(&x.commands)).collect::<Vec<f64>>()
        };
        let torque = compare(
            &get(&b, &|c| c.generator_torque),
            &get(&a, &|c| c.generator_torque),
        );
        let pitch = compare(
            &get(&b, &|c| c.blade_pitch[0]),
            &get(&a, &|c| c.blade_pitch[0]),
        );
        println!(
            "floating feedback {}: GenTq NRMSE {:.2e} (largest {:.3e} N m at t = {:.2} s), BldPitch NRMSE {:.2e} (largest {:.3e} rad at t = {:.2} s)",
            if floating { "on" } else { "off" },
            torque.nrmse,
            torque.max_abs,
            seq[torque.at].time,
            pitch.nrmse,
            pitch.max_abs,
            seq[pitch.at].time
        );
        assert!(torque.nrmse <= 0.005 && pitch.nrmse <= 0.005);
        // the sweep covers fine pitch (regions 1-2) and pitch control (region 3) in both directions
        let pitches = get(&b, &|c| c.blade_pitch[0]);
        let up = pitches.iter().position(|&p| p > 0.2).unwrap();
        assert!(pitches[..up].contains(&0.0) && pitches[up..].contains(&0.0));
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn native_and_library_agree_with_k_omega_squared_torque_control() {
    if !discon_available() {
        return;
    }
    // VS_ControlMode 1: K omega^2 in region 2, PI torque loops in regions 1.5 and 2.5, the ROSCO
    // state machine; with constant power and with constant torque above rated
    let Some(lib) = library() else { return };
    let seq = read_sequence(&cases().join("control_replay_sequence.csv")).unwrap();
    let dt = seq[1].time - seq[0].time;
    let rounded: Vec<_> = seq
        .iter()
        .map(fwt_control::ControllerInputs::rounded_to_f32)
        .collect();
    let out = scratch("komega");
    for const_power in ["1", "0"] {
        let path = modified_discon(
            false,
            &out,
            &[("VS_ControlMode", "1"), ("VS_ConstPower", const_power)],
        );
        let mut native = Rosco::from_file(&path, f64::from(dt as f32)).unwrap();
        let (_, a) = replay(&mut native, &rounded).unwrap();
        let mut ext = load(&lib, &path, &out, dt).unwrap();
        let (_, b) = replay(&mut ext as &mut dyn Controller, &seq).unwrap();
        drop(ext);
        let tq = |s: &[fwt_control::replay::ReplaySample]| {
            s.iter()
                .map(|x| x.commands.generator_torque)
                .collect::<Vec<f64>>()
        };
        let bp = |s: &[fwt_control::replay::ReplaySample]| {
            s.iter()
                .map(|x| x.commands.blade_pitch[0])
                .collect::<Vec<f64>>()
        };
        let (ct, cp) = (compare(&tq(&b), &tq(&a)), compare(&bp(&b), &bp(&a)));
        println!(
            "VS_ControlMode 1, VS_ConstPower {const_power}: GenTq NRMSE {:.2e} (largest {:.3e} N m), BldPitch NRMSE {:.2e}",
            ct.nrmse, ct.max_abs, cp.nrmse
        );
        assert!(ct.nrmse <= 0.005 && cp.nrmse <= 0.005);
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn library_closed_loop_regulates_from_6_to_12_1_rpm_at_14_mps() {
    if !discon_available() {
        return;
    }
    let Some(lib) = library() else { return };
    let out = scratch("closed_loop");
    let path = discon(false);
    let (plant, p) = plant(&path);
    let mut ext = load(&lib, &path, &out, 0.0125).unwrap();
    let log = steady_run(&mut ext, &plant, 14.0, 6.0 * RPM, 300.0);
    let rotor_rpm = mean(&log, 200.0, |s| s.inputs.rotor_speed) / RPM;
    let power = mean(&log, 200.0, electrical_power);
    println!(
        "library closed loop, 14 m/s: rotor {rotor_rpm:.4} rpm, power {:.1} kW, pitch {:.3} deg",
        power / 1e3,
        mean(&log, 200.0, pitch).to_degrees()
    );
    assert!((rotor_rpm - 12.1).abs() < 0.05);
    assert!((power - p.VS_RtPwr).abs() < 0.005 * p.VS_RtPwr);
    drop(ext);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn missing_library_symbol_and_controller_failure_are_reported() {
    if !discon_available() {
        return;
    }
    let out = scratch("errors");
    let e = load(
        Path::new("/nonexistent/libdiscon.so"),
        &discon(false),
        &out,
        0.0125,
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::LibraryLoad { .. }) && e.to_string().contains("not found"),
        "{e}"
    );
    let Some(lib) = library() else { return };
    let e = DisconLibrary::load(DisconConfig {
        library: lib.clone(),
        procedure: "NOT_A_CONTROLLER".into(),
        input_file: discon(false),
        output_root: out.join("x"),
        dt: 0.0125,
        pitch_limits: (0.0, 1.57),
    })
    .unwrap_err();
    assert!(
        matches!(&e, ControlError::MissingSymbol { symbol, .. } if symbol == "NOT_A_CONTROLLER"),
        "{e}"
    );
    // ROSCO refuses LoggingLevel outside 0-3 with aviFAIL = -1 and a message
    let text = std::fs::read_to_string(discon(false)).unwrap();
    let bad = out.join("bad_DISCON.IN");
    let fixed: Vec<String> = text
        .lines()
        .map(|l| {
            if l.contains("! LoggingLevel") {
                "7   ! LoggingLevel - invalid".to_string()
            } else {
                l.replace(
                    "\"Cp_Ct_Cq",
                    &format!("\"{}/Cp_Ct_Cq", discon(false).parent().unwrap().display()),
                )
            }
        })
        .collect();
    std::fs::write(&bad, fixed.join("\n")).unwrap();
    let mut ext = load(&lib, &bad, &out, 0.0125).unwrap();
    let u = fwt_control::ControllerInputs {
        generator_speed: 100.0,
        rotor_speed: 1.0,
        hub_wind_speed: 10.0,
        ..Default::default()
    };
    let e = ext.step(&u).unwrap_err();
    println!("{e}");
    assert!(
        matches!(&e, ControlError::ControllerFailed { status, message, .. } if *status < 0 && message.contains("LoggingLevel")),
        "{e}"
    );
    // a failed controller is not called again
    assert!(ext.step(&u).is_err());
    drop(ext);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn two_library_instances_keep_separate_state() {
    if !discon_available() {
        return;
    }
    let Some(lib) = library() else { return };
    let out = scratch("two");
    let mut a = load(&lib, &discon(false), &out.join("a"), 0.0125).unwrap();
    let mut b = load(&lib, &discon(false), &out.join("b"), 0.0125).unwrap();
    let u = |w: f64, t: f64| fwt_control::ControllerInputs {
        time: t,
        generator_speed: w,
        rotor_speed: w / 97.0,
        hub_wind_speed: 9.0,
        ..Default::default()
    };
    let mut ta = 0.0;
    let mut tb = 0.0;
    for k in 0..200 {
        let t = k as f64 * 0.0125;
        ta = a.step(&u(90.0, t)).unwrap().generator_torque;
        tb = b.step(&u(110.0, t)).unwrap().generator_torque;
    }
    // a fresh single instance given b's inputs gives b's answer
    drop(a);
    drop(b);
    let mut c = load(&lib, &discon(false), &out.join("c"), 0.0125).unwrap();
    let mut tc = 0.0;
    for k in 0..200 {
        tc = c
            .step(&u(110.0, k as f64 * 0.0125))
            .unwrap()
            .generator_torque;
    }
    assert_ne!(ta, tb);
    assert_eq!(tb, tc);
    drop(c);
    std::fs::remove_dir_all(&out).ok();
}
