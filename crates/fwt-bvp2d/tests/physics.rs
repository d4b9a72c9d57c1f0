//! Physics checks of both methods: reciprocity, energy, Haskind, long-wave limit,
//! symmetry, convergence and the BEM-vs-analytical agreement.

#![allow(clippy::needless_range_loop, clippy::useless_vec)]
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::coefficients::HydroCoefficients;
use fwt_bvp2d::geometry::{Pose, Section, WettedSurface};

const RHO: f64 = 1025.0;
const G: f64 = 9.81;
const DEPTH: f64 = 150.0;

fn barge() -> Section {
    // ITI-barge mid section: 40 m x 10 m, 4 m draft, reference point = CG 0.281768 m below SWL.
    Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap()
}

fn upright() -> WettedSurface {
    barge().wetted(&Pose::default(), DEPTH).unwrap()
}

fn tilted() -> WettedSurface {
    barge()
        .wetted(&Pose::from_degrees(0.0, -2.0, 10.0), DEPTH)
        .unwrap()
}

fn triangle() -> WettedSurface {
    Section::rectangle(40.0, 40.0, -20.0, [0.0, 0.0])
        .unwrap()
        .wetted(&Pose::from_degrees(0.0, 0.0, 45.0), DEPTH)
        .unwrap()
}

fn bem(ds: f64) -> BemSettings {
    BemSettings {
        body_element: ds,
        corner_element: 0.1 * ds,
        free_surface_element: (2.0 * ds).min(0.5),
        far_field_element: 4.0,
        growth: 1.15,
        truncation_distance: 30.0,
        modes: 40,
        rho: RHO,
        g: G,
    }
}

fn steps(steps: Vec<usize>, modes: usize) -> StepSettings {
    StepSettings {
        steps,
        default_steps: 10,
        modes,
        rho: RHO,
        g: G,
    }
}

fn scale(c: &HydroCoefficients, i: usize, j: usize) -> (f64, f64) {
    (
        (c.added_mass[i][i] * c.added_mass[j][j]).abs().sqrt(),
        (c.damping[i][i] * c.damping[j][j]).abs().sqrt(),
    )
}

fn both(surface: &WettedSurface, omega: f64, ds: f64, st: StepSettings) -> [HydroCoefficients; 2] {
    let b = BemSolver::new(surface, &bem(ds))
        .unwrap()
        .solve(omega)
        .unwrap()
        .coefficients()
        .clone();
    let a = StepSolver::new(surface, &st)
        .unwrap()
        .solve(omega)
        .unwrap()
        .coefficients()
        .clone();
    [b, a]
}

#[test]
fn reciprocity_added_mass_and_damping_are_symmetric() {
    for omega in [0.4, 1.2] {
        for (name, c) in ["bem", "analytical"].iter().zip(both(
            &tilted(),
            omega,
            0.25,
            steps(vec![4, 20, 1], 100),
        )) {
            for (i, j) in [(0, 1), (0, 2), (1, 2)] {
                let (sa, sb) = scale(&c, i, j);
                let da = (c.added_mass[i][j] - c.added_mass[j][i]).abs() / sa;
                let db = (c.damping[i][j] - c.damping[j][i]).abs() / sb;
                assert!(
                    da < 1e-2 && db < 1e-2,
                    "{name} omega {omega} ({i},{j}): asym {da:.2e} {db:.2e}"
                );
            }
        }
    }
}

#[test]
fn far_field_energy_damping_equals_pressure_damping() {
    for omega in [0.3, 1.0, 1.8] {
        for (name, c) in ["bem", "analytical"].iter().zip(both(
            &tilted(),
            omega,
            0.25,
            steps(vec![4, 20, 1], 100),
        )) {
            let e = c.damping_from_far_field(RHO);
            for i in 0..3 {
                let rel = (e[i][i] - c.damping[i][i]).abs() / c.damping[i][i];
                assert!(
                    rel < 0.01,
                    "{name} omega {omega} mu{i}{i}: energy {:.5e} pressure {:.5e}",
                    e[i][i],
                    c.damping[i][i]
                );
            }
        }
    }
}

#[test]
fn haskind_excitation_equals_diffraction_excitation() {
    let check = |name: &str, omega: f64, c: &HydroCoefficients| {
        let peak = c.excitation.iter().map(|x| x.norm()).fold(0.0, f64::max);
        for i in 0..3 {
            let d = (c.excitation[i] - c.excitation_haskind[i]).norm();
            assert!(
                d < 0.01 * c.excitation[i].norm().max(0.05 * peak),
                "{name} omega {omega} X{i}: {} vs {}",
                c.excitation[i],
                c.excitation_haskind[i]
            );
        }
    };
    for omega in [0.3, 1.0, 1.8] {
        let b = BemSolver::new(&tilted(), &bem(0.25))
            .unwrap()
            .solve(omega)
            .unwrap()
            .coefficients()
            .clone();
        check("bem tilted", omega, &b);
        let a = StepSolver::new(&upright(), &steps(vec![0, 1, 0], 150))
            .unwrap()
            .solve(omega)
            .unwrap()
            .coefficients()
            .clone();
        check("analytical upright", omega, &a);
    }
    // Tilted barge, staircase AB4-BC20-CD1: its narrowest strips are 0.415 m wide under
    // 141-149 m deep below-body subdomains, and the discrete solution (and with it Haskind)
    // converges once the modes resolve them, N pi w / h of order 1-3 (docs/bvp2d.md). N = 150.
    let gap = |c: &HydroCoefficients| {
        (0..3)
            .map(|i| (c.excitation[i] - c.excitation_haskind[i]).norm() / c.excitation[i].norm())
            .fold(0.0, f64::max)
    };
    let a = StepSolver::new(&tilted(), &steps(vec![4, 20, 1], 150)).unwrap();
    let fine: Vec<HydroCoefficients> = [0.3, 1.0, 1.8]
        .into_iter()
        .map(|omega| {
            let c = a.solve(omega).unwrap().coefficients().clone();
            check("analytical tilted", omega, &c);
            c
        })
        .collect();
    // At 1.8 rad/s, where the gap is largest, it must close with N (an inconsistency between
    // the radiation and diffraction formulations would leave a floor): N = 60 -> 150.
    let coarse = StepSolver::new(&tilted(), &steps(vec![4, 20, 1], 60))
        .unwrap()
        .solve(1.8)
        .unwrap()
        .coefficients()
        .clone();
    assert!(
        gap(&fine[2]) < 0.25 * gap(&coarse),
        "Haskind gap at 1.8 rad/s: N = 60 {:.2e}, N = 150 {:.2e}",
        gap(&coarse),
        gap(&fine[2])
    );
}

#[test]
fn diffraction_conserves_wave_energy() {
    for omega in [0.5, 1.5] {
        for (name, c) in ["bem", "analytical"].iter().zip(both(
            &tilted(),
            omega,
            0.25,
            steps(vec![4, 20, 1], 100),
        )) {
            let (r, t) = c.reflection_transmission(G);
            assert!(
                (r * r + t * t - 1.0).abs() < 0.01,
                "{name} omega {omega}: R^2 + T^2 = {}",
                r * r + t * t
            );
        }
    }
}

#[test]
fn heave_excitation_tends_to_rho_g_waterline_width() {
    for (surface, width) in [
        (upright(), 40.0),
        (tilted(), tilted().waterline()[1] - tilted().waterline()[0]),
    ] {
        let [b, a] = both(&surface, 0.01, 0.5, steps(vec![4, 20, 1], 30));
        for (name, c) in [("bem", b), ("analytical", a)] {
            let rel = c.excitation[1].norm() / (RHO * G * width);
            assert!((rel - 1.0).abs() < 0.01, "{name}: X3 / (rho g b) = {rel}");
        }
    }
}

#[test]
fn symmetric_sections_have_no_heave_coupling_and_tilted_barge_has() {
    for (label, surface, st) in [
        ("upright", upright(), steps(vec![0, 1, 0], 40)),
        ("triangle", triangle(), steps(vec![10, 10], 40)),
    ] {
        for (name, c) in ["bem", "analytical"]
            .iter()
            .zip(both(&surface, 0.8, 0.5, st.clone()))
        {
            let diag = (0..3).map(|i| c.added_mass[i][i].abs()).fold(0.0, f64::max);
            let dmax = (0..3).map(|i| c.damping[i][i].abs()).fold(0.0, f64::max);
            for (i, j) in [(0, 1), (1, 0), (1, 2), (2, 1)] {
                assert!(
                    c.added_mass[i][j].abs() <= 1e-6 * diag,
                    "{label} {name} lambda{i}{j} = {}",
                    c.added_mass[i][j]
                );
                assert!(
                    c.damping[i][j].abs() <= 1e-6 * dmax,
                    "{label} {name} mu{i}{j} = {}",
                    c.damping[i][j]
                );
            }
        }
    }
    let [b, a] = both(&tilted(), 0.8, 0.25, steps(vec![4, 20, 1], 40));
    for (i, j) in [(0, 1), (1, 2)] {
        let (sa, _) = scale(&b, i, j);
        assert!(
            b.added_mass[i][j].abs() > 1e-2 * sa,
            "tilted bem lambda{i}{j} = {}",
            b.added_mass[i][j]
        );
        assert_eq!(
            b.added_mass[i][j].signum(),
            a.added_mass[i][j].signum(),
            "tilted lambda{i}{j}: methods disagree in sign"
        );
    }
}

#[test]
fn bem_converges_under_mesh_refinement() {
    let w = upright();
    let solve = |ds: f64| {
        BemSolver::new(&w, &bem(ds))
            .unwrap()
            .solve(1.0)
            .unwrap()
            .coefficients()
            .clone()
    };
    let (c1, c2, c3) = (solve(1.0), solve(0.5), solve(0.25));
    let reference = StepSolver::new(&w, &steps(vec![0, 1, 0], 150))
        .unwrap()
        .solve(1.0)
        .unwrap()
        .coefficients()
        .clone();
    let err = |c: &HydroCoefficients| {
        [
            (c.added_mass[1][1] - reference.added_mass[1][1]) / reference.added_mass[1][1],
            (c.damping[2][2] - reference.damping[2][2]) / reference.damping[2][2],
            (c.excitation[2].norm() - reference.excitation[2].norm())
                / reference.excitation[2].norm(),
        ]
    };
    let (e1, e2, e3) = (err(&c1), err(&c2), err(&c3));
    for k in 0..3 {
        // Successive differences shrink, and the finest mesh is within 0.5% of the
        // independent analytical value.
        assert!(
            (e3[k] - e2[k]).abs() < (e2[k] - e1[k]).abs(),
            "quantity {k}: errors {:.2e} {:.2e} {:.2e}",
            e1[k],
            e2[k],
            e3[k]
        );
        assert!(
            e3[k].abs() < 0.005,
            "quantity {k}: errors {:.2e} {:.2e} {:.2e}",
            e1[k],
            e2[k],
            e3[k]
        );
    }
}

#[test]
fn bem_gentle_grading_removes_the_surge_pitch_coupling_bias() {
    // lambda15 of the upright barge at 1 rad/s is close to its zero crossing (2% of
    // sqrt(lambda11 lambda55)). Constant elements graded geometrically from the corners bias it
    // in proportion to about (growth - 1)^2 (docs/bvp2d.md): growth 1.15 puts it about 2.5%
    // above the analytical value, growth 1.05 within 1%.
    let w = upright();
    let l15 = |growth: f64| {
        let set = BemSettings {
            body_element: 0.125,
            corner_element: 0.0125,
            free_surface_element: 0.125,
            growth,
            ..bem(0.125)
        };
        BemSolver::new(&w, &set)
            .unwrap()
            .solve(1.0)
            .unwrap()
            .coefficients()
            .added_mass[0][2]
    };
    let an = StepSolver::new(&w, &steps(vec![0, 1, 0], 300))
        .unwrap()
        .solve(1.0)
        .unwrap()
        .coefficients()
        .added_mass[0][2];
    let (steep, gentle) = (l15(1.15), l15(1.05));
    assert!(
        (gentle - an).abs() < 0.01 * an.abs() && (steep - an).abs() > 2.0 * (gentle - an).abs(),
        "lambda15: analytical {an}, BEM growth 1.15 {steep}, growth 1.05 {gentle}"
    );
}

#[test]
fn analytical_surge_pitch_coupling_needs_more_than_thirty_modes() {
    let w = upright();
    let l15 = |n: usize| {
        StepSolver::new(&w, &steps(vec![0, 1, 0], n))
            .unwrap()
            .solve(1.0)
            .unwrap()
            .coefficients()
            .added_mass[0][2]
    };
    let (l30, l100, l200) = (l15(30), l15(100), l15(200));
    // The corner singularities make the eigenfunction series converge slowly.
    assert!(
        (l30 - l200).abs() > 0.2 * l200.abs(),
        "N=30: {l30}, N=200: {l200}"
    );
    assert!(
        (l100 - l200).abs() < 0.1 * l200.abs(),
        "N=100: {l100}, N=200: {l200}"
    );
}

#[test]
fn upright_barge_bem_and_analytical_agree_within_two_percent() {
    // Pointwise, for all eleven coefficients, at the two frequencies where the small terms
    // failed before (lambda15 smallest next to its zero crossing at 1.0 rad/s, lambda11
    // smallest at 2.0 rad/s), with both methods near convergence: N = 600 (within 0.07% of
    // N = 800 over the band) and a BEM mesh graded gently (growth 1.05; within 0.2% of the
    // main validation mesh over the band). The full band is the ignored test below.
    let w = upright();
    let a = StepSolver::new(&w, &steps(vec![0, 1, 0], 600)).unwrap();
    let mesh = BemSettings {
        body_element: 0.125,
        corner_element: 0.0125,
        free_surface_element: 0.0625,
        growth: 1.05,
        ..bem(0.125)
    };
    let b = BemSolver::new(&w, &mesh).unwrap();
    let pick = HydroCoefficients::validation_quantities;
    for omega in [1.0, 2.0] {
        let ca = pick(a.solve(omega).unwrap().coefficients());
        let cb = pick(b.solve(omega).unwrap().coefficients());
        for k in 0..11 {
            assert!(
                (ca[k] - cb[k]).abs() < 0.02 * ca[k].abs(),
                "omega {omega} quantity {k}: an {} bem {}",
                ca[k],
                cb[k]
            );
        }
    }
}

#[test]
fn sensor_potentials_of_both_methods_agree_in_the_far_field() {
    let w = upright();
    let sb = BemSolver::new(&w, &bem(0.25)).unwrap();
    let sa = StepSolver::new(&w, &steps(vec![0, 1, 0], 100)).unwrap();
    let (b, a) = (sb.solve(0.8).unwrap(), sa.solve(0.8).unwrap());
    let points = [
        (60.0, 0.0),
        (-80.0, 0.0),
        (25.0, -2.0),
        (0.0, -30.0),
        (30.0, -0.0),
    ];
    let mut typical = [0.0f64; 4];
    for &(x, z) in &points {
        let pa = a.potential(x, z).unwrap();
        for p in 0..4 {
            typical[p] = typical[p].max(pa[p].norm());
        }
    }
    for (x, z) in points {
        let (pb, pa) = (b.potential(x, z).unwrap(), a.potential(x, z).unwrap());
        for p in 0..4 {
            // Antisymmetric problems vanish under the centreline: compare on the typical size there.
            let scale = pa[p].norm().max(0.05 * typical[p]);
            assert!(
                (pa[p] - pb[p]).norm() < 0.02 * scale,
                "({x}, {z}) problem {p}: an {} bem {}",
                pa[p],
                pb[p]
            );
        }
    }
}

#[test]
fn mirrored_pose_mirrors_the_radiation_coefficients() {
    // Reflecting x -> -x maps pitch xi5 to -xi5 for the symmetric barge and flips the sign of
    // surge and pitch: lambda13, lambda35 (and mu) change sign, the others are unchanged.
    let plus = barge()
        .wetted(&Pose::from_degrees(0.0, -1.0, 6.0), DEPTH)
        .unwrap();
    let minus = barge()
        .wetted(&Pose::from_degrees(0.0, -1.0, -6.0), DEPTH)
        .unwrap();
    let sign = [[1.0, -1.0, 1.0], [-1.0, 1.0, -1.0], [1.0, -1.0, 1.0]];
    for omega in [0.6, 1.4] {
        let [bp, ap] = both(&plus, omega, 0.5, steps(vec![4, 20, 1], 30));
        let [bm, am] = both(&minus, omega, 0.5, steps(vec![1, 20, 4], 30));
        for (name, p, m) in [("bem", &bp, &bm), ("analytical", &ap, &am)] {
            for i in 0..3 {
                for j in 0..3 {
                    let (sa, sb) = scale(p, i, j);
                    assert!(
                        (p.added_mass[i][j] - sign[i][j] * m.added_mass[i][j]).abs() < 1e-6 * sa,
                        "{name} lambda{i}{j}"
                    );
                    assert!(
                        (p.damping[i][j] - sign[i][j] * m.damping[i][j]).abs() < 1e-6 * sb,
                        "{name} mu{i}{j}"
                    );
                }
            }
        }
    }
}

#[test]
fn analytical_method_covers_the_fwt_pose_grid_corners() {
    // The LPV grid spans xi3 = -2..2 m and xi5 = -10..10 deg; nearly vertical sides give very
    // narrow strips, negative pitch swaps the undercut and overhanging sides.
    for xi3 in [-2.0, 0.0, 2.0] {
        for xi5 in [-10.0, -0.5, 0.5, 10.0] {
            let w = barge()
                .wetted(&Pose::from_degrees(0.0, xi3, xi5), DEPTH)
                .unwrap();
            let c = StepSolver::new(&w, &steps(vec![4, 20, 4], 20))
                .unwrap()
                .solve(0.7)
                .unwrap()
                .coefficients()
                .clone();
            let b = BemSolver::new(&w, &bem(1.0))
                .unwrap()
                .solve(0.7)
                .unwrap()
                .coefficients()
                .clone();
            for i in 0..3 {
                assert!(
                    c.added_mass[i][i] > 0.0 && c.damping[i][i] > 0.0,
                    "xi3 {xi3} xi5 {xi5}: {i}"
                );
            }
            // Surge needs many more modes (see docs/bvp2d.md); heave and pitch are checked.
            for i in 1..3 {
                let rel = (c.added_mass[i][i] - b.added_mass[i][i]).abs() / b.added_mass[i][i];
                assert!(
                    rel < 0.1,
                    "xi3 {xi3} xi5 {xi5} lambda{i}{i}: an {} bem {}",
                    c.added_mass[i][i],
                    b.added_mass[i][i]
                );
            }
        }
    }
}

/// Full-band version of the 2% comparison with both methods converged (analytical N = 800,
/// BEM 0.0625 m elements graded at 1.025 from 0.00625 m corners): 31 s in release (17 Dec
/// 2026), so it runs in CI with the rest. Pointwise 2% for every quantity, including lambda11
/// (small at the top of the band) and lambda15 (zero crossing near 1.05 rad/s).
#[test]
fn upright_barge_full_band_bem_and_analytical_agree_within_two_percent() {
    let w = upright();
    let a = StepSolver::new(&w, &steps(vec![0, 1, 0], 800)).unwrap();
    let mesh = BemSettings {
        body_element: 0.0625,
        corner_element: 0.00625,
        free_surface_element: 0.0625,
        growth: 1.025,
        ..bem(0.0625)
    };
    let b = BemSolver::new(&w, &mesh).unwrap();
    let pick = HydroCoefficients::validation_quantities;
    let rows: Vec<([f64; 11], [f64; 11])> = (1..=20)
        .map(|i| {
            let omega = 0.1 * i as f64;
            (
                pick(a.solve(omega).unwrap().coefficients()),
                pick(b.solve(omega).unwrap().coefficients()),
            )
        })
        .collect();
    for (i, (ra, rb)) in rows.iter().enumerate() {
        for k in 0..11 {
            assert!(
                (ra[k] - rb[k]).abs() < 0.02 * ra[k].abs(),
                "omega {:.1} quantity {k}: an {} bem {}",
                0.1 * (i + 1) as f64,
                ra[k],
                rb[k]
            );
        }
    }
}

#[test]
fn bem_velocity_is_the_gradient_of_the_potential_and_matches_the_analytical_field() {
    let w = tilted();
    let solver = BemSolver::new(&w, &bem(0.5)).unwrap();
    let sol = solver.solve(0.9).unwrap();
    let d = 1e-3;
    for (x, z) in [
        (0.0, -8.0),
        (24.0, -3.0),
        (-30.0, -20.0),
        (80.0, -5.0),
        (-90.0, -1.0),
    ] {
        let v = sol.velocity(x, z).unwrap();
        let (px, mx) = (
            sol.potential(x + d, z).unwrap(),
            sol.potential(x - d, z).unwrap(),
        );
        let (pz, mz) = (
            sol.potential(x, z + d).unwrap(),
            sol.potential(x, z - d).unwrap(),
        );
        for p in 0..4 {
            let fd = [(px[p] - mx[p]) / (2.0 * d), (pz[p] - mz[p]) / (2.0 * d)];
            let scale = v[p][0].norm().max(v[p][1].norm()).max(1e-9);
            for a in 0..2 {
                assert!(
                    (v[p][a] - fd[a]).norm() < 1e-4 * scale,
                    "({x}, {z}) problem {p} component {a}: {} vs {}",
                    v[p][a],
                    fd[a]
                );
            }
        }
    }
    let an = StepSolver::new(&upright(), &steps(vec![0, 1, 0], 100)).unwrap();
    let bs = BemSolver::new(&upright(), &bem(0.25)).unwrap();
    let (sa, sb) = (an.solve(0.9).unwrap(), bs.solve(0.9).unwrap());
    for (x, z) in [(70.0, -2.0), (-35.0, -10.0)] {
        let (va, vb) = (sa.velocity(x, z).unwrap(), sb.velocity(x, z).unwrap());
        for p in 0..4 {
            let scale = va[p][0].norm().max(va[p][1].norm());
            for a in 0..2 {
                assert!(
                    (va[p][a] - vb[p][a]).norm() < 0.02 * scale,
                    "({x}, {z}) problem {p}: an {} bem {}",
                    va[p][a],
                    vb[p][a]
                );
            }
        }
    }
}

#[test]
fn van_daalen_cylinder_is_solved_at_every_pitch_of_the_lpv_grid() {
    // 4 m x 2 m with 0.25 m corners, centre on the still-water line, h = 10 m (thesis 4.3):
    // the rounded corners cross the waterline at large pitch.
    let section = Section::rounded_rectangle(4.0, 2.0, 0.25, -1.0, 6, [0.0, 0.0]).unwrap();
    let full = {
        let v = section.vertices();
        let n = v.len();
        0.5 * (0..n)
            .map(|i| v[(i + 1) % n][0] * v[i][1] - v[i][0] * v[(i + 1) % n][1])
            .sum::<f64>()
    };
    let settings = BemSettings {
        body_element: 0.2,
        corner_element: 0.02,
        free_surface_element: 0.2,
        far_field_element: 1.0,
        truncation_distance: 4.0,
        ..bem(0.2)
    };
    for k in -6..=6 {
        let pitch = 5.0 * k as f64;
        let w = section
            .wetted(&Pose::from_degrees(0.0, 0.0, pitch), 10.0)
            .unwrap();
        // A line through the centre halves the centrally symmetric section at any pitch.
        let area = w.hydrostatics(1000.0, 9.81).area;
        assert!(
            (area - 0.5 * full).abs() < 1e-9 * full,
            "pitch {pitch}: area {area} of {full}"
        );
        let c = BemSolver::new(&w, &settings)
            .unwrap()
            .solve(3.0)
            .unwrap()
            .coefficients()
            .clone();
        assert!(
            c.added_mass[2][2] > 0.0 && c.damping[2][2] > 0.0,
            "pitch {pitch}"
        );
        let e = c.damping_from_far_field(RHO);
        assert!(
            (e[2][2] - c.damping[2][2]).abs() < 0.02 * c.damping[2][2],
            "pitch {pitch}: {} vs {}",
            e[2][2],
            c.damping[2][2]
        );
    }
}

#[test]
fn field_points_outside_the_fluid_are_rejected_by_both_methods() {
    use fwt_bvp2d::error::Bvp2dError;
    let w = upright();
    let b = BemSolver::new(&w, &bem(1.0)).unwrap();
    let a = StepSolver::new(&w, &steps(vec![0, 1, 0], 10)).unwrap();
    let (sb, sa) = (b.solve(1.0).unwrap(), a.solve(1.0).unwrap());
    for (x, z) in [(0.0, -2.0), (5.0, 0.0), (0.0, -151.0), (30.0, 0.5)] {
        assert!(
            matches!(sb.potential(x, z), Err(Bvp2dError::PointNotInFluid { .. })),
            "bem ({x}, {z})"
        );
        assert!(
            matches!(sa.potential(x, z), Err(Bvp2dError::PointNotInFluid { .. })),
            "analytical ({x}, {z})"
        );
        assert!(sb.velocity(x, z).is_err() && sa.velocity(x, z).is_err());
    }
}
