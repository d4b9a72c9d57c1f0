//! Quick comparison of both methods for the upright barge (development aid).
#![allow(clippy::needless_range_loop, clippy::useless_vec)]
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::geometry::{Pose, Section};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let nmodes = args.first().copied().unwrap_or(60.0) as usize;
    let body = args.get(1).copied().unwrap_or(0.25);
    let xi3 = args.get(2).copied().unwrap_or(0.0);
    let xi5 = args.get(3).copied().unwrap_or(0.0);
    let steps = args.get(4).copied().unwrap_or(1.0) as usize;
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s.wetted(&Pose::from_degrees(0.0, xi3, xi5), 150.0).unwrap();
    let a = StepSolver::new(
        &w,
        &StepSettings {
            steps: vec![steps, steps * 5, steps.div_ceil(4)],
            modes: nmodes,
            ..Default::default()
        },
    )
    .unwrap();
    let b = BemSolver::new(
        &w,
        &BemSettings {
            body_element: body,
            corner_element: 0.1 * body,
            free_surface_element: 4.0 * body,
            far_field_element: 5.0,
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "unknowns analytical {} bem elements {}",
        a.unknowns(),
        b.elements().len()
    );
    for &om in &[0.1, 0.5, 1.0, 1.5, 2.0] {
        let t = std::time::Instant::now();
        let ca = a.solve(om).unwrap().coefficients().clone();
        let ta = t.elapsed();
        let t = std::time::Instant::now();
        let cb = b.solve(om).unwrap().coefficients().clone();
        let tb = t.elapsed();
        println!("omega {om}  t_an {:?} t_bem {:?}", ta, tb);
        for (name, i, j) in [
            ("11", 0, 0),
            ("33", 1, 1),
            ("55", 2, 2),
            ("15", 0, 2),
            ("51", 2, 0),
            ("13", 0, 1),
            ("35", 1, 2),
        ] {
            println!(
                "  A{name}: an {:12.5e} bem {:12.5e} | B{name}: an {:12.5e} bem {:12.5e}",
                ca.added_mass[i][j], cb.added_mass[i][j], ca.damping[i][j], cb.damping[i][j]
            );
        }
        let ea = ca.damping_from_far_field(1025.0);
        let eb = cb.damping_from_far_field(1025.0);
        println!(
            "  energy B11 an {:e} bem {:e}  B33 an {:e} bem {:e}",
            ea[0][0], eb[0][0], ea[1][1], eb[1][1]
        );
        for i in 0..3 {
            println!(
                "  X{}: an {:.5e} (hask {:.5e}) bem {:.5e} (hask {:.5e})",
                [1, 3, 5][i],
                ca.excitation[i].norm(),
                ca.excitation_haskind[i].norm(),
                cb.excitation[i].norm(),
                cb.excitation_haskind[i].norm()
            );
        }
        println!(
            "  R,T an {:?} bem {:?}",
            ca.reflection_transmission(9.81),
            cb.reflection_transmission(9.81)
        );
    }
}
