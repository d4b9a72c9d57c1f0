//! Upright barge: analytical (converged N) vs BEM (converged mesh) over omega = 0.1..2.0 rad/s,
//! with the convergence evidence of both methods. Prints the markdown tables of docs/bvp2d.md
//! and writes every value to `target/validate_upright.csv`.
//!
//! Usage: validate_upright [N] [N_check]   (defaults 800 and 600; a few minutes on one core)
//!
//! BEM meshes (body, corners and waterline, free surface, growth ratio):
//! main 0.0625 / 0.00625 / 0.0625 m / 1.025, grading check the same with growth 1.05,
//! size check 0.03125 / 0.003125 / 0.03125 m / 1.05.
#![allow(clippy::needless_range_loop)]
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::coefficients::HydroCoefficients;
use fwt_bvp2d::geometry::{Pose, Section};
use std::io::Write;

const NAMES: [&str; 11] = [
    "A11", "A33", "A55", "A15", "B11", "B33", "B55", "B15", "abs X1", "abs X3", "abs X5",
];

fn pick(c: &HydroCoefficients) -> [f64; 11] {
    c.validation_quantities()
}

fn bem(body: f64, corner: f64, fs: f64, growth: f64) -> BemSettings {
    BemSettings {
        body_element: body,
        corner_element: corner,
        free_surface_element: fs,
        far_field_element: 4.0,
        growth,
        modes: 40,
        ..Default::default()
    }
}

fn pct(v: f64) -> String {
    format!(" {:.2}% |", 100.0 * v)
}

fn main() {
    let arg = |i: usize, d: usize| -> usize {
        std::env::args()
            .nth(i)
            .map(|a| a.parse().expect("integer N"))
            .unwrap_or(d)
    };
    let (n, n_check) = (arg(1, 800), arg(2, 600));
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s.wetted(&Pose::default(), 150.0).unwrap();
    let step = |n: usize| {
        StepSolver::new(
            &w,
            &StepSettings {
                steps: vec![0, 1, 0],
                modes: n,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (an, an_check) = (step(n), step(n_check));
    let meshes = [
        bem(0.0625, 0.00625, 0.0625, 1.025),
        bem(0.0625, 0.00625, 0.0625, 1.05),
        bem(0.03125, 0.003125, 0.03125, 1.05),
    ];
    let bems: Vec<BemSolver> = meshes
        .iter()
        .map(|m| BemSolver::new(&w, m).unwrap())
        .collect();
    eprintln!(
        "BEM elements: {:?}",
        bems.iter().map(|b| b.elements().len()).collect::<Vec<_>>()
    );
    let omegas: Vec<f64> = (1..=20).map(|i| 0.1 * i as f64).collect();
    // rows[f] = [an, an_check, bem main, bem grading, bem size]
    let mut rows: Vec<[[f64; 11]; 5]> = Vec::new();
    let _ = std::fs::create_dir_all("target");
    let mut csv = std::fs::File::create("target/validate_upright.csv").unwrap();
    writeln!(csv, "omega,solution,{}", NAMES.join(",")).unwrap();
    for &om in &omegas {
        let t = std::time::Instant::now();
        let mut r = [[0.0; 11]; 5];
        r[0] = pick(an.solve(om).unwrap().coefficients());
        r[1] = pick(an_check.solve(om).unwrap().coefficients());
        for (i, b) in bems.iter().enumerate() {
            r[2 + i] = pick(b.solve(om).unwrap().coefficients());
        }
        for (i, label) in [
            format!("analytical N={n}"),
            format!("analytical N={n_check}"),
            "bem main".into(),
            "bem growth 1.05".into(),
            "bem fine".into(),
        ]
        .iter()
        .enumerate()
        {
            let vals: Vec<String> = r[i].iter().map(|v| format!("{v:.9e}")).collect();
            writeln!(csv, "{om:.1},{label},{}", vals.join(",")).unwrap();
        }
        eprintln!("omega {om:.1} done in {:.1} s", t.elapsed().as_secs_f64());
        rows.push(r);
    }
    let nf = rows.len();
    let mut peak = [0.0f64; 11];
    for r in &rows {
        for k in 0..11 {
            peak[k] = peak[k].max(r[0][k].abs());
        }
    }
    println!("Analytical N = {n} vs BEM main mesh, |an - bem| / |an|:\n");
    println!("| omega | {} |", NAMES.join(" | "));
    println!("|---|{}", "---|".repeat(11));
    let mut worst = [0.0f64; 11];
    let mut worst_local = [0.0f64; 11];
    let mut worst_peak = [0.0f64; 11];
    for (f, r) in rows.iter().enumerate() {
        let mut line = format!("| {:.1} |", omegas[f]);
        for k in 0..11 {
            let d = (r[0][k] - r[2][k]).abs();
            // Local magnitude scale: largest |an| at this and the neighbouring frequencies.
            let local = (f.saturating_sub(1)..=(f + 1).min(nf - 1))
                .map(|g| rows[g][0][k].abs())
                .fold(0.0, f64::max);
            worst[k] = worst[k].max(d / r[0][k].abs());
            worst_local[k] = worst_local[k].max(d / local);
            worst_peak[k] = worst_peak[k].max(d / peak[k]);
            line += &pct(d / r[0][k].abs());
        }
        println!("{line}");
    }
    let summary = |label: &str, v: &[f64; 11]| {
        println!(
            "| {label} |{}",
            v.iter().map(|x| pct(*x)).collect::<String>()
        );
    };
    summary("max pointwise", &worst);
    summary("max / local scale", &worst_local);
    summary("max / peak", &worst_peak);
    println!("\nConvergence: max over the band of the pointwise change |a - b| / |a|:\n");
    println!("| change | {} |", NAMES.join(" | "));
    println!("|---|{}", "---|".repeat(11));
    for (label, a, b) in [
        (format!("analytical N = {n_check} -> {n}"), 0, 1),
        ("BEM growth 1.05 -> 1.025".to_string(), 2, 3),
        (
            "BEM main -> halved elements (growth 1.05)".to_string(),
            2,
            4,
        ),
        (
            "BEM halved elements (growth 1.05) vs analytical".to_string(),
            0,
            4,
        ),
    ] {
        let mut v = [0.0f64; 11];
        for r in &rows {
            for k in 0..11 {
                v[k] = v[k].max((r[a][k] - r[b][k]).abs() / r[a][k].abs());
            }
        }
        summary(&label, &v);
    }
}
