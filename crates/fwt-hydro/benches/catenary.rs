//! Cost of the ITI-barge catenary mooring (8 lines, MAP++ file shipped in `tests/data`): one
//! evaluation of the loads plus their analytic Jacobian through the `Subsystem` interface, warm
//! started from the committed solution at a pose 1 cm/1 mrad away (a time step's worth of motion),
//! and the same from a cold start.

use fwt_core::rigid::{MOTION_LEN, RigidMotion};
use fwt_core::{Jacobians, PortValues, PortValuesMut, StateView, Subsystem};
use fwt_hydro::catenary_mooring::{
    CatenaryMooring, CatenarySystem, MooringEnvironment, quaternion_xyz,
};
use nalgebra::{Matrix3, Vector3};

fn main() {
    divan::main();
}

fn system() -> CatenarySystem {
    // The deck's MAP++ file, read from ../shared (third-party, not copied into the repository).
    let path =
        fwt_core::testdata::reference_file("openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat")
            .expect("the benchmark needs ../shared/reference");
    let env = MooringEnvironment {
        water_depth: Some(150.0),
        ..Default::default()
    };
    CatenarySystem::from_map_file(path, &env).unwrap()
}

fn motion(x: f64, pitch: f64) -> Vec<f64> {
    let m = RigidMotion {
        position: Vector3::new(x, 0.0, -0.1),
        orientation: quaternion_xyz(&Vector3::new(0.0, pitch, 0.0)),
        ..Default::default()
    };
    let mut flat = vec![0.0; MOTION_LEN];
    m.write(&mut flat);
    flat
}

const VIEW: StateView = StateView {
    t: 0.0,
    q: &[],
    qd: &[],
    qdd: &[],
    x: &[],
};

#[divan::bench]
fn eight_lines_warm_loads_and_jacobian(bencher: divan::Bencher) {
    let mut m = CatenaryMooring::new("mooring", system()).unwrap();
    let uo = [0, MOTION_LEN];
    let yo = [0, 6];
    let base = motion(5.0, 0.02);
    m.end_step(&VIEW, PortValues::new(&base, &uo)).unwrap();
    // alternate between two poses so that every call solves (no cache hit)
    let poses = [motion(5.01, 0.021), motion(4.99, 0.019)];
    let mut y = vec![0.0; 6];
    let mut jac = Jacobians::zeros(0, 0, MOTION_LEN, 6);
    let mut k = 0usize;
    bencher.bench_local(|| {
        k += 1;
        let u = &poses[k % 2];
        m.outputs(
            &VIEW,
            PortValues::new(u, &uo),
            PortValuesMut::new(&mut y, &yo),
        )
        .unwrap();
        m.jacobians(&VIEW, PortValues::new(u, &uo), &mut jac)
            .unwrap();
        divan::black_box(y[0] + jac.y_u[(0, 0)])
    });
}

#[divan::bench]
fn eight_lines_cold_loads(bencher: divan::Bencher) {
    let sys = system();
    let r = Matrix3::identity();
    let p = Vector3::new(5.01, 0.0, -0.1);
    bencher.bench_local(|| divan::black_box(sys.solve(&p, &r, &[]).unwrap().loads[0]));
}
