include!("common/iti_barge_data.rs");
use fwt_ident::frequency::entry_errors;
use fwt_ident::modal::{PostOptions, PruneRule, postprocess};
use fwt_ident::pipeline::frequency_weights;
use fwt_ident::{N4sidOptions, n4sid};

fn main() {
    let (kr, _ke) = load();
    let ku = vec![1.0, 1.0, 2.0, 10.0, 10.0, 10.0];
    let ks = kr.scaled(&ku, &ku).unwrap();
    let mut w = frequency_weights(&ks.omega, Some((3.0, 0.001)));
    for (wk, s) in w.iter_mut().zip(ks.isolated_spikes(10.0)) {
        if s {
            *wk *= 0.01;
        }
    }
    let metric: Vec<f64> = ks
        .omega
        .iter()
        .zip(ks.isolated_spikes(10.0))
        .map(|(&o, s)| if o <= 3.0 && !s { 1.0 } else { 0.0 })
        .collect();
    let show = |name: &str, m: &fwt_ident::StateSpace| {
        let e = entry_errors(&ks, m, Some(&metric)).unwrap();
        println!(
            "{name}: n={} K11 {:.3} K33 {:.3} K55 {:.3} K15 {:.3} K66 {:.3}",
            m.n_states(),
            e[(0, 0)],
            e[(2, 2)],
            e[(4, 4)],
            e[(0, 4)],
            e[(5, 5)]
        );
    };
    let tsp: Option<f64> = std::env::var("TSP").ok().and_then(|v| v.parse().ok());
    let hz: Option<usize> = std::env::var("HZ").ok().and_then(|v| v.parse().ok());
    for order in [12, 18, 24, 30] {
        let id = n4sid(
            &ks,
            &N4sidOptions {
                weights: Some(w.clone()),
                sampling_period: tsp,
                horizon: hz,
                ..N4sidOptions::with_order(order)
            },
        )
        .unwrap();
        show(&format!("raw {order}"), &id.model);
        let p1 = postprocess(&id.model, &ks, &w, &PostOptions::default()).unwrap();
        show(
            &format!(
                "  reflect+refit {order} (unstable {})",
                p1.unstable_poles.len()
            ),
            &p1.model,
        );
        let p2 = postprocess(
            &id.model,
            &ks,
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
        show(&format!("  prune>2.5 {order}"), &p2.model);
        let p3 = postprocess(
            &id.model,
            &ks,
            &w,
            &PostOptions {
                refit_sweeps: 0,
                prune: Some(PruneRule {
                    min_damping_ratio: 0.05,
                    min_frequency: 2.5,
                    floor_damping_ratio: 0.0,
                }),
                ..PostOptions::default()
            },
        )
        .unwrap();
        show(&format!("  prune>2.5 norefit {order}"), &p3.model);
        let t0 = std::time::Instant::now();
        let r = fwt_ident::refine::refine(
            &p2.model,
            &p2.modes,
            &ks,
            &w,
            false,
            std::env::var("IT")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(50),
        )
        .unwrap();
        show(
            &format!(
                "  refined {order} ({:.2} s, cost {:.3e} -> {:.3e})",
                t0.elapsed().as_secs_f64(),
                r.cost_history[0],
                r.cost_history.last().unwrap()
            ),
            &r.model,
        );
        let t1 = std::time::Instant::now();
        let jit: usize = std::env::var("JIT")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(30);
        let rj = fwt_ident::refine::refine_joint(&r.model, &r.modes, &ks, &w, jit).unwrap();
        show(
            &format!(
                "  joint {order} ({:.2} s, cost -> {:.3e})",
                t1.elapsed().as_secs_f64(),
                rj.cost_history.last().unwrap()
            ),
            &rj.model,
        );
        for md in &rj.modes {
            if md.damping_ratio() < 0.05 {
                print!(
                    " [{:.3} z{:.4}]",
                    md.natural_frequency(),
                    md.damping_ratio()
                );
            }
        }
        println!();
    }
}
