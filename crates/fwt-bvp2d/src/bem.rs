//! Boundary element method (thesis 3.4) with the sea-bed image Green function.
//!
//! Green function: G(P, Q) = -(1/2 pi) [ln r_PQ + ln r_PQ'], Q' the mirror image of Q in the
//! sea bed z = -h. Compared with the thesis' simple Green function (Eq. 3.43) the image term
//! satisfies dG/dn = 0 on the sea bed, so SD needs no elements; the physics is unchanged.
//! Boundary integral equation at a smooth boundary point P (Eq. 3.44), n out of the fluid:
//!
//!   1/2 phi(P) + int_S phi dG/dn_Q dS = int_S G dphi/dn dS,   S = SB + SF + S- + S+.
//!
//! Constant elements with exact (analytic) integrals of ln r and d(ln r)/dn over each straight
//! element (Eq. 3.51-3.56 in closed form). Boundary conditions (Eq. 3.7): dphi/dn = n~ on SB
//! (Eq. 3.49), dphi/dn = (omega^2/g) phi on SF, and on S+- the eigenfunction (Dirichlet-to-
//! Neumann) relation Eq. 3.48 with N open-water modes. The two influence matrices depend
//! only on the mesh and are built once per pose; each frequency adds the free-surface and
//! far-field terms, factorises once and solves the three radiation problems and the
//! diffraction problem (scattered potential phi_D with dphi_D/dn = -dphi_I/dn) together.

use crate::coefficients::{HydroCoefficients, augmented_normal, incident};
use crate::error::{Bvp2dError, Result};
use crate::geometry::WettedSurface;
use crate::linalg::Lu;
use crate::modes::VerticalModes;
use faer::{Mat, Par};
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Mesh and solver settings of the BEM.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BemSettings {
    /// Largest element length on the wetted body surface SB (m).
    pub body_element: f64,
    /// Element length at the corners of the wetted surface and at the waterline (m), where
    /// the flow is singular; elements grow by `growth` from there up to `body_element` on the
    /// body and up to `free_surface_element` on SF.
    pub corner_element: f64,
    /// Largest element length on the free surface SF (m).
    pub free_surface_element: f64,
    /// Largest element length on the truncation boundaries S+- (m); elements start at
    /// `free_surface_element` at z = 0 and grow by `growth` downwards.
    pub far_field_element: f64,
    /// Ratio of consecutive element lengths away from the body/free surface (>= 1).
    /// The grading biases coefficients that are small or change sign (surge added mass at
    /// high frequency, surge-pitch coupling near its zero crossing) by roughly
    /// (growth - 1)^2 and the bias does not vanish by refining the element sizes at a fixed
    /// ratio: 1.15 puts the upright barge's lambda15 3.5% high, 1.025 within 0.4%
    /// (docs/bvp2d.md). The diagonal damping, heave/pitch terms and excitation are insensitive.
    pub growth: f64,
    /// Horizontal distance from the extreme x of the wetted body to S+- (m).
    pub truncation_distance: f64,
    /// Number N of open-water eigenfunctions on S+- (Eq. 3.45).
    pub modes: usize,
    /// Water density rho (kg/m^3).
    pub rho: f64,
    /// Gravitational acceleration g (m/s^2).
    pub g: f64,
}

impl Default for BemSettings {
    fn default() -> Self {
        Self {
            body_element: 0.25,
            corner_element: 0.02,
            free_surface_element: 1.0,
            far_field_element: 8.0,
            growth: 1.1,
            truncation_distance: 30.0,
            modes: 40,
            rho: 1025.0,
            g: 9.81,
        }
    }
}

/// Largest backward error accepted from the real-LU + Woodbury solve before the complex LU
/// is used instead (a backward-stable complex LU gives about 1e-16).
const LOW_RANK_BACKWARD_ERROR: f64 = 1e-12;

impl BemSettings {
    /// The mesh of the 1% benchmark of the 40 m x 4 m-draft barge section: every coefficient
    /// within 1% pointwise of the mesh-converged one over 0.1-2.0 rad/s (body 0.4 m, corners
    /// and waterline 0.01 m, free surface 0.12 m, growth 1.05, S+- 5 m from the body with 40
    /// modes, 736 elements upright; docs/bvp2d.md). Element sizes scale with the body size.
    pub fn barge_one_percent() -> Self {
        Self {
            body_element: 0.4,
            corner_element: 0.01,
            free_surface_element: 0.12,
            far_field_element: 4.0,
            growth: 1.05,
            truncation_distance: 5.0,
            modes: 40,
            ..Default::default()
        }
    }
}

/// Which boundary an element belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boundary {
    /// Wetted body surface SB.
    Body,
    /// Free surface SF.
    FreeSurface,
    /// Truncation boundary S+ (x = xR).
    Right,
    /// Truncation boundary S- (x = xL).
    Left,
}

/// A straight constant element.
#[derive(Debug, Clone, Copy)]
pub struct Element {
    /// Start point (m).
    pub a: [f64; 2],
    /// End point (m).
    pub b: [f64; 2],
    /// Length (m).
    pub len: f64,
    /// Unit normal out of the fluid.
    pub normal: [f64; 2],
    /// Boundary.
    pub boundary: Boundary,
}

impl Element {
    fn new(a: [f64; 2], b: [f64; 2], boundary: Boundary) -> Self {
        let (dx, dz) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dz * dz).sqrt();
        Self {
            a,
            b,
            len,
            normal: [dz / len, -dx / len],
            boundary,
        }
    }
    /// Midpoint (collocation point) (m).
    pub fn mid(&self) -> [f64; 2] {
        [0.5 * (self.a[0] + self.b[0]), 0.5 * (self.a[1] + self.b[1])]
    }
}

/// Integrals over element `e` of ln r and d(ln r)/dn_Q for the field point p.
fn log_integrals(e: &Element, p: [f64; 2]) -> (f64, f64) {
    let t_hat = [(e.b[0] - e.a[0]) / e.len, (e.b[1] - e.a[1]) / e.len];
    let (rx, rz) = (p[0] - e.a[0], p[1] - e.a[1]);
    let s = rx * t_hat[0] + rz * t_hat[1];
    let t = rx * e.normal[0] + rz * e.normal[1];
    let l = e.len;
    let tiny = 1e-12 * l;
    let f = |u: f64| -> f64 {
        if t.abs() <= tiny {
            if u.abs() <= tiny {
                0.0
            } else {
                u * u.abs().ln() - u
            }
        } else {
            0.5 * u * (u * u + t * t).ln() - u + t * (u / t).atan()
        }
    };
    let int_log = f(l - s) - f(-s);
    let int_dlog = if t.abs() <= tiny {
        0.0
    } else {
        -(((l - s) / t).atan() + (s / t).atan())
    };
    (int_log, int_dlog)
}

/// Lengths of elements covering `total` with the first one `start` long, growing by `growth`
/// up to `max`, rescaled to fit exactly.
fn graded_lengths(total: f64, start: f64, max: f64, growth: f64) -> Vec<f64> {
    let start = start.min(max).min(total);
    let mut v = Vec::new();
    let mut acc = 0.0;
    let mut h = start;
    while acc + 0.5 * h < total {
        v.push(h);
        acc += h;
        h = (h * growth).min(max);
    }
    if v.is_empty() {
        v.push(total);
        acc = total;
    }
    let scale = total / acc;
    v.iter_mut().for_each(|x| *x *= scale);
    v
}

/// BEM solver for one pose: mesh plus frequency-independent influence matrices.
pub struct BemSolver {
    settings: BemSettings,
    surface: WettedSurface,
    elements: Vec<Element>,
    /// S_ij = int_j G(P_i, Q) dS.
    single: Mat<f64>,
    /// D_ij = int_j dG/dn_Q (P_i, Q) dS.
    double: Mat<f64>,
    x_left: f64,
    x_right: f64,
    par: Par,
}

impl BemSolver {
    /// Mesh the fluid boundary of `surface` and build the influence matrices (Par::Seq).
    pub fn new(surface: &WettedSurface, settings: &BemSettings) -> Result<Self> {
        let s = settings;
        for (name, v) in [
            ("body_element", s.body_element),
            ("corner_element", s.corner_element),
            ("free_surface_element", s.free_surface_element),
            ("far_field_element", s.far_field_element),
            ("truncation_distance", s.truncation_distance),
            ("rho", s.rho),
            ("g", s.g),
        ] {
            crate::error::check_positive(name, v)?;
        }
        if !(s.growth >= 1.0 && s.growth.is_finite()) {
            return Err(Bvp2dError::InvalidInput {
                name: "growth",
                value: s.growth,
                expected: ">= 1",
            });
        }
        if s.modes < 1 {
            return Err(Bvp2dError::InvalidInput {
                name: "modes",
                value: 0.0,
                expected: ">= 1",
            });
        }
        let h = surface.depth();
        let [xmin, xmax] = surface.x_range();
        let (x_left, x_right) = (xmin - s.truncation_distance, xmax + s.truncation_distance);
        let pts = surface.points();
        let [xd, xa] = surface.waterline();
        let mut el = Vec::new();
        // Counter-clockwise around the fluid: SF right (towards the body), SB, SF left, S-, S+.
        let fs_right = graded_lengths(
            x_right - xa,
            s.corner_element,
            s.free_surface_element,
            s.growth,
        );
        let mut x = xa;
        let mut right_pts = vec![xa];
        for l in &fs_right {
            x += l;
            right_pts.push(x);
        }
        *right_pts.last_mut().unwrap() = x_right;
        for w in right_pts.windows(2).rev() {
            el.push(Element::new(
                [w[1], 0.0],
                [w[0], 0.0],
                Boundary::FreeSurface,
            ));
        }
        for w in pts.windows(2) {
            let (p, q) = (w[0], w[1]);
            let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
            // Graded from both corners towards the middle of the edge.
            let half = graded_lengths(0.5 * len, s.corner_element, s.body_element, s.growth);
            let mut ts = vec![0.0];
            for l in half.iter().chain(half.iter().rev()) {
                ts.push(ts.last().unwrap() + l / len);
            }
            *ts.last_mut().unwrap() = 1.0;
            for t in ts.windows(2) {
                let a = [p[0] + t[0] * (q[0] - p[0]), p[1] + t[0] * (q[1] - p[1])];
                let b = [p[0] + t[1] * (q[0] - p[0]), p[1] + t[1] * (q[1] - p[1])];
                el.push(Element::new(a, b, Boundary::Body));
            }
        }
        let fs_left = graded_lengths(
            xd - x_left,
            s.corner_element,
            s.free_surface_element,
            s.growth,
        );
        let mut x = xd;
        for (i, l) in fs_left.iter().enumerate() {
            let next = if i + 1 == fs_left.len() {
                x_left
            } else {
                x - l
            };
            el.push(Element::new([x, 0.0], [next, 0.0], Boundary::FreeSurface));
            x = next;
        }
        let vertical = graded_lengths(h, s.free_surface_element, s.far_field_element, s.growth);
        let mut z = 0.0;
        for (i, l) in vertical.iter().enumerate() {
            let next = if i + 1 == vertical.len() { -h } else { z - l };
            el.push(Element::new([x_left, z], [x_left, next], Boundary::Left));
            z = next;
        }
        let mut zs = vec![0.0];
        for l in &vertical {
            zs.push(zs.last().unwrap() - l);
        }
        *zs.last_mut().unwrap() = -h;
        for w in zs.windows(2).rev() {
            el.push(Element::new(
                [x_right, w[1]],
                [x_right, w[0]],
                Boundary::Right,
            ));
        }
        let n = el.len();
        let mut single = Mat::<f64>::zeros(n, n);
        let mut double = Mat::<f64>::zeros(n, n);
        let c = -1.0 / (2.0 * PI);
        for i in 0..n {
            let p = el[i].mid();
            let image = [p[0], -2.0 * h - p[1]];
            for j in 0..n {
                let (l1, d1) = log_integrals(&el[j], p);
                let (l2, d2) = log_integrals(&el[j], image);
                single[(i, j)] = c * (l1 + l2);
                double[(i, j)] = c * (d1 + d2);
            }
        }
        Ok(Self {
            settings: s.clone(),
            surface: surface.clone(),
            elements: el,
            single,
            double,
            x_left,
            x_right,
            par: Par::Seq,
        })
    }

    /// Use `par` for the dense factorisation (default `Par::Seq`, for rayon loops over poses).
    pub fn with_parallelism(mut self, par: Par) -> Self {
        self.par = par;
        self
    }

    /// The elements (m).
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }

    /// Number of body elements.
    pub fn body_element_count(&self) -> usize {
        self.elements
            .iter()
            .filter(|e| e.boundary == Boundary::Body)
            .count()
    }

    /// Positions of the truncation boundaries (xL, xR) (m).
    pub fn truncation(&self) -> (f64, f64) {
        (self.x_left, self.x_right)
    }

    /// Settings.
    pub fn settings(&self) -> &BemSettings {
        &self.settings
    }

    /// Solve the three radiation problems and the diffraction problem at `omega` (rad/s).
    pub fn solve(&self, omega: f64) -> Result<BemSolution<'_>> {
        self.solve_with(omega, true)
    }

    /// `low_rank = false` always factors the complex matrix (the reference for the tests of
    /// the real-LU + Woodbury path).
    fn solve_with(&self, omega: f64, low_rank: bool) -> Result<BemSolution<'_>> {
        crate::error::check_positive("omega", omega)?;
        let s = &self.settings;
        let h = self.surface.depth();
        let modes = VerticalModes::free_surface(omega, -h, s.g, s.modes)?;
        let nm = modes.len();
        let k = modes.beta[0].im;
        let kf = omega * omega / s.g;
        let el = &self.elements;
        let n = el.len();
        // The influence matrix is real except for the propagating mode's Dirichlet-to-Neumann
        // term (beta_0 = i k, real eigenfunctions), which is i (u_L v_L^T + u_R v_R^T):
        // A = A_re + i U V^T with real A_re and rank 2.
        let mut a = Mat::<f64>::from_fn(n, n, |i, j| {
            let diag = if i == j { 0.5 } else { 0.0 };
            let mut v = diag + self.double[(i, j)];
            if el[j].boundary == Boundary::FreeSurface {
                v -= kf * self.single[(i, j)];
            }
            v
        });
        // Element integrals W_ln of the modes on S+- (real).
        let far: Vec<usize> = (0..n)
            .filter(|&j| matches!(el[j].boundary, Boundary::Left | Boundary::Right))
            .collect();
        let mut w_re = Mat::<f64>::zeros(n, nm);
        let mut buf = vec![0.0; nm];
        for &l in &far {
            let (z0, z1) = (el[l].a[1].min(el[l].b[1]), el[l].a[1].max(el[l].b[1]));
            modes.integrals_into(z0, z1, &mut buf);
            for m in 0..nm {
                w_re[(l, m)] = buf[m];
            }
        }
        let mut u_low = Mat::<f64>::zeros(n, 2);
        let mut v_low = Mat::<f64>::zeros(n, 2);
        for (col, side) in [Boundary::Left, Boundary::Right].into_iter().enumerate() {
            let idx: Vec<usize> = far
                .iter()
                .copied()
                .filter(|&j| el[j].boundary == side)
                .collect();
            // P_in = sum_j S_ij (W_jn / L_j) beta_n / C_n, as S_side (W_side / L) by matmul.
            let s_side = Mat::<f64>::from_fn(n, idx.len(), |i, c| self.single[(i, idx[c])]);
            let w_over_len =
                Mat::<f64>::from_fn(idx.len(), nm, |c, m| w_re[(idx[c], m)] / el[idx[c]].len);
            let p = crate::linalg::mul(s_side.as_ref(), w_over_len.as_ref(), self.par);
            for i in 0..n {
                u_low[(i, col)] = p[(i, 0)] * k / modes.norm[0];
            }
            // Evanescent part, real: a[:, side] += P_ev diag(beta/C) W_side,ev^T.
            let w_scaled = Mat::<f64>::from_fn(nm - 1, idx.len(), |m, c| {
                w_re[(idx[c], m + 1)] * modes.beta[m + 1].re / modes.norm[m + 1]
            });
            let p_ev = p.as_ref().subcols(1, nm - 1);
            let add = crate::linalg::mul(p_ev, w_scaled.as_ref(), self.par);
            for (c, &l) in idx.iter().enumerate() {
                for i in 0..n {
                    a[(i, l)] += add[(i, c)];
                }
                v_low[(l, col)] = w_re[(l, 0)];
            }
        }
        let w = Mat::<C64>::from_fn(n, nm, |i, m| C64::new(w_re[(i, m)], 0.0));
        // Body normal derivatives for the 4 problems.
        let reference = self.surface.reference();
        let mut q_body = Mat::<C64>::zeros(n, 4);
        let mut phi_inc = vec![C64::new(0.0, 0.0); n];
        for (j, e) in el.iter().enumerate() {
            if e.boundary != Boundary::Body {
                continue;
            }
            let m = e.mid();
            let nt = augmented_normal(e.normal, m[0], m[1], reference);
            for d in 0..3 {
                q_body[(j, d)] = C64::new(nt[d], 0.0);
            }
            let (pi, grad) = incident(omega, k, h, s.g, m[0], m[1]);
            phi_inc[j] = pi;
            q_body[(j, 3)] = -(grad[0] * e.normal[0] + grad[1] * e.normal[1]);
        }
        let body: Vec<usize> = (0..n)
            .filter(|&j| el[j].boundary == Boundary::Body)
            .collect();
        let s_body = Mat::<f64>::from_fn(n, body.len(), |i, c| self.single[(i, body[c])]);
        let q_parts = Mat::<f64>::from_fn(body.len(), 8, |c, p| {
            let v = q_body[(body[c], p % 4)];
            if p < 4 { v.re } else { v.im }
        });
        let rhs_parts = crate::linalg::mul(s_body.as_ref(), q_parts.as_ref(), self.par);
        let rhs = Mat::<C64>::from_fn(n, 4, |i, c| {
            C64::new(rhs_parts[(i, c)], rhs_parts[(i, c + 4)])
        });
        let fast = if low_rank {
            self.solve_low_rank(&a, &u_low, &v_low, &rhs)
        } else {
            None
        };
        let phi = match fast {
            Some(phi) => phi,
            None => {
                // A_re is near a sloshing resonance of the truncated basin: factor A itself.
                let full = Mat::<C64>::from_fn(n, n, |i, j| {
                    C64::new(
                        a[(i, j)],
                        u_low[(i, 0)] * v_low[(j, 0)] + u_low[(i, 1)] * v_low[(j, 1)],
                    )
                });
                let lu = Lu::factor(full, self.par);
                if lu.is_singular() {
                    return Err(Bvp2dError::Singular {
                        omega,
                        what: "BEM influence matrix",
                    });
                }
                lu.solve(&rhs, self.par)
            }
        };
        // Normal derivatives on all elements (for field evaluation).
        let mut q = q_body;
        for (j, e) in el.iter().enumerate() {
            if e.boundary == Boundary::FreeSurface {
                for c in 0..4 {
                    q[(j, c)] = phi[(j, c)] * kf;
                }
            }
        }
        let far_coeffs = |side: Boundary| -> Mat<C64> {
            // a_n = (1/C_n) sum_l W_ln phi_l for every problem.
            let mut c = Mat::<C64>::zeros(nm, 4);
            for &l in far.iter().filter(|&&l| el[l].boundary == side) {
                for m in 0..nm {
                    for p in 0..4 {
                        c[(m, p)] += w[(l, m)] * phi[(l, p)];
                    }
                }
            }
            for m in 0..nm {
                for p in 0..4 {
                    c[(m, p)] /= modes.norm[m];
                }
            }
            c
        };
        let right = far_coeffs(Boundary::Right);
        let left = far_coeffs(Boundary::Left);
        for (j, e) in el.iter().enumerate() {
            let side = match e.boundary {
                Boundary::Left => &left,
                Boundary::Right => &right,
                _ => continue,
            };
            for p in 0..4 {
                let mut acc = C64::new(0.0, 0.0);
                for m in 0..nm {
                    acc += modes.beta[m] * side[(m, p)] * w[(j, m)];
                }
                q[(j, p)] = -acc / e.len;
            }
        }
        let coefficients = self.coefficients(omega, &modes, &phi, &phi_inc, &right, &left);
        Ok(BemSolution {
            solver: self,
            omega,
            modes,
            phi,
            q,
            right,
            left,
            coefficients,
        })
    }

    /// Solves (A_re + i U V^T) X = B by one real LU and the Sherman-Morrison-Woodbury formula
    /// (a quarter of the flops of a complex LU). A_re is the influence matrix of the basin
    /// closed at S+- for the propagating mode, whose sloshing resonances can make it nearly
    /// singular: the solution is accepted only if its backward error is small, else `None`.
    fn solve_low_rank(
        &self,
        a_re: &Mat<f64>,
        u: &Mat<f64>,
        v: &Mat<f64>,
        rhs: &Mat<C64>,
    ) -> Option<Mat<C64>> {
        let n = a_re.nrows();
        let nc = rhs.ncols();
        let rank = u.ncols();
        let lu = Lu::factor(a_re.clone(), self.par);
        if lu.is_singular() {
            return None;
        }
        // Real and imaginary parts of B, then U, as real columns.
        let mut y = Mat::<f64>::from_fn(n, 2 * nc + rank, |i, c| {
            if c < nc {
                rhs[(i, c)].re
            } else if c < 2 * nc {
                rhs[(i, c - nc)].im
            } else {
                u[(i, c - 2 * nc)]
            }
        });
        lu.solve_in_place(y.as_mut(), self.par);
        // A_re^-1 B = y_re + i y_im; A_re^-1 (i U) = i Z.
        let y_c = Mat::<C64>::from_fn(n, nc, |i, c| C64::new(y[(i, c)], y[(i, nc + c)]));
        // Capacitance M = I + V^T (i Z), right side V^T y_c.
        let m = Mat::<C64>::from_fn(rank, rank, |s, t| {
            let mut acc = 0.0;
            for l in 0..n {
                acc += v[(l, s)] * y[(l, 2 * nc + t)];
            }
            C64::new(if s == t { 1.0 } else { 0.0 }, acc)
        });
        let mut small = Mat::<C64>::from_fn(rank, nc, |s, c| {
            let mut acc = C64::new(0.0, 0.0);
            for l in 0..n {
                acc += y_c[(l, c)] * v[(l, s)];
            }
            acc
        });
        let cap = Lu::factor(m, Par::Seq);
        if cap.is_singular() {
            return None;
        }
        cap.solve_in_place(small.as_mut(), Par::Seq);
        let x = Mat::<C64>::from_fn(n, nc, |i, c| {
            let mut corr = C64::new(0.0, 0.0);
            for t in 0..rank {
                corr += small[(t, c)] * y[(i, 2 * nc + t)];
            }
            y_c[(i, c)] - C64::new(0.0, 1.0) * corr
        });
        // Backward error |A x - b| / (|A| |x| + |b|) in the max norm.
        let x_re = Mat::<f64>::from_fn(n, nc, |i, c| x[(i, c)].re);
        let x_im = Mat::<f64>::from_fn(n, nc, |i, c| x[(i, c)].im);
        let ax_re = crate::linalg::mul(a_re.as_ref(), x_re.as_ref(), self.par);
        let ax_im = crate::linalg::mul(a_re.as_ref(), x_im.as_ref(), self.par);
        let a_norm = (0..n)
            .map(|i| (0..n).map(|j| a_re[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let mut worst = 0.0f64;
        for c in 0..nc {
            let vx: Vec<C64> = (0..rank)
                .map(|t| {
                    let mut acc = C64::new(0.0, 0.0);
                    for l in 0..n {
                        acc += x[(l, c)] * v[(l, t)];
                    }
                    acc
                })
                .collect();
            let x_norm = (0..n).map(|i| x[(i, c)].norm()).fold(0.0, f64::max);
            let b_norm = (0..n).map(|i| rhs[(i, c)].norm()).fold(0.0, f64::max);
            let scale = a_norm * x_norm + b_norm;
            for i in 0..n {
                let mut r = C64::new(ax_re[(i, c)], ax_im[(i, c)]) - rhs[(i, c)];
                for t in 0..rank {
                    r += C64::new(0.0, u[(i, t)]) * vx[t];
                }
                if scale > 0.0 {
                    worst = worst.max(r.norm() / scale);
                }
            }
        }
        (worst.is_finite() && worst <= LOW_RANK_BACKWARD_ERROR).then_some(x)
    }

    fn coefficients(
        &self,
        omega: f64,
        modes: &VerticalModes,
        phi: &Mat<C64>,
        phi_inc: &[C64],
        right: &Mat<C64>,
        left: &Mat<C64>,
    ) -> HydroCoefficients {
        let s = &self.settings;
        let reference = self.surface.reference();
        let k = modes.beta[0].im;
        let mut integ = [[C64::new(0.0, 0.0); 4]; 3];
        let mut haskind = [C64::new(0.0, 0.0); 3];
        let h = self.surface.depth();
        for (j, e) in self.elements.iter().enumerate() {
            if e.boundary != Boundary::Body {
                continue;
            }
            let m = e.mid();
            let nt = augmented_normal(e.normal, m[0], m[1], reference);
            let (_, grad) = incident(omega, k, h, s.g, m[0], m[1]);
            let dinc = grad[0] * e.normal[0] + grad[1] * e.normal[1];
            for i in 0..3 {
                for p in 0..3 {
                    integ[i][p] += phi[(j, p)] * (nt[i] * e.len);
                }
                integ[i][3] += (phi[(j, 3)] + phi_inc[j]) * (nt[i] * e.len);
                haskind[i] += (phi_inc[j] * nt[i] - phi[(j, i)] * dinc) * e.len;
            }
        }
        let iw = C64::new(0.0, -omega * s.rho);
        let mut added_mass = [[0.0; 3]; 3];
        let mut damping = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                added_mass[i][j] = s.rho * integ[i][j].re;
                damping[i][j] = -s.rho * omega * integ[i][j].im;
            }
        }
        let phase_r = C64::from_polar(1.0, k * self.x_right);
        let phase_l = C64::from_polar(1.0, -k * self.x_left);
        HydroCoefficients {
            omega,
            wavenumber: k,
            added_mass,
            damping,
            excitation: [iw * integ[0][3], iw * integ[1][3], iw * integ[2][3]],
            excitation_haskind: [iw * haskind[0], iw * haskind[1], iw * haskind[2]],
            far_field_right: std::array::from_fn(|p| right[(0, p)] * phase_r),
            far_field_left: std::array::from_fn(|p| left[(0, p)] * phase_l),
            propagating_norm: modes.norm[0],
        }
    }
}

/// Solution of the four problems at one frequency.
pub struct BemSolution<'a> {
    solver: &'a BemSolver,
    omega: f64,
    modes: VerticalModes,
    phi: Mat<C64>,
    q: Mat<C64>,
    right: Mat<C64>,
    left: Mat<C64>,
    coefficients: HydroCoefficients,
}

impl BemSolution<'_> {
    /// Whether (x, z) is in the fluid: between the sea bed and z = 0, not inside the body and
    /// not on the waterline segment of the body.
    fn in_fluid(&self, x: f64, z: f64) -> bool {
        let surface = &self.solver.surface;
        let h = surface.depth();
        let [xd, xa] = surface.waterline();
        let on_waterline = z > -1e-9 * h && x > xd && x < xa;
        (-h..=0.0).contains(&z) && !surface.contains(x, z) && !on_waterline
    }

    /// Coefficients (Eq. 3.57, 3.58).
    pub fn coefficients(&self) -> &HydroCoefficients {
        &self.coefficients
    }

    /// Frequency (rad/s).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Element values of phi for problem `p` (0..3 radiation surge/heave/pitch, 3 diffraction
    /// scattered part).
    pub fn element_potentials(&self, p: usize) -> Vec<C64> {
        (0..self.phi.nrows()).map(|i| self.phi[(i, p)]).collect()
    }

    /// Potentials [surge, heave, pitch, phi_I + phi_D] at a field point (x, z) in the fluid.
    /// Inside S- < x < S+ the boundary integral representation is used, on the free surface the
    /// element values are interpolated linearly, outside the eigenfunction expansion.
    pub fn potential(&self, x: f64, z: f64) -> Result<[C64; 4]> {
        let s = &self.solver.settings;
        let h = self.solver.surface.depth();
        if !self.in_fluid(x, z) {
            return Err(Bvp2dError::PointNotInFluid { x, z });
        }
        let k = self.modes.beta[0].im;
        let (inc, _) = incident(self.omega, k, h, s.g, x, z);
        let (xl, xr) = (self.solver.x_left, self.solver.x_right);
        let mut out = [C64::new(0.0, 0.0); 4];
        if x >= xr || x <= xl {
            let nm = self.modes.len();
            let mut zv = vec![C64::new(0.0, 0.0); nm];
            self.modes.values_into(z, &mut zv);
            let (c, x_ref, sign) = if x >= xr {
                (&self.right, xr, -1.0)
            } else {
                (&self.left, xl, 1.0)
            };
            for m in 0..nm {
                let decay = (self.modes.beta[m] * (sign * (x - x_ref))).exp() * zv[m];
                for p in 0..4 {
                    out[p] += c[(m, p)] * decay;
                }
            }
        } else if z > -1e-9 * h {
            let el = &self.solver.elements;
            // Linear interpolation between free-surface element midpoints.
            let mut fs: Vec<(f64, usize)> = (0..el.len())
                .filter(|&j| el[j].boundary == Boundary::FreeSurface)
                .map(|j| (el[j].mid()[0], j))
                .collect();
            fs.sort_by(|a, b| a.0.total_cmp(&b.0));
            let pos = fs.partition_point(|f| f.0 < x);
            let (i0, i1) = if pos == 0 {
                (0, 0)
            } else if pos >= fs.len() {
                (fs.len() - 1, fs.len() - 1)
            } else {
                (pos - 1, pos)
            };
            let t = if i0 == i1 {
                0.0
            } else {
                (x - fs[i0].0) / (fs[i1].0 - fs[i0].0)
            };
            for p in 0..4 {
                out[p] = self.phi[(fs[i0].1, p)] * (1.0 - t) + self.phi[(fs[i1].1, p)] * t;
            }
        } else {
            let c = -1.0 / (2.0 * PI);
            let image = [x, -2.0 * h - z];
            for (j, e) in self.solver.elements.iter().enumerate() {
                let (l1, d1) = log_integrals(e, [x, z]);
                let (l2, d2) = log_integrals(e, image);
                let (sg, dg) = (c * (l1 + l2), c * (d1 + d2));
                for p in 0..4 {
                    out[p] += self.q[(j, p)] * sg - self.phi[(j, p)] * dg;
                }
            }
        }
        out[3] += inc;
        Ok(out)
    }

    /// Fluid velocity (dphi/dx, dphi/dz) of the four problems (incident wave included in the
    /// last) at a fluid point: analytic gradients of the boundary integral representation
    /// inside S- < x < S+, of the eigenfunction expansion outside. On the free surface inside
    /// the truncated domain dphi/dz = (omega^2/g) phi and dphi/dx is the slope of the
    /// interpolated element values.
    pub fn velocity(&self, x: f64, z: f64) -> Result<[[C64; 2]; 4]> {
        let s = &self.solver.settings;
        let h = self.solver.surface.depth();
        if !self.in_fluid(x, z) {
            return Err(Bvp2dError::PointNotInFluid { x, z });
        }
        let k = self.modes.beta[0].im;
        let (_, inc) = incident(self.omega, k, h, s.g, x, z);
        let (xl, xr) = (self.solver.x_left, self.solver.x_right);
        let mut out = [[C64::new(0.0, 0.0); 2]; 4];
        if x >= xr || x <= xl {
            let nm = self.modes.len();
            let mut zv = vec![C64::new(0.0, 0.0); nm];
            let mut dz = vec![C64::new(0.0, 0.0); nm];
            self.modes.values_into(z, &mut zv);
            self.modes.derivatives_into(z, &mut dz);
            let (c, x_ref, sign) = if x >= xr {
                (&self.right, xr, -1.0)
            } else {
                (&self.left, xl, 1.0)
            };
            for m in 0..nm {
                let e = (self.modes.beta[m] * (sign * (x - x_ref))).exp();
                for p in 0..4 {
                    out[p][0] += c[(m, p)] * e * zv[m] * self.modes.beta[m] * sign;
                    out[p][1] += c[(m, p)] * e * dz[m];
                }
            }
        } else if z > -1e-9 * h {
            let d = 1e-3;
            let (pp, pm, p0) = (
                self.potential(x + d, 0.0)?,
                self.potential(x - d, 0.0)?,
                self.potential(x, 0.0)?,
            );
            let kf = self.omega * self.omega / s.g;
            for p in 0..4 {
                out[p] = [(pp[p] - pm[p]) / (2.0 * d), p0[p] * kf];
            }
            // The incident wave is added below; remove it from the interpolated total.
            let (inc0, _) = incident(self.omega, k, h, s.g, x, 0.0);
            out[3][0] -= inc[0];
            out[3][1] -= inc0 * kf;
        } else {
            let c = -1.0 / (2.0 * PI);
            let image = [x, -2.0 * h - z];
            for (j, e) in self.solver.elements.iter().enumerate() {
                let g1 = log_gradients(e, [x, z]);
                let g2 = log_gradients(e, image);
                // d/dz of a function of the image point is minus its d/dz'.
                let gs = [c * (g1[0][0] + g2[0][0]), c * (g1[0][1] - g2[0][1])];
                let gd = [c * (g1[1][0] + g2[1][0]), c * (g1[1][1] - g2[1][1])];
                for p in 0..4 {
                    for a in 0..2 {
                        out[p][a] += self.q[(j, p)] * gs[a] - self.phi[(j, p)] * gd[a];
                    }
                }
            }
        }
        out[3][0] += inc[0];
        out[3][1] += inc[1];
        Ok(out)
    }
}

/// Gradients with respect to the field point p of the element integrals of ln r and
/// d(ln r)/dn_Q: [[d/dx, d/dz] of int ln r, [d/dx, d/dz] of int dln r/dn_Q].
fn log_gradients(e: &Element, p: [f64; 2]) -> [[f64; 2]; 2] {
    let t_hat = [(e.b[0] - e.a[0]) / e.len, (e.b[1] - e.a[1]) / e.len];
    let (rx, rz) = (p[0] - e.a[0], p[1] - e.a[1]);
    let s = rx * t_hat[0] + rz * t_hat[1];
    let t = rx * e.normal[0] + rz * e.normal[1];
    let l = e.len;
    let ra2 = s * s + t * t;
    let rb2 = (l - s) * (l - s) + t * t;
    // int ln r: d/ds = ln(r_a / r_b), d/dt = subtended angle.
    let theta = if t.abs() <= 1e-12 * l {
        0.0
    } else {
        ((l - s) / t).atan() + (s / t).atan()
    };
    let dlog = [0.5 * (ra2 / rb2).ln(), theta];
    // int dln r/dn_Q = -theta: d/ds = -(t/ra2 - t/rb2), d/dt = (l - s)/rb2 + s/ra2.
    let ddlog = [-(t / ra2 - t / rb2), (l - s) / rb2 + s / ra2];
    let to_xz = |g: [f64; 2]| {
        [
            g[0] * t_hat[0] + g[1] * e.normal[0],
            g[0] * t_hat[1] + g[1] * e.normal[1],
        ]
    };
    [to_xz(dlog), to_xz(ddlog)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Pose, Section};

    #[test]
    fn double_layer_row_sums_are_minus_half() {
        // phi = 1 satisfies the sea-bed condition, so 1/2 + sum_j D_ij = 0 for every row.
        let s = Section::rectangle(40.0, 10.0, -3.718232, [0.0, -0.281768]).unwrap();
        let w = s
            .wetted(&Pose::from_degrees(0.0, -2.0, 10.0), 150.0)
            .unwrap();
        let set = BemSettings {
            body_element: 1.0,
            free_surface_element: 2.0,
            far_field_element: 10.0,
            ..Default::default()
        };
        let b = BemSolver::new(&w, &set).unwrap();
        let n = b.elements.len();
        for i in 0..n {
            let sum: f64 = (0..n).map(|j| b.double[(i, j)]).sum();
            assert!((sum + 0.5).abs() < 1e-10, "row {i}: {sum}");
        }
    }

    #[test]
    fn woodbury_solution_equals_the_complex_lu_at_every_frequency() {
        use crate::geometry::{Pose, Section};
        let section = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
        let coarse = BemSettings {
            body_element: 1.0,
            corner_element: 0.1,
            free_surface_element: 0.5,
            far_field_element: 8.0,
            growth: 1.15,
            truncation_distance: 5.0,
            modes: 20,
            ..Default::default()
        };
        for pose in [Pose::default(), Pose::from_degrees(0.0, -2.0, 10.0)] {
            let surface = section.wetted(&pose, 150.0).unwrap();
            let solver = BemSolver::new(&surface, &coarse).unwrap();
            // Steps of 0.01 rad/s cross the sloshing resonances of the closed basin
            // (50 m long) that make the real part of the matrix nearly singular.
            for i in 1..=300 {
                let omega = 0.01 * i as f64;
                let fast = solver.solve_with(omega, true).unwrap();
                let full = solver.solve_with(omega, false).unwrap();
                let scale = full.phi.norm_max();
                let diff = (&fast.phi - &full.phi).norm_max();
                assert!(diff <= 1e-9 * scale, "omega {omega}: {diff:e} of {scale:e}");
            }
        }
    }

    #[test]
    fn graded_lengths_cover_the_span() {
        let v = graded_lengths(30.0, 0.1, 1.0, 1.1);
        assert!((v.iter().sum::<f64>() - 30.0).abs() < 1e-12);
        assert!(v.windows(2).all(|w| w[1] >= w[0] * 0.999));
    }
}
