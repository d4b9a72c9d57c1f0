//! Rectilinear grids of scheduling parameters and multilinear interpolation (thesis Fig. 4.5).
//!
//! On a grid with axes `p_k` (strictly increasing), a point `ρ` inside cell
//! `[p_k[i_k], p_k[i_k + 1]]` has local coordinates `s_k = (ρ_k − p_k[i_k]) / (p_k[i_k+1] − p_k[i_k])`
//! and every node value `M` is blended with the weights `Π_k (1 − s_k or s_k)` (linear in 1D,
//! bilinear in 2D). Applied to `[A, B, C]`, `λ∞` and the buoyancy it gives the LPV model
//! `M(ρ)`. Outside the grid the policy ([`OutOfGrid`]) clamps and counts, or fails; it never
//! extrapolates.

use crate::error::{LpvError, Result};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A rectilinear grid; node `(i_0, i_1, ...)` has the flat index `i_0 + n_0 (i_1 + n_1 (...))`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Grid {
    axes: Vec<Vec<f64>>,
}

impl Grid {
    /// A grid from its axes (each with at least 2 strictly increasing finite values).
    pub fn new(axes: Vec<Vec<f64>>) -> Result<Self> {
        if axes.is_empty() {
            return Err(LpvError::InvalidInput(
                "a grid needs at least one axis".into(),
            ));
        }
        for (k, a) in axes.iter().enumerate() {
            if a.len() < 2 {
                return Err(LpvError::InvalidInput(format!(
                    "grid axis {k} has {} values, at least 2 expected",
                    a.len()
                )));
            }
            if a.iter().any(|v| !v.is_finite()) || a.windows(2).any(|w| !(w[1] > w[0])) {
                return Err(LpvError::InvalidInput(format!(
                    "grid axis {k} must be finite and strictly increasing"
                )));
            }
        }
        Ok(Self { axes })
    }

    /// `count` evenly spaced values from `lo` to `hi`.
    pub fn linspace(lo: f64, hi: f64, count: usize) -> Vec<f64> {
        (0..count)
            .map(|i| lo + (hi - lo) * i as f64 / (count.max(2) - 1) as f64)
            .collect()
    }

    pub fn axes(&self) -> &[Vec<f64>] {
        &self.axes
    }
    pub fn dims(&self) -> usize {
        self.axes.len()
    }
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.len()).product()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Multi-index of a flat index.
    pub fn multi_index(&self, mut flat: usize) -> Vec<usize> {
        self.axes
            .iter()
            .map(|a| {
                let i = flat % a.len();
                flat /= a.len();
                i
            })
            .collect()
    }
    /// Flat index of a multi-index.
    pub fn flat_index(&self, idx: &[usize]) -> usize {
        let mut flat = 0;
        for k in (0..self.axes.len()).rev() {
            flat = flat * self.axes[k].len() + idx[k];
        }
        flat
    }
    /// Coordinates of a node.
    pub fn node(&self, flat: usize) -> Vec<f64> {
        self.multi_index(flat)
            .iter()
            .zip(&self.axes)
            .map(|(&i, a)| a[i])
            .collect()
    }
    /// Flat indices of the nodes one step away along one axis.
    pub fn neighbours(&self, flat: usize) -> Vec<usize> {
        let idx = self.multi_index(flat);
        let mut out = Vec::new();
        for k in 0..self.axes.len() {
            for step in [-1isize, 1] {
                let j = idx[k] as isize + step;
                if j >= 0 && (j as usize) < self.axes[k].len() {
                    let mut n = idx.clone();
                    n[k] = j as usize;
                    out.push(self.flat_index(&n));
                }
            }
        }
        out
    }
    /// The node nearest to `point`.
    pub fn nearest(&self, point: &[f64]) -> usize {
        let idx: Vec<usize> = self
            .axes
            .iter()
            .zip(point)
            .map(|(a, &p)| {
                (0..a.len())
                    .min_by(|&i, &j| (a[i] - p).abs().total_cmp(&(a[j] - p).abs()))
                    .unwrap_or(0)
            })
            .collect();
        self.flat_index(&idx)
    }
}

/// What to do when a scheduling parameter leaves the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutOfGrid {
    /// Use the value at the nearest grid boundary and count the event.
    Clamp,
    /// Fail with [`LpvError::OutOfGrid`].
    Error,
}

/// Multilinear interpolation weights with an out-of-grid policy and a counter of clamped
/// evaluations.
#[derive(Debug)]
pub struct Interpolator {
    pub grid: Grid,
    pub policy: OutOfGrid,
    clamped: AtomicUsize,
}

impl Clone for Interpolator {
    fn clone(&self) -> Self {
        Self {
            grid: self.grid.clone(),
            policy: self.policy,
            clamped: AtomicUsize::new(self.clamped_count()),
        }
    }
}

impl Interpolator {
    pub fn new(grid: Grid, policy: OutOfGrid) -> Self {
        Self {
            grid,
            policy,
            clamped: AtomicUsize::new(0),
        }
    }

    /// How many evaluations were clamped to the grid so far.
    pub fn clamped_count(&self) -> usize {
        self.clamped.load(Ordering::Relaxed)
    }

    /// The (flat node, weight) pairs of `point` (at most 2^dims, weights summing to 1).
    pub fn weights(&self, point: &[f64]) -> Result<Vec<(usize, f64)>> {
        let mut out = Vec::with_capacity(1 << self.grid.dims());
        self.weights_into(point, &mut out)?;
        Ok(out)
    }

    /// [`Interpolator::weights`] into a reused buffer (no allocation once it has grown);
    /// grids of up to 8 dimensions.
    pub fn weights_into(&self, point: &[f64], out: &mut Vec<(usize, f64)>) -> Result<()> {
        const MAX_DIMS: usize = 8;
        let g = &self.grid;
        if point.len() != g.dims() || g.dims() > MAX_DIMS {
            return Err(LpvError::Dimension(format!(
                "{} scheduling parameters for a {}-D grid (at most {MAX_DIMS})",
                point.len(),
                g.dims()
            )));
        }
        let mut cells = [(0usize, 0.0f64); MAX_DIMS];
        let mut clamped = false;
        for (k, (a, &p)) in g.axes.iter().zip(point).enumerate() {
            let (lo, hi) = (a[0], a[a.len() - 1]);
            if !p.is_finite() {
                return Err(LpvError::InvalidInput(format!(
                    "scheduling parameter {k} is not finite"
                )));
            }
            // A relative tolerance keeps grid end values themselves inside.
            let tol = 1e-12 * (hi - lo);
            let p = if p < lo - tol || p > hi + tol {
                match self.policy {
                    OutOfGrid::Error => {
                        return Err(LpvError::OutOfGrid {
                            axis: k,
                            value: p,
                            lo,
                            hi,
                        });
                    }
                    OutOfGrid::Clamp => {
                        clamped = true;
                        p.clamp(lo, hi)
                    }
                }
            } else {
                p.clamp(lo, hi)
            };
            let i = match a.partition_point(|&v| v <= p) {
                0 => 0,
                n if n >= a.len() => a.len() - 2,
                n => n - 1,
            };
            cells[k] = (i, (p - a[i]) / (a[i + 1] - a[i]));
        }
        if clamped {
            self.clamped.fetch_add(1, Ordering::Relaxed);
        }
        out.clear();
        let dims = g.dims();
        for corner in 0..1usize << dims {
            let (mut w, mut flat, mut stride) = (1.0, 0usize, 1usize);
            for (k, &(i, s)) in cells[..dims].iter().enumerate() {
                let (idx, wk) = if corner >> k & 1 == 1 {
                    (i + 1, s)
                } else {
                    (i, 1.0 - s)
                };
                w *= wk;
                flat += idx * stride;
                stride *= g.axes[k].len();
            }
            if w != 0.0 {
                out.push((flat, w));
            }
        }
        Ok(())
    }

    /// Blends node vectors with given weights into `out`.
    pub fn blend_weighted(weights: &[(usize, f64)], values: &[Vec<f64>], out: &mut [f64]) {
        out.fill(0.0);
        for &(node, w) in weights {
            for (o, v) in out.iter_mut().zip(&values[node]) {
                *o += w * v;
            }
        }
    }

    /// Blends node vectors `values[node]` (all the same length) into `out`.
    pub fn blend(&self, point: &[f64], values: &[Vec<f64>], out: &mut [f64]) -> Result<()> {
        out.fill(0.0);
        for (node, w) in self.weights(point)? {
            for (o, v) in out.iter_mut().zip(&values[node]) {
                *o += w * v;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_interpolation_reproduces_bilinear_functions() {
        let grid = Grid::new(vec![vec![-1.0, 0.0, 2.0], vec![0.0, 0.5, 1.0, 3.0]]).unwrap();
        let f = |x: f64, y: f64| 1.0 + 2.0 * x - 3.0 * y + 0.5 * x * y;
        let values: Vec<Vec<f64>> = (0..grid.len())
            .map(|i| {
                let p = grid.node(i);
                vec![f(p[0], p[1])]
            })
            .collect();
        let it = Interpolator::new(grid, OutOfGrid::Error);
        let mut out = [0.0];
        for (x, y) in [(-0.3, 0.2), (1.7, 2.9), (0.0, 0.5), (2.0, 3.0), (-1.0, 0.0)] {
            it.blend(&[x, y], &values, &mut out).unwrap();
            assert!((out[0] - f(x, y)).abs() < 1e-12, "({x}, {y})");
        }
    }

    #[test]
    fn leaving_the_grid_fails_or_clamps_and_counts() {
        let grid = Grid::new(vec![vec![0.0, 1.0]]).unwrap();
        let values = vec![vec![10.0], vec![20.0]];
        let strict = Interpolator::new(grid.clone(), OutOfGrid::Error);
        let mut out = [0.0];
        assert!(matches!(
            strict.blend(&[1.5], &values, &mut out),
            Err(LpvError::OutOfGrid { axis: 0, .. })
        ));
        let clamp = Interpolator::new(grid, OutOfGrid::Clamp);
        clamp.blend(&[1.5], &values, &mut out).unwrap();
        assert_eq!(out[0], 20.0);
        clamp.blend(&[-4.0], &values, &mut out).unwrap();
        assert_eq!(out[0], 10.0);
        clamp.blend(&[0.5], &values, &mut out).unwrap();
        assert_eq!(clamp.clamped_count(), 2);
    }

    #[test]
    fn bad_grids_are_refused() {
        assert!(Grid::new(vec![vec![0.0, 0.0]]).is_err());
        assert!(Grid::new(vec![vec![1.0]]).is_err());
        assert!(Grid::new(vec![]).is_err());
    }
}
