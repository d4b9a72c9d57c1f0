//! Overlay plots (PNG) of a simulated channel on its reference, with the difference below.

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Plotters draws bitmap text only with a registered font; DejaVu Sans is shipped in
/// `xtask/assets/` (see its licence file there).
fn register_font() {
    REGISTER.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            eprintln!("warning: could not register the bundled font; plots will have no text");
        }
    });
}

pub struct Series<'a> {
    pub label: &'a str,
    pub time: &'a [f64],
    pub values: &'a [f64],
}

/// Value range of the series inside the window, padded by 5 % and widened to at least `min_span`
/// so that a constant (or round-off) signal does not get a microscopic axis.
fn span_in_window(series: &[&Series], window: (f64, f64), min_span: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in series {
        for (&t, &v) in s.time.iter().zip(s.values) {
            if t >= window.0 && t <= window.1 && v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !(lo <= hi) {
        return (-1.0, 1.0);
    }
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let min_span = min_span
        .max(1e-12 * lo.abs().max(hi.abs()))
        .max(f64::MIN_POSITIVE);
    if hi - lo >= min_span {
        return (lo, hi);
    }
    let middle = 0.5 * (lo + hi);
    (middle - 0.5 * min_span, middle + 0.5 * min_span)
}

/// Tick text with enough decimals to tell ticks apart on an axis spanning `span`.
fn tick_label(value: f64, span: f64) -> String {
    let decimals = (2.0 - span.abs().max(1e-300).log10().floor()).clamp(0.0, 10.0) as usize;
    format!("{value:.decimals$}")
}

fn in_window<'a>(s: &'a Series, window: (f64, f64)) -> impl Iterator<Item = (f64, f64)> + 'a {
    s.time
        .iter()
        .zip(s.values)
        .filter(move |(t, v)| **t >= window.0 && **t <= window.1 && v.is_finite())
        .map(|(&t, &v)| (t, v))
}

/// Writes a 1200×800 PNG: top, `simulation` over `reference` in `window`; bottom, simulation
/// minus reference at the reference times (the simulation linearly interpolated).
pub fn overlay(
    path: &Path,
    title: &str,
    y_label: &str,
    simulation: &Series,
    reference: &Series,
    window: (f64, f64),
) -> Result<()> {
    register_font();
    let ref_in: Vec<(f64, f64)> = in_window(reference, window).collect();
    let times: Vec<f64> = ref_in.iter().map(|p| p.0).collect();
    let sim_at_ref =
        fwt_sim::output::metrics::resample_linear(simulation.time, simulation.values, &times)
            .map_err(|e| {
                anyhow!(
                    "resampling {} for the difference plot: {e}",
                    simulation.label
                )
            })?;
    let difference: Vec<f64> = sim_at_ref
        .iter()
        .zip(&ref_in)
        .map(|(s, r)| s - r.1)
        .collect();
    let difference_series = Series {
        label: "difference",
        time: &times,
        values: &difference,
    };

    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    let draw = || -> std::result::Result<(), Box<dyn std::error::Error>> {
        root.fill(&WHITE)?;
        let (top, bottom) = root.split_vertically(540);
        let (lo, hi) = span_in_window(&[simulation, reference], window, 0.0);
        let mut chart = ChartBuilder::on(&top)
            .caption(title, ("sans-serif", 26))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(110)
            .build_cartesian_2d(window.0..window.1, lo..hi)?;
        chart
            .configure_mesh()
            .y_desc(y_label)
            .y_label_formatter(&|v| tick_label(*v, hi - lo))
            .label_style(("sans-serif", 16))
            .draw()?;
        chart
            .draw_series(LineSeries::new(
                ref_in.iter().copied(),
                BLACK.stroke_width(2),
            ))?
            .label(reference.label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2)));
        let red = RGBColor(214, 39, 40);
        chart
            .draw_series(LineSeries::new(
                in_window(simulation, window),
                red.stroke_width(2),
            ))?
            .label(simulation.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], red.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;

        // Differences below 0.1 % of the signal's range are not worth a magnified axis.
        let (dlo, dhi) = span_in_window(&[&difference_series], window, 1e-3 * (hi - lo));
        let mut diff_chart = ChartBuilder::on(&bottom)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(110)
            .build_cartesian_2d(window.0..window.1, dlo..dhi)?;
        diff_chart
            .configure_mesh()
            .x_desc("Time (s)")
            .y_desc("sim - ref")
            .y_label_formatter(&|v| tick_label(*v, dhi - dlo))
            .label_style(("sans-serif", 16))
            .draw()?;
        diff_chart.draw_series(LineSeries::new(
            times.iter().copied().zip(difference.iter().copied()),
            RGBColor(31, 119, 180).stroke_width(1),
        ))?;
        root.present()?;
        Ok(())
    };
    draw()
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("drawing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlay_writes_a_png_of_the_requested_size() {
        let dir = std::env::temp_dir().join(format!("xtask-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("overlay.png");
        let t: Vec<f64> = (0..=400).map(|k| 0.5 * k as f64).collect();
        let r: Vec<f64> = t.iter().map(|t| (t / 2.0).sin()).collect();
        let s: Vec<f64> = t.iter().map(|t| 1.05 * (t / 2.0).sin()).collect();
        overlay(
            &path,
            "test: PtfmPitch",
            "PtfmPitch (deg)",
            &Series {
                label: "fwt-sim",
                time: &t,
                values: &s,
            },
            &Series {
                label: "OpenFAST",
                time: &t,
                values: &r,
            },
            (0.0, 200.0),
        )
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR width and height, big-endian, right after the chunk header.
        let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((width, height), (1200, 800));
        std::fs::remove_dir_all(&dir).ok();
    }
}
