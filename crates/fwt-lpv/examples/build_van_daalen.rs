//! Builds the van Daalen grid models (thesis 4.3.2): BEM at every pitch of -range..range deg
//! every `step` deg, identification, balancing, basis correction, MAC; prints the build time and
//! the MAC/correction summary and writes the models restricted to +-`keep` deg as JSON.
//!
//! cargo run --release -p fwt-lpv --example build_van_daalen -- [step_deg=0.5] [range_deg=30] [keep_deg=19.5] [out=cases/van_daalen/models.json]
use fwt_lpv::local::{CylinderSpec, LocalSettings};
use fwt_lpv::models::GridModels;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or(d.to_string());
    let step: f64 = arg(1, "0.5").parse().expect("step_deg");
    let range: f64 = arg(2, "30").parse().expect("range_deg");
    let keep: f64 = arg(3, "19.5").parse().expect("keep_deg");
    let out = arg(4, "cases/van_daalen/models.json");
    let spec = CylinderSpec::default();
    let settings = LocalSettings::van_daalen(spec.rho, spec.g);
    let count = (2.0 * range / step).round() as usize + 1;
    let pitches: Vec<f64> = (0..count)
        .map(|i| (-range + step * i as f64).to_radians())
        .collect();
    let models = GridModels::build(&spec, &settings, &pitches).expect("build");
    println!(
        "{} poses, {} frequencies each: built in {:.1} s (BEM + identification + balancing + correction + MAC)",
        count,
        settings.omegas.len(),
        models.build_seconds
    );
    println!("pitch_deg  lambda_inf  Fb  fit_error  MAC  ambiguous  perm");
    for (i, l) in models.locals.iter().enumerate() {
        let c = models
            .corrections
            .iter()
            .find(|c| c.pitch == l.pitch)
            .unwrap();
        println!(
            "{:6.1} {:8.1} {:9.1} {:.4} {:.3} {} {:?}{:?}",
            l.pitch.to_degrees(),
            l.lambda_inf,
            l.buoyancy_moment,
            l.fit_error,
            models.mac[i],
            c.ambiguous,
            c.column,
            c.sign
        );
    }
    let kept = models
        .restricted(-keep.to_radians() - 1e-9, keep.to_radians() + 1e-9)
        .expect("restrict");
    kept.save(std::path::Path::new(&out)).expect("save");
    println!("wrote {} nodes to {out}", kept.pitches.len());
}
