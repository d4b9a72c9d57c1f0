//! Real Jordan/modal forms, stabilisation, pruning and passivity enforcement.

use faer::Mat;
use fwt_ident::modal::{
    PostOptions, PruneRule, UnstableRule, modal_form, postprocess, real_jordan,
};
use fwt_ident::passivity::{EnforceOptions, check_passivity, enforce_passivity, log_grid};
use fwt_ident::{FrequencyResponse, StateSpace};
use num_complex::Complex64 as C64;

/// Block-diagonal model of damped velocity-driven oscillators: mode k has natural frequency
/// wn[k], damping ratio z[k] and maps input column k%m to all outputs with gains g.
fn oscillators(wn: &[f64], z: &[f64], gains: &[Vec<f64>], m: usize) -> StateSpace {
    let n = 2 * wn.len();
    let l = gains[0].len();
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, m);
    let mut c = Mat::<f64>::zeros(l, n);
    for k in 0..wn.len() {
        let o = 2 * k;
        a[(o, o + 1)] = 1.0;
        a[(o + 1, o)] = -wn[k] * wn[k];
        a[(o + 1, o + 1)] = -2.0 * z[k] * wn[k];
        b[(o + 1, k % m)] = 1.0;
        for i in 0..l {
            c[(i, o + 1)] = gains[k][i];
        }
    }
    StateSpace::strictly_proper(a, b, c).unwrap()
}

fn max_rel_diff(x: &StateSpace, y: &StateSpace, omega: &[f64]) -> f64 {
    let mut num = 0.0f64;
    let mut den = 0.0f64;
    for &w in omega {
        let (kx, ky) = (x.freq_response(w), y.freq_response(w));
        for i in 0..kx.nrows() {
            for j in 0..kx.ncols() {
                num = num.max((kx[(i, j)] - ky[(i, j)]).norm());
                den = den.max(kx[(i, j)].norm());
            }
        }
    }
    num / den
}

fn grid() -> Vec<f64> {
    (1..=100).map(|k| 0.05 * k as f64).collect()
}

#[test]
fn real_jordan_and_modal_forms_keep_the_response_and_have_the_thesis_block_structure() {
    let sys = oscillators(
        &[0.5, 1.3, 2.2],
        &[0.1, 0.2, 0.05],
        &[vec![1.0, 0.3], vec![-0.5, 2.0], vec![0.7, 0.7]],
        2,
    );
    let t = Mat::<f64>::from_fn(6, 6, |i, j| {
        if i == j {
            2.0
        } else {
            0.1 * (i as f64 - 2.0 * j as f64).sin()
        }
    });
    let mixed = sys.transformed(&t).unwrap();
    let (rj, modes) = real_jordan(&mixed).unwrap();
    assert!(max_rel_diff(&sys, &rj, &grid()) < 1e-12);
    assert_eq!(modes.len(), 3);
    for md in &modes {
        let o = md.offset;
        assert_eq!(md.size, 2);
        // Eq. 2.10: [[σ, ς], [−ς, σ]] with ς > 0.
        assert_eq!(rj.a[(o, o)], md.pole.re);
        assert_eq!(rj.a[(o, o + 1)], md.pole.im);
        assert_eq!(rj.a[(o + 1, o)], -md.pole.im);
        assert!(md.pole.im > 0.0);
    }
    let zeta: Vec<f64> = modes.iter().map(|m| m.damping_ratio()).collect();
    for (z, expect) in zeta.iter().zip([0.1, 0.2, 0.05]) {
        assert!((z - expect).abs() < 1e-12, "{zeta:?}");
    }
    // The complex modal form reproduces K(iω) = Σ c_k b_k / (iω − p_k).
    let mf = modal_form(&mixed).unwrap();
    for &w in &[0.3, 1.0, 2.5] {
        let k = sys.freq_response(w);
        for i in 0..2 {
            for j in 0..2 {
                let s: C64 = (0..mf.poles.len())
                    .map(|q| mf.c[(i, q)] * mf.b[(q, j)] / (C64::new(0.0, w) - mf.poles[q]))
                    .sum();
                assert!((s - k[(i, j)]).norm() < 1e-12 * k[(i, j)].norm().max(1.0));
            }
        }
    }
}

#[test]
fn unstable_poles_are_reflected_or_removed_and_the_fit_is_restored() {
    let truth = oscillators(&[0.6, 1.5], &[0.15, 0.1], &[vec![1.0], vec![0.8]], 1);
    let data = FrequencyResponse::from_model(&truth, &grid()).unwrap();
    let w = vec![1.0; data.len()];
    // Flip the sign of the damping of the second mode: an unstable model.
    let mut bad = truth.clone();
    bad.a[(3, 3)] = -bad.a[(3, 3)];
    assert!(!bad.is_stable().unwrap());
    for rule in [UnstableRule::Reflect, UnstableRule::Remove] {
        let post = postprocess(
            &bad,
            &data,
            &w,
            &PostOptions {
                unstable: rule,
                ..PostOptions::default()
            },
        )
        .unwrap();
        assert!(post.model.is_stable().unwrap());
        assert_eq!(post.unstable_poles.len(), 1);
        let err = max_rel_diff(&truth, &post.model, &grid());
        eprintln!(
            "{rule:?}: states {}, max response error {err:.2e}",
            post.model.n_states()
        );
        match rule {
            // Reflection gives back exactly the true pole, and the LS refit the true residues.
            UnstableRule::Reflect => assert!(err < 1e-9, "{err}"),
            // Removing a resonance leaves a model that cannot reproduce it.
            UnstableRule::Remove => assert_eq!(post.model.n_states(), 2),
        }
    }
}

#[test]
fn pruning_removes_only_lightly_damped_modes_above_the_protected_frequency() {
    let sys = oscillators(
        &[0.5, 1.1, 2.8],
        &[0.2, 0.02, 0.01],
        &[vec![1.0], vec![0.2], vec![0.05]],
        1,
    );
    let data = FrequencyResponse::from_model(&sys, &grid()).unwrap();
    let w = vec![1.0; data.len()];
    let thesis = postprocess(
        &sys,
        &data,
        &w,
        &PostOptions {
            prune: Some(PruneRule {
                min_damping_ratio: 0.05,
                min_frequency: 0.0,
                floor_damping_ratio: 0.0,
            }),
            ..PostOptions::default()
        },
    )
    .unwrap();
    assert_eq!(thesis.pruned_poles.len(), 2);
    let protected = postprocess(
        &sys,
        &data,
        &w,
        &PostOptions {
            prune: Some(PruneRule {
                min_damping_ratio: 0.05,
                min_frequency: 2.5,
                floor_damping_ratio: 0.0,
            }),
            ..PostOptions::default()
        },
    )
    .unwrap();
    assert_eq!(protected.pruned_poles.len(), 1);
    assert!((protected.pruned_poles[0].norm() - 2.8).abs() < 1e-9);
}

#[test]
fn passivity_violation_is_detected_and_removed_by_a_small_correction() {
    // Two positive-real modes on the diagonal, plus a weak mode with a negative residue in the
    // (1,1) entry at 3 rad/s: Re K11 < 0 near 3 rad/s.
    let good = oscillators(
        &[0.8, 1.6],
        &[0.3, 0.25],
        &[vec![1.0, 0.0], vec![0.0, 1.0]],
        2,
    );
    let mut bad = good.clone();
    let n = bad.n_states();
    let (wn, z, eps) = (3.0f64, 0.1f64, -0.08f64);
    let mut a = Mat::<f64>::zeros(n + 2, n + 2);
    let mut b = Mat::<f64>::zeros(n + 2, 2);
    let mut c = Mat::<f64>::zeros(2, n + 2);
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] = bad.a[(i, j)];
        }
        for j in 0..2 {
            b[(i, j)] = bad.b[(i, j)];
            c[(j, i)] = bad.c[(j, i)];
        }
    }
    a[(n, n + 1)] = 1.0;
    a[(n + 1, n)] = -wn * wn;
    a[(n + 1, n + 1)] = -2.0 * z * wn;
    b[(n + 1, 0)] = 1.0;
    c[(0, n + 1)] = eps;
    bad = StateSpace::strictly_proper(a, b, c).unwrap();
    let check_grid = log_grid(0.01, 100.0, 800);
    assert!(
        check_passivity(&good, &check_grid, None, 1e-9)
            .unwrap()
            .passive
    );
    let r = check_passivity(&bad, &check_grid, None, 1e-9).unwrap();
    assert!(!r.passive);
    assert!(
        (r.worst_omega - 3.0).abs() < 0.3,
        "worst at {}",
        r.worst_omega
    );
    let data = FrequencyResponse::from_model(&bad, &grid()).unwrap();
    let w = vec![1.0; data.len()];
    let opts = EnforceOptions {
        grid: check_grid.clone(),
        congruence: None,
        margin: 1e-6,
        tol: 1e-9,
        max_iterations: 20,
    };
    let e = enforce_passivity(&bad, &data, &w, &opts).unwrap();
    eprintln!(
        "worst λ before {:.3e} at {:.2} rad/s, after {:.3e}; {} iterations; response change {:.2e}",
        e.before.worst_relative(),
        e.before.worst_omega,
        e.after.worst_relative(),
        e.iterations,
        e.relative_change
    );
    assert!(e.after.passive);
    assert!(e.model.is_stable().unwrap());
    // The correction is of the size of the violating mode, not a rewrite of the model.
    assert!(e.relative_change < 0.1, "{}", e.relative_change);
}

#[test]
fn refinement_recovers_true_poles_from_a_perturbed_start() {
    use fwt_ident::refine::{refine, refine_joint};
    let truth = oscillators(
        &[0.5, 1.2, 2.1],
        &[0.2, 0.1, 0.15],
        &[vec![1.0, 0.4], vec![-0.3, 1.0], vec![0.6, 0.6]],
        2,
    );
    let data = FrequencyResponse::from_model(&truth, &grid()).unwrap();
    let w = vec![1.0; data.len()];
    let (rj, modes) = real_jordan(&truth).unwrap();
    // Move every pole by 3 % and refit B, C for the wrong poles.
    let mut start = rj.clone();
    for md in &modes {
        let o = md.offset;
        start.a[(o, o)] *= 1.03;
        start.a[(o + 1, o + 1)] *= 1.03;
        start.a[(o, o + 1)] *= 0.97;
        start.a[(o + 1, o)] *= 0.97;
    }
    let (start, start_modes) = real_jordan(&start).unwrap();
    let start = fwt_ident::lsfit::refit_bc(&start, &data, &w, false, 2).unwrap();
    let err0 = max_rel_diff(&truth, &start, &grid());
    for (name, r) in [
        (
            "coordinate descent",
            refine(&start, &start_modes, &data, &w, false, 200).unwrap(),
        ),
        (
            "joint LM",
            refine_joint(&start, &start_modes, &data, &w, 50).unwrap(),
        ),
    ] {
        let err = max_rel_diff(&truth, &r.model, &grid());
        let pole_err = modes
            .iter()
            .map(|t| {
                r.modes
                    .iter()
                    .map(|m| (m.pole - t.pole).norm() / t.pole.norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: response error {err0:.2e} -> {err:.2e}, pole error {pole_err:.2e}, cost {:.2e} -> {:.2e}",
            r.cost_history[0],
            r.cost_history.last().unwrap()
        );
        // Monotone up to round-off of the initial cost (each step is an exact LS solve or an accepted LM step).
        let c0 = r.cost_history[0];
        assert!(
            r.cost_history
                .windows(2)
                .all(|c| c[1] <= c[0] * (1.0 + 1e-9) + 1e-14 * c0),
            "{name}: cost increased"
        );
        assert!(err < 0.1 * err0, "{name}: {err0} -> {err}");
        assert!(pole_err < 3e-3, "{name}: pole error {pole_err}");
    }
}

/// s/(s² + s + 1) (Re ≥ 0, zero at DC) plus −0.1·0.01/(s + 0.01): passive on every grid from
/// 0.2 rad/s up, non-passive below about 0.05 rad/s with K(0) = −0.1 (issue 19: the DC end).
fn non_passive_only_near_dc() -> StateSpace {
    let mut a = Mat::<f64>::zeros(3, 3);
    a[(0, 1)] = 1.0;
    a[(1, 0)] = -1.0;
    a[(1, 1)] = -1.0;
    a[(2, 2)] = -0.01;
    let mut b = Mat::<f64>::zeros(3, 1);
    b[(1, 0)] = 1.0;
    b[(2, 0)] = 1.0;
    let mut c = Mat::<f64>::zeros(1, 3);
    c[(0, 1)] = 1.0;
    c[(0, 2)] = -0.001;
    StateSpace::strictly_proper(a, b, c).unwrap()
}

#[test]
fn passivity_is_checked_and_enforced_at_dc() {
    let model = non_passive_only_near_dc();
    let grid = log_grid(0.2, 100.0, 400);
    let r = check_passivity(&model, &grid, None, 1e-9).unwrap();
    // the DC end is part of every check, whatever the grid
    assert_eq!(r.omega.len(), grid.len() + 1);
    assert_eq!(r.omega[0], 0.0);
    assert!(!r.passive);
    assert_eq!(r.worst_omega, 0.0);
    assert!(
        (r.min_eigenvalue[0] + 0.1).abs() < 1e-12,
        "{}",
        r.min_eigenvalue[0]
    );
    // on the grid alone (DC excluded) the model would pass
    assert!(r.min_eigenvalue[1..].iter().all(|&l| l > 0.0));
    let data = FrequencyResponse::from_model(&model, &log_grid(0.2, 10.0, 100)).unwrap();
    let w = vec![1.0; data.len()];
    let opts = EnforceOptions {
        grid: log_grid(1e-4, 100.0, 800),
        congruence: None,
        margin: 1e-6,
        tol: 1e-9,
        max_iterations: 20,
    };
    let e = enforce_passivity(&model, &data, &w, &opts).unwrap();
    assert!(
        !e.before.passive && e.after.passive,
        "{:?}",
        e.after.worst_relative()
    );
    let k0 = e.model.rational_response(0.0)[(0, 0)].re;
    assert!(k0 >= 0.0, "K(0) = {k0} after enforcement");
    // independent dense check from DC up
    let fine = check_passivity(&e.model, &log_grid(1e-5, 1000.0, 4000), None, 1e-9).unwrap();
    assert!(
        fine.passive,
        "worst {:.3e} at {}",
        fine.worst_relative(),
        fine.worst_omega
    );
}

#[test]
fn a_nan_in_the_model_or_grid_is_an_error() {
    let mut model = non_passive_only_near_dc();
    assert!(check_passivity(&model, &[f64::NAN], None, 1e-9).is_err());
    assert!(check_passivity(&model, &[-1.0], None, 1e-9).is_err());
    model.c[(0, 1)] = f64::NAN;
    let e = check_passivity(&model, &[1.0], None, 1e-9).unwrap_err();
    assert!(e.to_string().contains("non-finite"), "{e}");
    // a pole at the origin: K(0) is not finite, reported instead of a NaN ordering
    let mut integ = non_passive_only_near_dc();
    integ.a[(2, 2)] = 0.0;
    assert!(check_passivity(&integ, &[1.0], None, 1e-9).is_err());
}
