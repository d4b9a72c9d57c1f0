//! Upright barge: the benchmark BEM mesh against the finest mesh over 0.1-2.0 rad/s.
//! Prints the worst relative difference per coefficient (pointwise and against the band peak).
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
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s.wetted(&Pose::default(), 150.0).unwrap();
    let bench = BemSettings {
        body_element: 0.5,
        corner_element: 0.05,
        free_surface_element: 0.2,
        far_field_element: 4.0,
        growth: 1.15,
        ..Default::default()
    };
    let fine = BemSettings {
        body_element: 0.0625,
        corner_element: 0.00625,
        free_surface_element: 0.0625,
        far_field_element: 2.0,
        growth: 1.1,
        ..Default::default()
    };
    let (b, f) = (
        BemSolver::new(&w, &bench).unwrap(),
        BemSolver::new(&w, &fine).unwrap(),
    );
    println!(
        "elements: benchmark {}, fine {}",
        b.elements().len(),
        f.elements().len()
    );
    let rows: Vec<([f64; 11], [f64; 11])> = (1..=20)
        .map(|i| {
            (
                pick(b.solve(0.1 * i as f64).unwrap().coefficients()),
                pick(f.solve(0.1 * i as f64).unwrap().coefficients()),
            )
        })
        .collect();
    let names = [
        "A11", "A33", "A55", "A15", "B11", "B33", "B55", "B15", "|X1|", "|X3|", "|X5|",
    ];
    for k in 0..11 {
        let peak = rows.iter().map(|r| r.1[k].abs()).fold(0.0, f64::max);
        let point = rows
            .iter()
            .map(|r| (r.0[k] - r.1[k]).abs() / r.1[k].abs())
            .fold(0.0, f64::max);
        let rel_peak = rows
            .iter()
            .map(|r| (r.0[k] - r.1[k]).abs() / peak)
            .fold(0.0, f64::max);
        println!(
            "{:5} max pointwise {:6.2}%  max/peak {:6.2}%",
            names[k],
            100.0 * point,
            100.0 * rel_peak
        );
    }
}
