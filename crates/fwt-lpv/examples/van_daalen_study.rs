//! The van Daalen studies of docs/lpv.md: free oscillations from 0.15/0.25/0.35 rad (periods,
//! log decrements), every variant from 20 deg against the nonlinear convolution (NRMSE), cost
//! per 60 s run. The frequency sweep is `van_daalen_sweep`, Fr on raw bases
//! `van_daalen_raw_bases`. Writes PNGs to docs/lpv/ (no text in the images; the colours and
//! axes are described in docs/lpv.md).
//!
//! cargo run --release -p fwt-lpv --example van_daalen_study -- [models=cases/van_daalen/models.json] [outdir=docs/lpv]
use fwt_core::metrics::nrmse;
use fwt_core::metrics::series::{Window, analyse_free_decay};
use fwt_lpv::body::{RollModel, Variant, simulate};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::models::GridModels;
use plotters::prelude::*;
use std::time::Instant;

mod common;
use common::{leave_one_out, plot};

const DT: f64 = 0.01;
const MEMORY: f64 = 30.0;

fn model(m: &GridModels, v: Variant) -> RollModel {
    RollModel::new(m, v, OutOfGrid::Clamp, DT, MEMORY).expect("model")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .cloned()
        .unwrap_or("cases/van_daalen/models.json".into());
    let outdir = args.get(2).cloned().unwrap_or("docs/lpv".into());
    std::fs::create_dir_all(&outdir).unwrap();
    let m = GridModels::load(std::path::Path::new(&path)).expect("models");
    let hi = m.pitches.last().unwrap().to_degrees();
    println!(
        "grid {:.1}..{:.1} deg, {} nodes",
        m.pitches[0].to_degrees(),
        hi,
        m.pitches.len()
    );
    let colours = [
        RGBColor(0, 0, 0),
        RGBColor(200, 0, 0),
        RGBColor(0, 90, 200),
        RGBColor(0, 150, 0),
        RGBColor(230, 140, 0),
        RGBColor(150, 0, 150),
    ];

    // 0. How coherent are the bases between neighbours before any correction?
    for (name, set) in [
        (
            "raw identified",
            m.locals.iter().map(|l| l.raw.clone()).collect::<Vec<_>>(),
        ),
        ("balanced, uncorrected", m.balanced_uncorrected.clone()),
        ("balanced, corrected", m.balanced.clone()),
    ] {
        let models: Vec<_> = set.iter().map(|t| t.to_model().unwrap()).collect();
        let mut non_identity = 0;
        let mut worst_distance: f64 = 0.0;
        let mut at = Vec::new();
        for (k, w) in models.windows(2).enumerate() {
            let t = fwt_lpv::coherence::pseudo_similarity(&w[0], &w[1]).unwrap();
            let r = fwt_lpv::coherence::round_to_signed_permutation(&t, 0.5);
            if !r.permutation.is_identity() {
                non_identity += 1;
                at.push(format!(
                    "{:.1}..{:.1}",
                    m.pitches[k].to_degrees(),
                    m.pitches[k + 1].to_degrees()
                ));
            }
            worst_distance = worst_distance.max(r.distance);
        }
        println!(
            "{name}: {non_identity} of {} neighbour pairs need a sign flip or swap; worst distance of T from a signed permutation {worst_distance:.3}; at {}",
            models.len() - 1,
            at.join(", ")
        );
    }
    let swaps = m
        .corrections
        .iter()
        .filter(|c| c.column.iter().enumerate().any(|(i, &c)| c != i))
        .count();
    let ambiguous = m.corrections.iter().filter(|c| c.ambiguous).count();
    println!(
        "correction: {swaps} nodes with a state swap relative to the reference, {ambiguous} ambiguous roundings; MAC min {:.3}",
        m.mac.iter().cloned().fold(1.0, f64::min)
    );

    // 0b. Leave-one-out: interpolate halfway between nodes k-1 and k+1 (1 deg apart) and compare
    // the radiation frequency response with the model identified at node k.
    println!(
        "\n## held-out nodes: relative FRF error of the model interpolated from the neighbours 1 deg apart"
    );
    for (name, set) in [
        (
            "raw identified",
            m.locals.iter().map(|l| l.raw.clone()).collect::<Vec<_>>(),
        ),
        ("balanced, uncorrected", m.balanced_uncorrected.clone()),
        ("balanced, corrected", m.balanced.clone()),
    ] {
        let models: Vec<_> = set.iter().map(|t| t.to_model().unwrap()).collect();
        let (median, max, bad) = leave_one_out(&m, &models);
        println!(
            "| {name} | median {median:.4} | max {max:.3} | {bad} of {} above 10% |",
            models.len() - 2
        );
    }

    // 1. Free oscillations, normalised by the initial angle.
    println!("\n## free oscillation (60 s, dt {DT} s): period (s), log decrement");
    let mut series = Vec::new();
    for v in [
        Variant::LinearConv,
        Variant::NonlinearConv,
        Variant::LpvBalanced,
    ] {
        for (j, a0) in [0.15, 0.25, 0.35].into_iter().enumerate() {
            let tr = simulate(model(&m, v), a0, 60.0, &|_| 0.0).unwrap();
            let fd = analyse_free_decay(&tr.time, &tr.pitch, Window::new(0.0, 60.0), 0.05).unwrap();
            println!(
                "| {} | {a0} | {:.4} | {:.4} |",
                v.name(),
                fd.damped_period,
                fd.log_decrement
            );
            if v != Variant::LinearConv {
                let c = if v == Variant::NonlinearConv {
                    colours[j]
                } else {
                    colours[3 + j]
                };
                series.push((
                    tr.time
                        .iter()
                        .zip(&tr.pitch)
                        .step_by(5)
                        .map(|(&t, &p)| (t, p / a0))
                        .take(1200 / 5 * 2)
                        .collect::<Vec<_>>(),
                    c,
                ));
            }
        }
    }
    plot(
        &format!("{outdir}/free_oscillation.png"),
        &series,
        (0.0, 24.0),
        (-1.05, 1.05),
        (2.0, 0.25),
    );

    // 2. From 20 deg: every variant against the nonlinear convolution; cost of each run.
    println!("\n## from 20 deg, 60 s: NRMSE against nonlinear_conv, wall time of the run (s)");
    let theta0 = 20f64.to_radians();
    let mut runs = Vec::new();
    for v in Variant::ALL {
        let mm = model(&m, v);
        let t = Instant::now();
        let tr = simulate(mm, theta0, 60.0, &|_| 0.0).unwrap();
        let clamped = tr
            .pitch
            .iter()
            .filter(|p| p.abs() > m.pitches.last().unwrap() + 1e-12)
            .count();
        if clamped > 0 {
            println!(
                "{}: {clamped} of {} samples beyond the grid (clamped)",
                v.name(),
                tr.pitch.len()
            );
        }
        runs.push((v, tr, t.elapsed().as_secs_f64()));
    }
    let reference = runs
        .iter()
        .find(|r| r.0 == Variant::NonlinearConv)
        .unwrap()
        .clone();
    let mut series = Vec::new();
    for (k, (v, tr, secs)) in runs.iter().enumerate() {
        let e = nrmse(&tr.pitch, &reference.1.pitch);
        println!(
            "| {} | {:.4} | {:.4} | {:.1}x |",
            v.name(),
            e,
            secs,
            reference.2 / secs
        );
        if matches!(
            v,
            Variant::NonlinearConv
                | Variant::LpvBalanced
                | Variant::LpvBalancedUncorrected
                | Variant::LinearSs
        ) {
            series.push((
                tr.time
                    .iter()
                    .zip(&tr.pitch)
                    .step_by(5)
                    .map(|(&t, &p)| (t, p.to_degrees()))
                    .collect::<Vec<_>>(),
                colours[k % 6],
            ));
        }
    }
    plot(
        &format!("{outdir}/from_20deg.png"),
        &series,
        (0.0, 60.0),
        (-21.0, 21.0),
        (5.0, 5.0),
    );
    let mut series = Vec::new();
    for (k, (v, tr, _)) in runs.iter().enumerate() {
        if matches!(
            v,
            Variant::LpvBalanced | Variant::LpvBalancedUncorrected | Variant::LinearSs
        ) {
            series.push((
                tr.time
                    .iter()
                    .zip(tr.pitch.iter().zip(&reference.1.pitch))
                    .step_by(5)
                    .map(|(&t, (&p, &r))| (t, (p - r).to_degrees()))
                    .collect::<Vec<_>>(),
                colours[k % 6],
            ));
        }
    }
    plot(
        &format!("{outdir}/from_20deg_error.png"),
        &series,
        (0.0, 60.0),
        (-10.0, 10.0),
        (5.0, 1.0),
    );

    // 2b. From inside an interval where raw or uncorrected bases disagree.
    for start in [13.25f64, 9.25] {
        let reference = simulate(
            model(&m, Variant::NonlinearConv),
            start.to_radians(),
            60.0,
            &|_| 0.0,
        )
        .unwrap();
        for v in [
            Variant::LpvBalanced,
            Variant::LpvRaw,
            Variant::LpvBalancedUncorrected,
        ] {
            let tr = simulate(model(&m, v), start.to_radians(), 60.0, &|_| 0.0).unwrap();
            println!(
                "from {start} deg: {} NRMSE {:.4}",
                v.name(),
                nrmse(&tr.pitch, &reference.pitch)
            );
        }
    }
    // The frequency sweep (thesis 4.3.3) is in the example van_daalen_sweep.
}
