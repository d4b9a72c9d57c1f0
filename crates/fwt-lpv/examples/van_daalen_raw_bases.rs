//! LPV on raw identified bases (thesis 4.2.2.1, Fig. 4.26 and the "LPV-inconsistent" model of
//! 4.4.2): the radiation moment Fr(t) and θ(t) from 20 deg of
//! * `lpv_raw`: the 4-state N4SID models as `fwt_ident::n4sid` returns them (observability basis
//!   U Σ^½ of the SVD of the projected data),
//! * `lpv_raw_jordan`: the same models in the real Jordan form of `fwt_ident::modal::real_jordan`,
//!   the basis the identification pipeline (`fwt_ident::pipeline::identify`, post-processing
//!   for stability) hands out,
//! * `lpv_balanced` (coherent), against the basis-free nonlinear convolution.
//!
//! Also the neighbour coherence of each set of bases and the rotation between neighbouring real
//! Jordan bases. Writes docs/lpv/raw_bases_fr.png and raw_bases_theta.png (no text in the
//! images; colours and axes in docs/lpv.md).
//!
//! cargo run --release -p fwt-lpv --example van_daalen_raw_bases -- [models=cases/van_daalen/models.json] [outdir=docs/lpv]
use fwt_core::metrics::nrmse;
use fwt_ident::StateSpace;
use fwt_lpv::body::{RollModel, Simulator, Variant};
use fwt_lpv::coherence::{pseudo_similarity, round_to_signed_permutation};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::models::GridModels;
use plotters::prelude::*;

mod common;
use common::{leave_one_out, plot};

const DT: f64 = 0.01;
const MEMORY: f64 = 30.0;

/// θ (rad) and Fr (N m/m) every step from rest at `theta0`.
fn run(m: &GridModels, v: Variant, theta0: f64, duration: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let model = RollModel::new(m, v, OutOfGrid::Clamp, DT, MEMORY).expect("model");
    let mut sim = Simulator::new(model, theta0);
    let (mut th, mut fr) = (vec![theta0], vec![sim.radiation_moment().unwrap()]);
    for _ in 0..(duration / DT).round() as usize {
        sim.step(&|_| 0.0).unwrap();
        th.push(sim.theta);
        fr.push(sim.radiation_moment().unwrap());
    }
    (th, fr, sim.model.clamped_count())
}

/// Neighbour pairs whose least-squares pseudo-similarity is not the identity after rounding,
/// and the worst distance of T from a signed permutation.
fn coherence(models: &[StateSpace]) -> (usize, f64) {
    let mut bad = 0;
    let mut worst: f64 = 0.0;
    for w in models.windows(2) {
        let t = pseudo_similarity(&w[0], &w[1]).unwrap();
        let r = round_to_signed_permutation(&t, 0.5);
        if !r.permutation.is_identity() {
            bad += 1;
        }
        worst = worst.max(r.distance);
    }
    (bad, worst)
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

    // The real Jordan form of every raw N4SID model (the transform of Variant::LpvRawJordan).
    let raw: Vec<StateSpace> = m.locals.iter().map(|l| l.raw.to_model().unwrap()).collect();
    let (jordan, modes): (Vec<StateSpace>, Vec<_>) = m
        .raw_real_jordan()
        .expect("real Jordan form")
        .into_iter()
        .unzip();
    let structure: Vec<String> = modes
        .iter()
        .map(|ms| {
            ms.iter()
                .map(|md| if md.size == 2 { 'c' } else { 'r' })
                .collect()
        })
        .collect();
    let mut changes = Vec::new();
    for k in 1..structure.len() {
        if structure[k] != structure[k - 1] {
            changes.push(format!(
                "{:.1}: {} -> {}",
                m.pitches[k].to_degrees(),
                structure[k - 1],
                structure[k]
            ));
        }
    }
    println!(
        "real Jordan structure at 0 deg: {} (r real pole, c complex pair, by |p|); changes along the grid: {}",
        structure[m.reference()],
        if changes.is_empty() {
            "none".to_string()
        } else {
            changes.join(", ")
        }
    );
    // Rotation of each 2x2 block's basis between neighbours: the angle between the (B1, B2)
    // vectors of the block (A's block is invariant under such a rotation).
    let mut angles = Vec::new();
    for k in 1..jordan.len() {
        if structure[k] != structure[k - 1] {
            continue;
        }
        for md in modes[k].iter().filter(|md| md.size == 2) {
            let o = md.offset;
            let a0 = jordan[k - 1].b[(o + 1, 0)].atan2(jordan[k - 1].b[(o, 0)]);
            let a1 = jordan[k].b[(o + 1, 0)].atan2(jordan[k].b[(o, 0)]);
            let mut d = (a1 - a0).to_degrees();
            while d > 180.0 {
                d -= 360.0;
            }
            while d < -180.0 {
                d += 360.0;
            }
            angles.push(d.abs());
        }
    }
    angles.sort_by(|a, b| a.total_cmp(b));
    let above = |x: f64| angles.iter().filter(|&&a| a > x).count();
    println!(
        "real Jordan bases: rotation of the complex-pair blocks between neighbours 0.5 deg apart: median {:.1} deg, max {:.1} deg; {} of {} above 10 deg, {} above 45 deg",
        angles[angles.len() / 2],
        angles[angles.len() - 1],
        above(10.0),
        angles.len(),
        above(45.0)
    );
    let balanced: Vec<StateSpace> = m.balanced.iter().map(|b| b.to_model().unwrap()).collect();
    println!(
        "\n| bases | neighbour pairs not identity | worst distance | held-out median | max | above 10% |"
    );
    for (name, set) in [
        ("raw N4SID", &raw),
        ("raw real Jordan", &jordan),
        ("balanced corrected", &balanced),
    ] {
        let (bad, worst) = coherence(set);
        let (med, max, above) = leave_one_out(&m, set);
        println!(
            "| {name} | {bad} of {} | {worst:.3} | {med:.4} | {max:.3} | {above} of {} |",
            set.len() - 1,
            set.len() - 2
        );
    }

    for (theta0, duration, tag) in [(20.0f64, 60.0, "20deg"), (13.25, 60.0, "13.25deg")] {
        let th0 = theta0.to_radians();
        let (rt, rf, _) = run(&m, Variant::NonlinearConv, th0, duration);
        let fr_range = rf.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        println!(
            "\n## from {theta0} deg, {duration} s: NRMSE against nonlinear_conv of θ and Fr, max |Fr − Fr_ref| / max |Fr_ref| (max |Fr_ref| = {fr_range:.1} N m/m), NRMSE of Fr against lpv_balanced, NRMSE of Fr against nonlinear_conv after 10 s, max |Fr| (N m/m), clamped evaluations"
        );
        let mut runs = Vec::new();
        let mut balanced_fr: Vec<f64> = Vec::new();
        let late = (10.0 / DT) as usize;
        for (name, mm, v) in [
            ("lpv_balanced", &m, Variant::LpvBalanced),
            ("lpv_raw (N4SID as returned)", &m, Variant::LpvRaw),
            (
                "lpv_raw_jordan (real Jordan form)",
                &m,
                Variant::LpvRawJordan,
            ),
            (
                "partly_nonlinear_conv (Fr linear)",
                &m,
                Variant::PartlyNonlinearConv,
            ),
            ("linear_ss", &m, Variant::LinearSs),
        ] {
            let (t, f, clamped) = run(mm, v, th0, duration);
            let worst = f
                .iter()
                .zip(&rf)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            if balanced_fr.is_empty() {
                balanced_fr = f.clone();
            }
            println!(
                "| {name} | {:.4} | {:.4} | {:.3} | {:.4} | {:.4} | {:.1} | {clamped} |",
                nrmse(&t, &rt),
                nrmse(&f, &rf),
                worst / fr_range,
                nrmse(&f, &balanced_fr),
                nrmse(&f[late..], &rf[late..]),
                f.iter().fold(0.0f64, |a, &b| a.max(b.abs()))
            );
            runs.push((name, t, f));
        }
        if tag != "20deg" {
            continue;
        }
        let time = |k: usize| k as f64 * DT;
        let colours = [
            RGBColor(0, 150, 0),
            RGBColor(230, 140, 0),
            RGBColor(200, 0, 0),
        ];
        let mut fr_series = vec![(
            rf.iter()
                .enumerate()
                .step_by(2)
                .map(|(k, &f)| (time(k), f))
                .collect::<Vec<_>>(),
            RGBColor(0, 0, 0),
        )];
        let mut th_series = vec![(
            rt.iter()
                .enumerate()
                .step_by(2)
                .map(|(k, &p)| (time(k), p.to_degrees()))
                .collect::<Vec<_>>(),
            RGBColor(0, 0, 0),
        )];
        for ((_, t, f), c) in runs.iter().take(3).zip(colours) {
            fr_series.push((
                f.iter()
                    .enumerate()
                    .step_by(2)
                    .map(|(k, &f)| (time(k), f))
                    .collect(),
                c,
            ));
            th_series.push((
                t.iter()
                    .enumerate()
                    .step_by(2)
                    .map(|(k, &p)| (time(k), p.to_degrees()))
                    .collect(),
                c,
            ));
        }
        let lim = (fr_range / 500.0).ceil() * 500.0 * 1.2;
        plot(
            &format!("{outdir}/raw_bases_fr.png"),
            &fr_series,
            (0.0, 20.0),
            (-lim, lim),
            (1.0, 500.0),
        );
        plot(
            &format!("{outdir}/raw_bases_theta.png"),
            &th_series,
            (0.0, 20.0),
            (-21.0, 21.0),
            (1.0, 5.0),
        );
    }
}
