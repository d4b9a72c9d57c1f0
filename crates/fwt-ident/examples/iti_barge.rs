//! Exploration of the ITI-barge identification on the dimensional Capytaine CSV (no dependency on
//! the WAMIT readers): `cargo run --release -p fwt-ident --example iti_barge [CSV]`.

use faer::Mat;
use fwt_ident::hydro_data::{excitation_response, radiation_response};
use fwt_ident::modal::{PruneRule, UnstableRule};
use fwt_ident::pipeline::{
    IdentSettings, SisoOrder, identify, multi_siso, propose_time_advance, radiation_passivity,
};
use num_complex::Complex64 as C64;
use std::collections::BTreeMap;

fn main() {
    let path = std::env::var("ITI_CSV")
        .unwrap_or("/work/shared/reference/hydro/iti_barge/Barge_capytaine_dimensional.csv".into());
    let text = std::fs::read_to_string(&path).expect("CSV");
    let mut a: BTreeMap<u64, Mat<f64>> = BTreeMap::new();
    let mut b: BTreeMap<u64, Mat<f64>> = BTreeMap::new();
    let mut x: BTreeMap<u64, Vec<C64>> = BTreeMap::new();
    let mut ainf = Mat::<f64>::zeros(6, 6);
    let key = |w: f64| (w * 1e6).round() as u64;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("kind"))
    {
        let f: Vec<&str> = line.split(',').collect();
        let i: usize = f[4].parse::<usize>().unwrap() - 1;
        let (re, im): (f64, f64) = (f[6].parse().unwrap(), f[7].parse().unwrap());
        match f[0] {
            "A" if f[1] == "inf" => ainf[(i, f[5].parse::<usize>().unwrap() - 1)] = re,
            "A" => {
                let w: f64 = f[1].parse().unwrap();
                if w > 0.0 {
                    a.entry(key(w)).or_insert_with(|| Mat::zeros(6, 6))
                        [(i, f[5].parse::<usize>().unwrap() - 1)] = re;
                }
            }
            "B" => {
                let w: f64 = f[1].parse().unwrap();
                b.entry(key(w)).or_insert_with(|| Mat::zeros(6, 6))
                    [(i, f[5].parse::<usize>().unwrap() - 1)] = re;
            }
            "X" if f[3].parse::<f64>().unwrap() == 0.0 => {
                let w: f64 = f[1].parse().unwrap();
                x.entry(key(w))
                    .or_insert_with(|| vec![C64::new(0.0, 0.0); 6])[i] = C64::new(re, im);
            }
            _ => {}
        }
    }
    let omega: Vec<f64> = a.keys().map(|&k| k as f64 * 1e-6).collect();
    let kr = radiation_response(
        &omega,
        &a.values().cloned().collect::<Vec<_>>(),
        &b.values().cloned().collect::<Vec<_>>(),
        &ainf,
    )
    .unwrap();
    let rg = 10.0;
    let ku = vec![1.0, 1.0, 2.0, rg, rg, rg];
    let zeta: f64 = std::env::var("ZETA")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.05);
    let wmin: f64 = std::env::var("PRUNE_WMIN")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    let order: usize = std::env::var("ORDER")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(18);
    let s = IdentSettings {
        order,
        high_frequency_weight: Some((3.0, 0.001)),
        spike_weight: std::env::var("SPIKE")
            .ok()
            .and_then(|v| v.parse().ok())
            .map(|w: f64| (10.0, w)),
        kf: ku.clone(),
        ku: ku.clone(),
        unstable: UnstableRule::Reflect,
        prune: Some(PruneRule {
            min_damping_ratio: zeta,
            min_frequency: wmin,
            floor_damping_ratio: std::env::var("FLOOR")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.005),
        }),
        time_advance: 0.0,
        estimate_d: false,
        refit_sweeps: 2,
        refine_iterations: std::env::var("IT")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(50),
        enforce_passivity: std::env::var("PASSIVE").is_ok(),
        metric_band: (0.0, 3.0),
    };
    let t0 = std::time::Instant::now();
    let r = identify(&kr, &s).unwrap();
    println!(
        "radiation: {} states in {:.3} s; pruned {:?}; unstable {:?}",
        r.model.n_states(),
        t0.elapsed().as_secs_f64(),
        r.pruned_poles,
        r.unstable_poles
    );
    println!("passivity {:?}", r.passivity);
    for md in &r.modes {
        println!(
            "  pole {:.4} {:+.4}i  wn {:.3} zeta {:.4}",
            md.pole.re,
            md.pole.im,
            md.natural_frequency(),
            md.damping_ratio()
        );
    }
    let nz = kr.nonzero_entries(0.01);
    println!("non-zero entries {nz:?}");
    let rep = radiation_passivity(&r.model, 0.005, 100.0, &ku).unwrap();
    println!(
        "SI passivity worst {:.3e} at {:.3}",
        rep.worst_relative(),
        rep.worst_omega
    );
    let base = multi_siso(&kr, &nz, &SisoOrder::Fixed(4), &s).unwrap();
    let base_match = multi_siso(
        &kr,
        &nz,
        &SisoOrder::ToMatch {
            targets: r.entry_errors.clone(),
            max: 12,
        },
        &s,
    )
    .unwrap();
    println!(
        "multi-SISO fixed 4: {} states; to-match: {} states {:?}",
        base.model.n_states(),
        base_match.model.n_states(),
        base_match.orders
    );
    for &(i, j) in &nz {
        println!(
            "  K{}{}: MIMO {:.4}  SISO4 {:.4}  SISOmatch {:.4}",
            i + 1,
            j + 1,
            r.entry_errors[(i, j)],
            base.entry_errors[(i, j)],
            base_match.entry_errors[(i, j)]
        );
    }
    // Excitation
    let ke = excitation_response(&omega, &x.values().cloned().collect::<Vec<_>>()).unwrap();
    let tc_prop = propose_time_advance(&ke.without_spikes(10.0), 0.02, 60.0, 0.1).unwrap();
    println!("proposed tc {tc_prop:.1} s");
    let eorder: usize = std::env::var("EORDER")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(14);
    let se = IdentSettings {
        order: eorder,
        time_advance: 12.0,
        kf: ku.clone(),
        ku: vec![1.0],
        enforce_passivity: false,
        ..s.clone()
    };
    let re = identify(&ke, &se).unwrap();
    println!(
        "excitation: {} states; pruned {:?}",
        re.model.n_states(),
        re.pruned_poles
    );
    let nze = ke.nonzero_entries(0.01);
    let be = multi_siso(
        &ke,
        &nze,
        &SisoOrder::ToMatch {
            targets: re.entry_errors.clone(),
            max: 16,
        },
        &se,
    )
    .unwrap();
    println!(
        "excitation multi-SISO to-match: {} states {:?}",
        be.model.n_states(),
        be.orders
    );
    for &(i, j) in &nze {
        println!(
            "  X{}: MIMO {:.4}  SISO {:.4}",
            i + 1,
            re.entry_errors[(i, j)],
            be.entry_errors[(i, j)]
        );
    }
}
