//! The ERA state-space realisation of the ITI-barge kernel against the Cummins convolution it
//! replaces: radiation memory force for a random band-limited velocity in all six DoFs.

mod common;

use common::*;
use fwt_hydro::convolution::Convolution;
use fwt_hydro::kernel::{KernelSettings, RadiationKernel};
use fwt_hydro::statespace::{EraSettings, RadiationStateSpace};
use nalgebra::{DMatrix, DVector, Vector6};
use rand::{Rng, SeedableRng};

/// Sum of sinusoids with random frequencies in [w_lo, w_hi] rad/s and random phases, faded in
/// over the first 20 s so that the motion starts from rest (zero history, zero states).
struct BandLimited {
    parts: Vec<[(f64, f64, f64); 6]>,
}

impl BandLimited {
    fn new(seed: u64, w_lo: f64, w_hi: f64, amplitude: [f64; 6]) -> Self {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let n = 40;
        let parts = (0..n)
            .map(|_| {
                std::array::from_fn(|d| {
                    (
                        rng.random_range(w_lo..w_hi),
                        rng.random_range(0.0..std::f64::consts::TAU),
                        amplitude[d] / (n as f64).sqrt(),
                    )
                })
            })
            .collect();
        BandLimited { parts }
    }
    fn at(&self, t: f64) -> Vector6<f64> {
        let fade = if t < 20.0 {
            0.5 - 0.5 * (std::f64::consts::PI * t / 20.0).cos()
        } else {
            1.0
        };
        Vector6::from_fn(|d, _| {
            fade * self
                .parts
                .iter()
                .map(|p| p[d].2 * (p[d].0 * t + p[d].1).sin())
                .sum::<f64>()
        })
    }
}

#[test]
fn era_model_reproduces_the_convolution_force_within_two_percent() {
    let Some(b) = barge() else { return };
    let kernel = RadiationKernel::from_damping(&b.radiation, &KernelSettings::default()).unwrap();
    // 40 states per coupled group ({surge, pitch}, {sway, roll}, {heave}, {yaw}), lags to 60 s
    // sampled at 0.4 s, padded with zeros to 120 s; no taper, no damping floor.
    let settings = EraSettings {
        order: 40,
        sample_step: 0.4,
        blocks: 150,
        rotation_scale: 10.0,
        min_damping_ratio: 0.0,
    };
    let (ss, report) = RadiationStateSpace::from_kernel_era(&kernel, &settings).unwrap();
    let abscissa = ss.spectral_abscissa().unwrap();
    eprintln!(
        "ERA: {} states, reflected {}, dropped {}, damped {}, groups {:?}, spectral abscissa {abscissa:.4} 1/s",
        ss.order(),
        report.reflected_poles,
        report.dropped_poles,
        report.damped_poles,
        report.groups
    );
    assert!(abscissa < 0.0);

    let h = kernel.dt;
    let n = ss.order();
    let a = DMatrix::from_fn(n, n, |i, j| ss.a[(i, j)]);
    let bm = DMatrix::from_fn(n, 6, |i, j| ss.b[(i, j)]);
    let left = (DMatrix::identity(n, n) - &a * (0.5 * h))
        .try_inverse()
        .unwrap();
    let step_x = &left * (DMatrix::identity(n, n) + &a * (0.5 * h));
    let step_u = &left * &bm * (0.5 * h);

    // 0.1-2 rad/s: the wave-frequency band, including the moonpool piston (1.1 rad/s) and
    // sloshing (1.85 rad/s) resonances.
    let velocity = BandLimited::new(7, 0.1, 2.0, [0.5, 0.5, 0.3, 0.02, 0.02, 0.02]);
    let mut conv = Convolution::new(kernel).unwrap();
    let mut x = DVector::zeros(n);
    let mut u_prev = velocity.at(0.0);
    conv.end_step(0.0, &u_prev);
    let steps = (300.0 / h) as usize;
    let (mut err2, mut ref2) = (Vector6::<f64>::zeros(), Vector6::<f64>::zeros());
    for k in 1..=steps {
        let t = k as f64 * h;
        let u = velocity.at(t);
        conv.begin_step(t, h).unwrap();
        let f_conv = conv.force(&u);
        conv.end_step(t, &u);
        x = &step_x * &x + &step_u * DVector::from_column_slice((u + u_prev).as_slice());
        u_prev = u;
        let f_ss = ss.force(x.as_slice());
        if t > 60.0 {
            err2 += (f_ss - f_conv).component_mul(&(f_ss - f_conv));
            ref2 += f_conv.component_mul(&f_conv);
        }
    }
    let nrmse = Vector6::from_fn(|d, _| (err2[d] / ref2[d]).sqrt());
    eprintln!(
        "NRMSE (rms error / rms force) per DoF: {:?}",
        nrmse.as_slice()
    );
    for d in 0..6 {
        assert!(nrmse[d] <= 0.02, "DoF {}: NRMSE {:.4}", d + 1, nrmse[d]);
    }
}
