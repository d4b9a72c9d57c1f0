//! Inflow models and the skewed-wake correction through the driver: Kaimal box written as
//! `.bts` and read back, power-law shear, and the Pitt/Peters redistribution on a tilted rotor.
mod common;

use fwt_aero::driver::{self, DriverCase, RotorGeometry};
use fwt_aero::rotor::{AeroOptions, RotorModel};
use fwt_aero::subsystem::AeroSubsystem;
use fwt_aero::wind::WindField;

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("fwt-aero-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn case_text(wind: &str) -> String {
    let rotor = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw/nrel5mw_rotor.toml");
    format!(
        "rotor = \"{}\"\n[wind]\n{wind}\n[geometry]\nhub_height = 90.0\noverhang = -5.0191\n[operation]\nrotor_speed_rpm = 12.1\n[time]\ndt = 0.025\nt_max = 10.0\n[output]\nnode_spans = [30.75]\n",
        rotor.display()
    )
}

#[test]
fn kaimal_box_written_as_bts_gives_the_same_loads_when_read_back() {
    let dir = scratch("kaimal");
    let generated = dir.join("gen.toml");
    std::fs::write(&generated, case_text("type = \"kaimal\"\nspeed = 11.4\nexponent = 0.14\nsigma_u = 1.8\ngrid_ny = 9\ngrid_nz = 9\ngrid_spacing = 17.0\ngrid_dt = 0.1\nduration = 40.0\nseed = 5\nwrite_bts = \"box.bts\"")).unwrap();
    let read = dir.join("read.toml");
    std::fs::write(&read, case_text("type = \"bts\"\nfile = \"box.bts\"")).unwrap();
    let mut a = fwt_aero::case::load(&generated).unwrap();
    let ta = driver::run(&mut a.subsystem, &a.driver).unwrap();
    let mut b = fwt_aero::case::load(&read).unwrap();
    let tb = driver::run(&mut b.subsystem, &b.driver).unwrap();
    let (qa, qb) = (
        ta.column("RtAeroMxh").unwrap(),
        tb.column("RtAeroMxh").unwrap(),
    );
    let mean = qa.iter().sum::<f64>() / qa.len() as f64;
    let sd = (qa.iter().map(|q| (q - mean).powi(2)).sum::<f64>() / qa.len() as f64).sqrt();
    assert!(
        qa.iter().all(|q| q.is_finite()) && sd > 0.02 * mean,
        "turbulence must move the torque: mean {mean}, sd {sd}"
    );
    // 16-bit quantisation of the .bts file only
    let worst = qa
        .iter()
        .zip(&qb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 2e-3 * mean,
        "bts round trip changed the torque by {worst}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn section_at_azimuth(ts: &fwt_aero::driver::TimeSeries, name: &str, azimuth_deg: f64) -> f64 {
    let az = ts.column("Azimuth").unwrap();
    let v = ts.column(name).unwrap();
    // last revolution, nearest sample
    let n = az.len();
    let start = n - (60.0 / 12.1 / 0.0125) as usize;
    let i = (start..n).min_by(|&i, &j| {
        let d = |k: usize| ((az[k] - azimuth_deg + 540.0).rem_euclid(360.0) - 180.0).abs();
        d(i).total_cmp(&d(j))
    });
    v[i.unwrap()]
}

fn run_tilted(wind: WindField, skewed_wake: bool, tilt_deg: f64) -> fwt_aero::driver::TimeSeries {
    let model = RotorModel::new(
        common::case_rotor(),
        AeroOptions {
            skewed_wake,
            ..Default::default()
        },
    )
    .unwrap();
    let mut sub = AeroSubsystem::new("aero", model, wind, vec![10]).unwrap();
    let case = DriverCase {
        geometry: RotorGeometry {
            hub_height: 90.0,
            overhang: -5.0191,
            shaft_tilt: tilt_deg.to_radians(),
            precone: 0.0,
        },
        rotor_speed: 12.1 * std::f64::consts::PI / 30.0,
        pitch: 0.0,
        initial_azimuth: 0.0,
        base_motion: None,
        dt: 0.0125,
        t_max: 30.0,
    };
    driver::run(&mut sub, &case).unwrap()
}

#[test]
fn shear_raises_the_angle_of_attack_of_the_upper_blade() {
    let ts = run_tilted(
        WindField::PowerLaw {
            speed: 11.4,
            ref_height: 90.0,
            exponent: 0.2,
        },
        true,
        0.0,
    );
    let up = section_at_azimuth(&ts, "B1N1Alpha", 0.0);
    let down = section_at_azimuth(&ts, "B1N1Alpha", 180.0);
    assert!(up > down + 0.5, "alpha up {up} deg, down {down} deg");
}

#[test]
fn skewed_wake_raises_induction_on_the_downwind_side_only_when_switched_on() {
    // shaft tilt -5 deg (upwind end up): the in-plane wind points up, so the upper half of the
    // disk is the downwind side of the skewed wake (Pitt/Peters: a (1 + K r/R tan(chi/2) cos psi))
    let on = run_tilted(WindField::Uniform { speed: 11.4 }, true, -5.0);
    let off = run_tilted(WindField::Uniform { speed: 11.4 }, false, -5.0);
    let (a_up, a_down) = (
        section_at_azimuth(&on, "B1N1AxInd", 0.0),
        section_at_azimuth(&on, "B1N1AxInd", 180.0),
    );
    let (b_up, b_down) = (
        section_at_azimuth(&off, "B1N1AxInd", 0.0),
        section_at_azimuth(&off, "B1N1AxInd", 180.0),
    );
    assert!(a_up > a_down + 0.01, "skew on: a up {a_up}, down {a_down}");
    assert!(
        (b_up - b_down).abs() < 2e-3,
        "skew off: a up {b_up}, down {b_down}"
    );
    let skew = on.column("RtSkew").unwrap();
    assert!(
        (skew.last().unwrap() - 5.0).abs() < 0.5,
        "rotor skew {} deg",
        skew.last().unwrap()
    );
}
