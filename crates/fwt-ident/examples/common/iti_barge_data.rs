// Shared CSV loader of the examples (included, not an example itself).
use faer::Mat;
use fwt_ident::hydro_data::{excitation_response, radiation_response};
use num_complex::Complex64 as C64;
use std::collections::BTreeMap;

pub fn load() -> (fwt_ident::FrequencyResponse, fwt_ident::FrequencyResponse) {
    let path = std::env::var("ITI_CSV").unwrap_or("/work/shared/reference/hydro/iti_barge/Barge_capytaine_dimensional.csv".into());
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
    let ke = excitation_response(&omega, &x.values().cloned().collect::<Vec<_>>()).unwrap();
    (kr, ke)
}
