//! Wall time of the thesis' FWT pose grid (xi3 = -2..2 m step 0.1, xi5 = -10..10 deg step
//! 0.5: 41 x 41 = 1681 poses) at 60 frequencies, BEM on the 1% mesh, rayon over poses on
//! the global pool (set RAYON_NUM_THREADS=2 for two cores), Par::Seq inside.
//! Usage: pose_grid [stride]  (stride > 1 runs every stride-th pose in each direction and
//! extrapolates the wall time to the full grid).
use fwt_bvp2d::bem::BemSettings;
use fwt_bvp2d::geometry::{Pose, Section};
use fwt_bvp2d::sweep::{Method, solve_poses};

fn main() {
    let stride: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(1);
    let section = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let mut poses = Vec::new();
    for i in (0..41).step_by(stride) {
        for j in (0..41).step_by(stride) {
            poses.push(Pose::from_degrees(
                0.0,
                -2.0 + 0.1 * i as f64,
                -10.0 + 0.5 * j as f64,
            ));
        }
    }
    let omegas: Vec<f64> = (1..=60).map(|i| 0.05 * i as f64).collect();
    let method = Method::Bem(BemSettings::barge_one_percent());
    let t = std::time::Instant::now();
    let results = solve_poses(
        &section,
        &poses,
        150.0,
        &method,
        &omegas,
        &[[60.0, 0.0], [-60.0, 0.0]],
    );
    let wall = t.elapsed().as_secs_f64();
    let failed = results.iter().filter(|r| r.is_err()).count();
    println!(
        "{} poses x {} frequencies on {} threads: {wall:.1} s wall ({:.1} ms per pose-frequency), {failed} failed; full 1681-pose grid extrapolated: {:.0} s",
        poses.len(),
        omegas.len(),
        rayon::current_num_threads(),
        1e3 * wall / (poses.len() * omegas.len()) as f64,
        wall * 1681.0 / poses.len() as f64
    );
}
