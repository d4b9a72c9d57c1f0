//! Cost of one native ROSCO call (NREL 5-MW `DISCON.IN` of the reference deck in ../shared).
use fwt_control::{Controller, ControllerInputs, Rosco};
use std::path::PathBuf;

fn main() {
    divan::main();
}

fn discon_in() -> PathBuf {
    fwt_core::testdata::reference_file("openfast/deck/DISCON.IN")
        .expect("the benchmark reads DISCON.IN from the reference deck in ../shared")
}

#[divan::bench]
fn native_rosco_1000_steps(bencher: divan::Bencher) {
    let fresh = Rosco::from_file(&discon_in(), 0.0125).expect("DISCON.IN");
    bencher
        .with_inputs(|| fresh.clone())
        .bench_local_values(|mut c| {
            let mut u = ControllerInputs {
                generator_speed: 120.0,
                rotor_speed: 120.0 / 97.0,
                hub_wind_speed: 12.0,
                ..Default::default()
            };
            for k in 0..1000 {
                u.time = k as f64 * 0.0125;
                u.generator_speed = 120.0 + (0.3 * u.time).sin();
                divan::black_box(c.step(&u).expect("step"));
            }
        });
}
