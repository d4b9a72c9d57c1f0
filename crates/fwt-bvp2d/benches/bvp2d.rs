//! Benchmarks (release, one core: every solver runs with `Par::Seq`).
//!
//! - `bem_upright_per_frequency`: upright barge at omega = 1 rad/s on the mesh whose every
//!   coefficient is within 1% pointwise of the mesh-converged one over 0.1-2.0 rad/s (body
//!   0.4 m, corners and waterline 0.01 m, free surface 0.12 m, growth 1.05, S+- 5 m from the
//!   body with 40 modes; `examples/bem_mesh_check.rs`, docs/bvp2d.md), influence matrices
//!   built once.
//! - `bem_upright_setup`: the frequency-independent part (mesh + influence matrices).
//! - `analytical_tilted_ab4_bc20_cd1_n30_per_frequency`: the thesis' finest staircase with N = 30.
//! - `analytical_upright_n200_per_frequency`: the converged upright analytical solution.
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::geometry::{Pose, Section, WettedSurface};

fn main() {
    divan::main();
}

fn barge(pose: Pose) -> WettedSurface {
    Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768])
        .unwrap()
        .wetted(&pose, 150.0)
        .unwrap()
}

/// BEM mesh used for the 1% benchmark.
pub fn bench_mesh() -> BemSettings {
    BemSettings::barge_one_percent()
}

#[divan::bench(sample_count = 10)]
fn bem_upright_per_frequency(bencher: divan::Bencher) {
    let solver = BemSolver::new(&barge(Pose::default()), &bench_mesh()).unwrap();
    bencher.bench_local(|| {
        solver
            .solve(divan::black_box(1.0))
            .unwrap()
            .coefficients()
            .added_mass[0][0]
    });
}

#[divan::bench(sample_count = 10)]
fn bem_upright_setup(bencher: divan::Bencher) {
    let w = barge(Pose::default());
    bencher.bench_local(|| {
        BemSolver::new(divan::black_box(&w), &bench_mesh())
            .unwrap()
            .elements()
            .len()
    });
}

#[divan::bench(sample_count = 10)]
fn analytical_tilted_ab4_bc20_cd1_n30_per_frequency(bencher: divan::Bencher) {
    let solver = StepSolver::new(
        &barge(Pose::from_degrees(0.0, -2.0, 10.0)),
        &StepSettings {
            steps: vec![4, 20, 1],
            modes: 30,
            ..Default::default()
        },
    )
    .unwrap();
    bencher.bench_local(|| {
        solver
            .solve(divan::black_box(1.0))
            .unwrap()
            .coefficients()
            .added_mass[0][0]
    });
}

#[divan::bench(sample_count = 5)]
fn analytical_upright_n200_per_frequency(bencher: divan::Bencher) {
    let solver = StepSolver::new(
        &barge(Pose::default()),
        &StepSettings {
            steps: vec![0, 1, 0],
            modes: 200,
            ..Default::default()
        },
    )
    .unwrap();
    bencher.bench_local(|| {
        solver
            .solve(divan::black_box(1.0))
            .unwrap()
            .coefficients()
            .added_mass[0][0]
    });
}
