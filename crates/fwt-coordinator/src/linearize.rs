//! Linearisation of any assembly the coordinator builds, about a converged state, and its modes.
//!
//! The coordinator's [`Coordinator::system_jacobians`] gives the partial derivatives of every
//! equation with respect to every coordinate, rate, acceleration and first-order state, the port
//! couplings eliminated exactly (each input is the output that drives it, differentiated by the
//! chain rule through the port graph in feedthrough order, as for the Newton matrix; analytic
//! where a subsystem provides Jacobians, central differences of that subsystem alone otherwise):
//!
//! ```text
//!   M dq'' + C dq' + K dq + R_x dx = 0,      M = dr/dq'', C = dr/dq', K = dr/dq, R_x = dr/dx
//!   dx' = G_q dq + G_qd dq' + G_qdd dq'' + G_x dx
//! ```
//!
//! Eliminating `dq'' = -M^-1 (K dq + C dq' + R_x dx)` gives one first-order system `s' = A s` in
//! `s = (dq, dq', dx)`:
//!
//! ```text
//!       [ 0                  I                  0                   ]
//!   A = [ -M^-1 K            -M^-1 C            -M^-1 R_x           ]
//!       [ G_q - G_qdd M^-1 K  G_qd - G_qdd M^-1 C  G_x - G_qdd M^-1 R_x ]
//! ```
//!
//! whose eigenvalues `lambda` (faer) are the modes: natural frequency `|lambda| / 2 pi`, damped
//! frequency `|Im lambda| / 2 pi`, damping ratio `-Re lambda / |lambda|`. A complex pair is one
//! oscillatory mode (the member with `Im lambda > 0`); a real eigenvalue is a real mode
//! (damping ratio 1 when it decays, -1 when it grows, NaN at `lambda = 0`).
//!
//! Participation (the modal participation factors of Perez-Arriaga et al.): entry `i` of
//! `s` takes part in mode `k` by `p_ik = |psi_ki| |phi_ik|`, with `phi_k` the right eigenvector
//! and `psi_k` the left one (row `k` of `U^-1`); unlike eigenvector entries these do not change
//! when a variable is rescaled, so metres, radians and radiation states compare. A coordinate's
//! share sums its displacement and rate entries; the coordinate shares are normalised to sum 1
//! and signed `+` where the coordinate moves within 90 deg of the dominant one, `-` beyond. The
//! mode is labelled with its dominant coordinate's name (`PtfmPitch`), or, when the first-order
//! states hold more than half of the participation, with the dominant state's name. See
//! `docs/linearisation.md`.

use std::io::Write;
use std::path::Path;

use faer::{Mat, c64};

use crate::coordinator::{Coordinator, StepError, SystemJacobians};

/// Why a linearisation failed.
#[derive(Debug, thiserror::Error)]
pub enum LinearizeError {
    /// Building, initialising or stepping the assembly failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The case could not be built.
    #[error("building the case: {0}")]
    Build(String),
    /// Nothing to linearise.
    #[error("the assembly has no coordinates and no first-order states: nothing to linearise")]
    Empty,
    /// The mass matrix cannot be inverted.
    #[error(
        "t = {t:.4} s: the system mass matrix dr/dq'' is singular (smallest scaled pivot {pivot:.3e}, near coordinate `{coordinate}`): every coordinate needs mass"
    )]
    SingularMass {
        t: f64,
        pivot: f64,
        coordinate: String,
    },
    /// The eigenvalue solver failed.
    #[error("eigenvalues of the {n} x {n} state matrix: {reason}")]
    Eigen { n: usize, reason: String },
    /// The requested linearisation time is unusable.
    #[error("linearisation time {time} s: {reason}")]
    BadTime { time: f64, reason: String },
    /// Writing a result file failed.
    #[error("writing {path}: {reason}")]
    Io { path: String, reason: String },
}

/// The linear model of an assembly at one operating point.
#[derive(Clone, Debug)]
pub struct LinearModel {
    /// The partial derivatives it was built from (operating point included).
    pub jacobians: SystemJacobians,
    /// One label per coordinate: its name when unique in the assembly, `subsystem.name` otherwise.
    pub coordinate_labels: Vec<String>,
    /// One label per first-order state, as for the coordinates.
    pub state_labels: Vec<String>,
    /// The first-order state matrix `A` in `s = (dq, dq', dx)` (`2 n_q + n_x` square).
    pub a: Mat<f64>,
}

/// Oscillatory (a complex pair) or real (one real eigenvalue).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeKind {
    Oscillatory,
    Real,
}

impl ModeKind {
    /// `oscillatory` or `real`, as in the CSV.
    pub fn as_str(&self) -> &'static str {
        match self {
            ModeKind::Oscillatory => "oscillatory",
            ModeKind::Real => "real",
        }
    }
}

/// One mode of a [`LinearModel`].
#[derive(Clone, Debug)]
pub struct Mode {
    /// The eigenvalue (1/s); `Im >= 0`.
    pub eigenvalue: c64,
    pub kind: ModeKind,
    /// `|lambda| / 2 pi` (Hz).
    pub natural_freq_hz: f64,
    /// `|Im lambda| / 2 pi` (Hz).
    pub damped_freq_hz: f64,
    /// `-Re lambda / |lambda|` (NaN at `lambda = 0`).
    pub damping_ratio: f64,
    /// The dominant coordinate's (or, for a state-dominated mode, state's) label.
    pub label: String,
    /// Share of the dominant coordinate (or state) in the mode.
    pub dominant_share: f64,
    /// Participation share of each coordinate (displacement and rate entries together) among
    /// the coordinates, signed by its phase relative to the dominant coordinate (+ within 90 deg,
    /// - beyond); absolute values sum to 1 (all 0 without coordinate motion).
    pub coordinate_shares: Vec<f64>,
    /// Share of the first-order states in the mode's participation (0 without states).
    pub state_share: f64,
    /// The displacement part of the eigenvector, scaled so that the dominant coordinate is 1.
    pub shape: Vec<c64>,
}

/// Labels: the bare variable names where unique, `subsystem.name` where two subsystems share one.
fn labels(
    vars: &[(String, fwt_core::VariableSpec)],
    others: &[(String, fwt_core::VariableSpec)],
) -> Vec<String> {
    vars.iter()
        .map(|(sub, v)| {
            let clashes = vars
                .iter()
                .chain(others)
                .filter(|(_, w)| w.name == v.name)
                .count();
            if clashes > 1 {
                format!("{sub}.{}", v.name)
            } else {
                v.name.clone()
            }
        })
        .collect()
}

/// Linearises the assembly at its current converged state (at `t0` after initialisation when it
/// has not stepped yet). The coordinator's state is not changed.
pub fn linearize(co: &mut Coordinator) -> Result<LinearModel, LinearizeError> {
    let jacobians = co.system_jacobians()?;
    LinearModel::from_jacobians(jacobians)
}

impl LinearModel {
    /// Eliminates the accelerations and assembles the state matrix.
    pub fn from_jacobians(j: SystemJacobians) -> Result<Self, LinearizeError> {
        let nq = j.r_qdd.nrows();
        let nx = j.g_x.nrows();
        if nq + nx == 0 {
            return Err(LinearizeError::Empty);
        }
        // M^-1 [K C R_x] with the symmetric diagonal scaling D M D (D = |M_ii|^-1/2), so that the
        // singularity test does not depend on units (kg beside kg m^2).
        let d: Vec<f64> = (0..nq)
            .map(|i| {
                let m = j.r_qdd[(i, i)].abs();
                if m > 0.0 && m.is_finite() {
                    1.0 / m.sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        let ms = Mat::<f64>::from_fn(nq, nq, |r, c| d[r] * j.r_qdd[(r, c)] * d[c]);
        let mut minv_rhs = Mat::<f64>::zeros(nq, 2 * nq + nx);
        if nq > 0 {
            let lu = ms.full_piv_lu();
            let u = lu.U();
            let umax = (0..nq).fold(0.0f64, |m, i| m.max(u[(i, i)].abs()));
            let (kmin, umin) = (0..nq).fold((0, f64::INFINITY), |(bk, bv), i| {
                let v = u[(i, i)].abs();
                if v < bv { (i, v) } else { (bk, bv) }
            });
            let pivot = if umax > 0.0 { umin / umax } else { 0.0 };
            if !(pivot > 1e-12) {
                let col = lu.Q().arrays().0[kmin];
                return Err(LinearizeError::SingularMass {
                    t: j.t,
                    pivot,
                    coordinate: format!("{}.{}", j.coordinates[col].0, j.coordinates[col].1.name),
                });
            }
            // rhs = D [K C R_x]; M^-1 B = D (D M D)^-1 D B.
            let rhs = Mat::<f64>::from_fn(nq, 2 * nq + nx, |r, c| {
                d[r] * if c < nq {
                    j.r_q[(r, c)]
                } else if c < 2 * nq {
                    j.r_qd[(r, c - nq)]
                } else {
                    j.r_x[(r, c - 2 * nq)]
                }
            });
            use faer::linalg::solvers::Solve;
            let sol = lu.solve(rhs.as_ref());
            minv_rhs = Mat::from_fn(nq, 2 * nq + nx, |r, c| d[r] * sol[(r, c)]);
        }
        let n = 2 * nq + nx;
        let mut a = Mat::<f64>::zeros(n, n);
        for i in 0..nq {
            a[(i, nq + i)] = 1.0;
        }
        // Accelerations as functions of s: qdd = -M^-1 [K C R_x] s.
        for r in 0..nq {
            for c in 0..n {
                a[(nq + r, c)] = -minv_rhs[(r, c)];
            }
        }
        for r in 0..nx {
            for c in 0..n {
                let direct = if c < nq {
                    j.g_q[(r, c)]
                } else if c < 2 * nq {
                    j.g_qd[(r, c - nq)]
                } else {
                    j.g_x[(r, c - 2 * nq)]
                };
                let via_acceleration: f64 =
                    (0..nq).map(|k| j.g_qdd[(r, k)] * -minv_rhs[(k, c)]).sum();
                a[(2 * nq + r, c)] = direct + via_acceleration;
            }
        }
        if a.col_iter().any(|c| c.iter().any(|v| !v.is_finite())) {
            return Err(LinearizeError::Eigen {
                n,
                reason: "the state matrix has non-finite entries".into(),
            });
        }
        let coordinate_labels = labels(&j.coordinates, &j.states);
        let state_labels = labels(&j.states, &j.coordinates);
        Ok(LinearModel {
            jacobians: j,
            coordinate_labels,
            state_labels,
            a,
        })
    }

    /// Number of coordinates.
    pub fn n_q(&self) -> usize {
        self.coordinate_labels.len()
    }
    /// Number of first-order states.
    pub fn n_x(&self) -> usize {
        self.state_labels.len()
    }
    /// System mass matrix `M = dr/dq''`.
    pub fn mass(&self) -> &Mat<f64> {
        &self.jacobians.r_qdd
    }
    /// Damping matrix `C = dr/dq'`.
    pub fn damping(&self) -> &Mat<f64> {
        &self.jacobians.r_qd
    }
    /// Stiffness matrix `K = dr/dq`.
    pub fn stiffness(&self) -> &Mat<f64> {
        &self.jacobians.r_q
    }

    /// The modes: oscillatory ones by natural frequency, then real ones by `|lambda|`.
    pub fn modes(&self) -> Result<Vec<Mode>, LinearizeError> {
        let (nq, nx) = (self.n_q(), self.n_x());
        let n = self.a.nrows();
        let evd = self.a.eigen().map_err(|e| LinearizeError::Eigen {
            n,
            reason: format!("{e:?}"),
        })?;
        let u = evd.U();
        let s = evd.S().column_vector();
        // Left eigenvectors: the rows of U^-1 (participation factors need both).
        let left = {
            use faer::linalg::solvers::Solve;
            let lu = u.full_piv_lu();
            let inv = lu.solve(Mat::<c64>::identity(n, n).as_ref());
            let finite = inv
                .col_iter()
                .all(|c| c.iter().all(|z| z.re.is_finite() && z.im.is_finite()));
            finite.then_some(inv)
        };
        let mass_weight: Vec<f64> = (0..nq).map(|i| self.mass()[(i, i)].abs()).collect();
        let mut modes = Vec::new();
        for k in 0..n {
            let lambda = s[k];
            let mag = lambda.norm();
            // Repeated real eigenvalues (e.g. one time constant shared by many dynamic-inflow
            // states) come out of the solver split into pairs with tiny imaginary parts: below
            // 1e-6 |lambda| (damping ratio above 1 - 5e-13) a pair counts as two real modes.
            let kind = if lambda.im.abs() <= 1e-6 * mag {
                ModeKind::Real
            } else if lambda.im > 0.0 {
                ModeKind::Oscillatory
            } else {
                continue;
            };
            let v: Vec<c64> = (0..n).map(|r| u[(r, k)]).collect();
            // Participation of each entry of s = (dq, dq', dx): |psi_i| |phi_i| (left and right
            // eigenvectors; invariant under the scaling of any variable). Without usable left
            // eigenvectors (a defective A), the mass-weighted displacement.
            let p: Vec<f64> = match &left {
                Some(inv) => (0..n).map(|i| inv[(k, i)].norm() * v[i].norm()).collect(),
                None => {
                    let mut p = vec![0.0; n];
                    for i in 0..nq {
                        p[i] = mass_weight[i] * v[i].norm_sqr();
                    }
                    p
                }
            };
            let w: Vec<f64> = (0..nq).map(|i| p[i] + p[nq + i]).collect();
            let wx: Vec<f64> = (0..nx).map(|i| p[2 * nq + i]).collect();
            let (total, tx): (f64, f64) = (w.iter().sum(), wx.iter().sum());
            let state_share = if total + tx > 0.0 {
                tx / (total + tx)
            } else {
                0.0
            };
            let dominant = (0..nq).max_by(|&a, &b| w[a].total_cmp(&w[b]));
            let vq = &v[..nq];
            let (mut coordinate_shares, mut shape) = (vec![0.0; nq], vec![c64::new(0.0, 0.0); nq]);
            if let Some(dq) = dominant
                && total > 0.0
                && vq[dq].norm() > 0.0
            {
                let reference = vq[dq];
                for i in 0..nq {
                    let rel = vq[i] / reference;
                    shape[i] = rel;
                    let sign = if rel.re < 0.0 { -1.0 } else { 1.0 };
                    coordinate_shares[i] = sign * w[i] / total;
                }
            }
            let (label, dominant_share) = match dominant {
                Some(dq) if total > 0.0 && state_share <= 0.5 => {
                    (self.coordinate_labels[dq].clone(), w[dq] / total)
                }
                _ => match (0..nx).max_by(|&a, &b| wx[a].total_cmp(&wx[b])) {
                    Some(kx) if tx > 0.0 => (self.state_labels[kx].clone(), wx[kx] / tx),
                    _ => ("-".to_string(), 0.0),
                },
            };
            let tau = std::f64::consts::TAU;
            modes.push(Mode {
                eigenvalue: lambda,
                kind,
                natural_freq_hz: mag / tau,
                damped_freq_hz: lambda.im.abs() / tau,
                damping_ratio: if mag > 0.0 {
                    -lambda.re / mag
                } else {
                    f64::NAN
                },
                label,
                dominant_share,
                coordinate_shares,
                state_share,
                shape,
            });
        }
        modes.sort_by(|a, b| {
            (a.kind == ModeKind::Real)
                .cmp(&(b.kind == ModeKind::Real))
                .then(a.natural_freq_hz.total_cmp(&b.natural_freq_hz))
                .then(a.damping_ratio.total_cmp(&b.damping_ratio))
        });
        Ok(modes)
    }
}

/// CSV field without separators or quotes.
fn field(s: &str) -> String {
    s.replace([',', '"', '\n'], ";")
}

/// The header of [`write_modes_csv`]: `mode,natural_freq_Hz,damped_freq_Hz,damping_ratio,
/// mode_label,kind,eig_real_1_per_s,eig_imag_rad_per_s,dominant_share,state_share`, then one
/// `share_<coordinate>` column per coordinate.
pub fn csv_header(model: &LinearModel) -> String {
    let mut h = String::from(
        "mode,natural_freq_Hz,damped_freq_Hz,damping_ratio,mode_label,kind,eig_real_1_per_s,eig_imag_rad_per_s,dominant_share,state_share",
    );
    for l in &model.coordinate_labels {
        h.push_str(",share_");
        h.push_str(&field(l));
    }
    h
}

/// Writes the modes as CSV (see [`csv_header`]; modes numbered from 1 in the order given).
pub fn write_modes_csv(
    path: &Path,
    model: &LinearModel,
    modes: &[Mode],
) -> Result<(), LinearizeError> {
    let io = |e: std::io::Error| LinearizeError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    writeln!(f, "{}", csv_header(model)).map_err(io)?;
    for (k, m) in modes.iter().enumerate() {
        write!(
            f,
            "{},{},{},{},{},{},{},{},{},{}",
            k + 1,
            m.natural_freq_hz,
            m.damped_freq_hz,
            m.damping_ratio,
            field(&m.label),
            m.kind.as_str(),
            m.eigenvalue.re,
            m.eigenvalue.im,
            m.dominant_share,
            m.state_share
        )
        .map_err(io)?;
        for s in &m.coordinate_shares {
            write!(f, ",{s}").map_err(io)?;
        }
        writeln!(f).map_err(io)?;
    }
    f.flush().map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jacobians(m: &[[f64; 3]; 3]) -> SystemJacobians {
        let z = |r, c| Mat::<f64>::zeros(r, c);
        SystemJacobians {
            t: 0.0,
            q: vec![0.0; 3],
            qd: vec![0.0; 3],
            qdd: vec![0.0; 3],
            x: vec![],
            coordinates: (0..3)
                .map(|i| {
                    (
                        "s".to_string(),
                        fwt_core::VariableSpec::new(format!("q{i}"), "m", 1.0, 1.0),
                    )
                })
                .collect(),
            states: vec![],
            step_sampled_memory: vec![],
            r_qdd: Mat::from_fn(3, 3, |i, j| m[i][j]),
            r_qd: z(3, 3),
            r_q: Mat::<f64>::identity(3, 3),
            r_x: z(3, 0),
            g_q: z(0, 3),
            g_qd: z(0, 3),
            g_qdd: z(0, 3),
            g_x: z(0, 0),
        }
    }

    /// The full-pivoting LU takes column 2, then 0, then the null column 1: the error must name
    /// the coordinate of the original column, not of the pivot position.
    #[test]
    fn a_singular_mass_matrix_names_the_coordinate_without_mass() {
        let e = LinearModel::from_jacobians(jacobians(&[
            [1.0, 0.0, 3.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ]))
        .unwrap_err();
        assert!(e.to_string().contains("`s.q1`"), "{e}");
        let ok = LinearModel::from_jacobians(jacobians(&[
            [1.0, 0.0, 3.0],
            [0.0, 2.0, 0.0],
            [0.0, 0.0, 1.0],
        ]))
        .unwrap();
        assert_eq!(ok.a.nrows(), 6);
        assert_eq!(ok.coordinate_labels, ["q0", "q1", "q2"]);
    }
}
