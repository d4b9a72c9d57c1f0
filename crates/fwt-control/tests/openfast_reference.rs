//! Native ROSCO against ROSCO 2.10.1 inside OpenFAST (reference case 3d, rigid NREL 5-MW on the
//! ITI barge at 14 m/s, floating feedback off and on): the recorded OpenFAST measurements
//! (0.05-s output, linearly interpolated to the 0.0125-s controller step) are replayed through
//! the native controller, and its commands compared with the ones OpenFAST applied.
mod common;
use common::*;
use fwt_control::replay::{compare, replay};
use fwt_control::{ControllerInputs, Rosco};

/// A reference output, read by the project's one `.out` reader (`fwt_core::openfast_out`).
struct Out(fwt_core::openfast_out::OutFile);

fn read_out_gz(path: &std::path::Path) -> Out {
    Out(fwt_core::openfast_out::read_openfast_out(path).unwrap())
}

impl Out {
    fn col(&self, name: &str) -> Vec<f64> {
        self.0
            .channel(name)
            .unwrap_or_else(|| panic!("no channel {name}"))
            .to_vec()
    }
}

fn check(case: &str, discon_in: &str, max_nrmse: f64) {
    let Some(out_path) = fwt_core::testdata::reference_file(&format!(
        "openfast/controller_platform_14mps/{case}/controller_platform_14mps_{case}.out.gz"
    )) else {
        return;
    };
    let Some(discon) = fwt_core::testdata::reference_file(&format!("openfast/deck/{discon_in}"))
    else {
        return;
    };
    let out = read_out_gz(&out_path);
    let (t, gen_speed, rot, tq, pwr, pitch, wind, racc, tacc) = (
        out.col("Time"),
        out.col("GenSpeed"),
        out.col("RotSpeed"),
        out.col("GenTq"),
        out.col("GenPwr"),
        out.col("BldPitch1"),
        out.col("Wind1VelX"),
        out.col("NcIMURAys"),
        out.col("NcIMUTAxs"),
    );
    let dt = 0.0125;
    let n = ((t[t.len() - 1] - t[0]) / dt).round() as usize;
    let lerp = |y: &[f64], time: f64| {
        let k = ((time / 0.05).floor() as usize).min(y.len() - 2);
        let w = (time - t[k]) / (t[k + 1] - t[k]);
        y[k] + w * (y[k + 1] - y[k])
    };
    let samples: Vec<ControllerInputs> = (0..=n)
        .map(|k| {
            let time = k as f64 * dt;
            let r = |x: f64| f64::from(x as f32);
            ControllerInputs::rounded_to_f32(&ControllerInputs {
                time,
                generator_speed: r(lerp(&gen_speed, time) * RPM),
                rotor_speed: r(lerp(&rot, time) * RPM),
                generator_torque: lerp(&tq, time) * 1e3,
                electrical_power: lerp(&pwr, time) * 1e3,
                blade_pitch: [lerp(&pitch, time).to_radians(); 3],
                hub_wind_speed: lerp(&wind, time),
                tower_top_fa_acceleration: lerp(&tacc, time),
                nacelle_fa_angular_acceleration: lerp(&racc, time).to_radians(),
                ..Default::default()
            })
        })
        .collect();
    let mut c = Rosco::from_file(&discon, f64::from(dt as f32)).unwrap();
    let (_, cmd) = replay(&mut c, &samples).unwrap();
    // compare at the 0.05-s output instants after the start-up (t >= 20 s)
    let (mut ref_tq, mut nat_tq, mut ref_p, mut nat_p) = (vec![], vec![], vec![], vec![]);
    for (k, &time) in t.iter().enumerate() {
        if time < 20.0 {
            continue;
        }
        let j = (time / dt).round() as usize;
        ref_tq.push(tq[k]);
        nat_tq.push(cmd[j].commands.generator_torque / 1e3);
        ref_p.push(pitch[k]);
        nat_p.push(cmd[j].commands.blade_pitch[0].to_degrees());
    }
    let ct = compare(&ref_tq, &nat_tq);
    let cp = compare(&ref_p, &nat_p);
    println!(
        "{case}: GenTq NRMSE {:.3e} (largest {:.3} kN-m), BldPitch1 NRMSE {:.3e} (largest {:.3} deg)",
        ct.nrmse, ct.max_abs, cp.nrmse, cp.max_abs
    );
    assert!(ct.nrmse < max_nrmse && cp.nrmse < max_nrmse);
}

#[test]
fn native_rosco_reproduces_openfast_rosco_floating_feedback_off() {
    check("FlOff", "DISCON.IN", 1e-3);
}

#[test]
fn native_rosco_reproduces_openfast_rosco_floating_feedback_on() {
    check("FlOn", "DISCON_FlOn.IN", 1e-3);
}
