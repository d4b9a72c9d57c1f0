//! Physics checks of the single elastic catenary line (`fwt_hydro::catenary`) against independent
//! references: a shooting integration of the line's equilibrium ODE, the inextensible catenary,
//! the straight elastic spring, finite differences.

use fwt_hydro::catenary::{CatenaryError, CatenaryLine, LineProperties, Regime};

/// The ITI-barge line (MAP++ file of the reference deck), rho = 1025, g = 9.80665.
fn props() -> LineProperties {
    LineProperties {
        unstretched_length: 473.312,
        weight_per_length: LineProperties::weight_in_water(130.403, 0.0809, 1025.0, 9.80665),
        axial_stiffness: 589.0e6,
        seabed_friction: 1.0,
        seabed_contact: true,
    }
}

fn line(p: LineProperties) -> CatenaryLine {
    CatenaryLine::new(p).unwrap()
}

/// Integrates the equilibrium of the elastic line from the fairlead towards the anchor over the
/// unstretched arc length with RK4 (independent of the closed-form closure equations): suspended
/// part `dx/ds = HF/T (1 + T/EA)`, `dz/ds = V(s)/T (1 + T/EA)` with `V(s) = VF - w s`,
/// `T = hypot(HF, V)`; from touchdown (`V = 0`) on the seabed `dx/ds = 1 + H(s)/EA` with the
/// friction-reduced `H(s) = max(HF - CB w (s - s_td), 0)`. Returns the fairlead position relative
/// to the anchor end `(l, h)`.
fn shoot(p: &LineProperties, hf: f64, vf: f64, steps: usize) -> (f64, f64) {
    let (w, ea, l_u, cb) = (
        p.weight_per_length,
        p.axial_stiffness,
        p.unstretched_length,
        p.seabed_friction,
    );
    let s_td = if p.seabed_contact {
        (vf / w).min(l_u)
    } else {
        l_u
    };
    let rate = |s: f64| -> (f64, f64) {
        let v = vf - w * s;
        let t = hf.hypot(v);
        (hf / t * (1.0 + t / ea), v / t * (1.0 + t / ea))
    };
    let (mut x, mut z) = (0.0, 0.0);
    let ds = s_td / steps as f64;
    for k in 0..steps {
        let s = k as f64 * ds;
        let k1 = rate(s);
        let k2 = rate(s + 0.5 * ds);
        let k4 = rate(s + ds);
        // k3 = k2 (the rates do not depend on the position)
        x += ds / 6.0 * (k1.0 + 4.0 * k2.0 + k4.0);
        z += ds / 6.0 * (k1.1 + 4.0 * k2.1 + k4.1);
    }
    let grounded = l_u - s_td;
    if grounded > 0.0 {
        let ds = grounded / steps as f64;
        let rate = |s: f64| 1.0 + (hf - cb * w * s).max(0.0) / ea;
        for k in 0..steps {
            let s = k as f64 * ds;
            x += ds / 6.0 * (rate(s) + 4.0 * rate(s + 0.5 * ds) + rate(s + ds));
        }
    }
    (x, z)
}

#[test]
fn solutions_satisfy_the_closure_equations_and_the_shooting_integration() {
    let p = props();
    let cat = line(p);
    let mut seen = Vec::new();
    // spans from a slack line to a taut, stretched one at three fairlead heights
    for &h in &[50.0, 146.0, 300.0] {
        for k in 0..=60 {
            let l = 1.0 + k as f64 * 8.0;
            if l.hypot(h) > 1.02 * p.unstretched_length {
                continue;
            }
            let s = cat.solve(l, h, None).unwrap();
            seen.push(s.regime);
            if s.regime == Regime::Slack {
                continue;
            }
            let r = cat.closure_residual(s.horizontal, s.vertical, l, h);
            // target: Newton tolerance 1e-11 of (L + l + h)
            assert!(
                r[0].abs() < 2e-8 && r[1].abs() < 2e-8,
                "l {l} h {h}: residual {r:?}"
            );
            let (xs, zs) = shoot(&p, s.horizontal, s.vertical, 4000);
            // RK4 (Simpson) error at 4000 steps is far below 1 mm; measured < 1e-6 m
            assert!(
                (xs - l).abs() < 1e-4 && (zs - h).abs() < 1e-4,
                "l {l} h {h} {:?}: shooting ends at ({xs}, {zs})",
                s.regime
            );
        }
    }
    for r in [
        Regime::Slack,
        Regime::TouchdownNoAnchorTension,
        Regime::Touchdown,
        Regime::Suspended,
    ] {
        assert!(seen.contains(&r), "regime {r:?} not reached by the sweep");
    }
}

#[test]
fn analytic_derivatives_match_finite_differences() {
    let cat = line(props());
    for &(l, h) in &[
        (200.0, 146.0),
        (396.6, 146.0),
        (430.0, 146.0),
        (445.0, 146.0),
        (300.0, 60.0),
        (120.0, 400.0),
    ] {
        let s = cat.solve(l, h, None).unwrap();
        let d = 1e-4;
        for (col, (dl, dh)) in [(0, (d, 0.0)), (1, (0.0, d))] {
            let p = cat
                .solve(l + dl, h + dh, Some((s.horizontal, s.vertical)))
                .unwrap();
            let m = cat
                .solve(l - dl, h - dh, Some((s.horizontal, s.vertical)))
                .unwrap();
            let fd_h = (p.horizontal - m.horizontal) / (2.0 * d);
            let fd_v = (p.vertical - m.vertical) / (2.0 * d);
            let scale = s.derivatives.abs().max() + 1.0;
            for (row, fd) in [(0, fd_h), (1, fd_v)] {
                let an = s.derivatives[(row, col)];
                // central differences of a solution converged to ~1e-11 relative: error ~1e-6 of the scale
                assert!(
                    (an - fd).abs() < 1e-5 * scale,
                    "l {l} h {h} {:?} d[{row}]/d[{col}]: analytic {an} fd {fd}",
                    s.regime
                );
            }
        }
    }
}

/// Inextensible catenary with touchdown and no friction effect (CB irrelevant for EA -> inf):
/// the hanging part satisfies `h = a (cosh(xs/a) - 1)`, `Ls = sqrt(h^2 + 2 h a)` with `a = H/w`, and
/// `l = L - Ls + xs`; solved for `a` by bisection.
fn inextensible_touchdown(l: f64, h: f64, l_u: f64, w: f64) -> (f64, f64) {
    let span = |a: f64| {
        let ls = (h * h + 2.0 * h * a).sqrt();
        let xs = a * (1.0 + h / a).acosh();
        l_u - ls + xs
    };
    let (mut lo, mut hi) = (1e-6, 1e7);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        // span grows with a (a taut line reaches further)
        if span(mid) < l {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a = 0.5 * (lo + hi);
    (a * w, w * (h * h + 2.0 * h * a).sqrt())
}

#[test]
fn stiff_line_tends_to_the_inextensible_catenary() {
    let mut p = props();
    p.axial_stiffness = 1e15;
    let cat = line(p);
    for &l in &[340.0, 380.0, 420.0] {
        let s = cat.solve(l, 146.0, None).unwrap();
        let (h_ref, v_ref) =
            inextensible_touchdown(l, 146.0, p.unstretched_length, p.weight_per_length);
        // EA = 1e15 N: elastic terms ~1e-10 relative; bisection to round-off
        assert!(
            (s.horizontal - h_ref).abs() < 1e-6 * h_ref
                && (s.vertical - v_ref).abs() < 1e-6 * v_ref,
            "l {l}: ({}, {}) vs inextensible ({h_ref}, {v_ref})",
            s.horizontal,
            s.vertical
        );
    }
}

#[test]
fn weightless_taut_line_is_a_straight_elastic_spring() {
    let p = LineProperties {
        unstretched_length: 100.0,
        weight_per_length: 1e-3,
        axial_stiffness: 1e6,
        seabed_friction: 1.0,
        seabed_contact: true,
    };
    let cat = line(p);
    let (l, h): (f64, f64) = (80.0, 61.0); // chord 100.6 m > 100 m
    let chord = (l * l + h * h).sqrt();
    let t = p.axial_stiffness * (chord / p.unstretched_length - 1.0);
    let s = cat.solve(l, h, None).unwrap();
    assert_eq!(s.regime, Regime::Suspended);
    // w L / T ~ 2e-5: the sag changes the tension direction by ~1e-5 relative
    assert!(
        (s.fairlead_tension() - t).abs() < 1e-4 * t,
        "{} vs {t}",
        s.fairlead_tension()
    );
    assert!((s.horizontal / s.fairlead_tension() - l / chord).abs() < 1e-4);
}

#[test]
fn sweep_through_slack_touchdown_suspended_and_taut_is_smooth() {
    let p = props();
    let cat = line(p);
    let h = 146.0;
    let mut prev: Option<(f64, f64, f64, f64, f64)> = None;
    let mut warm = None;
    let dl = 0.05;
    let mut regimes = Vec::new();
    let mut worst: f64 = 0.0;
    let mut l = 0.0;
    while l < 455.0 {
        let s = cat.solve(l, h, warm).unwrap();
        if regimes.last() != Some(&s.regime) {
            regimes.push(s.regime);
        }
        if let Some((lp, hp, vp, dhp, dvp)) = prev {
            let (dh, dv) = (s.horizontal - hp, s.vertical - vp);
            // trapezoidal prediction with the analytic slopes at both ends: smooth force means the
            // increment matches it to second order in dl
            let pred_h = 0.5 * (dhp + s.derivatives[(0, 0)]) * (l - lp);
            let pred_v = 0.5 * (dvp + s.derivatives[(1, 0)]) * (l - lp);
            let scale = s.fairlead_tension() * dl / 10.0 + 1.0;
            worst = worst.max(((dh - pred_h).abs() + (dv - pred_v).abs()) / scale);
        }
        prev = Some((
            l,
            s.horizontal,
            s.vertical,
            s.derivatives[(0, 0)],
            s.derivatives[(1, 0)],
        ));
        warm = Some((s.horizontal, s.vertical));
        l += dl;
    }
    println!("regimes along the sweep: {regimes:?}; worst increment mismatch {worst:.3e}");
    assert_eq!(
        regimes,
        [
            Regime::Slack,
            Regime::TouchdownNoAnchorTension,
            Regime::Touchdown,
            Regime::Suspended
        ]
    );
    // measured 2.8e-3 (at the slack end, where dHF/dl has its log singularity); a jump in force
    // or slope at a regime change would give >= 1
    assert!(worst < 1e-2, "{worst}");
    // the chord exceeds the unstretched length at the end: taut, stretched line
    assert!(455f64.hypot(h) > p.unstretched_length);
}

#[test]
fn vertical_line_limits() {
    let p = props();
    // slack: fairlead straight above the anchor, line lying on the seabed
    let s = line(p).solve(0.0, 146.0, None).unwrap();
    assert_eq!(s.regime, Regime::Slack);
    // VF = weight of the hanging unstretched length s, with s + w s^2/(2 EA) = 146 m (the hanging
    // part stretches under its own weight: s is 1.5e-4 shorter than 146 m)
    let (w, ea) = (p.weight_per_length, p.axial_stiffness);
    let hang = s.vertical / w;
    assert!(
        (hang + w * hang * hang / (2.0 * ea) - 146.0).abs() < 1e-9,
        "{s:?}"
    );
    assert!((s.vertical - w * 146.0).abs() < 2e-4 * s.vertical);
    assert_eq!(s.horizontal, 0.0);

    // taut vertical line: h > L; compare with the suspended Newton solution slightly off vertical
    let cat = line(p);
    let h = p.unstretched_length * 1.001;
    let v = cat.solve(0.0, h, None).unwrap();
    assert_eq!(v.regime, Regime::Vertical);
    let n = cat.solve(1e-3, h, None).unwrap();
    assert_eq!(n.regime, Regime::Suspended);
    assert!(
        (v.vertical - n.vertical).abs() < 1e-6 * v.vertical,
        "{v:?} {n:?}"
    );
    // HF grows linearly off the vertical with the slope of the limit Jacobian
    let slope = n.horizontal / 1e-3;
    assert!(
        (slope - v.derivatives[(0, 0)]).abs() < 1e-3 * slope,
        "{slope} {:?}",
        v.derivatives
    );
}

#[test]
fn bad_input_gives_one_clear_error() {
    let mut p = props();
    p.axial_stiffness = -1.0;
    let e = CatenaryLine::new(p).unwrap_err();
    assert!(
        matches!(
            e,
            CatenaryError::InvalidParameter {
                name: "axial_stiffness",
                ..
            }
        ),
        "{e}"
    );
    let mut p = props();
    p.unstretched_length = f64::NAN;
    assert!(CatenaryLine::new(p).is_err());
    let cat = line(props());
    let e = cat.solve(100.0, -5.0, None).unwrap_err();
    assert!(e.to_string().contains("above the anchor"), "{e}");
    let e = cat.solve(f64::NAN, 100.0, None).unwrap_err();
    assert!(matches!(e, CatenaryError::Geometry { .. }), "{e}");
    // a very taut pose (chord 2 L) is a defined elastic solution, not an error
    let s = cat.solve(2.0 * 473.312, 1.0, None).unwrap();
    assert!(
        (s.fairlead_tension() - 589.0e6).abs() < 1e-3 * 589.0e6,
        "{s:?}"
    );
}

#[test]
fn warm_start_needs_fewer_iterations() {
    let cat = line(props());
    let cold = cat.solve(396.6, 146.0, None).unwrap();
    let warm = cat
        .solve(396.7, 146.05, Some((cold.horizontal, cold.vertical)))
        .unwrap();
    println!(
        "iterations: cold {} warm {}",
        cold.iterations, warm.iterations
    );
    assert!(warm.iterations <= 3 && cold.iterations > warm.iterations);
}

/// Halton point `k` in base `b`, in [0, 1).
fn halton(mut k: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while k > 0 {
        f /= b as f64;
        r += f * (k % b) as f64;
        k /= b;
    }
    r
}

#[test]
fn cold_and_warm_starts_converge_over_a_wide_range_of_lines_and_geometries() {
    // lines from a light taut synthetic rope to a heavy chain, spans from slack to 5 % stretch
    let mut counts = std::collections::HashMap::new();
    for k in 1..=20_000 {
        let p = LineProperties {
            unstretched_length: 50.0 + 950.0 * halton(k, 2),
            weight_per_length: 10f64.powf(1.0 + 3.0 * halton(k, 3)),
            axial_stiffness: 10f64.powf(7.0 + 3.0 * halton(k, 5)),
            seabed_friction: 2.0 * halton(k, 7),
            seabed_contact: k % 10 != 0,
        };
        let cat = line(p);
        let h = p.unstretched_length * (0.02 + 0.9 * halton(k, 11));
        let chord = h + (1.05 * p.unstretched_length - h) * halton(k, 13);
        let l = (chord * chord - h * h).max(0.0).sqrt();
        let s = match cat.solve(l, h, None) {
            Ok(s) => s,
            // omit_contact with a vertical slack line is the one refused geometry
            Err(CatenaryError::Geometry { .. }) if !p.seabed_contact && l == 0.0 => continue,
            Err(e) => panic!("{p:?} l {l} h {h}: {e}"),
        };
        *counts.entry(format!("{:?}", s.regime)).or_insert(0) += 1;
        assert!(s.horizontal >= 0.0 && s.vertical > 0.0 && s.fairlead_tension().is_finite());
        // warm start from a neighbouring geometry
        let w = cat.solve(l * 1.01, h * 0.99, Some((s.horizontal, s.vertical)));
        assert!(w.is_ok(), "{p:?} l {l} h {h}: warm {w:?}");
    }
    println!("regimes over 20000 random lines: {counts:?}");
}
