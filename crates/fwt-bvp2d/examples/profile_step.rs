//! Development aid: one analytical solve repeated, for profiling.
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::geometry::{Pose, Section};
fn main() {
    let n: usize = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(100);
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let w = s.wetted(&Pose::default(), 150.0).unwrap();
    let a = StepSolver::new(&w, &StepSettings { steps: vec![0, 1, 0], modes: n, ..Default::default() }).unwrap();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let c = a.solve(1.0).unwrap().coefficients().added_mass[0][0];
        println!("{c} {:?}", t.elapsed());
    }
}
