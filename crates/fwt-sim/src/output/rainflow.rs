//! Rainflow counting (ASTM E1049-85 section 5.4.4) and short-term damage-equivalent loads.
//!
//! * [`turning_points`]: the reversals of a signal (plateaus collapsed, non-reversals dropped,
//!   first and last samples kept).
//! * [`rainflow_cycles`]: the three-point stack algorithm of ASTM E1049 5.4.4: with the two most
//!   recent ranges `X` (newest) and `Y`, while `X >= Y` the range `Y` is counted as a half cycle
//!   if it contains the starting point (its first point is dropped) and as a full cycle
//!   otherwise (both its points are dropped); what is left at the end is counted as half
//!   cycles. Each [`Cycle`] carries its range (peak to valley), mean and count (0.5 or 1).
//! * [`damage_equivalent_load`]: `DEL = (sum_i n_i S_i^m / N_eq)^(1/m)` with `S_i` the ranges,
//!   `n_i` their counts, `m` the Wöhler exponent and `N_eq = f_eq T` equivalent cycles over the
//!   record length `T` (the short-term DEL at `f_eq` = 1 Hz: `N_eq` = T in seconds, as pCrunch).

/// One counted cycle or half cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// Peak-to-valley range (>= 0).
    pub range: f64,
    /// Mean of the two reversals.
    pub mean: f64,
    /// 1.0 for a full cycle, 0.5 for a half cycle.
    pub count: f64,
}

/// The reversals of `y`: consecutive equal values are collapsed, points where the slope does
/// not change sign are dropped; the first and the last sample are kept.
pub fn turning_points(y: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(y.len() / 4 + 2);
    for &v in y {
        match out.len() {
            0 => out.push(v),
            1 => {
                if v != out[0] {
                    out.push(v);
                }
            }
            n => {
                let (a, b) = (out[n - 2], out[n - 1]);
                if v == b {
                    continue;
                }
                // b is a reversal only if the direction changes at it.
                if (b - a) * (v - b) > 0.0 {
                    out[n - 1] = v;
                } else {
                    out.push(v);
                }
            }
        }
    }
    out
}

/// Rainflow cycles of `y` by ASTM E1049-85 5.4.4 (half cycles counted as 0.5). Non-finite
/// samples are the caller's business: [`damage_equivalent_load`] refuses them.
pub fn rainflow_cycles(y: &[f64]) -> Vec<Cycle> {
    let points = turning_points(y);
    let mut cycles = Vec::new();
    let mut stack: Vec<f64> = Vec::with_capacity(64);
    let cycle = |a: f64, b: f64, count: f64| Cycle {
        range: (a - b).abs(),
        mean: 0.5 * (a + b),
        count,
    };
    for &p in &points {
        stack.push(p);
        while stack.len() >= 3 {
            let n = stack.len();
            let x = (stack[n - 1] - stack[n - 2]).abs();
            let yr = (stack[n - 2] - stack[n - 3]).abs();
            if x < yr {
                break;
            }
            if n == 3 {
                // Y contains the starting point: half cycle, drop its first point.
                cycles.push(cycle(stack[0], stack[1], 0.5));
                stack.remove(0);
            } else {
                cycles.push(cycle(stack[n - 3], stack[n - 2], 1.0));
                let last = stack[n - 1];
                stack.truncate(n - 3);
                stack.push(last);
            }
        }
    }
    for w in stack.windows(2) {
        cycles.push(cycle(w[0], w[1], 0.5));
    }
    cycles
}

/// Why a damage-equivalent load cannot be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FatigueError {
    #[error("the Wöhler exponent must be a positive number, got {0}")]
    Exponent(f64),
    #[error("the record length must be positive, got {0} s")]
    Duration(f64),
    #[error("the signal has a non-finite value at sample {0}")]
    NonFinite(usize),
}

/// Short-term damage-equivalent load `(sum n_i S_i^m / (f_eq T))^(1/m)` of `y`, a record of
/// `duration` seconds, with Wöhler exponent `m` and equivalent frequency `f_eq` (Hz; 1 Hz is the
/// usual "1 Hz DEL"). A constant signal has DEL 0. The sum is scaled by the largest range, so
/// large loads with m = 10 or more do not overflow.
pub fn damage_equivalent_load(
    y: &[f64],
    duration: f64,
    m: f64,
    f_eq: f64,
) -> Result<f64, FatigueError> {
    if !(m.is_finite() && m > 0.0) {
        return Err(FatigueError::Exponent(m));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(FatigueError::Duration(duration));
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(FatigueError::NonFinite(i));
    }
    let cycles = rainflow_cycles(y);
    Ok(del_of_cycles(&cycles, duration * f_eq, m))
}

/// `(sum n_i S_i^m / n_eq)^(1/m)` of counted cycles.
pub fn del_of_cycles(cycles: &[Cycle], n_eq: f64, m: f64) -> f64 {
    let s_max = cycles.iter().fold(0.0f64, |a, c| a.max(c.range));
    if s_max == 0.0 {
        return 0.0;
    }
    let sum: f64 = cycles
        .iter()
        .map(|c| c.count * (c.range / s_max).powf(m))
        .sum();
    s_max * (sum / n_eq).powf(1.0 / m)
}

/// The default Wöhler exponent of an OpenFAST channel: 10 for blade-root moments (composite
/// blades: `RootM*`, `B<k>RootM*`, BeamDyn's `B<k>N001RDM*`... root reaction moments
/// `B<k>RootM*` / `RootM*`), 4 for tower moments (welded steel: `TwrBsM*`, `TwHt<k>M*`,
/// `YawBrM*`), 3 for everything else.
pub fn default_wohler_exponent(channel: &str) -> f64 {
    let c = channel;
    let blade_root = c.starts_with("RootM")
        || (c.starts_with('B')
            && c[1..]
                .trim_start_matches(|ch: char| ch.is_ascii_digit())
                .starts_with("RootM"));
    if blade_root {
        return 10.0;
    }
    let tower = c.starts_with("TwrBsM")
        || c.starts_with("YawBrM")
        || (c.starts_with("TwHt")
            && c[4..]
                .trim_start_matches(|ch: char| ch.is_ascii_digit())
                .starts_with("M"));
    if tower {
        return 4.0;
    }
    3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ASTM E1049-85 Fig. 6 / Table 4 (simplified rainflow of a repeating history is a different
    /// method; this is the 5.4.4 example): loads -2, 1, -3, 5, -1, 3, -4, 4, -2 give ranges
    /// 3 (0.5), 4 (0.5), 4 (1.0), 8 (0.5), 9 (0.5), 8 (0.5), 6 (0.5).
    #[test]
    fn astm_e1049_example_counts() {
        let y = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0];
        let mut got: Vec<(f64, f64)> = rainflow_cycles(&y)
            .iter()
            .map(|c| (c.range, c.count))
            .collect();
        got.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        // ASTM E1049-85 Table 4 (rainflow counting): range 10: 0; 9: 0.5; 8: 1.0; 6: 0.5;
        // 4: 1.5; 3: 0.5.
        let expected = vec![
            (3.0, 0.5),
            (4.0, 0.5),
            (4.0, 1.0),
            (6.0, 0.5),
            (8.0, 0.5),
            (8.0, 0.5),
            (9.0, 0.5),
        ];
        assert_eq!(got, expected);
    }

    #[test]
    fn turning_points_drop_plateaus_and_monotonic_runs() {
        let y = [0.0, 1.0, 2.0, 2.0, 1.0, 1.0, 3.0, 3.0];
        assert_eq!(turning_points(&y), vec![0.0, 2.0, 1.0, 3.0]);
        assert_eq!(turning_points(&[1.0, 1.0, 1.0]), vec![1.0]);
    }

    /// `-A cos(2 pi t)` over k whole periods (trough to trough) has 2k ranges of 2A, each
    /// counted as a half cycle by 5.4.4 (the range just counted always equals the next one):
    /// k cycles of range 2A, so the DEL over T = k s at 1 Hz is 2A for every m.
    #[test]
    fn del_of_a_cosine_is_its_range() {
        let n_per = 200;
        let k = 10;
        let y: Vec<f64> = (0..=n_per * k)
            .map(|i| -3.0 * (2.0 * std::f64::consts::PI * i as f64 / n_per as f64).cos())
            .collect();
        let cycles = rainflow_cycles(&y);
        assert_eq!(cycles.len(), 2 * k);
        assert!(
            cycles
                .iter()
                .all(|c| c.count == 0.5 && (c.range - 6.0).abs() < 1e-12)
        );
        for m in [3.0, 4.0, 10.0] {
            let del = damage_equivalent_load(&y, k as f64, m, 1.0).unwrap();
            assert!((del - 6.0).abs() < 1e-12, "m = {m}: {del}");
        }
        assert_eq!(damage_equivalent_load(&[2.0; 5], 1.0, 3.0, 1.0), Ok(0.0));
        assert!(damage_equivalent_load(&[0.0, f64::NAN], 1.0, 3.0, 1.0).is_err());
        assert!(damage_equivalent_load(&[0.0, 1.0], 1.0, 0.0, 1.0).is_err());
    }

    #[test]
    fn large_loads_with_high_exponents_do_not_overflow() {
        let y = [0.0, 3e40, -2e40, 1e40];
        let del = damage_equivalent_load(&y, 1.0, 12.0, 1.0).unwrap();
        assert!(del.is_finite() && del > 5e40 * 0.5f64.powf(1.0 / 12.0) * 0.99);
    }

    #[test]
    fn default_exponents_follow_the_channel_names() {
        assert_eq!(default_wohler_exponent("RootMyb1"), 10.0);
        assert_eq!(default_wohler_exponent("RootMxc2"), 10.0);
        assert_eq!(default_wohler_exponent("B1RootMxr"), 10.0);
        assert_eq!(default_wohler_exponent("TwrBsMyt"), 4.0);
        assert_eq!(default_wohler_exponent("YawBrMyp"), 4.0);
        assert_eq!(default_wohler_exponent("TwHt3MLyt"), 4.0);
        assert_eq!(default_wohler_exponent("TwHt3TDxt"), 3.0);
        assert_eq!(default_wohler_exponent("B1RdtMxi"), 3.0);
        assert_eq!(default_wohler_exponent("PtfmPitch"), 3.0);
        assert_eq!(default_wohler_exponent("T[1]"), 3.0);
    }
}
