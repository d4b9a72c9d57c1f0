//! Radiation loads along HydroDyn's own free-decay trajectory: the platform velocities written by
//! OpenFAST (`free_decay_pitch4.out`, every 0.05 s) are fed to the platform subsystem with the
//! convolution model, and `B1Rdt*` (memory force plus `-A_inf` x acceleration) is compared with
//! the `B1Rdt*` channels HydroDyn wrote for the same run. Accelerations are central differences
//! of the written velocities.

mod common;

use common::*;
use fwt_core::testdata::reference_file;
use fwt_core::{PortValues, Subsystem};
use fwt_hydro::kernel::{KernelSettings, RadiationKernel};
use fwt_hydro::platform::{PlatformHydro, PlatformHydroParams, RadiationModel};

/// A reference output, read by the project's one `.out` reader (`fwt_core::openfast_out`).
struct OutFile(fwt_core::openfast_out::OutFile);

fn read_out(path: &std::path::Path) -> OutFile {
    OutFile(fwt_core::openfast_out::read_openfast_out(path).unwrap())
}

impl OutFile {
    fn col(&self, name: &str) -> Vec<f64> {
        self.0
            .channel(name)
            .unwrap_or_else(|| panic!("no channel {name}"))
            .to_vec()
    }
}

#[test]
fn radiation_loads_follow_hydrodyn_along_its_free_decay() {
    let (Some(b), Some(out)) = (
        barge(),
        reference_file("openfast/free_decay_pitch4/free_decay_pitch4.out"),
    ) else {
        return;
    };
    let out = read_out(&out);
    let h = 0.05;
    let time = out.col("Time");
    assert!((time[1] - time[0] - h).abs() < 1e-9);
    let vel_names = [
        "PtfmTVxi", "PtfmTVyi", "PtfmTVzi", "PtfmRVxi", "PtfmRVyi", "PtfmRVzi",
    ];
    let vel: Vec<Vec<f64>> = vel_names
        .iter()
        .enumerate()
        .map(|(d, n)| {
            out.col(n)
                .iter()
                .map(|v| if d >= 3 { v.to_radians() } else { *v })
                .collect()
        })
        .collect();
    let pos: Vec<Vec<f64>> = [
        "PtfmSurge",
        "PtfmSway",
        "PtfmHeave",
        "PtfmRoll",
        "PtfmPitch",
        "PtfmYaw",
    ]
    .iter()
    .enumerate()
    .map(|(d, n)| {
        out.col(n)
            .iter()
            .map(|v| if d >= 3 { v.to_radians() } else { *v })
            .collect()
    })
    .collect();
    let kernel = RadiationKernel::from_damping(
        &b.radiation,
        &KernelSettings {
            t_max: 60.0,
            dt: 0.0125,
        },
    )
    .unwrap()
    .resampled(h)
    .unwrap();
    let params = PlatformHydroParams {
        rho: DIMS.rho,
        g: DIMS.g,
        displaced_volume: 6000.0,
        centre_of_buoyancy_xy: [0.0, 0.0],
        hydrostatic_stiffness: b.stiffness,
        added_mass_inf: b.radiation.added_mass_inf.unwrap(),
        radiation: RadiationModel::Convolution(kernel),
        additional: None,
    };
    let mut hydro = PlatformHydro::new("hydro", params).unwrap();
    let offsets = fwt_core::port_offsets(hydro.input_ports());
    let n = time.len();
    let reference: Vec<Vec<f64>> = [
        "B1RdtFxi", "B1RdtFyi", "B1RdtFzi", "B1RdtMxi", "B1RdtMyi", "B1RdtMzi",
    ]
    .iter()
    .map(|c| out.col(c))
    .collect();
    let (mut err2, mut ref2) = ([0.0f64; 6], [0.0f64; 6]);
    for k in 0..n - 1 {
        let acc: [f64; 6] = std::array::from_fn(|d| {
            if k == 0 {
                (vel[d][1] - vel[d][0]) / h
            } else {
                (vel[d][k + 1] - vel[d][k - 1]) / (2.0 * h)
            }
        });
        let u = motion(
            std::array::from_fn(|d| pos[d][k]),
            std::array::from_fn(|d| vel[d][k]),
            acc,
        );
        if k > 0 {
            hydro.begin_step(time[k], h).unwrap();
        }
        let ch = channels(&mut hydro, time[k], &[], &u);
        hydro
            .end_step(&view(time[k], &[]), PortValues::new(&u, &offsets))
            .unwrap();
        if k == 0 {
            continue; // the one-sided initial acceleration estimate is poor
        }
        for (d, name) in [
            "B1RdtFxi", "B1RdtFyi", "B1RdtFzi", "B1RdtMxi", "B1RdtMyi", "B1RdtMzi",
        ]
        .iter()
        .enumerate()
        {
            let e = channel(&hydro, &ch, name) - reference[d][k];
            err2[d] += e * e;
            ref2[d] += reference[d][k] * reference[d][k];
        }
    }
    let rel: Vec<f64> = (0..6).map(|d| (err2[d] / ref2[d]).sqrt()).collect();
    eprintln!(
        "B1Rdt rms difference / rms HydroDyn: Fx {:.4} Fz {:.4} My {:.4}",
        rel[0], rel[2], rel[4]
    );
    // Surge, heave and pitch carry the motion (sway, roll, yaw stay at round-off).
    for d in [0, 2, 4] {
        assert!(rel[d] < 0.02, "DoF {}: {:.4}", d + 1, rel[d]);
    }
}
