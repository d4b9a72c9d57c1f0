//! Upright barge: a BEM mesh against the converged reference over 0.1-2.0 rad/s.
//! Prints the worst relative difference per coefficient (pointwise and against the band peak)
//! and the time per frequency.
//!
//! Usage: bem_mesh_check [body corner free_surface growth [truncation modes]]   (default: the
//! benchmark mesh 0.5 0.05 0.2 1.15, S+- 30 m from the body, 40 modes). The reference is the BEM main mesh of `validate_upright` (body 0.0625 m,
//! corners 0.00625 m, free surface 0.0625 m, growth 1.025), read from
//! `target/validate_upright.csv` when that file exists and recomputed otherwise.
use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::coefficients::HydroCoefficients;
use fwt_bvp2d::geometry::{Pose, Section};

fn pick(c: &HydroCoefficients) -> [f64; 11] {
    c.validation_quantities()
}

fn mesh(body: f64, corner: f64, fs: f64, growth: f64) -> BemSettings {
    BemSettings {
        body_element: body,
        corner_element: corner,
        free_surface_element: fs,
        far_field_element: 4.0,
        growth,
        ..Default::default()
    }
}

/// A mesh with the truncation boundaries at `truncation` m from the body and `modes`
/// eigenfunctions on them.
fn truncated_mesh(mesh: BemSettings, truncation: f64, modes: usize) -> BemSettings {
    BemSettings {
        truncation_distance: truncation,
        modes,
        ..mesh
    }
}

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|v| v.parse().expect("number"))
        .collect();
    let candidate = if a.len() == 6 {
        truncated_mesh(mesh(a[0], a[1], a[2], a[3]), a[4], a[5] as usize)
    } else if a.len() == 4 {
        mesh(a[0], a[1], a[2], a[3])
    } else {
        mesh(0.5, 0.05, 0.2, 1.15)
    };
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s.wetted(&Pose::default(), 150.0).unwrap();
    let omegas: Vec<f64> = (1..=20).map(|i| 0.1 * i as f64).collect();
    let from_csv: Option<Vec<[f64; 11]>> = std::fs::read_to_string("target/validate_upright.csv")
        .ok()
        .map(|text| {
            text.lines()
                .filter(|l| l.split(',').nth(1) == Some("bem main"))
                .map(|l| {
                    let v: Vec<f64> = l.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
                    std::array::from_fn(|k| v[k])
                })
                .collect()
        })
        .filter(|v: &Vec<[f64; 11]>| v.len() == omegas.len());
    let reference = from_csv.unwrap_or_else(|| {
        eprintln!("computing the reference mesh");
        let r = BemSolver::new(&w, &mesh(0.0625, 0.00625, 0.0625, 1.025)).unwrap();
        omegas
            .iter()
            .map(|&om| pick(r.solve(om).unwrap().coefficients()))
            .collect()
    });
    let b = BemSolver::new(&w, &candidate).unwrap();
    let t = std::time::Instant::now();
    let rows: Vec<[f64; 11]> = omegas
        .iter()
        .map(|&om| pick(b.solve(om).unwrap().coefficients()))
        .collect();
    println!(
        "mesh {:?}: {} elements, {:.1} ms per frequency",
        a,
        b.elements().len(),
        1e3 * t.elapsed().as_secs_f64() / omegas.len() as f64
    );
    let names = [
        "A11", "A33", "A55", "A15", "B11", "B33", "B55", "B15", "|X1|", "|X3|", "|X5|",
    ];
    for k in 0..11 {
        let peak = reference.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
        let point = rows
            .iter()
            .zip(&reference)
            .map(|(r, f)| (r[k] - f[k]).abs() / f[k].abs())
            .fold(0.0, f64::max);
        let rel_peak = rows
            .iter()
            .zip(&reference)
            .map(|(r, f)| (r[k] - f[k]).abs() / peak)
            .fold(0.0, f64::max);
        println!(
            "{:5} max pointwise {:6.2}%  max/peak {:6.2}%",
            names[k],
            100.0 * point,
            100.0 * rel_peak
        );
    }
}
