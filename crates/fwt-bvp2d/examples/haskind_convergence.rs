//! Haskind check of the step method on a fixed staircase as N grows: tilted barge
//! (xi3 = -2 m, xi5 = 10 deg), AB-BC-CD steps from the command line (default 4 20 1),
//! omega = 0.3, 1.0, 1.8 rad/s. Prints |X_i - X_i^Haskind| / |X_i| and the far-field
//! energy check of mu33 for every N, and first the same gaps of the BEM (body 0.25 m,
//! corners 0.025 m, free surface 0.5 m, growth 1.15: the mesh of the physics test).
//!
//! Usage: haskind_convergence [ab bc cd]
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::coefficients::HydroCoefficients;

fn gaps(c: &HydroCoefficients) -> String {
    (0..3)
        .map(|i| {
            let d = (c.excitation[i] - c.excitation_haskind[i]).norm();
            format!("{:.3}%", 100.0 * d / c.excitation[i].norm())
        })
        .collect::<Vec<_>>()
        .join(" | ")
}
use fwt_bvp2d::geometry::{Pose, Section};

fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|v| v.parse().expect("integer"))
        .collect();
    let steps = if a.len() == 3 { a } else { vec![4, 20, 1] };
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s
        .wetted(&Pose::from_degrees(0.0, -2.0, 10.0), 150.0)
        .unwrap();
    let bem = BemSolver::new(
        &w,
        &BemSettings {
            body_element: 0.25,
            corner_element: 0.025,
            free_surface_element: 0.5,
            far_field_element: 4.0,
            growth: 1.15,
            ..Default::default()
        },
    )
    .unwrap();
    println!("| BEM, omega | X1 | X3 | X5 |\n|---|---|---|---|");
    for omega in [0.3, 1.0, 1.8] {
        println!(
            "| {omega:.1} | {} |",
            gaps(bem.solve(omega).unwrap().coefficients())
        );
    }
    println!("\nsteps {steps:?}\n");
    println!("| omega | N | X1 | X3 | X5 | mu33 energy | ms |");
    println!("|---|---|---|---|---|---|---|");
    for omega in [0.3, 1.0, 1.8] {
        let ns: Vec<usize> = std::env::var("HASKIND_N")
            .map_or(vec![20, 40, 60, 100, 150, 200, 300, 400], |v| {
                v.split(',').map(|x| x.parse().expect("N")).collect()
            });
        for &n in &ns {
            let solver = StepSolver::new(
                &w,
                &StepSettings {
                    steps: steps.clone(),
                    modes: n,
                    ..Default::default()
                },
            )
            .unwrap();
            let t = std::time::Instant::now();
            let c = solver.solve(omega).unwrap().coefficients().clone();
            let ms = 1e3 * t.elapsed().as_secs_f64();
            let e = c.damping_from_far_field(1025.0);
            println!(
                "| {omega:.1} | {n} | {} | {:.3}% | {ms:.0} |",
                gaps(&c),
                100.0 * (e[1][1] - c.damping[1][1]).abs() / c.damping[1][1]
            );
        }
    }
}
