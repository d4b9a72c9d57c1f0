//! Dense LU (real or complex) with an explicit parallelism setting, so a solver can run with
//! `Par::Seq` inside a rayon loop over poses.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_unit_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Accum, Mat, MatMut, MatRef, Par};
use num_complex::Complex64 as C64;

/// The scalars the LU works with: `f64` and `Complex64`.
pub trait Scalar: faer::traits::ComplexField + Copy {
    /// |x|.
    fn magnitude(self) -> f64;
}

impl Scalar for f64 {
    fn magnitude(self) -> f64 {
        self.abs()
    }
}

impl Scalar for C64 {
    fn magnitude(self) -> f64 {
        self.norm()
    }
}

/// LU factors of a square matrix with row permutation: P A = L U.
pub struct Lu<T: Scalar = C64> {
    lu: Mat<T>,
    perm: Vec<usize>,
    singular: bool,
}

impl<T: Scalar> Lu<T> {
    /// Factor `a` in place.
    pub fn factor(mut a: Mat<T>, par: Par) -> Self {
        let n = a.nrows();
        let mut perm = vec![0usize; n];
        let mut perm_inv = vec![0usize; n];
        let req = lu_in_place_scratch::<usize, T>(n, n, par, Default::default());
        let mut buf = MemBuffer::new(req);
        lu_in_place(
            a.as_mut(),
            &mut perm,
            &mut perm_inv,
            par,
            MemStack::new(&mut buf),
            Default::default(),
        );
        // Scalar loops follow every kernel call: leave no dirty upper SIMD state behind.
        fwt_core::simd::clear_upper_simd_state();
        let scale = (0..n).map(|i| a[(i, i)].magnitude()).fold(0.0, f64::max);
        let singular = n > 0
            && (0..n).any(|i| {
                a[(i, i)].magnitude().partial_cmp(&(1e-14 * scale))
                    != Some(std::cmp::Ordering::Greater)
            });
        Self {
            lu: a,
            perm,
            singular,
        }
    }

    /// Whether a pivot vanished (relative to the largest one) or is not finite.
    pub fn is_singular(&self) -> bool {
        self.singular
    }

    /// Solve A X = B in place.
    pub fn solve_in_place(&self, mut b: MatMut<'_, T>, par: Par) {
        let n = self.lu.nrows();
        let k = b.ncols();
        let mut tmp = vec![T::zero_impl(); n];
        for j in 0..k {
            for i in 0..n {
                tmp[i] = b[(self.perm[i], j)];
            }
            for i in 0..n {
                b[(i, j)] = tmp[i];
            }
        }
        solve_unit_lower_triangular_in_place(self.lu.as_ref(), b.as_mut(), par);
        solve_upper_triangular_in_place(self.lu.as_ref(), b.as_mut(), par);
        fwt_core::simd::clear_upper_simd_state();
    }

    /// Solve A X = B.
    pub fn solve(&self, b: &Mat<T>, par: Par) -> Mat<T> {
        let mut x = b.clone();
        self.solve_in_place(x.as_mut(), par);
        x
    }
}

/// a * b with explicit parallelism.
pub fn mul<T: faer::traits::ComplexField>(a: MatRef<'_, T>, b: MatRef<'_, T>, par: Par) -> Mat<T> {
    let mut c = Mat::<T>::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, T::one_impl(), par);
    fwt_core::simd::clear_upper_simd_state();
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solve_reproduces_right_hand_side() {
        let n = 37;
        let a = Mat::<C64>::from_fn(n, n, |i, j| {
            let t = (i * 7 + j * 13) as f64;
            C64::new(
                (t * 0.37).sin() + if i == j { 3.0 } else { 0.0 },
                (t * 0.11).cos(),
            )
        });
        let b = Mat::<C64>::from_fn(n, 3, |i, j| C64::new(i as f64 - j as f64, 1.0));
        let lu = Lu::factor(a.clone(), Par::Seq);
        assert!(!lu.is_singular());
        let x = lu.solve(&b, Par::Seq);
        let r = &a * &x - &b;
        assert!(r.norm_max() < 1e-12 * b.norm_max());
    }
}
