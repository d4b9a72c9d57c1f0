//! Radiation impulse response (retardation kernel) from the frequency-dependent damping,
//! thesis Eq. (2.3): `K(t) = (2/pi) int_0^inf B(omega) cos(omega t) d omega`.
//!
//! The discretisation follows HydroDyn's `Conv_Radiation` so that the kernel can be compared with
//! the one HydroDyn prints in its summary file: `N` samples at `t_n = n dt`, `N` odd with
//! `(N - 1) / 2` a product of the primes 2, 3, 5, 7 and `(N - 1) dt >= t_max`; frequencies
//! `omega_k = k pi / ((N - 1) dt)`, `k = 0 .. N - 1`, up to `pi / dt`; `B` linearly interpolated
//! between the tabulated frequencies with `B(0) = 0` and `B = 0` above the highest tabulated
//! frequency; the integral by the trapezoidal rule, evaluated as one DCT-I (a real FFT of length
//! `2 (N - 1)`) per DoF pair.

use nalgebra::Matrix6;
use realfft::RealFftPlanner;

use crate::error::HydroError;
use crate::wamit::RadiationData;

/// Truncation and sampling of the kernel (HydroDyn `RdtnTMax`, `RdtnDT`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelSettings {
    /// Time after which the kernel is taken as zero (s). HydroDyn default 60 s.
    pub t_max: f64,
    /// Sampling step of the kernel (s); `pi / dt` must exceed the highest tabulated frequency.
    pub dt: f64,
}

impl Default for KernelSettings {
    fn default() -> Self {
        KernelSettings {
            t_max: 60.0,
            dt: 0.0125,
        }
    }
}

/// Sampled radiation impulse response `K(n dt)` (N s/m^... per DoF pair: force per velocity per second).
#[derive(Clone, Debug, PartialEq)]
pub struct RadiationKernel {
    /// Sampling step (s).
    pub dt: f64,
    /// `values[n] = K(n dt)`, row = force DoF, column = velocity DoF.
    pub values: Vec<Matrix6<f64>>,
}

/// Smallest integer `>= n` whose prime factors are all `<= 7`.
fn next_smooth(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5, 7] {
            while r.is_multiple_of(p) {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// Linear interpolation of one damping entry on the extended grid `(0, 0), (omega_k, B_k)`,
/// zero above the last tabulated frequency.
fn damping_at(rad: &RadiationData, omega: f64, i: usize, j: usize) -> f64 {
    let w = &rad.omega;
    let last = w.len() - 1;
    if omega > w[last] {
        return 0.0;
    }
    let upper = w.partition_point(|&x| x < omega);
    let (w0, b0) = if upper == 0 {
        (0.0, 0.0)
    } else {
        (w[upper - 1], rad.damping[upper - 1][(i, j)])
    };
    let (w1, b1) = (w[upper], rad.damping[upper][(i, j)]);
    if w1 == w0 {
        b1
    } else {
        b0 + (b1 - b0) * (omega - w0) / (w1 - w0)
    }
}

impl RadiationKernel {
    /// Builds the kernel from the damping of `rad` (thesis Eq. 2.3), discretised as HydroDyn does.
    pub fn from_damping(
        rad: &RadiationData,
        settings: &KernelSettings,
    ) -> Result<Self, HydroError> {
        let KernelSettings { t_max, dt } = *settings;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(HydroError::invalid(
                "dt",
                format!("must be positive, got {dt}"),
            ));
        }
        if !(t_max >= dt && t_max.is_finite()) {
            return Err(HydroError::invalid(
                "t_max",
                format!("must be at least dt = {dt} s, got {t_max}"),
            ));
        }
        let high = *rad
            .omega
            .last()
            .ok_or_else(|| HydroError::invalid("radiation data", "no frequencies"))?;
        if high > std::f64::consts::PI / dt {
            return Err(HydroError::invalid(
                "dt",
                format!(
                    "must be below pi / {high} = {} s to cover the tabulated frequencies",
                    std::f64::consts::PI / high
                ),
            ));
        }
        let mut n = (t_max / dt).ceil() as usize;
        if n.is_multiple_of(2) {
            n += 1;
        }
        let n = 2 * next_smooth(((n - 1) / 2).max(1)) + 1;
        let d_omega = std::f64::consts::PI / ((n - 1) as f64 * dt);
        let len = 2 * (n - 1);
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(len);
        let mut input = fft.make_input_vec();
        let mut spectrum = fft.make_output_vec();
        let mut values = vec![Matrix6::zeros(); n];
        for i in 0..6 {
            for j in 0..6 {
                // DCT-I through the even extension [x0, x1 .. x_{n-1}, x_{n-2} .. x1].
                for k in 0..n {
                    input[k] = damping_at(rad, k as f64 * d_omega, i, j);
                }
                if input[..n].iter().all(|&x| x == 0.0) {
                    continue;
                }
                for k in 1..n - 1 {
                    input[len - k] = input[k];
                }
                fft.process(&mut input, &mut spectrum)
                    .map_err(|e| HydroError::Numerical {
                        what: "kernel cosine transform".into(),
                        reason: e.to_string(),
                    })?;
                for (m, v) in values.iter_mut().enumerate() {
                    v[(i, j)] = spectrum[m].re * d_omega / std::f64::consts::PI;
                }
            }
        }
        Ok(RadiationKernel { dt, values })
    }

    /// Duration covered, `(len - 1) dt` (s).
    pub fn duration(&self) -> f64 {
        (self.values.len().saturating_sub(1)) as f64 * self.dt
    }

    /// `K(t)` by linear interpolation between samples; zero beyond the last sample.
    pub fn at(&self, t: f64) -> Matrix6<f64> {
        if t < 0.0 || t > self.duration() {
            return Matrix6::zeros();
        }
        let x = t / self.dt;
        let k = (x.floor() as usize).min(self.values.len() - 1);
        if k + 1 >= self.values.len() {
            return self.values[k];
        }
        let s = x - k as f64;
        self.values[k] * (1.0 - s) + self.values[k + 1] * s
    }

    /// The same kernel sampled at another step `dt` over the same duration (linear interpolation).
    pub fn resampled(&self, dt: f64) -> Result<Self, HydroError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(HydroError::invalid(
                "dt",
                format!("must be positive, got {dt}"),
            ));
        }
        let n = (self.duration() / dt + 1e-9).floor() as usize + 1;
        Ok(RadiationKernel {
            dt,
            values: (0..n).map(|k| self.at(k as f64 * dt)).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hydrodyn_sizing_gives_4801_samples_for_60_s_at_0p0125_s() {
        assert_eq!(next_smooth(2400), 2400);
        assert_eq!(next_smooth(11), 12);
        assert_eq!(next_smooth(1), 1);
    }

    /// For a Lorentzian-free analytic case: B(omega) = b0 for omega <= W (zero above) gives
    /// K(t) = (2 b0 / pi) sin(W t) / t. The trapezoid/DCT must reproduce it closely.
    #[test]
    fn boxcar_damping_gives_the_sinc_kernel() {
        let b0 = 3.0e5;
        let w_max = 4.0;
        let omega: Vec<f64> = (1..=400).map(|k| k as f64 * 0.01).collect();
        let mut damping = vec![Matrix6::zeros(); omega.len()];
        for d in &mut damping {
            d[(2, 2)] = b0;
        }
        let rad = RadiationData {
            omega,
            added_mass: vec![Matrix6::zeros(); 400],
            damping,
            added_mass_inf: None,
            added_mass_zero: None,
        };
        let k = RadiationKernel::from_damping(
            &rad,
            &KernelSettings {
                t_max: 60.0,
                dt: 0.05,
            },
        )
        .unwrap();
        // Linear ramp 0 -> b0 on [0, 0.01] removes b0 * 0.005 of area: exact integral of the
        // tabulated piecewise-linear B is then compared, not the ideal boxcar.
        let exact = |t: f64| {
            let (a, w1) = (0.01, w_max);
            // int_0^a (b0 w / a) cos(w t) dw + int_a^w1 b0 cos(w t) dw
            let ramp = if t == 0.0 {
                b0 * a / 2.0
            } else {
                b0 / a * ((a * t).cos() - 1.0 + a * t * (a * t).sin()) / (t * t)
            };
            let flat = if t == 0.0 {
                b0 * (w1 - a)
            } else {
                b0 * ((w1 * t).sin() - (a * t).sin()) / t
            };
            2.0 / std::f64::consts::PI * (ramp + flat)
        };
        let k0 = exact(0.0);
        let mut worst: f64 = 0.0;
        for (n, v) in k.values.iter().enumerate().take(400) {
            let t = n as f64 * k.dt;
            worst = worst.max((v[(2, 2)] - exact(t)).abs() / k0);
        }
        // The grid has d_omega = pi / 60 = 0.052 rad/s, so the jump at W is resolved only to
        // the trapezoid accuracy: errors of order d_omega / W.
        assert!(worst < 2e-2, "worst relative error {worst}");
        assert!((k.values[0][(2, 2)] - k0).abs() / k0 < 1e-2);
    }
}
