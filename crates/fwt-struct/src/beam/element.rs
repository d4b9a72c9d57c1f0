//! Two-node 3D Euler-Bernoulli / Saint-Venant beam element, 12 DoF (thesis Eq. 2.12-2.20).
//!
//! Nodal DoFs, in this order, per node: translations (u, v, w) along (x, y, z) and small
//! rotations (theta_x, theta_y, theta_z) about them; the element lies on the z axis from 0 to
//! `length`. Bending uses cubic Hermite polynomials (u' = theta_y, v' = -theta_x), axial
//! extension and torsion linear ones. The strain vector is
//! eps_t = (w', theta_x', theta_y', theta_z') = B u (Eq. 2.15, 2.17).
//!
//! Offsets enter as in Eq. 2.13 and 2.16: the nodal DoFs are carried rigidly to the shear centre
//! (transverse translations), the tension centre (axial translation) and turned into the
//! principal axes, k = T_t/e^T [int B^T C_t B dz] T_t/e; the mass integrates the motion of the
//! mass centre, m = int N^T T_g/e^T rho_g T_g/e N dz. Stiffness and mass magnitudes vary linearly
//! along the element between its end sections (4-point Gauss, exact for these polynomials); the
//! offsets and angles are the mean of the two ends because T_t/e multiplies the integral.

use nalgebra::{Matrix3, Matrix4, Matrix6, SMatrix, SVector};

use crate::beam::section::{BeamSection, StiffnessDamping};

pub type Matrix12 = SMatrix<f64, 12, 12>;
type Matrix6x12 = SMatrix<f64, 6, 12>;
type Matrix4x12 = SMatrix<f64, 4, 12>;
pub type Vector12 = SVector<f64, 12>;

/// 4-point Gauss-Legendre rule on [0, 1]: (abscissa, weight).
pub(crate) const GAUSS4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// Cubic Hermite functions of xi = z / length for the value, and their first and second
/// derivatives with respect to z: [H1, H2, H3, H4] with H2, H4 multiplying nodal slopes.
fn hermite(xi: f64, le: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    let h = [
        1.0 - 3.0 * x2 + 2.0 * x3,
        le * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        le * (-x2 + x3),
    ];
    let d1 = [
        (-6.0 * xi + 6.0 * x2) / le,
        1.0 - 4.0 * xi + 3.0 * x2,
        (6.0 * xi - 6.0 * x2) / le,
        -2.0 * xi + 3.0 * x2,
    ];
    let d2 = [
        (-6.0 + 12.0 * xi) / (le * le),
        (-4.0 + 6.0 * xi) / le,
        (6.0 - 12.0 * xi) / (le * le),
        (-2.0 + 6.0 * xi) / le,
    ];
    (h, d1, d2)
}

/// N(z): the 6 x 12 map from nodal DoFs to (u, v, w, theta_x, theta_y, theta_z) at xi.
pub(crate) fn shape_matrix(xi: f64, le: f64) -> Matrix6x12 {
    let (h, d1, _) = hermite(xi, le);
    let mut n = Matrix6x12::zeros();
    // u = H1 u_a + H2 theta_y,a + H3 u_b + H4 theta_y,b
    n[(0, 0)] = h[0];
    n[(0, 4)] = h[1];
    n[(0, 6)] = h[2];
    n[(0, 10)] = h[3];
    // v = H1 v_a - H2 theta_x,a + H3 v_b - H4 theta_x,b   (v' = -theta_x)
    n[(1, 1)] = h[0];
    n[(1, 3)] = -h[1];
    n[(1, 7)] = h[2];
    n[(1, 9)] = -h[3];
    n[(2, 2)] = 1.0 - xi;
    n[(2, 8)] = xi;
    // theta_x = -v'
    n[(3, 1)] = -d1[0];
    n[(3, 3)] = d1[1];
    n[(3, 7)] = -d1[2];
    n[(3, 9)] = d1[3];
    // theta_y = u'
    n[(4, 0)] = d1[0];
    n[(4, 4)] = d1[1];
    n[(4, 6)] = d1[2];
    n[(4, 10)] = d1[3];
    n[(5, 5)] = 1.0 - xi;
    n[(5, 11)] = xi;
    n
}

/// B(z): strains (w', theta_x' = -v'', theta_y' = u'', theta_z') from nodal DoFs.
fn strain_matrix(xi: f64, le: f64) -> Matrix4x12 {
    let (_, _, d2) = hermite(xi, le);
    let mut b = Matrix4x12::zeros();
    b[(0, 2)] = -1.0 / le;
    b[(0, 8)] = 1.0 / le;
    b[(1, 1)] = -d2[0];
    b[(1, 3)] = d2[1];
    b[(1, 7)] = -d2[2];
    b[(1, 9)] = d2[3];
    b[(2, 0)] = d2[0];
    b[(2, 4)] = d2[1];
    b[(2, 6)] = d2[2];
    b[(2, 10)] = d2[3];
    b[(3, 5)] = -1.0 / le;
    b[(3, 11)] = 1.0 / le;
    b
}

/// Coordinates in a frame turned by `angle` about z: q of Eq. 2.13 / 2.16.
pub(crate) fn rotation_into(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// [q 0; 0 q] [I t; 0 I] with t built from the point (a_x, a_y) that carries the transverse
/// translations and the point (b_x, b_y) that carries the axial one (Eq. 2.13, 2.16).
fn offset_transform(transverse: [f64; 2], axial: [f64; 2], angle: f64) -> Matrix6<f64> {
    let t = Matrix3::new(
        0.0,
        0.0,
        -transverse[1],
        0.0,
        0.0,
        transverse[0],
        axial[1],
        -axial[0],
        0.0,
    );
    let q = rotation_into(angle);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&q);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(q * t));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&q);
    m
}

fn two_node(t6: &Matrix6<f64>) -> Matrix12 {
    let mut t = Matrix12::zeros();
    t.fixed_view_mut::<6, 6>(0, 0).copy_from(t6);
    t.fixed_view_mut::<6, 6>(6, 6).copy_from(t6);
    t
}

/// C_t of Eq. 2.15 (order: axial, bending x, bending y, torsion).
fn section_stiffness(s: &BeamSection) -> Matrix4<f64> {
    Matrix4::new(
        s.axial_stiffness,
        0.0,
        0.0,
        0.0,
        0.0,
        s.bending_stiffness_x,
        0.0,
        s.bend_twist_coupling_x,
        0.0,
        0.0,
        s.bending_stiffness_y,
        s.bend_twist_coupling_y,
        0.0,
        s.bend_twist_coupling_x,
        s.bend_twist_coupling_y,
        s.torsional_stiffness,
    )
}

/// Shear compliance int dz / GA of the element along x and y (0 for shear-rigid sections),
/// GA varying linearly between the end sections.
fn shear_compliance(length: f64, a: &BeamSection, b: &BeamSection) -> [f64; 2] {
    let mut out = [0.0; 2];
    for (i, c) in out.iter_mut().enumerate() {
        if a.shear_stiffness[i] > 0.0 && b.shear_stiffness[i] > 0.0 {
            *c = GAUSS4
                .iter()
                .map(|(xi, w)| w * length / a.lerp(b, *xi).shear_stiffness[i])
                .sum();
        }
    }
    out
}

/// Adds transverse shear flexibility to a 2-node element's stiffness `k` and damping `c`
/// (element frame) by the flexibility method. With node a clamped, the tip flexibility is
/// `F = F_b + diag(s_x, s_y, 0, 0, 0, 0)`, `F_b = K_bb^-1`, `s = int dz / GA`; the element
/// stiffness is rebuilt from `F^-1` and the rigid transfer from node a to node b,
/// `k = A^T F^-1 A`, `A = [-G, I]`, so rigid-body motions stay strain-free. Exact for a uniform
/// Timoshenko beam's end loads (the shear force is constant along an unloaded element).
///
/// Damping: a Kelvin-Voigt section (stress = C (strain + mu strain rate)) has, to first order in
/// mu, the damping `K (sum_c mu_c F_c) K` with `F_c` the flexibility of strain component `c`; the
/// bending, axial and torsion part of that sum is `F_b C_bb F_b` (from the Euler-Bernoulli
/// damping `c`), the shear part `mu_s s`. Both reduce to `(k, c)` when the compliances are zero.
fn shear_flexible(
    k: &Matrix12,
    c: &Matrix12,
    length: f64,
    compliance: [f64; 2],
    shear_mu: [f64; 2],
) -> (Matrix12, Matrix12) {
    if compliance == [0.0, 0.0] {
        return (*k, *c);
    }
    let kbb: Matrix6<f64> = k.fixed_view::<6, 6>(6, 6).into_owned();
    let cbb: Matrix6<f64> = c.fixed_view::<6, 6>(6, 6).into_owned();
    let Some(fb) = kbb.try_inverse() else {
        return (*k, *c);
    };
    let mut f = fb;
    let mut damped = fb * cbb * fb;
    for i in 0..2 {
        f[(i, i)] += compliance[i];
        damped[(i, i)] += shear_mu[i] * compliance[i];
    }
    let Some(kb) = f.try_inverse() else {
        return (*k, *c);
    };
    let kb = (kb + kb.transpose()) * 0.5;
    let cb = kb * damped * kb;
    let cb = (cb + cb.transpose()) * 0.5;
    // u_b = t + theta x (0, 0, L) for a rigid motion (t, theta) of node a
    let mut g = Matrix6::<f64>::identity();
    g[(0, 4)] = length;
    g[(1, 3)] = -length;
    let mut a = SMatrix::<f64, 6, 12>::zeros();
    a.fixed_view_mut::<6, 6>(0, 0).copy_from(&(-g));
    a.fixed_view_mut::<6, 6>(0, 6)
        .copy_from(&Matrix6::identity());
    (a.transpose() * kb * a, a.transpose() * cb * a)
}

/// Mass, stiffness and damping of one element in the member frame.
#[derive(Clone, Debug)]
pub struct ElementMatrices {
    pub mass: Matrix12,
    pub stiffness: Matrix12,
    pub damping: Matrix12,
}

/// Element matrices for end sections `a` (z = 0) and `b` (z = `length`), in the member frame:
/// the element frame is turned by the mean twist of the two ends (pre-twist, Eq. 2.21 remark).
pub fn element_matrices(
    length: f64,
    a: &BeamSection,
    b: &BeamSection,
    damping: &StiffnessDamping,
) -> ElementMatrices {
    let mean = a.lerp(b, 0.5);
    let t_te = two_node(&offset_transform(
        mean.shear_centre,
        mean.tension_centre,
        mean.principal_bending_angle,
    ));
    let t_ge = offset_transform(
        mean.mass_centre,
        mean.mass_centre,
        mean.principal_inertia_angle,
    );
    // Symmetric form of mu_d C_t (the two agree for the diagonal C_t of uncoupled sections).
    let mu = Matrix4::from_diagonal(&nalgebra::Vector4::from(damping.as_array()));

    let mut k_t = Matrix12::zeros();
    let mut c_t = Matrix12::zeros();
    let mut m = Matrix12::zeros();
    for (xi, w) in GAUSS4 {
        let s = a.lerp(b, xi);
        let c = section_stiffness(&s);
        let bm = strain_matrix(xi, length);
        let cd = (mu * c + c * mu) * 0.5;
        k_t += bm.transpose() * c * bm * (w * length);
        c_t += bm.transpose() * cd * bm * (w * length);
        let rho = Matrix6::from_diagonal(&nalgebra::Vector6::new(
            s.mass_per_length,
            s.mass_per_length,
            s.mass_per_length,
            s.inertia_x,
            s.inertia_y,
            s.inertia_polar,
        ));
        let tn = t_ge * shape_matrix(xi, length);
        m += tn.transpose() * rho * tn * (w * length);
    }
    let (k, c) = shear_flexible(
        &(t_te.transpose() * k_t * t_te),
        &(t_te.transpose() * c_t * t_te),
        length,
        shear_compliance(length, a, b),
        damping.shear,
    );
    // Pre-twist: element coordinates = q(twist) member coordinates, node by node.
    let l = {
        let q = rotation_into(mean.twist);
        let mut l = Matrix12::zeros();
        for blk in 0..4 {
            l.fixed_view_mut::<3, 3>(3 * blk, 3 * blk).copy_from(&q);
        }
        l
    };
    let sym = |x: Matrix12| (x + x.transpose()) * 0.5;
    ElementMatrices {
        mass: sym(l.transpose() * m * l),
        stiffness: sym(l.transpose() * k * l),
        damping: sym(l.transpose() * c * l),
    }
}

/// Consistent nodal loads int N^T f dz for a distributed load (force and moment per length, in
/// the member frame) varying linearly from `fa` at z = 0 to `fb` at z = `length` (Eq. 2.14).
/// N is unchanged by a turn about z (u, v and theta_x, theta_y share the same Hermite functions),
/// so no pre-twist transformation is needed.
pub fn consistent_loads(length: f64, fa: &[f64; 6], fb: &[f64; 6]) -> Vector12 {
    let mut out = Vector12::zeros();
    for (xi, w) in GAUSS4 {
        let f = nalgebra::Vector6::from_fn(|i, _| fa[i] + (fb[i] - fa[i]) * xi);
        out += shape_matrix(xi, length).transpose() * f * (w * length);
    }
    out
}

/// One mass point of an element: a Gauss point of the element's mass integral, carrying the
/// mass and the rotary inertia of its share of the element at the section's mass centre.
///
/// `motion_map` (6 x 12) gives the translation of the mass centre and the small rotation of the
/// section (member frame) from the element's nodal DoFs (member frame). The points are the
/// quadrature of the consistent mass matrix: `sum_g G_g^T diag(m_g I, J_g) G_g` equals
/// [`element_matrices`]`.mass`, so a multibody model that moves these points with the large
/// motion of a floating frame has exactly the finite-element mass in its linear limit and the
/// member's exact total mass, first and second moments (4-point Gauss is exact for the cubic
/// Hermite products with linearly varying section properties).
#[derive(Clone, Debug)]
pub struct ElementMassPoint {
    /// Mass (kg).
    pub mass: f64,
    /// Rotary inertia about the mass centre (kg m^2), member frame.
    pub inertia: Matrix3<f64>,
    /// Undeformed position of the mass centre relative to the element's first node (member
    /// frame, m).
    pub position: nalgebra::Vector3<f64>,
    /// (translation of the mass centre, rotation of the section) = `motion_map` x nodal DoFs.
    pub motion_map: Matrix6x12,
}

/// The four mass points of the element between sections `a` and `b` (see [`ElementMassPoint`]).
pub fn element_mass_points(length: f64, a: &BeamSection, b: &BeamSection) -> [ElementMassPoint; 4] {
    let mean = a.lerp(b, 0.5);
    let offset = offset_transform(mean.mass_centre, mean.mass_centre, 0.0);
    let to_member = rotation_into(mean.twist).transpose();
    let principal_to_member =
        (rotation_into(mean.principal_inertia_angle) * rotation_into(mean.twist)).transpose();
    let l = {
        let q = rotation_into(mean.twist);
        let mut l = Matrix12::zeros();
        for blk in 0..4 {
            l.fixed_view_mut::<3, 3>(3 * blk, 3 * blk).copy_from(&q);
        }
        l
    };
    let mut back = Matrix6::zeros();
    back.fixed_view_mut::<3, 3>(0, 0).copy_from(&to_member);
    back.fixed_view_mut::<3, 3>(3, 3).copy_from(&to_member);
    let centre = to_member * nalgebra::Vector3::new(mean.mass_centre[0], mean.mass_centre[1], 0.0);
    GAUSS4.map(|(xi, w)| {
        let s = a.lerp(b, xi);
        let weight = w * length;
        let principal = Matrix3::from_diagonal(&nalgebra::Vector3::new(
            s.inertia_x,
            s.inertia_y,
            s.inertia_polar,
        ));
        ElementMassPoint {
            mass: s.mass_per_length * weight,
            inertia: principal_to_member * principal * principal_to_member.transpose() * weight,
            position: centre + nalgebra::Vector3::new(0.0, 0.0, xi * length),
            motion_map: back * offset * shape_matrix(xi, length) * l,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A section with every offset, angle and coupling non-zero, so no term is trivially absent.
    fn skew_section(scale: f64) -> BeamSection {
        BeamSection {
            mass_per_length: 400.0 * scale,
            inertia_x: 30.0 * scale,
            inertia_y: 5.0 * scale,
            inertia_polar: 36.0 * scale,
            axial_stiffness: 4.0e9 * scale,
            bending_stiffness_x: 2.0e9 * scale,
            bending_stiffness_y: 6.0e8 * scale,
            torsional_stiffness: 3.0e8 * scale,
            bend_twist_coupling_x: 1.0e7,
            bend_twist_coupling_y: -2.0e7,
            tension_centre: [0.05, -0.02],
            shear_centre: [-0.03, 0.04],
            mass_centre: [0.12 * scale, -0.07],
            shear_stiffness: [5.0e8 * scale, 7.0e8],
            principal_bending_angle: 0.1,
            principal_inertia_angle: -0.2 * scale,
            twist: 0.3 * scale,
        }
    }

    #[test]
    fn mass_points_integrate_the_consistent_mass_matrix() {
        let (a, b) = (skew_section(1.0), skew_section(0.7));
        let le = 2.5;
        let m = element_matrices(le, &a, &b, &StiffnessDamping::default()).mass;
        let mut sum = Matrix12::zeros();
        for p in element_mass_points(le, &a, &b) {
            let mut d = Matrix6::zeros();
            d.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(Matrix3::identity() * p.mass));
            d.fixed_view_mut::<3, 3>(3, 3).copy_from(&p.inertia);
            sum += p.motion_map.transpose() * d * p.motion_map;
        }
        let err = (sum - m).abs().max() / m.abs().max();
        assert!(err < 1e-14, "relative difference {err:e}");
        // total mass and first moment: linear rho integrated exactly
        let pts = element_mass_points(le, &a, &b);
        let mass: f64 = pts.iter().map(|p| p.mass).sum();
        let exact = 0.5 * le * (a.mass_per_length + b.mass_per_length);
        assert!((mass / exact - 1.0).abs() < 1e-14);
        let first: f64 = pts.iter().map(|p| p.mass * p.position.z).sum();
        let exact_first = le * le * (a.mass_per_length / 6.0 + b.mass_per_length / 3.0);
        assert!((first / exact_first - 1.0).abs() < 1e-13);
    }

    #[test]
    fn shear_flexibility_keeps_rigid_modes_and_gives_the_timoshenko_tip_deflection() {
        let (a, b) = (skew_section(1.0), skew_section(0.7));
        let le = 2.5;
        let k = element_matrices(le, &a, &b, &StiffnessDamping::default()).stiffness;
        // rigid motions about node a: translation t and rotation theta
        for dof in 0..6 {
            let mut u = Vector12::zeros();
            let (t, th) = if dof < 3 {
                (nalgebra::Vector3::ith(dof, 1.0), nalgebra::Vector3::zeros())
            } else {
                (
                    nalgebra::Vector3::zeros(),
                    nalgebra::Vector3::ith(dof - 3, 1.0),
                )
            };
            let tb = t + th.cross(&nalgebra::Vector3::new(0.0, 0.0, le));
            for i in 0..3 {
                u[i] = t[i];
                u[3 + i] = th[i];
                u[6 + i] = tb[i];
                u[9 + i] = th[i];
            }
            let f = k * u;
            assert!(
                f.norm() < 1e-6 * k.norm(),
                "rigid mode {dof}: {:e}",
                f.norm() / k.norm()
            );
        }
        // no shear flexibility: the Euler-Bernoulli matrix itself
        let mut rigid = skew_section(1.0);
        rigid.shear_stiffness = [0.0; 2];
        let k0 = element_matrices(le, &rigid, &rigid, &StiffnessDamping::default()).stiffness;
        let c0 = k0 * 1e-3;
        let (k1, c1) = shear_flexible(&k0, &c0, le, [0.0, 0.0], [1e-3; 2]);
        assert_eq!((k0, c0), (k1, c1));
        // one damping coefficient for every strain component, shear included: c = mu k
        let mu = 2.0e-3;
        let all = StiffnessDamping {
            axial: mu,
            bending_x: mu,
            bending_y: mu,
            torsion: mu,
            shear: [mu; 2],
        };
        let (a0, b0) = (skew_section(1.0), skew_section(0.7));
        let em = element_matrices(le, &a0, &b0, &all);
        let err = (em.damping - em.stiffness * mu).abs().max() / (em.stiffness * mu).abs().max();
        assert!(err < 1e-9, "c - mu k: {err:e}");
        // a uniform centred section: tip deflection under a tip force P = P L^3/3EI + P L/GA
        let s = BeamSection {
            shear_stiffness: [3.0e7, 5.0e7],
            ..BeamSection::centred(100.0, 1.0, 1.0, 1e9, 2.0e7, 4.0e7, 1e7)
        };
        let k = element_matrices(le, &s, &s, &StiffnessDamping::default()).stiffness;
        let kbb: Matrix6<f64> = k.fixed_view::<6, 6>(6, 6).into_owned();
        let flex = kbb.try_inverse().unwrap();
        let ux = le.powi(3) / (3.0 * 4.0e7) + le / 3.0e7; // force along x bends about y
        let uy = le.powi(3) / (3.0 * 2.0e7) + le / 5.0e7;
        assert!(
            (flex[(0, 0)] / ux - 1.0).abs() < 1e-12,
            "{} vs {ux}",
            flex[(0, 0)]
        );
        assert!(
            (flex[(1, 1)] / uy - 1.0).abs() < 1e-12,
            "{} vs {uy}",
            flex[(1, 1)]
        );
    }
}
