//! Cost of the radiation models over a 200 s run at 0.0125 s (16 000 steps), one output
//! evaluation per step (the coordinator makes a few per step; each is a 6x6 product).
//! Uses the ITI-barge database when the reference data are present, else a synthetic kernel.

use fwt_core::testdata::reference_file;
use fwt_core::{PortValues, PortValuesMut, StateView, Subsystem};
use fwt_hydro::kernel::{KernelSettings, RadiationKernel};
use fwt_hydro::platform::{PlatformHydro, PlatformHydroParams, RadiationModel};
use fwt_hydro::statespace::{EraSettings, RadiationStateSpace};
use fwt_hydro::wamit::{Dimensions, read_wamit1};
use nalgebra::Matrix6;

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
