//! Step approximation and eigenfunction matching (thesis 3.3).
//!
//! The wetted surface is replaced by a staircase: every non-vertical wetted edge is cut into
//! `steps` equal pieces and each piece becomes a horizontal face at the height of its
//! midpoint; vertical risers join neighbouring faces (vertical edges are kept exactly). The
//! risers cut the fluid into vertical strips, and each strip into rectangular subdomains:
//! open water left and right of the body (Eq. 3.13, 3.22), fluid between the sea bed and a
//! body face (Eq. 3.18-3.21) and fluid between a body face and the free surface
//! (Eq. 3.23-3.26). In each subdomain the potential is a particular solution of the body
//! condition plus N eigenfunctions decaying away from each end.
//!
//! Matching (3.3.3) at every riser x = x_k: where a taller subdomain T faces shorter ones S
//! and the body wall, the normal velocity is projected on the N eigenfunctions of T over its
//! whole height (fluid parts from S, wall parts from the body velocity, Eq. 3.30-3.32) and
//! the pressure on the eigenfunctions of each S over its height (Eq. 3.27-3.29).
//!
//! Diffraction is solved for the total potential phi_I + phi_D: zero particular solution in
//! the body subdomains, the incident wave as the particular solution of the upstream open
//! domain. The three radiation problems and the diffraction problem share the left-hand side.
//!
//! Block structure: giving each interface the coefficients of the eigenfunctions that are
//! O(1) at it (the right-decaying set of the subdomain right of the riser, the left-decaying
//! set of the one left of it) makes the interface's equations a square block, coupled only
//! to the neighbouring interfaces through the far ends of the strips. The system is block
//! tridiagonal and is solved by block LU (block Thomas) in O(M n^3) for M interfaces of n
//! unknowns instead of O((M n)^3). The coupling through a strip w wide decays as
//! e^(-beta_q w), so the off-diagonal columns below 1e-20 of the block scale are skipped.

use crate::coefficients::{HydroCoefficients, augmented_normal, incident};
use crate::error::{Bvp2dError, Result};
use crate::geometry::WettedSurface;
use crate::linalg::Lu;
use crate::modes::{LayerKind, Quadrature, VerticalModes};
use faer::{Mat, Par};
use num_complex::Complex64 as C64;

const ZERO: C64 = C64 { re: 0.0, im: 0.0 };
/// Geometric tolerance (m).
const TOL: f64 = 1e-9;

/// Settings of the step method.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSettings {
    /// Number of steps of each wetted edge in order from the right waterline point A
    /// (A-B, B-C, C-D, ... in the thesis' labels). Vertical edges need 0 steps.
    pub steps: Vec<usize>,
    /// Steps of the edges beyond the end of `steps`.
    pub default_steps: usize,
    /// Number N of eigenfunctions in every subdomain. Two measured requirements
    /// (docs/bvp2d.md): N pi w_min / h of about 2.6 or more, w_min the narrowest strip of the
    /// staircase and h the depth (AB4-BC20-CD1 of the tilted barge: N ~ 300 for Haskind to
    /// 0.05%, 150 for 1%), and, for the surge added mass at high frequency and the surge-pitch
    /// coupling of a rectangular section (corner singularities), N ~ 800 for 0.3%.
    pub modes: usize,
    /// Water density rho (kg/m^3).
    pub rho: f64,
    /// Gravitational acceleration g (m/s^2).
    pub g: f64,
}

impl Default for StepSettings {
    fn default() -> Self {
        Self {
            steps: Vec::new(),
            default_steps: 10,
            modes: 60,
            rho: 1025.0,
            g: 9.81,
        }
    }
}

/// Kind of subdomain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegionKind {
    /// x < x_0, full depth.
    OpenLeft,
    /// x > x_M, full depth.
    OpenRight,
    /// Between the sea bed and a body face.
    Below,
    /// Between a body face and the free surface.
    Above,
}

/// A rectangular fluid subdomain.
#[derive(Debug, Clone)]
pub struct Region {
    /// Kind.
    pub kind: RegionKind,
    /// Left end (m), -inf for the left open domain.
    pub x_left: f64,
    /// Right end (m), +inf for the right open domain.
    pub x_right: f64,
    /// Bottom (m).
    pub z_bottom: f64,
    /// Top (m).
    pub z_top: f64,
    left_iface: Option<usize>,
    right_iface: Option<usize>,
    /// (block, offset) of the coefficient set attached to the left end (decaying to the right).
    a_slot: Option<(usize, usize)>,
    /// (block, offset) of the set attached to the right end (decaying to the left).
    b_slot: Option<(usize, usize)>,
}

impl Region {
    fn contains_interval(&self, other: &Region) -> bool {
        self.z_bottom <= other.z_bottom + TOL && self.z_top >= other.z_top - TOL
    }
    fn overlap(&self, other: &Region) -> f64 {
        self.z_top.min(other.z_top) - self.z_bottom.max(other.z_bottom)
    }
}

#[derive(Debug, Clone)]
enum Relation {
    /// Velocity projected on this region's modes; these regions of the other side lie inside.
    Taller(Vec<usize>),
    /// Pressure projected on this region's modes; it lies inside that region.
    Contained(usize),
    /// Only the body wall faces this end.
    WallOnly,
}

#[derive(Debug, Clone)]
struct Interface {
    x: f64,
    /// Region ends of the block: (region, is the region left of the interface).
    ends: Vec<(usize, bool)>,
    relations: Vec<Relation>,
}

/// Step-method solver for one pose. Geometry, subdomains and the frequency-independent
/// modes of the below-body subdomains are built once.
pub struct StepSolver {
    settings: StepSettings,
    surface: WettedSurface,
    regions: Vec<Region>,
    interfaces: Vec<Interface>,
    rigid_modes: Vec<Option<VerticalModes>>,
    /// Frequency-independent cross products between below-body subdomains, keyed by
    /// (taller, shorter) region.
    rigid_cross: std::collections::HashMap<(usize, usize), Mat<f64>>,
    par: Par,
}

impl StepSolver {
    /// Build the staircase and the subdomains.
    pub fn new(surface: &WettedSurface, settings: &StepSettings) -> Result<Self> {
        crate::error::check_positive("rho", settings.rho)?;
        crate::error::check_positive("g", settings.g)?;
        if settings.modes < 1 {
            return Err(Bvp2dError::InvalidInput {
                name: "modes",
                value: 0.0,
                expected: ">= 1",
            });
        }
        let h = surface.depth();
        let strips = staircase(surface, settings)?;
        let n = settings.modes;
        // Regions: open left, strips (below, then above), open right.
        let xs: Vec<f64> = std::iter::once(strips[0].0)
            .chain(strips.iter().map(|s| s.1))
            .collect();
        let m = xs.len() - 1;
        let mut regions = vec![Region {
            kind: RegionKind::OpenLeft,
            x_left: f64::NEG_INFINITY,
            x_right: xs[0],
            z_bottom: -h,
            z_top: 0.0,
            left_iface: None,
            right_iface: Some(0),
            a_slot: None,
            b_slot: None,
        }];
        for (j, &(xl, xr, lower, upper)) in strips.iter().enumerate() {
            regions.push(Region {
                kind: RegionKind::Below,
                x_left: xl,
                x_right: xr,
                z_bottom: -h,
                z_top: lower,
                left_iface: Some(j),
                right_iface: Some(j + 1),
                a_slot: None,
                b_slot: None,
            });
            if upper < -TOL {
                regions.push(Region {
                    kind: RegionKind::Above,
                    x_left: xl,
                    x_right: xr,
                    z_bottom: upper,
                    z_top: 0.0,
                    left_iface: Some(j),
                    right_iface: Some(j + 1),
                    a_slot: None,
                    b_slot: None,
                });
            }
        }
        regions.push(Region {
            kind: RegionKind::OpenRight,
            x_left: xs[m],
            x_right: f64::INFINITY,
            z_bottom: -h,
            z_top: 0.0,
            left_iface: Some(m),
            right_iface: None,
            a_slot: None,
            b_slot: None,
        });
        let mut interfaces = Vec::with_capacity(m + 1);
        for (k, &x) in xs.iter().enumerate() {
            let mut ends = Vec::new();
            for (r, reg) in regions.iter().enumerate() {
                if reg.right_iface == Some(k) {
                    ends.push((r, true));
                }
            }
            for (r, reg) in regions.iter().enumerate() {
                if reg.left_iface == Some(k) {
                    ends.push((r, false));
                }
            }
            for (slot, &(r, left_of)) in ends.iter().enumerate() {
                if left_of {
                    regions[r].b_slot = Some((k, slot * n));
                } else {
                    regions[r].a_slot = Some((k, slot * n));
                }
            }
            let relations = relate(&regions, &ends, x)?;
            interfaces.push(Interface { x, ends, relations });
        }
        let rigid_modes: Vec<Option<VerticalModes>> = regions
            .iter()
            .map(|r| {
                (r.kind == RegionKind::Below).then(|| VerticalModes::rigid(r.z_bottom, r.z_top, n))
            })
            .collect();
        let rigid_modes: Vec<Option<VerticalModes>> = rigid_modes;
        let mut rigid_cross = std::collections::HashMap::new();
        for iface in &interfaces {
            for (e, rel) in iface.relations.iter().enumerate() {
                if let Relation::Taller(parts) = rel {
                    let t = iface.ends[e].0;
                    for &p in parts {
                        let sidx = iface.ends[p].0;
                        if let (Some(mt), Some(ms)) = (&rigid_modes[t], &rigid_modes[sidx]) {
                            let sreg = &regions[sidx];
                            rigid_cross.insert(
                                (t, sidx),
                                cross_products(mt, ms, sreg.z_bottom, sreg.z_top, 0.0, Par::Seq),
                            );
                        }
                    }
                }
            }
        }
        Ok(Self {
            settings: settings.clone(),
            surface: surface.clone(),
            regions,
            interfaces,
            rigid_modes,
            rigid_cross,
            par: Par::Seq,
        })
    }

    /// Use `par` inside the block factorisations (default `Par::Seq`).
    pub fn with_parallelism(mut self, par: Par) -> Self {
        self.par = par;
        self
    }

    /// The subdomains.
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// Number of unknowns per problem.
    pub fn unknowns(&self) -> usize {
        self.interfaces.iter().map(|i| i.ends.len()).sum::<usize>() * self.settings.modes
    }

    fn region_modes(&self, omega: f64) -> Result<Vec<VerticalModes>> {
        let n = self.settings.modes;
        let g = self.settings.g;
        let open = VerticalModes::free_surface(omega, -self.surface.depth(), g, n)?;
        self.regions
            .iter()
            .zip(&self.rigid_modes)
            .map(|(r, rigid)| match r.kind {
                RegionKind::OpenLeft | RegionKind::OpenRight => Ok(open.clone()),
                RegionKind::Below => Ok(rigid.clone().expect("below regions carry rigid modes")),
                RegionKind::Above => VerticalModes::free_surface(omega, r.z_bottom, g, n),
            })
            .collect()
    }

    /// Particular solution of region `r` (value, d/dx) for the 4 problems at (x, z), and
    /// its d/dz.
    fn particular(
        &self,
        r: usize,
        omega: f64,
        k: f64,
        x: f64,
        z: f64,
    ) -> ([C64; 4], [C64; 4], [C64; 4]) {
        let reg = &self.regions[r];
        let h = self.surface.depth();
        let g = self.settings.g;
        let xx = x - self.surface.reference()[0];
        let c = |v: f64| C64::new(v, 0.0);
        match reg.kind {
            RegionKind::Below => {
                let d = h + reg.z_top;
                let s = z + h;
                (
                    [
                        ZERO,
                        c((s * s - xx * xx) / (2.0 * d)),
                        c((-s * s * xx + xx.powi(3) / 3.0) / (2.0 * d)),
                        ZERO,
                    ],
                    [ZERO, c(-xx / d), c((-s * s + xx * xx) / (2.0 * d)), ZERO],
                    [ZERO, c(s / d), c(-s * xx / d), ZERO],
                )
            }
            RegionKind::Above => {
                let zg = z + g / (omega * omega);
                (
                    [ZERO, c(zg), c(-xx * zg), ZERO],
                    [ZERO, ZERO, c(-zg), ZERO],
                    [ZERO, c(1.0), c(-xx), ZERO],
                )
            }
            RegionKind::OpenLeft => {
                let (p, grad) = incident(omega, k, h, g, x, z);
                (
                    [ZERO, ZERO, ZERO, p],
                    [ZERO, ZERO, ZERO, grad[0]],
                    [ZERO, ZERO, ZERO, grad[1]],
                )
            }
            RegionKind::OpenRight => ([ZERO; 4], [ZERO; 4], [ZERO; 4]),
        }
    }

    /// Solve the four problems at `omega` (rad/s).
    pub fn solve(&self, omega: f64) -> Result<StepSolution<'_>> {
        crate::error::check_positive("omega", omega)?;
        let n = self.settings.modes;
        let modes = self.region_modes(omega)?;
        let k = modes[0].beta[0].im;
        let nb = self.interfaces.len();
        let size: Vec<usize> = self.interfaces.iter().map(|i| i.ends.len() * n).collect();
        let mut diag: Vec<Mat<C64>> = size.iter().map(|&s| Mat::zeros(s, s)).collect();
        let mut lower: Vec<Mat<C64>> = (0..nb)
            .map(|b| Mat::zeros(size[b], if b > 0 { size[b - 1] } else { 0 }))
            .collect();
        let mut upper: Vec<Mat<C64>> = (0..nb)
            .map(|b| Mat::zeros(size[b], if b + 1 < nb { size[b + 1] } else { 0 }))
            .collect();
        let mut rhs: Vec<Mat<C64>> = size.iter().map(|&s| Mat::zeros(s, 4)).collect();
        let z0 = self.surface.reference()[1];
        for (kb, iface) in self.interfaces.iter().enumerate() {
            let x = iface.x;
            // Coefficient sets of a region end: (block, offset, value factors, derivative factors).
            let sets = |r: usize| -> Vec<(usize, usize, Vec<C64>, Vec<C64>)> {
                self.end_sets(r, kb, &modes[r])
            };
            for (e, &(r, _)) in iface.ends.iter().enumerate() {
                let row0 = e * n;
                let mt = &modes[r];
                let taller: Option<&[usize]> = match &iface.relations[e] {
                    Relation::Taller(p) => Some(p),
                    Relation::WallOnly => Some(&[]),
                    Relation::Contained(_) => None,
                };
                match (&iface.relations[e], taller) {
                    (_, Some(parts)) => {
                        // Own velocity: C_q d_q on the diagonal of each set.
                        for (b, off, _v, d) in sets(r) {
                            let blk = pick(&mut diag, &mut lower, &mut upper, kb, b);
                            for q in 0..n {
                                blk[(row0 + q, off + q)] += d[q] * mt.norm[q];
                            }
                        }
                        let q_t = Quadrature::new(
                            self.regions[r].z_bottom,
                            self.regions[r].z_top,
                            mt.max_rate() + k,
                        );
                        let mut zt = vec![ZERO; n];
                        // - int_T Z_p dphi^p_T/dx.
                        for (z, w) in q_t.nodes.iter().zip(&q_t.weights) {
                            mt.values_into(*z, &mut zt);
                            let (_, px, _) = self.particular(r, omega, k, x, *z);
                            for p in 0..n {
                                for c in 0..4 {
                                    rhs[kb][(row0 + p, c)] -= zt[p] * px[c] * *w;
                                }
                            }
                        }
                        let mut covered: Vec<(f64, f64)> = Vec::new();
                        for &sidx in parts {
                            let (sr, _) = iface.ends[sidx];
                            let sreg = &self.regions[sr];
                            covered.push((sreg.z_bottom, sreg.z_top));
                            let ms = &modes[sr];
                            let cross = self.cross(r, sr, mt, ms, k);
                            for (b, off, _v, d) in sets(sr) {
                                let blk = pick(&mut diag, &mut lower, &mut upper, kb, b);
                                for p in 0..n {
                                    for q in 0..n {
                                        blk[(row0 + p, off + q)] -= d[q] * cross[(p, q)];
                                    }
                                }
                            }
                            // + int_S Z^T_p dphi^p_S/dx.
                            let qs = Quadrature::new(sreg.z_bottom, sreg.z_top, mt.max_rate() + k);
                            for (z, w) in qs.nodes.iter().zip(&qs.weights) {
                                mt.values_into(*z, &mut zt);
                                let (_, px, _) = self.particular(sr, omega, k, x, *z);
                                for p in 0..n {
                                    for c in 0..4 {
                                        rhs[kb][(row0 + p, c)] += zt[p] * px[c] * *w;
                                    }
                                }
                            }
                        }
                        // + int_wall Z^T_p V_x, V_x = [1, 0, z - z0, 0].
                        for (za, zb) in
                            walls(self.regions[r].z_bottom, self.regions[r].z_top, &covered)
                        {
                            let qw = Quadrature::new(za, zb, mt.max_rate());
                            for (z, w) in qw.nodes.iter().zip(&qw.weights) {
                                mt.values_into(*z, &mut zt);
                                for p in 0..n {
                                    rhs[kb][(row0 + p, 0)] += zt[p] * *w;
                                    rhs[kb][(row0 + p, 2)] += zt[p] * ((*z - z0) * *w);
                                }
                            }
                        }
                    }
                    (Relation::Contained(tidx), None) => {
                        let (tr, _) = iface.ends[*tidx];
                        let ms = mt;
                        let reg = &self.regions[r];
                        for (b, off, v, _d) in sets(r) {
                            let blk = pick(&mut diag, &mut lower, &mut upper, kb, b);
                            for q in 0..n {
                                blk[(row0 + q, off + q)] += v[q] * ms.norm[q];
                            }
                        }
                        let cross = self.cross(tr, r, &modes[tr], ms, k);
                        for (b, off, v, _d) in sets(tr) {
                            let blk = pick(&mut diag, &mut lower, &mut upper, kb, b);
                            for p in 0..n {
                                for q in 0..n {
                                    blk[(row0 + p, off + q)] -= v[q] * cross[(q, p)];
                                }
                            }
                        }
                        let qs = Quadrature::new(reg.z_bottom, reg.z_top, ms.max_rate() + k);
                        let mut zs = vec![ZERO; n];
                        for (z, w) in qs.nodes.iter().zip(&qs.weights) {
                            ms.values_into(*z, &mut zs);
                            let (ps, _, _) = self.particular(r, omega, k, x, *z);
                            let (pt, _, _) = self.particular(tr, omega, k, x, *z);
                            for p in 0..n {
                                for c in 0..4 {
                                    rhs[kb][(row0 + p, c)] += zs[p] * (pt[c] - ps[c]) * *w;
                                }
                            }
                        }
                    }
                    _ => unreachable!("all relations are handled above"),
                }
            }
        }
        let coeffs =
            block_thomas(diag, lower, upper, rhs, self.par).ok_or(Bvp2dError::Singular {
                omega,
                what: "step-method matching system",
            })?;
        let sol = StepSolution {
            solver: self,
            omega,
            k,
            modes,
            coeffs,
            coefficients: None,
        };
        let c = sol.compute_coefficients();
        Ok(StepSolution {
            coefficients: Some(c),
            ..sol
        })
    }

    /// Cross products of taller region t and shorter region s (cached when frequency independent).
    fn cross(
        &self,
        t: usize,
        s: usize,
        mt: &VerticalModes,
        ms: &VerticalModes,
        k: f64,
    ) -> std::borrow::Cow<'_, Mat<f64>> {
        match self.rigid_cross.get(&(t, s)) {
            Some(m) => std::borrow::Cow::Borrowed(m),
            None => {
                let sreg = &self.regions[s];
                std::borrow::Cow::Owned(cross_products(
                    mt,
                    ms,
                    sreg.z_bottom,
                    sreg.z_top,
                    k,
                    self.par,
                ))
            }
        }
    }

    /// Coefficient sets of region `r` evaluated at interface `kb`: for each set, the block,
    /// the offset, and the value and x-derivative factors of its N modes at x = x_kb.
    fn end_sets(
        &self,
        r: usize,
        kb: usize,
        modes: &VerticalModes,
    ) -> Vec<(usize, usize, Vec<C64>, Vec<C64>)> {
        let reg = &self.regions[r];
        let x = self.interfaces[kb].x;
        let mut out = Vec::with_capacity(2);
        if let Some((b, off)) = reg.a_slot {
            let (v, d) = horizontal_factors(reg, modes, x, true);
            out.push((b, off, v, d));
        }
        if let Some((b, off)) = reg.b_slot {
            let (v, d) = horizontal_factors(reg, modes, x, false);
            out.push((b, off, v, d));
        }
        out
    }
}

/// Value and x-derivative at x of the modes of the set attached to the left end (`a_set`)
/// or to the right end of the region.
fn horizontal_factors(
    reg: &Region,
    modes: &VerticalModes,
    x: f64,
    a_set: bool,
) -> (Vec<C64>, Vec<C64>) {
    let n = modes.len();
    let mut v = vec![ZERO; n];
    let mut d = vec![ZERO; n];
    let rigid = modes.kind == LayerKind::Rigid;
    for q in 0..n {
        let b = modes.beta[q];
        if rigid && q == 0 {
            if a_set {
                v[q] = C64::new(x - reg.x_left, 0.0);
                d[q] = C64::new(1.0, 0.0);
            } else {
                v[q] = C64::new(1.0, 0.0);
            }
            continue;
        }
        if a_set {
            let e = (-b * (x - reg.x_left)).exp();
            v[q] = e;
            d[q] = -b * e;
        } else {
            let e = (b * (x - reg.x_right)).exp();
            v[q] = e;
            d[q] = b * e;
        }
    }
    (v, d)
}

fn pick<'a>(
    diag: &'a mut [Mat<C64>],
    lower: &'a mut [Mat<C64>],
    upper: &'a mut [Mat<C64>],
    row_block: usize,
    col_block: usize,
) -> &'a mut Mat<C64> {
    if col_block == row_block {
        &mut diag[row_block]
    } else if col_block + 1 == row_block {
        &mut lower[row_block]
    } else {
        &mut upper[row_block]
    }
}

/// M[p, q] = int_{za}^{zb} Z^T_p Z^S_q dz (all modes are real functions of z).
fn cross_products(
    t: &VerticalModes,
    s: &VerticalModes,
    za: f64,
    zb: f64,
    k: f64,
    par: Par,
) -> Mat<f64> {
    let shares_sea_bed = t.kind == LayerKind::FreeSurface
        && s.kind == LayerKind::Rigid
        && (t.bottom - s.bottom).abs() <= TOL
        && (za - s.bottom).abs() <= TOL
        && (zb - s.top).abs() <= TOL;
    if shares_sea_bed {
        return cross_products_seabed(t, s);
    }
    let q = Quadrature::new(za, zb, t.max_rate() + s.max_rate() + k);
    let nq = q.nodes.len();
    let mut wt = Mat::<f64>::zeros(t.len(), nq);
    let mut zs = Mat::<f64>::zeros(nq, s.len());
    let mut bt = vec![0.0; t.len()];
    let mut bs = vec![0.0; s.len()];
    for (i, (z, w)) in q.nodes.iter().zip(&q.weights).enumerate() {
        t.real_values_into(*z, &mut bt);
        s.real_values_into(*z, &mut bs);
        for (p, v) in bt.iter().enumerate() {
            wt[(p, i)] = v * w;
        }
        for (p, v) in bs.iter().enumerate() {
            zs[(i, p)] = *v;
        }
    }
    crate::linalg::mul(wt.as_ref(), zs.as_ref(), par)
}

/// Closed form of `cross_products` for a free-surface layer and a rigid layer that share the
/// sea bed, over the rigid layer (d = its thickness, u = z + h, b_q = q pi / d):
/// int_0^d cos(a u) cos(b_q u) du = (-1)^q sin(a d) a / (a^2 - b_q^2) = a d sinc((a - b_q) d) / (a + b_q), and
/// int_0^d cosh(k u) cos(b_q u) du = (-1)^q k sinh(k d) / (k^2 + b_q^2).
fn cross_products_seabed(t: &VerticalModes, s: &VerticalModes) -> Mat<f64> {
    let d = s.thickness();
    let h = t.thickness();
    let k = t.beta[0].im;
    let sinc = |x: f64| {
        if x.abs() < 1e-8 {
            1.0 - x * x / 6.0
        } else {
            x.sin() / x
        }
    };
    Mat::from_fn(t.len(), s.len(), |p, q| {
        let b = s.beta[q].re;
        // Z^S_q carries (-1)^q: it cancels the sign of the cosh integral, while the sinc form
        // of the cos integral keeps one (-1)^q.
        if p == 0 {
            let ratio =
                (k * (d - h)).exp() * (1.0 - (-2.0 * k * d).exp()) / (1.0 + (-2.0 * k * h).exp());
            k * ratio / (k * k + b * b)
        } else {
            let a = t.beta[p].re;
            let sign = if q % 2 == 0 { 1.0 } else { -1.0 };
            sign * a * d * sinc((a - b) * d) / ((a + b) * (a * h).cos())
        }
    })
}

/// Parts of [a, b] not covered by the given intervals.
fn walls(a: f64, b: f64, covered: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut c = covered.to_vec();
    c.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out = Vec::new();
    let mut z = a;
    for (lo, hi) in c {
        if lo > z + TOL {
            out.push((z, lo));
        }
        z = z.max(hi);
    }
    if b > z + TOL {
        out.push((z, b));
    }
    out
}

/// Relations of the region ends at an interface.
fn relate(regions: &[Region], ends: &[(usize, bool)], x: f64) -> Result<Vec<Relation>> {
    let mut rel = Vec::with_capacity(ends.len());
    for &(r, left_of) in ends.iter() {
        let partners: Vec<usize> = ends
            .iter()
            .enumerate()
            .filter(|(_, (o, l))| *l != left_of && regions[r].overlap(&regions[*o]) > TOL)
            .map(|(i, _)| i)
            .collect();
        let me = &regions[r];
        let relation = if partners.is_empty() {
            Relation::WallOnly
        } else if partners.iter().all(|&p| {
            let o = &regions[ends[p].0];
            // Equal intervals: the end left of the riser counts as the taller one.
            me.contains_interval(o) && (left_of || !o.contains_interval(me))
        }) {
            Relation::Taller(partners)
        } else if partners.len() == 1 && regions[ends[partners[0]].0].contains_interval(me) {
            Relation::Contained(partners[0])
        } else {
            return Err(Bvp2dError::NotRepresentable {
                method: "analytical",
                reason: format!(
                    "subdomains overlap partially at the riser x = {x:.4} m; use more steps"
                ),
            });
        };
        rel.push(relation);
    }
    // Consistency: a taller end's partners must see it as their container.
    for (e, r) in rel.iter().enumerate() {
        if let Relation::Taller(p) = r {
            for &s in p {
                if !matches!(rel[s], Relation::Contained(t) if t == e) {
                    return Err(Bvp2dError::NotRepresentable {
                        method: "analytical",
                        reason: format!("ambiguous subdomain nesting at the riser x = {x:.4} m"),
                    });
                }
            }
        }
    }
    Ok(rel)
}

/// Strips (x_left, x_right, body bottom, body top) of the staircase, left to right.
fn staircase(
    surface: &WettedSurface,
    settings: &StepSettings,
) -> Result<Vec<(f64, f64, f64, f64)>> {
    let pts = surface.points();
    let h = surface.depth();
    // Horizontal faces: (x0, x1, level, is a lower face (fluid below)).
    let mut faces: Vec<(f64, f64, f64, bool)> = Vec::new();
    for (i, w) in pts.windows(2).enumerate() {
        let (p, q) = (w[0], w[1]);
        let dx = q[0] - p[0];
        let len = (dx * dx + (q[1] - p[1]).powi(2)).sqrt();
        if dx.abs() <= 1e-9 * len.max(1.0) {
            continue;
        }
        let n = settings
            .steps
            .get(i)
            .copied()
            .unwrap_or(settings.default_steps);
        if n == 0 {
            return Err(Bvp2dError::NotRepresentable {
                method: "analytical",
                reason: format!(
                    "wetted edge {} is not vertical and needs at least one step",
                    i + 1
                ),
            });
        }
        for s in 0..n {
            let (t0, t1) = (s as f64 / n as f64, (s + 1) as f64 / n as f64);
            let xa = p[0] + t0 * dx;
            let xb = p[0] + t1 * dx;
            let zm = p[1] + 0.5 * (t0 + t1) * (q[1] - p[1]);
            faces.push((xa.min(xb), xa.max(xb), zm, dx < 0.0));
        }
    }
    let [xd, xa] = surface.waterline();
    faces.push((xd, xa, 0.0, false));
    let mut xs: Vec<f64> = faces.iter().flat_map(|f| [f.0, f.1]).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() <= TOL);
    let mut strips = Vec::with_capacity(xs.len());
    for w in xs.windows(2) {
        let xm = 0.5 * (w[0] + w[1]);
        let lows: Vec<f64> = faces
            .iter()
            .filter(|f| f.3 && f.0 < xm && xm < f.1)
            .map(|f| f.2)
            .collect();
        let ups: Vec<f64> = faces
            .iter()
            .filter(|f| !f.3 && f.0 < xm && xm < f.1)
            .map(|f| f.2)
            .collect();
        if lows.len() != 1 || ups.len() != 1 {
            return Err(Bvp2dError::NotRepresentable {
                method: "analytical",
                reason: format!(
                    "the vertical line x = {xm:.4} m meets {} lower and {} upper body faces; one of each is supported",
                    lows.len(),
                    ups.len()
                ),
            });
        }
        let (lo, up) = (lows[0], ups[0]);
        if up <= lo + TOL || lo <= -h + TOL {
            return Err(Bvp2dError::NotRepresentable {
                method: "analytical",
                reason: format!(
                    "the staircase has no body between z = {lo:.4} and {up:.4} m at x = {xm:.4} m; use more steps"
                ),
            });
        }
        strips.push((w[0], w[1], lo, up));
    }
    if strips.is_empty() {
        return Err(Bvp2dError::NotRepresentable {
            method: "analytical",
            reason: "empty staircase".into(),
        });
    }
    Ok(strips)
}

/// Block tridiagonal solve: rows of block k couple blocks k-1 (lower), k (diag), k+1 (upper).
///
/// The off-diagonal blocks couple the two ends of a strip through e^(-beta_q w): for a strip
/// w wide most of their columns are below round-off. Columns whose largest entry is below
/// `NEGLIGIBLE` times the largest entry of the row block are skipped (exactly: their
/// contribution is below 1e-20 of the equations' scale), which turns the O(n^3) solves and
/// products with the off-diagonal blocks into O(n^2 c) for c kept columns.
fn block_thomas(
    diag: Vec<Mat<C64>>,
    lower: Vec<Mat<C64>>,
    upper: Vec<Mat<C64>>,
    rhs: Vec<Mat<C64>>,
    par: Par,
) -> Option<Vec<Mat<C64>>> {
    const NEGLIGIBLE: f64 = 1e-20;
    let kept_columns = |m: &Mat<C64>, scale: f64| -> Vec<usize> {
        (0..m.ncols())
            .filter(|&j| (0..m.nrows()).any(|i| m[(i, j)].norm() > NEGLIGIBLE * scale))
            .collect()
    };
    let columns =
        |m: &Mat<C64>, cols: &[usize]| Mat::from_fn(m.nrows(), cols.len(), |i, c| m[(i, cols[c])]);
    let rows =
        |m: &Mat<C64>, rws: &[usize]| Mat::from_fn(rws.len(), m.ncols(), |r, j| m[(rws[r], j)]);
    let nb = diag.len();
    // g_upper[k] = diag_k^-1 upper_k restricted to the kept columns `g_cols[k]`.
    let mut g_upper: Vec<Mat<C64>> = Vec::with_capacity(nb);
    let mut g_cols: Vec<Vec<usize>> = Vec::with_capacity(nb);
    let mut g_rhs: Vec<Mat<C64>> = Vec::with_capacity(nb);
    let mut diag = diag;
    let mut rhs = rhs;
    for k in 0..nb {
        let scale = diag[k]
            .norm_max()
            .max(lower[k].norm_max())
            .max(upper[k].norm_max());
        if k > 0 {
            // Only the columns of lower_k (unknowns of block k-1) that are not negligible.
            let lc = kept_columns(&lower[k], scale);
            let l = columns(&lower[k], &lc);
            let gu = rows(&g_upper[k - 1], &lc);
            let gr = rows(&g_rhs[k - 1], &lc);
            let update = crate::linalg::mul(l.as_ref(), gu.as_ref(), par);
            for (c, &j) in g_cols[k - 1].iter().enumerate() {
                for i in 0..diag[k].nrows() {
                    diag[k][(i, j)] -= update[(i, c)];
                }
            }
            rhs[k] = &rhs[k] - crate::linalg::mul(l.as_ref(), gr.as_ref(), par);
        }
        let lu = Lu::factor(diag[k].clone(), par);
        if lu.is_singular() {
            return None;
        }
        let uc = kept_columns(&upper[k], scale);
        g_upper.push(lu.solve(&columns(&upper[k], &uc), par));
        g_cols.push(uc);
        g_rhs.push(lu.solve(&rhs[k], par));
    }
    let mut x: Vec<Mat<C64>> = vec![Mat::zeros(0, 0); nb];
    x[nb - 1] = g_rhs[nb - 1].clone();
    for k in (0..nb - 1).rev() {
        let next = rows(&x[k + 1], &g_cols[k]);
        x[k] = &g_rhs[k] - crate::linalg::mul(g_upper[k].as_ref(), next.as_ref(), par);
    }
    Some(x)
}

/// Solution of the four problems at one frequency.
pub struct StepSolution<'a> {
    solver: &'a StepSolver,
    omega: f64,
    k: f64,
    modes: Vec<VerticalModes>,
    coeffs: Vec<Mat<C64>>,
    coefficients: Option<HydroCoefficients>,
}

impl StepSolution<'_> {
    /// Coefficients (Eq. 3.39-3.42).
    pub fn coefficients(&self) -> &HydroCoefficients {
        self.coefficients.as_ref().expect("computed in solve")
    }

    /// Frequency (rad/s).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    fn set(&self, slot: Option<(usize, usize)>, p: usize) -> Option<Vec<C64>> {
        let n = self.solver.settings.modes;
        slot.map(|(b, off)| (0..n).map(|q| self.coeffs[b][(off + q, p)]).collect())
    }

    /// (phi, dphi/dx, dphi/dz) of region r for the 4 problems at (x, z).
    fn eval_region(&self, r: usize, x: f64, z: f64) -> [[C64; 3]; 4] {
        let reg = &self.solver.regions[r];
        let m = &self.modes[r];
        let n = m.len();
        let mut zv = vec![ZERO; n];
        let mut dz = vec![ZERO; n];
        m.values_into(z, &mut zv);
        m.derivatives_into(z, &mut dz);
        let (pv, px, pz) = self.solver.particular(r, self.omega, self.k, x, z);
        let mut out = [[ZERO; 3]; 4];
        for p in 0..4 {
            out[p] = [pv[p], px[p], pz[p]];
        }
        for (slot, a_set) in [(reg.a_slot, true), (reg.b_slot, false)] {
            if slot.is_none() {
                continue;
            }
            let (v, d) = horizontal_factors(reg, m, x, a_set);
            for p in 0..4 {
                let c = self.set(slot, p).expect("slot exists");
                for q in 0..n {
                    out[p][0] += c[q] * v[q] * zv[q];
                    out[p][1] += c[q] * d[q] * zv[q];
                    out[p][2] += c[q] * v[q] * dz[q];
                }
            }
        }
        out
    }

    /// Potentials of region r along a horizontal line z at the nodes xs (the vertical
    /// eigenfunctions are evaluated once).
    fn values_along_x(&self, r: usize, xs: &[f64], z: f64) -> Vec<[C64; 4]> {
        let reg = &self.solver.regions[r];
        let m = &self.modes[r];
        let n = m.len();
        let mut zv = vec![0.0; n];
        m.real_values_into(z, &mut zv);
        let sets: Vec<(bool, Vec<Vec<C64>>)> = [(reg.a_slot, true), (reg.b_slot, false)]
            .into_iter()
            .filter(|(slot, _)| slot.is_some())
            .map(|(slot, a)| {
                (
                    a,
                    (0..4)
                        .map(|p| self.set(slot, p).expect("slot exists"))
                        .collect(),
                )
            })
            .collect();
        xs.iter()
            .map(|&x| {
                let (pv, _, _) = self.solver.particular(r, self.omega, self.k, x, z);
                let mut out = pv;
                for (a_set, c) in &sets {
                    let (v, _) = horizontal_factors(reg, m, x, *a_set);
                    for q in 0..n {
                        let f = v[q] * zv[q];
                        for p in 0..4 {
                            out[p] += c[p][q] * f;
                        }
                    }
                }
                out
            })
            .collect()
    }

    /// Potentials of region r along a vertical line x at the nodes zs.
    fn values_along_z(&self, r: usize, x: f64, zs: &[f64]) -> Vec<[C64; 4]> {
        let reg = &self.solver.regions[r];
        let m = &self.modes[r];
        let n = m.len();
        let mut weights = vec![[ZERO; 4]; n];
        for (slot, a_set) in [(reg.a_slot, true), (reg.b_slot, false)] {
            if slot.is_none() {
                continue;
            }
            let (v, _) = horizontal_factors(reg, m, x, a_set);
            for p in 0..4 {
                let c = self.set(slot, p).expect("slot exists");
                for q in 0..n {
                    weights[q][p] += c[q] * v[q];
                }
            }
        }
        let mut zv = vec![0.0; n];
        zs.iter()
            .map(|&z| {
                m.real_values_into(z, &mut zv);
                let (mut out, _, _) = self.solver.particular(r, self.omega, self.k, x, z);
                for q in 0..n {
                    for p in 0..4 {
                        out[p] += weights[q][p] * zv[q];
                    }
                }
                out
            })
            .collect()
    }

    fn find_region(&self, x: f64, z: f64) -> Option<usize> {
        self.solver.regions.iter().position(|r| {
            x >= r.x_left && x <= r.x_right && z >= r.z_bottom - TOL && z <= r.z_top + TOL
        })
    }

    /// Potentials [surge, heave, pitch, phi_I + phi_D] at a fluid point of the staircase domain.
    pub fn potential(&self, x: f64, z: f64) -> Result<[C64; 4]> {
        let r = self
            .find_region(x, z)
            .ok_or(Bvp2dError::PointNotInFluid { x, z })?;
        let e = self.eval_region(r, x, z);
        Ok(std::array::from_fn(|p| e[p][0]))
    }

    /// Velocities (dphi/dx, dphi/dz) of the four problems at a fluid point (analytic).
    pub fn velocity(&self, x: f64, z: f64) -> Result<[[C64; 2]; 4]> {
        let r = self
            .find_region(x, z)
            .ok_or(Bvp2dError::PointNotInFluid { x, z })?;
        let e = self.eval_region(r, x, z);
        Ok(std::array::from_fn(|p| [e[p][1], e[p][2]]))
    }

    /// Body integrals of phi n~ (3 x 4) and of the Haskind integrand (3), over the staircase
    /// faces and risers (Eq. 3.40-3.42).
    fn body_integrals(&self) -> ([[C64; 4]; 3], [C64; 3]) {
        let s = self.solver;
        let reference = s.surface.reference();
        let h = s.surface.depth();
        let g = s.settings.g;
        let mut integ = [[ZERO; 4]; 3];
        let mut hask = [ZERO; 3];
        let mut add = |phi: &[C64; 4], x: f64, z: f64, normal: [f64; 2], w: f64| {
            let nt = augmented_normal(normal, x, z, reference);
            let (pi, grad) = incident(self.omega, self.k, h, g, x, z);
            let dinc = grad[0] * normal[0] + grad[1] * normal[1];
            for i in 0..3 {
                for p in 0..4 {
                    integ[i][p] += phi[p] * (nt[i] * w);
                }
                hask[i] += (pi * nt[i] - phi[i] * dinc) * w;
            }
        };
        // Horizontal faces.
        for (r, reg) in s.regions.iter().enumerate() {
            let (z, normal) = match reg.kind {
                RegionKind::Below => (reg.z_top, [0.0, 1.0]),
                RegionKind::Above => (reg.z_bottom, [0.0, -1.0]),
                _ => continue,
            };
            let q = Quadrature::new(reg.x_left, reg.x_right, self.modes[r].max_rate() + self.k);
            let phi = self.values_along_x(r, &q.nodes, z);
            for ((x, w), v) in q.nodes.iter().zip(&q.weights).zip(&phi) {
                add(v, *x, z, normal, *w);
            }
        }
        // Risers.
        for iface in &s.interfaces {
            for (e, &(r, left_of)) in iface.ends.iter().enumerate() {
                let parts: Vec<(f64, f64)> = match &iface.relations[e] {
                    Relation::Taller(p) => p
                        .iter()
                        .map(|&i| {
                            (
                                s.regions[iface.ends[i].0].z_bottom,
                                s.regions[iface.ends[i].0].z_top,
                            )
                        })
                        .collect(),
                    Relation::WallOnly => Vec::new(),
                    Relation::Contained(_) => continue,
                };
                let reg = &s.regions[r];
                let normal = if left_of { [1.0, 0.0] } else { [-1.0, 0.0] };
                for (za, zb) in walls(reg.z_bottom, reg.z_top, &parts) {
                    let q = Quadrature::new(za, zb, self.modes[r].max_rate() + self.k);
                    let phi = self.values_along_z(r, iface.x, &q.nodes);
                    for ((z, w), v) in q.nodes.iter().zip(&q.weights).zip(&phi) {
                        add(v, iface.x, *z, normal, *w);
                    }
                }
            }
        }
        (integ, hask)
    }

    fn compute_coefficients(&self) -> HydroCoefficients {
        let s = self.solver;
        let (rho, omega, k) = (s.settings.rho, self.omega, self.k);
        let (integ, hask) = self.body_integrals();
        let mut added_mass = [[0.0; 3]; 3];
        let mut damping = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                added_mass[i][j] = rho * integ[i][j].re;
                damping[i][j] = -rho * omega * integ[i][j].im;
            }
        }
        let iw = C64::new(0.0, -omega * rho);
        let last = s.regions.len() - 1;
        let x_right = s.regions[last].x_left;
        let x_left = s.regions[0].x_right;
        let first_mode = |slot: Option<(usize, usize)>, p: usize| {
            slot.map_or(ZERO, |(b, off)| self.coeffs[b][(off, p)])
        };
        let mut right: [C64; 4] = std::array::from_fn(|p| {
            first_mode(s.regions[last].a_slot, p) * C64::from_polar(1.0, k * x_right)
        });
        let left: [C64; 4] = std::array::from_fn(|p| {
            first_mode(s.regions[0].b_slot, p) * C64::from_polar(1.0, -k * x_left)
        });
        right[3] -= C64::new(0.0, s.settings.g / omega);
        HydroCoefficients {
            omega,
            wavenumber: k,
            added_mass,
            damping,
            excitation: [iw * integ[0][3], iw * integ[1][3], iw * integ[2][3]],
            excitation_haskind: [iw * hask[0], iw * hask[1], iw * hask[2]],
            far_field_right: right,
            far_field_left: left,
            propagating_norm: self.modes[0].norm[0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_thomas_with_skipped_columns_solves_the_assembled_system() {
        // Three blocks (5, 7, 6 unknowns); off-diagonal columns decay like the strip
        // coupling e^(-beta_q w), so the later ones fall below the skipping threshold.
        let sizes = [5usize, 7, 6];
        let entry = |seed: usize| {
            let t = seed as f64;
            C64::new((0.37 * t).sin(), (0.11 * t).cos())
        };
        for decay in [0.0, 10.0] {
            let diag: Vec<Mat<C64>> = sizes
                .iter()
                .enumerate()
                .map(|(b, &n)| {
                    Mat::from_fn(n, n, |i, j| {
                        entry(100 * b + 7 * i + 13 * j)
                            + if i == j { C64::new(4.0, 0.0) } else { ZERO }
                    })
                })
                .collect();
            let off = |rows: usize, cols: usize, seed: usize| {
                Mat::from_fn(rows, cols, |i, j| {
                    entry(seed + 3 * i + 5 * j) * (-decay * j as f64).exp()
                })
            };
            let lower: Vec<Mat<C64>> = (0..3)
                .map(|b| off(sizes[b], if b > 0 { sizes[b - 1] } else { 0 }, 1000 + b))
                .collect();
            let upper: Vec<Mat<C64>> = (0..3)
                .map(|b| off(sizes[b], if b < 2 { sizes[b + 1] } else { 0 }, 2000 + b))
                .collect();
            let rhs: Vec<Mat<C64>> = sizes
                .iter()
                .enumerate()
                .map(|(b, &n)| Mat::from_fn(n, 2, |i, j| entry(3000 + 10 * b + 2 * i + j)))
                .collect();
            let start = [0usize, 5, 12];
            let total = 18;
            let mut full = Mat::<C64>::zeros(total, total);
            let mut full_rhs = Mat::<C64>::zeros(total, 2);
            for b in 0..3 {
                for i in 0..sizes[b] {
                    for j in 0..sizes[b] {
                        full[(start[b] + i, start[b] + j)] = diag[b][(i, j)];
                    }
                    if b > 0 {
                        for j in 0..sizes[b - 1] {
                            full[(start[b] + i, start[b - 1] + j)] = lower[b][(i, j)];
                        }
                    }
                    if b < 2 {
                        for j in 0..sizes[b + 1] {
                            full[(start[b] + i, start[b + 1] + j)] = upper[b][(i, j)];
                        }
                    }
                    for c in 0..2 {
                        full_rhs[(start[b] + i, c)] = rhs[b][(i, c)];
                    }
                }
            }
            let x = block_thomas(diag, lower, upper, rhs, Par::Seq).unwrap();
            let mut stacked = Mat::<C64>::zeros(total, 2);
            for b in 0..3 {
                for i in 0..sizes[b] {
                    for c in 0..2 {
                        stacked[(start[b] + i, c)] = x[b][(i, c)];
                    }
                }
            }
            let residual = &full * &stacked - &full_rhs;
            assert!(
                residual.norm_max() < 1e-12 * full_rhs.norm_max(),
                "decay {decay}: residual {}",
                residual.norm_max()
            );
        }
    }

    #[test]
    fn closed_form_cross_products_match_quadrature() {
        for &omega in &[0.05, 1.0, 3.0] {
            let t = VerticalModes::free_surface(omega, -150.0, 9.81, 50).unwrap();
            let s = VerticalModes::rigid(-150.0, -4.0, 50);
            let exact = cross_products_seabed(&t, &s);
            // Force the quadrature path with an interval that is not recognised as the layer.
            let q = Quadrature::new(-150.0, -4.0, t.max_rate() + s.max_rate());
            let mut bt = vec![0.0; 50];
            let mut bs = vec![0.0; 50];
            let mut quad = Mat::<f64>::zeros(50, 50);
            for (z, w) in q.nodes.iter().zip(&q.weights) {
                t.real_values_into(*z, &mut bt);
                s.real_values_into(*z, &mut bs);
                for i in 0..50 {
                    for j in 0..50 {
                        quad[(i, j)] += bt[i] * bs[j] * w;
                    }
                }
            }
            let scale = quad.norm_max();
            assert!(
                (&exact - &quad).norm_max() < 1e-9 * scale,
                "omega {omega}: {}",
                (&exact - &quad).norm_max() / scale
            );
        }
    }
}
