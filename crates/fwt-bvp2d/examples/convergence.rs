//! Convergence of both methods for the upright barge (development aid; prints tables).
#![allow(clippy::needless_range_loop, clippy::useless_vec)]
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::geometry::{Pose, Section};

fn row(c: &fwt_bvp2d::coefficients::HydroCoefficients) -> String {
    fwt_bvp2d::coefficients::VALIDATION_QUANTITY_NAMES
        .iter()
        .zip(c.validation_quantities())
        .map(|(name, v)| format!("{name} {v:10.4e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or("an".into());
    let omegas: Vec<f64> = std::env::args()
        .skip(2)
        .map(|a| a.parse().unwrap())
        .collect();
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s.wetted(&Pose::default(), 150.0).unwrap();
    for &om in &omegas {
        println!("omega {om}");
        if mode == "an" {
            for n in [20, 30, 40, 60, 100, 150, 200, 300, 400, 600, 800] {
                let a = StepSolver::new(
                    &w,
                    &StepSettings {
                        steps: vec![0, 1, 0],
                        modes: n,
                        ..Default::default()
                    },
                )
                .unwrap();
                let t = std::time::Instant::now();
                let c = a.solve(om).unwrap().coefficients().clone();
                println!(
                    " N {n:4} {:7.1}ms {}",
                    t.elapsed().as_secs_f64() * 1e3,
                    row(&c)
                );
            }
        } else {
            let cf: f64 = std::env::var("CF")
                .map(|v| v.parse().unwrap())
                .unwrap_or(0.1);
            let gr: f64 = std::env::var("GR")
                .map(|v| v.parse().unwrap())
                .unwrap_or(1.15);
            for f in [1.0, 0.5, 0.25, 0.125, 0.0625] {
                let fsmax: f64 = std::env::var("FS")
                    .map(|v| v.parse().unwrap())
                    .unwrap_or(0.5);
                let set = BemSettings {
                    body_element: f,
                    corner_element: cf * f,
                    free_surface_element: (2.0 * f).min(fsmax),
                    far_field_element: 4.0,
                    growth: gr,
                    modes: 40,
                    truncation_distance: std::env::var("TR")
                        .map(|v| v.parse().unwrap())
                        .unwrap_or(30.0),
                    ..Default::default()
                };
                let b = BemSolver::new(&w, &set).unwrap();
                let t = std::time::Instant::now();
                let c = b.solve(om).unwrap().coefficients().clone();
                println!(
                    " ds {f:6.4} n {:5} {:7.1}ms {}",
                    b.elements().len(),
                    t.elapsed().as_secs_f64() * 1e3,
                    row(&c)
                );
            }
        }
    }
}
