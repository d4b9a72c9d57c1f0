//! Quasi-steady blade-element momentum solve of one section, as a one-variable residual in the
//! inflow angle `phi` (Ning 2014, the thesis' reference \[98\]; the form that covers negative and
//! zero inflow is Ning's CCBlade 2021 formulation).
//!
//! With `Vx` the flow velocity normal to the rotor plane (positive downwind through the rotor)
//! and `Vy` the in-plane velocity relative to the section (positive from leading to trailing
//! edge), and the axial / tangential induced velocities `u = a Vx`, `v = a' Vy`:
//!
//! ```text
//!   R(phi) = sin(phi) / (Vx - u) - cos(phi) / (Vy + v) = 0
//!   alpha = phi - theta                       (theta = twist + pitch)
//!   cn = Cl cos(phi) [+ Cd sin(phi)]           ct = Cl sin(phi) [- Cd cos(phi)]
//!   sigma' = B c / (2 pi r)
//!   F = F_tip F_hub,  F_tip = 2/pi acos(exp(-B (R_tip - r) / (2 r |sin phi|))),
//!                     F_hub = 2/pi acos(exp(-B (r - R_hub) / (2 R_hub |sin phi|)))
//!   k = sigma' cn / (4 F sin^2 phi)  (sign flipped for phi < 0),  k' = sigma' ct / (4 F sin phi cos phi)
//!   a = k / (1 + k)                                       for k <= 2/3 (momentum)
//!   a = (g1 - sqrt(g2)) / g3  (Buhl's Glauert correction)  for k > 2/3
//!   a' = k' / (1 - k')        (sign of k' flipped for Vx < 0)
//! ```
//!
//! The drag terms in `cn`, `ct` used for the induction are optional (AeroDyn's `AIDrag`,
//! `TIDrag`, off by default as in the NREL 5-MW deck). The root is bracketed by scanning the
//! four quadrants of `phi` in the order the signs of `Vx`, `Vy` make most likely, then refined
//! with Brent's method, so a solution is found whenever one exists. A section at the tip (or hub)
//! with tip (hub) loss on has `F = 0`: it carries no circulation, `a = 1`, `a' = -1` (AeroDyn's
//! convention), so its relative velocity and loads vanish.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::polar::Polar;

/// Options of the quasi-steady solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BemOptions {
    /// Prandtl tip loss.
    pub tip_loss: bool,
    /// Prandtl hub loss.
    pub hub_loss: bool,
    /// Tangential induction (wake rotation).
    pub tangential_induction: bool,
    /// Include drag in the axial-induction equation (AeroDyn `AIDrag`).
    pub axial_drag: bool,
    /// Include drag in the tangential-induction equation (AeroDyn `TIDrag`).
    pub tangential_drag: bool,
    /// Normalised residual `|R| sqrt(Vx^2 + Vy^2)` below which the previous inflow angle is
    /// reused without solving (the thesis' skip).
    pub skip_tolerance: f64,
}

impl Default for BemOptions {
    fn default() -> Self {
        BemOptions {
            tip_loss: true,
            hub_loss: true,
            tangential_induction: true,
            axial_drag: false,
            tangential_drag: false,
            skip_tolerance: 1e-8,
        }
    }
}

/// Geometry of one section within its rotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionSpec {
    /// Distance from the rotor axis (m).
    pub r: f64,
    /// Chord (m).
    pub chord: f64,
    /// Number of blades.
    pub n_blades: f64,
    /// Hub and tip radius (m).
    pub hub_radius: f64,
    pub tip_radius: f64,
}

/// Result of the quasi-steady solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QuasiSteady {
    /// Inflow angle (rad).
    pub phi: f64,
    /// Axial induced velocity (m/s), reducing `Vx`: effective `Vx - u`.
    pub u: f64,
    /// Tangential induced velocity (m/s), adding to `Vy`: effective `Vy + v`.
    pub v: f64,
    /// Axial and tangential induction factors.
    pub a: f64,
    pub ap: f64,
    /// False when no root was found (loads are then computed without induction).
    pub converged: bool,
    /// True when the previous inflow angle was reused (the thesis' skip).
    pub skipped: bool,
}

const ZERO_SPEED: f64 = 1e-6;
const EPS_PHI: f64 = 1e-6;
const SCAN_POINTS: usize = 20;

/// Prandtl's tip/hub loss factor at inflow angle `phi`.
pub fn loss_factor(phi: f64, sec: &SectionSpec, opt: &BemOptions) -> f64 {
    let s = phi.sin().abs().max(1e-12);
    let mut f = 1.0;
    if opt.tip_loss {
        let x = sec.n_blades / 2.0 * (sec.tip_radius - sec.r) / (sec.r * s);
        f *= 2.0 / PI * (-x.max(0.0)).exp().min(1.0).acos();
    }
    if opt.hub_loss && sec.hub_radius > 0.0 {
        let x = sec.n_blades / 2.0 * (sec.r - sec.hub_radius) / (sec.hub_radius * s);
        f *= 2.0 / PI * (-x.max(0.0)).exp().min(1.0).acos();
    }
    f
}

/// True when the section has `F = 0` for every `phi` (at the tip or hub with the loss on).
pub fn carries_no_circulation(sec: &SectionSpec, opt: &BemOptions) -> bool {
    (opt.tip_loss && sec.r >= sec.tip_radius - 1e-9)
        || (opt.hub_loss && sec.hub_radius > 0.0 && sec.r <= sec.hub_radius + 1e-9)
}

/// Residual at `phi`, normalised by the inflow speed, with the induction it implies.
/// `theta` = twist + pitch (rad). Returns `(R_n, u, v, a, a')`.
pub fn residual(
    phi: f64,
    vx: f64,
    vy: f64,
    theta: f64,
    sec: &SectionSpec,
    polar: &Polar,
    opt: &BemOptions,
) -> (f64, f64, f64, f64, f64) {
    let speed = vx.hypot(vy);
    let (s, c) = phi.sin_cos();
    let pt = polar.at(phi - theta);
    let cn = pt.cl * c + if opt.axial_drag { pt.cd * s } else { 0.0 };
    let ct = pt.cl * s - if opt.tangential_drag { pt.cd * c } else { 0.0 };
    let f = loss_factor(phi, sec, opt).max(1e-12);
    let sigma = sec.n_blades * sec.chord / (2.0 * PI * sec.r);
    let ct_ind = if opt.tangential_induction { ct } else { 0.0 };
    if vx.abs() < ZERO_SPEED {
        let u = phi.signum() * sigma * cn * vy / (4.0 * f * s * c);
        let r = s * s + phi.signum() * cn * sigma / (4.0 * f);
        return (r, u, 0.0, 0.0, 0.0);
    }
    if vy.abs() < ZERO_SPEED {
        let v = sigma * ct_ind * vx.abs() / (4.0 * f * s * s);
        let r = vx.signum() * 4.0 * f * s * c - ct * sigma;
        return (r, 0.0, v, 0.0, 0.0);
    }
    let mut k = sigma * cn / (4.0 * f * s * s);
    if phi < 0.0 {
        k = -k;
    }
    if (k + 1.0).abs() < 1e-6 {
        return (1.0, 0.0, 0.0, 0.0, 0.0);
    }
    let a = if k <= 2.0 / 3.0 {
        k / (1.0 + k)
    } else {
        let g1 = 2.0 * f * k - (10.0 / 9.0 - f);
        let g2 = (2.0 * f * k - f * (4.0 / 3.0 - f)).max(0.0);
        let g3 = 2.0 * f * k - (25.0 / 9.0 - 2.0 * f);
        if g3.abs() < 1e-6 {
            1.0 - 1.0 / (2.0 * g2.sqrt())
        } else {
            (g1 - g2.sqrt()) / g3
        }
    };
    let mut kp = sigma * ct_ind / (4.0 * f * s * c);
    if vx < 0.0 {
        kp = -kp;
    }
    if (kp - 1.0).abs() < 1e-6 {
        return (1.0, a * vx, 0.0, a, 0.0);
    }
    let ap = kp / (1.0 - kp);
    let (u, v) = (a * vx, ap * vy);
    let r = s / (vx - u) - c / (vy + v);
    (r * speed, u, v, a, ap)
}

/// Solves the quasi-steady induction of one section. `guess` is the previous inflow angle: when
/// it still satisfies the residual within `opt.skip_tolerance` it is reused, otherwise a small
/// bracket around it is tried before the full quadrant scan.
pub fn solve(
    vx: f64,
    vy: f64,
    theta: f64,
    sec: &SectionSpec,
    polar: &Polar,
    opt: &BemOptions,
    guess: Option<f64>,
) -> QuasiSteady {
    if vx.abs() < ZERO_SPEED && vy.abs() < ZERO_SPEED {
        return QuasiSteady {
            converged: true,
            ..Default::default()
        };
    }
    if carries_no_circulation(sec, opt) {
        let phi = vx.atan2(vy);
        return QuasiSteady {
            phi,
            u: vx,
            v: -vy,
            a: 1.0,
            ap: -1.0,
            converged: true,
            skipped: false,
        };
    }
    let eval = |phi: f64| residual(phi, vx, vy, theta, sec, polar, opt).0;
    let finish = |phi: f64, skipped: bool| {
        let (_, u, v, a, ap) = residual(phi, vx, vy, theta, sec, polar, opt);
        QuasiSteady {
            phi,
            u,
            v,
            a,
            ap,
            converged: true,
            skipped,
        }
    };
    if let Some(g) = guess.filter(|g| g.is_finite() && g.abs() > EPS_PHI && g.abs() < PI - EPS_PHI)
    {
        let r = eval(g);
        if r.abs() < opt.skip_tolerance {
            return finish(g, true);
        }
        // secant iterations from the previous angle, within its half-plane (phi = 0 and +-pi are
        // singular); a sign change met on the way is handed to Brent's method
        let (lo_lim, hi_lim) = if g > 0.0 {
            (EPS_PHI, PI - EPS_PHI)
        } else {
            (-PI + EPS_PHI, -EPS_PHI)
        };
        let (mut p0, mut r0) = (g, r);
        let mut p1 = (g + 1e-4).min(hi_lim);
        if p1 == g {
            p1 = g - 1e-4;
        }
        let mut r1 = eval(p1);
        for _ in 0..10 {
            if !r1.is_finite() {
                break;
            }
            if r1.abs() < 1e-11 {
                return finish(p1, false);
            }
            if r0 * r1 < 0.0 {
                let (a, b, fa, fb) = if p0 < p1 {
                    (p0, p1, r0, r1)
                } else {
                    (p1, p0, r1, r0)
                };
                if let Some(phi) = brent(&eval, a, b, fa, fb) {
                    return finish(phi, false);
                }
                break;
            }
            if r1 == r0 {
                break;
            }
            let p2 = p1 - r1 * (p1 - p0) / (r1 - r0);
            if !(p2 > lo_lim && p2 < hi_lim) || (p2 - g).abs() > 0.2 {
                break;
            }
            (p0, r0) = (p1, r1);
            p1 = p2;
            r1 = eval(p1);
        }
    }
    let q1 = (EPS_PHI, FRAC_PI_2);
    let q2 = (-FRAC_PI_2, -EPS_PHI);
    let q3 = (FRAC_PI_2, PI - EPS_PHI);
    let q4 = (-PI + EPS_PHI, -FRAC_PI_2);
    let order: [(f64, f64); 4] = if vx.abs() < ZERO_SPEED {
        if vy > 0.0 {
            [q1, q2, q3, q4]
        } else {
            [q3, q4, q1, q2]
        }
    } else if vy.abs() < ZERO_SPEED {
        if vx > 0.0 {
            [q1, q3, q2, q4]
        } else {
            [q2, q4, q1, q3]
        }
    } else if vx > 0.0 && vy > 0.0 {
        [q1, q2, q3, q4]
    } else if vx < 0.0 && vy > 0.0 {
        [q2, q1, q4, q3]
    } else if vx > 0.0 {
        [q3, q4, q1, q2]
    } else {
        [q4, q3, q2, q1]
    };
    for (lo, hi) in order {
        // scan from the end nearest phi = 0 where the usual solutions lie
        let backward = hi < 0.0;
        let pts: Vec<f64> = (0..=SCAN_POINTS)
            .map(|i| {
                let t = i as f64 / SCAN_POINTS as f64;
                if backward {
                    hi + (lo - hi) * t
                } else {
                    lo + (hi - lo) * t
                }
            })
            .collect();
        let mut prev = (pts[0], eval(pts[0]));
        for &p in &pts[1..] {
            let fp = eval(p);
            if prev.1.is_finite() && fp.is_finite() && prev.1 * fp <= 0.0 {
                let (a, b, fa, fb) = if prev.0 < p {
                    (prev.0, p, prev.1, fp)
                } else {
                    (p, prev.0, fp, prev.1)
                };
                if let Some(phi) = brent(&eval, a, b, fa, fb) {
                    return finish(phi, false);
                }
            }
            prev = (p, fp);
        }
    }
    // No root: loads from the undisturbed inflow (documented fallback, finite by construction).
    QuasiSteady {
        phi: vx.atan2(vy),
        converged: false,
        ..Default::default()
    }
}

/// Brent's root finder on a sign-changing bracket; rejects a sign change across a pole (the
/// residual must be small at the converged point).
fn brent(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64) -> Option<f64> {
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.abs() < fb.abs() {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut fa, &mut fb);
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..100 {
        if fb.abs() < 1e-14 {
            break;
        }
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 1e-13;
        let m = 0.5 * (c - b);
        if m.abs() <= tol {
            break;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol * m.signum() };
        fb = f(b);
        if !fb.is_finite() {
            return None;
        }
    }
    (fb.abs() < 1e-6).then_some(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat_polar() -> Polar {
        // thin-airfoil lift up to 10 deg, then a flat plate; constant small drag near zero
        let mut alpha = Vec::new();
        let mut cl = Vec::new();
        let mut cd = Vec::new();
        let mut a = -180.0f64;
        while a <= 180.0 + 1e-9 {
            let r = a.to_radians();
            alpha.push(r);
            cl.push(if a.abs() <= 10.0 {
                2.0 * PI * r
            } else {
                1.1 * (2.0 * r).sin()
            });
            cd.push(0.01 + 1.3 * r.sin().powi(2));
            a += 0.5;
        }
        let n = alpha.len();
        Polar::new("flat", alpha, cl, cd, vec![0.0; n], None, None, None).unwrap()
    }

    fn sec(r: f64) -> SectionSpec {
        SectionSpec {
            r,
            chord: 3.0,
            n_blades: 3.0,
            hub_radius: 1.5,
            tip_radius: 63.0,
        }
    }

    #[test]
    fn converged_solution_satisfies_momentum_balance() {
        // independent check: at the root, the blade-element thrust equals the momentum thrust
        // 4 pi r rho Vx^2 F a (1 - a) in the momentum region (a < 0.4)
        let p = flat_polar();
        let opt = BemOptions {
            axial_drag: true,
            tangential_drag: true,
            ..Default::default()
        };
        for (r, vx, vy, theta) in [
            (30.0, 10.0, 30.0, 0.05),
            (50.0, 8.0, 55.0, 0.01),
            (20.0, 12.0, 20.0, 0.15),
        ] {
            let s = sec(r);
            let q = solve(vx, vy, theta, &s, &p, &opt, None);
            assert!(q.converged);
            assert!(q.a < 0.4, "a = {}", q.a);
            let w2 = (vx - q.u).powi(2) + (vy + q.v).powi(2);
            let pt = p.at(q.phi - theta);
            let cn = pt.cl * q.phi.cos() + pt.cd * q.phi.sin();
            let ct = pt.cl * q.phi.sin() - pt.cd * q.phi.cos();
            let f = loss_factor(q.phi, &s, &opt);
            let blade_thrust = 3.0 * 0.5 * w2 * 3.0 * cn; // per unit length, rho = 1
            let momentum_thrust = 4.0 * PI * r * vx * vx * f * q.a * (1.0 - q.a);
            assert!(
                (blade_thrust / momentum_thrust - 1.0).abs() < 1e-8,
                "{blade_thrust} vs {momentum_thrust}"
            );
            let blade_torque = 3.0 * 0.5 * w2 * 3.0 * ct * r;
            let momentum_torque = 4.0 * PI * r.powi(3) * vx * (vy / r) * f * q.ap * (1.0 - q.a);
            assert!(
                (blade_torque / momentum_torque - 1.0).abs() < 1e-8,
                "{blade_torque} vs {momentum_torque}"
            );
            // the inflow angle is the angle of the induced relative velocity
            assert!((q.phi - (vx - q.u).atan2(vy + q.v)).abs() < 1e-9);
        }
    }

    #[test]
    fn skip_reuses_a_converged_angle_and_local_bracket_tracks_small_changes() {
        let p = flat_polar();
        let opt = BemOptions::default();
        let s = sec(30.0);
        let q = solve(10.0, 30.0, 0.05, &s, &p, &opt, None);
        let again = solve(10.0, 30.0, 0.05, &s, &p, &opt, Some(q.phi));
        assert!(again.skipped && again.phi == q.phi);
        let moved = solve(10.3, 30.0, 0.05, &s, &p, &opt, Some(q.phi));
        let fresh = solve(10.3, 30.0, 0.05, &s, &p, &opt, None);
        assert!(!moved.skipped && (moved.phi - fresh.phi).abs() < 1e-10);
    }

    #[test]
    fn every_sign_combination_of_inflow_gives_finite_induction() {
        let p = flat_polar();
        let opt = BemOptions::default();
        for vx in [-15.0, -3.0, 0.0, 1e-3, 4.0, 25.0] {
            for vy in [-60.0, -5.0, 0.0, 2.0, 80.0] {
                for theta in [-0.3, 0.0, 0.2, 1.5] {
                    let q = solve(vx, vy, theta, &sec(40.0), &p, &opt, None);
                    assert!(
                        q.u.is_finite() && q.v.is_finite() && q.phi.is_finite(),
                        "vx {vx} vy {vy} theta {theta}: {q:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn tip_section_carries_no_load() {
        let p = flat_polar();
        let opt = BemOptions::default();
        let q = solve(10.0, 70.0, 0.0, &sec(63.0), &p, &opt, None);
        assert_eq!((q.u, q.v), (10.0, -70.0));
    }
}
