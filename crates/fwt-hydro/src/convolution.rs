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
//! non-zero (relative to the diagonal scales) are convolved.
//!
//! # The history part
//!
//! With `j = n + 1` and `v_i = 0` for `i < 0`, the history part is
//!
//! ```text
//!   y_j = sum_{m=1}^{N-1} K_m v_{j-m}  -  [j <= N - 1] K_j v_0 / 2
//! ```
//!
//! (the start weight as a direct correction term). Two evaluations ([`HistorySum`]):
//!
//! * **Direct**: one dot product per kernel entry over the window, against a mirrored ring
//!   buffer of the velocity history (newest first, contiguous): `N - 1` multiply-adds per entry
//!   and step. The reference, and what kernels under [`FFT_MIN_LAGS`] lags use.
//! * **Partitioned** (uniformly partitioned overlap-save FFT convolution with a zero-latency
//!   direct head, as real-time audio convolvers do), block length `B`:
//!   - head: lags `1 .. B - 1`, summed directly every step (the direct code with the window cut
//!     at `B - 1`, and the start correction wherever lag `j` falls);
//!   - tail: segment `p = 1 .. P`, `P = floor((N - 1) / B)`, holds lags `p B .. p B + B - 1`
//!     (zero beyond `N - 1`). For the outputs of block `k` (`j = k B .. k B + B - 1`) its part
//!     `sum_{i<B} K_{pB+i} v_{j-pB-i}` is block `k - p` of the linear convolution of the segment
//!     with `v`, which needs velocities up to `v_{kB-1}` only: the tail of a whole output block
//!     is known once input block `k - 1` is committed, at the first step of block `k`.
//!
//!   At that step `begin_step` forms, per velocity DoF, `X_{k-1}` = the real FFT (length `2 B`)
//!   of the input blocks `k - 2` and `k - 1` into a frequency-domain delay line of `P` spectra,
//!   accumulates `sum_{entries (i, l)} sum_{p=1}^{P} X^l_{k-p} G^{il}_p` per force DoF `i`
//!   (`G_p` the FFT of the segment zero-padded to `2 B`, precomputed) and keeps the second half
//!   of one inverse FFT per force DoF: the `B` tail outputs of block `k` (overlap-save: the
//!   circular wrap-around falls in the discarded first half, the segments being `B` long). The
//!   other steps of the block read them.
//!
//! Why exact: every lag `1 .. N - 1` is counted once, in the head or in one segment; the padding
//! beyond `N - 1` and the velocities before `v_0` are zeros; each segment's circular convolution
//! of length `2 B` equals the linear one on the kept half. The two evaluations are the same sum
//! in exact arithmetic and differ by rounding only: 1.3e-15 of the force scale on a random 6x6
//! kernel of 4801 samples over 3 N steps (tests). They are not the same bits.
//!
//! The spectra come only from committed samples: `end_step` repeated at the same time replaces
//! the newest velocity, and when that is the last sample of a block, the spectrum and the tail
//! formed with it are dropped. So `begin_step` repeated for a time gives the same bits, and after
//! a replacement those of the new history. Nothing of the FFT part is checkpointed: after
//! `restore_memory` (or `reset`) the delay line and the tail of the current block are formed
//! again from the velocity history at the next `begin_step`, by the same operations on the same
//! samples as in the uninterrupted run, hence to the same bits; for that the ring keeps
//! `(P + 2) B` samples, all that the delay line needs from any step of a block.
//!
//! Cost per kernel entry and step: `B - 1` real multiply-adds (head) and, once per block,
//! `P (B + 1)` complex ones (about `4 (N - 1) / B` real ones per step), plus two FFTs of length
//! `2 B` per DoF and block: `O(sqrt(N))`, least near `B = 2 sqrt(N - 1)` in this count; the
//! measured optimum is nearer `2.75 sqrt(N - 1)` ([`block_length_for`]). At `N = 4801` with 10
//! entries (the ITI barge) the `begin_step_4801_lags_10_pairs` bench measures 7.9-8.2 us per step
//! direct and 0.46-0.70 us partitioned (`B = 192`): about 50 us at the first step of a block,
//! 0.3 us at the others.

use std::sync::Arc;

use nalgebra::{Matrix6, Vector6};
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

use crate::error::HydroError;
use crate::kernel::RadiationKernel;

/// Entries below this fraction of `sqrt(max|K_ii| max|K_jj|)` are round-off and skipped.
const SPARSITY_TOLERANCE: f64 = 1e-6;

/// Kernels with fewer lags than this are summed directly ([`HistorySum::Auto`]). Measured with
/// 10 kernel entries (`begin_step_*` benches): 128 lags 0.18 us per step direct against 0.21 us
/// with the best block, 256 lags 0.29 us against 0.24 us.
pub const FFT_MIN_LAGS: usize = 256;

/// Block length `B` of the partitioned sum for a kernel of `lags` lags ([`HistorySum::Auto`]):
/// the `2^a` or `3 2^a` (FFT lengths of radix 2 and 3) nearest to `2.75 sqrt(lags)`, the
/// measured optimum (`begin_step_fft_block`: 48, 64, 96, 128 and 160-192 for 256, 512, 1024,
/// 2400 and 4800 lags; within 8 % of the best over a factor 2 around it).
pub fn block_length_for(lags: usize) -> usize {
    let target = 2.75 * (lags as f64).sqrt();
    let distance = |b: usize| (b as f64 / target).ln().abs();
    (3..24)
        .flat_map(|a| [1usize << a, 3usize << a])
        .min_by(|&x, &y| distance(x).total_cmp(&distance(y)))
        .unwrap_or(8)
}

/// How [`Convolution::begin_step`] evaluates the history part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HistorySum {
    /// [`HistorySum::Direct`] below [`FFT_MIN_LAGS`] lags, else [`HistorySum::Partitioned`] with
    /// the block of [`block_length_for`]; chosen again when the kernel is resampled.
    Auto,
    /// One dot product over all lags per kernel entry and step (the reference).
    Direct,
    /// Lags `1 .. B - 1` directly, the rest by overlap-save FFT in blocks of `B` lags (`B >= 1`);
    /// direct when the kernel has no lag beyond the head.
    Partitioned(usize),
}

#[derive(Clone, Debug)]
struct KernelPair {
    force_dof: usize,
    velocity_dof: usize,
    /// `K_ij(m h)` for `m = 1 .. N - 1` (index `m - 1`).
    lags: Vec<f64>,
}

/// The committed velocities `v_0 .. v_{count - 1}`: per DoF `2 * ring` values, newest first
/// starting at `head`, written twice so that any window of up to `ring` values is contiguous.
#[derive(Clone, Debug)]
struct History {
    values: [Vec<f64>; 6],
    ring: usize,
    head: usize,
    count: usize,
}

impl History {
    fn new(ring: usize) -> Self {
        History {
            values: std::array::from_fn(|_| vec![0.0; 2 * ring]),
            ring,
            head: 0,
            count: 0,
        }
    }

    /// The newest `len` samples of DoF `dof`, newest first (`len <= min(count, ring)`).
    fn recent(&self, dof: usize, len: usize) -> &[f64] {
        &self.values[dof][self.head..self.head + len]
    }

    fn newest(&self) -> Vector6<f64> {
        Vector6::from_fn(|j, _| self.values[j][self.head])
    }

    fn write_newest(&mut self, v: &Vector6<f64>) {
        for (j, h) in self.values.iter_mut().enumerate() {
            h[self.head] = v[j];
            h[self.head + self.ring] = v[j];
        }
    }

    fn push(&mut self, v: &Vector6<f64>) {
        self.head = (self.head + self.ring - 1) % self.ring;
        self.write_newest(v);
        self.count += 1;
    }

    /// `v_first ..` of DoF `dof` in time order into `out`, zero before `v_0`; every sample must
    /// be committed and within the ring.
    fn chronological(&self, dof: usize, first: isize, out: &mut [f64]) {
        for (t, o) in out.iter_mut().enumerate() {
            let i = first + t as isize;
            *o = if i < 0 {
                0.0
            } else {
                let back = self.count - 1 - i as usize;
                debug_assert!(back < self.ring);
                self.values[dof][self.head + back]
            };
        }
    }
}

/// Complex values as separate real and imaginary arrays (vectorisable products).
#[derive(Clone, Debug, Default)]
struct Split {
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Split {
    fn zeros(len: usize) -> Self {
        Split {
            re: vec![0.0; len],
            im: vec![0.0; len],
        }
    }

    fn store(&mut self, at: usize, spectrum: &[Complex<f64>], scale: f64) {
        for (f, c) in spectrum.iter().enumerate() {
            self.re[at + f] = c.re * scale;
            self.im[at + f] = c.im * scale;
        }
    }
}

/// The FFT part of a partitioned history sum: kernel segment spectra, the frequency-domain delay
/// line of the input block spectra, the tail outputs of the current output block.
#[derive(Clone)]
struct Partitioned {
    /// `B`: head lags `1 .. B - 1`, segment `p` holds lags `p B .. p B + B - 1`.
    block: usize,
    /// `P = floor((N - 1) / B)` segments.
    segments: usize,
    forward: Arc<dyn RealToComplex<f64>>,
    inverse: Arc<dyn ComplexToReal<f64>>,
    /// Per kernel pair (order of `Convolution::pairs`): `G_p / (2 B)` of its segments
    /// `p = 1 .. P`, `B + 1` bins each, segment `p` from `(p - 1) (B + 1)`.
    kernel: Vec<Split>,
    /// Per velocity DoF: slot `b % P` (`B + 1` bins from `(b % P) (B + 1)`) holds `X_b`, the
    /// spectrum of the input blocks `b - 1` and `b`.
    line: [Split; 6],
    /// The input block whose spectra each slot holds (`None`: not formed or no longer valid).
    slot_block: Vec<Option<usize>>,
    /// Per force DoF, the tail outputs of the output block `tail_block`.
    tail: [Vec<f64>; 6],
    tail_block: Option<usize>,
    velocity_used: [bool; 6],
    force_used: [bool; 6],
    time: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    acc: Split,
}

impl std::fmt::Debug for Partitioned {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Partitioned")
            .field("block", &self.block)
            .field("segments", &self.segments)
            .field("slot_block", &self.slot_block)
            .field("tail_block", &self.tail_block)
            .finish_non_exhaustive()
    }
}

impl Partitioned {
    /// `None` when the kernel has no lag beyond the head (or nothing to convolve).
    fn new(pairs: &[KernelPair], lags: usize, block: usize) -> Option<Self> {
        let segments = lags / block;
        if segments == 0 || pairs.is_empty() {
            return None;
        }
        let bins = block + 1;
        let mut planner = RealFftPlanner::<f64>::new();
        let forward = planner.plan_fft_forward(2 * block);
        let inverse = planner.plan_fft_inverse(2 * block);
        let scratch_len = forward.get_scratch_len().max(inverse.get_scratch_len());
        let mut p = Partitioned {
            block,
            segments,
            forward,
            inverse,
            kernel: Vec::with_capacity(pairs.len()),
            line: std::array::from_fn(|_| Split::default()),
            slot_block: vec![None; segments],
            tail: std::array::from_fn(|_| vec![0.0; block]),
            tail_block: None,
            velocity_used: [false; 6],
            force_used: [false; 6],
            time: vec![0.0; 2 * block],
            spectrum: vec![Complex::new(0.0, 0.0); bins],
            scratch: vec![Complex::new(0.0, 0.0); scratch_len],
            acc: Split::zeros(bins),
        };
        let scale = 1.0 / (2 * block) as f64;
        for pair in pairs {
            p.velocity_used[pair.velocity_dof] = true;
            p.force_used[pair.force_dof] = true;
            let mut g = Split::zeros(segments * bins);
            for s in 1..=segments {
                p.time.fill(0.0);
                for (t, x) in p.time[..block].iter_mut().enumerate() {
                    // lag m = s B + t at index m - 1, zero beyond the last lag
                    *x = pair.lags.get(s * block + t - 1).copied().unwrap_or(0.0);
                }
                p.transform_time();
                g.store((s - 1) * bins, &p.spectrum, scale);
            }
            p.kernel.push(g);
        }
        for (j, line) in p.line.iter_mut().enumerate() {
            if p.velocity_used[j] {
                *line = Split::zeros(segments * bins);
            }
        }
        Some(p)
    }

    /// `spectrum = FFT(time)` (`time` is overwritten).
    fn transform_time(&mut self) {
        self.forward
            .process_with_scratch(&mut self.time, &mut self.spectrum, &mut self.scratch)
            .expect("forward FFT buffers sized at construction");
    }

    /// Forgets the delay line and the tail (the history they came from changed or was replaced).
    fn invalidate(&mut self) {
        self.slot_block.fill(None);
        self.tail_block = None;
    }

    /// The newest sample `v_{count - 1}` was replaced: the spectra and tail formed with it go.
    fn newest_replaced(&mut self, count: usize) {
        if count > 0 && count.is_multiple_of(self.block) {
            let b = count / self.block - 1;
            let slot = b % self.segments;
            if self.slot_block[slot] == Some(b) {
                self.slot_block[slot] = None;
            }
            self.tail_block = None;
        }
    }

    /// `X_b` of every velocity DoF into its slot `b % P`.
    fn form_input_spectra(&mut self, history: &History, b: usize) {
        let block = self.block;
        let first = (b as isize - 1) * block as isize;
        let at = (b % self.segments) * (block + 1);
        for j in 0..6 {
            if !self.velocity_used[j] {
                continue;
            }
            history.chronological(j, first, &mut self.time);
            self.transform_time();
            self.line[j].store(at, &self.spectrum, 1.0);
        }
        self.slot_block[b % self.segments] = Some(b);
    }

    /// The tail outputs of the output block holding `count`, from the committed history
    /// `v_0 .. v_{count - 1}` (kept while the block lasts and the history it used stands).
    fn update_tail(&mut self, pairs: &[KernelPair], history: &History) {
        let (block, segments, bins) = (self.block, self.segments, self.block + 1);
        let k = history.count / block;
        if k == 0 || self.tail_block == Some(k) {
            return;
        }
        for b in k.saturating_sub(segments)..k {
            if self.slot_block[b % segments] != Some(b) {
                self.form_input_spectra(history, b);
            }
        }
        for i in 0..6 {
            if !self.force_used[i] {
                continue;
            }
            self.acc.re.fill(0.0);
            self.acc.im.fill(0.0);
            for (pair, g) in pairs.iter().zip(&self.kernel) {
                if pair.force_dof != i {
                    continue;
                }
                let x = &self.line[pair.velocity_dof];
                for s in 1..=segments.min(k) {
                    let xs = ((k - s) % segments) * bins..((k - s) % segments + 1) * bins;
                    let gs = (s - 1) * bins..s * bins;
                    multiply_accumulate(
                        &mut self.acc,
                        (&x.re[xs.clone()], &x.im[xs]),
                        (&g.re[gs.clone()], &g.im[gs]),
                    );
                }
            }
            for (f, c) in self.spectrum.iter_mut().enumerate() {
                *c = Complex::new(self.acc.re[f], self.acc.im[f]);
            }
            // real signal: exactly zero already, cleared so that the inverse never refuses
            self.spectrum[0].im = 0.0;
            self.spectrum[block].im = 0.0;
            self.inverse
                .process_with_scratch(&mut self.spectrum, &mut self.time, &mut self.scratch)
                .expect("inverse FFT buffers sized at construction");
            self.tail[i].copy_from_slice(&self.time[block..]);
        }
        self.tail_block = Some(k);
    }
}

/// Convolution state: kernel sampled at the step, velocity history, current history force.
#[derive(Clone, Debug)]
pub struct Convolution {
    source: RadiationKernel,
    method: HistorySum,
    step: f64,
    k0: Matrix6<f64>,
    pairs: Vec<KernelPair>,
    /// `N - 1`: the lags of the window.
    lags: usize,
    history: History,
    fft: Option<Partitioned>,
    last_time: Option<f64>,
    history_force: Vector6<f64>,
    /// False until the first `begin_step`: at the initial time the integral is empty.
    prepared: bool,
}

#[cfg(target_arch = "x86_64")]
fn has_avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Dot product, the cost of the direct sum: with AVX2/FMA when the CPU has them (runtime
/// detection; the portable build targets plain x86-64), else a portable loop.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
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

/// `acc += x g` bin by bin, the frequency-domain cost of the partitioned sum (AVX2/FMA as `dot`).
fn multiply_accumulate(acc: &mut Split, x: (&[f64], &[f64]), g: (&[f64], &[f64])) {
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
            // SAFETY: the features the function is compiled for were detected at run time.
            return unsafe { multiply_accumulate_avx2_fma(acc, x, g) };
        }
    }
    multiply_accumulate_with(acc, x, g, false)
}

#[inline(always)]
fn multiply_accumulate_with(
    acc: &mut Split,
    (x_re, x_im): (&[f64], &[f64]),
    (g_re, g_im): (&[f64], &[f64]),
    fused: bool,
) {
    let n = acc.re.len();
    let (acc_re, acc_im) = (&mut acc.re[..n], &mut acc.im[..n]);
    let (x_re, x_im, g_re, g_im) = (&x_re[..n], &x_im[..n], &g_re[..n], &g_im[..n]);
    for f in 0..n {
        let (xr, xi, gr, gi) = (x_re[f], x_im[f], g_re[f], g_im[f]);
        if fused {
            acc_re[f] = xi.mul_add(-gi, xr.mul_add(gr, acc_re[f]));
            acc_im[f] = xi.mul_add(gr, xr.mul_add(gi, acc_im[f]));
        } else {
            acc_re[f] += xr * gr - xi * gi;
            acc_im[f] += xr * gi + xi * gr;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn multiply_accumulate_avx2_fma(acc: &mut Split, x: (&[f64], &[f64]), g: (&[f64], &[f64])) {
    multiply_accumulate_with(acc, x, g, true)
}

/// `sum_{m=1}^{min(L, limit)} w_m K_m v_{n+1-m}` per force DoF, with the start weight `w_L = 1/2`
/// (as a correction, whether lag `L` is within `limit` or not): the direct sum when `limit`
/// covers the window, the head of the partitioned one otherwise.
fn direct_part(pairs: &[KernelPair], history: &History, lags: usize, limit: usize) -> Vector6<f64> {
    let len = history.count.min(lags);
    let reaches_start = history.count <= lags;
    let head = len.min(limit);
    let mut f = Vector6::zeros();
    for p in pairs {
        let hist = history.recent(p.velocity_dof, len);
        let mut s = dot(&p.lags[..head], &hist[..head]);
        if reaches_start && len > 0 {
            s -= 0.5 * p.lags[len - 1] * hist[len - 1];
        }
        f[p.force_dof] += s;
    }
    f
}

/// The memory of a [`Convolution`] (its velocity history and the integral over it).
type ConvolutionMemory = ([Vec<f64>; 6], usize, usize, Option<f64>, Vector6<f64>, bool);

impl Convolution {
    /// The velocity history and its bookkeeping, as checkpoint bytes (the delay line of the FFT
    /// sum is not saved: it is formed again from the history, to the same bits).
    pub fn save_memory(&self) -> Result<Vec<u8>, fwt_core::SubsystemError> {
        fwt_core::checkpoint::encode(&(
            &self.history.values,
            self.history.head,
            self.history.count,
            self.last_time,
            &self.history_force,
            self.prepared,
        ))
    }

    /// Restores what [`Self::save_memory`] wrote, on a convolution of the same kernel and step.
    pub fn restore_memory(&mut self, bytes: &[u8]) -> Result<(), fwt_core::SubsystemError> {
        let (values, head, count, last_time, history_force, prepared): ConvolutionMemory =
            fwt_core::checkpoint::decode(bytes, "radiation convolution")?;
        let ring = self.history.ring;
        if values.iter().any(|h| h.len() != 2 * ring) || head >= ring.max(1) {
            return Err(fwt_core::SubsystemError::Failed(format!(
                "the checkpointed convolution history has {} samples per DoF, this kernel needs {}",
                values[0].len() / 2,
                ring
            )));
        }
        self.history = History {
            values,
            ring,
            head,
            count,
        };
        self.last_time = last_time;
        self.history_force = history_force;
        self.prepared = prepared;
        if let Some(fft) = &mut self.fft {
            fft.invalidate();
        }
        Ok(())
    }

    /// A convolution with an empty history, sampled at the kernel's own step until a different
    /// step is seen; the history part by [`HistorySum::Auto`].
    pub fn new(kernel: RadiationKernel) -> Result<Self, HydroError> {
        Self::with_history_sum(kernel, HistorySum::Auto)
    }

    /// As [`Self::new`], with the history part evaluated as `method` says.
    pub fn with_history_sum(
        kernel: RadiationKernel,
        method: HistorySum,
    ) -> Result<Self, HydroError> {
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
        if method == HistorySum::Partitioned(0) {
            return Err(HydroError::invalid("block length", "must be at least 1"));
        }
        let step = kernel.dt;
        let mut c = Convolution {
            source: kernel.clone(),
            method,
            step,
            k0: Matrix6::zeros(),
            pairs: Vec::new(),
            lags: 0,
            history: History::new(0),
            fft: None,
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
        self.lags = k.values.len() - 1;
        let block = match self.method {
            HistorySum::Auto => (self.lags >= FFT_MIN_LAGS).then(|| block_length_for(self.lags)),
            HistorySum::Direct => None,
            HistorySum::Partitioned(b) => Some(b),
        };
        self.fft = block.and_then(|b| Partitioned::new(&self.pairs, self.lags, b));
        // The FFT reaches back to the start of input block k - P - 1 from any step of output
        // block k: (P + 2) B samples, more than the N - 1 of the window.
        let ring = match &self.fft {
            Some(p) => (p.segments + 2) * p.block,
            None => self.lags,
        };
        self.history = History::new(ring);
    }

    /// Number of kernel entries convolved (non-zero DoF pairs).
    pub fn active_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// Block length `B` of the partitioned FFT sum, `None` when the history part is summed
    /// directly.
    pub fn block_length(&self) -> Option<usize> {
        self.fft.as_ref().map(|p| p.block)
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
            if self.history.count > 1 {
                return Err(format!(
                    "radiation convolution needs a constant step: history recorded at {} s, now {h} s",
                    self.step
                ));
            }
            let kept = (self.history.count == 1).then(|| self.history.newest());
            let resampled = self.source.resampled(h).map_err(|e| e.to_string())?;
            if resampled.values.len() < 2 {
                return Err(format!(
                    "radiation convolution: step {h} s is longer than the kernel"
                ));
            }
            self.step = h;
            self.sample(&resampled);
            if let Some(v) = kept {
                self.history.push(&v);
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
        let f = match &mut self.fft {
            None => direct_part(&self.pairs, &self.history, self.lags, self.lags),
            Some(fft) => {
                let mut f = direct_part(&self.pairs, &self.history, self.lags, fft.block - 1);
                fft.update_tail(&self.pairs, &self.history);
                let (count, block) = (self.history.count, fft.block);
                if count >= block {
                    let r = count % block;
                    for i in 0..6 {
                        f[i] += fft.tail[i][r];
                    }
                }
                f
            }
        };
        self.history_force = f * self.step;
        self.prepared = true;
        Ok(())
    }

    /// Commits the converged velocity at time `t`; a repeated call at the same time replaces it.
    pub fn end_step(&mut self, t: f64, v: &Vector6<f64>) {
        if let Some(last) = self.last_time
            && (t - last).abs() <= 1e-9 * self.step
            && self.history.count > 0
        {
            self.history.write_newest(v);
            if let Some(fft) = &mut self.fft {
                fft.newest_replaced(self.history.count);
            }
            return;
        }
        self.history.push(v);
        self.last_time = Some(t);
    }

    /// Forgets the history (e.g. for a restart).
    pub fn reset(&mut self) {
        self.history.head = 0;
        self.history.count = 0;
        self.last_time = None;
        self.history_force = Vector6::zeros();
        self.prepared = false;
        if let Some(fft) = &mut self.fft {
            fft.invalidate();
        }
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

    use rand::{Rng, SeedableRng};

    /// `n` samples at 0.0125 s: a random damped oscillation plus 30 % white noise per entry (so
    /// that every lag up to the last matters); off-diagonal entries zero with probability 0.4.
    fn random_kernel(n: usize, seed: u64) -> RadiationKernel {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let dt = 0.0125;
        let shape: Vec<Option<(f64, f64, f64, f64)>> = (0..36)
            .map(|e| {
                let amplitude = 10f64.powf(rng.random_range(4.0..7.0));
                let params = (
                    amplitude,
                    rng.random_range(0.02..0.5),
                    rng.random_range(0.2..3.0),
                    rng.random_range(0.0..std::f64::consts::TAU),
                );
                (e % 7 == 0 || rng.random_range(0.0..1.0) > 0.4).then_some(params)
            })
            .collect();
        let values = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let mut m = Matrix6::zeros();
                for (e, s) in shape.iter().enumerate() {
                    if let Some((a, decay, w, phase)) = s {
                        let noise: f64 = rng.random_range(-0.3..0.3);
                        m[(e / 6, e % 6)] =
                            a * ((-decay * t).exp() * (w * t + phase).cos() + noise);
                    }
                }
                m
            })
            .collect();
        RadiationKernel { dt, values }
    }

    fn random_velocities(steps: usize, seed: u64) -> Vec<Vector6<f64>> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..steps)
            .map(|_| Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0)))
            .collect()
    }

    /// The memory force of every step `1 .. v.len() - 1` for the velocities `v` at step `h`.
    fn forces(c: &mut Convolution, v: &[Vector6<f64>], h: f64) -> Vec<Vector6<f64>> {
        c.end_step(0.0, &v[0]);
        (1..v.len())
            .map(|k| {
                let t = k as f64 * h;
                c.begin_step(t, h).unwrap();
                let f = c.force(&v[k]);
                c.end_step(t, &v[k]);
                f
            })
            .collect()
    }

    /// `max |a - b|` per DoF over the run relative to that DoF's `max |b|`, the worst DoF.
    fn max_relative_difference(a: &[Vector6<f64>], b: &[Vector6<f64>]) -> f64 {
        (0..6)
            .map(|i| {
                let scale = b.iter().map(|f| f[i].abs()).fold(0.0, f64::max);
                let diff = a.iter().zip(b).map(|(x, y)| (x[i] - y[i]).abs());
                diff.fold(0.0, f64::max) / scale
            })
            .fold(0.0, f64::max)
    }

    fn fft_against_direct(kernel: &RadiationKernel, sum: HistorySum, h: f64, steps: usize) -> f64 {
        let v = random_velocities(steps, 11);
        let mut fft = Convolution::with_history_sum(kernel.clone(), sum).unwrap();
        let mut direct = Convolution::with_history_sum(kernel.clone(), HistorySum::Direct).unwrap();
        let a = forces(&mut fft, &v, h);
        let b = forces(&mut direct, &v, h);
        assert!(fft.block_length().is_some());
        assert_eq!(direct.block_length(), None);
        max_relative_difference(&a, &b)
    }

    /// N = 4801 (the barge's; B = 192, N - 1 = 25 B: the last segment holds one lag), 3 N steps:
    /// the window fills, then slides. Measured 1.3e-15 of the force scale.
    #[test]
    fn partitioned_fft_sum_matches_the_direct_sum() {
        let kernel = random_kernel(4801, 3);
        let c = Convolution::new(kernel.clone()).unwrap();
        assert_eq!(c.block_length(), Some(block_length_for(4800)));
        assert!(
            c.active_pairs() > 6 && c.active_pairs() < 36,
            "{}",
            c.active_pairs()
        );
        let d = fft_against_direct(&kernel, HistorySum::Auto, kernel.dt, 3 * 4801);
        eprintln!(
            "FFT vs direct, N = 4801, B = {:?}: {d:.3e}",
            c.block_length()
        );
        assert!(d < 1e-14, "{d:e}");
    }

    /// N - 1 not a multiple of B (4800 = 37.5 x 128, 999 = 15.6 x 64 and 27 x 37), B = 1 (every
    /// lag a segment), and a kernel resampled to twice its step at the first `begin_step` (2400
    /// lags, B = 128). Measured 1.1e-15, 8.2e-16, 1.5e-15, 1.9e-15 and 9.0e-16.
    #[test]
    fn partitioned_fft_sum_matches_the_direct_sum_for_other_partitions() {
        let kernel = random_kernel(4801, 5);
        for (sum, n) in [(128, 4801), (64, 1000), (37, 1000), (1, 120)] {
            let k = RadiationKernel {
                dt: kernel.dt,
                values: kernel.values[..n].to_vec(),
            };
            let d = fft_against_direct(&k, HistorySum::Partitioned(sum), k.dt, 3 * n);
            eprintln!("FFT vs direct, N = {n}, B = {sum}: {d:.3e}");
            assert!(d < 1e-14, "N = {n}, B = {sum}: {d:e}");
        }
        let d = fft_against_direct(&kernel, HistorySum::Auto, 2.0 * kernel.dt, 3 * 2401);
        eprintln!("FFT vs direct, resampled to N = 2401: {d:.3e}");
        assert!(d < 1e-14, "{d:e}");
    }

    #[test]
    fn block_lengths_follow_the_measured_optimum() {
        let chosen: Vec<usize> = [256, 512, 1024, 2400, 4800]
            .iter()
            .map(|&lags| block_length_for(lags))
            .collect();
        assert_eq!(chosen, [48, 64, 96, 128, 192]);
    }

    /// N - 1 < B, or below the threshold: the direct sum itself, to the bit.
    #[test]
    fn short_kernels_keep_the_direct_sum() {
        let kernel = random_kernel(FFT_MIN_LAGS, 9);
        let v = random_velocities(3 * FFT_MIN_LAGS, 1);
        let mut direct = Convolution::with_history_sum(kernel.clone(), HistorySum::Direct).unwrap();
        let reference = forces(&mut direct, &v, kernel.dt);
        for sum in [HistorySum::Auto, HistorySum::Partitioned(FFT_MIN_LAGS)] {
            let mut c = Convolution::with_history_sum(kernel.clone(), sum).unwrap();
            assert_eq!(c.block_length(), None, "{sum:?}");
            let f = forces(&mut c, &v, kernel.dt);
            assert!(f.iter().zip(&reference).all(|(a, b)| a == b), "{sum:?}");
        }
        assert!(Convolution::with_history_sum(kernel, HistorySum::Partitioned(0)).is_err());
    }

    /// A step of the coordinator as it may come: `begin_step` twice, the velocity committed
    /// twice (the second replaces the first), and at times the previous velocity replaced after
    /// the next `begin_step` and that `begin_step` repeated. Identical bits for the repeats, the
    /// direct sum to rounding (measured 8.7e-16 of the force scale).
    #[test]
    fn repeated_begin_and_end_steps_follow_the_direct_sum() {
        let kernel = random_kernel(1201, 4);
        let h = kernel.dt;
        let v = random_velocities(4000, 2);
        let mut fft =
            Convolution::with_history_sum(kernel.clone(), HistorySum::Partitioned(64)).unwrap();
        let mut direct = Convolution::with_history_sum(kernel, HistorySum::Direct).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for c in [&mut fft, &mut direct] {
            c.end_step(0.0, &v[0]);
        }
        for k in 1..v.len() {
            let t = k as f64 * h;
            for (c, out) in [(&mut fft, &mut a), (&mut direct, &mut b)] {
                c.begin_step(t, h).unwrap();
                let first = c.force(&v[k]);
                c.begin_step(t, h).unwrap();
                assert_eq!(first, c.force(&v[k]), "repeated begin_step at step {k}");
                if k % 64 == 0 || k % 7 == 0 {
                    // the previous step committed again with another velocity
                    c.end_step(t - h, &(v[k - 1] * 0.5));
                    c.begin_step(t, h).unwrap();
                }
                out.push(c.force(&v[k]));
                c.end_step(t, &(v[k] * 2.0));
                c.end_step(t, &v[k]);
            }
        }
        let d = max_relative_difference(&a, &b);
        eprintln!("FFT vs direct, repeated and replaced steps: {d:.3e}");
        assert!(d < 1e-14, "{d:e}");
    }

    /// Restored in the middle of an output block (after `end_step`, and between `begin_step` and
    /// `end_step`), at a block start, and into a convolution that has run on other velocities:
    /// the forces that follow are those of the uninterrupted run, bit for bit.
    #[test]
    fn restored_checkpoint_gives_the_same_bits() {
        let kernel = random_kernel(1201, 6);
        let h = kernel.dt;
        let block = 64;
        let v = random_velocities(3000, 8);
        let sum = HistorySum::Partitioned(block);
        let mut whole = Convolution::with_history_sum(kernel.clone(), sum).unwrap();
        let reference = forces(&mut whole, &v, h);
        for (at, mid_step, other) in [
            (1500 + 17, false, false),
            (1500 + 33, true, false),
            (1024, false, false),
            (1024, true, true),
            (300 + 5, false, true),
        ] {
            let mut first = Convolution::with_history_sum(kernel.clone(), sum).unwrap();
            first.end_step(0.0, &v[0]);
            for k in 1..at {
                let t = k as f64 * h;
                first.begin_step(t, h).unwrap();
                first.end_step(t, &v[k]);
            }
            if mid_step {
                first.begin_step(at as f64 * h, h).unwrap();
            }
            let bytes = first.save_memory().unwrap();
            let mut resumed = Convolution::with_history_sum(kernel.clone(), sum).unwrap();
            if other {
                let _ = forces(&mut resumed, &random_velocities(2000, 99), h);
            }
            resumed.restore_memory(&bytes).unwrap();
            for k in at..v.len() {
                let t = k as f64 * h;
                if !(mid_step && k == at) {
                    resumed.begin_step(t, h).unwrap();
                }
                let f = resumed.force(&v[k]);
                assert!(
                    f.iter()
                        .zip(reference[k - 1].iter())
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "checkpoint at step {at} (mid step {mid_step}): step {k} differs by {:e}",
                    (f - reference[k - 1]).amax()
                );
                resumed.end_step(t, &v[k]);
            }
        }
    }

    /// After `reset` the partitioned sum starts again as a new convolution, to the bit.
    #[test]
    fn reset_forgets_the_history() {
        let kernel = random_kernel(1201, 12);
        let sum = HistorySum::Partitioned(64);
        let v = random_velocities(1500, 13);
        let fresh = forces(
            &mut Convolution::with_history_sum(kernel.clone(), sum).unwrap(),
            &v,
            kernel.dt,
        );
        let mut c = Convolution::with_history_sum(kernel.clone(), sum).unwrap();
        let _ = forces(&mut c, &random_velocities(1000, 14), kernel.dt);
        c.reset();
        assert_eq!(c.current_velocity_gain(), Matrix6::zeros());
        assert_eq!(forces(&mut c, &v, kernel.dt), fresh);
    }

    #[test]
    fn multiply_accumulate_paths_agree() {
        let n = 129;
        let x: Vec<f64> = (0..2 * n).map(|k| (k as f64 * 0.37).sin()).collect();
        let g: Vec<f64> = (0..2 * n).map(|k| (k as f64 * 0.11).cos()).collect();
        let (xr, xi) = x.split_at(n);
        let (gr, gi) = g.split_at(n);
        let mut fused = Split::zeros(n);
        multiply_accumulate(&mut fused, (xr, xi), (gr, gi));
        let mut plain = Split::zeros(n);
        multiply_accumulate_with(&mut plain, (xr, xi), (gr, gi), false);
        for f in 0..n {
            let exact = Complex::new(xr[f], xi[f]) * Complex::new(gr[f], gi[f]);
            for s in [&fused, &plain] {
                assert!((s.re[f] - exact.re).abs() < 1e-15 && (s.im[f] - exact.im).abs() < 1e-15);
            }
        }
    }
}
