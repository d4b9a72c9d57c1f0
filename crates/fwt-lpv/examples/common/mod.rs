//! Helpers shared by the van Daalen examples.
// Each example includes this module and uses a part of it.
#![allow(dead_code)]

use fwt_ident::StateSpace;
use fwt_lpv::models::GridModels;
use plotters::prelude::*;

/// Lines in pixel space over `xr` x `yr`, light grid lines every `ticks` units (the zero line
/// darker), series clipped to the ranges. Writes a 900 x 450 PNG to `path`.
pub fn plot(
    path: &str,
    series: &[(Vec<(f64, f64)>, RGBColor)],
    xr: (f64, f64),
    yr: (f64, f64),
    ticks: (f64, f64),
) {
    let (w, h) = (900i32, 450i32);
    let root = BitMapBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let m = 20;
    let px = |x: f64| m + ((x - xr.0) / (xr.1 - xr.0) * (w - 2 * m) as f64) as i32;
    let py = |y: f64| h - m - ((y - yr.0) / (yr.1 - yr.0) * (h - 2 * m) as f64) as i32;
    let grey = RGBColor(225, 225, 225);
    let mut x = (xr.0 / ticks.0).ceil() * ticks.0;
    while x <= xr.1 + 1e-12 {
        root.draw(&PathElement::new(vec![(px(x), m), (px(x), h - m)], grey))
            .unwrap();
        x += ticks.0;
    }
    let mut y = (yr.0 / ticks.1).ceil() * ticks.1;
    while y <= yr.1 + 1e-12 {
        let c = if y.abs() < 1e-9 {
            RGBColor(120, 120, 120)
        } else {
            grey
        };
        root.draw(&PathElement::new(vec![(m, py(y)), (w - m, py(y))], c))
            .unwrap();
        y += ticks.1;
    }
    root.draw(&Rectangle::new([(m, m), (w - m, h - m)], BLACK))
        .unwrap();
    for (pts, c) in series {
        let p: Vec<(i32, i32)> = pts
            .iter()
            .filter(|(x, _)| *x >= xr.0 && *x <= xr.1)
            .map(|&(x, y)| (px(x), py(y.clamp(yr.0, yr.1))))
            .collect();
        root.draw(&PathElement::new(p, c.stroke_width(2))).unwrap();
    }
    root.present().unwrap();
}

/// Returns (median, max, count above 10 %) of the errors.
/// Held-out node k interpolated halfway from k-1 and k+1: relative FRF error against node k.
pub fn leave_one_out(m: &GridModels, models: &[StateSpace]) -> (f64, f64, usize) {
    let mut errs = Vec::new();
    for k in 1..models.len() - 1 {
        let mut mid = models[k].clone();
        mid.a = (&models[k - 1].a + &models[k + 1].a) * 0.5;
        mid.b = (&models[k - 1].b + &models[k + 1].b) * 0.5;
        mid.c = (&models[k - 1].c + &models[k + 1].c) * 0.5;
        let (mut num, mut den) = (0.0, 0.0);
        for &w in &m.locals[k].omegas {
            let truth = models[k].freq_response(w)[(0, 0)];
            num += (mid.freq_response(w)[(0, 0)] - truth).norm_sqr();
            den += truth.norm_sqr();
        }
        errs.push((num / den).sqrt());
    }
    let bad = errs.iter().filter(|&&e| e > 0.1).count();
    errs.sort_by(|a, b| a.total_cmp(b));
    (errs[errs.len() / 2], errs[errs.len() - 1], bad)
}
