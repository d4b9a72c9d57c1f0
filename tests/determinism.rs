//! Determinism (issue 19): the same case gives bit-identical results run to run and with one or
//! several threads.
//!
//! * The coupled turbine (`cases/nrel5mw/startup_14mps_fixed.toml`, 20 s: structure, BEM rotor
//!   with dynamic inflow and stall, native ROSCO) through `fwt_sim::runner::run`: the `.out` files
//!   of two runs are byte-identical except the header line with the wall-clock date
//!   (`Predictions were generated on ...`); a third run inside a one-thread rayon pool (what
//!   `RAYON_NUM_THREADS=1` gives the global pool) is identical too. The time loop itself is
//!   sequential (the coordinator's sparse products are sequential on purpose); rayon is used by
//!   faer's dense kernels only where faer picks its global parallelism. (`fwt-sim ident`:
//!   `crates/fwt-sim/tests/ident_determinism.rs`.)
//! * The 2D BEM pose sweep (`fwt_bvp2d::sweep::solve_poses`, rayon over poses, `Par::Seq` inside
//!   each solver) on a one-thread and a four-thread pool: every coefficient bit-identical.

use fwt_bvp2d::bem::BemSettings;
use fwt_bvp2d::geometry::{Pose, Section};
use fwt_bvp2d::sweep::{Method, solve_poses};
use fwt_integration_tests::case_path;
use fwt_sim::case::Case;
use std::path::{Path, PathBuf};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fwt_determinism_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `.out` of one run of `case` into `dir`, without the header line that carries the date.
fn run_out(case: &Case, dir: &Path) -> (Vec<u8>, usize) {
    fwt_sim::runner::run(case, dir, false).unwrap_or_else(|e| panic!("run failed: {e:#}"));
    let bytes = std::fs::read(dir.join(format!("{}.out", case.stem))).unwrap();
    let text = String::from_utf8(bytes).unwrap();
    let mut dated = 0;
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| {
            let d = l.contains("Predictions were generated on");
            dated += usize::from(d);
            !d
        })
        .collect();
    (kept.join("\n").into_bytes(), dated)
}

#[test]
fn the_coupled_turbine_gives_bit_identical_out_files_run_to_run_and_on_one_thread() {
    if fwt_core::testdata::reference_file("openfast/deck/DISCON.IN").is_none() {
        return; // the case's controller parameters come from ../shared
    }
    let case = Case::load(
        &case_path("nrel5mw/startup_14mps_fixed.toml"),
        &["simulation.duration=20".to_string()],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let (a, dated) = run_out(&case, &scratch("a"));
    let (b, _) = run_out(&case, &scratch("b"));
    let (c, _) = pool(1).install(|| run_out(&case, &scratch("c")));
    assert_eq!(dated, 1, "exactly one dated header line is left out");
    let rows = a.iter().filter(|&&x| x == b'\n').count();
    assert!(rows > 400, "20 s at output_dt = 0.05 s: {rows} lines");
    assert!(
        a == b,
        "two runs of the same case differ ({} vs {} bytes)",
        a.len(),
        b.len()
    );
    assert!(
        a == c,
        "the run on one rayon thread differs from the default pool"
    );
    for d in ["a", "b", "c"] {
        std::fs::remove_dir_all(scratch(d)).ok();
    }
}

#[test]
fn the_bvp2d_pose_sweep_is_bit_identical_on_one_and_four_threads() {
    let section = Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap();
    let poses: Vec<Pose> = [(0.0, 0.0), (0.5, 2.0), (-0.5, -3.0), (1.0, 5.0)]
        .iter()
        .map(|&(heave, pitch)| Pose::from_degrees(0.0, heave, pitch))
        .collect();
    let omegas = [0.3, 0.8, 1.5];
    // a coarse mesh: the point is the summation order, not the accuracy
    let method = Method::Bem(BemSettings {
        body_element: 1.0,
        corner_element: 0.1,
        free_surface_element: 2.0,
        far_field_element: 8.0,
        growth: 1.2,
        ..BemSettings::default()
    });
    let solve = |threads: usize| {
        pool(threads).install(|| {
            solve_poses(&section, &poses, 150.0, &method, &omegas, &[[60.0, 0.0]])
                .into_iter()
                .map(|r| r.expect("pose solved"))
                .collect::<Vec<_>>()
        })
    };
    let (one, four) = (solve(1), solve(4));
    assert_eq!(one.len(), poses.len());
    for (p, q) in one.iter().zip(&four) {
        for (x, y) in p.coefficients.iter().zip(&q.coefficients) {
            // bit patterns, so that -0.0/0.0 or a NaN would count as a difference
            let bits = |c: &fwt_bvp2d::coefficients::HydroCoefficients| {
                let mut v: Vec<u64> = c.added_mass.iter().flatten().map(|f| f.to_bits()).collect();
                v.extend(c.damping.iter().flatten().map(|f| f.to_bits()));
                v.extend(
                    c.excitation
                        .iter()
                        .flat_map(|z| [z.re.to_bits(), z.im.to_bits()]),
                );
                v
            };
            assert_eq!(bits(x), bits(y), "pose {:?}, omega {}", p.pose, x.omega);
            assert!(
                x.added_mass[1][1] > 0.0,
                "heave added mass {}",
                x.added_mass[1][1]
            );
        }
        for (s, t) in p.sensors.iter().zip(&q.sensors) {
            let b = |v: &Vec<[num_complex::Complex64; 4]>| -> Vec<u64> {
                v.iter()
                    .flatten()
                    .flat_map(|z| [z.re.to_bits(), z.im.to_bits()])
                    .collect()
            };
            assert_eq!(b(s), b(t));
        }
    }
}
