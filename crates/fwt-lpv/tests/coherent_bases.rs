//! Basis correction on synthetic families whose balanced bases are deliberately scrambled by
//! random signed permutations: interpolating the raw bases is wrong, after the correction the
//! interpolated model matches the true model between the nodes.

use faer::Mat;
use fwt_ident::StateSpace;
use fwt_lpv::balance::balanced_realisation;
use fwt_lpv::coherence::{
    SignedPermutation, correct_bases, mac_outliers, pseudo_similarity, round_to_signed_permutation,
};
use fwt_lpv::grid::{Grid, Interpolator, OutOfGrid};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

/// Two damped modes whose frequencies, damping and residues vary smoothly with the scheduling
/// parameters, like the radiation models of a rotating section (thesis Fig. 4.12).
fn true_model(p: &[f64]) -> StateSpace {
    let (x, y) = (p[0], p.get(1).copied().unwrap_or(0.0));
    let (w1, z1) = (2.0 + 0.3 * x + 0.1 * y, 0.3 + 0.05 * x * x);
    let (w2, z2) = (7.0 - 0.5 * x + 0.3 * y * y, 0.2 + 0.04 * y);
    let mut a = Mat::<f64>::zeros(4, 4);
    for (k, (w, z)) in [(w1, z1), (w2, z2)].into_iter().enumerate() {
        let (s, d) = (2 * k, (1.0f64 - z * z).sqrt() * w);
        a[(s, s)] = -z * w;
        a[(s + 1, s + 1)] = -z * w;
        a[(s, s + 1)] = d;
        a[(s + 1, s)] = -d;
    }
    let b = Mat::from_fn(4, 1, |i, _| [1.0 + 0.2 * x, 0.3, 0.6 - 0.1 * y, -0.4][i]);
    let c = Mat::from_fn(1, 4, |_, j| [0.8, -0.5 + 0.1 * x, 0.2, 0.9 + 0.05 * y][j]);
    StateSpace::strictly_proper(a, b, c).unwrap()
}

fn random_signed_permutation(rng: &mut StdRng, n: usize) -> SignedPermutation {
    let mut column: Vec<usize> = (0..n).collect();
    column.shuffle(rng);
    let sign = (0..n)
        .map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 })
        .collect();
    SignedPermutation { column, sign }
}

fn blend(it: &Interpolator, models: &[StateSpace], p: &[f64]) -> StateSpace {
    let w = it.weights(p).unwrap();
    let mut m = models[0].clone();
    m.a = Mat::zeros(4, 4);
    m.b = Mat::zeros(4, 1);
    m.c = Mat::zeros(1, 4);
    for (node, wk) in w {
        m.a = &m.a + &models[node].a * wk;
        m.b = &m.b + &models[node].b * wk;
        m.c = &m.c + &models[node].c * wk;
    }
    m
}

/// Relative frequency-response error of `m` against `truth` over 0.1-15 rad/s.
fn response_error(m: &StateSpace, truth: &StateSpace) -> f64 {
    let omegas: Vec<f64> = (1..=150).map(|k| 0.1 * k as f64).collect();
    let (mut num, mut den) = (0.0, 0.0);
    for &w in &omegas {
        let (a, b) = (m.freq_response(w)[(0, 0)], truth.freq_response(w)[(0, 0)]);
        num += (a - b).norm_sqr();
        den += b.norm_sqr();
    }
    (num / den).sqrt()
}

fn family(grid: &Grid, seed: u64) -> (Vec<StateSpace>, Vec<StateSpace>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let balanced: Vec<StateSpace> = (0..grid.len())
        .map(|i| {
            balanced_realisation(&true_model(&grid.node(i)))
                .unwrap()
                .model
        })
        .collect();
    let scrambled = balanced
        .iter()
        .map(|m| random_signed_permutation(&mut rng, 4).apply(m))
        .collect();
    (balanced, scrambled)
}

#[test]
fn pseudo_similarity_recovers_an_exact_signed_permutation() {
    let m = balanced_realisation(&true_model(&[0.3])).unwrap().model;
    let mut rng = StdRng::seed_from_u64(7);
    let p = random_signed_permutation(&mut rng, 4);
    // m_j = P^T-basis version of m: A_j = Pᵀ A P, so T = P maps it back (A_j = T⁻¹ A T).
    let mj = SignedPermutation {
        column: (0..4)
            .map(|i| p.column.iter().position(|&c| c == i).unwrap())
            .collect(),
        sign: (0..4)
            .map(|i| p.sign[p.column.iter().position(|&c| c == i).unwrap()])
            .collect(),
    }
    .apply(&m);
    let t = pseudo_similarity(&m, &mj).unwrap();
    let r = round_to_signed_permutation(&t, 0.5);
    assert!(!r.ambiguous);
    assert!(r.distance < 1e-8, "distance {}", r.distance);
    let back = r.permutation.apply(&mj);
    assert!((&back.a - &m.a).norm_l2() < 1e-9 * m.a.norm_l2());
    assert!((&back.c - &m.c).norm_l2() < 1e-9 * m.c.norm_l2());
}

#[test]
fn ambiguous_rounding_is_reported() {
    let t = Mat::from_fn(2, 2, |i, j| [[0.72, 0.69], [-0.69, 0.72]][i][j]);
    let r = round_to_signed_permutation(&t, 0.5);
    assert!(r.ambiguous && r.worst_ratio > 0.9);
    let clear = Mat::from_fn(2, 2, |i, j| [[0.02, -0.99], [1.01, 0.05]][i][j]);
    let r = round_to_signed_permutation(&clear, 0.5);
    assert!(!r.ambiguous);
    assert_eq!(r.permutation.column, vec![1, 0]);
    assert_eq!(r.permutation.sign, vec![-1.0, 1.0]);
}

#[test]
fn corrected_bases_interpolate_correctly_in_1d_raw_bases_do_not() {
    let grid = Grid::new(vec![Grid::linspace(-1.0, 1.0, 21)]).unwrap();
    let (_, scrambled) = family(&grid, 42);
    let (corrected, report) = correct_bases(&grid, &scrambled, 10, 0.5).unwrap();
    assert!(report.iter().all(|s| !s.rounding.ambiguous));
    let it = Interpolator::new(grid.clone(), OutOfGrid::Error);
    let (mut worst_corrected, mut worst_raw): (f64, f64) = (0.0, 0.0);
    for i in 0..20 {
        let mid = 0.5 * (grid.axes()[0][i] + grid.axes()[0][i + 1]);
        let truth = true_model(&[mid]);
        worst_corrected =
            worst_corrected.max(response_error(&blend(&it, &corrected, &[mid]), &truth));
        worst_raw = worst_raw.max(response_error(&blend(&it, &scrambled, &[mid]), &truth));
    }
    assert!(worst_corrected < 0.01, "corrected error {worst_corrected}");
    assert!(worst_raw > 0.3, "raw error {worst_raw}");
}

#[test]
fn corrected_bases_interpolate_correctly_in_2d() {
    let grid = Grid::new(vec![
        Grid::linspace(-1.0, 1.0, 9),
        Grid::linspace(-1.0, 1.0, 7),
    ])
    .unwrap();
    let (_, scrambled) = family(&grid, 3);
    let reference = grid.nearest(&[0.0, 0.0]);
    let (corrected, _) = correct_bases(&grid, &scrambled, reference, 0.5).unwrap();
    let it = Interpolator::new(grid, OutOfGrid::Error);
    let mut rng = StdRng::seed_from_u64(11);
    for _ in 0..20 {
        let p = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let e = response_error(&blend(&it, &corrected, &p), &true_model(&p));
        assert!(e < 0.02, "error {e} at {p:?}");
    }
}

#[test]
fn mac_flags_a_node_with_a_different_modal_structure() {
    let grid = Grid::new(vec![Grid::linspace(-1.0, 1.0, 11)]).unwrap();
    let (balanced, _) = family(&grid, 5);
    let (mut corrected, _) = correct_bases(&grid, &balanced, 5, 0.5).unwrap();
    // Node 0 replaced by a model whose modes are mixed: a rotation of the state basis.
    let r = Mat::from_fn(4, 4, |i, j| {
        let t = 0.7f64;
        match (i, j) {
            (0, 0) | (2, 2) => t.cos(),
            (0, 2) => -t.sin(),
            (2, 0) => t.sin(),
            (1, 1) | (3, 3) => 1.0,
            _ => 0.0,
        }
    });
    corrected[0] = corrected[0].transformed(&r).unwrap();
    let outliers = mac_outliers(&corrected, 5, 0.8).unwrap();
    assert_eq!(outliers, vec![0]);
}
