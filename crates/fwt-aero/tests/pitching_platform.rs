//! Thesis 2.4.2 pitching-platform test against AeroDyn (`aero_pitching_platform`).
mod common;

use fwt_aero::driver::{self, BaseMotion, DriverCase, RotorGeometry, TimeSeries};
use fwt_aero::rotor::{AeroOptions, RotorModel};
use fwt_aero::subsystem::AeroSubsystem;
use fwt_aero::wind::WindField;

pub fn pitching_case() -> DriverCase {
    DriverCase {
        geometry: RotorGeometry {
            hub_height: 90.0,
            overhang: -5.0191,
            shaft_tilt: 0.0,
            precone: 0.0,
        },
        rotor_speed: 12.1 * std::f64::consts::PI / 30.0,
        pitch: 0.0,
        initial_azimuth: 0.0,
        base_motion: Some(BaseMotion {
            dof: 5,
            amplitude: 0.069813170080,
            frequency: 0.1,
        }),
        dt: 0.0125,
        t_max: 59.9875,
    }
}

fn run(rotor: fwt_aero::blade::RotorDef, opt: AeroOptions) -> TimeSeries {
    let model = RotorModel::new(rotor, opt).unwrap();
    let mut sub =
        AeroSubsystem::new("aero", model, WindField::Uniform { speed: 11.4 }, vec![10]).unwrap();
    driver::run(&mut sub, &pitching_case()).unwrap()
}

#[test]
fn pitching_platform_matches_aerodyn() {
    let Some(rotor) = common::deck_rotor() else {
        return;
    };
    let Some(refp) = fwt_core::testdata::reference_file(
        "openfast/aero_pitching_platform/aero_pitching_platform.out.gz",
    ) else {
        return;
    };
    let reference = common::OutFile::read_gz(&refp);
    let ours = run(rotor, AeroOptions::default());
    let t = ours.column("Time").unwrap();
    let from = t.iter().position(|&x| x >= 20.0 - 1e-9).unwrap();
    let n = t.len();
    assert_eq!(reference.0.n_rows(), n);
    // torque and thrust: NRMSE (RMS difference / reference range) <= 3 %; the node at 30.75 m:
    // axial induction, angle of attack, lift and the separation state within 5 %, all in phase
    for (name, limit) in [
        ("RtAeroMxh", 0.03),
        ("RtAeroFxh", 0.03),
        ("B1N1AxInd", 0.05),
        ("B1N1Alpha", 0.05),
        ("B1N1Cl", 0.05),
        ("AB1N010UA_x4", 0.05),
    ] {
        let a = &ours.column(name).unwrap()[from..];
        let b = &reference.column(name)[from..];
        let e = fwt_core::metrics::nrmse(a, b);
        let dphase =
            (common::phase_at(a, 0.0125, 0.1) - common::phase_at(b, 0.0125, 0.1)).to_degrees();
        let mean_a = a.iter().sum::<f64>() / a.len() as f64;
        let mean_b = b.iter().sum::<f64>() / b.len() as f64;
        println!(
            "{name:10}: NRMSE {:.2}% of range, phase diff {dphase:+.2} deg, mean {mean_a:.4} vs {mean_b:.4}",
            100.0 * e
        );
        assert!(
            e < limit,
            "{name}: NRMSE {:.2}% over the last 40 s exceeds {:.0}%",
            100.0 * e,
            100.0 * limit
        );
        assert!(
            dphase.abs() < 5.0,
            "{name}: phase differs by {dphase:.1} deg"
        );
    }
    for (i, row) in [0usize, 1, 400, 800, 1600].iter().map(|&i| (i, i)) {
        let _ = row;
        println!(
            "t {:6.3}: Mxh {:10.0} vs {:10.0}  a {:.4} vs {:.4}  alpha {:.3} vs {:.3}  Cl {:.4} vs {:.4}",
            t[i],
            ours.column("RtAeroMxh").unwrap()[i],
            reference.column("RtAeroMxh")[i],
            ours.column("B1N1AxInd").unwrap()[i],
            reference.column("B1N1AxInd")[i],
            ours.column("B1N1Alpha").unwrap()[i],
            reference.column("B1N1Alpha")[i],
            ours.column("B1N1Cl").unwrap()[i],
            reference.column("B1N1Cl")[i]
        );
    }
}

#[test]
fn shipped_case_file_describes_the_reference_run() {
    // the TOML case shipped under cases/nrel5mw runs the same inputs as the AeroDyn driver file
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw/aero_pitching_platform.toml");
    let loaded = fwt_aero::case::load(&p).unwrap();
    let expected = pitching_case();
    let d = &loaded.driver;
    assert_eq!(d.geometry, expected.geometry);
    assert!(
        (d.rotor_speed - expected.rotor_speed).abs() < 1e-12
            && d.pitch == 0.0
            && d.dt == expected.dt
            && d.t_max == expected.t_max
    );
    let (bm, em) = (d.base_motion.unwrap(), expected.base_motion.unwrap());
    assert!(
        bm.dof == em.dof
            && (bm.amplitude - em.amplitude).abs() < 1e-9
            && bm.frequency == em.frequency
    );
    assert_eq!(loaded.subsystem.output_stations(), &[10]);
    let err = fwt_aero::case::load(std::path::Path::new("/nonexistent/case.toml"))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("/nonexistent/case.toml"), "{err}");
}
