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
    ResidualContext::new(vx, vy, theta, sec, polar, opt).eval(phi)
}

/// `(R_n, u, v, a, a')` of [`residual`].
type ResidualValue = (f64, f64, f64, f64, f64);

/// The residual of one section at fixed inflow: what does not depend on `phi` (inflow speed,
/// solidity, the loss-factor exponents' numerators) is computed once per solve. The arithmetic
/// is that of the formulas in the module documentation, operation for operation, so the result
/// is the same to the last bit whichever way it is called.
struct ResidualContext<'a> {
    vx: f64,
    vy: f64,
    theta: f64,
    speed: f64,
    sigma: f64,
    /// `B/2 (R_tip - r)` and `r` (tip loss on), `B/2 (r - R_hub)` and `R_hub` (hub loss on).
    tip: Option<(f64, f64)>,
    hub: Option<(f64, f64)>,
    polar: &'a Polar,
    opt: &'a BemOptions,
}

impl<'a> ResidualContext<'a> {
    fn new(
        vx: f64,
        vy: f64,
        theta: f64,
        sec: &SectionSpec,
        polar: &'a Polar,
        opt: &'a BemOptions,
    ) -> Self {
        ResidualContext {
            vx,
            vy,
            theta,
            // sqrt of the sum of squares, not `hypot` (several times slower; the speeds here
            // can neither overflow nor underflow): the same value to within an ulp.
            speed: (vx * vx + vy * vy).sqrt(),
            sigma: sec.n_blades * sec.chord / (2.0 * PI * sec.r),
            tip: opt
                .tip_loss
                .then(|| (sec.n_blades / 2.0 * (sec.tip_radius - sec.r), sec.r)),
            hub: (opt.hub_loss && sec.hub_radius > 0.0).then(|| {
                (
                    sec.n_blades / 2.0 * (sec.r - sec.hub_radius),
                    sec.hub_radius,
                )
            }),
            polar,
            opt,
        }
    }

    /// [`loss_factor`] with `s = |sin phi|` given.
    #[inline]
    fn loss_factor(&self, sin_phi: f64) -> f64 {
        let s = sin_phi.abs().max(1e-12);
        let mut f = 1.0;
        if let Some((num, r)) = self.tip {
            let x = num / (r * s);
            f *= 2.0 / PI * (-x.max(0.0)).exp().min(1.0).acos();
        }
        if let Some((num, r_hub)) = self.hub {
            let x = num / (r_hub * s);
            f *= 2.0 / PI * (-x.max(0.0)).exp().min(1.0).acos();
        }
        f
    }

    fn eval(&self, phi: f64) -> ResidualValue {
        let (vx, vy, opt) = (self.vx, self.vy, self.opt);
        let speed = self.speed;
        let (s, c) = phi.sin_cos();
        let (cl, cd) = self.polar.lift_drag(phi - self.theta);
        let cn = cl * c + if opt.axial_drag { cd * s } else { 0.0 };
        let ct = cl * s - if opt.tangential_drag { cd * c } else { 0.0 };
        let f = self.loss_factor(s).max(1e-12);
        let sigma = self.sigma;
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
}

/// The residual of one solve with its last evaluations remembered: the root a search ends on
/// is always a point it evaluated, so the induction there is looked up instead of recomputed.
struct Memo<'a> {
    ctx: ResidualContext<'a>,
    recent: [(u64, ResidualValue); MEMO_SLOTS],
    filled: usize,
    next: usize,
}

const MEMO_SLOTS: usize = 8;

impl<'a> Memo<'a> {
    fn new(ctx: ResidualContext<'a>) -> Self {
        Memo {
            ctx,
            recent: [(0, (0.0, 0.0, 0.0, 0.0, 0.0)); MEMO_SLOTS],
            filled: 0,
            next: 0,
        }
    }

    /// The normalised residual at `phi`.
    fn eval(&mut self, phi: f64) -> f64 {
        let value = self.ctx.eval(phi);
        self.recent[self.next] = (phi.to_bits(), value);
        self.next = (self.next + 1) % MEMO_SLOTS;
        self.filled = (self.filled + 1).min(MEMO_SLOTS);
        value.0
    }

    /// Slope of the residual at `phi` from the remembered evaluation nearest to it (within
    /// `1e-3` rad), `None` without one.
    fn slope_at(&self, phi: f64) -> Option<f64> {
        let bits = phi.to_bits();
        let (_, at) = self.recent[..self.filled]
            .iter()
            .find(|(b, _)| *b == bits)?;
        let (p, v) = self.recent[..self.filled]
            .iter()
            .map(|(b, v)| (f64::from_bits(*b), v))
            .filter(|(p, _)| *p != phi && (p - phi).abs() < 1e-3)
            .min_by(|a, b| (a.0 - phi).abs().total_cmp(&(b.0 - phi).abs()))?;
        let s = (at.0 - v.0) / (phi - p);
        (s.is_finite() && s != 0.0).then_some(s)
    }

    /// Everything at `phi`: remembered when `phi` was one of the last evaluations (the
    /// residual is a pure function of `phi`, so this is the value a new evaluation would give).
    fn full(&self, phi: f64) -> ResidualValue {
        let bits = phi.to_bits();
        self.recent[..self.filled]
            .iter()
            .find(|(b, _)| *b == bits)
            .map_or_else(|| self.ctx.eval(phi), |(_, v)| *v)
    }
}

/// Solves the quasi-steady induction of one section. `guess` is the previous inflow angle: when
/// it still satisfies the residual within `opt.skip_tolerance` it is reused, otherwise a small
/// bracket around it is tried before the full quadrant scan; a root found from the guess is kept
/// only when it lies in the region the scan searches first, so the region of the result never
/// depends on the history of the solves (`tests/bem_root_choice.rs`).
pub fn solve(
    vx: f64,
    vy: f64,
    theta: f64,
    sec: &SectionSpec,
    polar: &Polar,
    opt: &BemOptions,
    guess: Option<f64>,
) -> QuasiSteady {
    solve_tracked(vx, vy, theta, sec, polar, opt, guess, None).0
}

/// [`solve`] from the previous inflow angle `guess` and the slope `dR_n/dphi` of the residual
/// at it (`slope`, as returned by the previous solve): the first trial angle is the Newton step
/// `guess - R_n(guess) / slope` instead of a fixed offset, and secant steps follow, ended when
/// the residual is below `1e-14` or the step below Brent's tolerance (`2 eps |phi| + 1e-13`),
/// the accuracy of the bracketed solve. Returns the slope at the solution (a secant through the
/// solution and the trial angle nearest to it) for the next solve. Without a slope, or when the
/// steps leave the neighbourhood of the guess, it is [`solve`]; the root is the same one within
/// that tolerance (the result differs from [`solve`]'s by round-off, about 1e-13 rad).
#[allow(clippy::too_many_arguments)]
pub fn solve_tracked(
    vx: f64,
    vy: f64,
    theta: f64,
    sec: &SectionSpec,
    polar: &Polar,
    opt: &BemOptions,
    guess: Option<f64>,
    slope: Option<f64>,
) -> (QuasiSteady, Option<f64>) {
    if vx.abs() < ZERO_SPEED && vy.abs() < ZERO_SPEED {
        return (
            QuasiSteady {
                converged: true,
                ..Default::default()
            },
            None,
        );
    }
    if carries_no_circulation(sec, opt) {
        let phi = vx.atan2(vy);
        return (
            QuasiSteady {
                phi,
                u: vx,
                v: -vy,
                a: 1.0,
                ap: -1.0,
                converged: true,
                skipped: false,
            },
            None,
        );
    }
    let mut memo = Memo::new(ResidualContext::new(vx, vy, theta, sec, polar, opt));
    let q = solve_memo(&mut memo, vx, vy, opt, guess, slope);
    let slope = q.converged.then(|| memo.slope_at(q.phi)).flatten();
    (q, slope)
}

/// The scan points of region `(lo, hi)` (from the end nearest phi = 0, as the scan of
/// [`solve_memo`] visits them).
fn scan_point(lo: f64, hi: f64, i: usize) -> f64 {
    let t = i as f64 / SCAN_POINTS as f64;
    if hi < 0.0 {
        hi + (lo - hi) * t
    } else {
        lo + (hi - lo) * t
    }
}

/// Whether a root `phi` tracked from the previous solve lies in the region the scan of
/// [`solve_memo`] searches first, `(lo, hi)`: the scan's choice among the regions does not
/// depend on the history, so neither may the tracked one. (Within the region the tracked root is
/// kept; checking that the scan would meet no earlier sign change there costs three residual
/// evaluations per solve, 10 % of a floating rigid-turbine run, and no case was found where it
/// mattered: `tests/bem_root_choice.rs` starts 3696 solves from -5..25 deg.)
fn scan_would_pick(lo: f64, hi: f64, phi: f64) -> bool {
    phi >= lo.min(hi) && phi <= lo.max(hi)
}

fn solve_memo(
    memo: &mut Memo,
    vx: f64,
    vy: f64,
    opt: &BemOptions,
    guess: Option<f64>,
    slope: Option<f64>,
) -> QuasiSteady {
    let finish = |memo: &Memo, phi: f64, skipped: bool| {
        let (_, u, v, a, ap) = memo.full(phi);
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
    // The angle tracked from the previous solution is kept only when the scan below would pick
    // it: in the first region of `order`, inside the first scan interval whose ends change
    // sign. Near the tip at high tip-speed ratio the residual can have a pair of extra roots
    // between two scan points; tracking could follow a transient onto one of them and stay
    // there (a flexible blade's start-up did: axial induction 0.98 instead of 0.42 at 59 m,
    // Cp 0.37 instead of 0.49), while the scan's choice does not depend on the history.
    let tracked: Option<(f64, bool)> = 'guess: {
        if let Some(g) =
            guess.filter(|g| g.is_finite() && g.abs() > EPS_PHI && g.abs() < PI - EPS_PHI)
        {
            let r = memo.eval(g);
            if r.abs() < opt.skip_tolerance {
                break 'guess Some((g, true));
            }
            // secant iterations from the previous angle, within its half-plane (phi = 0 and +-pi are
            // singular); a sign change met on the way is handed to Brent's method
            let (lo_lim, hi_lim) = if g > 0.0 {
                (EPS_PHI, PI - EPS_PHI)
            } else {
                (-PI + EPS_PHI, -EPS_PHI)
            };
            // With the slope of the last solve: Newton's first step, then secant steps, while they
            // stay near the guess (the root moves little from one time step to the next).
            if let Some(s0) = slope.filter(|s| s.is_finite() && *s != 0.0) {
                let (mut pa, mut ra) = (g, r);
                let mut pb = g - r / s0;
                for _ in 0..8 {
                    if !(pb > lo_lim && pb < hi_lim) || (pb - g).abs() > 1e-2 {
                        break;
                    }
                    let rb = memo.eval(pb);
                    if !rb.is_finite() {
                        break;
                    }
                    // as precise as the skip above accepts the last angle
                    if rb.abs() < opt.skip_tolerance {
                        break 'guess Some((pb, false));
                    }
                    if rb == ra {
                        break;
                    }
                    let step = rb * (pb - pa) / (rb - ra);
                    if step.abs() <= 2.0 * f64::EPSILON * pb.abs() + 1e-13 && rb.abs() < 1e-8 {
                        break 'guess Some((pb, false));
                    }
                    (pa, ra) = (pb, rb);
                    pb -= step;
                }
            }
            let (mut p0, mut r0) = (g, r);
            let mut p1 = (g + 1e-4).min(hi_lim);
            if p1 == g {
                p1 = g - 1e-4;
            }
            let mut r1 = memo.eval(p1);
            for _ in 0..10 {
                if !r1.is_finite() {
                    break;
                }
                if r1.abs() < 1e-11 {
                    break 'guess Some((p1, false));
                }
                if r0 * r1 < 0.0 {
                    let (a, b, fa, fb) = if p0 < p1 {
                        (p0, p1, r0, r1)
                    } else {
                        (p1, p0, r1, r0)
                    };
                    if let Some(phi) = brent(&mut |p| memo.eval(p), a, b, fa, fb) {
                        break 'guess Some((phi, false));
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
                r1 = memo.eval(p1);
            }
        }
        None
    };
    if let Some((phi, skipped)) = tracked
        && scan_would_pick(order[0].0, order[0].1, phi)
    {
        return finish(memo, phi, skipped);
    }
    for (lo, hi) in order {
        // scan from the end nearest phi = 0 where the usual solutions lie
        let point = |i: usize| scan_point(lo, hi, i);
        let mut prev = (point(0), memo.eval(point(0)));
        for i in 1..=SCAN_POINTS {
            let p = point(i);
            let fp = memo.eval(p);
            if prev.1.is_finite() && fp.is_finite() && prev.1 * fp <= 0.0 {
                let (a, b, fa, fb) = if prev.0 < p {
                    (prev.0, p, prev.1, fp)
                } else {
                    (p, prev.0, fp, prev.1)
                };
                if let Some(phi) = brent(&mut |p| memo.eval(p), a, b, fa, fb) {
                    return finish(memo, phi, false);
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
fn brent(
    f: &mut impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
) -> Option<f64> {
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
