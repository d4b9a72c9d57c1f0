//! N4SID on noise-free and noisy samples of random stable MIMO systems with known poles.

use faer::Mat;
use fwt_ident::modal::{PostOptions, PruneRule, postprocess};
use fwt_ident::{FrequencyResponse, N4sidOptions, StateSpace, n4sid};
use num_complex::Complex64 as C64;
use rand::{Rng, SeedableRng, rngs::StdRng};
use rand_distr::{Distribution, StandardNormal};

/// A random stable system of order n with l = m = `io`: complex pairs with natural frequencies
/// spread (not clustered: consecutive ratios >= 1.12) over 0.15–3.5 rad/s and damping ratios
/// 0.05–0.4 (at least 0.06/ω so the 0.05 rad/s grid resolves each peak), plus one real pole when n is odd; B, C standard normal.
fn random_system(n: usize, io: usize, rng: &mut StdRng) -> (StateSpace, Vec<C64>) {
    let npairs = n / 2;
    let mut wn: Vec<f64> = Vec::new();
    while wn.len() < npairs {
        let w = 0.15 * (3.5f64 / 0.15).powf(rng.random::<f64>());
        if wn.iter().all(|&x| (w / x).max(x / w) >= 1.12) {
            wn.push(w);
        }
    }
    let mut a = Mat::<f64>::zeros(n, n);
    let mut poles = Vec::new();
    for (k, &w) in wn.iter().enumerate() {
        // Every resonance is resolved by the 0.05 rad/s grid: half-power bandwidth 2ζω >= 0.12 rad/s.
        let z = (0.05 + 0.35 * rng.random::<f64>()).max(0.06 / w);
        let (s, q) = (-z * w, w * (1.0 - z * z).sqrt());
        let o = 2 * k;
        a[(o, o)] = s;
        a[(o, o + 1)] = q;
        a[(o + 1, o)] = -q;
        a[(o + 1, o + 1)] = s;
        poles.push(C64::new(s, q));
        poles.push(C64::new(s, -q));
    }
    if n % 2 == 1 {
        let p = -(0.2 + 2.0 * rng.random::<f64>());
        a[(n - 1, n - 1)] = p;
        poles.push(C64::new(p, 0.0));
    }
    // A random similarity so that A is not already block diagonal.
    let t = Mat::<f64>::from_fn(n, n, |i, j| {
        let r: f64 = StandardNormal.sample(rng);
        if i == j { 1.0 + 0.3 * r } else { 0.3 * r }
    });
    let b = Mat::<f64>::from_fn(n, io, |_, _| StandardNormal.sample(rng));
    let c = Mat::<f64>::from_fn(io, n, |_, _| StandardNormal.sample(rng));
    let sys = StateSpace::strictly_proper(a, b, c).unwrap();
    (sys.transformed(&t).unwrap(), poles)
}

fn grid() -> Vec<f64> {
    (1..=100).map(|k| 0.05 * k as f64).collect()
}

/// Largest relative distance from each true pole to the nearest identified pole.
fn pole_error(truth: &[C64], est: &[C64]) -> f64 {
    truth.iter().map(|p| est.iter().map(|e| (e - p).norm()).fold(f64::INFINITY, f64::min) / p.norm()).fold(0.0, f64::max)
}

/// max |K̂ − K| / max |K| over all frequencies and entries.
fn response_error(truth: &FrequencyResponse, model: &StateSpace) -> f64 {
    let mut num = 0.0f64;
    let mut den = 0.0f64;
    for (w, k) in truth.omega.iter().zip(&truth.k) {
        let f = model.freq_response(*w);
        for i in 0..k.nrows() {
            for j in 0..k.ncols() {
                num = num.max((f[(i, j)] - k[(i, j)]).norm());
                den = den.max(k[(i, j)].norm());
            }
        }
    }
    num / den
}

#[test]
fn noise_free_random_systems_are_recovered_exactly() {
    let mut rng = StdRng::seed_from_u64(20261214);
    let mut worst_pole = 0.0f64;
    let mut worst_resp = 0.0f64;
    for io in [3usize, 6] {
        for n in 2..=20 {
            let (sys, poles) = random_system(n, io, &mut rng);
            let data = FrequencyResponse::from_model(&sys, &grid()).unwrap();
            let id = n4sid(&data, &N4sidOptions::with_order(n)).unwrap();
            let pe = pole_error(&poles, &id.model.poles().unwrap());
            let re = response_error(&data, &id.model);
            eprintln!("io {io} n {n:2}: pole error {pe:.2e}, response error {re:.2e}");
            assert!(pe < 1e-6, "io {io}, n {n}: pole error {pe:e}");
            assert!(re < 1e-8, "io {io}, n {n}: response error {re:e}");
            worst_pole = worst_pole.max(pe);
            worst_resp = worst_resp.max(re);
        }
    }
    eprintln!("worst pole error {worst_pole:.2e}, worst response error {worst_resp:.2e}");
}

#[test]
fn one_percent_noise_gives_errors_of_the_order_of_the_noise() {
    let mut rng = StdRng::seed_from_u64(7);
    for io in [3usize, 6] {
        for n in [4usize, 10, 16, 20] {
            let (sys, poles) = random_system(n, io, &mut rng);
            let clean = FrequencyResponse::from_model(&sys, &grid()).unwrap();
            // Complex Gaussian noise of 1 % of each sample's magnitude.
            let noisy: Vec<Mat<C64>> = clean
                .k
                .iter()
                .map(|k| {
                    Mat::from_fn(io, io, |i, j| {
                        let (a, b): (f64, f64) = (StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng));
                        k[(i, j)] * (1.0 + 0.01 * C64::new(a, b) / 2f64.sqrt())
                    })
                })
                .collect();
            let data = FrequencyResponse::new(clean.omega.clone(), noisy).unwrap();
            let id = n4sid(&data, &N4sidOptions::with_order(n)).unwrap();
            let raw_re = response_error(&clean, &id.model);
            let post = postprocess(&id.model, &data, &vec![1.0; data.len()], &PostOptions { prune: Some(PruneRule { min_damping_ratio: 0.02, min_frequency: 0.0 }), ..PostOptions::default() }).unwrap();
            let pe = pole_error(&poles, &post.model.poles().unwrap());
            let re = response_error(&clean, &post.model);
            eprintln!("unstable poles {:?}, pruned {:?}, raw response error {raw_re:.2e}", post.unstable_poles, post.pruned_poles);
            eprintln!("1% noise, io {io} n {n:2}: pole error {pe:.2e}, response error vs clean {re:.2e}");
            // Up to order 16 the fit averages the noise out: the error against the clean response
            // stays of the order of the noise level. At order 20 (10 resonances in 0.15-3.5 rad/s)
            // the smallest singular values reach the noise floor and a low-frequency mode can be
            // lost; that case is reported, not asserted (see docs/ident.md).
            if n <= 16 {
                assert!(re < 0.03, "io {io}, n {n}: response error {re:e}");
                assert!(pe < 0.03, "io {io}, n {n}: pole error {pe:e}");
            }
            assert!(post.model.is_stable().unwrap());
        }
    }
}
