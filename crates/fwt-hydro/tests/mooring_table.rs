//! Accuracy of the (surge, heave, pitch)-tabulated ITI-barge mooring loads against the direct
//! catenary model (thesis 4.4.1, Fig. 4.41).

use std::path::PathBuf;

use fwt_hydro::catenary_mooring::{CatenarySystem, MooringEnvironment};
use fwt_hydro::mooring_table::{Axis, Interpolation, MooringTable};
use nalgebra::Vector6;

/// The deck's MAP++ file (third-party, read from ../shared, not copied into the repository).
fn system() -> Option<CatenarySystem> {
    let p: PathBuf =
        fwt_core::testdata::reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat")?;
    let env = MooringEnvironment {
        water_depth: Some(150.0),
        ..Default::default()
    };
    Some(CatenarySystem::from_map_file(p, &env).unwrap())
}

/// Halton point `k` in [0, 1)^3 (bases 2, 3, 5): deterministic, fills the box evenly.
fn halton(mut k: usize, base: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while k > 0 {
        f /= base as f64;
        r += f * (k % base) as f64;
        k /= base;
    }
    r
}

const SURGE: (f64, f64) = (-40.0, 40.0);
const HEAVE: (f64, f64) = (-2.0, 2.0);
const PITCH_DEG: (f64, f64) = (-8.0, 8.0);

fn table(sys: &CatenarySystem, refine: usize) -> MooringTable {
    MooringTable::build(
        sys,
        [
            Axis::new(SURGE.0, SURGE.1, 40 * refine + 1),
            Axis::new(HEAVE.0, HEAVE.1, 8 * refine + 1),
            Axis::new(
                PITCH_DEG.0.to_radians(),
                PITCH_DEG.1.to_radians(),
                16 * refine + 1,
            ),
        ],
    )
    .unwrap()
}

/// Worst error over 2000 points, per load component relative to that component's range over
/// the points; returns the worst over the components and the per-component values.
fn accuracy(sys: &CatenarySystem, t: &MooringTable, method: Interpolation) -> (f64, [f64; 6]) {
    let mut direct = Vec::new();
    let mut table = Vec::new();
    for k in 1..=2000 {
        let u = |b| halton(k, b);
        let s = SURGE.0 + (SURGE.1 - SURGE.0) * u(2);
        let h = HEAVE.0 + (HEAVE.1 - HEAVE.0) * u(3);
        let p = (PITCH_DEG.0 + (PITCH_DEG.1 - PITCH_DEG.0) * u(5)).to_radians();
        direct.push(
            sys.solve_pose(&Vector6::new(s, 0.0, h, 0.0, p, 0.0))
                .unwrap()
                .loads,
        );
        table.push(t.loads(s, h, p, method).unwrap());
    }
    let mut per = [0.0; 6];
    // sway, roll, yaw loads vanish by symmetry (pitch-plane motion): skip them
    for c in [0, 2, 4] {
        let (lo, hi) = direct
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v[c]), b.max(v[c])));
        per[c] = direct
            .iter()
            .zip(&table)
            .map(|(d, t)| (d[c] - t[c]).abs())
            .fold(0.0, f64::max)
            / (hi - lo);
    }
    (per.iter().copied().fold(0.0, f64::max), per)
}

#[test]
fn tabulated_loads_match_the_direct_model() {
    let Some(sys) = system() else {
        return;
    };
    // exact at the nodes
    let t1 = table(&sys, 1);
    let node = sys
        .solve_pose(&Vector6::new(-12.0, 0.0, 0.5, 0.0, 3f64.to_radians(), 0.0))
        .unwrap()
        .loads;
    for m in [Interpolation::Linear, Interpolation::Cubic] {
        let v = t1.loads(-12.0, 0.5, 3f64.to_radians(), m).unwrap();
        assert!((v - node).norm() < 1e-9 * node.norm(), "{m:?}");
    }
    let t2 = table(&sys, 2);
    println!("grid (surge x heave x pitch)    method   worst error / range (Fx, Fz, My)");
    let mut worst = [[0.0; 2]; 2];
    for (r, t) in [(0, &t1), (1, &t2)] {
        for (m, method) in [(0, Interpolation::Linear), (1, Interpolation::Cubic)] {
            let (w, per) = accuracy(&sys, t, method);
            worst[r][m] = w;
            println!(
                "{:>2} m x {:.3} m x {:.2} deg   {method:?}   {:.2e} ({:.2e}, {:.2e}, {:.2e})",
                2.0 / (r + 1) as f64,
                0.5 / (r + 1) as f64,
                1.0 / (r + 1) as f64,
                w,
                per[0],
                per[2],
                per[4]
            );
        }
    }
    let order_lin = (worst[0][0] / worst[1][0]).log2();
    let order_cub = (worst[0][1] / worst[1][1]).log2();
    println!("observed order: linear {order_lin:.2}, cubic {order_cub:.2}");
    // measured: 2 m / 0.5 m / 1 deg grid: linear 1.6e-3, cubic 1.1e-4 of the range; halving the
    // spacing gives orders ~2 (linear) and ~3 (cubic)
    assert!(worst[0][0] < 5e-3 && worst[0][1] < 5e-4, "{worst:?}");
    assert!(
        order_lin > 1.7 && order_cub > 2.5,
        "{order_lin} {order_cub}"
    );
    // outside the table: an error, not an extrapolation
    assert!(t1.loads(41.0, 0.0, 0.0, Interpolation::Linear).is_err());
}
