//! Irregular long-crested waves and first-order excitation (thesis Eq. 2.5).
//!
//! A sea state is a sum of components with complex amplitudes `A_k` at frequencies `w_k`
//! (WAMIT/HydroDyn phase convention `exp(+i w t)`):
//!
//! ```text
//!   eta(t) = Re sum_k A_k exp(i w_k t)                     elevation at the platform origin
//!   F_e(t) = Re sum_k A_k X(w_k, beta) exp(i w_k t)        first-order excitation (Eq. 2.5)
//! ```
//!
//! with `X` the `.3` excitation per unit amplitude, linearly interpolated in `w` (complex,
//! component-wise; constant below the lowest tabulated frequency, as HydroDyn extends it to
//! `w = 0`; zero above the highest). Random-phase synthesis from a one-sided spectrum `S(w)`:
//! `|A_k| = sqrt(2 S(w_k) dw)`, phases uniform on `[0, 2 pi)` from a seeded generator.
//!
//! JONSWAP spectrum (IEC 61400-3 / HydroDyn form, `w_p = 2 pi / T_p`):
//!
//! ```text
//!   S(w) = 5/16 Hs^2 w_p^4 w^-5 exp(-5/4 (w_p/w)^4) (1 - 0.287 ln gamma)
//!          * gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)),   sigma = 0.07 (w <= w_p), 0.09 (w > w_p)
//! ```
//!
//! with the IEC default `gamma = 5` for `Tp/sqrt(Hs) <= 3.6`, `exp(5.75 - 1.15 Tp/sqrt(Hs))` up
//! to 5, and 1 above.

use nalgebra::{Complex, Vector6};
use rand::{Rng, SeedableRng};

use crate::error::HydroError;
use crate::wamit::ExcitationData;

/// JONSWAP sea state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jonswap {
    /// Significant wave height (m).
    pub hs: f64,
    /// Peak period (s).
    pub tp: f64,
    /// Peak-shape factor; `None` for the IEC default from `Hs` and `Tp`.
    pub gamma: Option<f64>,
}

impl Jonswap {
    /// The peak-shape factor in use.
    pub fn peak_shape(&self) -> f64 {
        if let Some(g) = self.gamma {
            return g;
        }
        let r = self.tp / self.hs.sqrt();
        if r <= 3.6 {
            5.0
        } else if r >= 5.0 {
            1.0
        } else {
            (5.75 - 1.15 * r).exp()
        }
    }

    /// One-sided spectral density `S(w)` (m^2 s / rad).
    pub fn density(&self, omega: f64) -> f64 {
        if omega <= 0.0 {
            return 0.0;
        }
        let wp = 2.0 * std::f64::consts::PI / self.tp;
        let gamma = self.peak_shape();
        let sigma = if omega <= wp { 0.07 } else { 0.09 };
        let r = (-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
        5.0 / 16.0
            * self.hs
            * self.hs
            * wp.powi(4)
            * omega.powi(-5)
            * (-1.25 * (wp / omega).powi(4)).exp()
            * (1.0 - 0.287 * gamma.ln())
            * gamma.powf(r)
    }

    fn validate(&self) -> Result<(), HydroError> {
        if !(self.hs > 0.0 && self.hs.is_finite()) {
            return Err(HydroError::invalid(
                "hs",
                format!("must be positive, got {}", self.hs),
            ));
        }
        if !(self.tp > 0.0 && self.tp.is_finite()) {
            return Err(HydroError::invalid(
                "tp",
                format!("must be positive, got {}", self.tp),
            ));
        }
        if let Some(g) = self.gamma
            && !(g >= 1.0 && g.is_finite())
        {
            return Err(HydroError::invalid(
                "gamma",
                format!("must be >= 1, got {g}"),
            ));
        }
        Ok(())
    }
}

/// A sum of wave components: `eta(t) = Re sum A_k exp(i w_k t)`.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveTrain {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Complex amplitudes (m).
    pub amplitude: Vec<Complex<f64>>,
}

impl WaveTrain {
    /// Random-phase synthesis of `spectrum` on `w_k = k dw` inside `[omega_min, omega_max]`
    /// (rad/s), seeded. The record repeats after `2 pi / dw` seconds.
    pub fn random_phase(
        spectrum: &Jonswap,
        omega_min: f64,
        omega_max: f64,
        d_omega: f64,
        seed: u64,
    ) -> Result<Self, HydroError> {
        spectrum.validate()?;
        if !(d_omega > 0.0 && omega_min >= 0.0 && omega_max > omega_min && omega_max.is_finite()) {
            return Err(HydroError::invalid(
                "frequency band",
                format!(
                    "need 0 <= min < max and dw > 0, got [{omega_min}, {omega_max}], {d_omega}"
                ),
            ));
        }
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let first = (omega_min / d_omega).ceil().max(1.0) as usize;
        let last = (omega_max / d_omega).floor() as usize;
        let (mut omega, mut amplitude) = (Vec::new(), Vec::new());
        for k in first..=last {
            let w = k as f64 * d_omega;
            let phase: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            omega.push(w);
            amplitude.push(Complex::from_polar(
                (2.0 * spectrum.density(w) * d_omega).sqrt(),
                phase,
            ));
        }
        Ok(WaveTrain { omega, amplitude })
    }

    /// Elevation at the origin (m) from the phasors `exp(i w_k t)` of [`phasors`].
    pub fn elevation_from_phasors(&self, phasors: &[Complex<f64>]) -> f64 {
        real_dot(&self.amplitude, phasors)
    }

    /// Elevation at the origin (m).
    pub fn elevation(&self, t: f64) -> f64 {
        self.omega
            .iter()
            .zip(&self.amplitude)
            .map(|(w, a)| (a * Complex::from_polar(1.0, w * t)).re)
            .sum()
    }

    /// First-order excitation of this sea for waves travelling in direction `heading` (rad).
    pub fn excitation(
        &self,
        table: &ExcitationData,
        heading: f64,
    ) -> Result<ExcitationTrain, HydroError> {
        let x = table.at_heading(heading)?;
        let w = &table.omega;
        let interp = |omega: f64| -> Vector6<Complex<f64>> {
            if omega <= w[0] {
                return x[0];
            }
            if omega > w[w.len() - 1] {
                return Vector6::zeros();
            }
            let upper = w.partition_point(|&v| v < omega);
            let s = (omega - w[upper - 1]) / (w[upper] - w[upper - 1]);
            x[upper - 1] * Complex::new(1.0 - s, 0.0) + x[upper] * Complex::new(s, 0.0)
        };
        Ok(ExcitationTrain {
            omega: self.omega.clone(),
            force: self
                .omega
                .iter()
                .zip(&self.amplitude)
                .map(|(&om, a)| interp(om) * *a)
                .collect(),
        })
    }
}

/// `exp(i w_k t)` for every frequency, into `out` (resized).
pub fn phasors(omega: &[f64], t: f64, out: &mut Vec<Complex<f64>>) {
    out.clear();
    out.extend(omega.iter().map(|w| {
        let (s, c) = (w * t).sin_cos();
        Complex::new(c, s)
    }));
}

/// [`phasors`] for a sequence of times, cheaply: a time one step `h` after the last one is
/// reached by multiplying with the cached `exp(i w_k h)` instead of evaluating `sin`/`cos` for
/// every component (re-anchored on exact values every 256 steps; the recurrence adds about
/// 1e-14 relative error per step). A step counts as `h` when it differs from it by less than
/// `1e-9 h`, and two times within `1e-13 |t|` as the same (times accumulated by the integrator
/// carry rounding of their magnitude); the last two times are kept. The cached values depend on
/// the times asked for before (the recurrence), so the cache is part of a checkpoint (serde).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct PhasorCache {
    omega: Vec<f64>,
    /// `(t, serial, exp(i w t))`, newest last.
    entries: Vec<(f64, u64, Vec<Complex<f64>>)>,
    /// `(h, exp(i w h))`.
    step: Option<(f64, Vec<Complex<f64>>)>,
    since_exact: u32,
    /// Serial number of the next entry: an entry never changes, so equal serials mean equal
    /// phasors, bit for bit.
    next_serial: u64,
    /// Evaluations with `sin`/`cos` (for tests).
    exact_evaluations: usize,
}

impl PhasorCache {
    pub fn new(omega: Vec<f64>) -> Self {
        PhasorCache {
            omega,
            ..Default::default()
        }
    }

    /// The frequencies `w_k` (rad/s).
    pub fn frequencies(&self) -> &[f64] {
        &self.omega
    }

    /// `exp(i w_k t)` for every frequency.
    pub fn at(&mut self, t: f64) -> &[Complex<f64>] {
        self.entry(t).1
    }

    /// [`Self::at`] with the serial number of the cached entry returned: results computed from
    /// the phasors of one serial number are the same whichever of the (nearly equal) times that
    /// map to it they were asked for, so they may be cached under it.
    pub fn entry(&mut self, t: f64) -> (u64, &[Complex<f64>]) {
        // The same instant reached through different sums (n h or accumulated steps) differs in
        // the last bits: within 1e-13 |t| it is the same time (phase error below 1e-12 rad).
        let same = |te: f64| (te - t).abs() <= 1e-13 * t.abs().max(1.0);
        if let Some(k) = self.entries.iter().position(|(te, _, _)| same(*te)) {
            let (_, serial, p) = &self.entries[k];
            return (*serial, p);
        }
        // The buffer of the entry that is dropped is reused for the new one.
        let mut next = if self.entries.len() == 2 {
            std::mem::take(&mut self.entries[0].2)
        } else {
            Vec::new()
        };
        match (self.entries.last(), &self.step) {
            (Some((tl, _, el)), Some((h, r)))
                if self.since_exact < 256 && ((t - tl) - h).abs() <= 1e-9 * h.abs() =>
            {
                self.since_exact += 1;
                next.clear();
                next.extend(el.iter().zip(r).map(|(a, b)| a * b));
            }
            (last, _) => {
                self.exact_evaluations += 1;
                if let Some((tl, _, _)) = last {
                    let h = t - tl;
                    let mut r = Vec::new();
                    phasors(&self.omega, h, &mut r);
                    self.step = Some((h, r));
                }
                self.since_exact = 0;
                phasors(&self.omega, t, &mut next);
            }
        }
        if self.entries.len() == 2 {
            self.entries.remove(0);
        }
        let serial = self.next_serial;
        self.next_serial += 1;
        self.entries.push((t, serial, next));
        let (_, serial, p) = &self.entries[self.entries.len() - 1];
        (*serial, p)
    }
}

/// The integer frequency grid of `omega`: `(dw, m)` with `omega_k = m_k dw` to 1e-10 relative
/// for every component (ascending, positive frequencies), as SeaState's inverse FFT and
/// [`WaveTrain::random_phase`] build a sea; `None` when the frequencies are not on one.
pub fn frequency_grid(omega: &[f64]) -> Option<(f64, Vec<usize>)> {
    if omega.is_empty() || omega.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
        return None;
    }
    let mut spacing = omega[0];
    for p in omega.windows(2) {
        let d = p[1] - p[0];
        if !(d > 0.0) {
            return None;
        }
        spacing = spacing.min(d);
    }
    let m: Vec<f64> = omega.iter().map(|w| (w / spacing).round()).collect();
    if m.iter().any(|m| *m < 1.0) {
        return None;
    }
    let dw = grid_step(omega, &m, 1e-10)?;
    Some((dw, m.iter().map(|m| *m as usize).collect()))
}

/// The step `dw` of `omega_k = m_k dw`, fitted by least squares over all components (the
/// spacing of one pair carries its rounding), when every component is within `tolerance`
/// relative of it; `None` otherwise.
pub(crate) fn grid_step(omega: &[f64], m: &[f64], tolerance: f64) -> Option<f64> {
    let dw =
        m.iter().zip(omega).map(|(m, w)| m * w).sum::<f64>() / m.iter().map(|m| m * m).sum::<f64>();
    m.iter()
        .zip(omega)
        .all(|(m, w)| (w - m * dw).abs() <= tolerance * w)
        .then_some(dw)
}

/// The coefficients `c_k` of one signal `Re sum_k c_k exp(i w_k t)` on a train's frequencies.
pub type Signal = Vec<Complex<f64>>;

/// Linear functionals of a wave train, `x_c(t) = Re sum_k c_{c,k} exp(i w_k t)` (the excitation
/// loads, the elevation, the fluid velocity at a fixed point, ...), precomputed at the times
/// `t_n = n dt` of a run by one inverse real FFT per signal, as SeaState precomputes its wave
/// record (but sampled at the time step itself, so no interpolation in time).
///
/// When the frequencies are on an integer grid `w_k = m_k dw` and `M = 2 pi / (dw dt)` is an
/// integer (to 1e-12), `exp(i w_k n dt) = exp(2 pi i m_k n / M)` exactly and the record is
/// `x_c(t_n) = Re sum_m X_{c,m} exp(2 pi i m n / M)` with `X_{c,m_k} = c_{c,k}`: an `M`-point
/// inverse DFT, equal to the direct sum to rounding, at `O(M log M)` per signal instead of
/// `O(K)` per signal and time step (`K` components; 2177 for the 3b sea, `M` = 288 000 for
/// 3600 s at 0.0125 s: the direct sums were a fifth of a floating turbine's run time).
#[derive(Clone, Debug)]
pub struct WaveRecord {
    dt: f64,
    channels: usize,
    len: usize,
    /// `samples[n * channels + c] = x_c(n dt)`.
    samples: Vec<f64>,
}

/// Longest inverse FFT a record is built with (a 32 MB spectrum; beyond, the direct sums).
const MAX_RECORD_FFT: usize = 1 << 22;

impl WaveRecord {
    /// The record of the signals with `coefficients[c][k]` (on the frequencies `omega`) at
    /// `t = n dt`, `n = 0 ..= ceil(t_end / dt) + 1`; `None` when the frequencies are not on a
    /// grid commensurate with `dt` (see the type's documentation), or above the Nyquist
    /// frequency `pi / dt`, or the FFT would be longer than 2^22.
    pub fn build(
        omega: &[f64],
        coefficients: &[Vec<Complex<f64>>],
        dt: f64,
        t_end: f64,
    ) -> Option<WaveRecord> {
        if !(dt > 0.0 && t_end >= 0.0 && t_end.is_finite())
            || coefficients.iter().any(|c| c.len() != omega.len())
        {
            return None;
        }
        let (dw, m) = frequency_grid(omega)?;
        let periods = std::f64::consts::TAU / (dw * dt);
        let fft_len = periods.round();
        if !((periods - fft_len).abs() <= 1e-12 * fft_len)
            || fft_len > MAX_RECORD_FFT as f64
            || fft_len < 2.0
        {
            return None;
        }
        let fft_len = fft_len as usize;
        if m.iter().any(|&mk| 2 * mk >= fft_len) {
            return None;
        }
        let len = ((t_end / dt).ceil() as usize + 2).min(fft_len);
        let channels = coefficients.len();
        let mut samples = vec![0.0; len * channels];
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let inverse = planner.plan_fft_inverse(fft_len);
        let mut spectrum = inverse.make_input_vec();
        let mut signal = inverse.make_output_vec();
        let mut scratch = inverse.make_scratch_vec();
        for (c, coefficient) in coefficients.iter().enumerate() {
            spectrum
                .iter_mut()
                .for_each(|v| *v = Complex::new(0.0, 0.0));
            // The real inverse transform sums the Hermitian spectrum: bin m and its mirror
            // M - m give 2 Re(X_m exp(...)), hence X_m = c / 2.
            for (&mk, ck) in m.iter().zip(coefficient) {
                spectrum[mk] += ck * 0.5;
            }
            inverse
                .process_with_scratch(&mut spectrum, &mut signal, &mut scratch)
                .ok()?;
            for (n, x) in signal[..len].iter().enumerate() {
                samples[n * channels + c] = *x;
            }
        }
        Some(WaveRecord {
            dt,
            channels,
            len,
            samples,
        })
    }

    /// The signals at `t` when `t` is a sample time of the record (within `1e-9 dt`, the
    /// tolerance within which the phasor recurrence counts a step as one step), else `None`.
    pub fn at(&self, t: f64) -> Option<&[f64]> {
        let n = (t / self.dt).round();
        if !(n >= 0.0 && n < self.len as f64 && (t - n * self.dt).abs() <= 1e-9 * self.dt) {
            return None;
        }
        let n = n as usize;
        Some(&self.samples[n * self.channels..(n + 1) * self.channels])
    }

    /// Number of signals.
    pub fn channels(&self) -> usize {
        self.channels
    }
}

/// `Re sum_k c_k p_k`.
fn real_dot(c: &[Complex<f64>], p: &[Complex<f64>]) -> f64 {
    c.iter()
        .zip(p)
        .map(|(a, b)| a.re * b.re - a.im * b.im)
        .sum()
}

/// Wavenumber `k` (rad/m) of the finite-depth dispersion relation `w^2 = g k tanh(k h)`
/// (Newton iteration from the deep-water value; `h` in m, `w` in rad/s).
pub fn wavenumber(omega: f64, g: f64, depth: f64) -> f64 {
    if !(omega > 0.0) {
        return 0.0;
    }
    let w2 = omega * omega;
    // Deep- or shallow-water start, whichever is larger (both bound the root from below).
    let mut k = (w2 / g).max(omega / (g * depth).sqrt());
    for _ in 0..50 {
        let th = (k * depth).tanh();
        let f = g * k * th - w2;
        let df = g * th + g * k * depth * (1.0 - th * th);
        let step = f / df;
        k -= step;
        if step.abs() <= 1e-15 * k {
            break;
        }
    }
    k
}

/// Airy (linear, finite-depth) wave kinematics of a [`WaveTrain`] at fixed points, for waves
/// travelling in direction `heading`: per point, the complex transfer of the horizontal speed
/// along the heading and of the vertical velocity,
///
/// ```text
///   u_h(t) = Re sum_k A_k w_k cosh(k (z + h)) / sinh(k h) exp(i (w_k t - k_k (x cos b + y sin b)))
///   u_z(t) = Re sum_k A_k i w_k sinh(k (z + h)) / sinh(k h) exp(i (w_k t - k_k (x cos b + y sin b)))
/// ```
///
/// (no stretching: points above the still-water level get zero velocity, as SeaState's
/// `WaveStMod = 0`).
#[derive(Clone, Debug)]
pub struct PointKinematics {
    direction: [f64; 2],
    /// Points sharing a horizontal position along the heading share `A_k w_k exp(-i k s)`.
    groups: Vec<Group>,
    /// Per point: `(group, index in the group)`, or `None` above the still-water level.
    points: Vec<Option<(usize, usize)>>,
}

#[derive(Clone, Debug)]
struct Group {
    /// `A_k w_k exp(-i k_k s)`, `s` the position along the heading.
    coefficient: Vec<Complex<f64>>,
    /// Per point of the group: the real depth factors `cosh(k(z+h))/sinh(kh)` and
    /// `sinh(k(z+h))/sinh(kh)`.
    depth: Vec<(Vec<f64>, Vec<f64>)>,
}

impl PointKinematics {
    /// Kinematics of `train` at `points` (`[x, y, z]`, m, `z` up from the still-water level) in
    /// water of depth `depth` (m) under gravity `g`.
    pub fn new(
        train: &WaveTrain,
        heading: f64,
        depth: f64,
        g: f64,
        points: &[[f64; 3]],
    ) -> Result<Self, HydroError> {
        if !(depth > 0.0 && depth.is_finite()) {
            return Err(HydroError::invalid(
                "water depth",
                format!("must be positive, got {depth}"),
            ));
        }
        if !(g > 0.0 && g.is_finite() && heading.is_finite()) {
            return Err(HydroError::invalid(
                "g / heading",
                format!("g must be positive and the heading finite, got {g}, {heading}"),
            ));
        }
        let (sb, cb) = heading.sin_cos();
        let k: Vec<f64> = train
            .omega
            .iter()
            .map(|&w| wavenumber(w, g, depth))
            .collect();
        let mut along_of_group: Vec<f64> = Vec::new();
        let mut groups: Vec<Group> = Vec::new();
        let mut out = Vec::with_capacity(points.len());
        for (n, p) in points.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(HydroError::invalid(
                    "kinematics point",
                    format!("point {n} is not finite: {p:?}"),
                ));
            }
            let z = p[2];
            if z > 0.0 {
                out.push(None);
                continue;
            }
            if z < -depth {
                return Err(HydroError::invalid(
                    "kinematics point",
                    format!("point {n} at z = {z} m is below the sea bed (depth {depth} m)"),
                ));
            }
            let along = p[0] * cb + p[1] * sb;
            let g_idx = match along_of_group.iter().position(|&a| a == along) {
                Some(i) => i,
                None => {
                    along_of_group.push(along);
                    groups.push(Group {
                        coefficient: train
                            .omega
                            .iter()
                            .zip(&k)
                            .zip(&train.amplitude)
                            .map(|((&w, &kk), a)| a * Complex::from_polar(w, -kk * along))
                            .collect(),
                        depth: Vec::new(),
                    });
                    groups.len() - 1
                }
            };
            // cosh(k(z+h))/sinh(kh) and sinh(k(z+h))/sinh(kh) without overflow.
            let (ch, sh): (Vec<f64>, Vec<f64>) = k
                .iter()
                .map(|&kk| {
                    let e1 = (kk * z).exp();
                    let e2 = (-kk * (z + 2.0 * depth)).exp();
                    let den = 1.0 - (-2.0 * kk * depth).exp();
                    ((e1 + e2) / den, (e1 - e2) / den)
                })
                .unzip();
            let group = &mut groups[g_idx];
            group.depth.push((ch, sh));
            out.push(Some((g_idx, group.depth.len() - 1)));
        }
        Ok(PointKinematics {
            direction: [cb, sb],
            groups,
            points: out,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True without points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Is point `n` in the water (at or below the still-water level)?
    pub fn in_water(&self, n: usize) -> bool {
        self.points[n].is_some()
    }

    /// Unit vector `[cos b, sin b]` of the heading: the horizontal velocity is `u_h` times it.
    pub fn direction(&self) -> [f64; 2] {
        self.direction
    }

    /// The velocity at point `n` as the coefficients of two [`WaveRecord`] signals, `(u_h, u_z)`:
    /// `u_h = Re sum_k (c_k ch_k) exp(i w_k t)`, `u_z = Re sum_k (i c_k sh_k) exp(i w_k t)` with
    /// `c_k = A_k w_k exp(-i k_k s)` and the depth factors of [`Self::new`]; `None` above the
    /// still-water level (zero velocity).
    pub fn velocity_transfer(&self, n: usize) -> Option<(Signal, Signal)> {
        let (g, j) = self.points[n]?;
        let group = &self.groups[g];
        let (ch, sh) = &group.depth[j];
        let uh = group
            .coefficient
            .iter()
            .zip(ch)
            .map(|(c, f)| c * *f)
            .collect();
        let uz = group
            .coefficient
            .iter()
            .zip(sh)
            .map(|(c, f)| Complex::new(0.0, 1.0) * c * *f)
            .collect();
        Some((uh, uz))
    }

    /// Fluid velocity (m/s, earth frame) at point `n` from the phasors `exp(i w_k t)` of
    /// [`phasors`]; zero above the still-water level. [`Self::velocities`] does all points at
    /// once, faster.
    pub fn velocity(&self, n: usize, phasors: &[Complex<f64>]) -> [f64; 3] {
        let Some((g, j)) = self.points[n] else {
            return [0.0; 3];
        };
        let group = &self.groups[g];
        let c: Vec<Complex<f64>> = group
            .coefficient
            .iter()
            .zip(phasors)
            .map(|(a, b)| a * b)
            .collect();
        self.sum_group(&c, &group.depth[j])
    }

    fn sum_group(&self, c: &[Complex<f64>], depth: &(Vec<f64>, Vec<f64>)) -> [f64; 3] {
        // u_h = Re sum ch c_k, u_z = Re sum i sh c_k = -sum sh Im c_k.
        let (mut uh, mut uz) = (0.0, 0.0);
        for ((ck, ch), sh) in c.iter().zip(&depth.0).zip(&depth.1) {
            uh += ch * ck.re;
            uz -= sh * ck.im;
        }
        [uh * self.direction[0], uh * self.direction[1], uz]
    }

    /// The fluid velocity at every point (see [`Self::velocity`]) into `out` (resized);
    /// `scratch` (real and imaginary parts of the group sums) is reused between calls.
    pub fn velocities(
        &self,
        phasors: &[Complex<f64>],
        scratch: &mut (Vec<f64>, Vec<f64>),
        out: &mut Vec<[f64; 3]>,
    ) {
        out.clear();
        out.resize(self.points.len(), [0.0; 3]);
        for (g, group) in self.groups.iter().enumerate() {
            let (re, im) = scratch;
            let n = group.coefficient.len().min(phasors.len());
            re.resize(n, 0.0);
            im.resize(n, 0.0);
            for (((a, b), r), i) in group
                .coefficient
                .iter()
                .zip(phasors)
                .zip(re.iter_mut())
                .zip(im.iter_mut())
            {
                let c = a * b;
                *r = c.re;
                *i = c.im;
            }
            for (n, p) in self.points.iter().enumerate() {
                if let Some((pg, j)) = *p
                    && pg == g
                {
                    // u_h = sum ch Re c_k, u_z = -sum sh Im c_k (SIMD dot products).
                    let (ch, sh) = &group.depth[j];
                    let uh = crate::convolution::dot(ch, re);
                    let uz = -crate::convolution::dot(sh, im);
                    out[n] = [uh * self.direction[0], uh * self.direction[1], uz];
                }
            }
        }
    }
}

/// Excitation force components: `F_e(t) = Re sum F_k exp(i w_k t)` (N, N m).
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitationTrain {
    pub omega: Vec<f64>,
    pub force: Vec<Vector6<Complex<f64>>>,
}

impl ExcitationTrain {
    /// The excitation loads from the phasors `exp(i w_k t)` of [`phasors`] (same frequencies).
    pub fn force_from_phasors(&self, phasors: &[Complex<f64>]) -> Vector6<f64> {
        // Six running sums in registers (the same additions in the same order as summing into
        // the vector: the result is the same to the last bit, without a store and reload of the
        // sums per component).
        let mut f = [0.0f64; 6];
        for (c, e) in self.force.iter().zip(phasors) {
            let (re, im) = (e.re, e.im);
            f[0] += c[0].re * re - c[0].im * im;
            f[1] += c[1].re * re - c[1].im * im;
            f[2] += c[2].re * re - c[2].im * im;
            f[3] += c[3].re * re - c[3].im * im;
            f[4] += c[4].re * re - c[4].im * im;
            f[5] += c[5].re * re - c[5].im * im;
        }
        Vector6::from(f)
    }

    /// The excitation loads at time `t` about the WAMIT origin, earth components.
    pub fn force(&self, t: f64) -> Vector6<f64> {
        let mut f = Vector6::zeros();
        for (w, c) in self.omega.iter().zip(&self.force) {
            let e = Complex::from_polar(1.0, w * t);
            for d in 0..6 {
                f[d] += (c[d] * e).re;
            }
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m0(s: &Jonswap) -> f64 {
        // Simpson on [0.01, 20] rad/s; the spectrum is negligible outside.
        let (a, b, n) = (0.01, 20.0, 20_000);
        let h = (b - a) / n as f64;
        (0..=n)
            .map(|k| {
                let w = a + k as f64 * h;
                let c = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                c * s.density(w)
            })
            .sum::<f64>()
            * h
            / 3.0
    }

    #[test]
    fn pierson_moskowitz_limit_has_exactly_the_requested_hs() {
        // gamma = 1: int S dw = Hs^2 / 16 analytically.
        let s = Jonswap {
            hs: 3.0,
            tp: 9.0,
            gamma: Some(1.0),
        };
        let hs = 4.0 * m0(&s).sqrt();
        assert!((hs - 3.0).abs() < 1e-6 * 3.0, "{hs}");
    }

    #[test]
    fn jonswap_hs_is_within_the_goda_normalisation_error() {
        for gamma in [1.84, 3.3, 5.0] {
            let s = Jonswap {
                hs: 5.0,
                tp: 10.0,
                gamma: Some(gamma),
            };
            let hs = 4.0 * m0(&s).sqrt();
            // (1 - 0.287 ln gamma) approximates the exact normalisation to about 1 %.
            assert!((hs / 5.0 - 1.0).abs() < 0.015, "gamma {gamma}: Hs {hs}");
        }
        // IEC default peak shape of the reference pack's sea states.
        assert!(
            (Jonswap {
                hs: 2.0,
                tp: 10.0,
                gamma: None
            }
            .peak_shape()
                - 1.0)
                .abs()
                < 1e-12
        );
        assert!(
            (Jonswap {
                hs: 5.0,
                tp: 10.0,
                gamma: None
            }
            .peak_shape()
                - 1.84)
                .abs()
                < 0.01
        );
    }

    #[test]
    fn phasor_cache_follows_the_exact_phasors() {
        let omega: Vec<f64> = (1..=300).map(|k| 0.1 + 0.013 * k as f64).collect();
        let mut cache = PhasorCache::new(omega.clone());
        let mut exact = Vec::new();
        let mut worst: f64 = 0.0;
        // Steps forward, repeated times, a look back and a changed step.
        // Times accumulated step by step (rounding of their magnitude), up to 300 s.
        let mut times: Vec<f64> = Vec::new();
        let mut t = 250.0;
        for _ in 0..2000 {
            times.push(t);
            t += 0.0125;
        }
        times.extend([274.9875, 274.975, 274.9875, 275.0, 275.05, 275.1, 275.15]);
        // The same instant written two ways.
        times.extend([275.15 + 0.0125, 275.1625, 275.1625 + 0.0125]);
        for &t in &times {
            for _ in 0..2 {
                let p = cache.at(t).to_vec();
                phasors(&omega, t, &mut exact);
                for (a, b) in p.iter().zip(&exact) {
                    worst = worst.max((a - b).norm());
                }
            }
        }
        // Bounded by the "same instant" tolerance: w t 1e-13 = 1.2e-10 rad at w = 4.0, t = 300.
        assert!(worst < 2e-10, "{worst}");
        assert!(cache.exact_evaluations < 30, "{}", cache.exact_evaluations);
    }

    #[test]
    fn wave_record_equals_the_direct_sums_on_the_step_grid() {
        // a JONSWAP sea on w_k = k 2 pi / 3600 (Hs 2 m), two signals (the elevation and a
        // phase-shifted, scaled copy), 0.0125 s steps over 300 s
        let sea = Jonswap {
            hs: 2.0,
            tp: 10.0,
            gamma: Some(3.3),
        };
        let dw = std::f64::consts::TAU / 3600.0;
        let train = WaveTrain::random_phase(&sea, 0.1, 4.0, dw, 7).unwrap();
        let shifted: Vec<Complex<f64>> = train
            .amplitude
            .iter()
            .map(|a| a * Complex::new(0.3, -2.0))
            .collect();
        let (dt, t_end) = (0.0125, 300.0);
        let rec = WaveRecord::build(
            &train.omega,
            &[train.amplitude.clone(), shifted.clone()],
            dt,
            t_end,
        )
        .unwrap();
        assert_eq!(rec.channels(), 2);
        let copy = WaveTrain {
            omega: train.omega.clone(),
            amplitude: shifted,
        };
        let mut worst: f64 = 0.0;
        for n in (0..=24000).step_by(37).chain([24000, 24001]) {
            // the time as the coordinator forms it, and one step later by addition
            for t in [n as f64 * dt, (n as f64 - 1.0) * dt + dt] {
                let row = rec.at(t).unwrap();
                worst = worst
                    .max((row[0] - train.elevation(t)).abs())
                    .max((row[1] - copy.elevation(t)).abs());
            }
        }
        // measured 8.1e-14 m (Hs 2 m): the direct sums' own rounding, whose phases `w t` carry
        // an ulp of ~1e-13 rad at t = 300 s (the record's phases are exact integers mod M)
        assert!(worst < 3e-13, "record vs direct sums: {worst:e} m");
        // off the grid or beyond the record: no value (the caller sums directly)
        assert!(rec.at(0.5 * dt).is_none());
        assert!(rec.at(-dt).is_none());
        assert!(rec.at(24002.0 * dt).is_none());
        // frequencies off an integer grid, or a step the grid's period is not a multiple of
        let mut bent = train.omega.clone();
        bent[3] *= 1.0 + 1e-7;
        assert!(
            WaveRecord::build(&bent, std::slice::from_ref(&train.amplitude), dt, t_end).is_none()
        );
        assert!(
            WaveRecord::build(
                &train.omega,
                std::slice::from_ref(&train.amplitude),
                0.011,
                t_end
            )
            .is_none()
        );
        assert_eq!(frequency_grid(&[0.2, 0.3, 0.5]).unwrap().1, vec![2, 3, 5]);
    }

    #[test]
    fn dispersion_relation_and_its_deep_and_shallow_limits() {
        let g = 9.80665;
        for (w, h) in [
            (0.2, 150.0),
            (0.6, 150.0),
            (4.0, 150.0),
            (0.5, 10.0),
            (1.0, 5000.0),
        ] {
            let k = wavenumber(w, g, h);
            assert!(
                (g * k * (k * h).tanh() / (w * w) - 1.0).abs() < 1e-12,
                "w {w} h {h}"
            );
        }
        assert!((wavenumber(4.0, g, 150.0) / (16.0 / g) - 1.0).abs() < 1e-12);
        let shallow = wavenumber(0.01, g, 10.0);
        assert!((shallow / (0.01 / (g * 10.0f64).sqrt()) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn airy_kinematics_satisfy_continuity_and_the_kinematic_surface_condition() {
        let train = WaveTrain {
            omega: vec![0.35, 0.8, 1.7],
            amplitude: vec![
                Complex::new(0.7, -0.2),
                Complex::new(-0.1, 0.4),
                Complex::new(0.05, 0.02),
            ],
        };
        let (g, h, beta) = (9.80665, 30.0, 0.4f64);
        let (cb, sb) = (beta.cos(), beta.sin());
        let d = 1e-3;
        // Points around (3, -2, -5) along the heading and in z, plus the origin at the SWL.
        let p0 = [3.0, -2.0, -5.0];
        let pts = [
            [p0[0] + d * cb, p0[1] + d * sb, p0[2]],
            [p0[0] - d * cb, p0[1] - d * sb, p0[2]],
            [p0[0], p0[1], p0[2] + d],
            [p0[0], p0[1], p0[2] - d],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.5],
        ];
        let kin = PointKinematics::new(&train, beta, h, g, &pts).unwrap();
        assert!(!kin.in_water(5));
        let mut p = Vec::new();
        for t in [0.0, 3.7, 11.1] {
            phasors(&train.omega, t, &mut p);
            let v: Vec<[f64; 3]> = (0..pts.len()).map(|n| kin.velocity(n, &p)).collect();
            // du_h/ds + du_z/dz = 0 (s along the heading).
            let duh = ((v[0][0] * cb + v[0][1] * sb) - (v[1][0] * cb + v[1][1] * sb)) / (2.0 * d);
            let dwz = (v[2][2] - v[3][2]) / (2.0 * d);
            let scale = duh.abs().max(dwz.abs()).max(1e-3);
            assert!((duh + dwz).abs() < 1e-6 * scale, "t {t}: {duh} + {dwz}");
            // u_z(0) = d eta / dt at the origin.
            let deta = (train.elevation(t + 1e-5) - train.elevation(t - 1e-5)) / 2e-5;
            assert!(
                (v[4][2] - deta).abs() < 1e-7,
                "t {t}: {} vs {deta}",
                v[4][2]
            );
            // Horizontal velocity along the heading only.
            assert!((v[4][0] * sb - v[4][1] * cb).abs() < 1e-12);
            assert_eq!(v[5], [0.0; 3]);
        }
        assert!(PointKinematics::new(&train, 0.0, h, g, &[[0.0, 0.0, -31.0]]).is_err());
    }

    #[test]
    fn synthesised_record_has_the_spectrum_variance_and_is_reproducible() {
        let s = Jonswap {
            hs: 2.0,
            tp: 10.0,
            gamma: None,
        };
        let dw = 2.0 * std::f64::consts::PI / 600.0;
        let a = WaveTrain::random_phase(&s, 0.1, 4.0, dw, 42).unwrap();
        let b = WaveTrain::random_phase(&s, 0.1, 4.0, dw, 42).unwrap();
        assert_eq!(a, b);
        // Over one full period of the record the variance is sum |A_k|^2 / 2 exactly; sample it.
        let n = 1200; // 600 s at 0.5 s: above the Nyquist rate of 4 rad/s
        let var = (0..n)
            .map(|k| a.elevation(k as f64 * 0.5).powi(2))
            .sum::<f64>()
            / n as f64;
        let expected: f64 = a.amplitude.iter().map(|c| c.norm_sqr() / 2.0).sum();
        assert!((var / expected - 1.0).abs() < 1e-9, "{var} vs {expected}");
        // ... and that is the spectrum's m0 in the band 0.1-4 rad/s (close to Hs^2/16 = 0.25 m^2).
        assert!(
            (4.0 * expected.sqrt() - 2.0).abs() < 0.03,
            "Hs of the record {}",
            4.0 * expected.sqrt()
        );
    }
}
