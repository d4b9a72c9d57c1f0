//! A labelled line chart (PNG) for the nonlinear-hydrodynamics examples, with the DejaVu Sans
//! font shipped in `xtask/assets/` (see its licence file there).
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../../../xtask/assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

pub struct Line<'a> {
    pub label: &'a str,
    pub points: Vec<(f64, f64)>,
    pub colour: RGBColor,
    pub markers: bool,
    /// Drawn dashed (e.g. a reference behind the solid curves).
    pub dashed: bool,
}

/// Writes a `size` PNG with title, axis descriptions, grid and legend.
#[allow(clippy::too_many_arguments)]
pub fn chart(
    path: &std::path::Path,
    size: (u32, u32),
    title: &str,
    x_desc: &str,
    y_desc: &str,
    xr: (f64, f64),
    yr: (f64, f64),
    lines: &[Line],
) {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .unwrap();
    c.configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 15))
        .draw()
        .unwrap();
    for l in lines {
        let col = l.colour;
        let mut pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .filter(|(x, y)| *x >= xr.0 && *x <= xr.1 && y.is_finite())
            .map(|&(x, y)| (x, y.clamp(yr.0, yr.1)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if l.dashed {
            c.draw_series(DashedLineSeries::new(
                pts.clone(),
                7,
                5,
                col.stroke_width(2),
            ))
            .unwrap()
            .label(l.label)
            .legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 24, y)], 5, 3, col.stroke_width(2))
            });
        } else {
            c.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
                .unwrap()
                .label(l.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], col.stroke_width(2))
                });
        }
        if l.markers {
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, col.filled())))
                .unwrap();
        }
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .unwrap();
    root.present().unwrap();
}
