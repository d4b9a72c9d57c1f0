//! Airfoil polars: Cl, Cd, Cm against angle of attack over -180..180 deg, and the quantities
//! Oye's dynamic stall model needs (zero-lift angle, attached-flow lift slope, steady
//! separation function, fully separated lift).
//!
//! Two file formats are read: AeroDyn airfoil files (`AirfoilInfo v1.0x`, first table only) and
//! the project's own plain-text polar format ([`Polar::to_project_text`] documents it).

use std::f64::consts::PI;
use std::path::Path;

use crate::error::AeroError;

/// Angle (rad) above which AeroDyn switches unsteady aerodynamics off (its `UACutout` default,
/// 45 deg); the dynamic-stall correction is blended out over the 5 deg below it.
pub const UA_CUTOUT: f64 = 45.0 * PI / 180.0;
const UA_CUTOUT_BLEND: f64 = 5.0 * PI / 180.0;

/// Parameters of Oye's one-state dynamic stall model for one airfoil.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StallParams {
    /// Zero-lift angle of attack (rad).
    pub alpha0: f64,
    /// Slope of the fully attached lift line `Cl_att = cl_alpha (alpha - alpha0)` (1/rad).
    pub cl_alpha: f64,
    /// Non-dimensional time constant: `T_f = t_f0 * c / (2 V_rel)` (AeroDyn's `T_f0`).
    pub t_f0: f64,
}

/// Coefficients at one angle of attack.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PolarPoint {
    pub cl: f64,
    pub cd: f64,
    pub cm: f64,
    /// Steady separation function (1 = attached, 0 = fully separated).
    pub f_st: f64,
    /// Fully separated lift coefficient.
    pub cl_fs: f64,
    /// Fully attached (inviscid) lift coefficient `cl_alpha (alpha - alpha0)`.
    pub cl_att: f64,
    /// Weight of the dynamic-stall correction: 1 below the cut-out blend, 0 beyond [`UA_CUTOUT`]
    /// or for airfoils without a stall model.
    pub ua_weight: f64,
}

/// One airfoil polar with derived dynamic-stall tables.
#[derive(Clone, Debug)]
pub struct Polar {
    /// Airfoil name (file stem or the `name` key).
    pub name: String,
    alpha: Vec<f64>,
    cl: Vec<f64>,
    cd: Vec<f64>,
    cm: Vec<f64>,
    f_st: Vec<f64>,
    cl_fs: Vec<f64>,
    /// `None` when the polar has no lift slope (a cylinder): dynamic stall is off.
    pub stall: Option<StallParams>,
    /// Uniform buckets over the angle range, each holding the first table row above the
    /// bucket's start: the interval search costs a step or two instead of a binary search (the
    /// look-up is the most frequent operation of the BEM solve).
    buckets: Vec<u32>,
    bucket_width: f64,
    /// `1 / bucket_width` and, per table interval, `1 / (alpha[k+1] - alpha[k])`: the look-up
    /// multiplies (its two divisions were a third of its cost).
    inv_bucket_width: f64,
    inv_spacing: Vec<f64>,
}

/// Wraps an angle into [-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    if (-PI..=PI).contains(&a) {
        a
    } else {
        a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor()
    }
}

impl Polar {
    /// Builds a polar from tables (alpha in rad, strictly increasing). `alpha0` and `cl_alpha`
    /// are derived from the table where not given (see [`derive_stall_line`]); `t_f0` defaults to 3.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: impl Into<String>,
        alpha: Vec<f64>,
        cl: Vec<f64>,
        cd: Vec<f64>,
        cm: Vec<f64>,
        alpha0: Option<f64>,
        cl_alpha: Option<f64>,
        t_f0: Option<f64>,
    ) -> Result<Self, AeroError> {
        let name = name.into();
        let n = alpha.len();
        if n < 2 || cl.len() != n || cd.len() != n || cm.len() != n {
            return Err(AeroError::Invalid(format!(
                "polar `{name}`: need at least 2 rows and equal column lengths (alpha {n}, cl {}, cd {}, cm {})",
                cl.len(),
                cd.len(),
                cm.len()
            )));
        }
        for k in 0..n {
            if !(alpha[k].is_finite()
                && cl[k].is_finite()
                && cd[k].is_finite()
                && cm[k].is_finite())
            {
                return Err(AeroError::Invalid(format!(
                    "polar `{name}`: non-finite value in row {}",
                    k + 1
                )));
            }
            if k > 0 && alpha[k] <= alpha[k - 1] {
                return Err(AeroError::Invalid(format!(
                    "polar `{name}`: angles of attack must increase strictly (row {}: {} deg after {} deg)",
                    k + 1,
                    alpha[k].to_degrees(),
                    alpha[k - 1].to_degrees()
                )));
            }
        }
        let mut polar = Polar {
            name,
            alpha,
            cl,
            cd,
            cm,
            f_st: vec![0.0; n],
            cl_fs: vec![0.0; n],
            stall: None,
            buckets: Vec::new(),
            bucket_width: 1.0,
            inv_bucket_width: 1.0,
            inv_spacing: Vec::new(),
        };
        polar.build_buckets();
        let t_f0 = t_f0.unwrap_or(3.0);
        if let Some((a0, slope)) =
            derive_stall_line(&polar.alpha, &polar.cl, &polar.cd, alpha0, cl_alpha)
        {
            polar.stall = Some(StallParams {
                alpha0: a0,
                cl_alpha: slope,
                t_f0,
            });
            polar.build_separation_tables();
        } else {
            polar.cl_fs.clone_from(&polar.cl);
        }
        Ok(polar)
    }

    fn build_buckets(&mut self) {
        let n = self.alpha.len();
        let count = 4 * n;
        let (lo, hi) = (self.alpha[0], self.alpha[n - 1]);
        self.bucket_width = (hi - lo) / count as f64;
        self.inv_bucket_width = 1.0 / self.bucket_width;
        self.inv_spacing = self.alpha.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        self.buckets = (0..count)
            .map(|b| {
                let start = lo + b as f64 * self.bucket_width;
                self.alpha.partition_point(|&x| x <= start) as u32
            })
            .collect();
    }

    /// Index of the first row with `alpha > a`, for `alpha[0] < a < alpha[n-1]` (the same as
    /// `partition_point(|x| x <= a)`).
    #[inline]
    fn first_above(&self, a: f64) -> usize {
        let n = self.alpha.len();
        // (the steps below correct an index that the rounding of the product moves)
        let b =
            (((a - self.alpha[0]) * self.inv_bucket_width) as usize).min(self.buckets.len() - 1);
        let mut j = self.buckets[b] as usize;
        // The bucket's start is at or below `a` (rounding aside, which the backward step fixes).
        while j > 0 && self.alpha[j - 1] > a {
            j -= 1;
        }
        while j < n && self.alpha[j] <= a {
            j += 1;
        }
        j
    }

    /// Steady separation function and fully separated lift, following the Kirchhoff relation
    /// `Cl = Cl_att ((1 + sqrt f)/2)^2` (Hansen et al., Risoe-R-1354), made monotonic away from the
    /// attached region and consistent (`Cl = f Cl_att + (1 - f) Cl_fs`) at every table row.
    fn build_separation_tables(&mut self) {
        let Some(p) = self.stall else { return };
        let n = self.alpha.len();
        let mut cl_att = vec![0.0; n];
        for k in 0..n {
            let att = p.cl_alpha * (self.alpha[k] - p.alpha0);
            cl_att[k] = att;
            let (f, fs) = if att.abs() < 1e-12 {
                (1.0, self.cl[k] / 2.0)
            } else {
                let ratio = (self.cl[k] / att).max(0.0);
                let f = (2.0 * ratio.sqrt() - 1.0).powi(2);
                if f < 1.0 && ratio < 1.0 {
                    let f = f.max(0.0);
                    (f, (self.cl[k] - att * f) / (1.0 - f))
                } else {
                    (1.0, self.cl[k] / 2.0)
                }
            };
            self.f_st[k] = f;
            self.cl_fs[k] = fs;
        }
        // Beyond the last minimum of f on each side of alpha0 the flow is taken as fully
        // separated: otherwise deep-stall and reversed-flow rows could look "attached" again.
        let i0 = self.alpha.partition_point(|&a| a < p.alpha0).min(n - 1);
        let i_high = (i0..n)
            .min_by(|&a, &b| self.f_st[a].total_cmp(&self.f_st[b]))
            .unwrap_or(n - 1);
        let i_low = (0..=i0)
            .rev()
            .min_by(|&a, &b| self.f_st[a].total_cmp(&self.f_st[b]))
            .unwrap_or(0);
        for k in (i_high..n).chain(0..=i_low) {
            self.f_st[k] = 0.0;
            self.cl_fs[k] = self.cl[k];
        }
        for k in 0..n {
            let denom = cl_att[k] - self.cl_fs[k];
            self.f_st[k] = if denom.abs() > 1e-12 {
                ((self.cl[k] - self.cl_fs[k]) / denom).clamp(0.0, 1.0)
            } else {
                1.0
            };
        }
    }

    /// Number of table rows.
    pub fn len(&self) -> usize {
        self.alpha.len()
    }
    /// True for an empty table (never for a constructed polar).
    pub fn is_empty(&self) -> bool {
        self.alpha.is_empty()
    }
    /// Table angles (rad).
    pub fn alpha_table(&self) -> &[f64] {
        &self.alpha
    }
    /// Table columns (cl, cd, cm).
    pub fn coefficient_tables(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.cl, &self.cd, &self.cm)
    }

    /// Coefficients at `alpha` (rad, any value: wrapped into [-pi, pi]); linear interpolation,
    /// constant beyond the ends of a table that does not cover the full circle.
    pub fn at(&self, alpha: f64) -> PolarPoint {
        let a = wrap_angle(alpha);
        let (k, w) = self.bracket(a);
        let lerp = |v: &[f64]| v[k] + w * (v[k + 1] - v[k]);
        let (cl_att, ua_weight) = match self.stall {
            Some(p) => {
                let excess = a.abs() - (UA_CUTOUT - UA_CUTOUT_BLEND);
                let weight = if excess <= 0.0 {
                    1.0
                } else {
                    (1.0 - excess / UA_CUTOUT_BLEND).max(0.0)
                };
                (p.cl_alpha * (a - p.alpha0), weight)
            }
            None => (0.0, 0.0),
        };
        PolarPoint {
            cl: lerp(&self.cl),
            cd: lerp(&self.cd),
            cm: lerp(&self.cm),
            f_st: lerp(&self.f_st),
            cl_fs: lerp(&self.cl_fs),
            cl_att,
            ua_weight,
        }
    }

    /// Lift and drag coefficients at `alpha`: the `cl` and `cd` of [`Polar::at`], bit for bit,
    /// without the other columns (the quasi-steady BEM solve needs only these).
    #[inline]
    pub fn lift_drag(&self, alpha: f64) -> (f64, f64) {
        let (k, w) = self.bracket(wrap_angle(alpha));
        let lerp = |v: &[f64]| v[k] + w * (v[k + 1] - v[k]);
        (lerp(&self.cl), lerp(&self.cd))
    }

    /// Interval `k` and weight `w` of the linear interpolation at the wrapped angle `a`.
    #[inline]
    fn bracket(&self, a: f64) -> (usize, f64) {
        let n = self.alpha.len();
        if a <= self.alpha[0] {
            (0, 0.0)
        } else if a >= self.alpha[n - 1] {
            (n - 2, 1.0)
        } else {
            // A NaN angle falls through both comparisons: clamped so that it indexes the table
            // and gives NaN coefficients (propagated, as every other NaN state) instead of a panic.
            let j = self.first_above(a).clamp(1, n - 1);
            let k = j - 1;
            (k, (a - self.alpha[k]) * self.inv_spacing[k])
        }
    }

    /// Reads a polar file: AeroDyn format for `.dat`, the project format otherwise.
    pub fn read(path: &Path) -> Result<Self, AeroError> {
        let text = std::fs::read_to_string(path).map_err(AeroError::io(path))?;
        let is_aerodyn = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("dat"));
        if is_aerodyn {
            Self::parse_aerodyn(&text, path)
        } else {
            Self::parse_project(&text, path)
        }
    }

    /// Parses an AeroDyn airfoil file (first table). `path` is used for names and messages.
    pub fn parse_aerodyn(text: &str, path: &Path) -> Result<Self, AeroError> {
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut lines = text.lines().enumerate().filter(|(_, l)| {
            let t = l.trim_start();
            !t.is_empty() && !t.starts_with('!')
        });
        let mut alpha0 = None;
        let mut cl_alpha = None;
        let mut t_f0 = None;
        let mut num_alf = None;
        let mut last_line = 0;
        for (i, line) in lines.by_ref() {
            last_line = i + 1;
            let mut tok = line.split_whitespace();
            let (Some(value), Some(key)) = (tok.next(), tok.next()) else {
                continue;
            };
            let number = || -> Result<Option<f64>, AeroError> {
                let v = value.trim_matches('"');
                if v.eq_ignore_ascii_case("default") {
                    return Ok(None);
                }
                v.parse::<f64>().map(Some).map_err(|_| {
                    AeroError::parse(
                        path,
                        i + 1,
                        format!("expected a number for `{key}`, found `{value}`"),
                    )
                })
            };
            match key.to_ascii_lowercase().as_str() {
                "alpha0" => alpha0 = number()?.map(f64::to_radians),
                "c_lalpha" => cl_alpha = number()?,
                "t_f0" => t_f0 = number()?,
                "numalf" => {
                    let n = number()?
                        .ok_or_else(|| AeroError::parse(path, i + 1, "NumAlf must be a number"))?;
                    if n < 2.0 || n.fract() != 0.0 {
                        return Err(AeroError::parse(
                            path,
                            i + 1,
                            format!("NumAlf must be an integer >= 2, found {n}"),
                        ));
                    }
                    num_alf = Some(n as usize);
                    break;
                }
                _ => {}
            }
        }
        let Some(n) = num_alf else {
            return Err(AeroError::parse(
                path,
                last_line,
                "no `NumAlf` line found (is this an AeroDyn airfoil file?)",
            ));
        };
        let (mut alpha, mut cl, mut cd, mut cm) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, line) in lines.take(n) {
            last_line = i + 1;
            let values: Result<Vec<f64>, _> = line
                .split_whitespace()
                .take(4)
                .map(str::parse::<f64>)
                .collect();
            let values = values.map_err(|_| {
                AeroError::parse(
                    path,
                    i + 1,
                    format!(
                        "expected a table row `alpha cl cd [cm]`, found `{}`",
                        line.trim()
                    ),
                )
            })?;
            if values.len() < 3 {
                return Err(AeroError::parse(
                    path,
                    i + 1,
                    "table row needs at least alpha, cl, cd",
                ));
            }
            alpha.push(values[0].to_radians());
            cl.push(values[1]);
            cd.push(values[2]);
            cm.push(values.get(3).copied().unwrap_or(0.0));
        }
        if alpha.len() != n {
            return Err(AeroError::parse(
                path,
                last_line,
                format!("NumAlf = {n} but only {} table rows follow", alpha.len()),
            ));
        }
        Self::new(name, alpha, cl, cd, cm, alpha0, cl_alpha, t_f0)
            .map_err(|e| AeroError::parse(path, last_line, e.to_string()))
    }

    /// Parses the project's polar format (see [`Polar::to_project_text`]).
    pub fn parse_project(text: &str, path: &Path) -> Result<Self, AeroError> {
        let mut name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (mut alpha0, mut cl_alpha, mut t_f0) = (None, None, None);
        let mut stall_model = true;
        let mut in_table = false;
        let (mut alpha, mut cl, mut cd, mut cm) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut last = 0;
        for (i, raw) in text.lines().enumerate() {
            last = i + 1;
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            if !in_table {
                if line.starts_with("alpha_deg") {
                    in_table = true;
                    continue;
                }
                let Some((key, value)) = line.split_once('=') else {
                    return Err(AeroError::parse(
                        path,
                        i + 1,
                        format!(
                            "expected `key = value` or the `alpha_deg cl cd cm` header, found `{line}`"
                        ),
                    ));
                };
                let (key, value) = (key.trim(), value.trim());
                let num = || {
                    value.parse::<f64>().map_err(|_| {
                        AeroError::parse(
                            path,
                            i + 1,
                            format!("`{key}` needs a number, found `{value}`"),
                        )
                    })
                };
                match key {
                    "name" => name = value.trim_matches('"').to_string(),
                    "alpha0_deg" => alpha0 = Some(num()?.to_radians()),
                    "cl_alpha_per_rad" => cl_alpha = Some(num()?),
                    "t_f0" => t_f0 = Some(num()?),
                    "stall_model" => {
                        stall_model = match value {
                            "true" => true,
                            "false" => false,
                            _ => {
                                return Err(AeroError::parse(
                                    path,
                                    i + 1,
                                    "`stall_model` must be true or false",
                                ));
                            }
                        }
                    }
                    _ => {
                        return Err(AeroError::parse(
                            path,
                            i + 1,
                            format!(
                                "unknown key `{key}` (expected name, alpha0_deg, cl_alpha_per_rad, t_f0, stall_model)"
                            ),
                        ));
                    }
                }
                continue;
            }
            let values: Result<Vec<f64>, _> = line
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .map(str::parse::<f64>)
                .collect();
            match values {
                Ok(v) if v.len() == 3 || v.len() == 4 => {
                    alpha.push(v[0].to_radians());
                    cl.push(v[1]);
                    cd.push(v[2]);
                    cm.push(v.get(3).copied().unwrap_or(0.0));
                }
                _ => {
                    return Err(AeroError::parse(
                        path,
                        i + 1,
                        format!("expected `alpha_deg cl cd [cm]`, found `{line}`"),
                    ));
                }
            }
        }
        if !in_table {
            return Err(AeroError::parse(
                path,
                last,
                "no `alpha_deg cl cd cm` table header found",
            ));
        }
        let mut polar = Self::new(name, alpha, cl, cd, cm, alpha0, cl_alpha, t_f0)
            .map_err(|e| AeroError::parse(path, last, e.to_string()))?;
        if !stall_model {
            polar.stall = None;
            polar.f_st.iter_mut().for_each(|f| *f = 0.0);
            polar.cl_fs.clone_from(&polar.cl);
        }
        Ok(polar)
    }

    /// Writes the project polar format:
    ///
    /// ```text
    /// # comment lines (provenance)
    /// name = DU25_A17
    /// alpha0_deg = -3.2            # optional: derived from the table when absent
    /// cl_alpha_per_rad = 7.1       # optional: derived from the table when absent
    /// t_f0 = 3                     # optional, default 3
    /// stall_model = true           # optional: false switches dynamic stall off
    /// alpha_deg cl cd cm
    /// -180.0 0.0 0.0202 0.0
    /// ...
    /// ```
    pub fn to_project_text(&self, provenance: &str, alpha0_deg: Option<f64>) -> String {
        let mut s = String::new();
        for line in provenance.lines() {
            s.push_str("# ");
            s.push_str(line);
            s.push('\n');
        }
        s.push_str(&format!("name = {}\n", self.name));
        if let Some(a0) = alpha0_deg {
            s.push_str(&format!("alpha0_deg = {a0}\n"));
        }
        if let Some(p) = self.stall {
            s.push_str(&format!("t_f0 = {}\n", p.t_f0));
        } else {
            s.push_str("stall_model = false\n");
        }
        s.push_str("alpha_deg cl cd cm\n");
        for k in 0..self.alpha.len() {
            let a = (self.alpha[k].to_degrees() * 1e6).round() / 1e6;
            s.push_str(&format!(
                "{a} {} {} {}\n",
                self.cl[k], self.cd[k], self.cm[k]
            ));
        }
        s
    }
}

/// Zero-lift angle and attached-flow lift slope from the table, following AeroDyn's defaults
/// (AirfoilInfo `CalculateUACoeffs`): the normal-force curve `Cn = Cl cos a + (Cd - Cd0) sin a`
/// has its slope smoothed with a triweight kernel of 2 deg radius; starting at the minimum drag
/// within +-20 deg, the linear range extends each way until the smoothed slope falls below 90 %
/// of the largest slope met; Cl over the inner 60 % of that range is fitted by least squares.
/// A given `alpha0` or `cl_alpha` overrides the fitted one. Returns `None` for a polar without
/// lift (a cylinder), where dynamic stall does not apply.
pub fn derive_stall_line(
    alpha: &[f64],
    cl: &[f64],
    cd: &[f64],
    alpha0: Option<f64>,
    cl_alpha: Option<f64>,
) -> Option<(f64, f64)> {
    let lim = 20f64.to_radians();
    let n = alpha.len();
    let inside: Vec<usize> = (0..n).filter(|&k| alpha[k].abs() <= lim).collect();
    if inside.len() < 3 {
        return None;
    }
    let max_cl = inside.iter().map(|&k| cl[k].abs()).fold(0.0, f64::max);
    let (cd_lo, cd_hi) = inside.iter().fold((f64::MAX, f64::MIN), |(a, b), &k| {
        (a.min(cd[k]), b.max(cd[k]))
    });
    if max_cl < 0.01 || cd_lo == cd_hi {
        return None;
    }
    let i_cdmin = *inside.iter().min_by(|&&a, &&b| cd[a].total_cmp(&cd[b]))?;
    let cd0 = cd[i_cdmin];
    let cn: Vec<f64> = (0..n)
        .map(|k| cl[k] * alpha[k].cos() + (cd[k] - cd0) * alpha[k].sin())
        .collect();
    // slopes at the mid-points, smoothed
    let mid: Vec<f64> = (0..n - 1)
        .map(|k| 0.5 * (alpha[k] + alpha[k + 1]))
        .collect();
    let raw: Vec<f64> = (0..n - 1)
        .map(|k| (cn[k + 1] - cn[k]) / (alpha[k + 1] - alpha[k]))
        .collect();
    let radius = 2f64.to_radians();
    let smooth: Vec<f64> = (0..n - 1)
        .map(|i| {
            let (mut num, mut den) = (0.0, 0.0);
            for j in 0..n - 1 {
                let u = (mid[j] - mid[i]) / radius;
                if u.abs() < 1.0 {
                    let w = (1.0 - u * u).powi(3);
                    num += w * raw[j];
                    den += w;
                }
            }
            if den > 0.0 { num / den } else { raw[i] }
        })
        .collect();
    let slope_at_cdmin = {
        // interpolate the smoothed slope at the angle of minimum drag
        let a = alpha[i_cdmin];
        let j = mid.partition_point(|&m| m < a).clamp(1, n - 2);
        let w = ((a - mid[j - 1]) / (mid[j] - mid[j - 1])).clamp(0.0, 1.0);
        smooth[j - 1] + w * (smooth[j] - smooth[j - 1])
    };
    let i_high_limit = (mid.iter().rposition(|&m| m < lim).unwrap_or(n - 2) + 1).min(n - 2);
    let i_low_limit = mid
        .iter()
        .position(|&m| m > -lim)
        .unwrap_or(0)
        .saturating_sub(1);
    // upper end of the linear range
    let mut max_s = slope_at_cdmin;
    let mut i_hi = i_cdmin.min(n - 2);
    for row in i_cdmin.min(n - 2)..=i_high_limit.max(i_cdmin.min(n - 2)) {
        i_hi = row;
        if smooth[row] > max_s {
            max_s = smooth[row];
        } else if smooth[row] < 0.9 * max_s {
            break;
        }
    }
    let upper = if i_hi == i_cdmin {
        alpha[i_cdmin]
    } else {
        mid[i_hi.saturating_sub(1).min(n - 2)]
    };
    // lower end
    let mut max_s = slope_at_cdmin;
    let start = i_hi.min(i_cdmin).min(n - 2);
    let mut i_lo = start;
    let mut row = start as isize;
    while row >= i_low_limit as isize {
        let r = row as usize;
        i_lo = r;
        if smooth[r] > max_s {
            max_s = smooth[r];
        } else if smooth[r] < 0.9 * max_s {
            break;
        }
        row -= 1;
    }
    let lower = if i_lo == i_cdmin {
        alpha[i_cdmin]
    } else {
        mid[(i_lo + 1).min(n - 2)]
    };
    let margin = 0.2 * (upper - lower);
    let pts: Vec<usize> = (0..n)
        .filter(|&k| alpha[k] >= lower + margin - 1e-12 && alpha[k] <= upper - margin + 1e-12)
        .collect();
    let pts = if pts.len() >= 2 {
        pts
    } else {
        (0..n)
            .filter(|&k| alpha[k] >= lower - 1e-12 && alpha[k] <= upper + 1e-12)
            .collect()
    };
    if pts.len() < 2 {
        return None;
    }
    let m = pts.len() as f64;
    let ma = pts.iter().map(|&k| alpha[k]).sum::<f64>() / m;
    let mc = pts.iter().map(|&k| cl[k]).sum::<f64>() / m;
    let sxx: f64 = pts.iter().map(|&k| (alpha[k] - ma).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|&k| (alpha[k] - ma) * (cl[k] - mc)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let s = cl_alpha.unwrap_or(sxy / sxx);
    if s.abs() < 1e-6 {
        return None;
    }
    let a0 = alpha0.unwrap_or(ma - mc / s);
    Some((a0, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucketed_interval_search_equals_the_binary_search_everywhere() {
        // Irregular breakpoints (dense near zero as real polars), queries at and between them.
        let alpha: Vec<f64> = (-60..=60)
            .map(|k| {
                let x = k as f64 / 60.0;
                (x * x * x * 170.0 + x * 10.0).to_radians()
            })
            .collect();
        let n = alpha.len();
        let p = Polar::new(
            "t",
            alpha.clone(),
            vec![0.1; n],
            vec![0.01; n],
            vec![0.0; n],
            None,
            None,
            None,
        )
        .unwrap();
        let mut queries: Vec<f64> = alpha.clone();
        queries.extend(
            (0..20_000)
                .map(|k| alpha[0] + (alpha[n - 1] - alpha[0]) * (k as f64 + 0.37) / 20_000.0),
        );
        queries.extend(alpha.iter().map(|a| a + 1e-15));
        queries.extend(alpha.iter().map(|a| a - 1e-15));
        for a in queries {
            if a <= alpha[0] || a >= alpha[n - 1] {
                continue;
            }
            assert_eq!(
                p.first_above(a),
                alpha.partition_point(|&x| x <= a),
                "at {a}"
            );
        }
    }

    /// A thin-airfoil polar with a Kirchhoff stall: Cl = 2 pi a ((1 + sqrt f)/2)^2 with f falling
    /// from 1 at 8 deg to 0 at 20 deg, flat-plate values beyond.
    fn kirchhoff_polar() -> (Polar, Vec<f64>) {
        let mut alpha = Vec::new();
        let mut cl = Vec::new();
        let mut fs = Vec::new();
        let mut a = -180.0f64;
        while a <= 180.0 + 1e-9 {
            let r = a.to_radians();
            let f = if a.abs() <= 8.0 {
                1.0
            } else if a.abs() >= 20.0 {
                0.0
            } else {
                1.0 - (a.abs() - 8.0) / 12.0
            };
            let c = if a.abs() <= 20.0 {
                2.0 * PI * r * ((1.0 + f64::sqrt(f)) / 2.0).powi(2)
            } else {
                (2.0 * r).sin() * 0.9
            };
            alpha.push(r);
            cl.push(c);
            fs.push(f);
            a += 1.0;
        }
        let n = alpha.len();
        let cd: Vec<f64> = alpha
            .iter()
            .map(|a: &f64| 0.01 + 1.2 * a.sin().powi(2))
            .collect();
        (
            Polar::new("k", alpha, cl, cd, vec![0.0; n], None, None, None).unwrap(),
            fs,
        )
    }

    #[test]
    fn derived_line_of_thin_airfoil_is_2pi_through_zero() {
        let (p, _) = kirchhoff_polar();
        let s = p.stall.unwrap();
        assert!((s.cl_alpha - 2.0 * PI).abs() < 1e-9, "{}", s.cl_alpha);
        assert!(s.alpha0.abs() < 1e-9);
    }

    #[test]
    fn separation_function_recovers_kirchhoff_f() {
        let (p, fs) = kirchhoff_polar();
        for (k, &a) in p.alpha_table().iter().enumerate() {
            if a.abs() < 19f64.to_radians() && a.abs() > 1e-6 {
                let pt = p.at(a);
                assert!(
                    (pt.f_st - fs[k]).abs() < 1e-9,
                    "alpha {} f {} vs {}",
                    a.to_degrees(),
                    pt.f_st,
                    fs[k]
                );
                // the blend of attached and separated lift reproduces the static lift
                let blend = pt.f_st * pt.cl_att + (1.0 - pt.f_st) * pt.cl_fs;
                assert!((blend - pt.cl).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn interpolation_wraps_and_is_linear() {
        let (p, _) = kirchhoff_polar();
        let a = 200f64.to_radians();
        let b = (-160f64).to_radians();
        assert!((p.at(a).cl - p.at(b).cl).abs() < 1e-12);
        let mid = p.at(30.5f64.to_radians()).cd;
        let lo = p.at(30f64.to_radians()).cd;
        let hi = p.at(31f64.to_radians()).cd;
        assert!((mid - 0.5 * (lo + hi)).abs() < 1e-12);
    }

    // Found by tests/fuzz_parsers.rs (issue 19): `at(NaN)` indexed the table at usize::MAX.
    #[test]
    fn a_nan_angle_gives_nan_coefficients_not_a_panic() {
        let (p, _) = kirchhoff_polar();
        let q = p.at(f64::NAN);
        assert!(q.cl.is_nan() && q.cd.is_nan(), "{q:?}");
        assert!(p.at(0.1).cl.is_finite());
    }

    #[test]
    fn malformed_aerodyn_file_names_the_line() {
        let text =
            "! c\n  1 NumTabs\n 3 NumAlf ! rows\n -180 0 0.5 0\n 0 abc 0.5 0\n 180 0 0.5 0\n";
        let err = Polar::parse_aerodyn(text, Path::new("bad.dat"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.dat:5"), "{err}");
        let short = "  2 NumAlf\n -180 0 0.5\n";
        let err = Polar::parse_aerodyn(short, Path::new("short.dat"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("only 1 table rows"), "{err}");
    }

    #[test]
    fn project_format_round_trips() {
        let (p, _) = kirchhoff_polar();
        let text = p.to_project_text("test polar", Some(0.0));
        let q = Polar::parse_project(&text, Path::new("k.polar")).unwrap();
        assert_eq!(q.len(), p.len());
        for a in [-170.0f64, -15.0, 0.3, 12.0, 95.0] {
            let (x, y) = (p.at(a.to_radians()), q.at(a.to_radians()));
            assert!((x.cl - y.cl).abs() < 1e-12 && (x.cd - y.cd).abs() < 1e-12);
        }
        let err = Polar::parse_project("name = x\nalpha_deg cl cd\n0 1\n", Path::new("e.polar"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("e.polar:3"), "{err}");
    }
}
