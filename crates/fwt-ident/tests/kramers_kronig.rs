//! Kramers–Kronig added mass from the damping (`hydro_data::kramers_kronig_added_mass`,
//! `radiation_response_from_damping`) against causal systems whose A(ω) − A∞ is known in closed
//! form: for a stable strictly proper K(s), B(ω) = Re K(iω) and A(ω) − A∞ = Im K(iω) / ω.

use faer::Mat;
use fwt_ident::StateSpace;
use fwt_ident::hydro_data::{kramers_kronig_added_mass, radiation_response_from_damping};

/// Radiation-like MIMO kernel: a sum of modes b_k b_kᵀ s / (s² + 2ζω s + ω²), so that
/// K(0) = 0 (B(0) = 0, as radiation damping) and K is symmetric. States [x, ẋ] per mode.
fn modal_kernel(modes: &[(f64, f64)], vectors: &[[f64; 2]]) -> StateSpace {
    let n = 2 * modes.len();
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, 2);
    let mut c = Mat::<f64>::zeros(2, n);
    for (k, (&(wn, z), v)) in modes.iter().zip(vectors).enumerate() {
        let o = 2 * k;
        a[(o, o + 1)] = 1.0;
        a[(o + 1, o)] = -wn * wn;
        a[(o + 1, o + 1)] = -2.0 * z * wn;
        for j in 0..2 {
            b[(o + 1, j)] = v[j];
            c[(j, o + 1)] = v[j];
        }
    }
    StateSpace::strictly_proper(a, b, c).unwrap()
}

/// One mode, SISO: A(ω) − A∞ from the sampled damping at and between the samples.
#[test]
fn single_mode_added_mass_is_recovered_from_its_damping() {
    let model = modal_kernel(&[(1.1, 0.2)], &[[2.0e3, 0.0]]);
    let omega: Vec<f64> = (1..=20000).map(|k| 0.0025 * k as f64).collect(); // to 50 rad/s
    let b: Vec<f64> = omega
        .iter()
        .map(|&w| model.freq_response(w)[(0, 0)].re)
        .collect();
    let peak = model.freq_response(1.1)[(0, 0)].norm() / 1.1;
    for &w in &[0.05, 0.3, 0.9, 1.1, 1.23456, 2.5, 6.0] {
        let exact = model.freq_response(w)[(0, 0)].im / w;
        let kk = kramers_kronig_added_mass(&omega, &b, w).unwrap();
        // Truncation above 50 rad/s (B ~ 1/ν²) and the O(h²) interpolation error are far below this.
        assert!(
            (kk - exact).abs() <= 1e-4 * peak,
            "ω = {w}: KK {kk}, exact {exact}"
        );
    }
}

/// Two resonances, 2×2: the whole response K(iω) is rebuilt from Re K alone.
#[test]
fn resonant_mimo_response_is_rebuilt_from_its_real_part() {
    let model = modal_kernel(&[(0.8, 0.15), (1.6, 0.3)], &[[1.0, 0.2], [0.5, -0.8]]);
    let omega: Vec<f64> = (1..=2000).map(|k| 0.01 * k as f64).collect(); // to 20 rad/s
    let damping: Vec<Mat<f64>> = omega
        .iter()
        .map(|&w| {
            let k = model.freq_response(w);
            Mat::from_fn(2, 2, |i, j| k[(i, j)].re)
        })
        .collect();
    let kb = radiation_response_from_damping(&omega, &damping).unwrap();
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for (k, &w) in omega.iter().enumerate().filter(|(_, w)| **w <= 5.0) {
        let exact = model.freq_response(w);
        for i in 0..2 {
            for j in 0..2 {
                worst = worst.max((kb.k[k][(i, j)] - exact[(i, j)]).norm());
                peak = peak.max(exact[(i, j)].norm());
            }
        }
    }
    eprintln!("fine sampling: worst {:.2e} of the peak", worst / peak);
    // Measured 9.5e-4 (the linear interpolation of B at 0.01 rad/s around the resonances).
    assert!(worst <= 2e-3 * peak, "worst {worst}, peak {peak}");
    // Coarse sampling (the barge's 0.05 rad/s) of the same system: still within a few per cent
    // of the peak, the linear-interpolation error of B at the resonances.
    let coarse: Vec<usize> = (0..omega.len()).filter(|k| (k + 1) % 5 == 0).collect();
    let om_c: Vec<f64> = coarse.iter().map(|&k| omega[k]).collect();
    let d_c: Vec<Mat<f64>> = coarse.iter().map(|&k| damping[k].clone()).collect();
    let kc = radiation_response_from_damping(&om_c, &d_c).unwrap();
    let worst_c = om_c
        .iter()
        .enumerate()
        .filter(|(_, w)| **w <= 5.0)
        .map(|(k, &w)| (kc.k[k][(0, 0)] - model.freq_response(w)[(0, 0)]).norm())
        .fold(0.0f64, f64::max);
    eprintln!(
        "0.05 rad/s sampling: worst {:.2e} of the peak",
        worst_c / peak
    );
    // Measured 2.7e-2.
    assert!(
        worst_c <= 4e-2 * peak,
        "coarse: worst {worst_c}, peak {peak}"
    );
}

#[test]
fn bad_inputs_are_refused() {
    let omega = [0.1, 0.2, 0.3];
    assert!(kramers_kronig_added_mass(&omega, &[1.0, 2.0], 0.15).is_err());
    assert!(kramers_kronig_added_mass(&omega, &[1.0, 2.0, 1.0], 0.0).is_err());
    assert!(kramers_kronig_added_mass(&[0.1, 0.1, 0.3], &[1.0, 2.0, 1.0], 0.15).is_err());
}
