//! The ITI-barge database of the reference pack read through the WAMIT readers, checked against
//! the independent numbers of `reference/hydro/iti_barge/README.md` (analytic hydrostatics and
//! Capytaine's dimensional values).

use fwt_core::testdata::reference_file;
use fwt_hydro::wamit::{Dimensions, read_hst, read_wamit1, read_wamit3};

const DIMS: Dimensions = Dimensions {
    rho: 1025.0,
    g: 9.80665,
    ulen: 1.0,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn hydrostatics_match_the_analytic_barge_values() {
    let Some(p) = reference_file("hydro/iti_barge/Barge.hst") else {
        return;
    };
    let c = read_hst(p, &DIMS).unwrap();
    let rho_g = 1025.0 * 9.80665;
    // C33 = rho g Awp, C44 = C55 = rho g (Iwp + V zB) for the 40 m x 40 m barge with a 10 m moonpool.
    assert!(rel(c[(2, 2)], rho_g * 1500.0) < 1e-12);
    let c44 = rho_g * ((40f64.powi(4) - 10f64.powi(4)) / 12.0 + 6000.0 * -2.0);
    assert!(rel(c[(3, 3)], c44) < 1e-12 && rel(c[(4, 4)], c44) < 1e-12);
    assert!(rel(c[(4, 4)], 2.01539e9) < 1e-5);
}

#[test]
fn added_mass_and_damping_match_the_capytaine_summary() {
    let Some(p) = reference_file("hydro/iti_barge/Barge.1") else {
        return;
    };
    let r = read_wamit1(p, &DIMS).unwrap();
    assert_eq!(r.omega.len(), 100);
    assert!((r.omega[0] - 0.05).abs() < 1e-6 && (r.omega[99] - 5.0).abs() < 1e-6);
    assert!(r.omega.windows(2).all(|w| w[1] > w[0]));
    let inf = r.added_mass_inf.expect("PER = 0 rows");
    let zero = r.added_mass_zero.expect("PER = -1 rows");
    // README table: A11(inf) 6.41e5 kg, A33(inf) 1.39e7 kg, A55(inf) 1.248e9 kg m^2; A33(0) 2.53e7 kg.
    assert!(rel(inf[(0, 0)], 6.41e5) < 5e-3);
    assert!(rel(inf[(2, 2)], 1.39e7) < 5e-3);
    assert!(rel(inf[(4, 4)], 1.248e9) < 5e-3);
    assert!(rel(zero[(2, 2)], 2.53e7) < 5e-3);
    // A33 at 0.05 / 0.5 / 1.0 rad/s: 2.78e7 / 2.02e7 / 1.61e7 kg.
    for (w, a33) in [(0.05, 2.78e7), (0.5, 2.02e7), (1.0, 1.61e7)] {
        let k = r.omega.iter().position(|&x| (x - w).abs() < 1e-6).unwrap();
        assert!(
            rel(r.added_mass[k][(2, 2)], a33) < 5e-3,
            "A33({w}) = {}",
            r.added_mass[k][(2, 2)]
        );
    }
    // B33 peaks at the moonpool piston resonance: 1.35e7 N s/m at 1.10 rad/s.
    let (kmax, bmax) = r
        .damping
        .iter()
        .enumerate()
        .map(|(k, b)| (k, b[(2, 2)]))
        .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    assert!(
        (r.omega[kmax] - 1.10).abs() < 1e-6 && rel(bmax, 1.35e7) < 5e-3,
        "B33 max {bmax} at {}",
        r.omega[kmax]
    );
}

#[test]
fn low_frequency_heave_excitation_approaches_the_hydrostatic_limit() {
    let Some(p) = reference_file("hydro/iti_barge/Barge.3") else {
        return;
    };
    let x = read_wamit3(p, &DIMS).unwrap();
    assert_eq!(x.headings.len(), 9);
    let f = x.at_heading(0.0).unwrap();
    // README: X3(0.05 rad/s) = 1.499e7 N/m = 0.994 rho g Awp, real; X1 and X5 at phase +90 deg.
    let x3 = f[0][2];
    assert!(rel(x3.re, 1.499e7) < 1e-3 && x3.im.abs() < 1e-2 * x3.re);
    assert!((f[0][0].arg().to_degrees() - 90.0).abs() < 1.0);
    assert!((f[0][4].arg().to_degrees() - 90.0).abs() < 1.0);
}
