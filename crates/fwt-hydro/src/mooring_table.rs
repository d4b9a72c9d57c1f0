//! Mooring loads tabulated over the planar platform motion `(xi1 surge, xi3 heave, xi5 pitch)`
//! (thesis 4.4.1, Fig. 4.41: the catenary loads of the barge precomputed for large motions), built
//! from the catenary model of [`crate::catenary_mooring`] and interpolated.
//!
//! Grid: uniform in each axis (`n >= 2` nodes from `min` to `max`); the six loads about the reference
//! point (earth components) at every node, with sway, roll and yaw zero. Interpolation:
//! - [`Interpolation::Linear`]: trilinear, second-order accurate (error ~ h^2/8 max|F''|);
//! - [`Interpolation::Cubic`]: tensor-product Catmull-Rom (cubic convolution, Keys 1981) on the
//!   4x4x4 neighbouring nodes, ghost nodes beyond the edges by quadratic extrapolation; third-order
//!   accurate, continuous with continuous first derivatives inside the grid.
//!
//! A point outside the grid is an error (no extrapolation). Measured accuracy for the ITI barge
//! against the direct model: `tests/mooring_table.rs` and docs/mooring.md.

use nalgebra::Vector6;

use crate::catenary_mooring::{CatenarySystem, MooringError};

/// One uniform axis of the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    pub min: f64,
    pub max: f64,
    /// Number of nodes, at least 2.
    pub nodes: usize,
}

impl Axis {
    pub fn new(min: f64, max: f64, nodes: usize) -> Self {
        Axis { min, max, nodes }
    }
    fn step(&self) -> f64 {
        (self.max - self.min) / (self.nodes - 1) as f64
    }
    fn value(&self, k: usize) -> f64 {
        self.min + k as f64 * self.step()
    }
    fn check(&self, name: &str) -> Result<(), MooringError> {
        if self.nodes >= 2 && self.min.is_finite() && self.max.is_finite() && self.max > self.min {
            Ok(())
        } else {
            Err(MooringError::InvalidParameter {
                name: name.into(),
                reason: format!(
                    "axis needs min < max (finite) and at least 2 nodes, got {} .. {} with {} nodes",
                    self.min, self.max, self.nodes
                ),
            })
        }
    }
    /// Cell index `i` (0..nodes-2) and local coordinate `t` in [0, 1] of `x`.
    fn locate(&self, x: f64, name: &str) -> Result<(usize, f64), MooringError> {
        let tol = 1e-12 * (self.max - self.min);
        if !(x >= self.min - tol && x <= self.max + tol) {
            return Err(MooringError::InvalidParameter {
                name: name.into(),
                reason: format!("{x} outside the table ({} .. {})", self.min, self.max),
            });
        }
        let s = ((x - self.min) / self.step()).clamp(0.0, (self.nodes - 1) as f64);
        let i = (s.floor() as usize).min(self.nodes - 2);
        Ok((i, s - i as f64))
    }
}

/// How [`MooringTable::loads`] interpolates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Cubic,
}

/// Loads on the platform over a (surge, heave, pitch) grid.
#[derive(Clone, Debug, PartialEq)]
pub struct MooringTable {
    /// Surge (m), heave (m), pitch (rad).
    pub axes: [Axis; 3],
    /// `values[(i * n_heave + j) * n_pitch + k]`: loads at node (i, j, k).
    values: Vec<Vector6<f64>>,
}

const NAMES: [&str; 3] = ["surge", "heave", "pitch"];

/// Catmull-Rom weights of the nodes -1, 0, 1, 2 at local coordinate `t`.
fn catmull_rom(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

impl MooringTable {
    /// Solves the system at every node (warm-started along the pitch axis).
    pub fn build(system: &CatenarySystem, axes: [Axis; 3]) -> Result<Self, MooringError> {
        for (a, n) in axes.iter().zip(NAMES) {
            a.check(n)?;
        }
        let [s, h, p] = axes;
        let mut values = Vec::with_capacity(s.nodes * h.nodes * p.nodes);
        for i in 0..s.nodes {
            for j in 0..h.nodes {
                for k in 0..p.nodes {
                    let pose = Vector6::new(s.value(i), 0.0, h.value(j), 0.0, p.value(k), 0.0);
                    values.push(system.solve_pose(&pose)?.loads);
                }
            }
        }
        Ok(MooringTable { axes, values })
    }

    fn node(&self, i: usize, j: usize, k: usize) -> &Vector6<f64> {
        &self.values[(i * self.axes[1].nodes + j) * self.axes[2].nodes + k]
    }

    /// Node value with indices possibly one beyond the grid: a ghost node by quadratic
    /// extrapolation from the edge, `f(-1) = 3 f(0) - 3 f(1) + f(2)` (linear, `2 f(0) - f(1)`,
    /// on a 2-node axis), axis by axis. Quadratic ghosts keep Catmull-Rom third-order accurate
    /// in the edge cells (linear ones would make them second order).
    fn node_ext(&self, idx: [isize; 3]) -> Vector6<f64> {
        let mut stencil = [([0usize; 3], 0.0f64); 27];
        stencil[0].1 = 1.0;
        let mut len = 1;
        for a in 0..3 {
            let n = self.axes[a].nodes as isize;
            // (node, weight) along this axis
            let along: &[(isize, f64)] = if idx[a] >= 0 && idx[a] < n {
                &[(idx[a], 1.0)]
            } else {
                let (e, d) = if idx[a] < 0 { (0, 1) } else { (n - 1, -1) };
                if n >= 3 {
                    &[(e, 3.0), (e + d, -3.0), (e + 2 * d, 1.0)]
                } else {
                    &[(e, 2.0), (e + d, -1.0)]
                }
            };
            let old = len;
            for m in 0..old {
                let base = stencil[m];
                for (q, &(node, w)) in along.iter().enumerate() {
                    let mut entry = base;
                    entry.0[a] = node as usize;
                    entry.1 *= w;
                    if q == 0 {
                        stencil[m] = entry;
                    } else {
                        stencil[len] = entry;
                        len += 1;
                    }
                }
            }
        }
        stencil[..len]
            .iter()
            .map(|(b, w)| self.node(b[0], b[1], b[2]) * *w)
            .sum()
    }

    /// Loads at `(surge m, heave m, pitch rad)`.
    pub fn loads(
        &self,
        surge: f64,
        heave: f64,
        pitch: f64,
        method: Interpolation,
    ) -> Result<Vector6<f64>, MooringError> {
        let x = [surge, heave, pitch];
        let mut cell = [(0usize, 0.0f64); 3];
        for a in 0..3 {
            cell[a] = self.axes[a].locate(x[a], NAMES[a])?;
        }
        let mut out = Vector6::zeros();
        match method {
            Interpolation::Linear => {
                for (di, wi) in [(0, 1.0 - cell[0].1), (1, cell[0].1)] {
                    for (dj, wj) in [(0, 1.0 - cell[1].1), (1, cell[1].1)] {
                        for (dk, wk) in [(0, 1.0 - cell[2].1), (1, cell[2].1)] {
                            out += self.node(cell[0].0 + di, cell[1].0 + dj, cell[2].0 + dk)
                                * (wi * wj * wk);
                        }
                    }
                }
            }
            Interpolation::Cubic => {
                let w: Vec<[f64; 4]> = cell.iter().map(|c| catmull_rom(c.1)).collect();
                for a in 0..4 {
                    for b in 0..4 {
                        for c in 0..4 {
                            let idx = [
                                cell[0].0 as isize + a as isize - 1,
                                cell[1].0 as isize + b as isize - 1,
                                cell[2].0 as isize + c as isize - 1,
                            ];
                            out += self.node_ext(idx) * (w[0][a] * w[1][b] * w[2][c]);
                        }
                    }
                }
            }
        }
        Ok(out)
    }
}
