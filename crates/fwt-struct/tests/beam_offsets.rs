//! Section offsets and angles (thesis Eq. 2.13, 2.16) against closed forms:
//! - shear-centre offset: a tip force through the reference axis twists the beam by
//!   F e L / GJ, through the shear centre not at all;
//! - tension-centre offset: an axial tip force bends the beam by the moment P e;
//! - principal-axis angle and pre-twist: tip compliance of a rotated (and of a linearly
//!   pre-twisted) section, the latter by the unit-load integral;
//! - mass-centre offset: coupled bending-torsion natural frequencies from the exact
//!   characteristic determinant of the coupled equations (Banerjee-type dynamic stiffness);
//! - offsets are given in the twisted element frame; the rigid-body mass matrix of an offset,
//!   rotated, twisted section equals the closed-form one.

use std::f64::consts::PI;

use fwt_struct::beam::{BeamMember, BeamSection, BeamStation, Supports};
use nalgebra::{DMatrix, Matrix2, Vector2};

const L: f64 = 8.0;
const L_DYN: f64 = 10.0;
const EI_X: f64 = 2.0e6;
const EI_Y: f64 = 5.0e6;
const EA: f64 = 3.0e8;
const GJ: f64 = 1.2e6;

fn base() -> BeamSection {
    BeamSection {
        inertia_polar: 1.0,
        ..BeamSection::centred(30.0, 0.0, 0.0, EA, EI_X, EI_Y, GJ)
    }
}

fn tip_response(section: BeamSection, tip_load: [f64; 6]) -> [f64; 6] {
    let member = BeamMember::uniform(L, section, 8).unwrap();
    let tip = 6 * (member.n_nodes() - 1);
    let mut f = vec![0.0; member.n_dofs()];
    f[tip..tip + 6].copy_from_slice(&tip_load);
    let u = member.static_deflection(Supports::CANTILEVER, &f).unwrap();
    std::array::from_fn(|k| u[tip + k])
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    let scale = want.abs().max(1e-300);
    println!("{what}: {got:.9e} vs {want:.9e}");
    assert!((got - want).abs() <= tol * scale, "{what}: {got} vs {want}");
}

#[test]
fn shear_centre_offset_couples_bending_and_torsion() {
    let (xs, ys, f) = (0.35, -0.2, 4.0e3);
    let section = BeamSection {
        shear_centre: [xs, ys],
        ..base()
    };
    // Force along y at the reference axis: torque -xs F about the shear centre.
    let u = tip_response(section, [0.0, f, 0.0, 0.0, 0.0, 0.0]);
    let twist = -xs * f * L / GJ;
    close(u[5], twist, 1e-10, "twist, Fy through the reference axis");
    // The reference point moves with the shear centre minus the twist lever arm.
    close(
        u[1],
        f * L.powi(3) / (3.0 * EI_X) + xs * xs * f * L / GJ,
        1e-10,
        "v tip, Fy through the reference axis",
    );
    // Force along x: torque +ys F.
    let u = tip_response(section, [f, 0.0, 0.0, 0.0, 0.0, 0.0]);
    close(
        u[5],
        ys * f * L / GJ,
        1e-10,
        "twist, Fx through the reference axis",
    );
    // The same force through the shear centre (force plus its moment xs F about the reference
    // axis): no twist, plain bending.
    let u = tip_response(section, [0.0, f, 0.0, 0.0, 0.0, xs * f]);
    assert!(
        u[5].abs() < 1e-12 * (xs * f * L / GJ).abs(),
        "twist {}",
        u[5]
    );
    close(
        u[1],
        f * L.powi(3) / (3.0 * EI_X),
        1e-10,
        "v tip, Fy through the shear centre",
    );
    // Without the offset the same load does not twist: the test sees the offset.
    let u = tip_response(base(), [0.0, f, 0.0, 0.0, 0.0, 0.0]);
    assert!(u[5].abs() < 1e-15, "centred section twisted by {}", u[5]);
}

#[test]
fn tension_centre_offset_bends_under_axial_load() {
    let (xt, yt, p) = (0.1, 0.25, 2.0e5);
    let section = BeamSection {
        tension_centre: [xt, yt],
        ..base()
    };
    let u = tip_response(section, [0.0, 0.0, p, 0.0, 0.0, 0.0]);
    // Moment of P about the tension centre: (-yt P, xt P, 0).
    close(u[3], -yt * p * L / EI_X, 1e-10, "theta_x tip");
    close(u[4], xt * p * L / EI_Y, 1e-10, "theta_y tip");
    close(u[1], yt * p * L * L / (2.0 * EI_X), 1e-10, "v tip");
    close(u[0], xt * p * L * L / (2.0 * EI_Y), 1e-10, "u tip");
    close(
        u[2],
        p * L / EA + yt * yt * p * L / EI_X + xt * xt * p * L / EI_Y,
        1e-10,
        "w tip",
    );
}

/// Tip compliance (2 x 2, force (Fx, Fy) -> (u, v)) of a cantilever with principal bending
/// axes at `angle(z)`, by the unit-load integral int (L - z)^2 R C^-1 R^T dz (trapezoid).
fn compliance_by_integral(angle: impl Fn(f64) -> f64) -> Matrix2<f64> {
    let n = 20_000;
    let mut c = Matrix2::zeros();
    for k in 0..=n {
        let z = L * k as f64 / n as f64;
        let w = if k == 0 || k == n { 0.5 } else { 1.0 } * L / n as f64;
        let (s, co) = angle(z).sin_cos();
        let e1 = Vector2::new(co, s); // principal x axis
        let e2 = Vector2::new(-s, co);
        // Deflection along e1 is resisted by bending about e2 (EI_Y), along e2 by EI_X.
        let local = e1 * e1.transpose() / EI_Y + e2 * e2.transpose() / EI_X;
        c += local * (L - z).powi(2) * w;
    }
    c
}

fn fe_compliance(member: &BeamMember) -> Matrix2<f64> {
    let tip = 6 * (member.n_nodes() - 1);
    let mut c = Matrix2::zeros();
    for j in 0..2 {
        let mut f = vec![0.0; member.n_dofs()];
        f[tip + j] = 1.0;
        let u = member.static_deflection(Supports::CANTILEVER, &f).unwrap();
        c[(0, j)] = u[tip];
        c[(1, j)] = u[tip + 1];
    }
    c
}

#[test]
fn principal_angle_and_twist_rotate_the_bending_stiffness() {
    let angle = 0.5;
    let want = compliance_by_integral(|_| angle);
    for (label, section) in [
        (
            "principal_bending_angle",
            BeamSection {
                principal_bending_angle: angle,
                ..base()
            },
        ),
        (
            "twist",
            BeamSection {
                twist: angle,
                ..base()
            },
        ),
        (
            "twist + principal angle",
            BeamSection {
                twist: 0.2,
                principal_bending_angle: angle - 0.2,
                ..base()
            },
        ),
    ] {
        let got = fe_compliance(&BeamMember::uniform(L, section, 4).unwrap());
        let err = (got - want).norm() / want.norm();
        println!("{label}: compliance error {err:.2e}");
        // Measured 1.25e-9 (the trapezoid of the reference; the FE is exact for a tip load);
        // off-diagonal terms exist only if the rotation is applied.
        assert!(err < 5e-9, "{label}: {got} vs {want}");
        assert!(want[(0, 1)].abs() > 0.1 * want[(0, 0)].abs());
    }
}

#[test]
fn linear_pretwist_converges_to_the_unit_load_integral() {
    // 90 degrees of pre-twist from root to tip (OpenFAST sign: twist = -StrcTwst).
    let twist = |z: f64| -0.5 * PI * z / L;
    let want = compliance_by_integral(twist);
    let stations = [
        BeamStation {
            z: 0.0,
            section: BeamSection {
                twist: twist(0.0),
                ..base()
            },
        },
        BeamStation {
            z: L,
            section: BeamSection {
                twist: twist(L),
                ..base()
            },
        },
    ];
    println!("elements | relative compliance error");
    let mut last = f64::NAN;
    for n in [5, 10, 20, 40, 80] {
        let got = fe_compliance(&BeamMember::from_stations(&stations, n).unwrap());
        let err = (got - want).norm() / want.norm();
        println!("{n:>8} | {err:.3e}");
        if n >= 10 {
            // Element-wise constant twist: second order. Measured ratio 4.0 per halving.
            let ratio = last / err;
            assert!((ratio - 4.0).abs() < 0.3, "ratio {ratio}");
        }
        last = err;
    }
    // Measured 80 elements: 3.8e-5.
    assert!(last < 2e-4, "error {last}");
}

/// Natural frequencies (Hz) of the coupled bending (v) - torsion cantilever with the mass
/// centre at x_g = e from the elastic axis, from
///   EI v'''' + m (v'' + e theta)_tt = 0,  GJ theta'' = m e v_tt + (i_g + m e^2) theta_tt,
/// clamped at 0 (v = v' = theta = 0), free at L (v'' = v''' = theta' = 0). With
/// v, theta ~ exp(k z) the cubic in s = k^2 is
///   EI GJ s^3 + EI w^2 I_a s^2 - w^2 m GJ s - w^4 m i_g = 0,  I_a = i_g + m e^2,
/// and theta = r v with r = (EI s^2 - w^2 m) / (w^2 m e). Roots of the 6 x 6 boundary
/// determinant are bracketed on a frequency grid and bisected.
fn coupled_frequencies(m: f64, ei: f64, gj: f64, i_g: f64, e: f64, count: usize) -> Vec<f64> {
    let i_a = i_g + m * e * e;
    let det = |w: f64| -> f64 {
        let w2 = w * w;
        let poly = [-w2 * w2 * m * i_g, -w2 * m * gj, ei * w2 * i_a, ei * gj];
        let roots = real_cubic_roots(poly);
        // Basis: for s > 0 cosh(az), sinh(az); for s < 0 cos(bz), sin(bz). Each row gives
        // the derivative orders 0..3 of v at a point.
        let mut cols: Vec<([f64; 4], [f64; 4], f64)> = Vec::new(); // (derivs at 0, at L, r)
        for s in roots {
            let r = (ei * s * s - w2 * m) / (w2 * m * e);
            if s > 0.0 {
                let a = s.sqrt();
                let (ch, sh) = ((a * L_DYN).cosh(), (a * L_DYN).sinh());
                cols.push((
                    [1.0, 0.0, a * a, 0.0],
                    [ch, a * sh, a * a * ch, a.powi(3) * sh],
                    r,
                ));
                cols.push((
                    [0.0, a, 0.0, a.powi(3)],
                    [sh, a * ch, a * a * sh, a.powi(3) * ch],
                    r,
                ));
            } else {
                let b = (-s).sqrt();
                let (c, sn) = ((b * L_DYN).cos(), (b * L_DYN).sin());
                cols.push((
                    [1.0, 0.0, -b * b, 0.0],
                    [c, -b * sn, -b * b * c, b.powi(3) * sn],
                    r,
                ));
                cols.push((
                    [0.0, b, 0.0, -b.powi(3)],
                    [sn, b * c, -b * b * sn, -b.powi(3) * c],
                    r,
                ));
            }
        }
        let mut a = DMatrix::<f64>::zeros(6, 6);
        for (j, (d0, dl, r)) in cols.iter().enumerate() {
            // Normalise each column by its largest entry to keep the determinant finite.
            let col = [d0[0], d0[1], r * d0[0], dl[2], dl[3], r * dl[1]];
            let scale = col.iter().fold(0.0f64, |x, y| x.max(y.abs()));
            for i in 0..6 {
                a[(i, j)] = col[i] / scale;
            }
        }
        a.determinant()
    };
    let mut out = Vec::new();
    let (mut w0, dw) = (0.05, 0.01);
    let mut d0 = det(w0);
    while out.len() < count {
        let w1 = w0 + dw;
        let d1 = det(w1);
        if d0 * d1 < 0.0 {
            let (mut a, mut b, mut fa) = (w0, w1, d0);
            for _ in 0..100 {
                let c = 0.5 * (a + b);
                let fc = det(c);
                if fa * fc <= 0.0 {
                    b = c;
                } else {
                    a = c;
                    fa = fc;
                }
            }
            out.push(0.5 * (a + b) / (2.0 * PI));
        }
        w0 = w1;
        d0 = d1;
    }
    out
}

/// Real roots of p0 + p1 s + p2 s^2 + p3 s^3 (all three must be real here).
fn real_cubic_roots(p: [f64; 4]) -> [f64; 3] {
    let (a, b, c) = (p[2] / p[3], p[1] / p[3], p[0] / p[3]);
    let q = (a * a - 3.0 * b) / 9.0;
    let r = (2.0 * a.powi(3) - 9.0 * a * b + 27.0 * c) / 54.0;
    assert!(
        r * r < q.powi(3),
        "complex roots: the basis assumes three real roots"
    );
    let theta = (r / q.powi(3).sqrt()).acos();
    let sq = -2.0 * q.sqrt();
    [
        sq * (theta / 3.0).cos() - a / 3.0,
        sq * ((theta + 2.0 * PI) / 3.0).cos() - a / 3.0,
        sq * ((theta - 2.0 * PI) / 3.0).cos() - a / 3.0,
    ]
}

#[test]
fn mass_centre_offset_couples_bending_and_torsion_modes() {
    let (m, ei, i_g, e) = (20.0, 1.0e6, 5.0, 0.4);
    let gj = 8.2e4; // torsion close to the bending modes: strong coupling
    let exact = coupled_frequencies(m, ei, gj, i_g, e, 4);
    // Without the offset: Euler-Bernoulli bending (beta L = 1.8751, 4.6941, 7.8548) and
    // Saint-Venant torsion, (2k - 1) pi / 2L sqrt(GJ / i_g), merged.
    let mut uncoupled: Vec<f64> = [1.875_104_07, 4.694_091_13, 7.854_757_44]
        .iter()
        .map(|b: &f64| b * b * (ei / (m * 10.0f64.powi(4))).sqrt() / (2.0 * PI))
        .chain((1..=3).map(|k| (2 * k - 1) as f64 * PI / 20.0 * (gj / i_g).sqrt() / (2.0 * PI)))
        .collect();
    uncoupled.sort_by(f64::total_cmp);
    let section = BeamSection {
        mass_centre: [e, 0.0],
        inertia_polar: i_g,
        ..BeamSection::centred(m, 0.0, 0.0, 1.0e9, ei, 4.0 * ei, gj)
    };
    let member = BeamMember::uniform(L_DYN, section, 160).unwrap();
    let modes = member.modes(Supports::CANTILEVER, 30).unwrap();
    // Keep the modes of the v-theta_z subsystem (the other plane and axial are decoupled).
    let fe: Vec<f64> = (0..modes.frequencies_hz.len())
        .filter(|&c| {
            let (mut vt, mut rest) = (0.0, 0.0);
            for node in 0..member.n_nodes() {
                let s = |k: usize| modes.shapes[(6 * node + k, c)];
                vt += s(1).powi(2) + s(5).powi(2) * i_g / m;
                rest += s(0).powi(2) + s(2).powi(2);
            }
            vt > rest
        })
        .map(|c| modes.frequencies_hz[c])
        .collect();
    println!("mode | FE (Hz) | exact coupled (Hz) | rel. error | uncoupled (Hz)");
    for k in 0..4 {
        let err = (fe[k] - exact[k]) / exact[k];
        println!(
            "{} | {:.6} | {:.6} | {err:+.2e} | {:.6}",
            k + 1,
            fe[k],
            exact[k],
            uncoupled[k]
        );
        // Measured 160 elements: <= 4.9e-5 (mode 4; the torsion part is linear, h^2).
        assert!(
            err.abs() < 2e-4,
            "mode {}: {} vs {}",
            k + 1,
            fe[k],
            exact[k]
        );
    }
    // The offset matters: at least one frequency moves by more than 2 %.
    let shift = (0..4)
        .map(|k| ((exact[k] - uncoupled[k]) / uncoupled[k]).abs())
        .fold(0.0, f64::max);
    assert!(shift > 0.02, "coupling shift only {shift}");
}

#[test]
fn offsets_are_given_in_the_twisted_element_frame() {
    // Shear centre at x_s in the element frame, element frame twisted by beta: the shear centre
    // sits at x_s (cos beta, sin beta) in the member frame, so a force F along member y at the
    // reference axis twists the beam by -x_s cos(beta) F L / GJ, a force along x by
    // +x_s sin(beta) F L / GJ.
    let (xs, beta, f) = (0.35, 0.6, 4.0e3);
    let section = BeamSection {
        shear_centre: [xs, 0.0],
        twist: beta,
        ..base()
    };
    let u = tip_response(section, [0.0, f, 0.0, 0.0, 0.0, 0.0]);
    close(
        u[5],
        -xs * beta.cos() * f * L / GJ,
        1e-10,
        "twist, Fy, twisted frame",
    );
    let u = tip_response(section, [f, 0.0, 0.0, 0.0, 0.0, 0.0]);
    close(
        u[5],
        xs * beta.sin() * f * L / GJ,
        1e-10,
        "twist, Fx, twisted frame",
    );
}

#[test]
fn rigid_body_mass_of_an_offset_twisted_section() {
    // A free member moved rigidly (translation t, rotation theta about the root node) must
    // carry the rigid-body mass matrix of its mass distribution: m = rho L, first moment
    // m c with c = (R(beta) (x_g, y_g), L / 2), inertia about the root
    // int [Q diag(i_x, i_y, i_z) Q^T + rho (|r|^2 I - r r^T)] dz, Q the turn by beta + alpha_g.
    use nalgebra::{Matrix3, Vector3};
    let (rho, ix, iy, iz) = (30.0, 4.0, 1.5, 5.5);
    let (xg, yg, alpha_g, beta) = (0.3, -0.2, 0.4, 0.3);
    let section = BeamSection {
        mass_centre: [xg, yg],
        principal_inertia_angle: alpha_g,
        twist: beta,
        inertia_polar: iz,
        ..BeamSection::centred(rho, ix, iy, EA, EI_X, EI_Y, GJ)
    };
    let member = BeamMember::uniform(L, section, 6).unwrap();
    let mass = member.assemble().mass;
    // Rigid-body modes: node at z moves t + theta x (0, 0, z) and turns by theta.
    let n = member.n_dofs();
    let mut r = DMatrix::<f64>::zeros(n, 6);
    for (node, &z) in member.node_z().iter().enumerate() {
        let o = 6 * node;
        for i in 0..6 {
            r[(o + i, i)] = 1.0;
        }
        // theta x (0, 0, z) = (theta_y z, -theta_x z, 0)
        r[(o, 4)] += z;
        r[(o + 1, 3)] -= z;
    }
    let m = DMatrix::from_fn(n, n, |i, j| mass[(i, j)]);
    let got = r.transpose() * m * r;

    let total = rho * L;
    let (cb, sb) = (beta.cos(), beta.sin());
    let cxy = Vector3::new(cb * xg - sb * yg, sb * xg + cb * yg, 0.0);
    let c = cxy + Vector3::new(0.0, 0.0, L / 2.0);
    let (ca, sa) = ((beta + alpha_g).cos(), (beta + alpha_g).sin());
    let q = Matrix3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0);
    let own = q * Matrix3::from_diagonal(&Vector3::new(ix, iy, iz)) * q.transpose() * L;
    // rho int (|r|^2 I - r r^T) dz with r = cxy + z e_z, z from 0 to L.
    let (z1, z2) = (L * L / 2.0, L.powi(3) / 3.0);
    let rr = cxy * cxy.transpose() * L
        + (cxy * Vector3::z().transpose() + Vector3::z() * cxy.transpose()) * z1
        + Vector3::z() * Vector3::z().transpose() * z2;
    let r2 = cxy.norm_squared() * L + z2;
    let parallel = (Matrix3::identity() * r2 - rr) * rho;
    let s = c.cross_matrix();
    let mut want = DMatrix::<f64>::zeros(6, 6);
    for i in 0..3 {
        want[(i, i)] = total;
        for j in 0..3 {
            want[(i, 3 + j)] = -total * s[(i, j)];
            want[(3 + i, j)] = total * s[(i, j)];
            want[(3 + i, 3 + j)] = own[(i, j)] + parallel[(i, j)];
        }
    }
    let err = (&got - &want).abs().max() / want.abs().max();
    println!("rigid-body mass matrix, relative error {err:.2e}");
    // Quadrature exact for these polynomials: measured ~1e-15.
    assert!(err < 1e-12, "{err}");
}
