//! The frequency sweep of thesis 4.3.3 (Fig. 4.27-4.28) on the van Daalen cylinder, and why the
//! partly-nonlinear peak moves as much as it does (docs/lpv.md, "Frequency sweep").
//!
//! 40 moments mean 2000 N m + 500 N m sin(2π f t), 0.0608..0.5556 Hz, unevenly spaced: 21 of
//! them every 0.0025 Hz over 0.28..0.33 Hz, the others evenly below and above; each frequency
//! runs max(40 periods, 300 s) before two measuring windows of 5 periods, up and down, for
//! linear_conv, partly_nonlinear_conv, nonlinear_conv and lpv_balanced. Then the backbone of
//! the partly-nonlinear model (oscillation frequency against amplitude about the static offset
//! of the mean moment), with λ∞ or Fb held linear in turn, and the statics grid (λ∞, Fb) the
//! partly-nonlinear model reaches. Writes docs/lpv/frequency_sweep.png and
//! frequency_sweep_zoom.png (no text in the images; colours and axes in docs/lpv.md).
//!
//! cargo run --release -p fwt-lpv --example van_daalen_sweep -- [models=cases/van_daalen/models.json] [outdir=docs/lpv]
use fwt_core::metrics::series::find_peaks;
use fwt_lpv::analysis::{
    SweepResponse, SweepSettings, clustered_frequencies, frequency_sweep_settled, largest_step,
};
use fwt_lpv::body::{RollModel, Variant, simulate};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::models::GridModels;
use plotters::prelude::*;
use std::time::Instant;

mod common;
use common::plot;

const DT: f64 = 0.01;
const MEMORY: f64 = 30.0;
const MEAN: f64 = 2000.0;
const AMPLITUDE: f64 = 500.0;

fn model(m: &GridModels, v: Variant) -> RollModel {
    RollModel::new(m, v, OutOfGrid::Clamp, DT, MEMORY).expect("model")
}

/// Static offset θ_eq with Fb(θ_eq) + MEAN = 0 (bisection on the model's own Fb).
fn static_offset(m: &mut RollModel) -> f64 {
    let (mut a, mut b) = (0.0f64, 0.5f64);
    for _ in 0..60 {
        let c = 0.5 * (a + b);
        if m.inertia_and_buoyancy(c).unwrap().1 + MEAN > 0.0 {
            a = c;
        } else {
            b = c;
        }
    }
    0.5 * (a + b)
}

/// Frequency (Hz) of the first two cycles of a free oscillation under the constant mean moment,
/// released from rest at θ_eq + `amp` (rad): the backbone at that amplitude, damping aside.
fn backbone_frequency(m: &GridModels, v: Variant, amp: f64) -> f64 {
    let mut mm = model(m, v);
    let eq = static_offset(&mut mm);
    let tr = simulate(mm, eq + amp, 8.0, &|_| MEAN).unwrap();
    let y: Vec<f64> = tr.pitch.iter().map(|p| p - eq).collect();
    let peaks: Vec<_> = find_peaks(&tr.time, &y)
        .unwrap()
        .into_iter()
        .filter(|p| p.value > 0.0)
        .collect();
    // The start (t = 0) is a maximum too but is not detected; peaks[0] ends the first cycle.
    1.0 / (0.5 * peaks[1].time)
}

/// A copy of the models with λ∞ (index 0) or Fb and K55 (indices 1, 2) of the statics grid
/// replaced by their linearisation at 0 deg.
fn with_linear_statics(m: &GridModels, lambda: bool) -> GridModels {
    let mut out = m.clone();
    let w = out.statics_wide.as_mut().expect("wide statics");
    let r = (0..w.pitches.len())
        .min_by(|&a, &b| w.pitches[a].abs().total_cmp(&w.pitches[b].abs()))
        .unwrap();
    let v0 = w.values[r];
    for (p, v) in w.pitches.iter().zip(w.values.iter_mut()) {
        if lambda {
            v[0] = v0[0];
        } else {
            v[1] = v0[1] - v0[2] * p;
            v[2] = v0[2];
        }
    }
    out
}

/// A copy of the models with the statics grid extended beyond ±30 deg to ±`to_deg` every 0.5 deg
/// by new BEM local models (λ∞ by Ogilvie, Fb and K55 from the hydrostatics of the same run).
fn extended_statics(m: &GridModels, to_deg: f64) -> GridModels {
    let mut out = m.clone();
    let w = out.statics_wide.as_mut().expect("wide statics");
    let end = w.pitches.last().unwrap().to_degrees();
    let extra: Vec<f64> = (1..)
        .map(|i| end + 0.5 * i as f64)
        .take_while(|d| *d <= to_deg + 1e-9)
        .flat_map(|d| [-d.to_radians(), d.to_radians()])
        .collect();
    let locals = fwt_lpv::local::build_local_models(&m.spec, &m.settings, &extra).expect("BEM");
    for l in locals {
        w.pitches.push(l.pitch);
        w.values
            .push([l.lambda_inf, l.buoyancy_moment, l.stiffness]);
    }
    let mut idx: Vec<usize> = (0..w.pitches.len()).collect();
    idx.sort_by(|&a, &b| w.pitches[a].total_cmp(&w.pitches[b]));
    w.pitches = idx.iter().map(|&i| w.pitches[i]).collect();
    w.values = idx.iter().map(|&i| w.values[i]).collect();
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .cloned()
        .unwrap_or("cases/van_daalen/models.json".into());
    let outdir = args.get(2).cloned().unwrap_or("docs/lpv".into());
    // Optional: only these variants in the 40-frequency sweep (comma-separated names).
    let only: Option<Vec<Variant>> = args.get(3).map(|s| {
        s.split(',')
            .map(|n| Variant::from_name(n).expect("variant name"))
            .collect()
    });
    std::fs::create_dir_all(&outdir).unwrap();
    let m = GridModels::load(std::path::Path::new(&path)).expect("models");
    let wide = m.statics_wide.as_ref().expect("wide statics");
    println!(
        "radiation grid {:.1}..{:.1} deg ({} nodes); statics grid {:.1}..{:.1} deg ({} nodes)",
        m.pitches[0].to_degrees(),
        m.pitches.last().unwrap().to_degrees(),
        m.pitches.len(),
        wide.pitches[0].to_degrees(),
        wide.pitches.last().unwrap().to_degrees(),
        wide.pitches.len()
    );

    let freqs = clustered_frequencies(0.0608, 0.5556, 0.28, 0.33, 21, 40).unwrap();
    let steps: Vec<String> = freqs
        .windows(2)
        .map(|w| format!("{:.4}", w[1] - w[0]))
        .collect();
    println!(
        "{} frequencies: {}",
        freqs.len(),
        freqs
            .iter()
            .map(|f| format!("{f:.4}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!("steps: {}", steps.join(" "));
    let down: Vec<f64> = freqs.iter().rev().copied().collect();
    let settings = SweepSettings {
        settle_periods: 40,
        settle_seconds: 300.0,
        measure_periods: 5,
    };

    println!(
        "\n## sweep: peak (grid) frequency Hz, amplitude deg, max |θ| deg over the sweep, worst drift, largest step (from..to Hz, deg -> deg), clamped evaluations, wall s"
    );
    let colours = [
        RGBColor(0, 0, 0),
        RGBColor(200, 0, 0),
        RGBColor(0, 90, 200),
        RGBColor(0, 150, 0),
    ];
    let mut series = Vec::new();
    let mut peaks = Vec::new();
    for (k, v) in [
        Variant::LinearConv,
        Variant::PartlyNonlinearConv,
        Variant::NonlinearConv,
        Variant::LpvBalanced,
    ]
    .into_iter()
    .enumerate()
    {
        if only.as_ref().is_some_and(|o| !o.contains(&v)) {
            continue;
        }
        for (dir, fs) in [("up", &freqs), ("down", &down)] {
            let t = Instant::now();
            let s = frequency_sweep_settled(model(&m, v), fs, MEAN, AMPLITUDE, &settings).unwrap();
            let top = s
                .iter()
                .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
                .unwrap();
            let reach = s.iter().map(|p| p.max_abs).fold(0.0, f64::max);
            let drift = s.iter().map(|p| p.drift).fold(0.0, f64::max);
            let (fa, fb, aa, ab) = largest_step(&s).unwrap();
            println!(
                "| {} | {dir} | {:.4} | {:.2} | {:.2} | {:.4} | {:.4}..{:.4}: {:.2} -> {:.2} | {} | {:.1} |",
                v.name(),
                top.frequency,
                top.amplitude.to_degrees(),
                reach.to_degrees(),
                drift,
                fa,
                fb,
                aa.to_degrees(),
                ab.to_degrees(),
                s.last().unwrap().clamped,
                t.elapsed().as_secs_f64()
            );
            if v == Variant::PartlyNonlinearConv || v == Variant::LinearConv {
                println!(
                    "  {} {dir}: f Hz, amplitude deg, mean deg, max|θ| deg, drift",
                    v.name()
                );
                for p in s
                    .iter()
                    .filter(|p| p.frequency > 0.25 && p.frequency < 0.36)
                {
                    println!(
                        "    {:.4} {:.2} {:.2} {:.2} {:.4}",
                        p.frequency,
                        p.amplitude.to_degrees(),
                        p.mean.to_degrees(),
                        p.max_abs.to_degrees(),
                        p.drift
                    );
                }
            }
            let mut pts: Vec<(f64, f64)> = s
                .iter()
                .map(|p: &SweepResponse| (p.frequency, p.amplitude.to_degrees()))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let c = if dir == "up" {
                colours[k]
            } else {
                RGBColor(
                    colours[k].0 / 2 + 120,
                    colours[k].1 / 2 + 120,
                    colours[k].2 / 2 + 120,
                )
            };
            series.push((pts, c));
            peaks.push((v, dir, top.frequency, top.amplitude));
        }
    }
    let lin = peaks
        .iter()
        .find(|p| p.0 == Variant::LinearConv)
        .map_or(f64::NAN, |p| p.2);
    println!("\npeak frequency relative to linear_conv up ({lin:.4} Hz):");
    for (v, dir, f, a) in &peaks {
        println!(
            "  {} {dir}: {:+.2}% ({:.4} Hz, {:.2} deg)",
            v.name(),
            100.0 * (f / lin - 1.0),
            f,
            a.to_degrees()
        );
    }
    plot(
        &format!("{outdir}/frequency_sweep.png"),
        &series,
        (0.05, 0.57),
        (0.0, 30.0),
        (0.05, 2.0),
    );
    plot(
        &format!("{outdir}/frequency_sweep_zoom.png"),
        &series,
        (0.275, 0.335),
        (0.0, 30.0),
        (0.005, 2.0),
    );

    // Where exactly the partly-nonlinear model jumps: 0.0005 Hz steps over 0.2975..0.3200 Hz.
    let fine: Vec<f64> = (0..=45).map(|i| 0.2975 + 0.0005 * i as f64).collect();
    let fine_down: Vec<f64> = fine.iter().rev().copied().collect();
    for (dir, fs) in [("up", &fine), ("down", &fine_down)] {
        let s = frequency_sweep_settled(
            model(&m, Variant::PartlyNonlinearConv),
            fs,
            MEAN,
            AMPLITUDE,
            &settings,
        )
        .unwrap();
        let (fa, fb, aa, ab) = largest_step(&s).unwrap();
        let top = s
            .iter()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .unwrap();
        println!(
            "partly_nonlinear_conv {dir}, 0.0005 Hz steps: jump between {fa:.4} and {fb:.4} Hz ({:.2} -> {:.2} deg); peak {:.4} Hz, {:.2} deg, max |θ| {:.2} deg",
            aa.to_degrees(),
            ab.to_degrees(),
            top.frequency,
            top.amplitude.to_degrees(),
            top.max_abs.to_degrees()
        );
    }

    // Sensitivity to the end of the statics grid: the upper branch reaches 30.7 deg, beyond the
    // ±30 deg of the shipped statics (clamped there). Extend them to ±34 deg and sweep again.
    let t = Instant::now();
    let mx = extended_statics(&m, 34.0);
    let wx = mx.statics_wide.as_ref().unwrap();
    println!(
        "\n## statics extended to ±34 deg by BEM ({:.0} s): deg, λ∞, Fb, K55",
        t.elapsed().as_secs_f64()
    );
    for (p, v) in wx.pitches.iter().zip(&wx.values) {
        if p.to_degrees() > 29.9 {
            println!(
                "  {:.1} {:.1} {:.1} {:.1}",
                p.to_degrees(),
                v[0],
                v[1],
                v[2]
            );
        }
    }
    for (dir, fs) in [
        ("up", &freqs),
        ("down", &down),
        ("up, 0.0005 Hz steps", &fine),
        ("down, 0.0005 Hz steps", &fine_down),
    ] {
        let s = frequency_sweep_settled(
            model(&mx, Variant::PartlyNonlinearConv),
            fs,
            MEAN,
            AMPLITUDE,
            &settings,
        )
        .unwrap();
        let (fa, fb, aa, ab) = largest_step(&s).unwrap();
        let top = s
            .iter()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .unwrap();
        println!(
            "partly_nonlinear_conv (statics to ±34 deg) {dir}: peak {:.4} Hz, {:.2} deg, max |θ| {:.2} deg; jump between {fa:.4} and {fb:.4} Hz ({:.2} -> {:.2} deg); clamped {}",
            top.frequency,
            top.amplitude.to_degrees(),
            top.max_abs.to_degrees(),
            aa.to_degrees(),
            ab.to_degrees(),
            s.last().unwrap().clamped
        );
    }

    // Is λ∞(θ) needed for the bistability? The same sweeps with λ∞ held at λ∞(0).
    let lam0 = with_linear_statics(&mx, true);
    for (dir, fs) in [("up", &freqs), ("down", &down)] {
        let s = frequency_sweep_settled(
            model(&lam0, Variant::PartlyNonlinearConv),
            fs,
            MEAN,
            AMPLITUDE,
            &settings,
        )
        .unwrap();
        let (fa, fb, aa, ab) = largest_step(&s).unwrap();
        let top = s
            .iter()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .unwrap();
        println!(
            "partly_nonlinear_conv, λ∞ held at λ∞(0), Fb(θ) to ±34 deg, {dir}: peak {:.4} Hz, {:.2} deg, max |θ| {:.2} deg; largest step between {fa:.4} and {fb:.4} Hz ({:.2} -> {:.2} deg)",
            top.frequency,
            top.amplitude.to_degrees(),
            top.max_abs.to_degrees(),
            aa.to_degrees(),
            ab.to_degrees()
        );
    }

    // Backbone: free oscillation frequency about the static offset against amplitude (statics
    // to ±34 deg, so that the larger amplitudes stay inside the grid).
    let mut pn = model(&mx, Variant::PartlyNonlinearConv);
    let eq = static_offset(&mut pn);
    println!(
        "\n## backbone (first two cycles of a free oscillation under the mean moment), static offset {:.3} deg",
        eq.to_degrees()
    );
    let lam_lin = with_linear_statics(&mx, true);
    let fb_lin = with_linear_statics(&mx, false);
    println!(
        "amplitude deg | linear_conv Hz | partly_nonlinear Hz (shift) | λ∞ linear, Fb nonlinear | λ∞ nonlinear, Fb linear | partly_nonlinear, shipped statics (clamped beyond 30 deg)"
    );
    for a in [
        2.0f64, 10.0, 15.0, 18.0, 20.0, 22.0, 24.0, 25.5, 26.5, 27.5, 28.5,
    ] {
        let ar = a.to_radians();
        let fl = backbone_frequency(&m, Variant::LinearConv, ar);
        let fp = backbone_frequency(&mx, Variant::PartlyNonlinearConv, ar);
        let f1 = backbone_frequency(&lam_lin, Variant::PartlyNonlinearConv, ar);
        let f2 = backbone_frequency(&fb_lin, Variant::PartlyNonlinearConv, ar);
        let f3 = backbone_frequency(&m, Variant::PartlyNonlinearConv, ar);
        let pc = |f: f64| 100.0 * (f / fl - 1.0);
        println!(
            "| {a:.1} | {fl:.4} | {fp:.4} ({:+.2}%) | {f1:.4} ({:+.2}%) | {f2:.4} ({:+.2}%) | {f3:.4} ({:+.2}%) |",
            pc(fp),
            pc(f1),
            pc(f2),
            pc(f3)
        );
    }
}
