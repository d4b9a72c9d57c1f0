use fwt_bvp2d::bem::{BemSettings, BemSolver};
use fwt_bvp2d::geometry::{Pose, Section};
fn main() {
    let section = Section::rounded_rectangle(4.0, 2.0, 0.25, -1.0, 6, [0.0, 0.0]).unwrap();
    for (be, ce, fe) in [(0.1, 0.02, 0.1), (0.05, 0.01, 0.05)] {
        let settings = BemSettings { body_element: be, corner_element: ce, free_surface_element: fe, far_field_element: 1.0, truncation_distance: 4.0, rho: 1000.0, g: 9.81, ..Default::default() };
        for deg in [0.0, 10.0, 20.0] {
            let t0 = std::time::Instant::now();
            let wetted = section.wetted(&Pose::from_degrees(0.0, 0.0, deg), 10.0).unwrap();
            let h = wetted.hydrostatics(1000.0, 9.81);
            let solver = BemSolver::new(&wetted, &settings).unwrap();
            let mut s = String::new();
            for w in [0.5, 1.0, 2.0, 4.0, 8.0] {
                let c = solver.solve(w).unwrap();
                let c = c.coefficients();
                s += &format!(" w={w}: l55={:.1} m55={:.1}", c.added_mass[2][2], c.damping[2][2]);
            }
            println!("be={be} deg={deg} n={} area={:.4} Fb={:?} K55={:.1} t={:?}\n {s}", solver.elements().len(), h.area, h.buoyancy, h.stiffness[2][2], t0.elapsed());
        }
    }
}
