//! The stale Newton matrix of a turning rotor carried along with it in multi-blade coordinates
//! (`integrator.rotate_stale_matrix`, docs/architecture.md "The Newton matrix of a turning
//! rotor"): `J(psi + d) ~ S(d) J(psi) S(d)^T`, `S` the blade mixing of `fwt_coordinator::mbc`.

use fwt_coordinator::mbc::blade_mixing;
use fwt_integration_tests::{case_path, channel, have_reference, run_case};
use fwt_sim::case::Case;
use fwt_sim::runner::MemorySink;

/// The largest difference of channel `name` between two runs, as a fraction of its range in
/// the first.
fn largest_difference(a: &MemorySink, b: &MemorySink, name: &str) -> f64 {
    let (x, y) = (channel(a, name), channel(b, name));
    let range =
        x.iter().cloned().fold(f64::MIN, f64::max) - x.iter().cloned().fold(f64::MAX, f64::min);
    x.iter()
        .zip(&y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
        / range
}

/// The case's scaled Newton matrix (chain rule) at t = 0 with blade 1 at `azimuth_deg`, and
/// the blade triplets.
fn newton_matrix(azimuth_deg: f64) -> (faer::Mat<f64>, Vec<[usize; 3]>) {
    let case = Case::load(
        &case_path("nrel5mw_itibarge/full_14mps_steady.toml"),
        &[format!("rotor.initial_azimuth=\"{azimuth_deg} deg\"")],
    )
    .unwrap();
    let mut co = fwt_sim::runner::build(&case).unwrap();
    let (chain, _) = co.newton_matrix_check().unwrap();
    (chain, co.blade_triplets().to_vec())
}

#[test]
fn the_rotated_matrix_explains_the_change_of_the_newton_matrix_with_azimuth() {
    if have_reference("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    let d = 20f64.to_radians();
    let (j0, triplets) = newton_matrix(0.0);
    let (j1, _) = newton_matrix(20.0);
    let n = j0.nrows();
    // the flexible rotor's coordinates and the aerodynamic states of the three blades
    assert!(triplets.len() > 100, "{} triplets", triplets.len());
    // S J0 S^T: mix the rows, then the columns, of every triplet
    let s = blade_mixing(d);
    let mut rotated = j0.clone();
    for pass in 0..2 {
        let src = rotated.clone();
        for t in &triplets {
            for other in 0..n {
                for b in 0..3 {
                    let v: f64 = (0..3)
                        .map(|c| {
                            s[b][c]
                                * if pass == 0 {
                                    src[(t[c], other)]
                                } else {
                                    src[(other, t[c])]
                                }
                        })
                        .sum();
                    if pass == 0 {
                        rotated[(t[b], other)] = v;
                    } else {
                        rotated[(other, t[b])] = v;
                    }
                }
            }
        }
    }
    let frobenius = |m: faer::Mat<f64>| m.norm_l2();
    let change = frobenius(&j1 - &j0);
    let left = frobenius(&j1 - &rotated);
    println!(
        "|J(20 deg) - J(0)| = {change:.4e}, |J(20 deg) - S J(0) S^T| = {left:.4e}: {:.3} of the change left",
        left / change
    );
    // measured 0.017: the rotation carries 98 % of the change (what it leaves: gravity, shaft
    // tilt and the couplings at twice the rotor's azimuth, which a 3-blade rotation cannot map)
    assert!(left < 0.05 * change);
}

#[test]
fn the_flexible_turbine_refreshes_its_newton_matrix_far_less_with_the_same_result() {
    if have_reference("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    let run = |rotate: bool| {
        run_case(
            "nrel5mw_itibarge/full_14mps_steady.toml",
            &[
                "simulation.duration=10",
                &format!("integrator.rotate_stale_matrix={rotate}"),
            ],
        )
    };
    let (fixed, fixed_summary) = run(false);
    let (rotated, rotated_summary) = run(true);
    let (a, b) = (
        fixed_summary.stats.jacobians,
        rotated_summary.stats.jacobians,
    );
    println!(
        "10 s: {a} Newton matrices without the rotation, {b} with it; iterations {} / {}",
        fixed_summary.stats.newton_iterations, rotated_summary.stats.newton_iterations
    );
    // measured 129 and 13
    assert!(b * 5 < a, "{b} against {a}");
    // both meet the same Newton tolerance: the channels agree to a small part of their range
    // (NacYaw moves by thousandths of a degree, 1e-4 of its 0.01 rad scale: the tolerance
    // leaves it 2e-3 of its range)
    for (name, bound) in [
        ("PtfmPitch", 1e-4),
        ("RotSpeed", 1e-4),
        ("GenPwr", 1e-4),
        ("OoPDefl1", 1e-3),
        ("TTDspFA", 1e-3),
        ("RootMyc1", 1e-3),
        ("NacYaw", 1e-2),
    ] {
        let worst = largest_difference(&fixed, &rotated, name);
        println!("{name}: max difference {worst:.2e} of the range");
        // measured 1.6e-5 (PtfmPitch, RotSpeed), 8.9e-6 (GenPwr), 1.3e-4 (OoPDefl1), 5.0e-5
        // (TTDspFA), 2.3e-4 (RootMyc1), 2.1e-3 (NacYaw)
        assert!(worst < bound, "{name}: {worst:e}");
    }
}

/// `integrator.single_precision_factors` (docs/architecture.md "Single-precision factors"): the
/// dense Newton matrix in `f32` changes the cost, not the converged steps.
#[test]
fn single_precision_factors_leave_the_iterations_and_the_result() {
    if have_reference("openfast/deck/DISCON.IN").is_none() {
        return;
    }
    let run = |single: bool| {
        run_case(
            "nrel5mw_itibarge/full_14mps_steady.toml",
            &[
                "simulation.duration=5",
                &format!("integrator.single_precision_factors={single}"),
            ],
        )
    };
    let (double, double_summary) = run(false);
    let (single, single_summary) = run(true);
    let (a, b) = (
        double_summary.stats.newton_iterations,
        single_summary.stats.newton_iterations,
    );
    println!("5 s: {a} Newton iterations with f64 factors, {b} with f32");
    // measured 1335 / 1337 (and 11 650 / 11 642 on 60 s at 8 m/s)
    assert!((a as f64 - b as f64).abs() <= 0.01 * a as f64, "{a} / {b}");
    for name in [
        "PtfmPitch",
        "RotSpeed",
        "GenPwr",
        "OoPDefl1",
        "TTDspFA",
        "RootMyc1",
    ] {
        let worst = largest_difference(&double, &single, name);
        println!("{name}: max difference {worst:.2e} of the range");
        // measured 1e-11 to 2.0e-5 (RootMyc1) on 5 s, 2.5e-5 on 60 s at 8 m/s: the Newton
        // tolerance's level
        assert!(worst < 1e-4, "{name}: {worst:e}");
    }
}
