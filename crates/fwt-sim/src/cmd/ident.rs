//! `fwt-sim ident CASE.toml --out DIR`: identifies a radiation (velocities → forces, MIMO 6×6) or
//! excitation (wave elevation → forces, 6×1, non-causal) state-space model from a WAMIT-format
//! database with the direct-MIMO frequency-domain subspace method of `fwt_ident` (thesis
//! Sec. 2.2.1, 4.2.1), and writes
//! * `DIR/<stem>.ss` (radiation) or `DIR/<stem>.ssexctn` (excitation), HydroDyn's formats;
//! * `DIR/<stem>.json`, the project's model file;
//! * `DIR/<stem>_fit.csv`, the per-entry fit errors of the direct-MIMO model, of the multi-SISO
//!   baseline and (with `baseline_match_max_order`) of the order-searched multi-SISO baseline, and `DIR/<stem>_fit.png`, magnitude and phase of the samples against
//!   both fits for every non-zero entry.

use anyhow::{Context, bail};
use faer::Mat;
use fwt_ident::C64;
use fwt_ident::hydro_data::{
    excitation_response, radiation_response, radiation_response_from_damping,
};
use fwt_ident::modal::{PruneRule, UnstableRule};
use fwt_ident::pipeline::{
    IdentSettings, Identified, SisoBaseline, SisoOrder, identify, multi_siso, propose_time_advance,
};
use fwt_ident::{FrequencyResponse, StateSpace};
use serde::Deserialize;
use std::io::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override a case value, e.g. `--set n_states=12` (repeatable; as for `fwt-sim run`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// Which force model to identify.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Radiation,
    Excitation,
}

/// Which radiation response is identified (key `radiation_data`).
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum RadiationData {
    #[default]
    Database,
    Damping,
}

/// The case file.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct IdentCase {
    /// "radiation" (reads `<wamit_root>.1`) or "excitation" (reads `<wamit_root>.3`).
    pub kind: Kind,
    /// WAMIT file root, relative to the case file (without extension).
    pub wamit_root: PathBuf,
    /// Radiation only: which response is identified. "database" (thesis Eq. 2.4):
    /// Kr(iω) = B(ω) + iω[A(ω) − A∞] with the database A(ω) and A∞ (PER = 0). "damping":
    /// K_B(iω) = B(ω) + iω[A(ω) − A∞] from the damping alone by Kramers–Kronig, B piecewise
    /// linear, B(0) = 0, B = 0 above the last sample: the response of the Cummins kernel built
    /// from the same damping (`fwt_hydro::kernel`, HydroDyn), see docs/ident.md.
    #[serde(default)]
    pub radiation_data: RadiationData,
    /// Water density (kg/m^3).
    #[serde(default = "default_rho")]
    pub rho: f64,
    /// Gravity (m/s^2).
    #[serde(default = "default_g")]
    pub g: f64,
    /// WAMIT length scale ULEN (m).
    #[serde(default = "one")]
    pub ulen: f64,
    /// Wave heading for excitation (deg, direction of propagation from +x).
    #[serde(default)]
    pub heading_deg: f64,
    /// N4SID order before pruning (-).
    pub order: usize,
    /// Frequencies above this (rad/s) get `high_frequency_weight`.
    pub weight_above: Option<f64>,
    /// Weight of the frequencies above `weight_above` (-).
    #[serde(default = "one")]
    pub high_frequency_weight: f64,
    /// Scaling of the 6 DOFs, Kf = Ku (1 for forces/translations, lengths in m for moments/rotations).
    pub dof_scaling: [f64; 6],
    /// Modes with a damping ratio below this are pruned (-); omit for no pruning.
    pub prune_min_damping: Option<f64>,
    /// Only modes with natural frequency at or above this (rad/s) are pruning candidates.
    #[serde(default)]
    pub prune_min_frequency: f64,
    /// Modes with a damping ratio below this are pruned at every frequency, also after the
    /// refinement (-); 0 for none.
    #[serde(default)]
    pub prune_floor_damping: f64,
    /// Unstable poles: "reflect" or "remove".
    #[serde(default = "default_unstable")]
    pub unstable: String,
    /// Isolated-spike detection factor (-) and the weight multiplier of flagged samples (-).
    pub spike_factor: Option<f64>,
    #[serde(default = "one")]
    pub spike_weight: f64,
    /// Output-error refinement sweeps after N4SID (-).
    #[serde(default = "default_refine")]
    pub refine_iterations: usize,
    /// Enforce passivity of the radiation model.
    #[serde(default)]
    pub enforce_passivity: bool,
    /// Time advance tc (s) of the excitation model; omit to propose it from the impulse response.
    pub time_advance: Option<f64>,
    /// Band (rad/s) over which fit errors are reported.
    #[serde(default = "default_band")]
    pub metric_band: [f64; 2],
    /// States per entry of the multi-SISO baseline (0: no baseline).
    #[serde(default = "default_siso")]
    pub baseline_states_per_entry: usize,
    /// Order search of the multi-SISO baseline (0: none): per entry, the smallest even order up
    /// to this whose error is at most the direct-MIMO model's (the thesis' "MIMO with n states
    /// fits as well as multi-SISO with about 2n").
    #[serde(default)]
    pub baseline_match_max_order: usize,
}

fn default_rho() -> f64 {
    1025.0
}
fn default_g() -> f64 {
    9.80665
}
fn one() -> f64 {
    1.0
}
fn default_unstable() -> String {
    "reflect".into()
}
fn default_refine() -> usize {
    50
}
fn default_band() -> [f64; 2] {
    [0.0, 3.0]
}
fn default_siso() -> usize {
    4
}

const DOF: [&str; 6] = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"];

/// Reads the case file with `--set` overrides applied; errors name the file.
pub fn read_case(path: &Path, overrides: &[String]) -> anyhow::Result<IdentCase> {
    let text = super::case_text(path, overrides)?;
    toml::from_str(&text).with_context(|| format!("parsing case file {}", path.display()))
}

/// The frequency response the case describes (SI units).
pub fn load_response(case: &IdentCase, case_dir: &Path) -> anyhow::Result<FrequencyResponse> {
    let root = case_dir.join(&case.wamit_root);
    let dims = fwt_hydro::wamit::Dimensions {
        rho: case.rho,
        g: case.g,
        ulen: case.ulen,
    };
    let to_mat = |m: &nalgebra::Matrix6<f64>| Mat::from_fn(6, 6, |i, j| m[(i, j)]);
    match case.kind {
        Kind::Radiation => {
            let p = root.with_extension("1");
            let rad = fwt_hydro::wamit::read_wamit1(&p, &dims)
                .with_context(|| format!("reading {}", p.display()))?;
            let ainf = rad.added_mass_inf.as_ref().with_context(|| {
                format!(
                    "{}: no infinite-frequency added mass (PER = 0)",
                    p.display()
                )
            })?;
            let damping = rad.damping.iter().map(to_mat).collect::<Vec<_>>();
            Ok(match case.radiation_data {
                RadiationData::Database => radiation_response(
                    &rad.omega,
                    &rad.added_mass.iter().map(to_mat).collect::<Vec<_>>(),
                    &damping,
                    &to_mat(ainf),
                )?,
                RadiationData::Damping => radiation_response_from_damping(&rad.omega, &damping)?,
            })
        }
        Kind::Excitation => {
            let p = root.with_extension("3");
            let exc = fwt_hydro::wamit::read_wamit3(&p, &dims)
                .with_context(|| format!("reading {}", p.display()))?;
            let f = exc
                .at_heading(case.heading_deg.to_radians())
                .with_context(|| format!("{}: heading {} deg", p.display(), case.heading_deg))?;
            let force: Vec<Vec<C64>> = f
                .iter()
                .map(|v| (0..6).map(|i| C64::new(v[i].re, v[i].im)).collect())
                .collect();
            Ok(excitation_response(&exc.omega, &force)?)
        }
    }
}

/// The identification settings of the case (tc resolved by the caller for excitation).
pub fn settings(case: &IdentCase, time_advance: f64) -> anyhow::Result<IdentSettings> {
    let unstable = match case.unstable.as_str() {
        "reflect" => UnstableRule::Reflect,
        "remove" => UnstableRule::Remove,
        other => bail!("key `unstable`: expected \"reflect\" or \"remove\", found \"{other}\""),
    };
    let s = case.dof_scaling.to_vec();
    Ok(IdentSettings {
        order: case.order,
        high_frequency_weight: case.weight_above.map(|w| (w, case.high_frequency_weight)),
        spike_weight: case.spike_factor.map(|f| (f, case.spike_weight)),
        kf: s.clone(),
        ku: if case.kind == Kind::Radiation {
            s
        } else {
            vec![1.0]
        },
        unstable,
        prune: case.prune_min_damping.map(|z| PruneRule {
            min_damping_ratio: z,
            min_frequency: case.prune_min_frequency,
            floor_damping_ratio: case.prune_floor_damping,
        }),
        time_advance,
        estimate_d: false,
        refit_sweeps: 2,
        refine_iterations: case.refine_iterations,
        enforce_passivity: case.enforce_passivity && case.kind == Kind::Radiation,
        metric_band: (case.metric_band[0], case.metric_band[1]),
    })
}

/// Everything the command computes, for the report and for tests.
pub struct IdentRun {
    pub data: FrequencyResponse,
    pub settings: IdentSettings,
    pub mimo: Identified,
    pub siso: Option<SisoBaseline>,
    /// The multi-SISO baseline whose per-entry orders were searched to match the MIMO errors.
    pub siso_match: Option<SisoBaseline>,
    pub entries: Vec<(usize, usize)>,
}

/// Runs the identification of a case (no files written).
pub fn run_case(case: &IdentCase, case_dir: &Path) -> anyhow::Result<IdentRun> {
    // faer's high-level decompositions (the SVDs of N4SID, eigen-decompositions, LU) use faer's
    // global parallelism, by default the whole rayon pool; their blocking and hence the last
    // bits depend on the thread count, and the identified model with them (measured: fit errors
    // differing in the 4th digit between RAYON_NUM_THREADS=1 and 2). Sequential dense kernels
    // give the same model on every machine, at no cost on these sizes (1.9 s vs 2.0 s).
    faer::set_global_parallelism(faer::Par::Seq);
    let data = load_response(case, case_dir)?;
    let tc = match (case.kind, case.time_advance) {
        (Kind::Radiation, _) => 0.0,
        (Kind::Excitation, Some(tc)) => tc,
        (Kind::Excitation, None) => propose_time_advance(
            &data.without_spikes(case.spike_factor.unwrap_or(10.0)),
            0.02,
            60.0,
            0.1,
        )?,
    };
    let settings = settings(case, tc)?;
    let mimo = identify(&data, &settings)?;
    let entries = data.nonzero_entries(0.01);
    let siso = if case.baseline_states_per_entry > 0 {
        Some(multi_siso(
            &data,
            &entries,
            &SisoOrder::Fixed(case.baseline_states_per_entry),
            &settings,
        )?)
    } else {
        None
    };
    let siso_match = if case.baseline_match_max_order > 0 {
        Some(multi_siso(
            &data,
            &entries,
            &SisoOrder::ToMatch {
                targets: mimo.entry_errors.clone(),
                max: case.baseline_match_max_order,
            },
            &settings,
        )?)
    } else {
        None
    };
    Ok(IdentRun {
        data,
        settings,
        mimo,
        siso,
        siso_match,
        entries,
    })
}

fn entry_name(kind: Kind, i: usize, j: usize) -> String {
    match kind {
        Kind::Radiation => format!("K{}{} ({}-{})", i + 1, j + 1, DOF[i], DOF[j]),
        Kind::Excitation => format!("X{} ({})", i + 1, DOF[i]),
    }
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let case = read_case(&args.case, &args.overrides)?;
    let case_dir = args.case.parent().unwrap_or(Path::new(".")).to_path_buf();
    let stem = args
        .case
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("ident")
        .to_string();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let t0 = std::time::Instant::now();
    let r = run_case(&case, &case_dir)?;
    let elapsed = t0.elapsed().as_secs_f64();
    let title = format!(
        "fwt-ident {:?} model of {} ({} states, direct-MIMO N4SID)",
        case.kind,
        case.wamit_root.display(),
        r.mimo.model.n_states()
    );
    match case.kind {
        Kind::Radiation => fwt_ident::hydrodyn::write_ss(
            args.out.join(format!("{stem}.ss")),
            &r.mimo.model,
            &title,
        )?,
        Kind::Excitation => fwt_ident::hydrodyn::write_ssexctn(
            args.out.join(format!("{stem}.ssexctn")),
            &r.mimo.model,
            case.heading_deg.to_radians(),
            &title,
        )?,
    }
    fwt_ident::model_file::write_model_json(
        args.out.join(format!("{stem}.json")),
        &r.mimo.model,
        &title,
    )?;
    write_table(&args.out.join(format!("{stem}_fit.csv")), case.kind, &r)?;
    write_png(&args.out.join(format!("{stem}_fit.png")), case.kind, &r)?;
    println!("{title}");
    println!(
        "  identified in {elapsed:.2} s; N4SID order {}, kept {} states; pruned {} poles; unstable {} ; time advance {:.2} s",
        case.order,
        r.mimo.model.n_states(),
        r.mimo.pruned_poles.len(),
        r.mimo.unstable_poles.len(),
        r.settings.time_advance
    );
    if let Some(p) = &r.mimo.passivity {
        println!(
            "  passivity: worst λmin/λmax {:.3e} at {:.3} rad/s before, {:.3e} after ({} QP iterations, response change {:.2e})",
            p.worst_before, p.worst_omega_before, p.worst_after, p.iterations, p.relative_change
        );
    }
    println!("  {:<22} {:>10} {:>10}", "entry", "MIMO err", "SISO err");
    for &(i, j) in &r.entries {
        let s = r.siso.as_ref().map_or(f64::NAN, |s| s.entry_errors[(i, j)]);
        println!(
            "  {:<22} {:>10.4} {:>10.4}",
            entry_name(case.kind, i, j),
            r.mimo.entry_errors[(i, j)],
            s
        );
    }
    if let Some(s) = &r.siso {
        println!("  multi-SISO baseline: {} states", s.model.n_states());
    }
    if let Some(s) = &r.siso_match {
        println!(
            "  multi-SISO matching the MIMO errors: {} states (per entry {:?})",
            s.model.n_states(),
            s.orders
                .iter()
                .map(|&(i, j, n)| format!("{}{}:{n}", i + 1, j + 1))
                .collect::<Vec<_>>()
        );
    }
    println!("  wrote {}", args.out.display());
    Ok(())
}

fn write_table(path: &Path, kind: Kind, r: &IdentRun) -> anyhow::Result<()> {
    let mut f =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    writeln!(
        f,
        "# normalised fit error sqrt(sum|K-Khat|^2/sum|K|^2) over {:?} rad/s (isolated spikes excluded when spike_factor is set)",
        r.settings.metric_band
    )?;
    writeln!(
        f,
        "entry,mimo_states,mimo_error,mimo_error_all_samples,siso_states,siso_error,siso_error_all_samples,match_states_total,match_entry_order,match_error"
    )?;
    let nmatch = r.siso_match.as_ref().map_or(0, |s| s.model.n_states());
    let (ns, nsiso) = (
        r.mimo.model.n_states(),
        r.siso.as_ref().map_or(0, |s| s.model.n_states()),
    );
    for &(i, j) in &r.entries {
        let (se, sa) = r.siso.as_ref().map_or((f64::NAN, f64::NAN), |s| {
            (s.entry_errors[(i, j)], s.entry_errors_all[(i, j)])
        });
        let (mo, me) = r.siso_match.as_ref().map_or((0, f64::NAN), |s| {
            (
                s.orders
                    .iter()
                    .find(|o| (o.0, o.1) == (i, j))
                    .map_or(0, |o| o.2),
                s.entry_errors[(i, j)],
            )
        });
        writeln!(
            f,
            "{},{ns},{:.6},{:.6},{nsiso},{se:.6},{sa:.6},{nmatch},{mo},{me:.6}",
            entry_name(kind, i, j).replace(' ', ""),
            r.mimo.entry_errors[(i, j)],
            r.mimo.entry_errors_all[(i, j)]
        )?;
    }
    Ok(())
}

fn register_font() {
    static FONT: &[u8] = include_bytes!("../../../fwt-ident/assets/DejaVuSans.ttf");
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ =
            plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT);
    });
}

/// One row per non-zero entry: magnitude (log) and phase (deg) of the samples (dots) against the
/// direct-MIMO fit (blue) and the multi-SISO fit (red), on a dense grid.
fn write_png(path: &Path, kind: Kind, r: &IdentRun) -> anyhow::Result<()> {
    use plotters::prelude::*;
    register_font();
    let rows = r.entries.len().max(1);
    let root = BitMapBackend::new(path, (1400, 260 * rows as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((rows, 2));
    let (lo, hi) = (r.data.omega[0], *r.data.omega.last().unwrap());
    let dense: Vec<f64> = (0..600)
        .map(|k| lo + (hi - lo) * k as f64 / 599.0)
        .collect();
    let curve = |m: &StateSpace, i: usize, j: usize| -> Vec<C64> {
        dense.iter().map(|&w| m.freq_response(w)[(i, j)]).collect()
    };
    for (e, &(i, j)) in r.entries.iter().enumerate() {
        let data = r.data.entry(i, j);
        let mimo = curve(&r.mimo.model, i, j);
        let siso = r.siso.as_ref().map(|s| curve(&s.model, i, j));
        let mut mags: Vec<f64> = data
            .iter()
            .chain(&mimo)
            .map(|z| z.norm())
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        mags.sort_by(f64::total_cmp);
        let (mlo, mhi) = (
            mags.first()
                .copied()
                .unwrap_or(1e-3)
                .max(mags.last().copied().unwrap_or(1.0) * 1e-4),
            mags.last().copied().unwrap_or(1.0) * 1.5,
        );
        let name = entry_name(kind, i, j);
        let mut c = ChartBuilder::on(&panels[2 * e])
            .caption(format!("|{name}|"), ("sans-serif", 16))
            .margin(6)
            .x_label_area_size(28)
            .y_label_area_size(70)
            .build_cartesian_2d(lo..hi, (mlo..mhi).log_scale())?;
        c.configure_mesh()
            .x_desc("omega (rad/s)")
            .label_style(("sans-serif", 12))
            .draw()?;
        c.draw_series(
            r.data
                .omega
                .iter()
                .zip(&data)
                .filter(|(_, z)| z.norm() > 0.0)
                .map(|(&w, z)| Circle::new((w, z.norm().max(mlo)), 2, BLACK.filled())),
        )?
        .label("samples")
        .legend(|(x, y)| Circle::new((x, y), 2, BLACK.filled()));
        c.draw_series(LineSeries::new(
            dense
                .iter()
                .zip(&mimo)
                .map(|(&w, z)| (w, z.norm().max(mlo))),
            BLUE.stroke_width(2),
        ))?
        .label(format!("direct MIMO ({} states)", r.mimo.model.n_states()))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE));
        if let (Some(s), Some(b)) = (&siso, &r.siso) {
            c.draw_series(LineSeries::new(
                dense.iter().zip(s).map(|(&w, z)| (w, z.norm().max(mlo))),
                RED,
            ))?
            .label(format!("multi-SISO ({} states)", b.model.n_states()))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED));
        }
        c.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()?;
        let mut p = ChartBuilder::on(&panels[2 * e + 1])
            .caption(format!("phase {name} (deg)"), ("sans-serif", 16))
            .margin(6)
            .x_label_area_size(28)
            .y_label_area_size(50)
            .build_cartesian_2d(lo..hi, -180.0..180.0)?;
        p.configure_mesh()
            .x_desc("omega (rad/s)")
            .label_style(("sans-serif", 12))
            .draw()?;
        p.draw_series(
            r.data
                .omega
                .iter()
                .zip(&data)
                .map(|(&w, z)| Circle::new((w, z.arg().to_degrees()), 2, BLACK.filled())),
        )?;
        p.draw_series(
            dense
                .iter()
                .zip(&mimo)
                .map(|(&w, z)| Circle::new((w, z.arg().to_degrees()), 1, BLUE.filled())),
        )?;
        if let Some(s) = &siso {
            p.draw_series(
                dense
                    .iter()
                    .zip(s)
                    .map(|(&w, z)| Circle::new((w, z.arg().to_degrees()), 1, RED.filled())),
            )?;
        }
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
