//! Upright barge: analytical (converged N) vs BEM (fine mesh) over omega = 0.1..2.0 rad/s.
//! Prints a markdown table of the relative differences used in docs/bvp2d.md.
//! Usage: validate_upright [N] [body_element]
#![allow(clippy::needless_range_loop, clippy::useless_vec)]
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::coefficients::HydroCoefficients;
use fwt_bvp2d::geometry::{Pose, Section};

fn pick(c: &HydroCoefficients) -> [f64; 11] {
    [
        c.added_mass[0][0],
        c.added_mass[1][1],
        c.added_mass[2][2],
        c.added_mass[0][2],
        c.damping[0][0],
        c.damping[1][1],
        c.damping[2][2],
        c.damping[0][2],
        c.excitation[0].norm(),
        c.excitation[1].norm(),
        c.excitation[2].norm(),
    ]
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(200);
    let ds: f64 = std::env::args()
        .nth(2)
        .map(|a| a.parse().unwrap())
        .unwrap_or(0.0625);
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s.wetted(&Pose::default(), 150.0).unwrap();
    let an = StepSolver::new(
        &w,
        &StepSettings {
            steps: vec![0, 1, 0],
            modes: n,
            ..Default::default()
        },
    )
    .unwrap();
    let set = BemSettings {
        body_element: ds,
        corner_element: 0.1 * ds,
        free_surface_element: (2.0 * ds).min(0.5),
        far_field_element: 4.0,
        growth: 1.15,
        modes: 40,
        ..Default::default()
    };
    let bem = BemSolver::new(&w, &set).unwrap();
    let names = [
        "A11", "A33", "A55", "A15", "B11", "B33", "B55", "B15", "|X1|", "|X3|", "|X5|",
    ];
    let mut rows = Vec::new();
    for i in 1..=20 {
        let om = 0.1 * i as f64;
        let ca = an.solve(om).unwrap().coefficients().clone();
        let cb = bem.solve(om).unwrap().coefficients().clone();
        rows.push((om, pick(&ca), pick(&cb), ca, cb));
    }
    let mut peak = [0.0f64; 11];
    for r in &rows {
        for k in 0..11 {
            peak[k] = peak[k].max(r.1[k].abs());
        }
    }
    println!("| omega | {} |", names.join(" | "));
    println!("|---|{}", "---|".repeat(11));
    let mut worst_point = [0.0f64; 11];
    let mut worst_peak = [0.0f64; 11];
    for (om, a, b, ca, cb) in &rows {
        let mut line = format!("| {om:.1} |");
        for k in 0..11 {
            let rel = (a[k] - b[k]).abs() / a[k].abs();
            let relp = (a[k] - b[k]).abs() / peak[k];
            worst_point[k] = worst_point[k].max(rel);
            worst_peak[k] = worst_peak[k].max(relp);
            line += &format!(" {:.2}% |", 100.0 * rel);
        }
        println!("{line}");
        let off = |c: &HydroCoefficients| {
            let d = c.added_mass[0][0]
                .abs()
                .max(c.added_mass[1][1].abs())
                .max(c.added_mass[2][2].abs());
            [
                c.added_mass[0][1],
                c.added_mass[1][2],
                c.damping[0][1],
                c.damping[1][2],
            ]
            .iter()
            .map(|v| v.abs() / d)
            .fold(0.0, f64::max)
        };
        eprintln!(
            "omega {om:.1}: coupling13/35 ratio an {:.1e} bem {:.1e}",
            off(ca),
            off(cb)
        );
    }
    println!(
        "| max pointwise |{}",
        worst_point
            .iter()
            .map(|v| format!(" {:.2}% |", 100.0 * v))
            .collect::<String>()
    );
    println!(
        "| max / peak |{}",
        worst_peak
            .iter()
            .map(|v| format!(" {:.2}% |", 100.0 * v))
            .collect::<String>()
    );
}
