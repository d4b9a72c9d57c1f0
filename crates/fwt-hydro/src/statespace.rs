//! State-space radiation model (thesis Eq. 2.6-2.10) and its realisation from the sampled
//! impulse response by the eigensystem realisation algorithm (ERA, Hankel SVD).
//!
//! ```text
//!   dx/dt = A x + B xi_dot,   F_r = C x          (D = 0: strictly proper, Eq. 2.7)
//!   K_hat(t) = C exp(A t) B,  K_hat(i w) = C (i w I - A)^-1 B
//! ```
//!
//! ERA (MIMO, all 6 x 6 entries at once): with the DoF scaling `S = diag(1, 1, 1, L, L, L)`
//! (thesis 2.2.1.1, `Kf = Ku`), the scaled samples `Y_k = S^-1 K(k D) S^-1` are Markov
//! parameters `Y_k = C_s A_d^k B_s` of the discrete system with `A_d = exp(A D)`. The block Hankel
//! matrices `H0 = [Y_{p+q}]`, `H1 = [Y_{p+q+1}]` give, from the truncated SVD `H0 ~ U_n S_n V_n^T`,
//! `A_d = S_n^-1/2 U_n^T H1 V_n S_n^-1/2`, `B_s = S_n^1/2 V_n^T[:, :6]`, `C_s = U_n[:6, :] S_n^1/2`.
//! The continuous poles are `p = ln(lambda) / D` in modal coordinates; a pole outside the unit
//! circle is reflected inside (`|lambda| -> 1/|lambda|`, same frequency) so the model is stable,
//! and poles on the negative real axis (at the Nyquist frequency, no real continuous-time
//! counterpart) are dropped. The result is returned in the real block-diagonal (real Jordan) form
//! of Eq. (2.8)-(2.10) with `B = B_s S`, `C = S C_s`.

use faer::Mat;
use nalgebra::{Complex, DMatrix, Matrix6, Vector6};

use crate::error::HydroError;
use crate::kernel::RadiationKernel;

/// Continuous-time radiation state-space model `dx/dt = A x + B [v; omega]`, `F_r = C x`.
#[derive(Clone, Debug)]
pub struct RadiationStateSpace {
    /// `n x n` (1/s).
    pub a: Mat<f64>,
    /// `n x 6`.
    pub b: Mat<f64>,
    /// `6 x n`.
    pub c: Mat<f64>,
}

impl RadiationStateSpace {
    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Checks the shapes and finiteness.
    pub fn validate(&self) -> Result<(), HydroError> {
        let n = self.a.nrows();
        if self.a.ncols() != n
            || self.b.nrows() != n
            || self.b.ncols() != 6
            || self.c.nrows() != 6
            || self.c.ncols() != n
        {
            return Err(HydroError::invalid(
                "state-space radiation",
                format!(
                    "shapes must be A n x n, B n x 6, C 6 x n; got A {}x{}, B {}x{}, C {}x{}",
                    self.a.nrows(),
                    self.a.ncols(),
                    self.b.nrows(),
                    self.b.ncols(),
                    self.c.nrows(),
                    self.c.ncols()
                ),
            ));
        }
        let finite =
            |m: &Mat<f64>| (0..m.nrows()).all(|i| (0..m.ncols()).all(|j| m[(i, j)].is_finite()));
        if !(finite(&self.a) && finite(&self.b) && finite(&self.c)) {
            return Err(HydroError::invalid(
                "state-space radiation",
                "non-finite entry",
            ));
        }
        Ok(())
    }

    /// The non-zero entries, for fast repeated evaluation (the ERA model is block diagonal).
    pub fn sparse(&self) -> SparseStateSpace {
        let nz = |m: &Mat<f64>| -> Vec<Vec<(usize, f64)>> {
            (0..m.nrows())
                .map(|i| {
                    (0..m.ncols())
                        .filter(|&j| m[(i, j)] != 0.0)
                        .map(|j| (j, m[(i, j)]))
                        .collect()
                })
                .collect()
        };
        SparseStateSpace {
            a: nz(&self.a),
            b: nz(&self.b),
            c: nz(&self.c),
        }
    }

    /// `dx/dt = A x + B u`.
    pub fn derivative(&self, x: &[f64], u: &Vector6<f64>, xdot: &mut [f64]) {
        let n = self.order();
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                s += self.a[(i, k)] * x[k];
            }
            for j in 0..6 {
                s += self.b[(i, j)] * u[j];
            }
            xdot[i] = s;
        }
    }

    /// `F_r = C x`.
    pub fn force(&self, x: &[f64]) -> Vector6<f64> {
        Vector6::from_fn(|i, _| (0..self.order()).map(|k| self.c[(i, k)] * x[k]).sum())
    }

    /// Frequency response `C (i w I - A)^-1 B` (compare with `B(w) + i w (A(w) - A_inf)`, Eq. 2.4).
    pub fn frequency_response(&self, omega: f64) -> Result<Matrix6<Complex<f64>>, HydroError> {
        let n = self.order();
        let m = DMatrix::from_fn(n, n, |i, j| {
            let d = if i == j {
                Complex::new(0.0, omega)
            } else {
                Complex::new(0.0, 0.0)
            };
            d - Complex::new(self.a[(i, j)], 0.0)
        });
        let b = DMatrix::from_fn(n, 6, |i, j| Complex::new(self.b[(i, j)], 0.0));
        let x = m.lu().solve(&b).ok_or_else(|| HydroError::Numerical {
            what: "frequency response".into(),
            reason: format!("i w I - A singular at w = {omega}"),
        })?;
        Ok(Matrix6::from_fn(|i, j| {
            (0..n).map(|k| x[(k, j)] * self.c[(i, k)]).sum()
        }))
    }

    /// Largest real part of the eigenvalues of `A` (negative for a stable model).
    pub fn spectral_abscissa(&self) -> Result<f64, HydroError> {
        let ev = self.a.eigenvalues().map_err(|e| HydroError::Numerical {
            what: "eigenvalues of A".into(),
            reason: format!("{e:?}"),
        })?;
        Ok(ev.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max))
    }
}

/// Row-wise non-zero entries of `A`, `B`, `C` (see [`RadiationStateSpace::sparse`]).
#[derive(Clone, Debug, Default)]
pub struct SparseStateSpace {
    a: Vec<Vec<(usize, f64)>>,
    b: Vec<Vec<(usize, f64)>>,
    c: Vec<Vec<(usize, f64)>>,
}

impl SparseStateSpace {
    /// `dx/dt = A x + B u`.
    pub fn derivative(&self, x: &[f64], u: &Vector6<f64>, xdot: &mut [f64]) {
        for (i, (ra, rb)) in self.a.iter().zip(&self.b).enumerate() {
            xdot[i] = ra.iter().map(|&(k, v)| v * x[k]).sum::<f64>()
                + rb.iter().map(|&(j, v)| v * u[j]).sum::<f64>();
        }
    }
    /// `F_r = C x`.
    pub fn force(&self, x: &[f64]) -> Vector6<f64> {
        Vector6::from_fn(|i, _| self.c[i].iter().map(|&(k, v)| v * x[k]).sum())
    }
}

/// Settings of the ERA realisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EraSettings {
    /// Number of states per coupled DoF group (an upper bound: fewer when the group's Hankel
    /// matrix has lower numerical rank; Nyquist poles are dropped).
    pub order: usize,
    /// Sampling step `D` used for the Markov parameters (s); rounded to a multiple of the kernel step.
    pub sample_step: f64,
    /// Block rows and columns of the Hankel matrix: lags up to `2 blocks D` seconds; lags past
    /// the kernel's truncation time enter as zeros.
    pub blocks: usize,
    /// Length scale `L` of the rotational DoFs in the scaling `diag(1, 1, 1, L, L, L)` (m).
    pub rotation_scale: f64,
    /// Poles with a damping ratio `-Re(p) / |p|` below this are given this damping ratio (same
    /// imaginary part). ERA fits lightly damped modes to kernels that have not decayed at the
    /// truncation time; undamped, they would keep ringing where the (truncated) kernel is zero.
    pub min_damping_ratio: f64,
}

impl Default for EraSettings {
    fn default() -> Self {
        EraSettings {
            order: 40,
            sample_step: 0.4,
            blocks: 150,
            rotation_scale: 10.0,
            min_damping_ratio: 0.0,
        }
    }
}

/// What the realisation did, for reports.
#[derive(Clone, Debug, PartialEq)]
pub struct EraReport {
    /// Singular values of the scaled Hankel matrix (descending), the first `2 order` or so.
    pub hankel_singular_values: Vec<f64>,
    /// Poles reflected into the left half-plane.
    pub reflected_poles: usize,
    /// Poles dropped (negative real discrete eigenvalues).
    pub dropped_poles: usize,
    /// Poles whose damping ratio was raised to `min_damping_ratio`.
    pub damped_poles: usize,
    /// The coupled DoF groups (0-based) and the number of states realised for each.
    pub groups: Vec<(Vec<usize>, usize)>,
}

/// DoF groups connected through kernel entries above round-off (`1e-6` of the diagonal scale).
pub fn coupled_groups(kernel: &RadiationKernel) -> Vec<Vec<usize>> {
    let peak = |i: usize, j: usize| {
        kernel
            .values
            .iter()
            .map(|m| m[(i, j)].abs())
            .fold(0.0, f64::max)
    };
    let diag: Vec<f64> = (0..6).map(|i| peak(i, i)).collect();
    let linked = |i: usize, j: usize| {
        let scale = (diag[i] * diag[j]).sqrt();
        let p = peak(i, j).max(peak(j, i));
        p > 0.0 && p > 1e-6 * scale
    };
    let mut group_of = [usize::MAX; 6];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for start in 0..6 {
        if group_of[start] != usize::MAX
            || !linked(start, start) && !(0..6).any(|j| j != start && linked(start, j))
        {
            continue;
        }
        let g = groups.len();
        let mut members = vec![start];
        group_of[start] = g;
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            for j in 0..6 {
                if group_of[j] == usize::MAX && linked(i, j) {
                    group_of[j] = g;
                    members.push(j);
                }
            }
            k += 1;
        }
        members.sort_unstable();
        groups.push(members);
    }
    groups
}

impl RadiationStateSpace {
    /// Realises the sampled kernel as a stable continuous-time model (see the module docs).
    ///
    /// The DoFs are first split into groups coupled through non-zero kernel entries (for a
    /// doubly symmetric barge: {surge, pitch}, {sway, roll}, {heave}, {yaw}); each group is
    /// realised by its own MIMO ERA with `settings.order` states (at most), so that a weakly
    /// excited but long-ringing group (heave near a moonpool resonance) is not starved of states
    /// by the Hankel energy of the others. The model is block diagonal over the groups.
    pub fn from_kernel_era(
        kernel: &RadiationKernel,
        settings: &EraSettings,
    ) -> Result<(Self, EraReport), HydroError> {
        let EraSettings {
            order,
            sample_step,
            blocks,
            rotation_scale,
            min_damping_ratio,
        } = *settings;
        let stride = (sample_step / kernel.dt).round().max(1.0) as usize;
        let delta = stride as f64 * kernel.dt;
        let available = (kernel.values.len() - 1) / stride + 1;
        if blocks < 2 || blocks > 4 * available {
            return Err(HydroError::invalid(
                "blocks",
                format!(
                    "need 2 <= blocks <= {} at {delta} s, got {blocks}",
                    4 * available
                ),
            ));
        }
        if order == 0 {
            return Err(HydroError::invalid("order", "must be at least 1"));
        }
        if !(rotation_scale > 0.0) {
            return Err(HydroError::invalid(
                "rotation_scale",
                format!("must be positive, got {rotation_scale}"),
            ));
        }
        if !(0.0..1.0).contains(&min_damping_ratio) {
            return Err(HydroError::invalid(
                "min_damping_ratio",
                format!("must be in [0, 1), got {min_damping_ratio}"),
            ));
        }
        let s = [
            1.0,
            1.0,
            1.0,
            rotation_scale,
            rotation_scale,
            rotation_scale,
        ];
        let mut rows_b: Vec<[f64; 6]> = Vec::new();
        let mut cols_c: Vec<[f64; 6]> = Vec::new();
        let mut blocks_a: Vec<(usize, [f64; 4])> = Vec::new();
        let mut report = EraReport {
            hankel_singular_values: Vec::new(),
            reflected_poles: 0,
            dropped_poles: 0,
            damped_poles: 0,
            groups: Vec::new(),
        };
        for dofs in coupled_groups(kernel) {
            let m = dofs.len();
            let group_order = order.min(m * blocks);
            // Beyond the truncation time the kernel is zero, and the Hankel matrix says so: the
            // realisation then has to decay where the convolution stops.
            let markov = |k: usize, a: usize, b: usize| {
                if k < available {
                    kernel.values[k * stride][(dofs[a], dofs[b])] / (s[dofs[a]] * s[dofs[b]])
                } else {
                    0.0
                }
            };
            let dim = m * blocks;
            let h0 = Mat::<f64>::from_fn(dim, dim, |r, c| markov(r / m + c / m, r % m, c % m));
            let h1 = Mat::<f64>::from_fn(dim, dim, |r, c| markov(r / m + c / m + 1, r % m, c % m));
            let svd = h0.thin_svd().map_err(|e| HydroError::Numerical {
                what: "Hankel SVD".into(),
                reason: format!("{e:?}"),
            })?;
            let sv = svd.S().column_vector();
            let (u, v) = (svd.U(), svd.V());
            // Drop directions at round-off level (a group may be rank deficient).
            let n = (0..group_order)
                .take_while(|&k| sv[k] > 1e-12 * sv[0])
                .count();
            report
                .hankel_singular_values
                .extend((0..(2 * n).min(sv.nrows())).map(|k| sv[k]));
            if n == 0 {
                continue;
            }
            let root: Vec<f64> = (0..n).map(|k| sv[k].sqrt()).collect();
            // A_d = S^-1/2 U^T H1 V S^-1/2, B = S^1/2 V^T[:, :m], C = U[:m, :] S^1/2
            let un = u.subcols(0, n);
            let vn = v.subcols(0, n);
            let h1v = &h1 * vn;
            let ad_core = un.transpose() * &h1v;
            let ad = Mat::<f64>::from_fn(n, n, |i, j| ad_core[(i, j)] / (root[i] * root[j]));
            let bs = DMatrix::from_fn(n, m, |i, j| Complex::new(root[i] * vn[(j, i)], 0.0));
            let cs = DMatrix::from_fn(m, n, |i, j| Complex::new(un[(i, j)] * root[j], 0.0));
            let evd = ad.eigen().map_err(|e| HydroError::Numerical {
                what: "eigen-decomposition of A_d".into(),
                reason: format!("{e:?}"),
            })?;
            let lambda: Vec<Complex<f64>> = (0..n).map(|k| evd.S().column_vector()[k]).collect();
            let vecs = DMatrix::from_fn(n, n, |i, j| evd.U()[(i, j)]);
            let inv = vecs
                .clone()
                .try_inverse()
                .ok_or_else(|| HydroError::Numerical {
                    what: "ERA modal form".into(),
                    reason: "eigenvectors of A_d are not independent".into(),
                })?;
            let bm = &inv * bs;
            let cm = cs * &vecs;
            let before = rows_b.len();
            for k in 0..n {
                let mut l = lambda[k];
                let tiny = 1e-12 * l.norm();
                if l.im < -tiny {
                    continue; // conjugate partner of a pair handled at its positive-imaginary member
                }
                if l.im.abs() <= tiny && l.re <= 0.0 {
                    report.dropped_poles += 1;
                    continue;
                }
                if l.norm() >= 1.0 {
                    l /= l.norm_sqr();
                    report.reflected_poles += 1;
                }
                let mut p = l.ln() / delta;
                if -p.re < min_damping_ratio * p.norm() {
                    p.re = -min_damping_ratio
                        / (1.0 - min_damping_ratio * min_damping_ratio).sqrt()
                        * p.im.abs();
                    report.damped_poles += 1;
                }
                let full_b = |row: &dyn Fn(usize) -> f64| -> [f64; 6] {
                    let mut r = [0.0; 6];
                    for (a, &d) in dofs.iter().enumerate() {
                        r[d] = row(a) * s[d];
                    }
                    r
                };
                let full_c = |col: &dyn Fn(usize) -> f64| -> [f64; 6] {
                    let mut c = [0.0; 6];
                    for (a, &d) in dofs.iter().enumerate() {
                        c[d] = col(a) * s[d];
                    }
                    c
                };
                if l.im.abs() <= tiny {
                    // Real mode: remove the arbitrary phase of the complex eigenvector.
                    let (mut best, mut phase) = (0.0, Complex::new(1.0, 0.0));
                    for i in 0..n {
                        if vecs[(i, k)].norm() > best {
                            best = vecs[(i, k)].norm();
                            phase = vecs[(i, k)] / best;
                        }
                    }
                    blocks_a.push((1, [p.re, 0.0, 0.0, 0.0]));
                    rows_b.push(full_b(&|a| (bm[(k, a)] * phase).re));
                    cols_c.push(full_c(&|a| (cm[(a, k)] / phase).re));
                } else {
                    blocks_a.push((2, [p.re, -p.im, p.im, p.re]));
                    rows_b.push(full_b(&|a| bm[(k, a)].re));
                    rows_b.push(full_b(&|a| bm[(k, a)].im));
                    cols_c.push(full_c(&|a| 2.0 * cm[(a, k)].re));
                    cols_c.push(full_c(&|a| -2.0 * cm[(a, k)].im));
                }
            }
            report.groups.push((dofs.clone(), rows_b.len() - before));
        }
        let n = rows_b.len();
        if n == 0 {
            return Err(HydroError::Numerical {
                what: "ERA".into(),
                reason: "the kernel is zero".into(),
            });
        }
        let mut a = Mat::<f64>::zeros(n, n);
        let mut at = 0;
        for (size, e) in &blocks_a {
            if *size == 1 {
                a[(at, at)] = e[0];
            } else {
                a[(at, at)] = e[0];
                a[(at, at + 1)] = e[1];
                a[(at + 1, at)] = e[2];
                a[(at + 1, at + 1)] = e[3];
            }
            at += size;
        }
        let b = Mat::<f64>::from_fn(n, 6, |i, j| rows_b[i][j]);
        let c = Mat::<f64>::from_fn(6, n, |i, j| cols_c[j][i]);
        let model = RadiationStateSpace { a, b, c };
        model.validate()?;
        Ok((model, report))
    }

    /// `C exp(A t) B` by eigen-decomposition of `A` (for checks against the sampled kernel).
    pub fn impulse_response(&self, times: &[f64]) -> Result<Vec<Matrix6<f64>>, HydroError> {
        let n = self.order();
        let evd = self.a.eigen().map_err(|e| HydroError::Numerical {
            what: "eigen-decomposition of A".into(),
            reason: format!("{e:?}"),
        })?;
        let vecs = DMatrix::from_fn(n, n, |i, j| evd.U()[(i, j)]);
        let inv = vecs
            .clone()
            .try_inverse()
            .ok_or_else(|| HydroError::Numerical {
                what: "impulse response".into(),
                reason: "defective A".into(),
            })?;
        let bm = &inv * DMatrix::from_fn(n, 6, |i, j| Complex::new(self.b[(i, j)], 0.0));
        let cm = DMatrix::from_fn(6, n, |i, j| Complex::new(self.c[(i, j)], 0.0)) * &vecs;
        let p: Vec<Complex<f64>> = (0..n).map(|k| evd.S().column_vector()[k]).collect();
        Ok(times
            .iter()
            .map(|&t| {
                Matrix6::from_fn(|i, j| {
                    (0..n)
                        .map(|k| cm[(i, k)] * (p[k] * t).exp() * bm[(k, j)])
                        .sum::<Complex<f64>>()
                        .re
                })
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A kernel that is exactly a sum of damped modes with rank-1 residues must be realised
    /// exactly at its minimal order (2 + 2 + 1 states).
    #[test]
    fn era_recovers_an_exact_low_order_kernel() {
        let dt = 0.05;
        let scale = [1.0, 1.0, 1.0, 10.0, 10.0, 10.0];
        let kernel_at = |t: f64| {
            let modes = [
                ((-0.3 * t).exp() * (1.1 * t).cos(), [1.0e3, 3.0e3]),
                ((-0.4 * t).exp() * (0.7 * t).sin(), [1.0e3, -2.0e3]),
                ((-0.5 * t).exp(), [0.0, 1.0e3]),
            ];
            let mut m = Matrix6::zeros();
            for (f, r) in modes {
                for (a, i) in [(0, 0), (1, 4)] {
                    for (b, j) in [(0, 0), (1, 4)] {
                        m[(i, j)] += f * r[a] * r[b] * scale[i] * scale[j];
                    }
                }
            }
            m
        };
        let kernel = RadiationKernel {
            dt,
            values: (0..1200).map(|k| kernel_at(k as f64 * dt)).collect(),
        };
        let (ss, rep) = RadiationStateSpace::from_kernel_era(
            &kernel,
            &EraSettings {
                order: 5,
                sample_step: 0.1,
                blocks: 60,
                rotation_scale: 10.0,
                min_damping_ratio: 0.0,
            },
        )
        .unwrap();
        assert!(ss.spectral_abscissa().unwrap() < 0.0);
        assert_eq!(rep.reflected_poles, 0);
        let times: Vec<f64> = (0..200).map(|k| k as f64 * 0.1).collect();
        let fit = ss.impulse_response(&times).unwrap();
        for (t, f) in times.iter().zip(&fit) {
            let e = kernel_at(*t);
            for (i, j) in [(0, 0), (4, 4), (0, 4), (4, 0)] {
                let size = (kernel_at(0.0)[(i, i)] * kernel_at(0.0)[(j, j)]).sqrt();
                assert!(
                    (f[(i, j)] - e[(i, j)]).abs() < 1e-6 * size,
                    "t {t} ({i},{j}): {} vs {}",
                    f[(i, j)],
                    e[(i, j)]
                );
            }
        }
    }
}
