//! Cummins convolution of the radiation memory force, thesis Eq. (2.2):
//! `F_r(t) = int_0^t K(t - tau) xi_dot(tau) d tau`, trapezoidal rule on the step grid.
//!
//! At `t_{n+1} = t_n + h`, with converged velocities `v_0 .. v_n` from earlier steps:
//!
//! ```text
//!   F_r(t_{n+1}) = h/2 K_0 v_{n+1}  +  h sum_{m=1}^{L} w_m K_m v_{n+1-m}
//! ```
//!
//! with `L = min(n + 1, N - 1)` (`N` kernel samples) and `w_L = 1/2` when the window reaches the
//! first sample `v_0`, else 1. The sum (the "history part") depends only on the past, so it is
//! evaluated once per step in `begin_step`; only the current-velocity term varies inside the
//! Newton iterations, which makes it a linear feedthrough `h/2 K_0`. Only kernel entries that are
//! non-zero (relative to the diagonal scales) are convolved; each is a contiguous dot product
//! against a mirrored ring buffer of the velocity history.

use nalgebra::{Matrix6, Vector6};

use crate::error::HydroError;
use crate::kernel::RadiationKernel;

/// Entries below this fraction of `sqrt(max|K_ii| max|K_jj|)` are round-off and skipped.
const SPARSITY_TOLERANCE: f64 = 1e-6;

#[derive(Clone, Debug)]
struct KernelPair {
    force_dof: usize,
    velocity_dof: usize,
    /// `K_ij(m h)` for `m = 1 .. N - 1` (index `m - 1`).
    lags: Vec<f64>,
}

/// Convolution state: kernel sampled at the step, velocity history, current history force.
#[derive(Clone, Debug)]
pub struct Convolution {
    source: RadiationKernel,
    step: f64,
    k0: Matrix6<f64>,
    pairs: Vec<KernelPair>,
    /// Per velocity DoF, `2 * capacity` values: the history newest first starting at `head`,
    /// written twice so that any window of up to `capacity` values is contiguous.
    history: [Vec<f64>; 6],
    capacity: usize,
    head: usize,
    count: usize,
    last_time: Option<f64>,
    history_force: Vector6<f64>,
    /// False until the first `begin_step`: at the initial time the integral is empty.
    prepared: bool,
}

/// Dot product, the whole cost of the convolution: with AVX2/FMA when the CPU has them
/// (runtime detection; the portable build targets plain x86-64), else a portable loop.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features the function is compiled for were detected at run time.
            return unsafe { dot_avx2_fma(&a[..n], &b[..n]) };
        }
    }
    dot_portable(&a[..n], &b[..n])
}

/// Sixteen independent accumulators let the compiler keep four 4-wide vectors in flight.
#[inline(always)]
fn dot_accumulate(a: &[f64], b: &[f64], fused: bool) -> f64 {
    let n = a.len();
    let mut acc = [0.0f64; 16];
    let chunks = n / 16;
    for c in 0..chunks {
        let (x, y) = (&a[16 * c..16 * c + 16], &b[16 * c..16 * c + 16]);
        for k in 0..16 {
            acc[k] = if fused {
                x[k].mul_add(y[k], acc[k])
            } else {
                acc[k] + x[k] * y[k]
            };
        }
    }
    let mut tail = 0.0;
    for k in 16 * chunks..n {
        tail += a[k] * b[k];
    }
    acc.iter().sum::<f64>() + tail
}

fn dot_portable(a: &[f64], b: &[f64]) -> f64 {
    dot_accumulate(a, b, false)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn dot_avx2_fma(a: &[f64], b: &[f64]) -> f64 {
    dot_accumulate(a, b, true)
}

/// The memory of a [`Convolution`] (its velocity history and the integral over it).
type ConvolutionMemory = ([Vec<f64>; 6], usize, usize, Option<f64>, Vector6<f64>, bool);

impl Convolution {
    /// The velocity history and its bookkeeping, as checkpoint bytes.
    pub fn save_memory(&self) -> Result<Vec<u8>, fwt_core::SubsystemError> {
        fwt_core::checkpoint::encode(&(
            &self.history,
            self.head,
            self.count,
            self.last_time,
            &self.history_force,
            self.prepared,
        ))
    }

    /// Restores what [`Self::save_memory`] wrote, on a convolution of the same kernel and step.
    pub fn restore_memory(&mut self, bytes: &[u8]) -> Result<(), fwt_core::SubsystemError> {
        let (history, head, count, last_time, history_force, prepared): ConvolutionMemory =
            fwt_core::checkpoint::decode(bytes, "radiation convolution")?;
        if history.iter().any(|h| h.len() != 2 * self.capacity) || head >= self.capacity.max(1) {
            return Err(fwt_core::SubsystemError::Failed(format!(
                "the checkpointed convolution history has {} samples per DoF, this kernel needs {}",
                history[0].len() / 2,
                self.capacity
            )));
        }
        self.history = history;
        self.head = head;
        self.count = count;
        self.last_time = last_time;
        self.history_force = history_force;
        self.prepared = prepared;
        Ok(())
    }

    /// A convolution with an empty history, sampled at the kernel's own step until a different
    /// step is seen.
    pub fn new(kernel: RadiationKernel) -> Result<Self, HydroError> {
        if kernel.values.len() < 2 {
            return Err(HydroError::invalid("kernel", "needs at least two samples"));
        }
        if kernel
            .values
            .iter()
            .any(|m| m.iter().any(|v| !v.is_finite()))
        {
            return Err(HydroError::invalid("kernel", "non-finite sample"));
        }
        let step = kernel.dt;
        let mut c = Convolution {
            source: kernel.clone(),
            step,
            k0: Matrix6::zeros(),
            pairs: Vec::new(),
            history: Default::default(),
            capacity: 0,
            head: 0,
            count: 0,
            last_time: None,
            history_force: Vector6::zeros(),
            prepared: false,
        };
        c.sample(&kernel);
        Ok(c)
    }

    fn sample(&mut self, k: &RadiationKernel) {
        let peak =
            |i: usize, j: usize| k.values.iter().map(|m| m[(i, j)].abs()).fold(0.0, f64::max);
        let diag: Vec<f64> = (0..6).map(|i| peak(i, i)).collect();
        let global = (0..6)
            .flat_map(|i| (0..6).map(move |j| (i, j)))
            .map(|(i, j)| peak(i, j))
            .fold(0.0, f64::max);
        self.pairs.clear();
        for i in 0..6 {
            for j in 0..6 {
                let p = peak(i, j);
                let scale = (diag[i] * diag[j]).sqrt();
                let scale = if scale > 0.0 { scale } else { global };
                if p > SPARSITY_TOLERANCE * scale && p > 0.0 {
                    self.pairs.push(KernelPair {
                        force_dof: i,
                        velocity_dof: j,
                        lags: k.values[1..].iter().map(|m| m[(i, j)]).collect(),
                    });
                }
            }
        }
        self.k0 = k.values[0];
        self.capacity = k.values.len() - 1;
        for h in &mut self.history {
            *h = vec![0.0; 2 * self.capacity];
        }
        self.head = 0;
        self.count = 0;
    }

    /// Number of kernel entries convolved (non-zero DoF pairs).
    pub fn active_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// Step the kernel is sampled at (s).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// `h/2 K_0`: derivative of the memory force with respect to the current velocity (zero
    /// before the first step, when the convolution integral is empty).
    pub fn current_velocity_gain(&self) -> Matrix6<f64> {
        if self.prepared {
            self.k0 * (0.5 * self.step)
        } else {
            Matrix6::zeros()
        }
    }

    /// Memory force for the current velocity `v` at the time prepared by the last `begin_step`.
    pub fn force(&self, v: &Vector6<f64>) -> Vector6<f64> {
        self.history_force + self.current_velocity_gain() * v
    }

    /// Evaluates the history part for the step ending at `t_next` (length `h`).
    pub fn begin_step(&mut self, t_next: f64, h: f64) -> Result<(), String> {
        if !(h > 0.0) {
            return Err(format!(
                "radiation convolution: step must be positive, got {h}"
            ));
        }
        if (h - self.step).abs() > 1e-9 * self.step {
            if self.count > 1 {
                return Err(format!(
                    "radiation convolution needs a constant step: history recorded at {} s, now {h} s",
                    self.step
                ));
            }
            let kept = (self.count == 1).then(|| self.newest());
            let resampled = self.source.resampled(h).map_err(|e| e.to_string())?;
            if resampled.values.len() < 2 {
                return Err(format!(
                    "radiation convolution: step {h} s is longer than the kernel"
                ));
            }
            self.step = h;
            self.sample(&resampled);
            if let Some(v) = kept {
                self.push(&v);
            }
        }
        if let Some(last) = self.last_time {
            let expected = last + h;
            if (t_next - expected).abs() > 1e-6 * h {
                return Err(format!(
                    "radiation convolution: step to t = {t_next} s does not start at the last converged time {last} s"
                ));
            }
        }
        let len = self.count.min(self.capacity);
        let reaches_start = self.count <= self.capacity;
        let mut f = Vector6::zeros();
        for p in &self.pairs {
            let hist = &self.history[p.velocity_dof][self.head..self.head + len];
            let mut s = dot(&p.lags[..len], hist);
            if reaches_start && len > 0 {
                s -= 0.5 * p.lags[len - 1] * hist[len - 1];
            }
            f[p.force_dof] += s;
        }
        self.history_force = f * self.step;
        self.prepared = true;
        Ok(())
    }

    fn newest(&self) -> Vector6<f64> {
        Vector6::from_fn(|j, _| self.history[j][self.head])
    }

    fn push(&mut self, v: &Vector6<f64>) {
        self.head = (self.head + self.capacity - 1) % self.capacity;
        for (j, h) in self.history.iter_mut().enumerate() {
            h[self.head] = v[j];
            h[self.head + self.capacity] = v[j];
        }
        self.count += 1;
    }

    /// Commits the converged velocity at time `t`; a repeated call at the same time replaces it.
    pub fn end_step(&mut self, t: f64, v: &Vector6<f64>) {
        if let Some(last) = self.last_time
            && (t - last).abs() <= 1e-9 * self.step
            && self.count > 0
        {
            for (j, h) in self.history.iter_mut().enumerate() {
                h[self.head] = v[j];
                h[self.head + self.capacity] = v[j];
            }
            return;
        }
        self.push(v);
        self.last_time = Some(t);
    }

    /// Forgets the history (e.g. for a restart).
    pub fn reset(&mut self) {
        self.count = 0;
        self.head = 0;
        self.last_time = None;
        self.history_force = Vector6::zeros();
        self.prepared = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// K(t) = exp(-a t) on the (1,1) entry; for a constant unit velocity switched on at t = 0 the
    /// exact force is (1 - exp(-a t)) / a; the trapezoid error is O(h^2).
    #[test]
    fn constant_velocity_response_converges_at_second_order() {
        let a = 0.7;
        let errs: Vec<f64> = [0.1, 0.05]
            .iter()
            .map(|&h| {
                let n = (40.0 / h) as usize + 1;
                let values = (0..n)
                    .map(|k| {
                        Matrix6::from_fn(|i, j| {
                            if i == 0 && j == 0 {
                                (-a * k as f64 * h).exp()
                            } else {
                                0.0
                            }
                        })
                    })
                    .collect();
                let mut c = Convolution::new(RadiationKernel { dt: h, values }).unwrap();
                let v = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                c.end_step(0.0, &v);
                let mut worst: f64 = 0.0;
                for s in 1..=(10.0 / h) as usize {
                    let t = s as f64 * h;
                    c.begin_step(t, h).unwrap();
                    let f = c.force(&v)[0];
                    worst = worst.max((f - (1.0 - (-a * t).exp()) / a).abs());
                    c.end_step(t, &v);
                }
                worst
            })
            .collect();
        assert!(errs[0] < 1e-3, "{errs:?}");
        let order = (errs[0] / errs[1]).log2();
        assert!(order > 1.9, "observed order {order} ({errs:?})");
    }

    #[test]
    fn vector_and_portable_dot_products_agree() {
        let a: Vec<f64> = (0..1003).map(|k| (k as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..1003).map(|k| (k as f64 * 0.11).cos()).collect();
        let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - naive).abs() < 1e-12 * 1003.0);
        assert!((dot_portable(&a, &b) - naive).abs() < 1e-12 * 1003.0);
    }

    #[test]
    fn only_non_zero_pairs_are_convolved_and_bad_steps_are_refused() {
        let values = (0..100).map(|k| {
            let mut m = Matrix6::zeros();
            m[(0, 0)] = 1.0 / (1.0 + k as f64);
            m[(4, 4)] = 10.0;
            m[(0, 4)] = 1e-12; // round-off coupling
            m
        });
        let mut c = Convolution::new(RadiationKernel {
            dt: 0.1,
            values: values.collect(),
        })
        .unwrap();
        assert_eq!(c.active_pairs(), 2);
        c.end_step(0.0, &Vector6::zeros());
        c.begin_step(0.1, 0.1).unwrap();
        c.end_step(0.1, &Vector6::zeros());
        assert!(c.begin_step(0.3, 0.1).is_err());
        assert!(c.begin_step(0.15, 0.05).is_err());
    }
}
