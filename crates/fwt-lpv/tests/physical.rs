//! The gray-box LPV model (thesis 4.2.2.3, 4.3.2.3): structure of Eq. 4.34 and one T for every
//! pose in the shipped models, stability, recovery of a synthetic physical family, and the
//! `lpv_physical` free roll against the nonlinear convolution.

use faer::Mat;
use fwt_core::metrics::nrmse;
use fwt_ident::C64;
use fwt_lpv::body::{RollModel, Variant, simulate};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::models::GridModels;
use fwt_lpv::physical::{
    FamilySettings, FitSettings, PhysicalModels, PoseResponse, SensorLayout, build_family,
};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn case_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/van_daalen")
}

fn grid_models() -> &'static GridModels {
    static M: OnceLock<GridModels> = OnceLock::new();
    M.get_or_init(|| GridModels::load(&case_dir().join("models.json")).expect("models.json"))
}

fn physical() -> &'static PhysicalModels {
    static M: OnceLock<PhysicalModels> = OnceLock::new();
    M.get_or_init(|| {
        PhysicalModels::load(&case_dir().join("models_physical.json"))
            .expect("cases/van_daalen/models_physical.json")
    })
}

#[test]
fn lpv_physical_from_20_deg_follows_the_nonlinear_convolution() {
    let g = grid_models();
    let theta0 = 20f64.to_radians();
    let reference = simulate(
        RollModel::new(g, Variant::NonlinearConv, OutOfGrid::Clamp, 0.01, 30.0).unwrap(),
        theta0,
        60.0,
        &|_| 0.0,
    )
    .unwrap();
    for fam in &physical().families {
        let m = RollModel::physical(g, fam, OutOfGrid::Clamp, 0.01, 30.0).unwrap();
        let tr = simulate(m, theta0, 60.0, &|_| 0.0).unwrap();
        let e = nrmse(&tr.pitch, &reference.pitch);
        println!("n = {}: NRMSE {e:.4}", fam.n_states());
        assert!(e < 0.05, "n = {}: NRMSE {e}", fam.n_states());
    }
}

/// A known physical family (1 free-surface and 1 far-field sensor, n = 3) with the structure
/// of Eq. 4.34, varying with θ.
fn synthetic(theta: f64) -> (Mat<f64>, [f64; 3], [f64; 3], f64) {
    let a = Mat::from_fn(3, 3, |i, j| {
        [
            [0.0, 1.0, 0.0],
            [-(2.0 + 3.0 * theta), -0.4 - theta, 0.5],
            [0.3, 0.2 + theta, -1.2 - 2.0 * theta],
        ][i][j]
    });
    let b = [0.0, 1.0 + theta, 0.5 - theta];
    let c3 = [100.0, 300.0 * (1.0 + theta), -200.0];
    (a, b, c3, 0.02 + 0.1 * theta)
}

fn synthetic_response(layout: &SensorLayout, theta: f64, omegas: &[f64]) -> PoseResponse {
    let (a, b, c3, d) = synthetic(theta);
    let m = fwt_ident::StateSpace::new(
        a,
        Mat::from_fn(3, 1, |i, _| b[i]),
        Mat::from_fn(3, 3, |i, j| match i {
            0 => [1.0, 0.0, 0.0][j],
            1 => [0.0, 0.0, 1.0][j],
            _ => c3[j],
        }),
        Mat::from_fn(3, 1, |i, _| if i == 1 { d } else { 0.0 }),
    )
    .unwrap();
    let k: Vec<Mat<C64>> = omegas.iter().map(|&w| m.freq_response(w)).collect();
    PoseResponse {
        pitch: theta,
        omegas: omegas.to_vec(),
        points: layout.points(),
        potentials: k.iter().map(|k| vec![k[(0, 0)], k[(1, 0)]]).collect(),
        kr: k.iter().map(|k| k[(2, 0)]).collect(),
        lambda_inf: 0.0,
    }
}

#[test]
fn fit_recovers_a_synthetic_physical_family() {
    let layout = SensorLayout {
        theta_ref: 0.05,
        free_surface: vec![3.0],
        far_field: vec![[7.0, -2.0]],
        free_surface_scale: 1e3,
        far_field_scale: 1.67e3,
        inputs: None,
    };
    let omegas: Vec<f64> = (1..=60).map(|k| 0.2 * k as f64).collect();
    let thetas: Vec<f64> = (0..9).map(|i| -0.2 + 0.05 * i as f64).collect();
    for &t in &thetas {
        let (a, ..) = synthetic(t);
        let ev = a.eigenvalues().unwrap();
        assert!(
            ev.iter().all(|z| z.re < -0.1),
            "synthetic model at {t} not stable"
        );
    }
    let responses: Vec<PoseResponse> = thetas
        .iter()
        .map(|&t| synthetic_response(&layout, t, &omegas))
        .collect();
    // Eq. 4.40 as written (no smoothness penalty): the physical matrices themselves come back,
    // because the sensor outputs fix the basis.
    let settings = FamilySettings {
        fit: FitSettings {
            smoothness: 0.0,
            max_iterations: 200,
            tolerance: 1e-14,
            ..FitSettings::default()
        },
        max_kr_error: 0.2,
        max_pitch: 1.0,
    };
    let fam = build_family(&layout, &responses, None, &settings).unwrap();
    assert_eq!(fam.pitches.len(), thetas.len());
    for (i, &t) in thetas.iter().enumerate() {
        let (a, b, c3, d) = synthetic(t);
        let p = fam.physical_at(i).unwrap();
        let mut worst: f64 = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                worst = worst.max((p.a[r][c] - a[(r, c)]).abs());
            }
            worst = worst.max((p.b[r] - b[r]).abs());
            worst = worst.max((p.c[r] - c3[r]).abs() / 300.0);
        }
        assert!(
            worst < 1e-5,
            "theta {t}: physical matrices off by {worst:.2e}"
        );
        assert!((fam.far_field_feedthrough[i][0] - d).abs() < 1e-7);
        let fit = &fam.fits[i];
        assert!(fit.kr_error < 1e-6 && fit.free_surface_error < 1e-6 && fit.far_field_error < 1e-6);
    }
    // With the default smoothness penalty the input-output behaviour is still recovered closely.
    let penalised = build_family(
        &layout,
        &responses,
        None,
        &FamilySettings {
            fit: FitSettings::default(),
            ..settings
        },
    )
    .unwrap();
    let worst = penalised
        .fits
        .iter()
        .map(|f| f.kr_error.max(f.free_surface_error).max(f.far_field_error))
        .fold(0.0, f64::max);
    println!("synthetic family, default smoothness: worst relative FRF error {worst:.2e}");
    assert!(worst < 1e-2, "worst relative FRF error {worst}");
}

fn max_real_pole(m: &fwt_lpv::local::MatrixTriple) -> f64 {
    m.to_model()
        .unwrap()
        .poles()
        .unwrap()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn shipped_gray_box_models_have_the_structure_of_eq_4_34_with_one_t() {
    for fam in &physical().families {
        let (n, f) = (fam.n_states(), fam.layout.n_fs());
        let t = fam.t_matrix();
        assert!(
            fam.pitches
                .iter()
                .any(|p| (p - fam.layout.theta_ref).abs() < 1e-9),
            "θ_ref is a kept node"
        );
        for (i, opt) in fam.optimised.iter().enumerate() {
            let a = Mat::from_fn(n, n, |r, c| opt.a[r][c]);
            let b = Mat::from_fn(n, 1, |r, _| opt.b[r]);
            // The constraints of Eq. 4.40 with the one T: C1,ref A = C1,ref Â_ref (= T2) and
            // C1,ref B = 0, i.e. the first block rows of T A T⁻¹ and T B are [0 I 0] and 0.
            let ta = &t * &a;
            let tb = &t * &b;
            let scale = ta.norm_l2().max(1e-300);
            for r in 0..f {
                for c in 0..n {
                    assert!(
                        (ta[(r, c)] - t[(f + r, c)]).abs() < 1e-8 * scale,
                        "n = {n}, pitch {:.1} deg: (T1 A)[{r},{c}] = {} but T2 = {}",
                        fam.pitches[i].to_degrees(),
                        ta[(r, c)],
                        t[(f + r, c)]
                    );
                }
                assert!(tb[(r, 0)].abs() < 1e-8 * tb.norm_l2(), "T1 B != 0");
            }
            // And in the physical coordinates themselves.
            let p = fam.physical_at(i).unwrap();
            let pa = p.a.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
            for r in 0..f {
                for c in 0..n {
                    let want = if c == f + r { 1.0 } else { 0.0 };
                    assert!((p.a[r][c] - want).abs() < 1e-6 * pa.max(1.0));
                }
            }
        }
    }
}

#[test]
fn every_kept_gray_box_model_and_every_cell_midpoint_is_stable() {
    for fam in &physical().families {
        for (i, m) in fam.optimised.iter().enumerate() {
            let re = max_real_pole(m);
            assert!(
                re < -fam_margin(),
                "n = {}, {:.1} deg: pole real part {re}",
                fam.n_states(),
                fam.pitches[i].to_degrees()
            );
            if let Some(next) = fam.optimised.get(i + 1) {
                let mid = fwt_lpv::local::MatrixTriple {
                    a: m.a
                        .iter()
                        .zip(&next.a)
                        .map(|(r, s)| r.iter().zip(s).map(|(x, y)| 0.5 * (x + y)).collect())
                        .collect(),
                    b: m.b
                        .iter()
                        .zip(&next.b)
                        .map(|(x, y)| 0.5 * (x + y))
                        .collect(),
                    c: m.c
                        .iter()
                        .zip(&next.c)
                        .map(|(x, y)| 0.5 * (x + y))
                        .collect(),
                };
                let re = max_real_pole(&mid);
                assert!(
                    re < 0.0,
                    "n = {}: midpoint {:.2} deg unstable ({re})",
                    fam.n_states(),
                    0.5 * (fam.pitches[i] + fam.pitches[i + 1]).to_degrees()
                );
            }
        }
        // The fit report agrees with the stored models.
        for f in fam.fits.iter().filter(|f| f.kept) {
            assert!(f.spectral_abscissa < 0.0);
        }
    }
}

fn fam_margin() -> f64 {
    FitSettings::default().stability_margin * 0.999
}

#[test]
fn lpv_physical_case_is_assembled_and_bad_keys_are_refused() {
    use fwt_lpv::case::{Environment, assemble};
    let env = Environment {
        gravity: 9.81,
        water_density: 1000.0,
        water_depth: 10.0,
    };
    let dir = case_dir();
    let text = std::fs::read_to_string(dir.join("lpv_physical.toml")).unwrap();
    let case: toml::Table = text.parse().unwrap();
    let body = case["body2d"].as_table().unwrap().clone();
    assert_eq!(body["variant"].as_str(), Some("lpv_physical"));
    assert_eq!(case["initial"]["pitch"].as_float(), Some(20.0));
    let q0 = [0.0, 0.0, 0.0, 0.0, 20f64.to_radians(), 0.0];
    let a = assemble(&body, &dir, q0, &env, 0.01).unwrap();
    assert_eq!(a.subsystems[0].states().len(), 8);
    for n in physical().families.iter().map(|f| f.n_states()) {
        let mut b = body.clone();
        b.insert("states".into(), toml::Value::Integer(n as i64));
        let a = assemble(&b, &dir, q0, &env, 0.01).unwrap();
        assert_eq!(a.subsystems[0].states().len(), n);
    }
    let mut b = body.clone();
    b.insert("states".into(), toml::Value::Integer(10));
    let e = assemble(&b, &dir, q0, &env, 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("states") && e.contains("10"), "{e}");
    let mut b = body.clone();
    b.insert("variant".into(), toml::Value::String("lpv_balanced".into()));
    let e = assemble(&b, &dir, q0, &env, 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("only used by"), "{e}");
    let mut b = body.clone();
    b.insert(
        "physical_models".into(),
        toml::Value::String("missing.json".into()),
    );
    let e = assemble(&b, &dir, q0, &env, 0.01)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("build_van_daalen_physical"), "{e}");
}

/// Relative distance between the Kr responses of two models over the BEM frequencies.
fn kr_distance(
    a: &fwt_lpv::local::MatrixTriple,
    b: &fwt_lpv::local::MatrixTriple,
    w: &[f64],
) -> f64 {
    let (ma, mb) = (a.to_model().unwrap(), b.to_model().unwrap());
    let (mut num, mut den) = (0.0, 0.0);
    for &x in w {
        let (ka, kb) = (ma.freq_response(x)[(0, 0)], mb.freq_response(x)[(0, 0)]);
        num += (ka - kb).norm_sqr();
        den += 0.5 * (ka.norm_sqr() + kb.norm_sqr());
    }
    (num / den).sqrt()
}

#[test]
fn gray_box_kr_is_mirror_symmetric_in_pitch() {
    // The section is symmetric about x = 0, so Kr(θ) = Kr(−θ) (thesis Fig. 4.10, 4.21); the
    // gray-box models of ±θ are fitted along different continuation paths, so this is a check
    // of the fits, not of their construction.
    let omegas = &grid_models().locals[0].omegas;
    for fam in &physical().families {
        let mut worst: (f64, f64) = (0.0, 0.0);
        for (i, &p) in fam.pitches.iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            if let Some(j) = fam.pitches.iter().position(|q| (q + p).abs() < 1e-9) {
                let d = kr_distance(&fam.optimised[i], &fam.optimised[j], omegas);
                if d > worst.0 {
                    worst = (d, p.to_degrees());
                }
                // Both fit the (symmetric) BEM Kr within their fit errors, so they cannot be
                // further apart than about the sum of the two.
                let err = |x: f64| {
                    fam.fits
                        .iter()
                        .find(|f| (f.pitch - x).abs() < 1e-9)
                        .unwrap()
                        .kr_error
                };
                let bound = 1.25 * (err(p) + err(-p));
                assert!(
                    d <= bound,
                    "n = {}: Kr(±{:.1} deg) differ by {d:.3}, fit errors allow {bound:.3}",
                    fam.n_states(),
                    p.to_degrees()
                );
            }
        }
        println!(
            "n = {}: worst Kr(θ) vs Kr(−θ) {:.4} at {:.1} deg",
            fam.n_states(),
            worst.0,
            worst.1
        );
    }
    // The BEM data themselves are symmetric to well below the fit errors.
    let g = grid_models();
    for (i, &p) in g.pitches.iter().enumerate() {
        if let Some(j) = g.pitches.iter().position(|q| (q + p).abs() < 1e-9) {
            let (a, b) = (
                g.locals[i].radiation_response(),
                g.locals[j].radiation_response(),
            );
            let num: f64 = a.iter().zip(&b).map(|(x, y)| (x - y).norm_sqr()).sum();
            let den: f64 = a.iter().map(|x| x.norm_sqr()).sum();
            assert!(
                (num / den).sqrt() < 0.01,
                "BEM Kr at ±{} deg",
                p.to_degrees()
            );
        }
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let layout = SensorLayout::table_4_1(8).unwrap();
    assert!(SensorLayout::table_4_1(10).is_err());
    let mut no_fs = layout.clone();
    no_fs.free_surface.clear();
    assert!(no_fs.validate().is_err());
    let omegas: Vec<f64> = (1..=10).map(|k| 0.5 * k as f64).collect();
    let mut r = PoseResponse {
        pitch: 0.0,
        omegas: omegas.clone(),
        points: layout.points(),
        potentials: vec![vec![C64::new(0.0, 0.0); 6]; 10],
        kr: vec![C64::new(0.0, 0.0); 9],
        lambda_inf: 0.0,
    };
    assert!(r.augmented(&layout).is_err());
    r.kr.push(C64::new(0.0, 0.0));
    r.points[0][0] = 1.5; // a sensor the BEM did not evaluate
    assert!(r.augmented(&layout).is_err());
    let s = FamilySettings {
        fit: FitSettings::default(),
        max_kr_error: 0.2,
        max_pitch: 1.0,
    };
    assert!(build_family(&layout, &[], None, &s).is_err());
    assert!(physical().families[0].physical_at(10_000).is_err());
    let m = PhysicalModels::load(Path::new("/nonexistent/models_physical.json"));
    assert!(m.is_err());
}
