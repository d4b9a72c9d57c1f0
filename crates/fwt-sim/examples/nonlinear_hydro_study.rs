//! Thesis Fig. 4.44 / Table 4.3 for the ITI barge: reads `<dir>/hs5_<variant>.out` (from
//! `fwt-sim run cases/nrel5mw_itibarge/hs5_<variant>.toml --out <dir>`), prints the NRMSE of
//! PtfmSurge, PtfmHeave, PtfmPitch against the nonlinear convolution and draws
//! `docs/hydro_nl/hs5_<channel>.png` (time 0..300 s; colours in docs/hydro.md).
//!
//! Usage: nonlinear_hydro_study <dir> [variant ...]
use fwt_sim::output::metrics::{Window, nrmse};
use fwt_sim::output::read_openfast_out;
use plotters::prelude::RGBColor;
use std::path::PathBuf;

mod common;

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
    for (ch, unit, yr) in [
        ("PtfmSurge", "m", (-20.0, 60.0)),
        ("PtfmHeave", "m", (-4.0, 4.0)),
        ("PtfmPitch", "deg", (-16.0, 16.0)),
    ] {
        let lines: Vec<common::Line> = files
            .iter()
            .enumerate()
            .map(|(k, f)| common::Line {
                label: &variants[k],
                points: f
                    .time()
                    .iter()
                    .copied()
                    .zip(f.channel(ch).unwrap().iter().copied())
                    .collect(),
                colour: colour(&variants[k]),
                markers: false,
                dashed: false,
            })
            .collect();
        let path = root.join(format!("hs5_{ch}.png"));
        common::chart(
            &path,
            (1400, 500),
            &format!("ITI barge, Hs 5 m Tp 10 s (case 3b record), catenary mooring: {ch}"),
            "Time (s)",
            &format!("{ch} ({unit})"),
            (0.0, 300.0),
            yr,
            &lines,
        );
        println!("wrote {}", path.display());
    }
}

/// Colour of a variant in the figures.
fn colour(variant: &str) -> RGBColor {
    match variant {
        "linear" => RGBColor(0, 0, 0),
        "nonlinear_conv" => RGBColor(0, 150, 0),
        "lpv_balanced" => RGBColor(230, 120, 0),
        "lpv_tracked" => RGBColor(0, 90, 220),
        "partly_nonlinear" => RGBColor(150, 0, 150),
        _ => RGBColor(220, 0, 0),
    }
}
