//! The shipped gray-box (physical basis) models of the ITI barge,
//! `cases/nrel5mw_itibarge/hydro/barge_lpv_physical.json` (thesis 4.4.1.3): the constraints of
//! Eq. 4.40 with the one T, stability at every kept node and every cell midpoint, the fit
//! errors against the BEM data recomputed here at a few nodes, the kept range.

#![allow(clippy::needless_range_loop)] // index loops over the 3x3 DoF pairs

use faer::Mat;
use fwt_lpv::barge::{BargeModels, lambda_inf};
use fwt_lpv::barge_physical::{BargePhysicalModels, augmented, pose_at, thesis_layout};
use fwt_lpv::physical::SensorLayout;
use std::path::PathBuf;
use std::sync::OnceLock;

fn hydro_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge/hydro")
}

fn models() -> &'static BargePhysicalModels {
    static M: OnceLock<BargePhysicalModels> = OnceLock::new();
    M.get_or_init(|| {
        BargePhysicalModels::load(&hydro_dir().join("barge_lpv_physical.json"))
            .expect("cases/nrel5mw_itibarge/hydro/barge_lpv_physical.json")
    })
}

fn max_real_pole(a: &Mat<f64>) -> f64 {
    a.eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn layout_is_the_thesis_one_with_far_field_sensors_outside_the_bem_domain() {
    let f = &models().family;
    let l: &SensorLayout = &f.layout;
    assert_eq!(
        (l.n_fs(), l.n_ff(), l.n_states(), l.n_inputs()),
        (4, 8, 16, 3)
    );
    assert_eq!(l.free_surface, vec![-28.0, -24.0, 24.0, 28.0]);
    // The BEM truncation lies 5 m beyond the wetted body, whose half-width is at most
    // 20 cos 8° + 4 sin 8° + 2 sin 8° < 20.9 m over the grid: far-field sensors beyond 25.9 m
    // are in the eigenfunction-expansion region at every pose.
    let bem = &models().settings.bem;
    for p in &l.far_field {
        assert!(
            p[0].abs() > 20.9 + bem.truncation_distance,
            "far-field sensor {p:?}"
        );
    }
    assert_eq!(
        models().settings.sensors,
        thesis_layout(l.far_field[7][0]).points()
    );
}

#[test]
fn kept_models_satisfy_eq_4_40_with_one_t_and_are_stable_at_nodes_and_midpoints() {
    let f = &models().family;
    let (n, nf) = (f.n_states(), f.layout.n_fs());
    let t = f.t_matrix();
    let (n3, n5) = (f.xi3.len(), f.xi5.len());
    let margin = f.settings.fit.stability_margin;
    let mut worst_node = f64::NEG_INFINITY;
    let mut worst_mid = f64::NEG_INFINITY;
    for (k, o) in f.optimised.iter().enumerate() {
        let m = o.to_model().unwrap();
        // T1 A_opt = T2 and T1 B_opt = 0 (the first block rows of the physical form).
        let ta = &t * &m.a;
        let tb = &t * &m.b;
        let scale = ta.norm_l2();
        for r in 0..nf {
            for c in 0..n {
                assert!(
                    (ta[(r, c)] - t[(nf + r, c)]).abs() < 1e-8 * scale,
                    "node {k}: (T1 A)[{r},{c}] = {} but T2 = {}",
                    ta[(r, c)],
                    t[(nf + r, c)]
                );
            }
            for c in 0..3 {
                assert!(
                    tb[(r, c)].abs() < 1e-8 * tb.norm_l2(),
                    "node {k}: T1 B != 0"
                );
            }
        }
        let re = max_real_pole(&m.a);
        worst_node = worst_node.max(re);
        assert!(re < -0.999 * margin, "node {k}: pole real part {re}");
        // Cell midpoints: the bilinear blend of the four corners.
        let (i, j) = (k % n3, k / n3);
        if i + 1 < n3 && j + 1 < n5 {
            let corners = [k, k + 1, k + n3, k + n3 + 1];
            let a = Mat::from_fn(n, n, |r, c| {
                corners
                    .iter()
                    .map(|&q| f.optimised[q].a[r * n + c])
                    .sum::<f64>()
                    / 4.0
            });
            let re = max_real_pole(&a);
            worst_mid = worst_mid.max(re);
            assert!(
                re < 0.0,
                "cell midpoint after node {k}: pole real part {re}"
            );
        }
    }
    println!("largest pole real part: nodes {worst_node:.5}, cell midpoints {worst_mid:.5}");
}

#[test]
fn kept_range_contains_the_equilibrium_and_the_reference_and_fit_errors_are_bounded() {
    let f = &models().family;
    assert!(f.xi3.iter().any(|v| v.abs() < 1e-12));
    assert!(f.xi5.iter().any(|v| v.abs() < 1e-12));
    assert!(
        f.xi5
            .iter()
            .any(|v| (v - f.settings.reference[1]).abs() < 1e-12)
    );
    let kept: Vec<_> = f.fits.iter().filter(|x| x.kept).collect();
    assert_eq!(kept.len(), f.optimised.len());
    assert!(kept.iter().all(|x| x.kr_error <= f.settings.max_kr_error));
    let mut e: Vec<f64> = kept.iter().map(|x| x.kr_error).collect();
    e.sort_by(f64::total_cmp);
    println!(
        "Kr error of the kept nodes: median {:.4}, max {:.4}",
        e[e.len() / 2],
        e[e.len() - 1]
    );
}

/// The fit errors stored in the file, recomputed from the BEM at three kept nodes (the
/// reference, the equilibrium, a corner of the kept range) with the stored physical models:
/// Kr (of S Kr S) within the bound the shipped build reports.
#[test]
fn stored_models_reproduce_the_bem_radiation_at_kept_nodes() {
    let pm = models();
    let f = &pm.family;
    let n3 = f.xi3.len();
    let bb = BargeModels::load(&hydro_dir().join("barge_lpv.json")).unwrap();
    let picks = [
        (0.0, f.settings.reference[1]),
        (0.0, 0.0),
        (f.xi3[0], f.xi5[f.xi5.len() - 1]),
    ];
    for (xi3, xi5) in picks {
        let i = f.xi3.iter().position(|v| (v - xi3).abs() < 1e-12).unwrap();
        let j = f.xi5.iter().position(|v| (v - xi5).abs() < 1e-12).unwrap();
        let k = i + n3 * j;
        let sample = pose_at(&pm.spec, &pm.settings, xi3, xi5, &pm.settings.omegas).unwrap();
        let linf = lambda_inf(&sample, &pm.settings);
        // λ∞ of this BEM equals the black-box file's at the same node (same mesh, settings).
        let node = bb
            .nodes
            .iter()
            .find(|nd| (nd.xi3 - xi3).abs() < 1e-9 && (nd.xi5 - xi5).abs() < 1e-9)
            .unwrap();
        for r in 0..3 {
            for c in 0..3 {
                let s = node.lambda_inf[r][c].abs().max(1e3);
                assert!((linf[r][c] - node.lambda_inf[r][c]).abs() < 1e-6 * s);
            }
        }
        let data = augmented(
            &sample,
            &pm.settings.sensors,
            &f.layout,
            &pm.settings.omegas,
            &linf,
        )
        .unwrap();
        let opt = f.optimised[k].to_model().unwrap();
        let s = [1.0, 1.0, 0.1];
        let (mut num, mut den) = (0.0, 0.0);
        for (q, &w) in pm.settings.omegas.iter().enumerate() {
            let h = opt.freq_response(w);
            for r in 0..3 {
                for c in 0..3 {
                    let kr = data[q][(12 + r) * 3 + c];
                    num += ((h[(r, c)] - kr) * (s[r] * s[c])).norm_sqr();
                    den += (kr * (s[r] * s[c])).norm_sqr();
                }
            }
        }
        let e = (num / den).sqrt();
        let stored = f
            .fits
            .iter()
            .find(|x| (x.xi3 - xi3).abs() < 1e-12 && (x.xi5 - xi5).abs() < 1e-12)
            .unwrap()
            .kr_error;
        println!(
            "xi3 {xi3} m, xi5 {:.0} deg: Kr error {e:.4} (stored {stored:.4})",
            xi5.to_degrees()
        );
        assert!((e - stored).abs() < 1e-6, "recomputed {e}, stored {stored}");
        assert!(e <= f.settings.max_kr_error);
    }
}

#[test]
fn platform_hookup_refuses_mismatched_variants_grids_and_sensors() {
    use fwt_lpv::grid::OutOfGrid;
    use fwt_lpv::platform::{PlatformOptions, PlatformVariant, PoseCorrection};
    let bb = BargeModels::load(&hydro_dir().join("barge_lpv.json")).unwrap();
    let opts = |variant| PlatformOptions {
        variant,
        policy: OutOfGrid::Clamp,
        velocity_terms: false,
        dt: 0.0125,
        kernel_duration: 60.0,
    };
    let rg = models().radiation_grid();
    assert!(PoseCorrection::new("nl", bb.clone(), opts(PlatformVariant::LpvPhysical)).is_err());
    assert!(
        PoseCorrection::with_radiation(
            "nl",
            bb.clone(),
            rg.clone(),
            opts(PlatformVariant::LpvBalanced)
        )
        .is_err()
    );
    // A grid without the equilibrium node, and one with a model missing.
    let mut shifted = rg.clone();
    shifted.xi3.iter_mut().for_each(|v| *v += 0.1);
    let mut short = rg.clone();
    short.models.pop();
    for bad in [shifted, short] {
        assert!(
            PoseCorrection::with_radiation(
                "nl",
                bb.clone(),
                bad,
                opts(PlatformVariant::LpvPhysical)
            )
            .is_err()
        );
    }
    let ok = PoseCorrection::with_radiation("nl", bb, rg, opts(PlatformVariant::LpvPhysical));
    assert!(ok.is_ok());
    // Sensors other than the layout's are refused by the augmented response.
    let pm = models();
    let sample = pose_at(&pm.spec, &pm.settings, 0.0, 0.0, &pm.settings.omegas[..2]).unwrap();
    let mut other = pm.settings.sensors.clone();
    other.swap(0, 1);
    let linf = [[0.0; 3]; 3];
    assert!(
        augmented(
            &sample,
            &other,
            &pm.family.layout,
            &pm.settings.omegas[..2],
            &linf
        )
        .is_err()
    );
    assert!(
        augmented(
            &sample,
            &pm.settings.sensors,
            &pm.family.layout,
            &pm.settings.omegas[..2],
            &linf
        )
        .is_ok()
    );
}

/// Held-out interpolation (as docs/hydro.md's table for the black boxes): every interior kept
/// node's model against the midpoint blend of its two neighbours along one axis, relative FRF
/// error of S Kr S over the grid frequencies. Small values mean the one-T bases are coherent
/// (the state basis does not turn between nodes).
#[test]
fn held_out_nodes_are_reproduced_by_interpolating_their_neighbours() {
    let pm = models();
    let f = &pm.family;
    let (n3, n5) = (f.xi3.len(), f.xi5.len());
    let s = [1.0, 1.0, 0.1];
    let err = |a: &fwt_ident::StateSpace, b: &fwt_ident::StateSpace| {
        let (mut num, mut den) = (0.0, 0.0);
        for &w in &pm.settings.omegas {
            let (ha, hb) = (a.freq_response(w), b.freq_response(w));
            for r in 0..3 {
                for c in 0..3 {
                    num += ((ha[(r, c)] - hb[(r, c)]) * (s[r] * s[c])).norm_sqr();
                    den += (hb[(r, c)] * (s[r] * s[c])).norm_sqr();
                }
            }
        }
        (num / den).sqrt()
    };
    let mut errs = Vec::new();
    for k in 0..f.optimised.len() {
        let (i, j) = (k % n3, k / n3);
        for (a, b) in [
            (i > 0 && i + 1 < n3).then(|| (k - 1, k + 1)),
            (j > 0 && j + 1 < n5).then(|| (k - n3, k + n3)),
        ]
        .into_iter()
        .flatten()
        {
            let (ma, mb) = (&f.optimised[a], &f.optimised[b]);
            let mut mid = ma.clone();
            mid.a = ma.a.iter().zip(&mb.a).map(|(x, y)| 0.5 * (x + y)).collect();
            mid.b = ma.b.iter().zip(&mb.b).map(|(x, y)| 0.5 * (x + y)).collect();
            mid.c = ma.c.iter().zip(&mb.c).map(|(x, y)| 0.5 * (x + y)).collect();
            errs.push(err(
                &mid.to_model().unwrap(),
                &f.optimised[k].to_model().unwrap(),
            ));
        }
    }
    errs.sort_by(f64::total_cmp);
    let (med, max) = (errs[errs.len() / 2], errs[errs.len() - 1]);
    let above = errs.iter().filter(|e| **e > 0.1).count();
    println!(
        "held-out: {} cases, median {med:.4}, max {max:.4}, above 10 %: {above}",
        errs.len()
    );
    // Measured (shipped file): 358 cases, median 0.0030, max 0.0138; bounds about 3x. (Black
    // boxes: balanced 0.0027 / 0.162, tracked 0.0050 / 0.099.)
    assert!(med < 0.01 && max < 0.045, "median {med}, max {max}");
}
