//! Uniform cantilevers against closed forms: static tip deflections, natural frequencies in both
//! bending planes, torsion and axial, and their convergence with the element count.
//!
//! References: Euler-Bernoulli cantilever omega_k = (beta_k L)^2 sqrt(EI / (m L^4)) with
//! cos(bL) cosh(bL) = -1 (1.8751, 4.6941, 7.8548, 10.9955); fixed-free rod/shaft
//! omega_k = (2k - 1) pi / (2 L) sqrt(EA / m) or sqrt(GJ / i_z); tip deflections F L^3 / (3 EI),
//! T L / GJ, P L / EA.

use std::f64::consts::PI;

use fwt_struct::beam::{BeamMember, BeamSection, Supports};

const LENGTH: f64 = 12.0;
const MASS: f64 = 25.0; // kg/m
const EI_X: f64 = 3.0e6; // bending about x: deflection along y
const EI_Y: f64 = 8.0e6; // bending about y: deflection along x
const EA: f64 = 4.0e8;
const GJ: f64 = 1.5e6;
const I_POLAR: f64 = 2.0; // kg m

fn section() -> BeamSection {
    // No bending rotary inertia: pure Euler-Bernoulli, as the closed form.
    BeamSection {
        inertia_polar: I_POLAR,
        ..BeamSection::centred(MASS, 0.0, 0.0, EA, EI_X, EI_Y, GJ)
    }
}

/// Roots of cos(x) cosh(x) = -1 by bisection, independent of the beam code.
fn cantilever_roots(count: usize) -> Vec<f64> {
    let f = |x: f64| x.cos() * x.cosh() + 1.0;
    (0..count)
        .map(|k| {
            let (mut a, mut b) = ((k as f64 + 0.5) * PI - 1.0, (k as f64 + 0.5) * PI + 1.0);
            if k == 0 {
                a = 1.0;
                b = 2.5;
            }
            for _ in 0..200 {
                let c = 0.5 * (a + b);
                if f(a) * f(c) <= 0.0 { b = c } else { a = c }
            }
            0.5 * (a + b)
        })
        .collect()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Family {
    BendingX, // deflection along x (EI_Y)
    BendingY, // deflection along y (EI_X)
    Axial,
    Torsion,
}

/// Frequencies per family, classifying each FE mode by where its kinetic energy sits
/// (translations u, v, w, and theta_z weighted by the polar radius of gyration).
fn family_frequencies(member: &BeamMember, count: usize) -> Vec<(Family, f64)> {
    let modes = member.modes(Supports::CANTILEVER, count).unwrap();
    let r2 = I_POLAR / MASS;
    (0..modes.frequencies_hz.len())
        .map(|c| {
            let mut e = [0.0; 4];
            for node in 0..member.n_nodes() {
                let s = |k: usize| modes.shapes[(6 * node + k, c)];
                e[0] += s(0).powi(2);
                e[1] += s(1).powi(2);
                e[2] += s(2).powi(2);
                e[3] += s(5).powi(2) * r2;
            }
            let k = (0..4).max_by(|&a, &b| e[a].total_cmp(&e[b])).unwrap();
            let fam = [
                Family::BendingX,
                Family::BendingY,
                Family::Axial,
                Family::Torsion,
            ][k];
            (fam, modes.frequencies_hz[c])
        })
        .collect()
}

fn of(list: &[(Family, f64)], fam: Family) -> Vec<f64> {
    list.iter()
        .filter(|(f, _)| *f == fam)
        .map(|(_, v)| *v)
        .collect()
}

fn analytic(fam: Family, count: usize) -> Vec<f64> {
    let rod = |stiff: f64, inertia: f64| {
        (1..=count)
            .map(|k| {
                (2 * k - 1) as f64 * PI / (2.0 * LENGTH) * (stiff / inertia).sqrt() / (2.0 * PI)
            })
            .collect::<Vec<_>>()
    };
    let bend = |ei: f64| {
        cantilever_roots(count)
            .iter()
            .map(|b| b * b * (ei / (MASS * LENGTH.powi(4))).sqrt() / (2.0 * PI))
            .collect::<Vec<_>>()
    };
    match fam {
        Family::BendingX => bend(EI_Y),
        Family::BendingY => bend(EI_X),
        Family::Axial => rod(EA, MASS),
        Family::Torsion => rod(GJ, I_POLAR),
    }
}

#[test]
fn cantilever_roots_are_the_textbook_ones() {
    let r = cantilever_roots(4);
    for (got, want) in r
        .iter()
        .zip([1.875_104_07, 4.694_091_13, 7.854_757_44, 10.995_540_7])
    {
        assert!((got - want).abs() < 1e-7, "{got} vs {want}");
    }
}

#[test]
fn static_tip_deflections_match_closed_forms() {
    // Hermite elements are nodally exact for tip loads: 4 elements suffice.
    let member = BeamMember::uniform(LENGTH, section(), 4).unwrap();
    let tip = 6 * (member.n_nodes() - 1);
    let cases = [
        (0, 1.0e3, 0, 1.0e3 * LENGTH.powi(3) / (3.0 * EI_Y)), // Fx -> u
        (1, 1.0e3, 1, 1.0e3 * LENGTH.powi(3) / (3.0 * EI_X)), // Fy -> v
        (2, 1.0e5, 2, 1.0e5 * LENGTH / EA),                   // Fz -> w
        (5, 2.0e3, 5, 2.0e3 * LENGTH / GJ),                   // Mz -> theta_z
        (0, 1.0e3, 4, 1.0e3 * LENGTH.powi(2) / (2.0 * EI_Y)), // Fx -> theta_y = u'
        (1, 1.0e3, 3, -1.0e3 * LENGTH.powi(2) / (2.0 * EI_X)), // Fy -> theta_x = -v'
    ];
    for (load_dof, value, out_dof, want) in cases {
        let mut f = vec![0.0; member.n_dofs()];
        f[tip + load_dof] = value;
        let u = member.static_deflection(Supports::CANTILEVER, &f).unwrap();
        let got = u[tip + out_dof];
        let rel = (got - want).abs() / want.abs();
        println!("load dof {load_dof} -> dof {out_dof}: {got:.6e} vs {want:.6e} (rel {rel:.1e})");
        // Measured ~1e-13 (round-off); target exact.
        assert!(rel < 1e-9, "load {load_dof} -> {out_dof}: {got} vs {want}");
    }
}

#[test]
fn natural_frequencies_within_0p1_percent() {
    let member = BeamMember::uniform(LENGTH, section(), 100).unwrap();
    let list = family_frequencies(&member, 40);
    for (fam, count) in [
        (Family::BendingX, 4),
        (Family::BendingY, 4),
        (Family::Torsion, 3),
        (Family::Axial, 3),
    ] {
        let fe = of(&list, fam);
        let exact = analytic(fam, count);
        assert!(fe.len() >= count, "{fam:?}: only {} modes found", fe.len());
        for k in 0..count {
            let err = (fe[k] - exact[k]) / exact[k];
            println!(
                "{fam:?} mode {}: FE {:.6} Hz, exact {:.6} Hz, error {err:+.2e}",
                k + 1,
                fe[k],
                exact[k]
            );
            // Target 1e-3 (0.1 %). Measured with 100 elements: bending <= 1.2e-7 (round-off
            // level), torsion/axial mode 3 +2.6e-4 (linear elements, h^2).
            let tol = match fam {
                Family::BendingX | Family::BendingY => 1e-6,
                Family::Torsion | Family::Axial => 1e-3,
            };
            assert!(err.abs() < tol, "{fam:?} mode {}: error {err}", k + 1);
            // Consistent mass and conforming elements bound the exact frequency from above, up
            // to the round-off of the eigen solve (measured down to -6e-9 on converged modes).
            assert!(
                err > -1e-7,
                "{fam:?} mode {}: below the exact value ({err})",
                k + 1
            );
        }
    }
}

#[test]
fn convergence_with_element_count() {
    let counts = [2usize, 4, 8, 16, 32];
    println!("elements | bend-x f1 f2 | bend-y f1 | torsion f1 f2 | axial f1   (relative errors)");
    let mut rows = Vec::new();
    for &n in &counts {
        let member = BeamMember::uniform(LENGTH, section(), n).unwrap();
        let list = family_frequencies(&member, 6 * n);
        let err = |fam: Family, k: usize| {
            let fe = of(&list, fam);
            let ex = analytic(fam, k + 1);
            (fe[k] - ex[k]) / ex[k]
        };
        let row = [
            err(Family::BendingX, 0),
            err(Family::BendingX, 1),
            err(Family::BendingY, 0),
            err(Family::Torsion, 0),
            err(Family::Torsion, 1),
            err(Family::Axial, 0),
        ];
        println!(
            "{n:>8} | {:.2e} {:.2e} | {:.2e} | {:.2e} {:.2e} | {:.2e}",
            row[0], row[1], row[2], row[3], row[4], row[5]
        );
        rows.push(row);
    }
    // Observed orders between successive refinements: Hermite bending h^4 (in frequency),
    // linear torsion/axial h^2.
    for w in rows.windows(2).zip(counts.windows(2)).skip(1) {
        let (a, b, n) = (&w.0[0], &w.0[1], w.1);
        let order = |i: usize| (a[i] / b[i]).ln() / ((n[1] as f64) / (n[0] as f64)).ln();
        println!(
            "order {}->{}: bend-x f2 {:.2}, torsion f1 {:.2}, axial f1 {:.2}",
            n[0],
            n[1],
            order(1),
            order(3),
            order(5)
        );
        if n[1] <= 16 {
            // Beyond 16 elements the bending error reaches round-off (1e-10), so only the
            // coarse steps measure the order; measured 3.9-4.0.
            assert!((order(1) - 4.0).abs() < 0.3, "bending order {}", order(1));
        }
        // Measured 2.00.
        assert!((order(3) - 2.0).abs() < 0.1, "torsion order {}", order(3));
        assert!((order(5) - 2.0).abs() < 0.1, "axial order {}", order(5));
    }
}

#[test]
fn stiffness_proportional_damping_gives_mu_omega_over_two() {
    // Eq. 2.20 with a different coefficient per strain component: in an uncoupled uniform beam
    // each mode strains one component only, so its damping ratio is mu_k omega / 2 exactly.
    use fwt_struct::beam::StiffnessDamping;
    let mu = StiffnessDamping {
        axial: 1.0e-4,
        bending_x: 2.0e-3,
        bending_y: 3.0e-3,
        torsion: 5.0e-4,
        shear: [0.0; 2],
    };
    let member = BeamMember::uniform(LENGTH, section(), 20)
        .unwrap()
        .with_damping(mu);
    let modes = member.modes(Supports::CANTILEVER, 12).unwrap();
    let c = member.assemble().damping;
    let kinds = family_frequencies(&member, 12);
    for (k, (fam, f)) in kinds.iter().enumerate() {
        let omega = 2.0 * PI * f;
        let n = member.n_dofs();
        let modal_c: f64 = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| modes.shapes[(i, k)] * c[(i, j)] * modes.shapes[(j, k)])
                    .sum::<f64>()
            })
            .sum();
        let zeta = modal_c / (2.0 * omega);
        let coefficient = match fam {
            Family::BendingX => mu.bending_y, // deflection along x bends about y
            Family::BendingY => mu.bending_x,
            Family::Axial => mu.axial,
            Family::Torsion => mu.torsion,
        };
        let want = coefficient * omega / 2.0;
        println!("{fam:?} {f:.3} Hz: zeta {zeta:.6e}, mu omega / 2 = {want:.6e}");
        // Measured relative difference <= 1e-12.
        assert!(
            (zeta / want - 1.0).abs() < 1e-9,
            "{fam:?}: {zeta} vs {want}"
        );
    }
}
