//! Diagnostic: how well can the poles of a saved radiation model fit K33 alone?
include!("common/iti_barge_data.rs");
fn main() {
    let p = std::env::args().nth(1).expect("model json");
    let m = fwt_ident::model_file::read_model_json(&p).unwrap();
    let (kr, _) = load();
    let (rj, modes) = fwt_ident::modal::real_jordan(&m).unwrap();
    let sub = fwt_ident::FrequencyResponse::new(
        kr.omega.clone(),
        kr.k.iter()
            .map(|k| Mat::from_fn(1, 1, |_, _| k[(2, 2)]))
            .collect(),
    )
    .unwrap();
    let w: Vec<f64> = kr
        .omega
        .iter()
        .map(|&o| if o <= 3.0 { 1.0 } else { 0.0 })
        .collect();
    let n = rj.n_states();
    let c1 = Mat::from_fn(1, n, |_, _| 1.0);
    let (b, _) = fwt_ident::lsfit::fit_b_d(&rj.a, &c1, &sub, &w, false).unwrap();
    let s = fwt_ident::StateSpace::strictly_proper(rj.a.clone(), b, c1).unwrap();
    let e = fwt_ident::frequency::entry_errors(&sub, &s, Some(&w)).unwrap();
    let e0 = fwt_ident::frequency::entry_errors(&kr, &m, Some(&w)).unwrap();
    println!(
        "K33 with all {} poles, free residues: {:.4}; in the MIMO model: {:.4}",
        n,
        e[(0, 0)],
        e0[(2, 2)]
    );
    let heave_modes: Vec<_> = modes
        .iter()
        .filter(|md| {
            (0..md.size).any(|a| {
                rj.c[(2, md.offset + a)].abs()
                    > 1e-6 * (0..n).map(|q| rj.c[(2, q)].abs()).fold(0.0, f64::max)
            })
        })
        .collect();
    println!(
        "modes coupled to heave output: {:?}",
        heave_modes
            .iter()
            .map(|md| (md.natural_frequency(), md.damping_ratio()))
            .collect::<Vec<_>>()
    );
}
