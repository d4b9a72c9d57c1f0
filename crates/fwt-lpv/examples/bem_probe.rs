use fwt_lpv::local::*;
fn main() {
    let spec = CylinderSpec::default();
    let settings = LocalSettings::van_daalen(1000.0, 9.81);
    let pitches: Vec<f64> = [-20.0f64, -10.0, -5.0, 0.0, 5.0, 10.0, 19.5, 20.0].iter().map(|d| d.to_radians()).collect();
    let t0 = std::time::Instant::now();
    let models = build_local_models(&spec, &settings, &pitches).unwrap();
    println!("{:?}", t0.elapsed());
    for m in &models {
        let ss = m.raw.to_model().unwrap();
        println!("pitch {:.1} Fb {:.1} K55 {:.1} linf {:.1} fit {:.4} poles {:?}", m.pitch.to_degrees(), m.buoyancy_moment, m.stiffness, m.lambda_inf, m.fit_error, ss.poles().unwrap());
        let k = m.impulse_response(0.5, 61);
        println!("  k: {:?}", k.iter().step_by(4).map(|v| (v*10.0).round()/10.0).collect::<Vec<_>>());
        println!("  l: {:?}", m.added_mass.iter().step_by(6).map(|v| v.round()).collect::<Vec<_>>());
        println!("  m: {:?}", m.damping.iter().step_by(6).map(|v| v.round()).collect::<Vec<_>>());
    }
}
