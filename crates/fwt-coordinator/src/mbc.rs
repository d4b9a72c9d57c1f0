//! Multi-blade coordinates (MBC3; Bir, NREL/TP-500-44327, 2008) for linear models of a turning
//! three-bladed rotor, and the azimuth average that turns the periodic linear system into the
//! time-invariant one whose eigenvalues are a Campbell diagram's points (as OpenFAST's MBC3).
//!
//! Blade `b` (0-based) sits at azimuth `psi_b = psi + 2 pi b / 3`, `psi` the rotor's `Azimuth`
//! coordinate. Every per-blade variable triplet `(v_1, v_2, v_3)` (the same coordinate or state
//! on each blade, matched by name: `blade1.s6.ry`, `B1N007UA_f`) is written in collective,
//! cosine and sine components,
//!
//! ```text
//!   v_b = v_0 + v_c cos psi_b + v_s sin psi_b,         v = T1(psi) v_nr
//!   v_b' = T1 v_nr' + Omega T2 v_nr,                  T2 = dT1/dpsi
//! ```
//!
//! (non-rotating variables unchanged). With `s = (q, q', x) = Ts s_nr`,
//!
//! ```text
//!        [ T1        0   0  ]                      [ T2          0    0  ]
//!   Ts = [ Omega T2  T1  0  ],   dTs/dt = Omega [ Omega T3    T2   0  ],   T3 = dT2/dpsi,
//!        [ 0         0   T1 ]                      [ 0           0    T2 ]
//!
//!   s_nr' = A_nr(psi) s_nr,    A_nr = Ts^-1 (A Ts - dTs/dt)       (constant Omega)
//! ```
//!
//! `A_nr` still varies with azimuth where the rotor is not isotropic in its surroundings
//! (gravity, shaft tilt, wind shear, the tower); its average over azimuths spread evenly over
//! one revolution is the time-invariant model (Bir's azimuth averaging). [`MbcModel::spread`]
//! says how much the samples differ from their average: small when the transformation has
//! removed the periodicity.

use faer::Mat;
use faer::linalg::solvers::Solve;

use crate::linearize::{LinearModel, LinearizeError};

/// A linear model in multi-blade coordinates, averaged over azimuth.
#[derive(Clone, Debug)]
pub struct MbcModel {
    /// The averaged model (labels of the per-blade variables renamed `..._col`, `_cos`,
    /// `_sin`: `bladeC.s6.ry`, `bladeS.s6.ry`, ... see [`MbcModel::new`]).
    pub model: LinearModel,
    /// Rotor speed (rad/s) and the azimuths (rad) of the samples.
    pub rotor_speed: f64,
    pub azimuths: Vec<f64>,
    /// Per-blade coordinate and state triplets found (indices into the coordinates / states).
    pub coordinate_triplets: Vec<[usize; 3]>,
    pub state_triplets: Vec<[usize; 3]>,
    /// `max_i |A_nr(psi_i) - mean|_max / |mean|_max` over the samples.
    pub spread: f64,
}

/// The blade number (1..=3) and the name with it replaced by `{}`: `blade2.s6.ry` ->
/// (2, `blade{}.s6.ry`), `B3N007UA_f` -> (3, `B{}N007UA_f`).
fn blade_key(name: &str) -> Option<(usize, String)> {
    if let Some(i) = name.find("blade") {
        let rest = &name[i + 5..];
        let digit = rest.chars().next()?;
        if let Some(b) = digit.to_digit(10).filter(|b| (1..=3).contains(b)) {
            let after = &rest[1..];
            if after.is_empty() || !after.starts_with(|c: char| c.is_ascii_digit()) {
                return Some((b as usize, format!("{}blade{{}}{}", &name[..i], after)));
            }
        }
    }
    let mut chars = name.chars();
    if chars.next() == Some('B')
        && let Some(b) = chars.next().and_then(|c| c.to_digit(10))
        && (1..=3).contains(&b)
        && chars.next() == Some('N')
    {
        return Some((b as usize, format!("B{{}}{}", &name[2..])));
    }
    None
}

/// The matrix `S(d) = T(psi + d) T(psi)^T` that carries a per-blade triplet of a rotor at azimuth
/// `psi` to the same rotor turned by `d`, `T` the orthonormal multi-blade transformation (rows
/// `[1/sqrt 3, sqrt(2/3) cos psi_b, sqrt(2/3) sin psi_b]`):
///
/// ```text
///   S_bc(d) = 1/3 + 2/3 cos(d + 2 pi (b - c) / 3)      (independent of psi)
/// ```
///
/// Orthogonal, `S(0) = I`, `S(2 pi / 3)` relabels the blades (blade `b` takes blade `b + 1`'s
/// place), `S(a) S(b) = S(a + b)`. A linear model that is time-invariant in multi-blade
/// coordinates has the per-blade matrix `J(psi + d) = S(d) J(psi) S(d)^T`: the coordinator uses
/// it to carry a stale Newton matrix along with the rotor.
pub fn blade_mixing(d: f64) -> [[f64; 3]; 3] {
    let third = 2.0 * std::f64::consts::PI / 3.0;
    std::array::from_fn(|b| {
        std::array::from_fn(|c| 1.0 / 3.0 + 2.0 / 3.0 * (d + third * (b as f64 - c as f64)).cos())
    })
}

/// Triplets `[i_1, i_2, i_3]` of variables that are the same variable of blades 1, 2, 3 (same
/// subsystem, same name up to the blade number).
pub fn blade_triplets(vars: &[(String, fwt_core::VariableSpec)]) -> Vec<[usize; 3]> {
    let mut found: Vec<(String, [Option<usize>; 3])> = Vec::new();
    for (i, (sub, v)) in vars.iter().enumerate() {
        if let Some((b, key)) = blade_key(&v.name) {
            let key = format!("{sub}/{key}");
            match found.iter_mut().find(|(k, _)| *k == key) {
                Some((_, slots)) => slots[b - 1] = Some(i),
                None => {
                    let mut slots = [None; 3];
                    slots[b - 1] = Some(i);
                    found.push((key, slots));
                }
            }
        }
    }
    found
        .into_iter()
        .filter_map(|(_, s)| Some([s[0]?, s[1]?, s[2]?]))
        .collect()
}

/// `T1`, `T2 = dT1/dpsi`, `T3 = dT2/dpsi` for `n` variables with the given triplets
/// (identity, zero, zero elsewhere).
fn transforms(n: usize, triplets: &[[usize; 3]], psi: f64) -> [Mat<f64>; 3] {
    let mut t1 = Mat::<f64>::identity(n, n);
    let mut t2 = Mat::<f64>::zeros(n, n);
    let mut t3 = Mat::<f64>::zeros(n, n);
    for tri in triplets {
        // Collective, cosine and sine components stored where blades 1, 2, 3 were.
        for (b, &row) in tri.iter().enumerate() {
            let pb = psi + std::f64::consts::TAU * b as f64 / 3.0;
            let (s, c) = pb.sin_cos();
            for (k, &col) in tri.iter().enumerate() {
                let (v1, v2, v3) = match k {
                    0 => (1.0, 0.0, 0.0),
                    1 => (c, -s, -c),
                    _ => (s, c, -s),
                };
                t1[(row, col)] = v1;
                t2[(row, col)] = v2;
                t3[(row, col)] = v3;
            }
        }
    }
    [t1, t2, t3]
}

/// The model in multi-blade coordinates at azimuth `psi` and rotor speed `omega`:
/// `A_nr = Ts^-1 (A Ts - dTs/dt)`.
pub fn transform(
    model: &LinearModel,
    coordinate_triplets: &[[usize; 3]],
    state_triplets: &[[usize; 3]],
    psi: f64,
    omega: f64,
) -> Mat<f64> {
    let (nq, nx) = (model.n_q(), model.n_x());
    let n = 2 * nq + nx;
    let [q1, q2, q3] = transforms(nq, coordinate_triplets, psi);
    let [x1, x2, _] = transforms(nx, state_triplets, psi);
    let mut ts = Mat::<f64>::zeros(n, n);
    let mut dts = Mat::<f64>::zeros(n, n);
    for r in 0..nq {
        for c in 0..nq {
            ts[(r, c)] = q1[(r, c)];
            ts[(nq + r, nq + c)] = q1[(r, c)];
            ts[(nq + r, c)] = omega * q2[(r, c)];
            dts[(r, c)] = omega * q2[(r, c)];
            dts[(nq + r, nq + c)] = omega * q2[(r, c)];
            dts[(nq + r, c)] = omega * omega * q3[(r, c)];
        }
    }
    for r in 0..nx {
        for c in 0..nx {
            ts[(2 * nq + r, 2 * nq + c)] = x1[(r, c)];
            dts[(2 * nq + r, 2 * nq + c)] = omega * x2[(r, c)];
        }
    }
    let rhs = &model.a * &ts - &dts;
    ts.partial_piv_lu().solve(rhs.as_ref())
}

/// Renames per-blade labels to their multi-blade components: the first of a triplet `_col`,
/// the second `_cos`, the third `_sin` (`blade1.s6.ry` -> `bladeC.s6.ry`, `bladeCos`...).
fn rename(labels: &mut [String], triplets: &[[usize; 3]]) {
    for tri in triplets {
        for (k, &i) in tri.iter().enumerate() {
            let tag = ["Col", "Cos", "Sin"][k];
            let l = &labels[i];
            labels[i] = if let Some(p) = l.find("blade") {
                format!("{}blade{}{}", &l[..p], tag, &l[p + 6..])
            } else if l.starts_with('B') && l.len() > 2 {
                format!("B{}{}", tag, &l[2..])
            } else {
                format!("{l}_{tag}")
            };
        }
    }
}

impl MbcModel {
    /// Transforms the linear models `samples` (taken at the azimuths `azimuths`, rad, spread
    /// over one revolution, at rotor speed `rotor_speed`, rad/s) to multi-blade coordinates and
    /// averages them.
    pub fn new(
        samples: &[LinearModel],
        azimuths: &[f64],
        rotor_speed: f64,
    ) -> Result<Self, LinearizeError> {
        let first = samples.first().ok_or(LinearizeError::BadTime {
            time: 0.0,
            reason: "no samples to average".into(),
        })?;
        let coordinate_triplets = blade_triplets(&first.jacobians.coordinates);
        let state_triplets = blade_triplets(&first.jacobians.states);
        if coordinate_triplets.is_empty() && state_triplets.is_empty() {
            return Err(LinearizeError::BadTime {
                time: first.jacobians.t,
                reason: "no per-blade coordinates or states (blade1/2/3, B1/2/3N...) to transform"
                    .into(),
            });
        }
        let transformed: Vec<Mat<f64>> = samples
            .iter()
            .zip(azimuths)
            .map(|(m, &psi)| transform(m, &coordinate_triplets, &state_triplets, psi, rotor_speed))
            .collect();
        let n = first.a.nrows();
        let mut mean = Mat::<f64>::zeros(n, n);
        for a in &transformed {
            mean += a;
        }
        mean *= faer::Scale(1.0 / transformed.len() as f64);
        let scale = mean.norm_max().max(f64::MIN_POSITIVE);
        let spread = transformed
            .iter()
            .map(|a| (a - &mean).norm_max() / scale)
            .fold(0.0f64, f64::max);
        let mut model = first.clone();
        model.a = mean;
        rename(&mut model.coordinate_labels, &coordinate_triplets);
        rename(&mut model.state_labels, &state_triplets);
        Ok(MbcModel {
            model,
            rotor_speed,
            azimuths: azimuths.to_vec(),
            coordinate_triplets,
            state_triplets,
            spread,
        })
    }
}

/// Linearises the assembly at `samples` instants spread over the next revolution of the rotor
/// (the `Azimuth` coordinate), stepping it between them, and averages the models in multi-blade
/// coordinates. `dt` is the assembly's nominal step (s).
pub fn linearize_mbc(
    co: &mut crate::coordinator::Coordinator,
    dt: f64,
    samples: usize,
) -> Result<MbcModel, LinearizeError> {
    if samples < 3 {
        return Err(LinearizeError::BadTime {
            time: co.time(),
            reason: format!("{samples} azimuth samples: at least 3 needed for MBC3"),
        });
    }
    let mut models = Vec::with_capacity(samples);
    let mut azimuths = Vec::with_capacity(samples);
    let mut speeds = Vec::with_capacity(samples);
    let mut steps_between = 0u64;
    for k in 0..samples {
        let m = crate::linearize::linearize(co)?;
        let j = &m.jacobians;
        let ia = j
            .coordinates
            .iter()
            .position(|(_, v)| v.name == "Azimuth")
            .ok_or(LinearizeError::BadTime {
                time: j.t,
                reason: "no `Azimuth` coordinate: MBC needs a turning rotor".into(),
            })?;
        let omega = j.qd[ia];
        if !(omega.abs() > 1e-3) {
            return Err(LinearizeError::BadTime {
                time: j.t,
                reason: format!("rotor speed {omega:.3e} rad/s: MBC needs a turning rotor"),
            });
        }
        azimuths.push(j.q[ia]);
        speeds.push(omega);
        models.push(m);
        if k == 0 {
            let revolution = std::f64::consts::TAU / omega.abs();
            steps_between = ((revolution / samples as f64) / dt).round().max(1.0) as u64;
        }
        if k + 1 < samples {
            for _ in 0..steps_between {
                co.step()?;
            }
        }
    }
    let omega = speeds.iter().sum::<f64>() / speeds.len() as f64;
    MbcModel::new(&models, &azimuths, omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three identical, uncoupled blade oscillators (frequency w0, light damping) plus one
    /// fixed-frame oscillator.
    fn uncoupled_rotor(w0: f64, zeta: f64) -> LinearModel {
        let names = ["blade1.flap", "blade2.flap", "blade3.flap", "PtfmPitch"];
        let nq = names.len();
        let coordinates: Vec<(String, fwt_core::VariableSpec)> = names
            .iter()
            .map(|n| {
                (
                    "rotor".to_string(),
                    fwt_core::VariableSpec::new(*n, "m", 1.0, 1.0),
                )
            })
            .collect();
        let mut k = Mat::<f64>::zeros(nq, nq);
        let mut c = Mat::<f64>::zeros(nq, nq);
        for i in 0..3 {
            k[(i, i)] = w0 * w0;
            c[(i, i)] = 2.0 * zeta * w0;
        }
        k[(3, 3)] = 0.5;
        let j = crate::coordinator::SystemJacobians {
            t: 0.0,
            q: vec![0.0; nq],
            qd: vec![0.0; nq],
            qdd: vec![0.0; nq],
            x: vec![],
            coordinates,
            states: vec![],
            step_sampled_memory: vec![],
            r_qdd: Mat::identity(nq, nq),
            r_qd: c,
            r_q: k,
            r_x: Mat::zeros(nq, 0),
            g_q: Mat::zeros(0, nq),
            g_qd: Mat::zeros(0, nq),
            g_qdd: Mat::zeros(0, nq),
            g_x: Mat::zeros(0, 0),
        };
        LinearModel::from_jacobians(j).unwrap()
    }

    #[test]
    fn uncoupled_blades_appear_at_w0_and_w0_plus_minus_omega_in_the_fixed_frame() {
        // Bir (2008): without coupling, the cyclic modes of identical blades seen from the
        // fixed frame are at w0 +- Omega, the collective at w0, and A_nr does not vary with
        // azimuth.
        let (w0, zeta, omega) = (3.0, 0.01, 1.2);
        let m = uncoupled_rotor(w0, zeta);
        let azimuths: Vec<f64> = (0..4)
            .map(|i| 0.3 + i as f64 * std::f64::consts::TAU / 4.0)
            .collect();
        let samples = vec![m.clone(); 4];
        let mbc = MbcModel::new(&samples, &azimuths, omega).unwrap();
        println!("spread {:.2e}", mbc.spread);
        assert!(mbc.spread < 1e-12, "spread {}", mbc.spread);
        assert_eq!(mbc.coordinate_triplets, vec![[0, 1, 2]]);
        assert_eq!(mbc.model.coordinate_labels[1], "bladeCos.flap");
        let mut freqs: Vec<f64> = mbc
            .model
            .modes()
            .unwrap()
            .iter()
            .map(|md| md.damped_freq_hz * std::f64::consts::TAU)
            .collect();
        freqs.sort_by(f64::total_cmp);
        let wd = w0 * (1.0 - zeta * zeta).sqrt();
        let mut expected = vec![0.5f64.sqrt(), wd - omega, wd, wd + omega];
        expected.sort_by(f64::total_cmp);
        println!("damped frequencies {freqs:?}, expected {expected:?}");
        for (f, e) in freqs.iter().zip(&expected) {
            assert!((f - e).abs() < 1e-9, "{f} vs {e}");
        }
    }

    #[test]
    fn blade_mixing_is_the_multi_blade_rotation() {
        let mul = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| -> [[f64; 3]; 3] {
            std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum())
            })
        };
        let close = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| {
            (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() < 1e-14))
        };
        let identity: [[f64; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
        assert!(close(&blade_mixing(0.0), &identity));
        // a third of a turn: blade b takes blade b + 1's place
        let p = blade_mixing(2.0 * std::f64::consts::PI / 3.0);
        for b in 0..3 {
            for c in 0..3 {
                let expected = if c == (b + 1) % 3 { 1.0 } else { 0.0 };
                assert!((p[b][c] - expected).abs() < 1e-14, "{p:?}");
            }
        }
        let (a, b) = (0.37, -1.21);
        let s = blade_mixing(a);
        let st: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| s[j][i]));
        assert!(close(&mul(&s, &st), &identity), "orthogonal");
        assert!(
            close(&mul(&s, &blade_mixing(b)), &blade_mixing(a + b)),
            "a group"
        );
        // T(psi + d) = S(d) T(psi) for the orthonormal MBC transformation at any psi
        let t = |psi: f64| -> [[f64; 3]; 3] {
            std::array::from_fn(|k| {
                let pk = psi + 2.0 * std::f64::consts::PI * k as f64 / 3.0;
                [
                    1.0 / 3f64.sqrt(),
                    (2.0 / 3f64).sqrt() * pk.cos(),
                    (2.0 / 3f64).sqrt() * pk.sin(),
                ]
            })
        };
        assert!(close(&t(0.8 + a), &mul(&s, &t(0.8))));
    }

    #[test]
    fn blade_keys_match_names_of_one_variable_on_each_blade() {
        assert_eq!(blade_key("blade2.s6.ry"), Some((2, "blade{}.s6.ry".into())));
        assert_eq!(blade_key("B3N007UA_f"), Some((3, "B{}N007UA_f".into())));
        assert_eq!(blade_key("blade12.x"), None);
        assert_eq!(blade_key("PtfmPitch"), None);
        assert_eq!(blade_key("B4N001x"), None);
    }
}
