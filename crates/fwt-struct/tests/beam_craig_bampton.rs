//! Craig-Bampton reduction (thesis Eq. 2.22-2.27): reduced-model frequencies converge to the
//! full finite-element model's as modes are kept, on a uniform beam and on the NREL 5-MW blade
//! from the deck's files; static and recovery properties of the reduced coordinates.
//!
//! Independent facts used: the reduced model is a Rayleigh-Ritz model on a subspace of the FE
//! space, so its frequencies are upper bounds of the FE ones, decrease monotonically as modes
//! are added (nested subspaces), and are exact when all interior modes are kept; constraint
//! modes reproduce the static response to loads on boundary nodes exactly; the FE nodal tip
//! deflection of a uniformly loaded cantilever is q L^4 / (8 EI).

use fwt_core::testdata::reference_file;
use fwt_struct::beam::craig_bampton::{even_split, reduce};
use fwt_struct::beam::{BeamMember, BeamSection, ModeSelection, ReducedMember, Supports};
use fwt_struct::readers::beamdyn::read_beamdyn_blade;
use fwt_struct::readers::elastodyn::{
    MissingBladeProperties, elastodyn_blade_stations, read_elastodyn_blade,
};

const N_FREQ: usize = 6;

fn uniform_member(elements: usize) -> BeamMember {
    let section = BeamSection {
        inertia_polar: 2.0,
        ..BeamSection::centred(25.0, 0.05, 0.08, 4.0e8, 3.0e6, 8.0e6, 1.5e6)
    };
    BeamMember::uniform(12.0, section, elements).unwrap()
}

fn label(m: ModeSelection) -> String {
    match m {
        ModeSelection::Count(p) => format!("{p} modes"),
        ModeSelection::Fraction(f) => format!("1/{:.0}", 1.0 / f),
        ModeSelection::All => "all".into(),
    }
}

/// Relative errors of the first `N_FREQ` clamped-root frequencies of the reduced model.
fn errors(
    member: &BeamMember,
    full: &[f64],
    parts: usize,
    modes: ModeSelection,
) -> (Vec<f64>, usize) {
    let reduced = ReducedMember::split_evenly(member, parts, modes).unwrap();
    let f = reduced
        .modes(Supports::CANTILEVER, N_FREQ)
        .unwrap()
        .frequencies_hz;
    let e = (0..N_FREQ).map(|k| f[k] / full[k] - 1.0).collect();
    (e, reduced.n_coordinates())
}

/// Prints the table and checks the Rayleigh-Ritz properties. Returns errors by (parts, modes).
fn convergence_table(
    name: &str,
    member: &BeamMember,
    parts: &[usize],
    selections: &[ModeSelection],
) -> Vec<Vec<Vec<f64>>> {
    let full = member
        .modes(Supports::CANTILEVER, N_FREQ)
        .unwrap()
        .frequencies_hz;
    println!(
        "{name}: full FE model {} DoFs, first {N_FREQ} frequencies {:.4?} Hz",
        member.n_dofs(),
        full
    );
    println!("  N x kept | coordinates | relative errors of f1..f{N_FREQ}");
    let mut table = Vec::new();
    for &n in parts {
        let mut row = Vec::new();
        for &m in selections {
            let (e, dofs) = errors(member, &full, n, m);
            let text: Vec<String> = e.iter().map(|x| format!("{x:.1e}")).collect();
            println!(
                "  {n:>2} x {:<8} | {dofs:>5} | {}",
                label(m),
                text.join(" ")
            );
            for (k, x) in e.iter().enumerate() {
                // Upper bounds (to round-off, measured >= -2e-12).
                assert!(
                    *x > -1e-9,
                    "{n} x {}: f{} below the full model ({x})",
                    label(m),
                    k + 1
                );
                if m == ModeSelection::All {
                    // Exact when every interior mode is kept (measured <= 3e-12).
                    assert!(x.abs() < 1e-9, "{n} x all: f{} error {x}", k + 1);
                }
            }
            row.push(e);
        }
        table.push(row);
    }
    table
}

/// Errors never increase along the list of nested selections (same N).
fn assert_monotone_in_modes(table: &[Vec<Vec<f64>>]) {
    for row in table {
        for pair in row.windows(2) {
            for k in 0..N_FREQ {
                assert!(
                    pair[1][k] <= pair[0][k] + 1e-10,
                    "error grew when modes were added: {:?} -> {:?}",
                    pair[0],
                    pair[1]
                );
            }
        }
    }
}

#[test]
fn uniform_beam_convergence_with_kept_modes() {
    let member = uniform_member(48);
    let selections = [
        ModeSelection::Count(0),
        ModeSelection::Count(1),
        ModeSelection::Count(2),
        ModeSelection::Count(4),
        ModeSelection::All,
    ];
    let parts = [1, 2, 4, 8, 16];
    let table = convergence_table("uniform beam, 48 elements", &member, &parts, &selections);
    assert_monotone_in_modes(&table);
    // Cuts nested (48 elements split in 1, 2, 4, 8, 16): with no interior modes the static
    // subspaces are nested too, so the errors fall with the number of substructures.
    for pair in table.windows(2) {
        for (fine, coarse) in pair[1][0].iter().zip(&pair[0][0]) {
            assert!(*fine <= coarse + 1e-10, "{fine} > {coarse}");
        }
    }
    // The thesis preset on 8 substructures (6 elements -> 30 interior DoFs -> 4 modes):
    let (e, _) = errors(
        &member,
        &member
            .modes(Supports::CANTILEVER, N_FREQ)
            .unwrap()
            .frequencies_hz,
        8,
        ModeSelection::THESIS,
    );
    let worst = e.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    println!("  8 x 1/8: worst error {worst:.2e}");
    // Measured 1.5e-5.
    assert!(worst < 5e-5, "{worst}");
}

#[test]
fn nrel5mw_blade_convergence_with_substructures_and_modes() {
    let (Some(ed), Some(bd)) = (
        reference_file("openfast/deck/NRELOffshrBsline5MW_Blade.dat"),
        reference_file(
            "openfast/rotating_blade_gravity/inputs/BeamDyn_blades/NRELOffshrBsline5MW_BeamDyn_Blade.dat",
        ),
    ) else {
        return;
    };
    let blade = read_elastodyn_blade(ed).unwrap();
    let bd = read_beamdyn_blade(bd).unwrap();
    let stations =
        elastodyn_blade_stations(&blade, 61.5, MissingBladeProperties::BeamDyn(&bd)).unwrap();
    // One element between the 49 stations, as the thesis (at most 48 substructures).
    let member = BeamMember::from_stations(&stations, 1).unwrap();
    let selections = [
        ModeSelection::Count(0),
        ModeSelection::Fraction(0.125),
        ModeSelection::Fraction(0.25),
        ModeSelection::Fraction(0.5),
        ModeSelection::All,
    ];
    // The thesis' Fig. 2.20 set of substructure counts.
    let parts = [3, 6, 10, 18, 48];
    let table = convergence_table(
        "NREL 5-MW blade (ElastoDyn file), 48 elements",
        &member,
        &parts,
        &selections,
    );
    assert_monotone_in_modes(&table);
    // The thesis' choice, 10 substructures x 1/8 of the interior modes (4-5 elements each:
    // 18-24 interior DoFs -> 2-3 modes). Measured worst of f1..f6: 2.8e-4.
    let thesis = &table[2][1];
    let worst = thesis.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    println!("  10 x 1/8: worst error {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
    // 48 substructures have no interior DoFs: every selection is the same exact model.
    for e in &table[4] {
        assert!(e.iter().all(|x| x.abs() < 1e-9));
    }
}

#[test]
fn static_response_and_load_mapping() {
    let member = uniform_member(24);
    let (ei_x, q, length) = (3.0e6, 500.0, 12.0_f64);
    // Uniform load along y: consistent nodal loads.
    let per_length = vec![[0.0, q, 0.0, 0.0, 0.0, 0.0]; member.n_nodes()];
    let loads = member.nodal_loads_from_distributed(&per_length).unwrap();
    let full = member
        .static_deflection(Supports::CANTILEVER, &loads)
        .unwrap();
    let tip = 6 * (member.n_nodes() - 1) + 1;
    let exact = q * length.powi(4) / (8.0 * ei_x);
    println!(
        "uniform load: FE tip {:.9e} m, q L^4 / 8 EI = {exact:.9e} m",
        full[tip]
    );
    assert!((full[tip] / exact - 1.0).abs() < 1e-10);
    // Static condensation is exact on the boundary nodes for any load (the interior loads are
    // condensed through Psi^T); the interior nodes miss K_ii^-1 f_i unless modes supply it.
    println!(
        "  N x kept | worst boundary-node error | worst interior-node error (relative to the tip)"
    );
    let reduced_errors = |parts: usize, modes: ModeSelection| {
        let reduced = ReducedMember::split_evenly(&member, parts, modes).unwrap();
        let g = reduced.generalized_forces(&loads).unwrap();
        let x = reduced.static_deflection(Supports::CANTILEVER, &g).unwrap();
        let u = reduced.recover(&x).unwrap();
        let boundary: Vec<usize> = reduced.substructures.iter().map(|s| s.last_node).collect();
        let (mut eb, mut ei) = (0.0f64, 0.0f64);
        for node in 0..member.n_nodes() {
            let d = (u[6 * node + 1] - full[6 * node + 1]).abs() / full[tip];
            if boundary.contains(&node) {
                eb = eb.max(d)
            } else {
                ei = ei.max(d)
            }
        }
        println!("  {parts} x {:<8} | {eb:.1e} | {ei:.1e}", label(modes));
        (eb, ei)
    };
    let (eb0, ei0) = reduced_errors(4, ModeSelection::Count(0));
    let (eb1, ei1) = reduced_errors(4, ModeSelection::Count(1));
    let (eba, eia) = reduced_errors(4, ModeSelection::All);
    // Measured: boundary <= 2e-12 for all; interior 0 modes 2.4e-4, 1 mode 4.0e-6, all 1e-15.
    for eb in [eb0, eb1, eba] {
        assert!(eb < 1e-10, "boundary error {eb}");
    }
    assert!(
        ei0 > 1e-5 && ei1 < ei0 / 10.0 && eia < 1e-10,
        "{ei0} {ei1} {eia}"
    );
    // A tip load only: the constraint modes alone give the exact static response.
    let mut f = vec![0.0; member.n_dofs()];
    f[6 * (member.n_nodes() - 1)] = 1.0e3;
    f[6 * (member.n_nodes() - 1) + 5] = 2.0e2;
    let full = member.static_deflection(Supports::CANTILEVER, &f).unwrap();
    let reduced = ReducedMember::split_evenly(&member, 3, ModeSelection::Count(0)).unwrap();
    let u = reduced
        .recover(
            &reduced
                .static_deflection(
                    Supports::CANTILEVER,
                    &reduced.generalized_forces(&f).unwrap(),
                )
                .unwrap(),
        )
        .unwrap();
    let worst = full
        .iter()
        .zip(&u)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let scale = full.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    println!(
        "tip load, 3 x 0 modes: worst nodal difference {:.1e} of {scale:.3e}",
        worst
    );
    assert!(worst < 1e-10 * scale);
}

#[test]
fn recovered_mode_shapes_match_the_full_model() {
    let member = uniform_member(48);
    let full = member.modes(Supports::CANTILEVER, 6).unwrap();
    let reduced = ReducedMember::split_evenly(&member, 4, ModeSelection::Count(2)).unwrap();
    let modes = reduced.modes(Supports::CANTILEVER, 6).unwrap();
    let m = member.assemble().mass;
    for k in 0..6 {
        let x: Vec<f64> = (0..reduced.n_coordinates())
            .map(|i| modes.shapes[(i, k)])
            .collect();
        let u = reduced.recover(&x).unwrap();
        let phi: Vec<f64> = (0..member.n_dofs()).map(|i| full.shapes[(i, k)]).collect();
        // Mass-weighted MAC.
        let dot = |a: &[f64], b: &[f64]| {
            (0..a.len())
                .map(|i| (0..b.len()).map(|j| a[i] * m[(i, j)] * b[j]).sum::<f64>())
                .sum::<f64>()
        };
        let mac = dot(&u, &phi).powi(2) / (dot(&u, &u) * dot(&phi, &phi));
        println!(
            "mode {}: MAC {mac:.12}, reduced generalized mass {:.9}",
            k + 1,
            dot(&u, &u)
        );
        // Measured 1 - MAC: 3e-12 (mode 1) .. 3.3e-6 (mode 4); the recovered shape keeps the
        // unit modal mass.
        assert!(mac > 1.0 - 2e-5, "mode {}: MAC {mac}", k + 1);
        assert!((dot(&u, &u) - 1.0).abs() < 1e-9);
    }
}

#[test]
fn substructure_layout_and_errors() {
    let member = uniform_member(10);
    assert_eq!(even_split(10, 3).unwrap(), vec![0, 4, 7, 10]);
    assert!(even_split(10, 11).is_err() && even_split(10, 0).is_err());
    let reduced = ReducedMember::split_evenly(&member, 3, ModeSelection::THESIS).unwrap();
    let z = member.node_z();
    for (s, (a, b)) in reduced.substructures.iter().zip([(0, 4), (4, 7), (7, 10)]) {
        assert_eq!((s.first_node, s.last_node), (a, b));
        let [p, q] = s.boundary_positions();
        assert_eq!((p.z, q.z), (z[a], z[b]));
        // 1/8 of 6 (b - a - 1) interior DoFs, rounded: 18 -> 2, 12 -> 2 (1.5 rounds up).
        assert_eq!(s.n_modes(), ModeSelection::THESIS.count(6 * (b - a - 1)));
        assert_eq!(s.recovery.nrows(), 6 * (b - a + 1));
        assert_eq!(s.n_reduced(), 12 + s.n_modes());
    }
    // Reduced stiffness block-diagonal between boundary and modal coordinates (Eq. 2.26) with
    // the fixed-interface eigenvalues on the modal diagonal; unit modal mass (Eq. 2.25).
    let s = &reduced.substructures[0];
    for i in 0..12 {
        for j in 12..s.n_reduced() {
            assert!(s.stiffness[(i, j)].abs() < 1e-6 * s.stiffness[(j, j)]);
        }
    }
    for (k, f) in s.kept_mode_frequencies_hz.iter().enumerate() {
        let w2 = (2.0 * std::f64::consts::PI * f).powi(2);
        assert!((s.stiffness[(12 + k, 12 + k)] / w2 - 1.0).abs() < 1e-9);
        assert!((s.mass[(12 + k, 12 + k)] - 1.0).abs() < 1e-9);
    }
    // Rigid-body modes: strain-free, and their mass matrix is the substructure's rigid-body one
    // about its first node (mass = integral of rho, first moment about the node).
    let r = s.rigid_body_modes();
    let kr = &s.stiffness * &r;
    let mr = r.transpose() * &s.mass * &r;
    let length = z[4] - z[0];
    let mass = 25.0 * length;
    println!(
        "rigid-body mass {:.9} kg (rho L = {mass}), |K R| {:.1e}",
        mr[(0, 0)],
        kr.norm_max()
    );
    assert!(kr.norm_max() < 1e-6 * s.stiffness.norm_max());
    for i in 0..3 {
        assert!((mr[(i, i)] / mass - 1.0).abs() < 1e-12);
    }
    // Static moment: a rotation about x moves the mass centre (at length / 2) along -y.
    assert!(
        (mr[(1, 3)] / (-mass * length / 2.0) - 1.0).abs() < 1e-12,
        "{}",
        mr[(1, 3)]
    );
    // Rotary inertia about x through the first node: rho L^3 / 3 + (i_x) L.
    let ix = mass * length * length / 3.0 + 0.05 * length;
    assert!(
        (mr[(3, 3)] / ix - 1.0).abs() < 1e-12,
        "{} vs {ix}",
        mr[(3, 3)]
    );
    // Seen from a frame clamped at its first node, the substructure is a cantilever: with all
    // modes kept its frequencies are those of the clamped part of the member.
    let all = reduce(&member, 0, 4, ModeSelection::All).unwrap();
    let floating = all.floating_frame_matrices();
    let (lambda, _) =
        fwt_struct::beam::generalized_eigen(floating.stiffness.as_ref(), floating.mass.as_ref())
            .unwrap();
    let part = BeamMember::uniform(
        z[4] - z[0],
        BeamSection {
            inertia_polar: 2.0,
            ..BeamSection::centred(25.0, 0.05, 0.08, 4.0e8, 3.0e6, 8.0e6, 1.5e6)
        },
        4,
    )
    .unwrap();
    let direct = part.modes(Supports::CANTILEVER, 6).unwrap();
    for (l, want) in lambda.iter().zip(&direct.frequencies_hz) {
        let f = l.sqrt() / (2.0 * std::f64::consts::PI);
        // Measured ~1e-12: the same model in another basis.
        assert!((f / want - 1.0).abs() < 1e-9, "{f} vs {want}");
    }
    // Typed errors for bad input.
    assert!(reduce(&member, 3, 3, ModeSelection::All).is_err());
    assert!(reduce(&member, 0, 11, ModeSelection::All).is_err());
    assert!(reduce(&member, 0, 2, ModeSelection::Fraction(1.5)).is_err());
    assert!(ReducedMember::split_at(&member, &[0, 5, 4, 10], ModeSelection::All).is_err());
    assert!(reduced.generalized_forces(&[0.0; 5]).is_err());
}
