//! Cost of 60 s of free roll of the van Daalen cylinder (dt 0.01 s) per model variant, from the
//! shipped grid models: the LPV models against the nonlinear convolution (thesis Table 4.3 idea).
use fwt_lpv::body::{RollModel, Variant, simulate};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::models::GridModels;

fn main() {
    divan::main();
}

fn models() -> GridModels {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/van_daalen/models.json");
    GridModels::load(&path).expect("cases/van_daalen/models.json")
}

#[divan::bench(args = ["linear_ss", "linear_conv", "nonlinear_conv", "lpv_balanced", "lpv_raw"], sample_count = 5)]
fn free_roll_60s(bencher: divan::Bencher, variant: &str) {
    let m = models();
    let v = Variant::from_name(variant).unwrap();
    let model = RollModel::new(&m, v, OutOfGrid::Clamp, 0.01, 30.0).unwrap();
    bencher.bench_local(|| simulate(model.clone(), 0.3, 60.0, &|_| 0.0).unwrap());
}
