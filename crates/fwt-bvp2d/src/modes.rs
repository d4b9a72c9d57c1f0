//! Vertical eigenfunctions of the fluid layers (thesis Eq. 3.13, 3.19, 3.22, 3.24) and the
//! Gauss-Legendre quadrature used for their inner products.

use crate::dispersion;
use crate::error::Result;
use num_complex::Complex64 as C64;

/// Kind of a horizontal fluid layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LayerKind {
    /// Free surface at z = 0 on top, rigid bottom at `bottom` (open water or fluid above a
    /// body face). Eigenvalues from omega^2 = -g beta tan(beta d) (Eq. 3.14, 3.25).
    FreeSurface,
    /// Rigid top and bottom (fluid between the sea bed and a body face): beta_n = (n-1) pi / d,
    /// frequency independent (Eq. 3.19).
    Rigid,
}

/// The first `count` vertical eigenfunctions Z_n(z) of a layer, normalised to 1 at its top
/// (free-surface layers) or to cos(beta_n d) = 1 (rigid layers), together with their
/// horizontal decay rates: a mode varies with x as exp(-+beta_n x); the propagating mode of a
/// free-surface layer has beta_1 = i k; the first mode of a rigid layer has beta_1 = 0 and
/// varies linearly in x.
#[derive(Debug, Clone)]
pub struct VerticalModes {
    /// Layer kind.
    pub kind: LayerKind,
    /// Bottom of the layer z_b (m).
    pub bottom: f64,
    /// Top of the layer z_t (m).
    pub top: f64,
    /// Horizontal rates beta_n (1/m); beta_1 = i k (free surface) or 0 (rigid).
    pub beta: Vec<C64>,
    /// Norms C_n = integral of Z_n^2 over the layer (m), Eq. 3.16, 3.20, 3.26.
    pub norm: Vec<f64>,
    /// 1 / cos(beta_n d) of the evanescent free-surface modes (1 for the others).
    inv_cos: Vec<f64>,
}

impl VerticalModes {
    /// Modes of a free-surface layer between `bottom` (< 0) and z = 0.
    pub fn free_surface(omega: f64, bottom: f64, g: f64, count: usize) -> Result<Self> {
        let d = -bottom;
        let k = dispersion::wavenumber(omega, d, g)?;
        let ev = dispersion::evanescent_roots(omega, d, g, count)?;
        let mut beta = Vec::with_capacity(count);
        let mut norm = Vec::with_capacity(count);
        beta.push(C64::new(0.0, k));
        let mut inv_cos = Vec::with_capacity(count);
        inv_cos.push(1.0);
        let kd = k * d;
        // (sinh 2kd + 2kd) / (4k cosh^2 kd) written without overflow.
        norm.push(0.5 * (kd.tanh() + kd / kd.cosh().powi(2)) / k);
        for b in ev {
            let (s, c) = (b * d).sin_cos();
            norm.push((s * c + b * d) / (2.0 * b * c * c));
            beta.push(C64::new(b, 0.0));
            inv_cos.push(1.0 / c);
        }
        Ok(Self {
            kind: LayerKind::FreeSurface,
            bottom,
            top: 0.0,
            beta,
            norm,
            inv_cos,
        })
    }

    /// Modes of a rigid layer between `bottom` and `top`.
    pub fn rigid(bottom: f64, top: f64, count: usize) -> Self {
        let d = top - bottom;
        let beta = (0..count)
            .map(|n| C64::new(n as f64 * std::f64::consts::PI / d, 0.0))
            .collect();
        let norm = (0..count)
            .map(|n| if n == 0 { d } else { 0.5 * d })
            .collect();
        Self {
            kind: LayerKind::Rigid,
            bottom,
            top,
            beta,
            norm,
            inv_cos: vec![1.0; count],
        }
    }

    /// Number of modes.
    pub fn len(&self) -> usize {
        self.beta.len()
    }

    /// Whether there are no modes.
    pub fn is_empty(&self) -> bool {
        self.beta.is_empty()
    }

    /// Layer thickness d (m).
    pub fn thickness(&self) -> f64 {
        self.top - self.bottom
    }

    /// Integrals of Z_n(z) over `z0..z1` for all n, in closed form, written into `out`.
    /// Differences of sines are written as products so that short intervals lose no digits.
    pub fn integrals_into(&self, z0: f64, z1: f64, out: &mut [f64]) {
        let d = self.thickness();
        let mid = 0.5 * (z0 + z1) - self.bottom;
        let half = 0.5 * (z1 - z0);
        match self.kind {
            LayerKind::FreeSurface => {
                let k = self.beta[0].im;
                // cosh(k mid) / cosh(k d) without overflow, times 2 sinh(k half) / k.
                let ratio =
                    ((k * (mid - d)).exp() + (-k * (mid + d)).exp()) / (1.0 + (-2.0 * k * d).exp());
                let sinhc = if (k * half).abs() < 1e-8 {
                    2.0 * half
                } else {
                    2.0 * (k * half).sinh() / k
                };
                out[0] = ratio * sinhc;
                for n in 1..self.len() {
                    let b = self.beta[n].re;
                    out[n] = 2.0 * (b * mid).cos() * (b * half).sin() / b * self.inv_cos[n];
                }
            }
            LayerKind::Rigid => {
                let mut sign = 1.0;
                for n in 0..self.len() {
                    out[n] = if n == 0 {
                        2.0 * half
                    } else {
                        let b = n as f64 * std::f64::consts::PI / d;
                        sign * 2.0 * (b * mid).cos() * (b * half).sin() / b
                    };
                    sign = -sign;
                }
            }
        }
    }

    /// Values Z_n(z) for all n, written into `out`.
    pub fn values_into(&self, z: f64, out: &mut [C64]) {
        let mut re = vec![0.0; self.len()];
        self.real_values_into(z, &mut re);
        for (o, r) in out.iter_mut().zip(re) {
            *o = C64::new(r, 0.0);
        }
    }

    /// Values Z_n(z) (all real) for all n, written into `out`.
    pub fn real_values_into(&self, z: f64, out: &mut [f64]) {
        let d = self.thickness();
        let s = z - self.bottom;
        match self.kind {
            LayerKind::FreeSurface => {
                let k = self.beta[0].im;
                out[0] = (k * (s - d)).exp() * (1.0 + (-2.0 * k * s).exp())
                    / (1.0 + (-2.0 * k * d).exp());
                for n in 1..self.len() {
                    out[n] = (self.beta[n].re * s).cos() * self.inv_cos[n];
                }
            }
            LayerKind::Rigid => {
                // (-1)^n cos(n theta), theta = pi s / d, by the Chebyshev recurrence.
                let c1 = (std::f64::consts::PI * s / d).cos();
                let (mut prev, mut cur) = (1.0, c1);
                for n in 0..self.len() {
                    let value = if n == 0 { 1.0 } else { cur };
                    out[n] = if n % 2 == 0 { value } else { -value };
                    if n >= 1 {
                        let next = 2.0 * c1 * cur - prev;
                        prev = cur;
                        cur = next;
                    }
                }
            }
        }
    }

    /// dZ_n/dz for all n, written into `out`.
    pub fn derivatives_into(&self, z: f64, out: &mut [C64]) {
        let d = self.thickness();
        let s = z - self.bottom;
        match self.kind {
            LayerKind::FreeSurface => {
                let k = self.beta[0].im;
                out[0] = C64::new(
                    k * (k * (s - d)).exp() * (1.0 - (-2.0 * k * s).exp())
                        / (1.0 + (-2.0 * k * d).exp()),
                    0.0,
                );
                for n in 1..self.len() {
                    let b = self.beta[n].re;
                    out[n] = C64::new(-b * (b * s).sin() * self.inv_cos[n], 0.0);
                }
            }
            LayerKind::Rigid => {
                for n in 0..self.len() {
                    let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
                    let b = self.beta[n].re;
                    out[n] = C64::new(-sign * b * (b * s).sin(), 0.0);
                }
            }
        }
    }

    /// Largest |beta_n| (1/m), which sets the quadrature density.
    pub fn max_rate(&self) -> f64 {
        self.beta.iter().map(|b| b.norm()).fold(0.0, f64::max)
    }
}

/// Gauss-Legendre nodes and weights on [-1, 1].
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(n, t);
            let dt = p / dp;
            t -= dt;
            if dt.abs() < 1e-16 {
                break;
            }
        }
        let (_, dp) = legendre(n, t);
        x[i] = -t;
        x[n - 1 - i] = t;
        w[i] = 2.0 / ((1.0 - t * t) * dp * dp);
        w[n - 1 - i] = w[i];
    }
    (x, w)
}

fn legendre(n: usize, t: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, t);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, n as f64 * (t * p1 - p0) / (t * t - 1.0))
}

/// Composite Gauss-Legendre rule on [a, b] with panels short enough that an integrand whose
/// oscillation/decay rate is at most `rate` (1/m) changes phase by at most 2 pi per panel
/// (12 points: relative error below 1e-11 for a full period per panel).
#[derive(Debug, Clone)]
pub struct Quadrature {
    /// Nodes (m).
    pub nodes: Vec<f64>,
    /// Weights (m).
    pub weights: Vec<f64>,
}

/// Points per panel of the composite rule (exact for polynomials of degree 23).
const PANEL_POINTS: usize = 12;

thread_local! {
    static GL12: (Vec<f64>, Vec<f64>) = gauss_legendre(PANEL_POINTS);
}

impl Quadrature {
    /// Rule on [a, b] for integrands with rate up to `rate`.
    pub fn new(a: f64, b: f64, rate: f64) -> Self {
        let len = b - a;
        let panels = ((rate * len.abs() / (2.0 * std::f64::consts::PI)).ceil() as usize).max(1);
        let h = len / panels as f64;
        let mut nodes = Vec::with_capacity(panels * PANEL_POINTS);
        let mut weights = Vec::with_capacity(panels * PANEL_POINTS);
        GL12.with(|(x, w)| {
            for p in 0..panels {
                let c = a + (p as f64 + 0.5) * h;
                for (xi, wi) in x.iter().zip(w) {
                    nodes.push(c + 0.5 * h * xi);
                    weights.push(0.5 * h * wi);
                }
            }
        });
        Self { nodes, weights }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre(12);
        for p in 0..24 {
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(p)).sum();
            let exact = if p % 2 == 1 {
                0.0
            } else {
                2.0 / (p as f64 + 1.0)
            };
            assert!((q - exact).abs() < 1e-14, "degree {p}: {q} vs {exact}");
        }
    }

    #[test]
    fn free_surface_modes_are_orthogonal_with_the_stated_norms() {
        for &(omega, bottom) in &[(0.1, -150.0), (2.0, -150.0), (1.0, -1.647)] {
            let m = VerticalModes::free_surface(omega, bottom, 9.81, 40).unwrap();
            let q = Quadrature::new(bottom, 0.0, 2.0 * m.max_rate());
            let mut gram = vec![vec![C64::new(0.0, 0.0); 40]; 40];
            let mut v = vec![C64::new(0.0, 0.0); 40];
            for (z, w) in q.nodes.iter().zip(&q.weights) {
                m.values_into(*z, &mut v);
                for i in 0..40 {
                    for j in 0..40 {
                        gram[i][j] += v[i] * v[j] * *w;
                    }
                }
            }
            for i in 0..40 {
                for j in 0..40 {
                    let expect = if i == j { m.norm[i] } else { 0.0 };
                    assert!(
                        (gram[i][j].re - expect).abs() < 1e-10 * m.norm[i].max(m.norm[j]),
                        "{omega} {i} {j}: {:?}",
                        gram[i][j]
                    );
                }
            }
            // Free-surface condition dZ/dz = omega^2/g Z at z = 0 for every mode.
            let mut dv = vec![C64::new(0.0, 0.0); 40];
            m.values_into(0.0, &mut v);
            m.derivatives_into(0.0, &mut dv);
            for n in 0..40 {
                assert!(
                    (dv[n] - v[n] * (omega * omega / 9.81)).norm() < 1e-9 * (1.0 + dv[n].norm()),
                    "mode {n}"
                );
            }
        }
    }

    #[test]
    fn closed_form_integrals_equal_quadrature_of_the_mode_values() {
        let layers = [
            VerticalModes::free_surface(0.05, -150.0, 9.81, 40).unwrap(),
            VerticalModes::free_surface(2.0, -150.0, 9.81, 40).unwrap(),
            VerticalModes::free_surface(1.0, -1.647, 9.81, 30).unwrap(),
            VerticalModes::rigid(-150.0, -4.0, 30),
        ];
        for m in &layers {
            let (b, t) = (m.bottom, m.top);
            // A long, a short and a tiny interval.
            for (z0, z1) in [
                (b, t),
                (b + 0.3 * (t - b), b + 0.31 * (t - b)),
                (t - 1e-4, t),
            ] {
                let mut exact = vec![0.0; m.len()];
                m.integrals_into(z0, z1, &mut exact);
                let q = Quadrature::new(z0, z1, 2.0 * m.max_rate());
                let mut v = vec![0.0; m.len()];
                let mut quad = vec![0.0; m.len()];
                for (z, w) in q.nodes.iter().zip(&q.weights) {
                    m.real_values_into(*z, &mut v);
                    for n in 0..m.len() {
                        quad[n] += v[n] * w;
                    }
                }
                for n in 0..m.len() {
                    let scale = quad[n].abs().max(1e-12 * (z1 - z0));
                    assert!(
                        (exact[n] - quad[n]).abs() <= 1e-10 * scale + 1e-13 * (z1 - z0),
                        "{:?} [{z0}, {z1}] mode {n}: {} vs {}",
                        m.kind,
                        exact[n],
                        quad[n]
                    );
                }
            }
        }
    }
}
