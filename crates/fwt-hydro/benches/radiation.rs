//! Cost of the radiation models over a 200 s run at 0.0125 s (16 000 steps), one output
//! evaluation per step (the coordinator makes a few per step; each is a 6x6 product).
//! Uses the ITI-barge database when the reference data are present, else a synthetic kernel.
//! The `begin_step_*` benches time one step of the convolution alone (`begin_step` and
//! `end_step`) with the window full, averaged over whole FFT blocks: direct against the
//! partitioned FFT sum, the FFT sum over its block length, and both on shorter kernels.

use fwt_core::testdata::reference_file;
use fwt_core::{PortValues, PortValuesMut, StateView, Subsystem};
use fwt_hydro::convolution::{Convolution, HistorySum};
use fwt_hydro::kernel::{KernelSettings, RadiationKernel};
use fwt_hydro::platform::{PlatformHydro, PlatformHydroParams, RadiationModel};
use fwt_hydro::statespace::{EraSettings, RadiationStateSpace};
use fwt_hydro::wamit::{Dimensions, read_wamit1};
use nalgebra::{Matrix6, Vector6};

fn main() {
    divan::main();
}

fn kernel() -> RadiationKernel {
    let dims = Dimensions {
        rho: 1025.0,
        g: 9.80665,
        ulen: 1.0,
    };
    if let Some(p) = reference_file("hydro/iti_barge/Barge.1") {
        let rad = read_wamit1(p, &dims).unwrap();
        return RadiationKernel::from_damping(&rad, &KernelSettings::default()).unwrap();
    }
    let values = (0..4801)
        .map(|k| {
            let t = k as f64 * 0.0125;
            Matrix6::from_fn(|i, j| {
                if i == j || (i, j) == (0, 4) || (i, j) == (4, 0) {
                    (-0.3 * t).exp() * (0.8 * t).cos() * 1e6
                } else {
                    0.0
                }
            })
        })
        .collect();
    RadiationKernel { dt: 0.0125, values }
}

fn hydro(radiation: RadiationModel) -> PlatformHydro {
    PlatformHydro::new(
        "hydro",
        PlatformHydroParams {
            rho: 1025.0,
            g: 9.80665,
            displaced_volume: 6000.0,
            centre_of_buoyancy_xy: [0.0, 0.0],
            hydrostatic_stiffness: Matrix6::identity() * 1e7,
            added_mass_inf: Matrix6::identity() * 1e6,
            radiation,
            additional: None,
        },
    )
    .unwrap()
}

fn run(mut h: PlatformHydro, steps: usize) -> f64 {
    let dt = 0.0125;
    let uo = fwt_core::port_offsets(h.input_ports());
    let yo = fwt_core::port_offsets(h.output_ports());
    let mut x = vec![0.0; h.states().len()];
    let mut xd = vec![0.0; x.len()];
    let mut y = [0.0; 6];
    let mut u = [0.0; 19];
    u[3] = 1.0;
    let mut acc = 0.0;
    for k in 0..=steps {
        let t = k as f64 * dt;
        u[9] = 0.1 * (0.6 * t).sin();
        u[11] = 0.01 * (0.55 * t).sin();
        if k > 0 {
            h.begin_step(t, dt).unwrap();
        }
        let view = StateView {
            t,
            q: &[],
            qd: &[],
            qdd: &[],
            x: &x,
        };
        h.outputs(
            &view,
            PortValues::new(&u, &uo),
            PortValuesMut::new(&mut y, &yo),
        )
        .unwrap();
        h.dynamics(
            &view,
            PortValues::new(&u, &uo),
            fwt_core::DynamicsOut {
                residual: &mut [],
                xdot: &mut xd,
            },
        )
        .unwrap();
        h.end_step(&view, PortValues::new(&u, &uo)).unwrap();
        for (xi, di) in x.iter_mut().zip(&xd) {
            *xi += dt * di; // explicit Euler: only the cost matters here
        }
        acc += y[2];
    }
    acc
}

#[divan::bench(sample_count = 5)]
fn convolution_200s(bencher: divan::Bencher) {
    let k = kernel();
    bencher
        .with_inputs(|| hydro(RadiationModel::Convolution(k.clone())))
        .bench_values(|h| run(h, 16_000));
}

#[divan::bench(sample_count = 5)]
fn state_space_200s(bencher: divan::Bencher) {
    let (ss, _) = RadiationStateSpace::from_kernel_era(&kernel(), &EraSettings::default()).unwrap();
    bencher
        .with_inputs(|| hydro(RadiationModel::StateSpace(ss.clone())))
        .bench_values(|h| run(h, 16_000));
}

#[divan::bench(sample_count = 3)]
fn kernel_from_damping() -> RadiationKernel {
    kernel()
}

#[divan::bench(sample_count = 3)]
fn era_realisation_default_settings(bencher: divan::Bencher) {
    let k = kernel();
    bencher.bench(|| RadiationStateSpace::from_kernel_era(&k, &EraSettings::default()).unwrap());
}

/// `N` samples at 0.0125 s with 10 non-zero entries (the barge's pattern: the diagonal,
/// surge-pitch and sway-roll), each a different damped oscillation.
fn ten_pair_kernel(n: usize) -> RadiationKernel {
    let coupled = [(0, 4), (4, 0), (1, 3), (3, 1)];
    let values = (0..n)
        .map(|k| {
            let t = k as f64 * 0.0125;
            Matrix6::from_fn(|i, j| {
                if i == j || coupled.contains(&(i, j)) {
                    let w = 0.5 + 0.1 * (i + 2 * j) as f64;
                    (-0.2 * t).exp() * (w * t).cos() * 1e6
                } else {
                    0.0
                }
            })
        })
        .collect();
    RadiationKernel { dt: 0.0125, values }
}

/// Steps per divan sample: a multiple of every block length benched, so that each sample holds
/// whole blocks.
const STEPS_PER_SAMPLE: u32 = 3840;

/// Times one step (`begin_step`, `end_step`) after filling the window twice.
fn bench_steps(bencher: divan::Bencher, mut c: Convolution) {
    let h = c.step();
    let velocities: Vec<Vector6<f64>> = (0..4099)
        .map(|k| Vector6::from_fn(|j, _| (0.37 * k as f64 + j as f64).sin()))
        .collect();
    let mut k = 0usize;
    let mut step = move |c: &mut Convolution| {
        let t = k as f64 * h;
        if k > 0 {
            c.begin_step(t, h).unwrap();
        }
        let v = velocities[k % velocities.len()];
        let f = c.force(&v);
        c.end_step(t, &v);
        k += 1;
        f[0]
    };
    for _ in 0..2 * 4801 {
        step(&mut c);
    }
    bencher.bench_local(move || step(&mut c));
}

/// The barge's size, direct against the partitioned FFT sum of `HistorySum::Auto`.
#[divan::bench(args = ["direct", "fft"], sample_count = 10, sample_size = STEPS_PER_SAMPLE)]
fn begin_step_4801_lags_10_pairs(bencher: divan::Bencher, method: &str) {
    let sum = match method {
        "direct" => HistorySum::Direct,
        _ => HistorySum::Auto,
    };
    let c = Convolution::with_history_sum(ten_pair_kernel(4801), sum).unwrap();
    assert_eq!(c.active_pairs(), 10);
    assert_eq!(c.block_length().is_some(), method == "fft");
    bench_steps(bencher, c);
}

/// The partitioned sum over its block length `B` for `LAGS` lags (10 pairs); a block longer
/// than the kernel falls back to the direct sum.
#[divan::bench(
    consts = [64, 128, 256, 512, 1024, 2400, 4800],
    args = [16, 32, 48, 64, 96, 128, 160, 192, 256, 384],
    sample_count = 10,
    sample_size = STEPS_PER_SAMPLE
)]
fn begin_step_fft_block<const LAGS: usize>(bencher: divan::Bencher, block: usize) {
    let kernel = ten_pair_kernel(LAGS + 1);
    let c = Convolution::with_history_sum(kernel, HistorySum::Partitioned(block)).unwrap();
    bench_steps(bencher, c);
}

/// The direct sum for `LAGS` lags (10 pairs), against which `begin_step_fft_block` is weighed.
#[divan::bench(
    consts = [64, 128, 256, 512, 1024, 2400, 4800],
    sample_count = 10,
    sample_size = STEPS_PER_SAMPLE
)]
fn begin_step_direct<const LAGS: usize>(bencher: divan::Bencher) {
    let c = Convolution::with_history_sum(ten_pair_kernel(LAGS + 1), HistorySum::Direct).unwrap();
    bench_steps(bencher, c);
}
