//! The frequency sweep of thesis 4.3.3 and the raw-basis pitfall of 4.2.2.1 on the shipped van
//! Daalen models: the statics behind the partly-nonlinear model (exact hydrostatics, the wide
//! grid), its hardening bistability, the radiation moment of the simulator, and LPV on the
//! real Jordan bases of the identification.

use fwt_core::metrics::nrmse;
use fwt_lpv::analysis::{SweepSettings, clustered_frequencies, frequency_sweep_settled};
use fwt_lpv::body::{RollModel, Simulator, Variant};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::models::GridModels;
use std::path::Path;
use std::sync::OnceLock;

fn shipped() -> &'static GridModels {
    static M: OnceLock<GridModels> = OnceLock::new();
    M.get_or_init(|| {
        GridModels::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/van_daalen/models.json"),
        )
        .expect("cases/van_daalen/models.json")
    })
}

fn model(m: &GridModels, v: Variant) -> RollModel {
    RollModel::new(m, v, OutOfGrid::Clamp, 0.01, 30.0).unwrap()
}

/// Submerged area (m²) and buoyancy moment magnitude ρ g A |x_B| (N m/m) about the CG of the
/// 4 m x 2 m section with 0.25 m corner arcs (`per_arc` chords each), CG on the waterline,
/// rolled by `theta` (rad): the polygon clipped at z = 0 by its own Sutherland-Hodgman pass.
fn exact_hydrostatics(theta: f64, per_arc: usize) -> (f64, f64) {
    let (w, h, r) = (4.0, 2.0, 0.25);
    let mut pts = Vec::new();
    for (cx, cz, a0) in [
        (w / 2.0 - r, -h / 2.0 + r, -90.0f64),
        (w / 2.0 - r, h / 2.0 - r, 0.0),
        (-w / 2.0 + r, h / 2.0 - r, 90.0),
        (-w / 2.0 + r, -h / 2.0 + r, 180.0),
    ] {
        for k in 0..=per_arc {
            let a = (a0 + 90.0 * k as f64 / per_arc as f64).to_radians();
            let (x, z) = (cx + r * a.cos(), cz + r * a.sin());
            pts.push((
                x * theta.cos() + z * theta.sin(),
                -x * theta.sin() + z * theta.cos(),
            ));
        }
    }
    let mut wet = Vec::new();
    for i in 0..pts.len() {
        let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
        if p.1 <= 0.0 {
            wet.push(p);
        }
        if (p.1 <= 0.0) != (q.1 <= 0.0) {
            let s = p.1 / (p.1 - q.1);
            wet.push((p.0 + s * (q.0 - p.0), 0.0));
        }
    }
    let (mut area, mut mx) = (0.0, 0.0);
    for i in 0..wet.len() {
        let (p, q) = (wet[i], wet[(i + 1) % wet.len()]);
        let c = p.0 * q.1 - q.0 * p.1;
        area += 0.5 * c;
        mx += (p.0 + q.0) * c / 6.0;
    }
    (area, 1000.0 * 9.81 * mx.abs())
}

#[test]
fn buoyancy_moment_is_the_exact_hydrostatic_moment_of_the_rounded_section() {
    let m = shipped();
    let w = m.statics_wide.as_ref().expect("wide statics");
    assert!(w.pitches.last().unwrap().to_degrees() > 29.9);
    let (a0, _) = exact_hydrostatics(0.0, 400);
    for (&p, v) in w.pitches.iter().zip(&w.values) {
        let (area, moment) = exact_hydrostatics(p, 400);
        // Point symmetry about the CG on the waterline: the same displacement at every roll,
        // the deck edge and the bilge corner crossing the waterline included (beyond 20.6 deg).
        assert!((area - a0).abs() < 1e-9 * a0, "{p}: area {area} vs {a0}");
        if p.abs() < 1e-9 {
            assert!(v[1].abs() < 1e-6);
            continue;
        }
        // Restoring; the BEM section has 6 chords per corner arc: the same polygon's moment to
        // round-off, and the exact arcs' to the chord error (< 0.1% up to 30 deg).
        let chords = exact_hydrostatics(p, 6).1;
        assert!(
            v[1] * p < 0.0,
            "{:.1} deg: Fb {} not restoring",
            p.to_degrees(),
            v[1]
        );
        assert!(
            (v[1].abs() - chords).abs() < 1e-6 * chords,
            "{:.1} deg: Fb {} vs 6-chord polygon {chords}",
            p.to_degrees(),
            v[1]
        );
        assert!(
            (v[1].abs() - moment).abs() < 1.5e-3 * moment,
            "{:.1} deg: Fb {} vs exact {moment}",
            p.to_degrees(),
            v[1]
        );
        // K55 is dFb/dθ of the same polygon (central difference).
        let d = 1e-5;
        let k = (exact_hydrostatics(p + d, 6).1 - exact_hydrostatics(p - d, 6).1).abs() / (2.0 * d);
        assert!(
            (v[2] - k).abs() < 1e-3 * k,
            "{:.1} deg: K55 {} vs {k}",
            p.to_degrees(),
            v[2]
        );
    }
}

#[test]
fn partly_nonlinear_statics_beyond_the_radiation_grid_come_from_the_wide_grid() {
    let m = shipped();
    let edge = m.pitches.last().unwrap().to_degrees();
    assert!(edge < 20.0, "radiation grid ends at {edge} deg");
    let mut pn = model(m, Variant::PartlyNonlinearConv);
    let (_, fb_edge) = pn.inertia_and_buoyancy(edge.to_radians()).unwrap();
    let (mass_edge, _) = pn.inertia_and_buoyancy(edge.to_radians()).unwrap();
    for deg in [22.0f64, 25.0, 27.5, 29.75] {
        let (mass, fb) = pn.inertia_and_buoyancy(deg.to_radians()).unwrap();
        let exact = exact_hydrostatics(deg.to_radians(), 400).1;
        assert!(
            (fb.abs() - exact).abs() < 1.5e-3 * exact,
            "{deg} deg: Fb {fb} vs {exact}"
        );
        assert!(
            fb.abs() > 1.1 * fb_edge.abs(),
            "{deg} deg: Fb {fb} clamped?"
        );
        // λ∞ falls as the bilge corner leaves the water (thesis Fig. 4.8, 4.9).
        assert!(mass < mass_edge, "{deg} deg: Iv + λ∞ {mass} vs {mass_edge}");
    }
    assert_eq!(pn.clamped_count(), 0);
    pn.inertia_and_buoyancy(31f64.to_radians()).unwrap();
    assert!(
        pn.clamped_count() > 0,
        "beyond the statics grid must be counted"
    );
}

#[test]
fn clustered_frequencies_span_the_thesis_range_with_a_fine_band() {
    let f = clustered_frequencies(0.0608, 0.5556, 0.28, 0.33, 21, 40).unwrap();
    assert_eq!(f.len(), 40);
    assert!((f[0] - 0.0608).abs() < 1e-12 && (f[39] - 0.5556).abs() < 1e-12);
    assert!(f.windows(2).all(|w| w[1] > w[0]));
    let inside: Vec<f64> = f
        .iter()
        .copied()
        .filter(|&x| (0.28 - 1e-12..=0.33 + 1e-12).contains(&x))
        .collect();
    assert_eq!(inside.len(), 21);
    assert!(
        inside
            .windows(2)
            .all(|w| (w[1] - w[0] - 0.0025).abs() < 1e-12)
    );
    assert!(clustered_frequencies(0.3, 0.5, 0.28, 0.33, 21, 40).is_err());
}

#[test]
fn partly_nonlinear_model_is_bistable_above_the_linear_resonance_and_the_linear_model_is_not() {
    // Hardening buoyancy: swept up, the response climbs the upper branch past the linear
    // resonance (0.294 Hz); swept down from above, it stays on the lower branch. At 0.31 Hz both
    // are steady states of the same model; the linear model has one.
    let m = shipped();
    let settings = SweepSettings {
        settle_periods: 40,
        settle_seconds: 150.0,
        measure_periods: 3,
    };
    let up = [0.2975, 0.3, 0.3025, 0.305, 0.3075, 0.31];
    let down = [0.32, 0.315, 0.31];
    let at = |v: Variant, fs: &[f64]| {
        let s = frequency_sweep_settled(model(m, v), fs, 2000.0, 500.0, &settings).unwrap();
        let last = s.last().unwrap();
        assert!(last.drift < 0.01, "{}: not settled", v.name());
        last.amplitude.to_degrees()
    };
    let (hi, lo) = (
        at(Variant::PartlyNonlinearConv, &up),
        at(Variant::PartlyNonlinearConv, &down),
    );
    assert!(
        hi > 2.0 * lo && hi > 20.0,
        "partly nonlinear at 0.31 Hz: {hi} deg (up) vs {lo} deg (down)"
    );
    let (hl, ll) = (
        at(Variant::LinearSs, &up[4..]),
        at(Variant::LinearSs, &down[1..]),
    );
    assert!((hl - ll).abs() < 0.01 * ll, "linear: {hl} vs {ll}");
}

/// θ and Fr every step from rest at `theta0`, free.
fn run(m: &GridModels, v: Variant, theta0: f64, duration: f64) -> (Vec<f64>, Vec<f64>) {
    let mut sim = Simulator::new(model(m, v), theta0);
    let (mut th, mut fr) = (vec![theta0], vec![sim.radiation_moment().unwrap()]);
    for _ in 0..(duration / 0.01) as usize {
        sim.step(&|_| 0.0).unwrap();
        th.push(sim.theta);
        fr.push(sim.radiation_moment().unwrap());
    }
    (th, fr)
}

#[test]
fn radiation_moment_closes_the_equation_of_motion() {
    // (Iv + λ∞) θ̈ = Fb − Fr with θ̈ from central differences of the simulated θ.
    let m = shipped();
    for v in [
        Variant::LinearSs,
        Variant::NonlinearConv,
        Variant::LpvBalanced,
    ] {
        let (th, fr) = run(m, v, 15f64.to_radians(), 10.0);
        let mut mm = model(m, v);
        let peak = fr.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let mut worst: f64 = 0.0;
        for k in 1..th.len() - 1 {
            let acc = (th[k + 1] - 2.0 * th[k] + th[k - 1]) / 1e-4;
            let (mass, fb) = mm.inertia_and_buoyancy(th[k]).unwrap();
            worst = worst.max((fb - mass * acc - fr[k]).abs());
        }
        assert!(
            peak > 100.0 && worst < 0.03 * peak,
            "{}: residual {worst} of peak Fr {peak}",
            v.name()
        );
    }
}

#[test]
fn lpv_on_real_jordan_bases_is_visibly_wrong_and_on_corrected_balanced_bases_is_not() {
    // The identification's post-processing returns each pose in real Jordan form, whose 2x2
    // blocks are rotated by the arbitrary phase of the eigenvectors: not coherent from pose to
    // pose (thesis "LPV-inconsistent"). Interpolating them corrupts Fr and hence θ.
    let m = shipped();
    let jordan = m.raw_real_jordan().unwrap();
    let theta0 = 20f64.to_radians();
    let (rt, rf) = run(m, Variant::NonlinearConv, theta0, 30.0);
    let (bt, bf) = run(m, Variant::LpvBalanced, theta0, 30.0);
    let (jt, jf) = run(m, Variant::LpvRawJordan, theta0, 30.0);
    let (eb, ej) = (nrmse(&bt, &rt), nrmse(&jt, &rt));
    let (fb, fj) = (nrmse(&bf, &rf), nrmse(&jf, &rf));
    assert!(eb < 0.02 && fb < 0.05, "balanced: θ {eb}, Fr {fb}");
    assert!(ej > 0.1 && fj > 0.1, "real Jordan: θ {ej}, Fr {fj}");
    // At every single node the Jordan model is the same system as the raw one (same FRF).
    for (l, (b, _)) in m.locals.iter().zip(&jordan).step_by(13) {
        let a = l.raw.to_model().unwrap();
        for w in [0.5, 2.0, 6.0] {
            let (x, y) = (a.freq_response(w)[(0, 0)], b.freq_response(w)[(0, 0)]);
            assert!((x - y).norm() < 1e-8 * x.norm(), "{}: {x} vs {y}", l.pitch);
        }
    }
}
