//! The barge pose grid and the platform correction (fwt_lpv::barge, fwt_lpv::platform) on a
//! small grid (6 poses, coarse BEM, a few seconds): content-hash cache, hydrostatics against
//! the exact wall-sided formula, the correction's vanishing at the equilibrium pose, its
//! second order in the pose, mirror symmetry in pitch.

use fwt_bvp2d::bem::BemSettings;
use fwt_core::rigid::{MOTION_LEN, RigidMotion};
use fwt_core::{PortValues, PortValuesMut, StateView, Subsystem};
use fwt_lpv::barge::{
    BargeModels, BargeSpec, PoseGrid, PoseGridSettings, content_key, pose_grid_cached,
};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::platform::{PlatformOptions, PlatformVariant, PoseCorrection};
use nalgebra::{UnitQuaternion, Vector3};
use std::sync::OnceLock;

fn small_settings(spec: &BargeSpec) -> PoseGridSettings {
    PoseGridSettings {
        xi3: vec![-0.5, 0.0, 0.5],
        xi5: vec![-4f64.to_radians(), 0.0, 4f64.to_radians()],
        bem: BemSettings {
            body_element: 1.0,
            corner_element: 0.1,
            free_surface_element: 0.5,
            far_field_element: 4.0,
            growth: 1.2,
            truncation_distance: 5.0,
            modes: 20,
            rho: spec.rho,
            g: spec.g,
        },
        omegas: (1..=24).map(|k| 0.125 * k as f64).collect(),
        kernel_duration: 40.0,
        ogilvie_min_omega: 1.0,
        order: 6,
        pitch_scaling: 0.1,
        track_iterations: 20,
        sensors: Vec::new(),
    }
}

/// The small grid, computed once per test binary into a temporary cache directory.
fn small() -> &'static (PoseGrid, BargeModels, std::path::PathBuf) {
    static CELL: OnceLock<(PoseGrid, BargeModels, std::path::PathBuf)> = OnceLock::new();
    CELL.get_or_init(|| {
        let spec = BargeSpec::iti_barge();
        let s = small_settings(&spec);
        let dir = std::env::temp_dir().join(format!("fwt-lpv-barge-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (g, cached) = pose_grid_cached(&spec, &s, &dir).unwrap();
        assert!(!cached, "a fresh directory has no cache");
        let m = BargeModels::build(&g, "test").unwrap();
        (g, m, dir)
    })
}

#[test]
fn cache_is_keyed_by_content_and_returns_the_same_grid() {
    let (g, _, dir) = small();
    let spec = BargeSpec::iti_barge();
    let s = small_settings(&spec);
    let (again, cached) = pose_grid_cached(&spec, &s, dir).unwrap();
    assert!(cached);
    assert_eq!(&again.samples, &g.samples);
    // Any change of geometry or settings changes the key (so the cache is not reused).
    let mut s2 = s.clone();
    s2.omegas[3] += 1e-9;
    // Identification settings do not enter the key (they act after the cache).
    let mut s3 = s.clone();
    s3.order += 2;
    assert_eq!(
        content_key(&spec, &s).unwrap(),
        content_key(&spec, &s3).unwrap()
    );
    let mut spec2 = spec.clone();
    spec2.draft = 4.01;
    let k = content_key(&spec, &s).unwrap();
    assert_ne!(k, content_key(&spec, &s2).unwrap());
    assert_ne!(k, content_key(&spec2, &s).unwrap());
    assert_eq!(k, g.key);
}

/// Wall-sided body: with positive pitch lowering +x, earth z = ξ3 − x' sin θ + z' cos θ, so
/// the waterline in body coordinates is z' = z_c + x' tan θ, z_c = −ξ3 / cos θ. The submerged
/// part of the rectangle (half-width a, bottom z' = −d) has, exactly while no corner crosses the
/// waterline, area A = W (d + z_c) and centroid x̄' = I tan θ / A,
/// z̄' = (z_c − d)/2 + I tan²θ / (2A), I = W³/12; so Fz = ρ g A and
/// My = −ρ g A (x̄' cos θ + z̄' sin θ).
#[test]
fn hydrostatics_equal_the_wall_sided_formula() {
    let (g, _, _) = small();
    let sp = &g.spec;
    let rg = sp.rho * sp.g;
    let i = sp.width.powi(3) / 12.0;
    for p in &g.samples {
        let (sn, cs, t) = (p.xi5.sin(), p.xi5.cos(), p.xi5.tan());
        let zc = -p.xi3 / cs;
        let area = sp.width * (sp.draft + zc);
        let (xb, zb) = (
            i * t / area,
            0.5 * (zc - sp.draft) + i * t * t / (2.0 * area),
        );
        let fz = rg * area;
        let my = -rg * area * (xb * cs + zb * sn);
        // target: exact (the BEM hydrostatics integrate the polygon); measured ~1e-15 relative
        assert!(
            (p.buoyancy[1] - fz).abs() <= 1e-9 * fz,
            "xi3 {} xi5 {}: Fz {} vs {fz}",
            p.xi3,
            p.xi5,
            p.buoyancy[1]
        );
        assert!(
            (p.buoyancy[2] - my).abs() <= 1e-9 * rg * i,
            "xi3 {} xi5 {}: My {} vs {my}",
            p.xi3,
            p.xi5,
            p.buoyancy[2]
        );
        assert!(p.buoyancy[0].abs() <= 1e-9 * fz);
    }
}

#[test]
fn models_are_stable_fit_and_mirror_symmetric_in_pitch() {
    let (_, m, _) = small();
    let nx3 = m.xi3.len();
    for (k, n) in m.nodes.iter().enumerate() {
        assert!(n.max_pole_real < 0.0, "node {k} unstable");
        // measured 0.02-0.06 with 6 states on this coarse mesh
        assert!(n.fit_error < 0.15, "node {k}: fit error {}", n.fit_error);
    }
    // Mirror x -> -x: P = diag(-1, 1, -1) on (surge, heave, pitch).
    let p = [-1.0, 1.0, -1.0];
    for i3 in 0..nx3 {
        let (a, b) = (&m.nodes[i3], &m.nodes[i3 + 2 * nx3]); // xi5 = -4 and +4 deg
        let scale_l = a.lambda_inf[2][2].abs();
        for i in 0..3 {
            assert!((a.buoyancy[i] - p[i] * b.buoyancy[i]).abs() <= 1e-6 * b.buoyancy[1].abs());
            for j in 0..3 {
                let d = a.lambda_inf[i][j] - p[i] * p[j] * b.lambda_inf[i][j];
                // target: BEM mirror symmetry (1e-6 in fwt-bvp2d tests); 1e-5 of lambda55
                assert!(d.abs() <= 1e-5 * scale_l, "lambda_inf {i}{j}: {d}");
            }
        }
        // The identified models of the mirrored poses are the mirrored system, within their fits.
        let (ma, mb) = (
            a.balanced.to_model().unwrap(),
            b.balanced.to_model().unwrap(),
        );
        let mut worst: f64 = 0.0;
        for &w in &m.omegas {
            let (ha, hb) = (ma.freq_response(w), mb.freq_response(w));
            let s = [1.0, 1.0, 0.1];
            let mut num = 0.0;
            let mut den = 0.0;
            for i in 0..3 {
                for j in 0..3 {
                    num += ((ha[(i, j)] - hb[(i, j)] * (p[i] * p[j])) * (s[i] * s[j])).norm_sqr();
                    den += (ha[(i, j)] * (s[i] * s[j])).norm_sqr();
                }
            }
            worst = worst.max((num / den).sqrt());
        }
        assert!(
            worst < 2.0 * (a.fit_error + b.fit_error) + 0.02,
            "xi3 {}: mirrored FRF differs by {worst}",
            a.xi3
        );
    }
}

fn motion(z: f64, pitch: f64, v: [f64; 3], acc: [f64; 3]) -> Vec<f64> {
    let m = RigidMotion {
        position: Vector3::new(0.3, 0.0, z),
        orientation: UnitQuaternion::from_euler_angles(0.0, pitch, 0.0),
        velocity: Vector3::new(v[0], 0.0, v[1]),
        angular_velocity: Vector3::new(0.0, v[2], 0.0),
        acceleration: Vector3::new(acc[0], 0.0, acc[1]),
        angular_acceleration: Vector3::new(0.0, acc[2], 0.0),
    };
    let mut s = vec![0.0; MOTION_LEN];
    m.write(&mut s);
    s
}

fn loads(sub: &mut PoseCorrection, u: &[f64], x: &[f64]) -> [f64; 6] {
    let off = [0, MOTION_LEN];
    let yoff = [0, 6];
    let mut y = [0.0; 6];
    let s = StateView {
        t: 0.0,
        q: &[],
        qd: &[],
        qdd: &[],
        x,
    };
    sub.outputs(
        &s,
        PortValues::new(u, &off),
        PortValuesMut::new(&mut y, &yoff),
    )
    .unwrap();
    y
}

fn opts(variant: PlatformVariant) -> PlatformOptions {
    PlatformOptions {
        variant,
        policy: OutOfGrid::Clamp,
        // The velocity-squared terms are not zero at the equilibrium pose (∂λ∞/∂ξ ≠ 0 there).
        velocity_terms: false,
        dt: 0.05,
        kernel_duration: 20.0,
    }
}

/// At the equilibrium pose every variant adds exactly nothing, whatever the velocity history:
/// the LPV and the frozen equilibrium model integrate identical equations, the kernels are the
/// equilibrium kernel. (Surge does not schedule: xi1 = 0.3 m in `motion`.)
#[test]
fn correction_is_exactly_zero_at_the_equilibrium_pose() {
    let (_, m, _) = small();
    for name in PlatformVariant::NAMES {
        let variant = PlatformVariant::from_name(name).unwrap();
        let mut sub = if variant == PlatformVariant::LpvPhysical {
            // The gray box's own grid: here the small grid's tracked models stand in for it
            // (the property is that of the correction scheme, not of the models).
            let rg = fwt_lpv::platform::RadiationGrid {
                xi3: m.xi3.clone(),
                xi5: m.xi5.clone(),
                models: m.nodes.iter().map(|nd| nd.tracked.clone()).collect(),
            };
            PoseCorrection::with_radiation("nl", m.clone(), rg, opts(variant)).unwrap()
        } else {
            PoseCorrection::new("nl", m.clone(), opts(variant)).unwrap()
        };
        let n = sub.states().len();
        let mut x = vec![0.0; n];
        let off = [0, MOTION_LEN];
        for k in 0..200 {
            let t = 0.05 * k as f64;
            let v = [
                0.3 * (0.7 * t).sin(),
                0.5 * (1.1 * t).cos(),
                0.02 * (0.55 * t).sin(),
            ];
            let u = motion(0.0, 0.0, v, [0.1, -0.2, 0.01]);
            sub.begin_step(t, 0.05).unwrap();
            let y = loads(&mut sub, &u, &x);
            assert!(y.iter().all(|v| *v == 0.0), "{name} at step {k}: {y:?}");
            // Explicit Euler on the states (any consistent integration keeps the two copies equal).
            if n > 0 {
                let mut xd = vec![0.0; n];
                let s = StateView {
                    t,
                    q: &[],
                    qd: &[],
                    qdd: &[],
                    x: &x,
                };
                let mut r: [f64; 0] = [];
                sub.dynamics(
                    &s,
                    PortValues::new(&u, &off),
                    fwt_core::DynamicsOut {
                        residual: &mut r,
                        xdot: &mut xd,
                    },
                )
                .unwrap();
                for i in 0..n {
                    x[i] += 0.05 * xd[i];
                }
                assert!(x[..n / 2] == x[n / 2..]);
            }
            let s = StateView {
                t,
                q: &[],
                qd: &[],
                qdd: &[],
                x: &x,
            };
            sub.end_step(&s, PortValues::new(&u, &off)).unwrap();
        }
    }
}

/// The buoyancy part of the correction at rest: at a pitch node the exact wall-sided
/// nonlinearity (the tan²θ term) times L; for pure heave of a wall-sided body zero.
#[test]
fn static_correction_is_second_order_in_the_pose() {
    let (_, m, _) = small();
    let mut sub =
        PoseCorrection::new("nl", m.clone(), opts(PlatformVariant::PartlyNonlinear)).unwrap();
    // Pure pitch at a node: buoyancy moment correction, exact wall-sided value times L.
    let sp = &m.spec;
    let rg = sp.rho * sp.g;
    let th = 4f64.to_radians();
    let (v, zb, i) = (
        sp.width * sp.draft,
        -0.5 * sp.draft,
        sp.width.powi(3) / 12.0,
    );
    let exact = -rg
        * (th.sin() * (i + v * zb + 0.5 * i * th.tan().powi(2)) - (i + v * zb) * th)
        * sp.strip_length;
    let y = loads(&mut sub, &motion(0.0, th, [0.0; 3], [0.0; 3]), &[]);
    // target: exact at a node (the linear term cancels to round-off of K0 θ ~ 1e8 N m)
    assert!(
        (y[4] - exact).abs() <= 1e-6 * exact.abs() + 1.0,
        "{} vs {exact}",
        y[4]
    );
    assert!(exact < 0.0, "the tan^2 term stiffens pitch");
    // Pure heave of a wall-sided body: buoyancy is linear, its correction zero.
    let y = loads(&mut sub, &motion(0.5, 0.0, [0.0; 3], [0.0; 3]), &[]);
    assert!(
        y[2].abs() <= 1e-6 * rg * v * sp.strip_length,
        "heave: {}",
        y[2]
    );
}

/// Fb and λ∞ on a wider grid than the radiation models (`BargeModels::statics_wide`): beyond
/// the radiation grid (here ±4 deg) the buoyancy correction still follows the pose (the exact
/// wall-sided value at 8 deg), while the radiation is clamped and flagged (`NlOutOfGrid`).
#[test]
fn wide_statics_extend_the_buoyancy_beyond_the_radiation_grid() {
    let (_, m, _) = small();
    let spec = BargeSpec::iti_barge();
    let mut ws = small_settings(&spec);
    ws.xi5 = [-8.0f64, -4.0, 0.0, 4.0, 8.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let wide = fwt_lpv::barge::compute_pose_grid(&spec, &ws).unwrap();
    let mut m = m.clone();
    m.statics_wide = Some(fwt_lpv::barge::WideStatics::from_grid(&wide).unwrap());
    let mut sub = PoseCorrection::new("nl", m.clone(), opts(PlatformVariant::LpvBalanced)).unwrap();
    let sp = &m.spec;
    let rg = sp.rho * sp.g;
    let th = 8f64.to_radians();
    let (v, zb, i) = (
        sp.width * sp.draft,
        -0.5 * sp.draft,
        sp.width.powi(3) / 12.0,
    );
    let exact = -rg
        * (th.sin() * (i + v * zb + 0.5 * i * th.tan().powi(2)) - (i + v * zb) * th)
        * sp.strip_length;
    let n = sub.states().len();
    let x = vec![0.0; n];
    let u = motion(0.0, th, [0.0; 3], [0.0; 3]);
    let y = loads(&mut sub, &u, &x);
    // target: exact at a node of the wide grid (without it: the 4-deg value, 8x smaller)
    assert!(
        (y[4] - exact).abs() <= 1e-6 * exact.abs() + 1.0,
        "{} vs {exact}",
        y[4]
    );
    let mut ch = vec![0.0; sub.channels().len()];
    let s = StateView {
        t: 0.0,
        q: &[],
        qd: &[],
        qdd: &[],
        x: &x,
    };
    sub.write_channels(&s, PortValues::new(&u, &[0, MOTION_LEN]), &mut ch);
    assert_eq!(ch[15], 1.0, "NlOutOfGrid");
    assert!(sub.clamped_count() > 0);
}
