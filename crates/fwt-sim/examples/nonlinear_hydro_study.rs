//! Thesis Fig. 4.44 / Table 4.3 for the ITI barge: reads `<dir>/hs5_<variant>.out` (from
//! `fwt-sim run cases/nrel5mw_itibarge/hs5_<variant>.toml --out <dir>`), prints the NRMSE of
//! PtfmSurge, PtfmHeave, PtfmPitch against the nonlinear convolution and draws
//! `docs/hydro_nl/hs5_<channel>.png` (time 0..300 s; colours in docs/hydro.md).
//!
//! Usage: nonlinear_hydro_study <dir> [variant ...]
use fwt_sim::output::metrics::{Window, nrmse};
use fwt_sim::output::read_openfast_out;
use plotters::prelude::*;
use std::path::PathBuf;

fn plot(
    path: &str,
    series: &[(Vec<(f64, f64)>, RGBColor)],
    xr: (f64, f64),
    yr: (f64, f64),
    ticks: (f64, f64),
) {
    let (w, h) = (1200i32, 400i32);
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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(
        args.get(1)
            .expect("usage: nonlinear_hydro_study <dir> [variant ...]"),
    );
    let variants: Vec<String> = if args.len() > 2 {
        args[2..].to_vec()
    } else {
        [
            "linear",
            "nonlinear_conv",
            "lpv_balanced",
            "lpv_tracked",
            "lpv_raw_jordan",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let colours = [
        RGBColor(0, 0, 0),     // linear: black
        RGBColor(0, 150, 0),   // nonlinear_conv: green
        RGBColor(230, 120, 0), // lpv_balanced: orange
        RGBColor(0, 90, 220),  // lpv_tracked: blue
        RGBColor(220, 0, 0),   // lpv_raw_jordan: red
        RGBColor(150, 0, 150),
    ];
    let files: Vec<_> = variants
        .iter()
        .map(|v| read_openfast_out(dir.join(format!("hs5_{v}.out"))).expect("read .out"))
        .collect();
    let reference = variants
        .iter()
        .position(|v| v == "nonlinear_conv")
        .expect("nonlinear_conv in the list");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/hydro_nl");
    std::fs::create_dir_all(&root).unwrap();
    println!(
        "| variant | PtfmSurge NRMSE | PtfmHeave NRMSE | PtfmPitch NRMSE | max |PtfmPitch| (deg) | samples out of grid |"
    );
    println!("|---|---|---|---|---|---|");
    for (v, f) in variants.iter().zip(&files) {
        let r = &files[reference];
        let e: Vec<f64> = ["PtfmSurge", "PtfmHeave", "PtfmPitch"]
            .iter()
            .map(|c| {
                nrmse(
                    f.time(),
                    f.channel(c).unwrap(),
                    r.time(),
                    r.channel(c).unwrap(),
                    Window::new(0.0, 1e9),
                )
                .unwrap()
            })
            .collect();
        let pmax = f
            .channel("PtfmPitch")
            .unwrap()
            .iter()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        let oog = f
            .channel("NlOutOfGrid")
            .map(|c| format!("{:.1} %", 100.0 * c.iter().sum::<f64>() / c.len() as f64))
            .unwrap_or_else(|| "-".into());
        println!(
            "| {v} | {:.4} | {:.4} | {:.4} | {pmax:.2} | {oog} |",
            e[0], e[1], e[2]
        );
    }
    for (ch, yr, tick) in [
        ("PtfmSurge", (-20.0, 60.0), 10.0),
        ("PtfmHeave", (-6.0, 6.0), 1.0),
        ("PtfmPitch", (-16.0, 16.0), 4.0),
    ] {
        let series: Vec<_> = files
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let pts: Vec<(f64, f64)> = f
                    .time()
                    .iter()
                    .copied()
                    .zip(f.channel(ch).unwrap().iter().copied())
                    .collect();
                (pts, colours[k % colours.len()])
            })
            .collect();
        let path = root.join(format!("hs5_{ch}.png"));
        plot(
            path.to_str().unwrap(),
            &series,
            (0.0, 300.0),
            yr,
            (20.0, tick),
        );
        println!("wrote {}", path.display());
    }
}
