//! Diagnostic of the ITI-barge radiation data and of a radiation model (docs/ident.md, "Diagnosis"):
//! `cargo run --release -p fwt-ident --example rad_diag [MODEL.json]`.
//!
//! 1. A∞ check (Ogilvie / Kramers–Kronig): the damping B(ω), linearly interpolated with B(0) = 0
//!    and B = 0 above the last sample (the treatment of `fwt_hydro::kernel`), implies
//!    A(ω) − A∞ = (2/π) PV∫ B(ν) / (ν² − ω²) dν (closed form per linear segment). A(ω) minus that
//!    is the A∞ the damping implies; its spread over ω tells whether A and B are consistent.
//! 2. The response K_B(iω) = B(ω) + iω[A(ω) − A∞]_KK the Cummins convolution actually uses, vs
//!    the thesis' K(iω) = B + iω(A − A∞) with the database A∞: relative L2 difference per entry.
//! 3. Truncation of the heave kernel (envelope at 60 s and 100 s).
//! 4. With a model: its error against both responses per entry and per frequency band.

include!("common/iti_barge_data.rs");
use std::f64::consts::PI;

const ENTRIES: [(usize, usize); 10] = [
    (0, 0),
    (0, 4),
    (1, 1),
    (1, 3),
    (2, 2),
    (3, 1),
    (3, 3),
    (4, 0),
    (4, 4),
    (5, 5),
];

/// Nodes (0, B=0) + samples; B = 0 above.
fn nodes(omega: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut w = vec![0.0];
    w.extend_from_slice(omega);
    let mut v = vec![0.0];
    v.extend_from_slice(b);
    (w, v)
}

/// (2/π) PV∫ B(ν)/(ν² − ω²) dν for piecewise-linear B on the nodes (zero above the last).
fn kk_added_mass(w: &[f64], v: &[f64], om: f64) -> f64 {
    let lg = |x: f64| if x.abs() < 1e-12 { 0.0 } else { x.abs().ln() };
    let mut s = 0.0;
    for k in 1..w.len() {
        let (n0, n1) = (w[k - 1], w[k]);
        let bslope = (v[k] - v[k - 1]) / (n1 - n0);
        let a = v[k - 1] - bslope * n0;
        let f = |nu: f64| (a + bslope * om) * lg(nu - om) - (a - bslope * om) * (nu + om).ln();
        let f0 = if n0 == 0.0 {
            (a + bslope * om) * lg(-om) - (a - bslope * om) * om.ln()
        } else {
            f(n0)
        };
        s += (f(n1) - f0) / (2.0 * om);
    }
    2.0 / PI * s
}

/// K(t) = (2/π) ∫ B(ν) cos νt dν, exact for piecewise-linear B.
fn kernel(w: &[f64], v: &[f64], t: f64) -> f64 {
    if t == 0.0 {
        return 2.0 / PI
            * (1..w.len())
                .map(|k| 0.5 * (v[k] + v[k - 1]) * (w[k] - w[k - 1]))
                .sum::<f64>();
    }
    let mut s = 0.0;
    for k in 1..w.len() {
        let bs = (v[k] - v[k - 1]) / (w[k] - w[k - 1]);
        let g = |nu: f64, b: f64| b * (nu * t).sin() / t + bs * (nu * t).cos() / (t * t);
        s += g(w[k], v[k]) - g(w[k - 1], v[k - 1]);
    }
    2.0 / PI * s
}

fn ainf_from_csv() -> Mat<f64> {
    let path = std::env::var("ITI_CSV")
        .unwrap_or("/work/shared/reference/hydro/iti_barge/Barge_capytaine_dimensional.csv".into());
    let mut m = Mat::<f64>::zeros(6, 6);
    for l in std::fs::read_to_string(path).unwrap().lines() {
        let f: Vec<&str> = l.split(',').collect();
        if f.len() > 6 && f[0] == "A" && f[1] == "inf" {
            let (i, j): (usize, usize) = (f[4].parse().unwrap(), f[5].parse().unwrap());
            m[(i - 1, j - 1)] = f[6].parse().unwrap();
        }
    }
    m
}

fn rel(a: &[C64], b: &[C64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_sqr()).sum();
    let den: f64 = b.iter().map(|y| y.norm_sqr()).sum();
    (num / den).sqrt()
}

fn main() {
    let (kr, _) = load();
    let om = &kr.omega;
    let nf = om.len();
    let names = ["surge", "sway", "heave", "roll", "pitch", "yaw"];
    // Recover A − A∞ and B from K.
    let b_of = |i: usize, j: usize| -> Vec<f64> { kr.k.iter().map(|k| k[(i, j)].re).collect() };
    println!("# 1. A_inf implied by the damping (KK), 0.3-2.5 rad/s, vs the database A_inf");
    println!(
        "entry, implied A_inf - A_inf_db at 0.05 rad/s, A(5 rad/s) - A_inf_db, implied A_inf - A_inf_db: median, min, max (0.3-2.5 rad/s without 1.0-1.3 and 1.7-2.0), A_inf_db"
    );
    let mut kb = kr.clone();
    // A∞ of the database, recovered from K at the last sample and the tabulated A there is not
    // available here, so read it from the CSV again.
    let ainf_db = ainf_from_csv();
    for &(i, j) in &ENTRIES {
        let (w, v) = nodes(om, &b_of(i, j));
        let mut d = Vec::new();
        for (k, &o) in om.iter().enumerate() {
            let a_minus_ainf_db = kr.k[k][(i, j)].im / o;
            let kk = kk_added_mass(&w, &v, o);
            kb.k[k][(i, j)] = C64::new(kr.k[k][(i, j)].re, o * kk);
            // Outside the moonpool resonances (piston 1.14, sloshing 1.85 rad/s).
            if (0.3..=2.5).contains(&o) && !(1.0..=1.3).contains(&o) && !(1.7..=2.0).contains(&o) {
                d.push(a_minus_ainf_db - kk);
            }
        }
        let at_low = kr.k[0][(i, j)].im / om[0] - kk_added_mass(&w, &v, om[0]);
        let mean = {
            let mut s = d.clone();
            s.sort_by(|a, b| a.partial_cmp(b).unwrap());
            s[s.len() / 2]
        };
        let (mn, mx) = d
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        println!(
            "K{}{}, {:.4e}, {:.4e}, {:.4e}, {:.4e}, {:.4e}, {:.4e}",
            i + 1,
            j + 1,
            at_low,
            kr.k[nf - 1][(i, j)].im / om[nf - 1],
            mean,
            mn,
            mx,
            ainf_db[(i, j)]
        );
    }
    println!(
        "\n# 2. K(iw) with database A_inf vs K_B(iw) of the damping (KK), rel. L2 over 0-3 rad/s (spike samples excluded)"
    );
    // Band 0-3 rad/s without the isolated spike samples of K (sloshing, 1.85 rad/s).
    let spikes = kr.isolated_spikes(10.0);
    let band: Vec<usize> = (0..nf).filter(|&k| om[k] <= 3.0 && !spikes[k]).collect();
    let kb_spikes: Vec<f64> = kb
        .isolated_spikes(10.0)
        .iter()
        .zip(om)
        .filter(|(s, _)| **s)
        .map(|(_, w)| *w)
        .collect();
    println!(
        "isolated spikes (factor 10) of K: {:?} rad/s; of K_B: {:?} rad/s",
        om.iter()
            .zip(&spikes)
            .filter(|(_, s)| **s)
            .map(|(w, _)| *w)
            .collect::<Vec<_>>(),
        kb_spikes
    );
    let piston: Vec<usize> = (0..nf).filter(|&k| om[k] > 1.0 && om[k] <= 1.3).collect();
    for &(i, j) in &ENTRIES {
        let a: Vec<C64> = band.iter().map(|&k| kr.k[k][(i, j)]).collect();
        let b: Vec<C64> = band.iter().map(|&k| kb.k[k][(i, j)]).collect();
        let lo: Vec<usize> = (0..nf).filter(|&k| om[k] <= 0.5).collect();
        let al: Vec<C64> = lo.iter().map(|&k| kr.k[k][(i, j)]).collect();
        let bl: Vec<C64> = lo.iter().map(|&k| kb.k[k][(i, j)]).collect();
        let ap: Vec<C64> = piston.iter().map(|&k| kr.k[k][(i, j)]).collect();
        let bp: Vec<C64> = piston.iter().map(|&k| kb.k[k][(i, j)]).collect();
        println!(
            "K{}{}: {:.4} (0-0.5 rad/s: {:.4}, 1.0-1.3 rad/s: {:.4})",
            i + 1,
            j + 1,
            rel(&a, &b),
            rel(&al, &bl),
            rel(&ap, &bp)
        );
    }
    println!("\n# 3. kernel envelopes (max |K(t)| over windows / max |K|)");
    for &(i, j) in &[(0usize, 0usize), (2, 2), (4, 4)] {
        let (w, v) = nodes(om, &b_of(i, j));
        let ks: Vec<f64> = (0..8000).map(|n| kernel(&w, &v, n as f64 * 0.05)).collect();
        let peak = ks.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let win = |t0: f64, t1: f64| {
            ks[(t0 / 0.05) as usize..(t1 / 0.05) as usize]
                .iter()
                .fold(0.0f64, |a, x| a.max(x.abs()))
                / peak
        };
        println!(
            "K{}{} ({}): 50-60 s {:.3}, 90-100 s {:.3}, 150-160 s {:.3}, 300-400 s {:.3}",
            i + 1,
            j + 1,
            names[i],
            win(50.0, 60.0),
            win(90.0, 100.0),
            win(150.0, 160.0),
            win(300.0, 399.0)
        );
    }
    let Some(p) = std::env::args().nth(1) else {
        return;
    };
    let m = fwt_ident::model_file::read_model_json(&p).unwrap();
    // 5. Time domain: the model vs the Cummins convolution with the kernel of the damping (exact
    // for piecewise-linear B, truncated at 100 s, trapezoid, dt 0.05 s), band-limited random
    // velocity 0.2-2 rad/s (the signal of crates/fwt-sim/tests/ident_iti_barge.rs, other phases).
    let dt = 0.05;
    let nk = (100.0 / dt) as usize + 1;
    let mut kern = vec![Mat::<f64>::zeros(6, 6); nk];
    for &(i, j) in &ENTRIES {
        let (w, v) = nodes(om, &b_of(i, j));
        for (n, kn) in kern.iter_mut().enumerate() {
            kn[(i, j)] = kernel(&w, &v, n as f64 * dt);
        }
    }
    let n_steps = 6000;
    let amp = [0.1, 0.1, 0.1, 0.01, 0.01, 0.01];
    let freqs: Vec<f64> = (0..60).map(|k| 0.2 + 1.8 * k as f64 / 59.0).collect();
    // Phases: the hash of crates/fwt-sim/tests/ident_iti_barge.rs (seed 1), or SEED.
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let ph = |k: usize| {
        let mut x = (k as u64 + 1).wrapping_mul(0x9E3779B97F4A7C15) ^ seed;
        x ^= x >> 33;
        x = x.wrapping_mul(0xff51afd7ed558ccd);
        x ^= x >> 33;
        (x as f64 / u64::MAX as f64) * std::f64::consts::TAU
    };
    let vel: Vec<Vec<f64>> = (0..n_steps)
        .map(|s| {
            let t = s as f64 * dt;
            (0..6)
                .map(|d| {
                    amp[d] / (freqs.len() as f64).sqrt()
                        * freqs
                            .iter()
                            .enumerate()
                            .map(|(k, w)| (w * t + ph(k + 100 * d)).cos())
                            .sum::<f64>()
                })
                .collect()
        })
        .collect();
    let conv: Vec<Vec<f64>> = (0..n_steps)
        .map(|s| {
            let mut f = vec![0.0; 6];
            for m in 0..=s.min(nk - 1) {
                let wgt = if m == 0 || m == s { 0.5 } else { 1.0 };
                for &(i, j) in &ENTRIES {
                    f[i] += wgt * dt * kern[m][(i, j)] * vel[s - m][j];
                }
            }
            f
        })
        .collect();
    // The same kernel discretised as fwt_hydro::kernel / HydroDyn do: B interpolated linearly
    // onto ω_k = kπ/((N−1)dt), trapezoid over k = 0..N−1 (N − 1 = 2000 for 100 s at 0.05 s).
    let n1 = 2000usize;
    let dw = PI / (n1 as f64 * dt);
    let mut kern_hd = vec![Mat::<f64>::zeros(6, 6); nk];
    for &(i, j) in &ENTRIES {
        let (w, v) = nodes(om, &b_of(i, j));
        let interp = |x: f64| -> f64 {
            if x > w[w.len() - 1] {
                return 0.0;
            }
            let u = w.partition_point(|&o| o < x).clamp(1, w.len() - 1);
            let t = (x - w[u - 1]) / (w[u] - w[u - 1]);
            v[u - 1] + t * (v[u] - v[u - 1])
        };
        let bs: Vec<f64> = (0..=n1).map(|k| interp(k as f64 * dw)).collect();
        for (n, kn) in kern_hd.iter_mut().enumerate() {
            let t = n as f64 * dt;
            let sum: f64 = (0..=n1)
                .map(|k| {
                    let wt = if k == 0 || k == n1 { 0.5 } else { 1.0 };
                    wt * bs[k] * (k as f64 * dw * t).cos()
                })
                .sum();
            kn[(i, j)] = 2.0 / PI * sum * dw;
        }
    }
    let conv_hd: Vec<Vec<f64>> = (0..n_steps)
        .map(|s| {
            let mut f = vec![0.0; 6];
            for m in 0..=s.min(nk - 1) {
                let wgt = if m == 0 || m == s { 0.5 } else { 1.0 };
                for &(i, j) in &ENTRIES {
                    f[i] += wgt * dt * kern_hd[m][(i, j)] * vel[s - m][j];
                }
            }
            f
        })
        .collect();
    let ss = fwt_ident::timedomain::simulate(&m, dt, &vel).unwrap();
    let cmp = |r: &[Vec<f64>], q: &[Vec<f64>]| -> String {
        (0..6)
            .map(|d| {
                let a: Vec<f64> = r.iter().map(|y| y[d]).collect();
                let b: Vec<f64> = q.iter().map(|y| y[d]).collect();
                format!("{} {:.4}", names[d], fwt_core::metrics::nrmse(&a, &b))
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "time domain NRMSE, model vs Cummins (exact kernel of the piecewise-linear B, 100 s): {}",
        cmp(&ss, &conv)
    );
    println!(
        "time domain NRMSE, model vs Cummins (HydroDyn-discretised kernel, 100 s): {}",
        cmp(&ss, &conv_hd)
    );
    println!(
        "time domain NRMSE, HydroDyn-discretised vs exact kernel: {}",
        cmp(&conv_hd, &conv)
    );
    let late = (100.0 / dt) as usize;
    println!(
        "time domain NRMSE, model vs Cummins (exact kernel), t >= 100 s only (start-up excluded): {}",
        cmp(&ss[late..], &conv[late..])
    );
    let v0: Vec<String> = vel[0].iter().map(|v| format!("{v:.3}")).collect();
    println!("velocity at t = 0 (step from rest): [{}]", v0.join(", "));
    println!("\n# 4. model {p}: {} states", m.n_states());
    let bands = [
        (0.0, 0.3),
        (0.3, 0.8),
        (0.8, 1.05),
        (1.05, 1.25),
        (1.25, 1.75),
        (1.75, 1.95),
        (1.95, 2.5),
        (2.5, 3.0),
    ];
    println!(
        "entry, err vs K(db A_inf), err vs K_B, share of squared error vs K_B in bands {bands:?}"
    );
    let fit: Vec<Mat<C64>> = om.iter().map(|&o| m.freq_response(o)).collect();
    for &(i, j) in &ENTRIES {
        let f: Vec<C64> = band.iter().map(|&k| fit[k][(i, j)]).collect();
        let a: Vec<C64> = band.iter().map(|&k| kr.k[k][(i, j)]).collect();
        let b: Vec<C64> = band.iter().map(|&k| kb.k[k][(i, j)]).collect();
        let tot: f64 = f.iter().zip(&b).map(|(x, y)| (x - y).norm_sqr()).sum();
        let shares: Vec<String> = bands
            .iter()
            .map(|&(lo, hi)| {
                let s: f64 = band
                    .iter()
                    .zip(f.iter().zip(&b))
                    .filter(|(k, _)| om[**k] > lo && om[**k] <= hi)
                    .map(|(_, (x, y))| (x - y).norm_sqr())
                    .sum();
                format!("{:.2}", s / tot)
            })
            .collect();
        println!(
            "K{}{}, {:.4}, {:.4}, [{}]",
            i + 1,
            j + 1,
            rel(&f, &a),
            rel(&f, &b),
            shares.join(" ")
        );
    }
}
