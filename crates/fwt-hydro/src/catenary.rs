//! Quasi-static elastic catenary line with partial seabed contact and seabed friction — the
//! "MSQS" model of MAP++ and FAST (Jonkman 2007, NREL/TP-500-41958, section 4.2; thesis 2.2.1).
//!
//! A line of unstretched length `L`, weight in water per unit length `w`, axial stiffness `EA` and
//! seabed friction coefficient `CB` hangs between a fixed anchor on a horizontal seabed and a
//! fairlead `l` metres away horizontally and `h` metres higher. The unknowns are the horizontal and
//! vertical tension at the fairlead, `HF > 0` and `VF`; they satisfy the two closure equations
//! `x(HF, VF) = l`, `z(HF, VF) = h` with, for a fully suspended line (`VF >= w L`, no seabed contact):
//!
//! ```text
//!   x = HF/w [asinh(VF/HF) - asinh((VF - w L)/HF)] + HF L / EA
//!   z = HF/w [sqrt(1 + (VF/HF)^2) - sqrt(1 + ((VF - w L)/HF)^2)] + (VF L - w L^2 / 2) / EA
//! ```
//!
//! and, when a length `LB = L - VF/w` rests on the seabed (`VF < w L`):
//!
//! ```text
//!   x = LB + HF/w asinh(VF/HF) + HF L / EA
//!         + CB w / (2 EA) [ -LB^2 + (LB - HF/(CB w)) max(LB - HF/(CB w), 0) ]
//!   z = HF/w [sqrt(1 + (VF/HF)^2) - 1] + VF^2 / (2 EA w)
//! ```
//!
//! Both forms and their first derivatives agree at `VF = w L`, so the regime switch inside Newton
//! is smooth. Anchor tensions: suspended `HA = HF`, `VA = VF - w L`; touching
//! `HA = max(HF - CB w LB, 0)`, `VA = 0`.
//!
//! Solution: Newton on the closure equations with the analytic 2x2 Jacobian `J = d(x, z)/d(HF, VF)`,
//! a step limit that keeps `HF` and `VF` positive, and a backtracking line search on the residual
//! norm; the start is the previous solution when the caller has one, otherwise the closed-form
//! guess of MAP++/FAST (`lambda0 = sqrt(3 ((L^2 - h^2)/l^2 - 1))`, 0.2 for a taut chord, 1e6 for a
//! vertical line; `HF = |w l / (2 lambda0)|`, `VF = w/2 (h / tanh(lambda0) + L)`).
//! The derivatives of the solution with respect to the fairlead position in the line plane,
//! `d(HF, VF)/d(l, h) = J^-1`, follow by implicit differentiation of the closure equations.
//!
//! Limits handled in closed form (all continuous with the Newton solutions next to them):
//! - [`Regime::Slack`]: the line is long enough to hang vertically from the fairlead with the rest
//!   lying (not straight) on the seabed: `l <= L - V0/w` with `V0 = EA (sqrt(1 + 2 h w / EA) - 1)`.
//!   Then `HF = 0`, `VF = V0`. MAP++ stops with "line too long" (its `LMax` check, error 59) here;
//!   this model returns the limit it tends to (`HF -> 0` with `dHF/dl -> 0`), so a run that passes
//!   through such a pose does not fail.
//! - [`Regime::Vertical`]: `l = 0` with a taut suspended line: `HF = 0`,
//!   `VF = (h - L) EA / L + w L / 2`.
//!
//! A chord longer than `L` is not an error here: the elastic line stretches (taut, suspended
//! solution), as in MAP++. Whether such a pose is acceptable as the *initial* layout is decided by
//! the mooring system (`catenary_mooring`), which refuses it.
//!
//! ## Example: line 1 of the ITI barge at rest (MAP++ summary: H = 95259.486 N, V = 257299.002 N)
//! ```
//! use fwt_hydro::catenary::{CatenaryLine, LineProperties, Regime};
//! let line = CatenaryLine::new(LineProperties {
//!     unstretched_length: 473.312,
//!     weight_per_length: LineProperties::weight_in_water(130.403, 0.0809, 1025.0, 9.80665),
//!     axial_stiffness: 589.0e6,
//!     seabed_friction: 1.0,
//!     seabed_contact: true,
//! }).unwrap();
//! let s = line.solve(366.92f64.hypot(151.985), 146.0, None).unwrap();
//! assert!((s.horizontal - 95259.486).abs() < 0.01 && (s.vertical - 257299.002).abs() < 0.01);
//! assert_eq!(s.regime, Regime::TouchdownNoAnchorTension); // friction takes all before the anchor
//! let dh_dl = s.derivatives[(0, 0)]; // N/m, horizontal line stiffness at the fairlead
//! assert!(dh_dl > 0.0);
//! ```

use nalgebra::Matrix2;

/// Why a line could not be built or solved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CatenaryError {
    /// A line property is unusable (non-positive length, weight or EA, negative CB, NaN).
    #[error("invalid line property `{name}`: {reason}")]
    InvalidParameter { name: &'static str, reason: String },
    /// The fairlead position relative to the anchor is outside what the model covers.
    #[error("line geometry not supported (l = {l} m, h = {h} m): {reason}")]
    Geometry { l: f64, h: f64, reason: String },
    /// Newton did not reach the tolerance.
    #[error(
        "catenary Newton did not converge at l = {l} m, h = {h} m after {iterations} iterations (closure residual {residual:.3e} m)"
    )]
    NoConvergence {
        l: f64,
        h: f64,
        iterations: usize,
        residual: f64,
    },
}

/// Properties of one homogeneous line (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineProperties {
    /// Unstretched length `L` (m).
    pub unstretched_length: f64,
    /// Weight in water per unit length `w` (N/m), see [`LineProperties::weight_in_water`].
    pub weight_per_length: f64,
    /// Axial stiffness `EA` (N).
    pub axial_stiffness: f64,
    /// Seabed friction coefficient `CB` (-); 0 for a frictionless seabed.
    pub seabed_friction: f64,
    /// `false` ignores the seabed (MAP++ line flag `omit_contact`): the suspended equations are
    /// used for every `VF`.
    pub seabed_contact: bool,
}

impl LineProperties {
    /// `w = (mass_per_length - rho pi d^2 / 4) g` (N/m): weight minus buoyancy of the displaced
    /// volume of a cylinder of diameter `d`, as MAP++ computes `omega`.
    pub fn weight_in_water(mass_per_length: f64, diameter: f64, rho: f64, gravity: f64) -> f64 {
        (mass_per_length - rho * std::f64::consts::PI * diameter * diameter / 4.0) * gravity
    }

    /// Checks the properties; NaN fails every check.
    pub fn validate(&self) -> Result<(), CatenaryError> {
        let bad = |name, reason: &str| {
            Err(CatenaryError::InvalidParameter {
                name,
                reason: reason.to_string(),
            })
        };
        if !(self.unstretched_length > 0.0) || !self.unstretched_length.is_finite() {
            return bad("unstretched_length", "must be positive and finite");
        }
        if !(self.weight_per_length > 0.0) || !self.weight_per_length.is_finite() {
            // A buoyant or weightless line has no catenary with seabed contact; see docs/mooring.md.
            return bad(
                "weight_per_length",
                "must be positive and finite (line heavier than the water it displaces)",
            );
        }
        if !(self.axial_stiffness > 0.0) || !self.axial_stiffness.is_finite() {
            return bad("axial_stiffness", "EA must be positive and finite");
        }
        if !(self.seabed_friction >= 0.0) || !self.seabed_friction.is_finite() {
            return bad("seabed_friction", "CB must be non-negative and finite");
        }
        Ok(())
    }
}

/// Which form of the solution holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Regime {
    /// No seabed contact (`VF >= w L`, or contact omitted).
    Suspended,
    /// Part of the line on the seabed, tension left at the anchor (`HF > CB w LB`).
    Touchdown,
    /// Part of the line on the seabed, friction takes all of the horizontal tension before the
    /// anchor (`HF <= CB w LB`): anchor tension zero.
    TouchdownNoAnchorTension,
    /// `HF = 0`: the line hangs vertically from the fairlead and the rest lies on the seabed.
    Slack,
    /// `HF = 0`: fairlead vertically above the anchor, line taut and suspended.
    Vertical,
}

/// A converged line state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LineSolution {
    /// Horizontal fairlead tension `HF` (N).
    pub horizontal: f64,
    /// Vertical fairlead tension `VF` (N), positive when the line pulls the fairlead down.
    pub vertical: f64,
    /// Horizontal anchor tension `HA` (N).
    pub anchor_horizontal: f64,
    /// Vertical anchor tension `VA` (N), positive when the line pulls the anchor up.
    pub anchor_vertical: f64,
    /// Unstretched length resting on the seabed `LB` (m).
    pub grounded_length: f64,
    pub regime: Regime,
    /// Newton iterations used (0 for the closed-form regimes).
    pub iterations: usize,
    /// `d(HF, VF)/d(l, h)`: rows `HF`, `VF`; columns `l`, `h`.
    pub derivatives: Matrix2<f64>,
}

impl LineSolution {
    /// Fairlead tension magnitude (N), MAP++'s `T[n]` / `tension_fair`.
    pub fn fairlead_tension(&self) -> f64 {
        self.horizontal.hypot(self.vertical)
    }
    /// Anchor tension magnitude (N), MAP++'s `tension_anch`.
    pub fn anchor_tension(&self) -> f64 {
        self.anchor_horizontal.hypot(self.anchor_vertical)
    }
}

/// Closure equations and their Jacobian at one `(HF, VF)`.
#[derive(Clone, Copy, Debug)]
struct Closure {
    x: f64,
    z: f64,
    /// `d(x, z)/d(HF, VF)`.
    jac: Matrix2<f64>,
    grounded: f64,
    touching: bool,
}

/// Newton settings; the defaults reach the closure equations to ~1e-12 of the line length.
const MAX_ITERATIONS: usize = 100;
const REL_TOL: f64 = 1e-11;

/// One elastic catenary line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CatenaryLine {
    props: LineProperties,
}

/// `asinh(v / h)` for `h > 0` given `hyp = sqrt(h^2 + v^2)`: `sign(v) ln_1p(a + a^2 / (1 + hyp/h))`
/// with `a = |v| / h`, the identity `asinh(a) = ln(a + sqrt(1 + a^2))` in a form exact in relative
/// precision for small `a` (no cancellation) and without a second square root.
fn asinh_over(v: f64, h: f64, hyp: f64) -> f64 {
    let a = v.abs() / h;
    (a + a * a / (1.0 + hyp / h)).ln_1p().copysign(v)
}

impl CatenaryLine {
    pub fn new(props: LineProperties) -> Result<Self, CatenaryError> {
        props.validate()?;
        Ok(CatenaryLine { props })
    }

    pub fn properties(&self) -> &LineProperties {
        &self.props
    }

    /// `x(HF, VF)`, `z(HF, VF)` and `d(x, z)/d(HF, VF)` for `HF > 0`.
    fn closure(&self, hf: f64, vf: f64) -> Closure {
        let p = &self.props;
        let (w, l_u, ea, cb) = (
            p.weight_per_length,
            p.unstretched_length,
            p.axial_stiffness,
            p.seabed_friction,
        );
        let wl = w * l_u;
        // sqrt(HF^2 + VF^2) and asinh(VF/HF) from it (`asinh_over`): libm's hypot and the
        // asinh built on it were a fifth of a floating run; line tensions (< 1e150 N) square
        // without overflow.
        let hyp1 = (hf * hf + vf * vf).sqrt();
        let as1 = asinh_over(vf, hf, hyp1);
        if vf >= wl || !p.seabed_contact {
            let va = vf - wl;
            let hyp2 = (hf * hf + va * va).sqrt();
            let as2 = asinh_over(va, hf, hyp2);
            let x = hf / w * (as1 - as2) + hf * l_u / ea;
            let z = (hyp1 - hyp2) / w + (vf * l_u - 0.5 * w * l_u * l_u) / ea;
            let dxdh = (as1 - as2 - vf / hyp1 + va / hyp2) / w + l_u / ea;
            let cross = (hf / hyp1 - hf / hyp2) / w;
            let dzdv = (vf / hyp1 - va / hyp2) / w + l_u / ea;
            Closure {
                x,
                z,
                jac: Matrix2::new(dxdh, cross, cross, dzdv),
                grounded: 0.0,
                touching: false,
            }
        } else {
            let lb = l_u - vf / w;
            // Length over which friction builds up the anchor-side tension deficit.
            let x0 = if cb > 0.0 {
                hf / (cb * w)
            } else {
                f64::INFINITY
            };
            let (friction, dfric_dh, dfric_dv) = if lb > x0 {
                let e = lb - x0;
                (
                    0.5 * cb * w / ea * (e * e - lb * lb),
                    -e / ea,
                    hf / (w * ea),
                )
            } else {
                (-0.5 * cb * w / ea * lb * lb, 0.0, cb * lb / ea)
            };
            let x = lb + hf / w * as1 + hf * l_u / ea + friction;
            let z = (hyp1 - hf) / w + vf * vf / (2.0 * ea * w);
            let dxdh = (as1 - vf / hyp1) / w + l_u / ea + dfric_dh;
            let dxdv = -1.0 / w + hf / (w * hyp1) + dfric_dv;
            let dzdh = (hf / hyp1 - 1.0) / w;
            let dzdv = vf / (w * hyp1) + vf / (ea * w);
            Closure {
                x,
                z,
                jac: Matrix2::new(dxdh, dxdv, dzdh, dzdv),
                grounded: lb,
                touching: true,
            }
        }
    }

    /// Closure residual `(x(HF, VF) - l, z(HF, VF) - h)` (m): zero at a solution. `HF > 0`.
    pub fn closure_residual(&self, hf: f64, vf: f64, l: f64, h: f64) -> [f64; 2] {
        let c = self.closure(hf, vf);
        [c.x - l, c.z - h]
    }

    /// The MAP++/FAST closed-form start `(HF, VF)` for a fairlead at `(l, h)`.
    pub fn initial_guess(&self, l: f64, h: f64) -> (f64, f64) {
        let p = &self.props;
        let (w, l_u) = (p.weight_per_length, p.unstretched_length);
        let lambda: f64 = if l <= 1e-2 {
            1e6
        } else if l.hypot(h) >= l_u {
            0.2
        } else {
            (3.0 * ((l_u * l_u - h * h) / (l * l) - 1.0)).sqrt()
        };
        // The guess must be strictly positive for Newton; the floor is far below any real tension.
        let hf = (w * l / (2.0 * lambda)).abs().max(1e-6 * w * l_u);
        let vf = 0.5 * w * (h / lambda.tanh() + l_u);
        (hf, vf.max(1e-6 * w * l_u))
    }

    /// `VF` of a line hanging vertically (`HF = 0`) from a fairlead `h` above the seabed, and
    /// whether it reaches the seabed with length to spare ([`Regime::Slack`] possible).
    fn vertical_hanging(&self, h: f64) -> (f64, bool) {
        let p = &self.props;
        let (w, ea) = (p.weight_per_length, p.axial_stiffness);
        // z = V/w + V^2/(2 EA w) = h, written to avoid cancellation when 2 h w << EA.
        let q = 2.0 * h * w / ea;
        let v0 = ea * q / ((1.0 + q).sqrt() + 1.0);
        (v0, p.seabed_contact && v0 < w * p.unstretched_length)
    }

    /// Solves for the fairlead tensions with the fairlead `l >= 0` m horizontally from the anchor
    /// and `h > 0` m above it, starting from `start = (HF, VF)` when given (a previous solution),
    /// otherwise (or if that start fails) from [`CatenaryLine::initial_guess`].
    pub fn solve(
        &self,
        l: f64,
        h: f64,
        start: Option<(f64, f64)>,
    ) -> Result<LineSolution, CatenaryError> {
        if !(l >= 0.0) || !l.is_finite() || !h.is_finite() {
            return Err(CatenaryError::Geometry {
                l,
                h,
                reason: "horizontal span must be finite and non-negative".into(),
            });
        }
        if !(h > 0.0) {
            return Err(CatenaryError::Geometry {
                l,
                h,
                reason: "the fairlead must be above the anchor (seabed)".into(),
            });
        }
        let p = self.props;
        let (w, l_u, ea) = (p.weight_per_length, p.unstretched_length, p.axial_stiffness);
        let (v0, can_hang) = self.vertical_hanging(h);
        if can_hang && l <= l_u - v0 / w {
            // Slack: HF = 0, VF = V0(h); dVF/dh from d/dh of V/w + V^2/(2 EA w) = h.
            return Ok(LineSolution {
                horizontal: 0.0,
                vertical: v0,
                anchor_horizontal: 0.0,
                anchor_vertical: 0.0,
                grounded_length: l_u - v0 / w,
                regime: Regime::Slack,
                iterations: 0,
                derivatives: Matrix2::new(0.0, 0.0, 0.0, w / (1.0 + v0 / ea)),
            });
        }
        if l == 0.0 {
            let vf = (h - l_u) * ea / l_u + 0.5 * w * l_u;
            let va = vf - w * l_u;
            if !(va > 0.0) {
                return Err(CatenaryError::Geometry {
                    l,
                    h,
                    reason: "vertical line longer than the height with seabed contact omitted"
                        .into(),
                });
            }
            // Limits HF -> 0 of the suspended Jacobian: diag(ln(VF/VA)/w + L/EA, L/EA).
            let dxdh = (vf / va).ln() / w + l_u / ea;
            return Ok(LineSolution {
                horizontal: 0.0,
                vertical: vf,
                anchor_horizontal: 0.0,
                anchor_vertical: va,
                grounded_length: 0.0,
                regime: Regime::Vertical,
                iterations: 0,
                derivatives: Matrix2::new(1.0 / dxdh, 0.0, 0.0, ea / l_u),
            });
        }
        let warm =
            start.filter(|&(hf, vf)| hf > 0.0 && vf > 0.0 && hf.is_finite() && vf.is_finite());
        // A warm start that fails (e.g. a jump across a regime far away) falls back to the cold start.
        if let Some(s) = warm
            && let Ok(sol) = self.newton(l, h, s)
        {
            return Ok(sol);
        }
        self.newton(l, h, self.initial_guess(l, h))
    }

    fn newton(&self, l: f64, h: f64, start: (f64, f64)) -> Result<LineSolution, CatenaryError> {
        let p = self.props;
        let tol = REL_TOL * (p.unstretched_length + l + h);
        let (mut hf, mut vf) = start;
        let mut c = self.closure(hf, vf);
        let mut r = [c.x - l, c.z - h];
        let mut norm = (r[0] * r[0] + r[1] * r[1]).sqrt();
        for it in 0..MAX_ITERATIONS {
            if norm <= tol {
                return self.finish(hf, vf, &c, it, l, h);
            }
            let det = c.jac.determinant();
            if !(det.abs() > 0.0) || !det.is_finite() {
                break;
            }
            let j = &c.jac;
            let dh = -(j[(1, 1)] * r[0] - j[(0, 1)] * r[1]) / det;
            let dv = -(-j[(1, 0)] * r[0] + j[(0, 0)] * r[1]) / det;
            // Keep HF and VF positive: at most 90 % of the way to zero in one step.
            let mut alpha: f64 = 1.0;
            if hf + dh < 0.1 * hf {
                alpha = alpha.min(0.9 * hf / -dh);
            }
            if vf + dv < 0.1 * vf {
                alpha = alpha.min(0.9 * vf / -dv);
            }
            // Backtracking on the residual norm (Armijo with a small slope factor).
            let mut accepted = false;
            for _ in 0..40 {
                let (h1, v1) = (hf + alpha * dh, vf + alpha * dv);
                let c1 = self.closure(h1, v1);
                let r1 = [c1.x - l, c1.z - h];
                let n1 = (r1[0] * r1[0] + r1[1] * r1[1]).sqrt();
                if n1.is_finite() && n1 <= (1.0 - 1e-4 * alpha) * norm {
                    (hf, vf, c, r, norm) = (h1, v1, c1, r1, n1);
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                // No descent along the Newton direction: either converged to round-off or stuck.
                if norm <= 1e3 * tol {
                    return self.finish(hf, vf, &c, it + 1, l, h);
                }
                return Err(CatenaryError::NoConvergence {
                    l,
                    h,
                    iterations: it + 1,
                    residual: norm,
                });
            }
        }
        if norm <= tol {
            return self.finish(hf, vf, &c, MAX_ITERATIONS, l, h);
        }
        Err(CatenaryError::NoConvergence {
            l,
            h,
            iterations: MAX_ITERATIONS,
            residual: norm,
        })
    }

    fn finish(
        &self,
        hf: f64,
        vf: f64,
        c: &Closure,
        iterations: usize,
        l: f64,
        h: f64,
    ) -> Result<LineSolution, CatenaryError> {
        let p = self.props;
        let derivatives = c.jac.try_inverse().ok_or(CatenaryError::NoConvergence {
            l,
            h,
            iterations,
            residual: f64::NAN,
        })?;
        let (anchor_horizontal, anchor_vertical, regime) = if c.touching {
            let ha = hf - p.seabed_friction * p.weight_per_length * c.grounded;
            if ha > 0.0 {
                (ha, 0.0, Regime::Touchdown)
            } else {
                (0.0, 0.0, Regime::TouchdownNoAnchorTension)
            }
        } else {
            (
                hf,
                vf - p.weight_per_length * p.unstretched_length,
                Regime::Suspended,
            )
        };
        Ok(LineSolution {
            horizontal: hf,
            vertical: vf,
            anchor_horizontal,
            anchor_vertical,
            grounded_length: c.grounded,
            regime,
            iterations,
            derivatives,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn asinh_from_the_hypotenuse_is_libm_s() {
        let mut worst = 0.0f64;
        for &h in &[1e-6, 0.3, 1.0, 7.5e5, 3e7] {
            for k in -400..=400 {
                let v = h * (k as f64 / 40.0).powi(3) * if k % 7 == 0 { 1e-9 } else { 1.0 };
                let hyp = (h * h + v * v).sqrt();
                let exact = (v / h).asinh();
                let got = asinh_over(v, h, hyp);
                let rel = if exact == 0.0 {
                    got.abs()
                } else {
                    ((got - exact) / exact).abs()
                };
                worst = worst.max(rel);
            }
        }
        eprintln!("asinh_over: worst relative difference to libm {worst:.1e}");
        assert!(worst < 2e-15, "{worst}");
    }

    fn iti_line() -> CatenaryLine {
        CatenaryLine::new(LineProperties {
            unstretched_length: 473.312,
            weight_per_length: LineProperties::weight_in_water(130.403, 0.0809, 1025.0, 9.80665),
            axial_stiffness: 589.0e6,
            seabed_friction: 1.0,
            seabed_contact: true,
        })
        .unwrap()
    }

    #[test]
    fn weight_in_water_matches_map_summary_omega() {
        // MAP++ summary of the reference run: omega = 1227.15 N/m.
        let w = LineProperties::weight_in_water(130.403, 0.0809, 1025.0, 9.80665);
        assert!((w - 1227.15).abs() < 0.01, "{w}");
    }

    #[test]
    fn iti_barge_line_matches_map_summary() {
        // Line 1 of the ITI barge: anchor (386.92, 171.985, -150), fairlead (20, 20, -4).
        let l = (366.92f64).hypot(151.985);
        let s = iti_line().solve(l, 146.0, None).unwrap();
        // MAP++ summary: H = 95259.486 N, V = 257299.002 N, Lb = 263.640 m (its own tolerances).
        assert!((s.horizontal - 95259.486).abs() < 1.0, "{s:?}");
        assert!((s.vertical - 257299.002).abs() < 1.0, "{s:?}");
        assert!((s.grounded_length - 263.640).abs() < 1e-2, "{s:?}");
        assert_eq!(s.regime, Regime::TouchdownNoAnchorTension);
    }
}
