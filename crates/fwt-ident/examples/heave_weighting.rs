//! Diagnostic: is the heave entry lost in N4SID (missing poles) or in the cost (scaling)?
//! `cargo run --release -p fwt-ident --example heave_weighting` on K_B of the ITI barge
//! (the radiation response of the damping, as `ident_radiation.toml`): N4SID with the thesis
//! scaling (heave 2), then the output-error refinement with heave scaling 2 or 1; and the whole
//! pipeline with heave scaling 1. No passivity enforcement.
include!("common/iti_barge_data.rs");
use fwt_ident::modal::{PruneRule, UnstableRule, real_jordan};
use fwt_ident::pipeline::{IdentSettings, fit_weights, identify};

fn main() {
    let (kr, _) = load();
    let b: Vec<Mat<f64>> =
        kr.k.iter()
            .map(|k| Mat::from_fn(6, 6, |i, j| k[(i, j)].re))
            .collect();
    let kb = fwt_ident::hydro_data::radiation_response_from_damping(&kr.omega, &b).unwrap();
    let order: usize = std::env::var("ORDER")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16);
    let settings = |h: f64, it: usize| IdentSettings {
        order,
        high_frequency_weight: Some((3.0, 0.001)),
        spike_weight: Some((10.0, 0.01)),
        kf: vec![1.0, 1.0, h, 10.0, 10.0, 10.0],
        ku: vec![1.0, 1.0, h, 10.0, 10.0, 10.0],
        unstable: UnstableRule::Reflect,
        prune: Some(PruneRule {
            min_damping_ratio: 0.05,
            min_frequency: 2.5,
            floor_damping_ratio: 0.005,
        }),
        time_advance: 0.0,
        estimate_d: false,
        refit_sweeps: 2,
        refine_iterations: it,
        enforce_passivity: false,
        metric_band: (0.0, 3.0),
    };
    let entries = kb.nonzero_entries(0.01);
    let show = |name: &str, m: &fwt_ident::StateSpace| {
        let band: Vec<f64> = kb
            .omega
            .iter()
            .map(|&w| if w <= 3.0 { 1.0 } else { 0.0 })
            .collect();
        let e = fwt_ident::frequency::entry_errors(&kb, m, Some(&band)).unwrap();
        let s: Vec<String> = entries
            .iter()
            .map(|&(i, j)| format!("K{}{} {:.3}", i + 1, j + 1, e[(i, j)]))
            .collect();
        println!("{name} ({} states): {}", m.n_states(), s.join(", "));
    };
    let raw2 = identify(&kb, &settings(2.0, 0)).unwrap();
    show("N4SID heave 2, no refinement", &raw2.model);
    show(
        "N4SID heave 2, refined heave 2",
        &identify(&kb, &settings(2.0, 50)).unwrap().model,
    );
    // The heave-2 N4SID model, refined with the heave-1 cost.
    let s1 = settings(1.0, 50);
    let inv: Vec<f64> = s1.kf.iter().map(|x| 1.0 / x).collect();
    let m1 = raw2.model.unscaled(&inv, &inv).unwrap();
    let (rj, modes) = real_jordan(&m1).unwrap();
    let scaled1 = kb.scaled(&s1.kf, &s1.ku).unwrap();
    let w = fit_weights(&scaled1, &s1);
    let r = fwt_ident::refine::refine(&rj, &modes, &scaled1, &w, false, 50).unwrap();
    eprintln!(
        "refinement with the heave-1 cost: {} sweeps, cost {:.4e} -> {:.4e}",
        r.cost_history.len() - 1,
        r.cost_history[0],
        r.cost_history[r.cost_history.len() - 1]
    );
    show(
        "N4SID heave 2, refined heave 1",
        &r.model.unscaled(&s1.kf, &s1.ku).unwrap(),
    );
    show(
        "N4SID heave 1, no refinement",
        &identify(&kb, &settings(1.0, 0)).unwrap().model,
    );
    show(
        "N4SID heave 1, refined heave 1",
        &identify(&kb, &s1).unwrap().model,
    );
}
