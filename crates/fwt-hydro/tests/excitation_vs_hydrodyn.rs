//! Wave elevation and first-order excitation against OpenFAST (case 3b, Hs 2 m, platform fixed):
//! the sea state is rebuilt from the DFT components SeaState wrote, the excitation from
//! `Barge.3` through `fwt_hydro::wamit` and `fwt_hydro::waves`; compared with `Wave1Elev` and
//! `B1WvsF*`/`B1WvsM*` of the `.out` file.

mod common;

use common::*;
use fwt_core::testdata::reference_file;
use fwt_hydro::platform::{PlatformHydro, PlatformHydroParams, RadiationModel};
use fwt_hydro::wamit::read_wamit3;
use fwt_hydro::waves::WaveTrain;
use nalgebra::Complex;
use nalgebra::Matrix6;

#[test]
fn excitation_matches_hydrodyn_for_the_seastate_components() {
    let dir = "openfast/wave_excitation_irregular/Hs2";
    let (Some(csv), Some(out), Some(three)) = (
        reference_file(&format!(
            "{dir}/wave_excitation_irregular_Hs2_wave_components.csv"
        )),
        reference_file(&format!("{dir}/wave_excitation_irregular_Hs2.out.gz")),
        reference_file("hydro/iti_barge/Barge.3"),
    ) else {
        return;
    };
    let n_fft = 14_400.0;
    let (mut omega, mut amplitude) = (Vec::new(), Vec::new());
    for line in std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("index"))
    {
        let v: Vec<f64> = line.split(',').map(|t| t.trim().parse().unwrap()).collect();
        omega.push(v[2]);
        amplitude.push(Complex::new(v[4], v[5]) * (2.0 / n_fft));
    }
    let sea = WaveTrain { omega, amplitude };
    let exc = sea
        .excitation(&read_wamit3(three, &DIMS).unwrap(), 0.0)
        .unwrap();
    // The same excitation through the platform subsystem (platform at rest, no other loads).
    let mut hydro = PlatformHydro::new(
        "hydro",
        PlatformHydroParams {
            rho: DIMS.rho,
            g: DIMS.g,
            displaced_volume: 0.0,
            centre_of_buoyancy_xy: [0.0, 0.0],
            hydrostatic_stiffness: Matrix6::zeros(),
            added_mass_inf: Matrix6::zeros(),
            radiation: RadiationModel::None,
            additional: None,
        },
    )
    .unwrap()
    .with_excitation(exc.clone());
    let at_rest = motion([0.0; 6], [0.0; 6], [0.0; 6]);

    // The reference output through the project's one `.out` reader.
    let reference = fwt_core::openfast_out::read_openfast_out(&out).unwrap();
    let column = |n: &str| {
        reference
            .channel(n)
            .unwrap_or_else(|| panic!("no channel {n}"))
    };
    let time = reference.time();
    let columns = [
        column("Wave1Elev"),
        column("B1WvsFxi"),
        column("B1WvsFzi"),
        column("B1WvsMyi"),
    ];
    let mut worst = [0.0f64; 4];
    let mut peak = [0.0f64; 4];
    for (k, &t) in time.iter().enumerate() {
        if k % 5 != 0 {
            continue; // every 0.25 s is plenty
        }
        let f = exc.force(t);
        let ours = [sea.elevation(t), f[0], f[2], f[4]];
        if k % 100 == 0 {
            // The subsystem sums with cached phasors (round-off level of the direct sum).
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * b.abs().max(1.0);
            let ch = channels(&mut hydro, t, &[], &at_rest);
            assert!(close(channel(&hydro, &ch, "B1WvsFzi"), f[2]));
            let y = outputs(&mut hydro, t, &[], &at_rest);
            assert!(close(y[4], f[4]), "{} vs {}", y[4], f[4]);
        }
        for (j, c) in columns.iter().enumerate() {
            worst[j] = worst[j].max((ours[j] - c[k]).abs());
            peak[j] = peak[j].max(c[k].abs());
        }
    }
    let rel: Vec<f64> = (0..4).map(|j| worst[j] / peak[j]).collect();
    eprintln!(
        "max difference / peak: eta {:.2e}, Fx {:.2e}, Fz {:.2e}, My {:.2e}",
        rel[0], rel[1], rel[2], rel[3]
    );
    // SEA.sum prints 6 digits; the reference README found 0.055 % / 0.020 % / 0.025 % this way.
    assert!(worst[0] < 3e-3, "eta: {} m", worst[0]);
    for (j, r) in rel.iter().enumerate().skip(1) {
        assert!(*r < 1e-3, "channel {j}: {r:.3e}");
    }
}
