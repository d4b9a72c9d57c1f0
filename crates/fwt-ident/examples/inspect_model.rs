//! Prints poles and low-frequency response of a JSON model: `--example inspect_model FILE.json`.
fn main() {
    let p = std::env::args().nth(1).expect("model file");
    let m = fwt_ident::model_file::read_model_json(&p).unwrap();
    let (_, modes) = fwt_ident::modal::real_jordan(&m).unwrap();
    for md in &modes {
        println!(
            "pole {:+.5} {:+.5}i  wn {:.4}  zeta {:.4}",
            md.pole.re,
            md.pole.im,
            md.natural_frequency(),
            md.damping_ratio()
        );
    }
    for w in [1e-4, 0.01, 0.05, 0.2] {
        let k = m.freq_response(w);
        println!(
            "w {w}: |K11| {:.3e} |K33| {:.3e} |K55| {:.3e} |K15| {:.3e}",
            k[(0, 0)].norm(),
            k[(2, 2)].norm(),
            k[(4, 4)].norm(),
            k[(0, 4)].norm()
        );
    }
}
