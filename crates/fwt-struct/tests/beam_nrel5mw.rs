//! NREL 5-MW blade (clamped root, not rotating) and tower (rigid base, rigid rotor-nacelle
//! assembly on top) from the deck's ElastoDyn files, against independent references:
//! - the Rayleigh quotient of ElastoDyn's own flap/edge mode-shape polynomials (an upper bound
//!   on the first frequency of the continuous blade);
//! - the BeamDyn blade of the same turbine;
//! - the parked OpenFAST linearisation (`parked_modes/README.md`: collective flap 0.698 Hz,
//!   collective edge 1.045 Hz, ElastoDyn blades coupled to the tower on the barge) and, for the
//!   tower, NREL's statement of ~0.32 Hz for the first fore-aft and side-to-side modes of the
//!   land-based 5-MW tower with its top mass and inertia (forums.nrel.gov "Tower
//!   eigenfrequencies of NREL 5MW turbine"). Jonkman et al. 2009, NREL/TP-500-38060, Table 9-1
//!   full-system FAST values 0.3240 / 0.3120 Hz are printed for comparison only (recalled, the
//!   report was not available to re-check them).

use std::f64::consts::PI;

use fwt_core::testdata::reference_file;
use fwt_struct::beam::{BeamMember, BeamSection, BeamStation, Supports, rigid_body_mass_matrix};
use fwt_struct::readers::beamdyn::{
    beamdyn_blade_stations, read_beamdyn_blade, read_beamdyn_primary,
};
use fwt_struct::readers::elastodyn::{
    ElastoDynBlade, MissingBladeProperties, TowerMaterial, elastodyn_blade_stations,
    elastodyn_tower_stations, read_elastodyn_blade, read_elastodyn_tower,
};
use fwt_struct::{MassProperties, TurbineMassInput};

const ED_BLADE: &str = "openfast/deck/NRELOffshrBsline5MW_Blade.dat";
const ED_TOWER: &str = "openfast/deck/NRELOffshrBsline5MW_ElastoDyn_Tower.dat";
const BD_PRIMARY: &str = "openfast/rotating_blade_gravity/inputs/BeamDyn_blades/BD.dat";
const BD_BLADE: &str =
    "openfast/rotating_blade_gravity/inputs/BeamDyn_blades/NRELOffshrBsline5MW_BeamDyn_Blade.dat";
/// TipRad - HubRad of the deck's ElastoDyn file (63 - 1.5 m).
const BLADE_LENGTH: f64 = 61.5;
/// TowerHt - TowerBsHt (87.6 - 0 m).
const TOWER_HEIGHT: f64 = 87.6;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Flap, // x (u)
    Edge, // y (v)
    Torsion,
    Axial,
}

/// Frequencies of the clamped member classified by where the mode's amplitude sits
/// (u, v, w, theta_z times a radius `r_twist`).
fn classified(member: &BeamMember, count: usize, r_twist: f64) -> Vec<(Kind, f64)> {
    let modes = member.modes(Supports::CANTILEVER, count).unwrap();
    (0..modes.frequencies_hz.len())
        .map(|c| {
            let mut e = [0.0; 4];
            for node in 0..member.n_nodes() {
                let s = |k: usize| modes.shapes[(6 * node + k, c)];
                e[0] += s(0).powi(2);
                e[1] += s(1).powi(2);
                e[3] += s(2).powi(2);
                e[2] += (s(5) * r_twist).powi(2);
            }
            let k = (0..4).max_by(|&a, &b| e[a].total_cmp(&e[b])).unwrap();
            (
                [Kind::Flap, Kind::Edge, Kind::Torsion, Kind::Axial][k],
                modes.frequencies_hz[c],
            )
        })
        .collect()
}

fn nth(list: &[(Kind, f64)], kind: Kind, n: usize) -> f64 {
    list.iter()
        .filter(|(k, _)| *k == kind)
        .nth(n)
        .map(|(_, f)| *f)
        .unwrap()
}

/// Rayleigh quotient (Hz) of an ElastoDyn mode polynomial phi(x) = sum c_k x^k, k = 2..6, for
/// motion along the blade x (flap) or y (edge) axis, with the stiffness seen in that direction
/// (FlpStff cos^2 + EdgStff sin^2 of the structural twist for flap, the converse for edge) and
/// the translational mass only; trapezoid on a fine grid with linear interpolation of the file.
fn rayleigh_hz(blade: &ElastoDynBlade, coeffs: [f64; 5], flap: bool) -> f64 {
    let n = 20_000;
    let (mut k, mut m) = (0.0, 0.0);
    let xs: Vec<f64> = blade.stations.iter().map(|s| s.span_fraction).collect();
    let interp = |v: &dyn Fn(usize) -> f64, x: f64| {
        let i = xs.partition_point(|&a| a < x).clamp(1, xs.len() - 1);
        let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
        v(i - 1) + t * (v(i) - v(i - 1))
    };
    for j in 0..=n {
        let x = j as f64 / n as f64;
        let w = if j == 0 || j == n { 0.5 } else { 1.0 } / n as f64 * BLADE_LENGTH;
        let st = |i: usize| blade.stations[i];
        let twist = interp(&|i| st(i).structural_twist_deg.to_radians(), x);
        let ef = interp(&|i| st(i).flap_stiffness * blade.flap_stiffness_factor, x);
        let ee = interp(&|i| st(i).edge_stiffness * blade.edge_stiffness_factor, x);
        let rho = interp(&|i| st(i).mass_density * blade.mass_factor, x);
        let (c2, s2) = (twist.cos().powi(2), twist.sin().powi(2));
        let ei = if flap {
            ef * c2 + ee * s2
        } else {
            ee * c2 + ef * s2
        };
        let phi: f64 = (0..5).map(|k| coeffs[k] * x.powi(k as i32 + 2)).sum();
        let phi2: f64 = (0..5)
            .map(|k| {
                let p = k as i32 + 2;
                coeffs[k] * (p * (p - 1)) as f64 * x.powi(p - 2)
            })
            .sum::<f64>()
            / BLADE_LENGTH.powi(2);
        k += ei * phi2 * phi2 * w;
        m += rho * phi * phi * w;
    }
    (k / m).sqrt() / (2.0 * PI)
}

fn ed_blade_member(refine: usize) -> Option<(ElastoDynBlade, BeamMember)> {
    let (Some(ed), Some(bd)) = (reference_file(ED_BLADE), reference_file(BD_BLADE)) else {
        return None;
    };
    let blade = read_elastodyn_blade(ed).unwrap();
    let bd = read_beamdyn_blade(bd).unwrap();
    let stations =
        elastodyn_blade_stations(&blade, BLADE_LENGTH, MissingBladeProperties::BeamDyn(&bd))
            .unwrap();
    Some((blade, BeamMember::from_stations(&stations, refine).unwrap()))
}

#[test]
fn nrel5mw_blade_frequencies() {
    let Some((blade, member)) = ed_blade_member(2) else {
        return;
    };
    let (_, fine) = ed_blade_member(4).unwrap();
    let r = 1.0; // m: torsion amplitude scale for the classification
    let list = classified(&member, 12, r);
    let list_fine = classified(&fine, 12, r);
    println!("ElastoDyn blade (EA, GJ, inertias from BeamDyn), clamped, non-rotating:");
    for (k, f) in &list {
        println!("  {k:?}: {f:.4} Hz");
    }
    let flap1 = nth(&list, Kind::Flap, 0);
    let edge1 = nth(&list, Kind::Edge, 0);
    let flap2 = nth(&list, Kind::Flap, 1);
    // Mesh convergence: 96 vs 192 elements.
    for (kind, n) in [
        (Kind::Flap, 0),
        (Kind::Edge, 0),
        (Kind::Flap, 1),
        (Kind::Edge, 1),
        (Kind::Torsion, 0),
    ] {
        let (a, b) = (nth(&list, kind, n), nth(&list_fine, kind, n));
        println!(
            "  {kind:?} {}: 96 el. {a:.5} Hz, 192 el. {b:.5} Hz ({:+.1e})",
            n + 1,
            a / b - 1.0
        );
        assert!((a / b - 1.0).abs() < 1e-3);
    }
    let r_flap1 = rayleigh_hz(&blade, blade.flap_mode_1.unwrap(), true);
    let r_edge1 = rayleigh_hz(&blade, blade.edge_mode_1.unwrap(), false);
    let r_flap2 = rayleigh_hz(&blade, blade.flap_mode_2.unwrap(), true);
    println!(
        "  Rayleigh quotients of the ElastoDyn polynomials: flap1 {r_flap1:.4}, edge1 {r_edge1:.4}, flap2 {r_flap2:.4} Hz"
    );
    println!(
        "  FE / Rayleigh - 1: flap1 {:+.2e}, edge1 {:+.2e}, flap2 {:+.2e}",
        flap1 / r_flap1 - 1.0,
        edge1 / r_edge1 - 1.0,
        flap2 / r_flap2 - 1.0
    );
    println!(
        "  parked OpenFAST (ElastoDyn, on the barge): collective flap 0.6982, collective edge 1.0445 Hz"
    );
    println!(
        "  FE / parked - 1: flap1 {:+.2e}, edge1 {:+.2e}",
        flap1 / 0.6982 - 1.0,
        edge1 / 1.0445 - 1.0
    );
    // The Rayleigh quotient bounds the lowest frequency from above; ElastoDyn's flap polynomials
    // move along x only, the FE flap modes also move edgewise through the structural twist,
    // hence lower. Measured: flap1 -2.4 %, flap2 -2.9 %, edge1 -0.19 %.
    assert!(
        flap1 < r_flap1,
        "flap1 {flap1} above its Rayleigh bound {r_flap1}"
    );
    assert!(
        (flap1 / r_flap1 - 1.0).abs() < 0.06,
        "flap1 {flap1} vs {r_flap1}"
    );
    assert!(
        (flap2 / r_flap2 - 1.0).abs() < 0.06,
        "flap2 {flap2} vs {r_flap2}"
    );
    assert!(
        (edge1 / r_edge1 - 1.0).abs() < 0.006,
        "edge1 {edge1} vs {r_edge1}"
    );
    // The coupled parked turbine (tower and barge flexible, so not a clamped root): within
    // 3-4 % (measured flap -3.0 %, edge +3.9 %).
    assert!((flap1 / 0.6982 - 1.0).abs() < 0.08 && (edge1 / 1.0445 - 1.0).abs() < 0.08);
}

#[test]
fn elastodyn_and_beamdyn_blades_differ_only_by_the_mass_factor() {
    // Same stiffness tables; the ElastoDyn mass is the BeamDyn one times AdjBlMs = 1.04536 and
    // our conversion scales the BeamDyn inertias by the same ratio, so every frequency must
    // scale by 1 / sqrt(1.04536): a cross-check of both readers, twist and units included.
    // ElastoDyn blades are shear-rigid, so the BeamDyn blade's shear rigidities (K11, K22) are
    // set aside here; `beamdyn_shear_flexibility_lowers_the_blade_frequencies` checks them.
    let Some((blade, member)) = ed_blade_member(2) else {
        return;
    };
    let (Some(p), Some(b)) = (reference_file(BD_PRIMARY), reference_file(BD_BLADE)) else {
        return;
    };
    let stations = beamdyn_blade_stations(
        &read_beamdyn_primary(p).unwrap(),
        &read_beamdyn_blade(b).unwrap(),
    )
    .unwrap();
    let shear_rigid: Vec<BeamStation> = stations
        .iter()
        .map(|s| BeamStation {
            z: s.z,
            section: BeamSection {
                shear_stiffness: [0.0; 2],
                ..s.section
            },
        })
        .collect();
    let bd_member = BeamMember::from_stations(&shear_rigid, 2).unwrap();
    let ed = member.modes(Supports::CANTILEVER, 10).unwrap();
    let bd = bd_member.modes(Supports::CANTILEVER, 10).unwrap();
    let factor = blade.mass_factor.sqrt();
    for k in 0..10 {
        let ratio = ed.frequencies_hz[k] * factor / bd.frequencies_hz[k];
        println!(
            "mode {}: ElastoDyn blade {:.5} Hz, BeamDyn blade {:.5} Hz, scaled ratio {ratio:.9}",
            k + 1,
            ed.frequencies_hz[k],
            bd.frequencies_hz[k]
        );
        // Measured |ratio - 1| <= 1e-9.
        assert!((ratio - 1.0).abs() < 1e-7, "mode {}: {ratio}", k + 1);
    }
}

fn rna_about_tower_top() -> MassProperties {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/structure.toml");
    let input: TurbineMassInput = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mass = input.assemble().unwrap();
    let mut rna = mass.nacelle.combine(&mass.hub);
    for b in &mass.blades {
        rna = rna.combine(b);
    }
    rna
}

#[test]
fn nrel5mw_tower_with_top_mass() {
    let Some(path) = reference_file(ED_TOWER) else {
        return;
    };
    let tower = read_elastodyn_tower(path).unwrap();
    let stations: Vec<BeamStation> =
        elastodyn_tower_stations(&tower, TOWER_HEIGHT, &TowerMaterial::NREL_5MW_STEEL).unwrap();
    let mut member = BeamMember::from_stations(&stations, 4).unwrap();
    let rna = rna_about_tower_top();
    println!(
        "RNA: {:.1} kg, CM {:?} (platform frame)",
        rna.mass, rna.center_of_mass
    );
    let top = member.n_nodes() - 1;
    let top_position = nalgebra::Vector3::new(0.0, 0.0, TOWER_HEIGHT);
    member
        .attach_rigid_body(top, rigid_body_mass_matrix(&rna, &top_position))
        .unwrap();
    let list = classified(&member, 8, 3.0);
    println!("Tower on a rigid base with the rigid RNA:");
    for (k, f) in &list {
        println!("  {k:?}: {f:.4} Hz");
    }
    let fa1 = nth(&list, Kind::Flap, 0); // along x: fore-aft
    let ss1 = nth(&list, Kind::Edge, 0); // along y: side-to-side
    // Rayleigh quotients of ElastoDyn's tower polynomials with the RNA carried rigidly at the
    // top (its CM `d` above and `c` downwind of the top; parallel-axis inertia): upper bounds.
    let d = rna.center_of_mass - top_position;
    let j = rna.inertia_about_cm;
    let rayleigh = |coeffs: [f64; 5], ei_of: &dyn Fn(usize) -> f64, j_own: f64, lateral: f64| {
        let xs: Vec<f64> = tower.stations.iter().map(|s| s.height_fraction).collect();
        let interp = |v: &dyn Fn(usize) -> f64, x: f64| {
            let i = xs.partition_point(|&a| a < x).clamp(1, xs.len() - 1);
            let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            v(i - 1) + t * (v(i) - v(i - 1))
        };
        let n = 20_000;
        let (mut k, mut m) = (0.0, 0.0);
        for i in 0..=n {
            let x = i as f64 / n as f64;
            let w = if i == 0 || i == n { 0.5 } else { 1.0 } / n as f64 * TOWER_HEIGHT;
            let phi: f64 = (0..5).map(|q| coeffs[q] * x.powi(q as i32 + 2)).sum();
            let phi2: f64 = (0..5)
                .map(|q| {
                    let p = q as i32 + 2;
                    coeffs[q] * (p * (p - 1)) as f64 * x.powi(p - 2)
                })
                .sum::<f64>()
                / TOWER_HEIGHT.powi(2);
            k += interp(ei_of, x) * phi2 * phi2 * w;
            m += interp(&|i| tower.stations[i].mass_density, x) * phi * phi * w;
        }
        let tip: f64 = coeffs.iter().sum();
        let slope: f64 = (0..5).map(|q| coeffs[q] * (q + 2) as f64).sum::<f64>() / TOWER_HEIGHT;
        m += rna.mass * (tip + d.z * slope).powi(2)
            + (j_own + rna.mass * lateral * lateral) * slope * slope;
        (k / m).sqrt() / (2.0 * PI)
    };
    let r_fa1 = rayleigh(
        tower.fore_aft_mode_1.unwrap(),
        &|i| tower.stations[i].fore_aft_stiffness,
        j[(1, 1)],
        d.x,
    );
    let r_ss1 = rayleigh(
        tower.side_side_mode_1.unwrap(),
        &|i| tower.stations[i].side_side_stiffness,
        j[(0, 0)],
        d.y,
    );
    println!("  FA1 {fa1:.4} Hz (Rayleigh bound {r_fa1:.4}), SS1 {ss1:.4} Hz (bound {r_ss1:.4})");
    println!(
        "  vs NREL ~0.32 Hz: FA1 {:+.2e}, SS1 {:+.2e}; vs Table 9-1 FAST 0.3240 / 0.3120: {:+.2e} / {:+.2e}",
        fa1 / 0.32 - 1.0,
        ss1 / 0.32 - 1.0,
        fa1 / 0.3240 - 1.0,
        ss1 / 0.3120 - 1.0
    );
    // Measured: FA1 3.2 % and SS1 0.8 % below the bounds (ElastoDyn's polynomials were fitted
    // for a slightly different top inertia; any admissible shape gives an upper bound).
    assert!(fa1 < r_fa1 && ss1 < r_ss1);
    assert!((fa1 / r_fa1 - 1.0).abs() < 0.06 && (ss1 / r_ss1 - 1.0).abs() < 0.03);
    // "Around 0.32 Hz" (NREL); measured +0.7 % (FA) and -0.06 % (SS).
    assert!((fa1 / 0.32 - 1.0).abs() < 0.03 && (ss1 / 0.32 - 1.0).abs() < 0.03);
}

/// Least-squares slope of `x` on `y` (both centred).
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    sxy / syy
}

#[test]
fn twist_sign_matches_the_beamdyn_rotating_blade() {
    // In the BeamDyn run of `rotating_blade_gravity` (12.1 rpm, gravity only) the 1P edgewise
    // tip deflection drags a flapwise one through the structural twist; the 1P forcing is far
    // below the first flap mode, so the flap/edge ratio is nearly the static one. Our static
    // response to an edgewise load proportional to the mass must have the same sign (this
    // fixes twist = -StrcTwst); its size differs somewhat because the reference spins
    // (centrifugal stiffening, stronger in flap).
    let (Some(p), Some(b), Some(out)) = (
        reference_file(BD_PRIMARY),
        reference_file(BD_BLADE),
        reference_file("openfast/rotating_blade_gravity/rotating_blade_gravity_BD.out.gz"),
    ) else {
        return;
    };
    // The reference output through the project's one `.out` reader.
    let bd = fwt_core::openfast_out::read_openfast_out(&out).unwrap();
    let column = |n: &str| bd.channel(n).unwrap_or_else(|| panic!("no channel {n}"));
    let (time, x, y) = (column("Time"), column("B1TipTDxr"), column("B1TipTDyr"));
    let (mut flap, mut edge) = (Vec::new(), Vec::new());
    for k in 0..time.len() {
        if time[k] >= 20.0 {
            flap.push(x[k]);
            edge.push(y[k]);
        }
    }
    let reference = slope(&flap, &edge);

    let stations = beamdyn_blade_stations(
        &read_beamdyn_primary(p).unwrap(),
        &read_beamdyn_blade(b).unwrap(),
    )
    .unwrap();
    let member = BeamMember::from_stations(&stations, 1).unwrap();
    let per_length: Vec<[f64; 6]> = stations
        .iter()
        .map(|s| [0.0, s.section.mass_per_length * 9.80665, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let loads = member.nodal_loads_from_distributed(&per_length).unwrap();
    let u = member
        .static_deflection(Supports::CANTILEVER, &loads)
        .unwrap();
    let tip = 6 * (member.n_nodes() - 1);
    let ours = u[tip] / u[tip + 1];
    println!(
        "flap/edge tip ratio: BeamDyn rotating (t >= 20 s) {reference:+.4}, static clamped blade {ours:+.4}"
    );
    println!(
        "static tip deflection under 1 g edgewise: edge {:.4} m, flap {:.4} m",
        u[tip + 1],
        u[tip]
    );
    assert!(
        reference < 0.0 && ours < 0.0,
        "signs: reference {reference}, ours {ours}"
    );
    // Measured -0.199 vs -0.176 (ratio 1.13); with twist = +StrcTwst the sign would flip.
    let r = ours / reference;
    assert!((0.9..1.4).contains(&r), "ratio {r}");
}
