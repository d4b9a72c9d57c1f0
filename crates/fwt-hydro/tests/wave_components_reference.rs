//! The SeaState wave components of case 3b (`*_wave_components.csv`) through
//! `fwt_hydro::wave_components`: what the reference README states about them, and SeaState's own
//! wavenumbers against this crate's finite-depth dispersion relation (water depth 150 m).

use fwt_core::testdata::reference_file;
use fwt_hydro::wave_components::read_wave_components;
use fwt_hydro::waves::wavenumber;

#[test]
fn reference_components_and_their_wavenumbers() {
    for hs in [2, 5] {
        let Some(csv) = reference_file(&format!(
            "openfast/wave_excitation_irregular/Hs{hs}/wave_excitation_irregular_Hs{hs}_wave_components.csv"
        )) else {
            return;
        };
        let c = read_wave_components(&csv).unwrap();
        // README: 2174 components between 0.206 and 3.999 rad/s, step 2 pi / 3600, N = 14400.
        assert_eq!(c.omega.len(), 2174);
        assert_eq!(c.fft_points, Some(14_400));
        assert!((c.omega[0] - 0.206).abs() < 1e-3 && (c.omega[2173] - 3.999).abs() < 1e-3);
        assert_eq!(c.direction, 0.0);
        let dw = 2.0 * std::f64::consts::PI / 3600.0;
        let index = c.index.as_ref().unwrap();
        for (w, k) in c.omega.iter().zip(index) {
            // omega printed to 6 digits, rebuilt on SeaState's grid from the index: exactly
            // k 2 pi / WaveTMax with the README's WaveTMax = 3600 s
            assert_eq!(*w, *k as f64 * dw, "{w} vs index {k}");
        }
        let k_file = c.wavenumber.as_ref().unwrap();
        // With the exact frequencies index * dw (the printed omega would add 1e-5 through k ~ w^2).
        let worst = index
            .iter()
            .zip(k_file)
            .map(|(i, k)| (wavenumber(*i as f64 * dw, 9.80665, 150.0) / k - 1.0).abs())
            .fold(0.0, f64::max);
        eprintln!("Hs {hs} m: max relative difference of k from SeaState's: {worst:.2e}");
        // 6 printed digits: up to 5e-6 relative.
        assert!(worst < 5e-6, "{worst}");
        // eta(0) from the train is the (2/N)-normalised sum of the real parts.
        let train = c.wave_train(None).unwrap();
        let direct: f64 = c.dft.iter().map(|z| z.re).sum::<f64>() * 2.0 / 14_400.0;
        assert!((train.elevation(0.0) - direct).abs() < 1e-12);
    }
}
