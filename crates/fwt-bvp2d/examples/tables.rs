//! Convergence of the analytical step method toward BEM for the tilted barge
//! (xi3 = -2 m, xi5 = 10 deg) and the 45-45-90 triangle, as steps and N grow.
//! Prints markdown tables (docs/bvp2d.md).
//!
//! Usage: tables [tilted|triangle] [BEM growth ratio, default 1.15] [staircase a-b-c or all]
//! [N ...]  (default all staircases, N = 10 20 30 60 100).
#![allow(clippy::needless_range_loop, clippy::useless_vec)]
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::coefficients::HydroCoefficients;
use fwt_bvp2d::geometry::{Pose, Section};

fn errors(a: &HydroCoefficients, b: &HydroCoefficients) -> Vec<f64> {
    let mut e = Vec::new();
    for (i, j) in [(0, 0), (1, 1), (2, 2), (0, 2), (0, 1), (1, 2)] {
        let sa = (b.added_mass[i][i] * b.added_mass[j][j]).abs().sqrt();
        let sb = (b.damping[i][i] * b.damping[j][j]).abs().sqrt();
        e.push((a.added_mass[i][j] - b.added_mass[i][j]).abs() / sa);
        e.push((a.damping[i][j] - b.damping[i][j]).abs() / sb);
    }
    for i in 0..3 {
        e.push((a.excitation[i].norm() - b.excitation[i].norm()).abs() / b.excitation[i].norm());
    }
    e
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).cloned().unwrap_or("tilted".into());
    let growth: f64 = args.get(2).map_or(1.15, |g| g.parse().expect("growth"));
    let only = args.get(3).cloned().unwrap_or("all".into());
    let ns: Vec<usize> = if args.len() > 4 {
        args[4..].iter().map(|n| n.parse().expect("N")).collect()
    } else {
        vec![10, 20, 30, 60, 100]
    };
    let (w, configs): (_, Vec<Vec<usize>>) = if case == "triangle" {
        let s = Section::rectangle(40.0, 40.0, -20.0, [0.0, 0.0]).unwrap();
        (
            s.wetted(&Pose::from_degrees(0.0, 0.0, 45.0), 150.0)
                .unwrap(),
            vec![vec![5, 5], vec![10, 10], vec![20, 20], vec![40, 40]],
        )
    } else {
        let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
        (
            s.wetted(&Pose::from_degrees(0.0, -2.0, 10.0), 150.0)
                .unwrap(),
            vec![
                vec![1, 5, 1],
                vec![2, 10, 1],
                vec![4, 20, 1],
                vec![8, 40, 2],
            ],
        )
    };
    let set = BemSettings {
        body_element: 0.125,
        corner_element: 0.0125,
        free_surface_element: 0.25,
        far_field_element: 4.0,
        growth,
        modes: 40,
        ..Default::default()
    };
    let bem = BemSolver::new(&w, &set).unwrap();
    let omegas = [0.5, 1.0, 1.5];
    let refs: Vec<HydroCoefficients> = omegas
        .iter()
        .map(|&o| bem.solve(o).unwrap().coefficients().clone())
        .collect();
    for (o, r) in omegas.iter().zip(&refs) {
        println!(
            "BEM omega {o}: A13 {:.4e} A35 {:.4e} B13 {:.4e} B35 {:.4e}",
            r.added_mass[0][1], r.added_mass[1][2], r.damping[0][1], r.damping[1][2]
        );
    }
    println!(
        "| steps | N | max error | lambda33 | mu33 | lambda55 | lambda15 | lambda13 | lambda35 | abs X1 | abs X3 | abs X5 | ms/freq |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for cfg in &configs {
        let label = cfg
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join("-");
        if only != "all" && only != label {
            continue;
        }
        for &n in &ns {
            let an = StepSolver::new(
                &w,
                &StepSettings {
                    steps: cfg.clone(),
                    modes: n,
                    ..Default::default()
                },
            )
            .unwrap();
            let mut worst = vec![0.0f64; 15];
            let t = std::time::Instant::now();
            for (o, r) in omegas.iter().zip(&refs) {
                let c = an.solve(*o).unwrap().coefficients().clone();
                for (k, e) in errors(&c, r).into_iter().enumerate() {
                    worst[k] = worst[k].max(e);
                }
            }
            let ms = t.elapsed().as_secs_f64() * 1e3 / omegas.len() as f64;
            let p = |v: f64| format!("{:.1}%", 100.0 * v);
            let max = worst.iter().cloned().fold(0.0, f64::max);
            println!(
                "| {label} | {n} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {ms:.0} |",
                p(max),
                p(worst[2]),
                p(worst[3]),
                p(worst[4]),
                p(worst[6]),
                p(worst[8]),
                p(worst[10]),
                p(worst[12]),
                p(worst[13]),
                p(worst[14])
            );
        }
    }
}
