//! Discrete filters at the controller step, as ROSCO implements them.
//!
//! Every filter is the bilinear (Tustin) discretisation `s = (2/T) (z - 1)/(z + 1)` of a
//! continuous prototype (thesis Table 2.2):
//!
//! | filter | prototype `H(s)` |
//! |---|---|
//! | [`SecondOrderSection::low_pass_1`] | `wc / (s + wc)` |
//! | [`SecondOrderSection::low_pass_2`] | `wc^2 / (s^2 + 2 zeta wc s + wc^2)` |
//! | [`SecondOrderSection::high_pass_1`] | `s / (s + wc)` |
//! | [`SecondOrderSection::notch`] | `(s^2 + 2 beta_num wn s + wn^2) / (s^2 + 2 beta_den wn s + wn^2)` |
//!
//! so the discrete response at `w` equals the prototype's at the warped frequency
//! `(2/T) tan(w T / 2)`, which is what the tests check. The coefficient formulas are ROSCO's
//! (`Filters.f90`), including its reset convention: on reset both the input and the output
//! memories are set to one value (for a high-pass filter this is not its steady state, but it is
//! what ROSCO does, and equivalence with the library needs it).

use num_complex::Complex64;

/// The continuous prototype a discrete filter was built from.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Prototype {
    /// `wc / (s + wc)`.
    LowPass1 { corner: f64 },
    /// `wc^2 / (s^2 + 2 zeta wc s + wc^2)`.
    LowPass2 { corner: f64, damping: f64 },
    /// `s / (s + wc)`.
    HighPass1 { corner: f64 },
    /// `(s^2 + 2 beta_num wn s + wn^2) / (s^2 + 2 beta_den wn s + wn^2)`.
    Notch {
        frequency: f64,
        beta_num: f64,
        beta_den: f64,
    },
}

impl Prototype {
    /// The continuous frequency response `H(j w)`.
    pub fn response(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        match *self {
            Prototype::LowPass1 { corner } => corner / (s + corner),
            Prototype::LowPass2 { corner, damping } => {
                let w2 = corner * corner;
                w2 / (s * s + 2.0 * damping * corner * s + w2)
            }
            Prototype::HighPass1 { corner } => s / (s + corner),
            Prototype::Notch {
                frequency,
                beta_num,
                beta_den,
            } => {
                let w2 = frequency * frequency;
                (s * s + 2.0 * beta_num * frequency * s + w2)
                    / (s * s + 2.0 * beta_den * frequency * s + w2)
            }
        }
    }
}

/// A discrete filter of order at most two. The coefficients are ROSCO's, stored in the generic
/// form `y_k = (b0 x_k + b1 x_{k-1} + b2 x_{k-2} - a1 y_{k-1} - a2 y_{k-2}) / a0`, but each kind is
/// evaluated with ROSCO's own expression and operation order, so that the native controller and
/// the compiled library round alike (a rounding residual can flip ROSCO's discrete logic, e.g.
/// the estimator's operating flag when the pitch returns to fine pitch).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SecondOrderSection {
    b: [f64; 3],
    a: [f64; 3],
    x1: f64,
    x2: f64,
    y1: f64,
    y2: f64,
    dt: f64,
    prototype: Prototype,
}

impl SecondOrderSection {
    fn from_coefficients(b: [f64; 3], a: [f64; 3], dt: f64, prototype: Prototype) -> Self {
        SecondOrderSection {
            b,
            a,
            x1: 0.0,
            x2: 0.0,
            y1: 0.0,
            y2: 0.0,
            dt,
            prototype,
        }
    }

    /// First-order low pass `wc/(s + wc)` (ROSCO `LPFilter`); `corner` in rad/s, `dt` in s.
    pub fn low_pass_1(corner: f64, dt: f64) -> Self {
        let cdt = corner * dt;
        // ROSCO: a1 = 2 + wc T, a0 = wc T - 2, b1 = b0 = wc T; stored as (b0, b1) / (a0, a1).
        Self::from_coefficients(
            [cdt, cdt, 0.0],
            [2.0 + cdt, cdt - 2.0, 0.0],
            dt,
            Prototype::LowPass1 { corner },
        )
    }

    /// Second-order low pass (ROSCO `SecLPFilter`).
    pub fn low_pass_2(corner: f64, damping: f64, dt: f64) -> Self {
        let w2t2 = (dt * dt) * (corner * corner);
        let two_w2t2 = (2.0 * (dt * dt)) * (corner * corner);
        let zeta_term = 4.0 * damping * corner * dt;
        Self::from_coefficients(
            [w2t2, two_w2t2, w2t2],
            [
                w2t2 + 4.0 + zeta_term,
                two_w2t2 - 8.0,
                w2t2 + 4.0 - zeta_term,
            ],
            dt,
            Prototype::LowPass2 { corner, damping },
        )
    }

    /// First-order high pass `s/(s + wc)` (ROSCO `HPFilter`).
    pub fn high_pass_1(corner: f64, dt: f64) -> Self {
        let k = 2.0 / dt;
        let g = k / (corner + k);
        Self::from_coefficients(
            [g, -g, 0.0],
            [1.0, (corner - k) / (corner + k), 0.0],
            dt,
            Prototype::HighPass1 { corner },
        )
    }

    /// Notch (ROSCO `NotchFilter`): `frequency` in rad/s; `beta_num` sets the width, `beta_den`
    /// the depth (`beta_num = 0` gives a zero gain at `frequency`).
    pub fn notch(frequency: f64, beta_num: f64, beta_den: f64, dt: f64) -> Self {
        let k = 2.0 / dt;
        let (k2, w2) = (k * k, frequency * frequency);
        let den = k2 + 2.0 * frequency * beta_den * k + w2;
        Self::from_coefficients(
            [
                (k2 + 2.0 * frequency * beta_num * k + w2) / den,
                (2.0 * w2 - 2.0 * k2) / den,
                (k2 - 2.0 * frequency * beta_num * k + w2) / den,
            ],
            [
                1.0,
                (2.0 * w2 - 2.0 * k2) / den,
                (k2 - 2.0 * frequency * beta_den * k + w2) / den,
            ],
            dt,
            Prototype::Notch {
                frequency,
                beta_num,
                beta_den,
            },
        )
    }

    /// Sets the input and output memories to `value` (ROSCO's reset on the first call).
    pub fn reset(&mut self, value: f64) {
        self.x1 = value;
        self.x2 = value;
        self.y1 = value;
        self.y2 = value;
    }

    /// Filters one sample.
    pub fn step(&mut self, x: f64) -> f64 {
        let [b0, b1, b2] = self.b;
        let [a0, a1, a2] = self.a;
        let y = match self.prototype {
            // ROSCO: 1/a1 (-a0 y1 + b1 x + b0 x1)
            Prototype::LowPass1 { .. } => 1.0 / a0 * (-a1 * self.y1 + b0 * x + b1 * self.x1),
            // ROSCO: 1/a2 (b2 x + b1 x1 + b0 x2 - a1 y1 - a0 y2)
            Prototype::LowPass2 { .. } => {
                1.0 / a0 * (b0 * x + b1 * self.x1 + b2 * self.x2 - a1 * self.y1 - a2 * self.y2)
            }
            // ROSCO: K/(wc+K) x - K/(wc+K) x1 - (wc-K)/(wc+K) y1
            Prototype::HighPass1 { .. } => b0 * x - b0 * self.x1 - a1 * self.y1,
            Prototype::Notch { .. } => {
                b0 * x + b1 * self.x1 + b2 * self.x2 - a1 * self.y1 - a2 * self.y2
            }
        };
        self.x2 = self.x1;
        self.x1 = x;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }

    /// ROSCO's calling convention in one call: reset to `initial` first when `reset` is true.
    pub fn step_or_reset(&mut self, x: f64, reset: bool, initial: f64) -> f64 {
        if reset {
            self.reset(initial);
        }
        self.step(x)
    }

    /// The last output.
    pub fn output(&self) -> f64 {
        self.y1
    }

    /// The continuous prototype.
    pub fn prototype(&self) -> Prototype {
        self.prototype
    }

    /// Sample period (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The discrete response `H(e^{j w T})` from the coefficients.
    pub fn discrete_response(&self, omega: f64) -> Complex64 {
        let zi = Complex64::from_polar(1.0, -omega * self.dt);
        let num = self.b[0] + self.b[1] * zi + self.b[2] * zi * zi;
        let den = self.a[0] + self.a[1] * zi + self.a[2] * zi * zi;
        num / den
    }

    /// The frequency at which the prototype's response equals the discrete response at `omega`
    /// (bilinear-transform warping), rad/s.
    pub fn warped_frequency(&self, omega: f64) -> f64 {
        2.0 / self.dt * (omega * self.dt / 2.0).tan()
    }
}

/// ROSCO's discrete PI controller with output and integrator saturation (`PIController`):
/// `I_k = sat(I_{k-1} + T ki e_k)`, `u_k = sat(kp e_k + I_k)`. The anti-windup is the clamp of
/// the integrator itself to the output limits.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PiController {
    /// Integral term.
    pub integral: f64,
}

impl PiController {
    /// One step; on `reset` the integrator is set to `initial` and `initial` is returned.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        error: f64,
        kp: f64,
        ki: f64,
        min: f64,
        max: f64,
        dt: f64,
        initial: f64,
        reset: bool,
    ) -> f64 {
        if reset {
            self.integral = initial;
            return initial;
        }
        self.integral = saturate(self.integral + dt * ki * error, min, max);
        saturate(kp * error + self.integral, min, max)
    }
}

/// ROSCO's rate limiter (`ratelimit`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RateLimiter {
    /// The last output.
    pub last: f64,
}

impl RateLimiter {
    /// One step; on `reset` the output is `reset_value`.
    pub fn step(
        &mut self,
        x: f64,
        min_rate: f64,
        max_rate: f64,
        dt: f64,
        reset: bool,
        reset_value: f64,
    ) -> f64 {
        if reset {
            self.last = reset_value;
            return reset_value;
        }
        let rate = saturate((x - self.last) / dt, min_rate, max_rate);
        self.last += rate * dt;
        self.last
    }
}

/// `min(max(x, lo), hi)` in ROSCO's order (the upper limit wins when `lo > hi`).
pub fn saturate(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

#[cfg(test)]
#[allow(clippy::approx_constant)] // Table 2.2 values, not pi/2
mod tests {
    use super::*;

    /// Gain and phase of the filter's steady response to a sinusoid, by least squares over whole
    /// periods after the transient has died out: an independent measurement of the response.
    fn measured_response(filter: &mut SecondOrderSection, omega: f64) -> Complex64 {
        let dt = filter.dt();
        let period_steps = (2.0 * std::f64::consts::PI / omega / dt).round() as usize;
        // 2000 s settles every prototype tested here (slowest time constant 96 s).
        let settle = (2000.0 / dt) as usize;
        filter.reset(0.0);
        // normal equations of y = p sin(wt) + q cos(wt)
        let (mut sss, mut scc, mut ssc, mut sys, mut syc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let total = settle + 4 * period_steps.max(100);
        for k in 0..total {
            let t = k as f64 * dt;
            let (sn, cs) = (omega * t).sin_cos();
            let y = filter.step(sn);
            if k >= settle {
                sss += sn * sn;
                scc += cs * cs;
                ssc += sn * cs;
                sys += y * sn;
                syc += y * cs;
            }
        }
        let det = sss * scc - ssc * ssc;
        let p = (sys * scc - syc * ssc) / det;
        let q = (syc * sss - sys * ssc) / det;
        // y = |H| sin(wt + phi) = |H| cos(phi) sin + |H| sin(phi) cos
        Complex64::new(p, q)
    }

    fn check(mut filter: SecondOrderSection, omegas: &[f64]) {
        for &w in omegas {
            let measured = measured_response(&mut filter, w);
            let warped = filter.prototype().response(filter.warped_frequency(w));
            let discrete = filter.discrete_response(w);
            let err = (measured - warped).norm();
            assert!(
                err < 2e-3 * warped.norm().max(1e-2),
                "{:?} at {w} rad/s: measured {measured}, analytic {warped}",
                filter.prototype()
            );
            assert!(
                (discrete - warped).norm() < 1e-8 * warped.norm().max(1e-3),
                "coefficients are not the Tustin map of the prototype: {discrete} vs {warped}"
            );
            // At the frequencies of interest (w T << 1) warping is negligible: the discrete filter
            // is the continuous one of thesis Table 2.2 (away from a notch zero, where the tiny
            // frequency shift of the warping is a large relative change).
            if w * filter.dt() < 0.05 && warped.norm() > 0.1 {
                let unwarped = filter.prototype().response(w);
                assert!((warped - unwarped).norm() < 1e-3 * unwarped.norm().max(1e-2));
            }
        }
    }

    const DT: f64 = 0.0125;

    #[test]
    fn low_pass_1_matches_its_prototype_table_2_2() {
        check(
            SecondOrderSection::low_pass_1(1.5708, DT),
            &[0.1, 1.0, 1.5708, 5.0, 30.0],
        );
        check(
            SecondOrderSection::low_pass_1(0.6283, DT),
            &[0.1, 0.6283, 3.0],
        );
        let f = SecondOrderSection::low_pass_1(1.5708, DT);
        // -3 dB at the corner
        assert!(
            (f.prototype().response(1.5708).norm() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12
        );
    }

    #[test]
    fn low_pass_2_matches_its_prototype_table_2_2() {
        check(
            SecondOrderSection::low_pass_2(0.55, 1.0, DT),
            &[0.05, 0.3, 0.55, 2.0, 10.0],
        );
        check(
            SecondOrderSection::low_pass_2(1.5708, 0.3, DT),
            &[0.5, 1.5708, 4.0],
        );
    }

    #[test]
    fn high_pass_1_matches_its_prototype_table_2_2() {
        check(
            SecondOrderSection::high_pass_1(0.0104, DT),
            &[0.005, 0.0104, 0.1, 1.0],
        );
    }

    #[test]
    fn notch_matches_its_prototype_and_rejects_its_frequency() {
        let wn = 3.355;
        check(
            SecondOrderSection::notch(wn, 0.0, 0.25, DT),
            &[0.5, 2.0, wn, 5.0, 20.0],
        );
        let mut f = SecondOrderSection::notch(wn, 0.0, 0.25, DT);
        let at_notch = f
            .discrete_response(2.0 * (wn * DT / 2.0).atan() / DT)
            .norm();
        assert!(at_notch < 1e-12);
        assert!(measured_response(&mut f, wn).norm() < 1e-3);
    }

    #[test]
    fn filters_pass_constants_as_their_dc_gain() {
        for (mut f, dc) in [
            (SecondOrderSection::low_pass_1(1.0, DT), 1.0),
            (SecondOrderSection::low_pass_2(1.0, 0.7, DT), 1.0),
            (SecondOrderSection::notch(3.0, 0.1, 0.3, DT), 1.0),
            (SecondOrderSection::high_pass_1(0.5, DT), 0.0),
        ] {
            f.reset(0.0);
            let mut y = 0.0;
            for _ in 0..20000 {
                y = f.step(2.5);
            }
            assert!((y - 2.5 * dc).abs() < 1e-9, "{:?}: {y}", f.prototype());
        }
    }

    #[test]
    fn pi_integrator_is_clamped_so_it_recovers_at_once_anti_windup() {
        let mut pi = PiController::default();
        // A long positive error saturates the output at 1; the integrator is held at 1, so the
        // moment the error changes sign the output leaves the limit (no wind-up to unwind).
        for _ in 0..10000 {
            pi.step(1.0, 0.0, 1.0, -1.0, 1.0, 0.01, 0.0, false);
        }
        assert_eq!(pi.integral, 1.0);
        let u = pi.step(-1.0, 0.0, 1.0, -1.0, 1.0, 0.01, 0.0, false);
        assert!((u - 0.99).abs() < 1e-12);
        // the integral of a constant error: ki e t
        let mut pi = PiController::default();
        pi.step(0.0, 2.0, 3.0, -100.0, 100.0, 0.01, 0.5, true);
        let mut u = 0.0;
        for _ in 0..100 {
            u = pi.step(0.2, 2.0, 3.0, -100.0, 100.0, 0.01, 0.0, false);
        }
        assert!((u - (0.5 + 3.0 * 0.2 * 1.0 + 2.0 * 0.2)).abs() < 1e-12);
    }

    #[test]
    fn rate_limiter_bounds_the_slope() {
        let mut rl = RateLimiter::default();
        rl.step(0.0, -0.1, 0.2, 0.01, true, 0.0);
        let y: Vec<f64> = (0..10)
            .map(|_| rl.step(1.0, -0.1, 0.2, 0.01, false, 0.0))
            .collect();
        assert!((y[9] - 10.0 * 0.2 * 0.01).abs() < 1e-12);
        let down = rl.step(-5.0, -0.1, 0.2, 0.01, false, 0.0);
        assert!((y[9] - down - 0.1 * 0.01).abs() < 1e-12);
    }
}
