//! Exploration of the ITI-barge identification on the dimensional Capytaine CSV (no dependency on
//! the WAMIT readers): `cargo run --release -p fwt-ident --example iti_barge [CSV]`.
//! (The CSV loader is shared with `heave_check`: `common/iti_barge_data.rs`.)

include!("common/iti_barge_data.rs");
use fwt_ident::modal::{PruneRule, UnstableRule};
use fwt_ident::pipeline::{
    IdentSettings, SisoOrder, identify, multi_siso, propose_time_advance, radiation_passivity,
};

fn main() {
    let (kr, ke) = load();
    // RAD=damping: K_B(iω) from the damping alone (Kramers–Kronig, the Cummins kernel's response).
    let kr = if std::env::var("RAD").as_deref() == Ok("damping") {
        let b: Vec<Mat<f64>> =
            kr.k.iter()
                .map(|k| Mat::from_fn(6, 6, |i, j| k[(i, j)].re))
                .collect();
        fwt_ident::hydro_data::radiation_response_from_damping(&kr.omega, &b).unwrap()
    } else {
        kr
    };
    let rg = 10.0;
    let k3: f64 = std::env::var("KU3")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2.0);
    let ku = vec![1.0, 1.0, k3, rg, rg, rg];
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
    if let Ok(out) = std::env::var("OUT") {
        fwt_ident::model_file::write_model_json(&out, &r.model, "iti_barge example").unwrap();
    }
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
