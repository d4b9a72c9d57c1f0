//! `fwt-sim plot RUN.out CHANNEL... [--reference REF.out] --out DIR`: one PNG per channel
//! (`DIR/<stem>_<channel>.png`) with its time series above and its power spectral density
//! (Welch, `fwt_sim::output::spectrum`) below, optionally overlaid on a reference file's
//! channel of the same name (e.g. OpenFAST's).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use fwt_sim::output::spectrum::{Psd, welch_psd};
use fwt_sim::output::{OutFile, read_openfast_output};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// OpenFAST output (`.out`, `.out.gz`, `.outb`).
    pub file: PathBuf,
    /// Channels to plot (OpenFAST names).
    #[arg(required = true)]
    pub channels: Vec<String>,
    /// A reference output to overlay (channels of the same name).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Only samples at or after this time (s), e.g. to leave out a start-up transient.
    #[arg(long)]
    pub from: Option<f64>,
    /// Welch segment length (samples); default: a quarter of the record, at least 512 samples
    /// (at most the record).
    #[arg(long)]
    pub segment: Option<usize>,
}

struct Series {
    label: String,
    time: Vec<f64>,
    values: Vec<f64>,
    psd: Option<Psd>,
}

fn series(
    file: &OutFile,
    channel: &str,
    from: f64,
    segment: Option<usize>,
) -> anyhow::Result<Series> {
    let values = file.channel(channel).with_context(|| {
        format!(
            "{}: no channel `{channel}` (it has {})",
            file.path.display(),
            file.names.join(", ")
        )
    })?;
    let time = file.time();
    if time.len() != values.len() || time.len() < 2 {
        bail!(
            "{}: needs a Time channel and at least two rows",
            file.path.display()
        );
    }
    let keep: Vec<usize> = (0..time.len()).filter(|&i| time[i] >= from).collect();
    let t: Vec<f64> = keep.iter().map(|&i| time[i]).collect();
    let y: Vec<f64> = keep.iter().map(|&i| values[i]).collect();
    if t.len() < 2 {
        bail!(
            "{}: fewer than two samples after t = {from} s",
            file.path.display()
        );
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let seg = segment.unwrap_or((y.len() / 4).max(512).min(y.len()));
    let psd = if y.iter().all(|v| v.is_finite()) {
        welch_psd(&y, dt, seg)
    } else {
        None
    };
    // the file name with its folder: runs of a sweep all have the same file name
    let label = file
        .path
        .iter()
        .rev()
        .take(2)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .map(|c| c.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/");
    Ok(Series {
        label,
        time: t,
        values: y,
        psd,
    })
}

fn register_font() {
    static FONT: &[u8] = include_bytes!("../../../fwt-ident/assets/DejaVuSans.ttf");
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ =
            plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT);
    });
}

/// A file-name-safe version of a channel name (`T[1]` -> `T_1_`).
fn safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

fn plot(path: &Path, channel: &str, unit: &str, all: &[Series]) -> anyhow::Result<()> {
    use plotters::prelude::*;
    register_font();
    let root = BitMapBackend::new(path, (1100, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(400);
    let colours = [RGBColor(40, 90, 180), RGBColor(200, 60, 50)];
    let (t0, t1) = range(all.iter().flat_map(|s| s.time.iter().copied()));
    let (y0, y1) = range(all.iter().flat_map(|s| s.values.iter().copied()));
    let mut c = ChartBuilder::on(&top)
        .caption(format!("{channel} ({unit})"), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(34)
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    c.configure_mesh()
        .x_desc("time (s)")
        .y_desc(format!("{channel} ({unit})"))
        .label_style(("sans-serif", 13))
        .draw()?;
    for (s, col) in all.iter().zip(colours) {
        c.draw_series(LineSeries::new(
            s.time.iter().copied().zip(s.values.iter().copied()),
            col.stroke_width(if std::ptr::eq(s, &all[0]) { 2 } else { 1 }),
        ))?
        .label(s.label.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col));
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    // PSD, log-log, without the zero frequency
    let psds: Vec<(&Series, &Psd)> = all
        .iter()
        .filter_map(|s| s.psd.as_ref().map(|p| (s, p)))
        .collect();
    let pos = |p: &Psd| -> Vec<(f64, f64)> {
        p.frequency
            .iter()
            .zip(&p.density)
            .skip(1)
            .filter(|(_, d)| **d > 0.0 && d.is_finite())
            .map(|(f, d)| (*f, *d))
            .collect()
    };
    let points: Vec<Vec<(f64, f64)>> = psds.iter().map(|(_, p)| pos(p)).collect();
    let all_pts = points.iter().flatten();
    let (f0, f1) = all_pts
        .clone()
        .fold((f64::INFINITY, 0.0f64), |(a, b), (f, _)| {
            (a.min(*f), b.max(*f))
        });
    let dmax = all_pts.clone().fold(0.0f64, |a, (_, d)| a.max(*d));
    if points.iter().all(Vec::is_empty) || !(f1 > f0) || !(dmax > 0.0) {
        let style = ("sans-serif", 16).into_font();
        bottom.draw_text(
            "no spectrum (constant or non-finite signal)",
            &style.into(),
            (40, 150),
        )?;
    } else {
        let dmin = dmax * 1e-8;
        let mut p = ChartBuilder::on(&bottom)
            .caption(
                format!("PSD of {channel} (Welch, Hann)"),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(34)
            .y_label_area_size(80)
            .build_cartesian_2d((f0..f1).log_scale(), (dmin..dmax * 2.0).log_scale())?;
        p.configure_mesh()
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| format!("{v}"))
            .x_desc("frequency (Hz)")
            .y_desc(format!("({unit})^2/Hz"))
            .label_style(("sans-serif", 13))
            .draw()?;
        for ((s, _), (pts, col)) in psds.iter().zip(points.iter().zip(colours)) {
            p.draw_series(LineSeries::new(
                pts.iter().copied().filter(|&(_, d)| d >= dmin),
                col.stroke_width(if std::ptr::eq(*s, &all[0]) { 2 } else { 1 }),
            ))?;
        }
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let file = read_openfast_output(&args.file)?;
    let reference = args
        .reference
        .as_ref()
        .map(read_openfast_output)
        .transpose()?;
    let from = args.from.unwrap_or(f64::NEG_INFINITY);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let stem = args
        .file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let stem = stem.strip_suffix(".gz").unwrap_or(&stem);
    let stem = stem.rsplit_once('.').map_or(stem, |(s, _)| s).to_string();
    for ch in &args.channels {
        let mut all = vec![series(&file, ch, from, args.segment)?];
        if let Some(r) = &reference {
            all.push(series(r, ch, from, args.segment)?);
        }
        let unit = file.unit(ch).unwrap_or("-").to_string();
        let path = args.out.join(format!("{stem}_{}.png", safe(ch)));
        plot(&path, ch, &unit, &all)?;
        let _ = writeln!(std::io::stdout(), "wrote {}", path.display());
    }
    Ok(())
}
