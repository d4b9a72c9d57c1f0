//! The radiation kernel of the ITI barge against the one HydroDyn printed in its summary file for
//! the free-decay reference run (RdtnTMax = 60 s, RdtnDT = 0.0125 s, same `Barge.1`).

use std::io::Read;

use fwt_core::testdata::reference_file;
use fwt_hydro::kernel::{KernelSettings, RadiationKernel};
use fwt_hydro::wamit::{Dimensions, read_wamit1};

const DIMS: Dimensions = Dimensions {
    rho: 1025.0,
    g: 9.80665,
    ulen: 1.0,
};

/// Rows `(t, K[36])` of the "Radiation memory effect kernel" table (columns K(1,1), K(1,2), ...).
fn hydrodyn_kernel(path: &std::path::Path) -> Vec<(f64, [f64; 36])> {
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    let mut rows = Vec::new();
    let mut in_table = false;
    for line in text.lines() {
        if line.contains("Radiation memory effect kernel") {
            in_table = true;
            continue;
        }
        if !in_table {
            continue;
        }
        let v: Vec<f64> = match line
            .split_whitespace()
            .map(str::parse::<f64>)
            .collect::<Result<Vec<_>, _>>()
        {
            Ok(v) => v,
            Err(_) => {
                if !rows.is_empty() {
                    break;
                }
                continue;
            }
        };
        if v.len() == 38 {
            rows.push((v[1], std::array::from_fn(|k| v[2 + k])));
        } else if !rows.is_empty() {
            break;
        }
    }
    rows
}

#[test]
fn barge_kernel_matches_hydrodyn_summary() {
    let (Some(one), Some(sum)) = (
        reference_file("hydro/iti_barge/Barge.1"),
        reference_file("openfast/free_decay_pitch4/free_decay_pitch4.HD.sum.gz"),
    ) else {
        return;
    };
    let rad = read_wamit1(one, &DIMS).unwrap();
    let kernel = RadiationKernel::from_damping(
        &rad,
        &KernelSettings {
            t_max: 60.0,
            dt: 0.0125,
        },
    )
    .unwrap();
    let reference = hydrodyn_kernel(&sum);
    assert_eq!(
        reference.len(),
        kernel.values.len(),
        "HydroDyn printed {} samples",
        reference.len()
    );
    let peak = |i: usize, j: usize| {
        reference
            .iter()
            .map(|r| r.1[6 * i + j].abs())
            .fold(0.0, f64::max)
    };
    let mut worst = (0.0, 0, 0);
    for i in 0..6 {
        for j in 0..6 {
            // Normalise by the geometric mean of the diagonal peaks: round-off couplings
            // (1e-11 of the diagonal) are compared on the physical scale.
            let scale = (peak(i, i) * peak(j, j)).sqrt();
            for (n, (t, row)) in reference.iter().enumerate() {
                // times are printed with 5 significant digits
                assert!((t - n as f64 * 0.0125).abs() <= 1e-4 * t.max(1.0));
                let e = (kernel.values[n][(i, j)] - row[6 * i + j]).abs() / scale;
                if e > worst.0 {
                    worst = (e, i, j);
                }
            }
        }
    }
    eprintln!(
        "worst kernel difference: {:.3e} of the diagonal scale, entry ({}, {})",
        worst.0,
        worst.1 + 1,
        worst.2 + 1
    );
    // HydroDyn prints 6 significant digits (and computes in part in single precision).
    assert!(worst.0 < 2e-5, "{worst:?}");
}
