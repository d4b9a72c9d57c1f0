//! Native IEC Kaimal turbulence generator (seeded), producing a [`TurbulenceBox`] that can be
//! written as TurbSim `.bts`, so users without TurbSim can make wind.
//!
//! IEC 61400-1 (Ed. 3, Annex C) Kaimal model:
//!
//! ```text
//!   S_k(f) = 4 sigma_k^2 L_k / V / (1 + 6 f L_k / V)^(5/3),   k = u, v, w
//!   sigma_v = 0.8 sigma_u, sigma_w = 0.5 sigma_u,
//!   L_u = 8.1 Lambda, L_v = 2.7 Lambda, L_w = 0.66 Lambda, Lambda = 0.7 min(z_hub, 60 m)
//!   Coh(r, f) = exp(-12 sqrt((f r / V)^2 + (0.12 r / L_c)^2)),   L_c = 8.1 Lambda
//! ```
//!
//! Veers' method: at each frequency the cross-spectral matrix `S(f) Coh(r_ij, f)` is factored by
//! Cholesky, applied to unit-amplitude random phases, and the point spectra are inverted by a
//! real FFT. The IEC standard gives the coherence for the longitudinal component only; this
//! generator applies the same coherence to v and w (an assumption). The mean profile is the power
//! law `V (z / z_hub)^alpha` added to u.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

use crate::bts::TurbulenceBox;
use crate::error::AeroError;

/// What to generate.
#[derive(Clone, Debug, PartialEq)]
pub struct KaimalSpec {
    /// Mean hub-height speed (m/s).
    pub mean_speed: f64,
    /// Hub height (m).
    pub z_hub: f64,
    /// Longitudinal standard deviation (m/s), e.g. `I_ref (0.75 V + 5.6)` for the normal turbulence model.
    pub sigma_u: f64,
    /// Power-law shear exponent of the mean profile.
    pub shear_exponent: f64,
    /// Grid points across (y) and up (z); grid centred on y = 0 and on the hub height.
    pub ny: usize,
    pub nz: usize,
    /// Grid spacing (m).
    pub dy: f64,
    pub dz: f64,
    /// Time step (s) and number of steps (even).
    pub dt: f64,
    pub nt: usize,
    /// Random seed.
    pub seed: u64,
}

/// One-sided IEC Kaimal spectrum (m^2/s^2/Hz) of component `k` (0 = u, 1 = v, 2 = w).
pub fn kaimal_spectrum(k: usize, f: f64, sigma_u: f64, z_hub: f64, speed: f64) -> f64 {
    let lambda = 0.7 * z_hub.min(60.0);
    let (sigma, l) = match k {
        0 => (sigma_u, 8.1 * lambda),
        1 => (0.8 * sigma_u, 2.7 * lambda),
        _ => (0.5 * sigma_u, 0.66 * lambda),
    };
    4.0 * sigma * sigma * l / speed / (1.0 + 6.0 * f * l / speed).powf(5.0 / 3.0)
}

/// IEC exponential coherence at separation `r` (m) and frequency `f` (Hz).
pub fn iec_coherence(r: f64, f: f64, z_hub: f64, speed: f64) -> f64 {
    let lc = 8.1 * 0.7 * z_hub.min(60.0);
    (-12.0 * ((f * r / speed).powi(2) + (0.12 * r / lc).powi(2)).sqrt()).exp()
}

/// Generates the box.
pub fn generate(spec: &KaimalSpec) -> Result<TurbulenceBox, AeroError> {
    let s = spec;
    if !(s.mean_speed > 0.0
        && s.z_hub > 0.0
        && s.sigma_u >= 0.0
        && s.dy > 0.0
        && s.dz > 0.0
        && s.dt > 0.0)
        || s.ny == 0
        || s.nz == 0
        || s.nt < 2
        || !s.nt.is_multiple_of(2)
    {
        return Err(AeroError::Invalid(
            "Kaimal box: speeds, heights, spacings and dt must be positive, nt even and >= 2"
                .into(),
        ));
    }
    let z_bottom = s.z_hub - 0.5 * (s.nz as f64 - 1.0) * s.dz;
    if z_bottom <= 0.0 {
        return Err(AeroError::Invalid(format!(
            "Kaimal box: the grid reaches below the ground (lowest row at z = {z_bottom} m)"
        )));
    }
    let np = s.ny * s.nz;
    let pos: Vec<(f64, f64)> = (0..s.nz)
        .flat_map(|iz| (0..s.ny).map(move |iy| (iy, iz)))
        .map(|(iy, iz)| {
            (
                -0.5 * (s.ny as f64 - 1.0) * s.dy + iy as f64 * s.dy,
                z_bottom + iz as f64 * s.dz,
            )
        })
        .collect();
    let nf = s.nt / 2;
    let df = 1.0 / (s.nt as f64 * s.dt);
    let mut rng = rand::rngs::StdRng::seed_from_u64(s.seed);
    // spectra[k][p][m]: complex amplitude of component k at point p, frequency index m
    let mut spectra = vec![vec![vec![Complex::new(0.0, 0.0); nf + 1]; np]; 3];
    let mut coh = DMatrix::<f64>::zeros(np, np);
    for m in 1..nf {
        let f = m as f64 * df;
        for i in 0..np {
            for j in 0..=i {
                let r = (pos[i].0 - pos[j].0).hypot(pos[i].1 - pos[j].1);
                let c = iec_coherence(r, f, s.z_hub, s.mean_speed);
                coh[(i, j)] = c;
                coh[(j, i)] = c;
            }
        }
        let chol = nalgebra::Cholesky::new(coh.clone())
            .ok_or_else(|| AeroError::Invalid("coherence matrix not positive definite".into()))?;
        let l = chol.l();
        for (k, comp) in spectra.iter_mut().enumerate() {
            let amp =
                (2.0 * kaimal_spectrum(k, f, s.sigma_u, s.z_hub, s.mean_speed) * df).sqrt() / 2.0;
            let phases: Vec<Complex<f64>> = (0..np)
                .map(|_| Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * rng.random::<f64>()))
                .collect();
            for p in 0..np {
                let mut acc = Complex::new(0.0, 0.0);
                for q in 0..=p {
                    acc += phases[q] * l[(p, q)];
                }
                comp[p][m] = acc * amp;
            }
        }
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let c2r = planner.plan_fft_inverse(s.nt);
    let mut data = vec![0f32; s.nt * np * 3];
    let mut out = c2r.make_output_vec();
    for (k, comp) in spectra.iter_mut().enumerate() {
        for p in 0..np {
            c2r.process(&mut comp[p], &mut out)
                .map_err(|e| AeroError::Invalid(format!("inverse FFT: {e}")))?;
            let mean = if k == 0 {
                s.mean_speed * (pos[p].1 / s.z_hub).powf(s.shear_exponent)
            } else {
                0.0
            };
            for (it, v) in out.iter().enumerate() {
                data[(it * np + p) * 3 + k] = (mean + v) as f32;
            }
        }
    }
    Ok(TurbulenceBox {
        ny: s.ny,
        nz: s.nz,
        nt: s.nt,
        dy: s.dy,
        dz: s.dz,
        dt: s.dt,
        z_bottom,
        z_hub: s.z_hub,
        mean_speed: s.mean_speed,
        periodic: true,
        data,
        description: format!(
            "fwt-aero IEC Kaimal box: V = {} m/s, sigma_u = {} m/s, seed {}",
            s.mean_speed, s.sigma_u, s.seed
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(seed: u64) -> KaimalSpec {
        KaimalSpec {
            mean_speed: 11.4,
            z_hub: 90.0,
            sigma_u: 1.8,
            shear_exponent: 0.2,
            ny: 4,
            nz: 4,
            dy: 20.0,
            dz: 20.0,
            dt: 0.25,
            nt: 4096,
            seed,
        }
    }

    #[test]
    fn variance_and_mean_follow_the_spectrum() {
        let b = generate(&spec(7)).unwrap();
        let np = b.ny * b.nz;
        // expected variance: the Kaimal spectrum integrated over the resolved band
        let df = 1.0 / (b.nt as f64 * b.dt);
        for k in 0..3 {
            let expected: f64 = (1..b.nt / 2)
                .map(|m| kaimal_spectrum(k, m as f64 * df, 1.8, 90.0, 11.4) * df)
                .sum();
            let mut var = 0.0;
            for p in 0..np {
                let series: Vec<f64> = (0..b.nt)
                    .map(|it| b.data[(it * np + p) * 3 + k] as f64)
                    .collect();
                let mean = series.iter().sum::<f64>() / b.nt as f64;
                var += series.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / b.nt as f64;
                if k == 0 {
                    let z = b.z_bottom + (p / b.ny) as f64 * b.dz;
                    assert!(
                        (mean - 11.4 * (z / 90.0f64).powf(0.2)).abs() < 1e-6,
                        "mean u at z {z}: {mean}"
                    );
                }
            }
            var /= np as f64;
            // 16 points x 17 min: sampling scatter of the variance is ~10-20 %
            assert!(
                (var / expected - 1.0).abs() < 0.3,
                "component {k}: variance {var} vs {expected}"
            );
        }
    }

    #[test]
    fn seeded_and_reproducible() {
        let a = generate(&spec(3)).unwrap();
        let b = generate(&spec(3)).unwrap();
        let c = generate(&spec(4)).unwrap();
        assert_eq!(a.data, b.data);
        assert_ne!(a.data, c.data);
    }

    #[test]
    fn adjacent_points_are_more_correlated_than_distant_ones() {
        let s = KaimalSpec {
            ny: 5,
            nz: 1,
            dy: 5.0,
            dz: 5.0,
            nt: 8192,
            ..spec(11)
        };
        let b = generate(&s).unwrap();
        let series = |p: usize| -> Vec<f64> {
            (0..b.nt)
                .map(|it| b.data[(it * 5 + p) * 3] as f64)
                .collect()
        };
        let corr = |a: &[f64], c: &[f64]| {
            let (ma, mc) = (
                a.iter().sum::<f64>() / a.len() as f64,
                c.iter().sum::<f64>() / c.len() as f64,
            );
            let cov: f64 = a.iter().zip(c).map(|(x, y)| (x - ma) * (y - mc)).sum();
            let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
            let vc: f64 = c.iter().map(|y| (y - mc).powi(2)).sum();
            cov / (va * vc).sqrt()
        };
        let (s0, s1, s4) = (series(0), series(1), series(4));
        let near = corr(&s0, &s1);
        let far = corr(&s0, &s4);
        assert!(near > far + 0.1 && near > 0.4, "near {near}, far {far}");
    }
}
