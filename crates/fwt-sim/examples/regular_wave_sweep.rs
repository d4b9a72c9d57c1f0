//! Pseudo frequency response of the floating ITI barge in regular waves (thesis Fig. 4.47):
//! `cases/nrel5mw_itibarge/hs5_linear.toml` (free platform, catenary mooring, drag member) with
//! its sea replaced by one regular wave of height H = 4 m and period T, and `[hydro] nonlinear`
//! set per variant ("linear" = none; a "+v" suffix adds the velocity-squared added-mass terms).
//! Each run lasts `duration` s; the settled amplitude is (max − min)/2 of PtfmPitch and
//! PtfmHeave over the last `window` s. Prints one Markdown row per period and draws
//! `docs/hydro_nl/sweep_{pitch,heave}.png` (amplitude over period, colours in docs/hydro.md).
//!
//! Usage: regular_wave_sweep [duration] [window] [variant ...]
//!        regular_wave_sweep --from-table docs/hydro_nl/sweep_table.md   (redraw only)
use fwt_sim::case::Case;
use fwt_sim::runner::{MemorySink, run_with_sink};
use plotters::prelude::RGBColor;

mod common;
use std::path::{Path, PathBuf};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--from-table") {
        let text = std::fs::read_to_string(&args[2]).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        let variants: Vec<String> = header
            .split('|')
            .map(str::trim)
            .filter(|c| !c.is_empty() && *c != "T (s)")
            .map(|c| c.trim_end_matches(" pitch / heave").to_string())
            .collect();
        let mut table: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); variants.len()];
        for l in lines {
            let cells: Vec<&str> = l
                .split('|')
                .map(str::trim)
                .filter(|c| !c.is_empty())
                .collect();
            let Some(Ok(t)) = cells.first().map(|c| c.parse::<f64>()) else {
                continue;
            };
            for (k, c) in cells[1..].iter().enumerate() {
                let mut it = c.split(['/', '(']).map(str::trim);
                let p: f64 = it.next().unwrap().parse().unwrap();
                let h: f64 = it.next().unwrap().parse().unwrap();
                table[k].push((t, p, h));
            }
        }
        draw(&variants, &table);
        return;
    }
    let duration: f64 = args.get(1).map_or(300.0, |a| a.parse().unwrap());
    let window: f64 = args.get(2).map_or(100.0, |a| a.parse().unwrap());
    let variants: Vec<String> = if args.len() > 3 {
        args[3..].to_vec()
    } else {
        [
            "linear",
            "nonlinear_conv",
            "lpv_tracked",
            "lpv_balanced",
            "partly_nonlinear",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let periods = [
        8.0, 9.0, 10.0, 10.5, 11.0, 11.5, 12.0, 12.5, 13.0, 14.0, 16.0, 20.0,
    ];
    let case_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge/hs5_linear.toml");
    let tmp = std::env::temp_dir().join(format!("fwt-regular-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut table: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); variants.len()];
    println!(
        "| T (s) | {} |",
        variants
            .iter()
            .map(|v| format!("{v} pitch / heave"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---|{}", "---|".repeat(variants.len()));
    for &t in &periods {
        let omega = 2.0 * std::f64::consts::PI / t;
        // One component of amplitude H/2 = 2 m: A = (2/N) ReDFT with N = 2.
        let csv = tmp.join(format!("regular_{t}.csv"));
        std::fs::write(
            &csv,
            format!("# regular wave H = 4 m, T = {t} s; N = 2\nindex,omega_rad_s,direction_deg,ReDFT_m,ImDFT_m\n1,{omega},0.0,2.0,0.0\n"),
        )
        .unwrap();
        let mut row = format!("| {t} |");
        for (k, v) in variants.iter().enumerate() {
            let mut o = vec![
                format!("waves.components={:?}", csv.display().to_string()),
                format!("simulation.duration={duration}"),
            ];
            let (name, vel) = match v.strip_suffix("+v") {
                Some(n) => (n, true),
                None => (v.as_str(), false),
            };
            if name != "linear" {
                o.push(format!("hydro.nonlinear={name}"));
            }
            if vel {
                o.push("hydro.nonlinear_velocity_terms=true".into());
            }
            let case = Case::load(&case_path, &o).unwrap();
            let mut sink = MemorySink::default();
            let wall = std::time::Instant::now();
            run_with_sink(&case, &mut sink, false).unwrap();
            let wall = wall.elapsed().as_secs_f64();
            let amp = |ch: &str| {
                let x = sink.channel(ch).unwrap();
                let v: Vec<f64> = sink
                    .time
                    .iter()
                    .zip(&x)
                    .filter(|(tt, _)| **tt >= duration - window)
                    .map(|(_, v)| *v)
                    .collect();
                0.5 * (v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().copied().fold(f64::INFINITY, f64::min))
            };
            let (p, h) = (amp("PtfmPitch"), amp("PtfmHeave"));
            table[k].push((t, p, h));
            row += &format!(" {p:.3} / {h:.3} ({wall:.1} s) |");
        }
        println!("{row}");
    }
    draw(&variants, &table);
}

/// Colour of a variant in the figures (docs/hydro.md).
fn colour(variant: &str) -> RGBColor {
    match variant.trim_end_matches("+v") {
        "linear" => RGBColor(0, 0, 0),
        "nonlinear_conv" => RGBColor(0, 150, 0),
        "lpv_balanced" => RGBColor(230, 120, 0),
        "lpv_tracked" => RGBColor(0, 90, 220),
        "partly_nonlinear" => RGBColor(150, 0, 150),
        _ => RGBColor(220, 0, 0),
    }
}

fn draw(variants: &[String], table: &[Vec<(f64, f64, f64)>]) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/hydro_nl");
    std::fs::create_dir_all(&root).unwrap();
    for (name, idx, ymax, unit) in [("pitch", 1usize, 20.0, "deg"), ("heave", 2, 2.5, "m")] {
        let path = root.join(format!("sweep_{name}.png"));
        let lines: Vec<common::Line> = table
            .iter()
            .enumerate()
            .map(|(k, rows)| common::Line {
                label: &variants[k],
                points: rows
                    .iter()
                    .map(|r| (r.0, if idx == 1 { r.1 } else { r.2 }))
                    .collect(),
                colour: colour(&variants[k]),
                markers: true,
            })
            .collect();
        common::chart(
            &path,
            (1000, 550),
            &format!("Regular waves H = 4 m: settled {name} amplitude"),
            "Wave period (s)",
            &format!("{name} amplitude ({unit})"),
            (6.0, 22.0),
            (0.0, ymax),
            &lines,
        );
        println!("wrote {}", path.display());
    }
}
