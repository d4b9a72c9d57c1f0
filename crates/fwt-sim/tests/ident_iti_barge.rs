//! ITI barge: `fwt-sim ident` on the reference database (Capytaine, WAMIT format), then the
//! identified models in the time domain against independent references (the radiation model is
//! identified from the damping's response K_B, the same damping treatment as the Cummins kernel,
//! see docs/ident.md):
//! * radiation force of the state-space model vs the Cummins convolution (thesis Eq. 2.2) with the
//!   kernel of Eq. 2.3 built by `fwt_hydro` from the damping, for a band-limited random velocity;
//! * excitation force of the state-space model (driven by η(t + tc)) vs the frequency-domain
//!   synthesis of thesis Eq. 2.5 for a JONSWAP sea (Hs 2 m, Tp 10 s).
//!
//! Runs on the database shipped in `cases/nrel5mw_itibarge/hydro` (never skipped).

use fwt_core::metrics::nrmse;
use fwt_ident::timedomain::simulate;
use fwt_ident::{C64, StateSpace};
use std::path::{Path, PathBuf};
use std::process::Command;

fn case(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge")
        .join(name)
}

fn run_ident(case_file: &Path, out: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .arg("ident")
        .arg(case_file)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run fwt-sim");
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "fwt-sim ident failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!("{stdout}");
    stdout
}

/// One row of the fit table written by `fwt-sim ident`.
#[derive(Debug)]
struct FitRow {
    entry: String,
    mimo: f64,
    siso: f64,
    /// Total states of the order-searched multi-SISO baseline, this entry's order and error.
    match_states: usize,
    match_order: usize,
    match_error: f64,
}

fn fit_table(path: &Path) -> Vec<FitRow> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("entry"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            FitRow {
                entry: f[0].to_string(),
                mimo: f[2].parse().unwrap(),
                siso: f[5].parse().unwrap(),
                match_states: f[7].parse().unwrap(),
                match_order: f[8].parse().unwrap(),
                match_error: f[9].parse().unwrap(),
            }
        })
        .collect()
}

/// Deterministic pseudo-random phases (no RNG dependency in this crate's tests).
fn phase(k: usize, seed: u64) -> f64 {
    let mut x = (k as u64 + 1).wrapping_mul(0x9E3779B97F4A7C15) ^ seed;
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51afd7ed558ccd);
    x ^= x >> 33;
    (x as f64 / u64::MAX as f64) * std::f64::consts::TAU
}

#[test]
fn iti_barge_radiation_model_matches_cummins_convolution() {
    // the reference database as shipped in cases/nrel5mw_itibarge/hydro (copied unchanged)
    let one = case("hydro/Barge.1");
    let out = std::env::temp_dir().join(format!("fwt_ident_iti_rad_{}", std::process::id()));
    run_ident(&case("ident_radiation.toml"), &out);
    let model = fwt_ident::hydrodyn::read_ss(out.join("ident_radiation.ss")).unwrap();
    assert_eq!((model.n_inputs(), model.n_outputs()), (6, 6));
    assert!(model.is_stable().unwrap());
    // Thesis: about 16 states kept (N4SID order 16 here, nothing pruned).
    assert!(
        model.n_states() >= 14 && model.n_states() <= 18,
        "{} states",
        model.n_states()
    );
    let table = fit_table(&out.join("ident_radiation_fit.csv"));
    assert_eq!(
        table.len(),
        10,
        "non-zero entries of the barge (double symmetry): {table:?}"
    );
    // Passivity down to DC (issue 19): before the DC end was enforced, the Hermitian part of
    // K(iω) had λmin/λmax = -5.5e-4 at 0.001 rad/s and was negative below 0.0046 rad/s. Checked on
    // an independent 4000-point grid (not the enforcement's), ω = 0 included, balanced by Ku.
    let ku = [1.0, 1.0, 1.0, 10.0, 10.0, 10.0];
    let mut grid = vec![0.0];
    grid.extend(fwt_ident::passivity::log_grid(1e-5, 100.0, 4000));
    let p = fwt_ident::passivity::check_passivity(&model, &grid, Some(&ku), 1e-9).unwrap();
    eprintln!(
        "identified radiation model: worst λmin/λmax {:.3e} at {} rad/s, λmin(H(0)) = {:.3e}",
        p.worst_relative(),
        p.worst_omega,
        p.min_eigenvalue[0]
    );
    assert!(
        p.passive && p.min_eigenvalue[0] >= 0.0,
        "not passive: λmin/λmax {:.3e} at {} rad/s",
        p.worst_relative(),
        p.worst_omega
    );
    // Per-entry errors against K_B (the identified response) over 0-3 rad/s: measured 0.059-0.116
    // (docs/ident.md); the 4-states-per-entry baseline 0.026-0.109.
    for r in &table {
        assert!(
            r.mimo.is_finite() && r.siso.is_finite() && r.mimo < 0.13,
            "{}: MIMO {}, SISO {}",
            r.entry,
            r.mimo,
            r.siso
        );
    }
    // The thesis' ranking: the multi-SISO baseline needs about twice the states of the direct-MIMO
    // model to fit every entry at least as well (order search per entry, measured 40 vs 16).
    let mimo_states = model.n_states() as f64;
    let match_states = table[0].match_states as f64;
    assert!(
        match_states >= 2.0 * mimo_states,
        "multi-SISO matches the MIMO errors with {match_states} states, MIMO has {mimo_states}"
    );
    for r in &table {
        assert!(
            r.match_error <= r.mimo || r.match_order == 12,
            "{}: order search ended below its maximum without matching",
            r.entry
        );
    }

    // Cummins reference: kernel from the damping (fwt_hydro, HydroDyn's discretisation).
    let dims = fwt_hydro::wamit::Dimensions {
        rho: 1025.0,
        g: 9.80665,
        ulen: 1.0,
    };
    let rad = fwt_hydro::wamit::read_wamit1(&one, &dims).unwrap();
    let dt = 0.05;
    let settings = fwt_hydro::kernel::KernelSettings { t_max: 100.0, dt };
    let kernel = fwt_hydro::kernel::RadiationKernel::from_damping(&rad, &settings).unwrap();
    // Band-limited random velocity, 0.2-2.0 rad/s, 0.1 m/s (0.01 rad/s) per DOF.
    let n_steps = 6000; // 300 s
    let amp = [0.1, 0.1, 0.1, 0.01, 0.01, 0.01];
    let freqs: Vec<f64> = (0..60).map(|k| 0.2 + 1.8 * k as f64 / 59.0).collect();
    let vel: Vec<Vec<f64>> = (0..n_steps)
        .map(|s| {
            let t = s as f64 * dt;
            (0..6)
                .map(|d| {
                    amp[d] / (freqs.len() as f64).sqrt()
                        * freqs
                            .iter()
                            .enumerate()
                            .map(|(k, w)| (w * t + phase(k + 100 * d, 1)).cos())
                            .sum::<f64>()
                })
                .collect()
        })
        .collect();
    // Trapezoidal convolution over the kernel window, directly (independent of fwt_hydro's stepper).
    let nk = kernel.values.len();
    let conv: Vec<Vec<f64>> = (0..n_steps)
        .map(|s| {
            let mut f = vec![0.0; 6];
            let last = s.min(nk - 1);
            for m in 0..=last {
                let w = if m == 0 || m == s { 0.5 } else { 1.0 };
                let k = &kernel.values[m];
                for i in 0..6 {
                    for j in 0..6 {
                        f[i] += w * dt * k[(i, j)] * vel[s - m][j];
                    }
                }
            }
            f
        })
        .collect();
    let ss = simulate(&model, dt, &vel).unwrap();
    let names = ["surge", "sway", "heave", "roll", "pitch", "yaw"];
    let errors: Vec<f64> = (0..6)
        .map(|d| {
            let a: Vec<f64> = ss.iter().map(|y| y[d]).collect();
            let b: Vec<f64> = conv.iter().map(|y| y[d]).collect();
            let e = nrmse(&a, &b);
            eprintln!(
                "radiation force {}: NRMSE state-space vs convolution {:.4}",
                names[d], e
            );
            e
        })
        .collect();
    // The target: NRMSE <= 2 % for every DoF. Measured (docs/ident.md): 1.2-1.6 %.
    for d in 0..6 {
        assert!(errors[d] <= 0.02, "{}: NRMSE {}", names[d], errors[d]);
    }
}

/// JONSWAP spectral density (m^2 s/rad), scaled so that 4 sqrt(m0) = hs over the given grid.
fn jonswap(omega: &[f64], hs: f64, tp: f64) -> Vec<f64> {
    let wp = std::f64::consts::TAU / tp;
    let gamma: f64 = 3.3;
    let raw: Vec<f64> = omega
        .iter()
        .map(|&w| {
            let sigma = if w <= wp { 0.07 } else { 0.09 };
            let r = (-(w - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
            w.powi(-5) * (-1.25 * (wp / w).powi(4)).exp() * gamma.powf(r)
        })
        .collect();
    let dw = omega[1] - omega[0];
    let m0: f64 = raw.iter().sum::<f64>() * dw;
    let scale = (hs / 4.0).powi(2) / m0;
    raw.iter().map(|s| s * scale).collect()
}

#[test]
fn iti_barge_excitation_model_matches_fourier_synthesis() {
    // the reference database as shipped in cases/nrel5mw_itibarge/hydro (copied unchanged)
    let three = case("hydro/Barge.3");
    let out = std::env::temp_dir().join(format!("fwt_ident_iti_exc_{}", std::process::id()));
    run_ident(&case("ident_excitation.toml"), &out);
    let exc = fwt_ident::hydrodyn::read_ssexctn(out.join("ident_excitation.ssexctn")).unwrap();
    let model: StateSpace = exc.model;
    assert!(model.is_stable().unwrap());
    assert_eq!(model.time_advance, 12.0);
    // About 14 states (thesis), N4SID order 14.
    assert!(
        model.n_states() >= 12 && model.n_states() <= 16,
        "{} states",
        model.n_states()
    );
    let table = fit_table(&out.join("ident_excitation_fit.csv"));
    assert_eq!(table.len(), 3, "surge, heave, pitch: {table:?}");
    for r in &table {
        // Measured 0.104 (surge), 0.023, 0.050; the 12-state baseline 0.27-0.60.
        assert!(
            r.mimo < 0.12 && r.mimo < r.siso,
            "{}: the direct-MIMO model should fit better than the equal-size baseline: {} vs {}",
            r.entry,
            r.mimo,
            r.siso
        );
    }
    // Ranking: the multi-SISO baseline needs about twice the states to match every entry
    // (measured 28 vs 14).
    assert!(
        table[0].match_states as f64 >= 2.0 * model.n_states() as f64,
        "multi-SISO matches with {} states, MIMO has {}",
        table[0].match_states,
        model.n_states()
    );

    // Reference: F(t) = Σ a_k |X(ω_k)| cos(ω_k t + φ_k + arg X(ω_k)), η(t) = Σ a_k cos(ω_k t + φ_k),
    // a_k = sqrt(2 S(ω_k) Δω) (thesis Eq. 2.5 in discrete form), X interpolated linearly in ω.
    let dims = fwt_hydro::wamit::Dimensions {
        rho: 1025.0,
        g: 9.80665,
        ulen: 1.0,
    };
    let data = fwt_hydro::wamit::read_wamit3(&three, &dims).unwrap();
    let x = data.at_heading(0.0).unwrap();
    let interp = |w: f64, i: usize| -> C64 {
        let om = &data.omega;
        let u = om.partition_point(|&o| o < w).clamp(1, om.len() - 1);
        let s = ((w - om[u - 1]) / (om[u] - om[u - 1])).clamp(0.0, 1.0);
        let (a, b) = (x[u - 1][i], x[u][i]);
        C64::new(a.re + (b.re - a.re) * s, a.im + (b.im - a.im) * s)
    };
    let t_total = 1000.0;
    let dw = std::f64::consts::TAU / t_total;
    let comps: Vec<f64> = (1..)
        .map(|k| k as f64 * dw)
        .skip_while(|&w| w < 0.1)
        .take_while(|&w| w <= 4.0)
        .collect();
    let spec = jonswap(&comps, 2.0, 10.0);
    let amps: Vec<f64> = spec.iter().map(|s| (2.0 * s * dw).sqrt()).collect();
    let dt = 0.05;
    let n_steps = (600.0 / dt) as usize;
    let tc = model.time_advance;
    let eta_at = |t: f64| -> f64 {
        comps
            .iter()
            .zip(&amps)
            .enumerate()
            .map(|(k, (w, a))| a * (w * t + phase(k, 7)).cos())
            .sum()
    };
    let eta_ahead: Vec<Vec<f64>> = (0..n_steps)
        .map(|s| vec![eta_at(s as f64 * dt + tc)])
        .collect();
    let xs: Vec<Vec<C64>> = (0..6)
        .map(|i| comps.iter().map(|&w| interp(w, i)).collect())
        .collect();
    let force = |t: f64, i: usize| -> f64 {
        comps
            .iter()
            .zip(&amps)
            .enumerate()
            .map(|(k, (w, a))| (C64::from_polar(*a, w * t + phase(k, 7)) * xs[i][k]).re)
            .sum()
    };
    let ss = simulate(&model, dt, &eta_ahead).unwrap();
    let start = (100.0 / dt) as usize; // after the initial transient of the model states
    for (i, name) in [(0usize, "surge"), (2, "heave"), (4, "pitch")] {
        let a: Vec<f64> = ss[start..].iter().map(|y| y[i]).collect();
        let b: Vec<f64> = (start..n_steps).map(|s| force(s as f64 * dt, i)).collect();
        let e = nrmse(&a, &b);
        eprintln!("excitation {name}: NRMSE state-space vs synthesis {e:.4}");
        assert!(e <= 0.05, "{name}: NRMSE {e}");
    }
}

/// Column `name` of an OpenFAST-style CSV written by `fwt-sim run`.
fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| h.starts_with(name))
        .unwrap_or_else(|| panic!("{name} not in {}", path.display()));
    lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn iti_barge_free_decay_with_identified_radiation_model_follows_convolution_run() {
    // the reference database as shipped in cases/nrel5mw_itibarge/hydro (copied unchanged)
    let one = case("hydro/Barge.1");
    let dir = std::env::temp_dir().join(format!("fwt_ident_iti_fd_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The radiation case without its multi-SISO baselines (not needed here; they take most of
    // the identification time), the database path made absolute for the copy.
    let rad_case = std::fs::read_to_string(case("ident_radiation.toml"))
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("wamit_root") {
                format!("wamit_root = \"{}\"", one.with_extension("").display())
            } else if l.starts_with("baseline_") {
                String::new()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\nbaseline_states_per_entry = 0\n";
    std::fs::write(dir.join("ident_radiation.toml"), rad_case).unwrap();
    run_ident(&dir.join("ident_radiation.toml"), &dir);
    // The lead's free-decay case, once with the convolution and once with the identified model.
    let cases = case("");
    let base = std::fs::read_to_string(case("free_decay_pitch4.toml")).unwrap();
    let abs = |s: &str| {
        s.replace(
            "file = \"structure.toml\"",
            &format!("file = \"{}\"", cases.join("structure.toml").display()),
        )
        .replace(
            "potential_file = \"hydro/Barge\"",
            &format!(
                "potential_file = \"{}\"",
                cases.join("hydro/Barge").display()
            ),
        )
    };
    let conv = abs(&base);
    let ss_line = format!(
        "radiation = \"state-space\"\nstate_space_file = \"{}\"",
        dir.join("ident_radiation.ss").display()
    );
    let ss = conv
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("radiation =") {
                ss_line.clone()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        ss.contains("state_space_file"),
        "free-decay case has no `radiation =` line to replace"
    );
    std::fs::write(dir.join("fd_conv.toml"), conv).unwrap();
    std::fs::write(dir.join("fd_ss.toml"), ss).unwrap();
    for stem in ["fd_conv", "fd_ss"] {
        let o = Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
            .args(["run", "--quiet", "--out"])
            .arg(&dir)
            .arg(dir.join(format!("{stem}.toml")))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{stem}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        eprintln!(
            "{stem}: {}",
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .find(|l| l.contains("simulated"))
                .unwrap_or("")
        );
    }
    let mut errors = Vec::new();
    for ch in ["PtfmPitch", "PtfmHeave", "PtfmSurge"] {
        let a = csv_column(&dir.join("fd_ss.csv"), ch);
        let b = csv_column(&dir.join("fd_conv.csv"), ch);
        let e = nrmse(&a, &b);
        eprintln!("free decay {ch}: NRMSE identified state-space vs convolution {e:.4}");
        errors.push(e);
    }
    // Issue target for PtfmPitch: <= 1 %. Measured 0.51 % (heave 0.40 %, surge 0.99 %).
    assert!(errors[0] <= 0.01, "PtfmPitch NRMSE {}", errors[0]);
    assert!(errors[1] <= 0.01, "PtfmHeave NRMSE {}", errors[1]);
    assert!(errors[2] <= 0.02, "PtfmSurge NRMSE {}", errors[2]);
}
