//! `fwt-sim modes CASE --out DIR`: linearises a case and writes its modes (CSV) and mode shapes
//! (PNG bar charts).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use fwt_sim::case::Case;
use fwt_sim::linearize::{LinearModel, Mode, ModeKind, linearize_case, write_modes_csv};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder: `<stem>_modes.csv` and `<stem>_mode_<NN>.png`.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Integrate to this time (s, rounded to the step) and linearise there; default t = 0, the
    /// case's initial conditions.
    #[arg(long, default_value_t = 0.0)]
    pub time: f64,
    /// Override a case value, e.g. `--set initial.pitch=0` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Multi-blade coordinates (MBC3): linearise at this many azimuths over one revolution
    /// after `--time` and average in the non-rotating frame (a turning three-bladed rotor);
    /// 0: one linearisation at `--time`.
    #[arg(long, default_value_t = 0)]
    pub mbc: usize,
    /// Mode-shape PNGs for at most this many modes (those dominated by coordinates, oscillatory
    /// first, by frequency); 0 writes none.
    #[arg(long, default_value_t = 24)]
    pub plots: usize,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let case = Case::load(&args.case, &args.overrides)?;
    let model = if args.mbc > 0 {
        let mbc = fwt_sim::mbc::linearize_case_mbc(&case, args.time, args.mbc)
            .with_context(|| format!("linearising {} (MBC3)", args.case.display()))?;
        println!(
            "MBC3: {} azimuth samples at {:.4} rpm, {} coordinate and {} state triplets; azimuth spread of the transformed state matrix {:.3e} (of its largest entry)",
            mbc.azimuths.len(),
            mbc.rotor_speed * 60.0 / std::f64::consts::TAU,
            mbc.coordinate_triplets.len(),
            mbc.state_triplets.len(),
            mbc.spread
        );
        mbc.model
    } else {
        linearize_case(&case, args.time)
            .with_context(|| format!("linearising {}", args.case.display()))?
    };
    let modes = model.modes()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let csv = args.out.join(format!("{}_modes.csv", case.stem));
    write_modes_csv(&csv, &model, &modes)?;
    let mut written = vec![csv];
    let mut plotted = 0;
    for (k, m) in modes.iter().enumerate() {
        if plotted >= args.plots {
            break;
        }
        if model.n_q() == 0 || m.state_share > 0.5 {
            continue;
        }
        let path = args
            .out
            .join(format!("{}_mode_{:02}.png", case.stem, k + 1));
        plot_mode(&path, &model, m, k + 1)?;
        written.push(path);
        plotted += 1;
    }
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "{}: linearised at t = {:.4} s: {} coordinates, {} states, {} modes",
        args.case.display(),
        model.jacobians.t,
        model.n_q(),
        model.n_x(),
        modes.len()
    );
    let _ = writeln!(
        out,
        "{:>4} {:>12} {:>12} {:>10}  {:<12} label",
        "mode", "f_n (Hz)", "period (s)", "zeta", "kind"
    );
    for (k, m) in modes.iter().enumerate() {
        let period = if m.natural_freq_hz > 0.0 {
            1.0 / m.natural_freq_hz
        } else {
            f64::INFINITY
        };
        let _ = writeln!(
            out,
            "{:>4} {:>12.6} {:>12.4} {:>10.5}  {:<12} {}",
            k + 1,
            m.natural_freq_hz,
            period,
            m.damping_ratio,
            m.kind.as_str(),
            m.label
        );
    }
    if !model.jacobians.step_sampled_memory.is_empty() {
        let _ = writeln!(
            out,
            "note: {} hold(s) a convolution memory sampled at the step, which is not a state: the \
             modes leave it out{} (a state-space radiation model puts it in)",
            model.jacobians.step_sampled_memory.join(", "),
            if args.time > 0.0 {
                " apart from the weight h/2 K(0) of the present velocity"
            } else {
                ""
            }
        );
    }
    for f in &written {
        let _ = writeln!(out, "wrote {}", f.display());
    }
    Ok(())
}

pub(crate) fn register_font() {
    static FONT: &[u8] = include_bytes!("../../../fwt-ident/assets/DejaVuSans.ttf");
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ =
            plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT);
    });
}

/// At most this many bars per chart: the largest shares, in coordinate order.
const MAX_BARS: usize = 40;

/// Bar chart of the signed coordinate shares of one mode (and the first-order states' share).
fn plot_mode(path: &Path, model: &LinearModel, mode: &Mode, number: usize) -> anyhow::Result<()> {
    use plotters::prelude::*;
    register_font();
    let mut bars: Vec<(String, f64)> = model
        .coordinate_labels
        .iter()
        .cloned()
        .zip(mode.coordinate_shares.iter().copied())
        .collect();
    if bars.len() > MAX_BARS {
        let mut order: Vec<usize> = (0..bars.len()).collect();
        order.sort_by(|&a, &b| bars[b].1.abs().total_cmp(&bars[a].1.abs()));
        let mut keep: Vec<usize> = order[..MAX_BARS].to_vec();
        keep.sort_unstable();
        bars = keep.into_iter().map(|i| bars[i].clone()).collect();
    }
    if model.n_x() > 0 {
        bars.push(("states (of all)".into(), mode.state_share));
    }
    let n = bars.len().max(1);
    // The vertical range follows the largest bar, so that spread-out shapes stay readable.
    let top = bars
        .iter()
        .fold(0.0f64, |m, (_, v)| m.max(v.abs()))
        .clamp(0.05, 1.0)
        * 1.12;
    let width = (120 + 100 * n as u32).max(640);
    let root = BitMapBackend::new(path, (width, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let zeta = if mode.damping_ratio.is_finite() {
        format!("{:.3} %", 100.0 * mode.damping_ratio)
    } else {
        "-".into()
    };
    let caption = format!(
        "mode {number} ({}): {}, f = {:.5} Hz, zeta = {zeta}, t = {:.2} s",
        match mode.kind {
            ModeKind::Oscillatory => "oscillatory",
            ModeKind::Real => "real",
        },
        mode.label,
        mode.natural_freq_hz,
        model.jacobians.t
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d((0..n - 1).into_segmented(), -top..top)?;
    let names: Vec<String> = bars.iter().map(|(l, _)| l.clone()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .x_label_style(("sans-serif", 12))
        .y_desc("participation share (sign: phase vs dominant)")
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(bars.iter().enumerate().map(|(i, (label, v))| {
        let colour = if label == "states (of all)" {
            RGBColor(150, 150, 150)
        } else if *v < 0.0 {
            RGBColor(200, 60, 50)
        } else {
            RGBColor(40, 90, 180)
        };
        Rectangle::new(
            [
                (SegmentValue::Exact(i), 0.0),
                (SegmentValue::Exact(i + 1), *v),
            ],
            colour.filled(),
        )
    }))?;
    chart.draw_series(
        bars.iter()
            .enumerate()
            .filter(|(_, (_, v))| v.abs() >= 0.005)
            .map(|(i, (_, v))| {
                let y = if *v >= 0.0 {
                    *v + 0.055 * top
                } else {
                    *v - 0.02 * top
                };
                Text::new(
                    format!("{v:.2}"),
                    (SegmentValue::CenterOf(i), y),
                    ("sans-serif", 12).into_font(),
                )
            }),
    )?;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(SegmentValue::Exact(0), 0.0), (SegmentValue::Exact(n), 0.0)],
        BLACK,
    )))?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
