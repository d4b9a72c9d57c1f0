//! 6×6 radiation-like identification, 100 frequencies, 18 states (issue target: <= 0.5 s).

use faer::Mat;
use fwt_ident::modal::{PostOptions, postprocess};
use fwt_ident::refine::refine;
use fwt_ident::{FrequencyResponse, N4sidOptions, StateSpace, n4sid};

fn main() {
    divan::main();
}

/// A stable 6×6 system of order 18 (9 modes, 0.3–3 rad/s, damping 0.1–0.4), sampled at
/// 0.05..5 rad/s.
fn data() -> FrequencyResponse {
    let n = 18;
    let mut a = Mat::<f64>::zeros(n, n);
    for k in 0..9 {
        let w = 0.3 * 10f64.powf(k as f64 / 8.0);
        let z = 0.1 + 0.3 * ((k * 37 % 9) as f64 / 8.0);
        let o = 2 * k;
        a[(o, o)] = -z * w;
        a[(o, o + 1)] = w * (1.0 - z * z).sqrt();
        a[(o + 1, o)] = -a[(o, o + 1)];
        a[(o + 1, o + 1)] = -z * w;
    }
    let b = Mat::<f64>::from_fn(n, 6, |i, j| ((i * 7 + j * 3) as f64).sin());
    let c = Mat::<f64>::from_fn(6, n, |i, j| ((i * 5 + j * 11) as f64).cos());
    let sys = StateSpace::strictly_proper(a, b, c).unwrap();
    let omega: Vec<f64> = (1..=100).map(|k| 0.05 * k as f64).collect();
    FrequencyResponse::from_model(&sys, &omega).unwrap()
}

#[divan::bench(sample_count = 10)]
fn n4sid_6x6_100freq_18states(bencher: divan::Bencher) {
    let d = data();
    bencher.bench(|| n4sid(&d, &N4sidOptions::with_order(18)).unwrap());
}

#[divan::bench(sample_count = 10)]
fn n4sid_and_postprocess(bencher: divan::Bencher) {
    let d = data();
    let w = vec![1.0; d.len()];
    bencher.bench(|| {
        let id = n4sid(&d, &N4sidOptions::with_order(18)).unwrap();
        postprocess(&id.model, &d, &w, &PostOptions::default()).unwrap()
    });
}

#[divan::bench(sample_count = 5)]
fn n4sid_postprocess_refine50(bencher: divan::Bencher) {
    let d = data();
    let w = vec![1.0; d.len()];
    bencher.bench(|| {
        let id = n4sid(&d, &N4sidOptions::with_order(18)).unwrap();
        let p = postprocess(&id.model, &d, &w, &PostOptions::default()).unwrap();
        refine(&p.model, &p.modes, &d, &w, false, 50).unwrap()
    });
}
