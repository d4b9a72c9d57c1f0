//! Development aid: one analytical solve repeated, for profiling.
use fwt_bvp2d::analytical::{StepSettings, StepSolver};
use fwt_bvp2d::geometry::{Pose, Section};
fn main() {
    let n: usize = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(100);
    let s = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let tilted = std::env::args().nth(2).is_some();
    let w = s.wetted(&if tilted { Pose::from_degrees(0.0, -2.0, 10.0) } else { Pose::default() }, 150.0).unwrap();
    let st = if tilted { vec![4, 20, 1] } else { vec![0, 1, 0] };
    let a = StepSolver::new(&w, &StepSettings { steps: st, modes: n, ..Default::default() }).unwrap();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let c = a.solve(1.0).unwrap().coefficients().added_mass[0][0];
        println!("{c} {:?}", t.elapsed());
    }
}
